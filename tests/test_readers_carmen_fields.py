"""Carmen logs, frame folders and the shared time matching."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lostmetric.errors import InputError
from lostmetric.sources.carmen import (
    clock_problems,
    no_return_value,
    read_carmen,
    read_carmen_log,
    repair_times,
)
from lostmetric.sources.common import check_increasing, match_nearest


def _flaser(ranges, t_ipc, t_logger=None, corrected=(1, 2, 0.5), odometry=(1.1, 2.1, 0.4)):
    t_logger = t_ipc if t_logger is None else t_logger
    c, o = " ".join(map(str, corrected)), " ".join(map(str, odometry))
    return f"FLASER {len(ranges)} {' '.join(map(str, ranges))} {c} {o} {t_ipc} host {t_logger}\n"


def test_flaser_with_an_extra_field_is_refused(tmp_path):
    p = tmp_path / "x.log"
    p.write_text(_flaser([1, 2, 3], 1.0).replace(" host ", " host extra "))
    with pytest.raises(InputError, match="malformed FLASER"):
        read_carmen_log(p)


def test_scans_are_timed_by_the_ipc_timestamp_not_the_logger_one(tmp_path):
    p = tmp_path / "t.log"
    p.write_text("".join(_flaser([1, 2, 3, 4], 10.0 + i, 500.0 + 3 * i) for i in range(5)))
    run = read_carmen(p, sectors=4)
    np.testing.assert_array_equal(run.t, 10.0 + np.arange(5))
    assert run.meta["source"]["time_source"] == "ipc"


@pytest.mark.parametrize("gz", [False, True])
def test_a_byte_order_mark_does_not_cost_the_first_scan(tmp_path, gz):
    """It was read as part of the first keyword, so the first FLASER line was skipped."""
    import gzip

    text = "".join(_flaser([1, 2, 3, 4], 1.0 + i) for i in range(3)).encode()
    p = tmp_path / "b.log"
    p.write_bytes(gzip.compress(b"\xef\xbb\xbf" + text) if gz else b"\xef\xbb\xbf" + text)
    run = read_carmen(p, sectors=4)
    np.testing.assert_array_equal(run.t, [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    ("bad", "needle"),
    [
        ("ODOM 1 2 0.5 0 0 0 nan host 1.5\n", "ODOM value is not finite"),
        ("ODOM 1 2 0.5 0 0 0 1_5 host 1.5\n", "ODOM line has a field that is not a number"),
    ],
)
def test_a_bad_odom_line_is_named(tmp_path, bad, needle):
    """A NaN ODOM stamp reached the scans' times: 'frame 1: timestamp is not finite', no file."""
    p = tmp_path / "o.log"
    p.write_text(_flaser([1, 2, 3, 4], 1.0) + bad + _flaser([1, 2, 3, 4], 2.0))
    with pytest.raises(InputError, match=needle) as err:
        read_carmen(p, sectors=4)
    assert err.value.source == str(p) and err.value.where == "line 2"


def test_invalid_range_readings_are_counted_in_the_warnings(tmp_path):
    p = tmp_path / "r.log"
    p.write_text(_flaser([1, "nan", -2, 4], 1.0) + _flaser([1, 2, 0, 4], 2.0))
    run = read_carmen(p, sectors=4)
    assert "3 of 8 range readings are NaN or not positive" in run.meta["source"]["warnings"][0]
    p.write_text(_flaser([1, 2, 3, 4], 1.0) + _flaser([1, 2, 3, 4], 2.0))
    assert read_carmen(p, sectors=4).meta["source"]["warnings"] == []


def test_pose_odometry_takes_the_raw_odometry_fields(tmp_path):
    p = tmp_path / "o.log"
    p.write_text("".join(_flaser([1, 2, 3, 4], 1.0 + i) for i in range(3)))
    corrected = read_carmen(p, sectors=4)
    odometry = read_carmen(p, sectors=4, pose="odometry")
    np.testing.assert_allclose(corrected.odom, [[1, 2, 0.5]] * 3)
    np.testing.assert_allclose(odometry.odom, [[1.1, 2.1, 0.4]] * 3)
    np.testing.assert_allclose(odometry.truth, corrected.truth)


