"""Carmen logs: the real building logs in ../shared/data/carmen and hand-made bad ones."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

from lostmetric.errors import InputError
from lostmetric.signatures import (
    DEFAULT_MAX_RANGE,
    laser_params,
    range_signatures,
    sorted_range_signatures,
)
from lostmetric.sources.carmen import (
    clock_problems,
    no_return_value,
    read_carmen,
    read_carmen_log,
    repair_times,
)
from lostmetric.sources.detect import source_kind

CARMEN = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "carmen"

# Counts given in ../shared/data/README.md: (FLASER lines, ODOM lines).
COUNTS = {
    "intel": (910, 14541),
    "aces": (440, 7814),
    "orebro": (237, 255),
    "seattle": (241, 19311),
    "freiburg-101": (292, 4569),
}


def _log(name: str) -> Path:
    path = CARMEN / f"{name}-corrected.log.gz"
    if not path.exists():
        pytest.skip(f"{path} is absent")
    return path


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_real_log_counts(name):
    log = read_carmen_log(_log(name))
    n_flaser, n_odom = COUNTS[name]
    assert log.ranges.shape[0] == n_flaser and log.odom.shape[0] == n_odom
    run = read_carmen(_log(name))
    assert len(run) == n_flaser and run.kind == "laser"
    assert run.signatures["range"].shape == (n_flaser, 128)
    assert np.all(np.diff(run.t) > 0)
    assert source_kind(_log(name)) == "carmen"


def test_intel_first_scan_and_poses():
    path = _log("intel")
    with gzip.open(path, "rt") as fh:
        first = next(line for line in fh if line.startswith("FLASER")).split()
    n = int(first[1])
    run = read_carmen(path)
    np.testing.assert_allclose(run.scans[0], np.array(first[2 : 2 + n], float), rtol=1e-6)
    np.testing.assert_allclose(run.truth[0], np.array(first[2 + n : 5 + n], float))
    np.testing.assert_allclose(run.odom[0], run.truth[0])
    odo = read_carmen(path, pose="odometry")
    np.testing.assert_allclose(odo.odom[0], np.array(first[5 + n : 8 + n], float))
    assert run.t[0] == float(first[8 + n])
    src = run.meta["source"]
    assert src["time_repairs"] == 4 and src["time_source"] == "ipc"  # four scans step back
    assert src["warnings"] == [
        "4 scan timestamps did not increase: each set 1 ms after the previous"
    ]
    assert src["path"] == "intel-corrected.log.gz"  # no absolute path: fingerprints travel
    params = run.meta["signature_params"]
    assert params == laser_params(DEFAULT_MAX_RANGE, 128, src["no_return_m"])
    mr = params["max_range"]
    assert mr == DEFAULT_MAX_RANGE == 30.0
    nr = src["no_return_m"]
    assert nr == pytest.approx(81.83)  # the value this laser writes for "no return"
    np.testing.assert_allclose(
        run.signatures["range"], range_signatures(run.scans, mr, no_return=nr), rtol=1e-6
    )
    np.testing.assert_allclose(
        run.signatures["range-sorted"], sorted_range_signatures(run.scans, mr, no_return=nr)
    )
    # No-return readings no longer pull a sector's mean towards 81.83 m.
    assert run.signatures["range"].max() <= 30.0
    assert odo.meta["source"]["warnings"][-1].startswith("--pose odometry: this log's FLASER")
    assert not any("pose" in w for w in src["warnings"])


def test_orebro_has_no_timestamps_and_strict_mode_says_so():
    path = _log("orebro")
    run = read_carmen(path)
    np.testing.assert_array_equal(run.t, np.arange(237.0))  # all logged as 0: line order
    src = run.meta["source"]
    assert src["time_source"] == "order" and src["time_repairs"] == 237
    assert "1 distinct values for 237 timestamps" in src["warnings"][0]
    assert "ODOM timestamps (92 negative timestamps" in src["warnings"][0]
    with pytest.raises(InputError, match=r"orebro-corrected.log.gz: line \d+: timestamps go"):
        read_carmen(path, strict=True)


def test_repair_times():
    t, n = repair_times(np.array([1.0, 2.0, 1.5, 3.0, 3.0]))
    np.testing.assert_allclose(t, [1.0, 2.0, 2.001, 3.0, 3.001])
    assert n == 2


def flaser(n: int, ranges: list[float] | None = None, t: float = 1.0) -> str:
    r = ranges if ranges is not None else [1.0] * n
    return "FLASER " + str(n) + " " + " ".join(map(str, r)) + f" 1 2 0.5 1.1 2.1 0.4 {t} host {t}\n"


def test_plain_log_and_skipped_lines(tmp_path):
    text = (
        "# comment\nPARAM robot_front_laser_max 80 nohost 0\n"
        + flaser(4, [1, 2, 3, 4], 1.0)
        + "NEFF 3\nODOM 1 2 3 0 0 0 1.5 host 1.5\n"
        + flaser(4, [4, 3, 2, 1], 2.0)
    )
    p = tmp_path / "small.log"
    p.write_text(text)
    log = read_carmen_log(p)
    assert log.params == {"robot_front_laser_max": "80"}
    run = read_carmen(p, sectors=4, max_range=10.0, name="s")
    np.testing.assert_allclose(run.signatures["range"], [[1, 2, 3, 4], [4, 3, 2, 1]])
    np.testing.assert_allclose(run.odom, [[1, 2, 0.5]] * 2)
    assert run.name == "s" and read_carmen(p).name == "small"


def test_malformed_flaser(tmp_path):
    p = tmp_path / "bad.log"
    p.write_text(flaser(4) + flaser(4, [1.0, 2.0, 3.0], 2.0).replace("FLASER 3", "FLASER 4"))
    with pytest.raises(InputError, match=r"bad.log: line 2: malformed FLASER line: says 4 ranges"):
        read_carmen(p)
    p.write_text(flaser(4) + flaser(4).replace(" 1.0 ", " x ", 1))
    with pytest.raises(InputError, match=r"line 2: FLASER line has a field that is not a number"):
        read_carmen(p)
    p.write_text("ODOM 1 2\n")
    with pytest.raises(InputError, match=r"line 1: malformed ODOM line"):
        read_carmen(p)
    p.write_text("PARAM a b\n")
    with pytest.raises(InputError, match="no FLASER lines"):
        read_carmen(p)
    p.write_text(flaser(4, t=1.0).replace(" 1 2 0.5 ", " nan 2 0.5 "))
    with pytest.raises(InputError, match="line 1: FLASER pose or timestamp is not finite"):
        read_carmen(p)
    with pytest.raises(InputError, match="pose must be"):
        read_carmen(p, pose="gps")


def test_corrupt_gzip(tmp_path):
    p = tmp_path / "c.log.gz"
    body = "".join(flaser(180, t=float(i)) for i in range(400)).encode()
    data = gzip.compress(body)
    p.write_bytes(data[: len(data) // 2])  # truncated
    with pytest.raises(InputError, match=r"c.log.gz: line \d+: corrupt gzip"):
        read_carmen(p)
    bad_crc = bytearray(data)
    bad_crc[-8] ^= 0xFF  # CRC-32 trailer: found when the last line has been read
    p.write_bytes(bytes(bad_crc))
    with pytest.raises(InputError, match=r"c.log.gz: line 401: corrupt gzip .*CRC"):
        read_carmen(p)
    bad_method = bytearray(data)
    bad_method[2] = 7  # compression method byte of the gzip header
    p.write_bytes(bytes(bad_method))
    with pytest.raises(InputError, match=r"c.log.gz: line 1: corrupt gzip"):
        read_carmen(p)


def test_clock_problems_closed_form():
    assert clock_problems(np.arange(100.0)) == []
    assert clock_problems(np.r_[np.arange(100.0), 99.0]) == []  # one repeat: repaired, usable
    csail = np.round(1.13486e9 + np.arange(500) * 0.4, -4)  # six significant digits
    assert np.unique(csail).size == 1 and "1 distinct values" in clock_problems(csail)[0]
    corridor = np.r_[[-5.0, -4.0, -3.0, -2.0], np.full(40, 4.29497e9)]  # wrapped stamps
    probs = clock_problems(corridor)
    assert probs[0] == "4 negative timestamps" and "distinct values" in probs[1]
    jump = np.r_[np.arange(50.0), 1e6 + np.arange(50.0)]
    assert clock_problems(jump) == ["a jump of 999951 s (999951 scan intervals)"]


def _clock_log(path: Path, scan_t: list[float], odom_t: list[float]) -> Path:
    lines = []
    for i, ts in enumerate(scan_t):
        lines.append(f"ODOM {i} 0 0 0 0 0 {odom_t[i]} host {odom_t[i]}\n")
        r = [1.0 + i, 2.0, 3.0, 81.83 if i % 2 else 4.0]
        lines.append("FLASER 4 " + " ".join(map(str, r)) + f" {i} 0 0 {i} 0 0 {ts} host {ts}\n")
    path.write_text("".join(lines))
    return path


def test_unusable_scan_clock_falls_back_to_odom_then_to_scan_order(tmp_path):
    n = 30
    wrapped = [-1.0, -1.0] + [4.29497e9] * (n - 2)
    log = _clock_log(tmp_path / "c.log", wrapped, [100.0 + 0.5 * i for i in range(n)])
    run = read_carmen(log, sectors=4)
    src = run.meta["source"]
    assert src["time_source"] == "odom" and src["time_repairs"] == n
    assert "timed by the ODOM stream" in src["warnings"][0]
    # Each scan lies halfway (by line) between two ODOM lines; the last has none after it and
    # takes the time of the one before.
    expected = 100.0 + 0.5 * np.arange(n) + 0.25
    expected[-1] = 100.0 + 0.5 * (n - 1)
    np.testing.assert_allclose(run.t, expected, atol=1e-9)
    both_bad = _clock_log(tmp_path / "d.log", wrapped, [0.0] * n)
    run = read_carmen(both_bad, sectors=4)
    assert run.meta["source"]["time_source"] == "order"
    np.testing.assert_array_equal(run.t, np.arange(n, dtype=float))
    assert "timed by scan order" in run.meta["source"]["warnings"][0]


def test_no_return_value_and_its_readings_are_left_out(tmp_path):
    log = _clock_log(
        tmp_path / "c.log", [float(i) for i in range(20)], [float(i) for i in range(20)]
    )
    run = read_carmen(log, sectors=4)
    assert run.meta["source"]["no_return_m"] == pytest.approx(81.83)
    # Odd scans' last beam is a no-return: its sector has no return and gets the maximum range.
    np.testing.assert_allclose(run.signatures["range"][1], [2.0, 2.0, 3.0, DEFAULT_MAX_RANGE])
    np.testing.assert_allclose(run.signatures["range"][0], [1.0, 2.0, 3.0, 4.0])
    assert no_return_value(np.array([[1.0, 2.0, 1.5, 9.0]])) == 9.0  # frequent, 6x the median
    assert no_return_value(np.array([[1.0, 2.0, 3.0]])) == np.inf  # not far beyond the median
    assert no_return_value(np.r_[np.ones(5000), 7.0][None]) == np.inf  # a lone largest return


def _rewrite_clock(src: Path, dst: Path, stamp, odom_too: bool) -> Path:
    """Copy a log with its FLASER (and, with ``odom_too``, ODOM) timestamps replaced."""
    out, k = [], 0
    with gzip.open(src, "rt") as fh:
        for line in fh:
            parts = line.split()
            if parts and parts[0] == "FLASER":
                n = int(parts[1])
                parts[n + 8] = parts[n + 10] = stamp(k)
                k += 1
            elif parts and parts[0] == "ODOM" and odom_too:
                parts[7] = parts[9] = stamp(k)
            out.append(" ".join(parts) + "\n")
    dst.write_text("".join(out))
    return dst


@pytest.mark.parametrize(
    ("kind", "stamp", "odom_too", "clock"),
    [
        ("csail", lambda k: f"{1.13486e9 + 0.5 * k:.6g}", True, "order"),
        ("infinite-corridor", lambda k: "-3.2" if k < 4 else "4.29497e+09", True, "order"),
        ("csail", lambda k: f"{1.13486e9 + 0.5 * k:.6g}", False, "order"),  # aces' ODOM jumps
    ],
)
def test_broken_clocks_still_bench_with_a_warning(tmp_path, capsys, kind, stamp, odom_too, clock):
    from lostmetric.cli import main

    log = _rewrite_clock(_log("aces"), tmp_path / f"{kind}-like.log", stamp, odom_too)
    assert main(["inspect", str(log), "--json"]) == 0
    info = __import__("json").loads(capsys.readouterr().out)
    assert info["time_source"] == clock and info["time_repairs"] == 440
    assert "unusable scan timestamps" in info["warnings"][0]
    argv = ["bench", str(log), "--modules", "kmeans", "--n-grid", "4,16", "--seeds", "1"]
    argv += ["--jobs", "1", "--no-report", "--out", str(tmp_path / "out")]
    argv += ["--store", str(tmp_path / "r.sqlite")]
    assert main(argv) == 0, capsys.readouterr().err
    err = capsys.readouterr().err
    assert "warning" in err and "unusable scan timestamps" in err
    rows = (tmp_path / "out" / "table2.csv").read_text().splitlines()
    assert len(rows) == 3


def test_inspect_carmen_name_prints_warnings(tmp_path, monkeypatch, capsys):
    import shutil

    from lostmetric.cli import main

    (tmp_path / "carmen").mkdir()
    shutil.copy(_log("intel"), tmp_path / "carmen")
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path))
    assert main(["inspect", "carmen:intel", "--json"]) == 0
    info = __import__("json").loads(capsys.readouterr().out)
    assert info["frames"] == 910 and info["time_repairs"] == 4
    assert info["warnings"] == [
        "4 scan timestamps did not increase: each set 1 ms after the previous"
    ]
    assert main(["signatures", "carmen:intel", "-o", str(tmp_path / "run")]) == 0
    assert (
        "lostmetric signatures: warning: intel-corrected: 4 scan timestamps did not increase"
        in capsys.readouterr().err
    )
    assert main(["inspect", "carmen:nosuch"]) == 2
    assert "unknown Carmen building 'nosuch'" in capsys.readouterr().err
