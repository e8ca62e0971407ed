"""The report: self-contained HTML, escaped text, rendered by a real headless chromium."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bench_helpers import make_dataset
from lostmetric.benchmark.classspace import run_benchmark
from lostmetric.benchmark.config import Method
from lostmetric.benchmark.datasets import describe
from lostmetric.benchmark.store import ResultStore
from lostmetric.report.outputs import write_outputs

EVIL = "lab <script>console.error('xss')</script> & \"co\" <img src=x onerror=alert(1)>"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    ds = describe(make_dataset(root / "ds", name=EVIL))
    methods = [Method("hue", "kmeans"), Method("intensity", "leader")]
    with ResultStore(root / "r.sqlite") as store:
        run = run_benchmark(ds, methods, store, n_grid=[3, 8], seeds=2, n_jobs=1, refine=False)
    paths = write_outputs(run, root / "out")
    return run, paths


def _chromium(url: str, tmp_path, *extra: str) -> subprocess.CompletedProcess:
    args = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--enable-logging=stderr",
        "--v=0",
        *extra,
        url,
    ]
    return subprocess.run(args, capture_output=True, text=True, timeout=120)


def _console_errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if "CONSOLE" in line]


def test_report_files_and_columns(report):
    run, paths = report
    out = paths["report"].parent
    header = (out / "table2.csv").read_text().splitlines()[0]
    assert header == (
        "signature,module,best_n,rmse,ci_low,ci_high,localised_fraction,"
        "n_used,at_edge,failed,first_failure,skipped"
    )
    curves = (out / "curves.csv").read_text().splitlines()
    assert curves[0] == "signature,module,n,seed,rmse,n_used,stage"
    assert len(curves) - 1 == 2 * 2 + 2  # kmeans: 2 N x 2 seeds, leader: 2 N x 1 seed
    for stem in ("table2", "figure8", "histograms"):
        assert (out / "figures" / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
        assert "<svg" in (out / "figures" / f"{stem}.svg").read_text()


def test_report_is_self_contained_and_escaped(report):
    _, paths = report
    page = paths["report"].read_text()
    assert not re.search(r"""(src|href)=["']?(https?:|//|figures/)""", page)
    assert page.count('src="data:image/png;base64,') >= 3
    assert "<script" not in page and "<img src=x" not in page
    assert (
        "lab &lt;script&gt;console.error(&#x27;xss&#x27;)&lt;/script&gt; &amp; &quot;co&quot;"
        in page
    )


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_console_error_detection_works(tmp_path):
    """Control: the log scraping does see a console error when a page makes one."""
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>console.error('boom')</script>x</body></html>")
    proc = _chromium(bad.as_uri(), tmp_path, "--dump-dom")
    assert any("boom" in line for line in _console_errors(proc.stderr))


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_report_renders_in_chromium(report, tmp_path):
    _, paths = report
    url = paths["report"].as_uri()
    proc = _chromium(url, tmp_path, "--dump-dom")
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = proc.stdout
    assert _console_errors(proc.stderr) == []
    assert '<table id="table2">' in dom and '<table id="settings">' in dom
    assert "<script" not in dom  # the dataset name did not become an element
    assert "lab &lt;script&gt;" in dom
    assert dom.count("<img") >= 3
    shot = tmp_path / "shot.png"
    proc = _chromium(url, tmp_path, f"--screenshot={shot}", "--window-size=1000,1400")
    assert shot.exists(), proc.stderr[-2000:]
    import matplotlib.image as mpimg

    pixels = mpimg.imread(shot)[..., :3]
    assert pixels.std() > 0.05  # not a blank page
    assert (pixels.mean(axis=2) < 0.5).mean() > 0.005  # some dark text and lines
    assert np.isfinite(pixels).all()


def test_importing_and_drawing_keeps_the_users_matplotlib_backend(tmp_path):
    code = (
        "import matplotlib; matplotlib.use('svg')\n"
        "import lostmetric.report.figures as f, lostmetric.report.html, lostmetric.sources.sim\n"
        f"f.save_figure(f.plot_criteria().figure, {str(tmp_path / 'c.png')!r})\n"
        "print(matplotlib.get_backend())\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "svg"
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


def test_figure9_map_comes_from_the_fitted_labels_without_refitting(report, monkeypatch):
    from lostmetric.benchmark import evaluate
    from lostmetric.report import outputs

    run, _ = report
    best = run.best
    result = next(r for r in run.results if r.key == best.keys[0])
    method = next(m for m in run.methods if m.label == best.label)
    ds = evaluate.load_dataset(run.dataset.path, run.dataset.fingerprint)
    stride = max(1, run.settings.train_stride)
    train = [x[::stride] for x in evaluate.signatures_of(ds.train, method.signature)]
    module = evaluate.fit_module(method, best.best_n, result.random_state, train)
    expected = module.predict(evaluate.signatures_of(ds.test[:1], method.signature)[0])
    np.testing.assert_array_equal(result.map_labels, expected)

    def no_fit(*args, **kwargs):
        raise AssertionError("refitted")

    monkeypatch.setattr(evaluate, "fit_module", no_fit)
    imap = outputs.best_inference_map(run)
    again = evaluate.build_maps(ds.test[:1], [expected], run.settings)[0]
    assert imap.n_areas == again.n_areas
    np.testing.assert_array_equal(imap.labels, again.labels)


def test_an_svg_figure_is_the_same_bytes_every_time(tmp_path):
    from matplotlib.figure import Figure

    from lostmetric.report.figures import save_figure

    def draw(path):
        fig = Figure()
        ax = fig.subplots()
        ax.plot([0, 1, 2], [2, 0, 1])
        ax.imshow([[0, 1], [1, 0]], extent=(0, 2, 0, 2))
        save_figure(fig, path)

    draw(tmp_path / "a.svg")
    draw(tmp_path / "b.svg")
    a, b = (tmp_path / "a.svg").read_bytes(), (tmp_path / "b.svg").read_bytes()
    assert b"clip-path" in a and a == b
