"""`scripts/table2_markdown.py`: the table and the summaries the README quotes, by hand."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "table2_markdown.py"
FIELDS = ["signature", "module", "best_n", "rmse", "ci_low", "ci_high", "n_used", "at_edge"]


def _write(folder: Path) -> None:
    rows = [
        ("green", "kmeans", 54, 0.174, 54, "False"),
        ("green", "fcm", 62, 0.177, 62, "False"),
        ("hue-circular", "kmeans", 22, 0.563, 22, "True"),
        ("hue-circular", "fcm", 31, 0.575, 30.5, "False"),
        ("red", "leader", 70, 0.269, 70, "False"),
    ]
    with open(folder / "table2.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, FIELDS + ["failed"])
        w.writeheader()
        for sig, mod, n, rmse, used, edge in rows:
            w.writerow(
                dict(
                    zip(
                        FIELDS,
                        [sig, mod, n, rmse, rmse - 0.01, rmse + 0.01, used, edge],
                        strict=True,
                    )
                )
                | {"failed": 0}
            )
        w.writerow({"signature": "blue", "module": "gcs", "best_n": "", "rmse": "", "failed": 3})
    test = {"rmse_runner_up": 0.177, "difference": 0.0031, "ci_low": -0.0082, "ci_high": 0.0143}
    test |= {"p_value": 0.5642, "n_paths": 1505}
    (folder / "comparison.json").write_text(
        json.dumps({"best": "green/kmeans", "runner_up": "green/fcm", "test": test})
    )
    with open(folder / "curves.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["signature", "module", "n", "seed", "rmse", "n_used", "stage"])
        w.writerows(
            [
                ["green", "fcm", 10, 0, 0.5, 9, "grid"],  # 90%: counts
                ["green", "fcm", 10, 1, 0.5, 8.9, "grid"],  # below 90%
                ["green", "fcm", 200, 0, 0.5, 10, "grid"],  # above N = 100: not counted
                ["green", "kmeans", 10, 0, 0.5, 1, "grid"],  # not FCM
            ]
        )
    (folder / "settings.json").write_text(json.dumps({"dataset fingerprint": "ab" * 32}))


def test_the_summaries_are_computed_from_the_run_files(tmp_path):
    _write(tmp_path)
    out = subprocess.run(
        [sys.executable, str(SCRIPT), str(tmp_path)], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out[0] == "| module | Red | Green | Blue | Hue | Saturation | Intensity |"
    assert out[3] == "| K-Means | - | 54 (54): **0.174** | - | 22 (22): 0.563 | - | - |"
    assert out[5] == "| Fuzzy C-Means | - | 62 (62): 0.177 | - | 31 (30.5): 0.575 | - | - |"
    tail = out[out.index("") + 1 :]
    assert tail == [
        "Best green/kmeans (N = 54, RMSE 0.174 [0.164, 0.184]).",
        "Runner-up green/fcm (RMSE 0.177): difference 0.003 [-0.008, 0.014], p = 0.56 on 1,505 "
        "shared paths.",
        "Mean RMSE by module: Leader 0.2690 < K-Means 0.3685 < Fuzzy C-Means 0.3760.",
        "Mean RMSE by signature: green 0.1755 < red 0.2690 < hue 0.5690.",
        "Best N: Leader 70-70, K-Means 22-54, Fuzzy C-Means 31-62; at an end of the range: 1.",
        "FCM configurations with N <= 100 using >= 90% of N: 1 of 2.",
        "Dataset fingerprint abababababababab.",
    ]