def test_repaired_times_strictly_increase():
    """A repeated stamp is a stamp that does not increase: it is moved 1 ms on."""
    t, n = repair_times(np.array([1.0, 1.0, 2.0, 2.0, 2.0]))
    np.testing.assert_allclose(t, [1.0, 1.001, 2.0, 2.001, 2.002])
    assert n == 3 and np.all(np.diff(t) > 0)


def test_clock_problem_thresholds():
    """At most 5% of steps that do not increase; more is unusable."""
    base = np.arange(101, dtype=float)
    ok = base.copy()
    ok[[10, 30, 50, 70, 90]] = ok[[9, 29, 49, 69, 89]]  # 5 of 100 steps repeat
    assert clock_problems(ok) == []
    bad = ok.copy()
    bad[20] = bad[19]  # 6 of 100
    assert any("do not increase" in p for p in clock_problems(bad))
    jump = base.copy()
    jump[50:] += 1500.0  # one step of 1501 median intervals
    assert any("jump" in p for p in clock_problems(jump))
    assert clock_problems(np.array([-0.5, 1.0, 2.0]))


def _odom(x, t):
    return f"ODOM {x} 0 0 0 0 0 {t} host {t}\n"


def test_odom_fallback_interpolates_by_line_position(tmp_path):
    """Scans with a broken clock take the ODOM time interpolated by line number: two ODOM
    lines 10 s apart with three scans between them at lines 2, 3, 4 of 5."""
    text = (
        _odom(0, 100.0)
        + _flaser([1, 2, 3, 4], -1.0)
        + _flaser([1, 2, 3, 4], -1.0)
        + _flaser([1, 2, 3, 4], -1.0)
        + _odom(0, 110.0)
        + _odom(0, 120.0)
        + _odom(0, 130.0)
    )
    p = tmp_path / "f.log"
    p.write_text(text)
    run = read_carmen(p, sectors=4)
    assert run.meta["source"]["time_source"] == "odom"
    np.testing.assert_allclose(run.t, [102.5, 105.0, 107.5])


def test_no_return_value_rules():
    """The largest reading is the no-return value when it is at least 0.1% of the readings
    and at least 4 times the median; zero and negative readings do not count."""
    body = np.full(10_000, 2.0)
    frequent = np.concatenate([body, np.full(10, 50.0)])  # 0.0999...%: not enough
    assert math.isinf(no_return_value(frequent))
    enough = np.concatenate([body, np.full(11, 50.0)])
    assert no_return_value(enough) == 50.0
    near = np.concatenate([body, np.full(100, 7.9)])  # frequent but < 4 x median
    assert math.isinf(no_return_value(near))
    # zeros (no reading) do not pull the median down to make 7.9 "far"
    zeros = np.concatenate([body, np.zeros(20_000), np.full(100, 7.9)])
    assert math.isinf(no_return_value(zeros))


def test_check_increasing_refuses_repeats_and_names_the_element():
    with pytest.raises(InputError, match=r"2\.000000 s after 2\.000000 s") as info:
        check_increasing(np.array([1.0, 2.0, 2.0, 3.0]), "f", lambda i: f"row {i}")
    assert "row 2" in str(info.value)
    check_increasing(np.array([1.0, 2.0, 3.0]), "f", lambda i: f"row {i}")


def test_match_nearest_ties_and_tolerance():
    poses = np.array([0.0, 1.0, 2.0, 3.0])
    keep, idx = match_nearest(np.array([0.5, 1.4, 2.6, 3.05, 4.0]), poses, 0.5)
    # 0.5 is equally near 0 and 1: the earlier pose; 3.05 -> 3; 4.0 is 1 s away: dropped
    assert keep.tolist() == [0, 1, 2, 3] and idx.tolist() == [0, 1, 3, 3]
    keep, idx = match_nearest(np.array([0.25, 2.75]), poses, 0.25)  # exactly the tolerance
    assert keep.tolist() == [0, 1] and idx.tolist() == [0, 3]
    keep, idx = match_nearest(np.array([2.9, 3.2]), poses, 0.5)  # beyond the last pose
    assert idx.tolist() == [3, 3]
