"""The README's Python examples run as written, and the public API is what it says."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import lostmetric
from lostmetric.benchmark.classspace import BenchmarkRun

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks(text: str) -> list[str]:
    """The bodies of the ```python fenced blocks of a Markdown text, in order."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_readme_python_blocks_run(tmp_path, monkeypatch, capsys):
    blocks = python_blocks(README.read_text(encoding="utf-8"))
    assert len(blocks) >= 2
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "readme"}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)
    result, run = namespace["result"], namespace["run"]
    assert 0.0 <= result.rmse <= 1.0 and result.n_areas > 1
    assert isinstance(run, BenchmarkRun)
    assert [m.label for m in run.table] in (
        ["intensity/kmeans", "hue/leader"],
        ["hue/leader", "intensity/kmeans"],
    )
    assert all(m.ok and 0.0 <= m.ci_low <= m.rmse <= m.ci_high <= 1.0 for m in run.table)
    assert run.comparison is not None and run.computed > 0
    out = capsys.readouterr().out
    assert "RMSE" in out and "runner-up minus best" in out


def test_public_names_are_lazy_and_listed():
    for name in lostmetric.__all__:
        assert getattr(lostmetric, name) is not None
    assert set(lostmetric.__all__) <= set(dir(lostmetric))
    code = "import sys, lostmetric; print('lostmetric.metric' in sys.modules, 'cv2' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_unknown_public_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        lostmetric.nope  # noqa: B018
