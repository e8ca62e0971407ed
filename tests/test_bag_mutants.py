"""`read_bag` on ROS 2 bags written message by message: every raw encoding with its channel
order, rows padded beyond the image width, zero header stamps, frames dropped at the start, and
the exact place named by each refusal."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore

from lostmetric.errors import InputError
from lostmetric.sources.bag import read_bag

sys.path.insert(0, str(Path(__file__).parent))
from test_readers_bag import scene, write_bag  # noqa: E402

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
IMAGE = "sensor_msgs/msg/Image"
ODOM = "nav_msgs/msg/Odometry"


def _header(stamp: float):
    sec = int(stamp)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((stamp - sec) * 1e9))),
        frame_id="f",
    )


def _image(stamp: float, pixels: np.ndarray, encoding: str, step: int | None = None):
    """A raw image message of ``pixels`` (h, w, ch) with rows of ``step`` bytes (padded)."""
    h, w = pixels.shape[:2]
    rows = pixels.reshape(h, -1)
    step = rows.shape[1] if step is None else step
    padded = np.full((h, step), 77, np.uint8)
    padded[:, : rows.shape[1]] = rows
    return T[IMAGE](
        header=_header(stamp),
        height=h,
        width=w,
        encoding=encoding,
        is_bigendian=0,
        step=step,
        data=padded.reshape(-1),
    )


def _odom(stamp: float, x: float, y: float, quat=(0.0, 0.0, 0.0, 1.0)):
    q = T["geometry_msgs/msg/Quaternion"](x=quat[0], y=quat[1], z=quat[2], w=quat[3])
    p = T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
    pose = T["geometry_msgs/msg/PoseWithCovariance"](
        pose=T["geometry_msgs/msg/Pose"](position=p, orientation=q), covariance=np.zeros(36)
    )
    v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    twist = T["geometry_msgs/msg/TwistWithCovariance"](
        twist=T["geometry_msgs/msg/Twist"](linear=v, angular=v), covariance=np.zeros(36)
    )
    return T[ODOM](header=_header(stamp), child_frame_id="base", pose=pose, twist=twist)


def write(path: Path, messages: list[tuple[str, float, object]]) -> Path:
    """A ROS 2 bag of ``(topic, recording time in s, message)``; ``/camera*`` topics are
    images, the others odometry."""
    with Writer(path, version=9) as w:
        conns = {}
        for topic, _, _ in messages:
            if topic not in conns:
                kind = IMAGE if topic.startswith("/camera") else ODOM
                conns[topic] = (w.add_connection(topic, kind, typestore=STORE), kind)
        for topic, t, msg in sorted(messages, key=lambda m: m[1]):
            conn, kind = conns[topic]
            w.write(conn, int(round(t * 1e9)), STORE.serialize_cdr(msg, kind))
    return path


def _pixels(n: int, h: int = 4, w: int = 5, ch: int = 3, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (n, h, w, ch), dtype=np.uint8)


def _odoms(times, topic="/odom"):
    return [(topic, t, _odom(t, i, 2 * i)) for i, t in enumerate(times)]


@pytest.mark.parametrize(
    ("encoding", "ch", "to_rgb"),
    [
        ("rgb8", 3, lambda p: p),
        ("bgr8", 3, lambda p: p[..., ::-1]),
        ("rgba8", 4, lambda p: p[..., :3]),
        ("bgra8", 4, lambda p: p[..., 2::-1]),
        ("mono8", 1, lambda p: np.repeat(p, 3, axis=-1)),
        ("8UC1", 1, lambda p: np.repeat(p, 3, axis=-1)),
    ],
)
def test_raw_encodings_become_rgb(tmp_path, encoding, ch, to_rgb):
    pix = _pixels(2, ch=ch)
    msgs = [("/camera", 1.0 + i, _image(1.0 + i, pix[i], encoding)) for i in range(2)]
    run = read_bag(write(tmp_path / "b", msgs + _odoms([1.0, 2.0])))
    assert run.frames.shape == (2, 4, 5, 3) and run.frames.dtype == np.uint8
    np.testing.assert_array_equal(run.frames, to_rgb(pix))


def test_rows_padded_beyond_the_width_are_cut_at_the_width(tmp_path):
    pix = _pixels(2)
    msgs = [("/camera", 1.0 + i, _image(1.0 + i, pix[i], "rgb8", step=16)) for i in range(2)]
    run = read_bag(write(tmp_path / "b", msgs + _odoms([1.0, 2.0])))
    np.testing.assert_array_equal(run.frames, pix)


def test_a_step_shorter_than_a_row_is_refused(tmp_path):
    pix = _pixels(1, h=4, w=5)
    msg = _image(1.0, pix[0], "rgb8")
    msg.step = 14  # a row of 5 rgb8 pixels is 15 bytes
    with pytest.raises(InputError) as info:
        read_bag(write(tmp_path / "b", [("/camera", 1.0, msg), *_odoms([1.0])]))
    assert str(info.value) == (
        f"{tmp_path / 'b'}: frame 0 (/camera): truncated image: 60 bytes for 5x4 rgb8 (step 14)"
    )


def test_an_unsupported_encoding_is_named(tmp_path):
    msg = _image(1.0, _pixels(1, ch=2)[0], "16UC1")
    with pytest.raises(InputError) as info:
        read_bag(write(tmp_path / "b", [("/camera", 1.0, msg), *_odoms([1.0])]))
    assert str(info.value) == (
        f"{tmp_path / 'b'}: frame 0 (/camera): unsupported image encoding '16UC1' "
        "(8-bit rgb8/bgr8/rgba8/bgra8/mono8)"
    )


def test_a_zero_stamp_takes_the_recording_time(tmp_path):
    pix = _pixels(2)
    msgs = [
        ("/camera", 5.25, _image(0.0, pix[0], "rgb8")),
        ("/camera", 6.5, _image(6.5, pix[1], "rgb8")),
        ("/odom", 5.25, _odom(0.0, 1.0, 0.0)),
        ("/odom", 6.5, _odom(6.5, 2.0, 0.0)),
    ]
    run = read_bag(write(tmp_path / "b", msgs))
    np.testing.assert_allclose(run.t, [5.25, 6.5], atol=1e-9)
    np.testing.assert_allclose(run.odom[:, 0], [1.0, 2.0])


def test_frames_dropped_at_the_start_leave_the_later_frames(tmp_path):
    pix = _pixels(4)
    msgs = [("/camera", 1.0 + i, _image(1.0 + i, pix[i], "rgb8")) for i in range(4)]
    run = read_bag(write(tmp_path / "b", msgs + _odoms([3.0, 4.0])), tolerance=0.1)
    np.testing.assert_array_equal(run.frames, pix[2:])
    np.testing.assert_allclose(run.t, [3.0, 4.0])
    np.testing.assert_allclose(run.odom[:, :2], [[0, 0], [1, 2]])
    assert run.meta["source"]["dropped_frames"] == 2


def test_the_yaw_comes_from_the_quaternion(tmp_path):
    yaw = np.array([0.5, -2.5])
    msgs = [("/camera", 1.0 + i, _image(1.0 + i, _pixels(1)[0], "rgb8")) for i in range(2)]
    msgs += [
        ("/odom", 1.0 + i, _odom(1.0 + i, i, 0, (0.0, 0.0, np.sin(a / 2), np.cos(a / 2))))
        for i, a in enumerate(yaw)
    ]
    run = read_bag(write(tmp_path / "b", msgs))
    np.testing.assert_allclose(run.odom[:, 2], yaw, atol=1e-12)


def test_a_huge_quaternion_gives_its_yaw_without_overflow_warnings(tmp_path):
    """1e300 times a unit quaternion printed NumPy's overflow warnings and SciPy's gimbal lock."""
    import warnings

    yaw = 0.5
    q = tuple(1e300 * v for v in (0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)))
    msgs = [
        ("/camera", 1.0, _image(1.0, _pixels(1)[0], "rgb8")),
        ("/odom", 1.0, _odom(1.0, 0, 0, q)),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = read_bag(write(tmp_path / "b", msgs))
    np.testing.assert_allclose(run.odom[:, 2], [yaw], atol=1e-12)


def test_the_run_is_named_after_the_bag(tmp_path):
    frames, t_img, t_odom, poses = scene(2)
    ros1 = write_bag(tmp_path / "night", 1, frames, t_img, t_odom, poses)
    assert ros1.name == "night.bag" and read_bag(ros1).name == "night"
    ros2 = write_bag(tmp_path / "day", 2, frames, t_img, t_odom, poses)
    assert read_bag(ros2).name == "day"
    assert read_bag(ros2, name="given").name == "given"


def test_an_odometry_topic_without_messages_is_refused(tmp_path):
    path = tmp_path / "b"
    with Writer(path, version=9) as w:
        c = w.add_connection("/camera", IMAGE, typestore=STORE)
        w.add_connection("/odom", ODOM, typestore=STORE)
        w.write(c, 10**9, STORE.serialize_cdr(_image(1.0, _pixels(1)[0], "rgb8"), IMAGE))
    with pytest.raises(InputError) as info:
        read_bag(path)
    assert str(info.value) == f"{path}: no messages on odometry topic '/odom'"


def test_two_image_topics_must_be_chosen_between(tmp_path):
    pix = _pixels(2)
    msgs = [
        ("/camera", 1.0, _image(1.0, pix[0], "rgb8")),
        ("/camera2", 1.0, _image(1.0, pix[1], "rgb8")),
        *_odoms([1.0]),
    ]
    bag = write(tmp_path / "b", msgs)
    with pytest.raises(InputError, match=r"more than one image topic .*; name one\. Topics: "):
        read_bag(bag)
    np.testing.assert_array_equal(read_bag(bag, image_topic="/camera2").frames, pix[1:])


def test_the_first_bad_odometry_message_is_named(tmp_path):
    msgs = [("/camera", 1.0, _image(1.0, _pixels(1)[0], "rgb8"))]
    odoms = [_odom(1.0 + i / 10, 0, 0) for i in range(5)]
    odoms[1].pose.pose.position.x = np.nan
    odoms[3].pose.pose.position.y = np.nan
    msgs += [("/odom", 1.0 + i / 10, m) for i, m in enumerate(odoms)]
    with pytest.raises(InputError) as info:
        read_bag(write(tmp_path / "b", msgs))
    assert (
        str(info.value)
        == f"{tmp_path / 'b'}: odometry 1 (/odom): odometry pose is not finite (NaN)"
    )


def test_a_zero_quaternion_is_refused_with_its_message_number(tmp_path):
    msgs = [("/camera", 1.0, _image(1.0, _pixels(1)[0], "rgb8"))]
    msgs += [("/odom", 1.0, _odom(1.0, 0, 0)), ("/odom", 1.1, _odom(1.1, 0, 0, (0, 0, 0, 0)))]
    with pytest.raises(InputError) as info:
        read_bag(write(tmp_path / "b", msgs))
    assert str(info.value) == (
        f"{tmp_path / 'b'}: odometry 1 (/odom): odometry orientation quaternion is zero"
    )


def test_more_frames_than_the_bag_index_counts_are_all_kept(tmp_path):
    """The frame buffer is sized from the topic's message count and grows past it."""
    pix = _pixels(5)
    msgs = [("/camera", 1.0 + i, _image(1.0 + i, pix[i], "rgb8")) for i in range(5)]
    bag = write(tmp_path / "b", msgs + _odoms([1.0, 3.0, 5.0]))
    meta = bag / "metadata.yaml"
    text = meta.read_text()
    assert text.count("message_count: 5\n") == 1
    meta.write_text(text.replace("message_count: 5\n", "message_count: 1\n"))
    run = read_bag(bag, tolerance=1.0)
    np.testing.assert_array_equal(run.frames, pix)
    np.testing.assert_allclose(run.odom[:, 0], [0, 0, 1, 1, 2])
