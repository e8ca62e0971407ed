"""ROS 1 and ROS 2 bags written with rosbags' own writers and read back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from lostmetric.errors import InputError
from lostmetric.sources.bag import bag_topics, is_bag, read_bag
from lostmetric.sources.common import encode_png


def _msgs(store, kind: str):
    return {k: store.types[k] for k in store.types if k.split("/")[-1] == kind}


def write_bag(
    path: Path,
    ros: int,
    frames: np.ndarray,
    t_img: np.ndarray,
    t_odom: np.ndarray,
    poses: np.ndarray,
    *,
    compressed: bool = False,
    encoding: str = "rgb8",
    extra_topic: bool = False,
) -> Path:
    """Write a bag with an image topic ``/camera`` and an odometry topic ``/odom``.

    ``poses`` are (x, y, yaw) per odometry message; times are seconds.
    """
    if ros == 1:
        from rosbags.rosbag1 import Writer

        store = get_typestore(Stores.ROS1_NOETIC)
        path = path.with_suffix(".bag")
        writer = Writer(path)
        ser = store.serialize_ros1
    else:
        from rosbags.rosbag2 import Writer

        store = get_typestore(Stores.ROS2_HUMBLE)
        writer = Writer(path, version=9)
        ser = store.serialize_cdr
    T = store.types
    Time = T["builtin_interfaces/msg/Time"]
    Header = T["std_msgs/msg/Header"]

    def header(t: float):
        stamp = Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))
        if ros == 1:
            return Header(seq=0, stamp=stamp, frame_id="cam")
        return Header(stamp=stamp, frame_id="cam")

    img_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    odom_type = "nav_msgs/msg/Odometry"
    with writer:
        c_img = writer.add_connection("/camera", img_type, typestore=store)
        c_odom = writer.add_connection("/odom", odom_type, typestore=store)
        if extra_topic:
            c_x = writer.add_connection("/scan_count", "std_msgs/msg/Int32", typestore=store)
            writer.write(c_x, 1, ser(T["std_msgs/msg/Int32"](data=3), "std_msgs/msg/Int32"))
        events = [(t, 0, i) for i, t in enumerate(t_img)] + [
            (t, 1, i) for i, t in enumerate(t_odom)
        ]
        for t, which, i in sorted(events):
            ns = int(round(t * 1e9))
            if which == 0:
                f = frames[i]
                if compressed:
                    msg = T[img_type](
                        header=header(t), format="png", data=np.frombuffer(encode_png(f), np.uint8)
                    )
                else:
                    data = f[..., ::-1] if encoding == "bgr8" else f
                    msg = T[img_type](
                        header=header(t),
                        height=f.shape[0],
                        width=f.shape[1],
                        encoding=encoding,
                        is_bigendian=0,
                        step=f.shape[1] * 3,
                        data=np.ascontiguousarray(data).reshape(-1),
                    )
                writer.write(c_img, ns, ser(msg, img_type))
            else:
                x, y, yaw = poses[i]
                q = T["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2)
                )
                p = T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
                pose = T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](position=p, orientation=q),
                    covariance=np.zeros(36),
                )
                v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
                twist = T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=v, angular=v),
                    covariance=np.zeros(36),
                )
                msg = T[odom_type](header=header(t), child_frame_id="base", pose=pose, twist=twist)
                writer.write(c_odom, ns, ser(msg, odom_type))
    return path


def scene(n: int = 5, seed: int = 0):
    rng = np.random.default_rng(seed)
    frames = rng.integers(0, 256, (n, 24, 32, 3), dtype=np.uint8)
    t_img = 100.0 + np.arange(n) * 0.2
    t_odom = 100.0 + np.arange(4 * n) * 0.05 + 0.01
    poses = np.column_stack(
        [np.arange(4 * n) * 0.1, np.zeros(4 * n), np.linspace(-3.0, 3.0, 4 * n)]
    )
    return frames, t_img, t_odom, poses


@pytest.mark.parametrize("ros", [1, 2])
@pytest.mark.parametrize("compressed", [False, True])
def test_bag_round_trip(tmp_path, ros, compressed):
    frames, t_img, t_odom, poses = scene()
    bag = write_bag(tmp_path / "run", ros, frames, t_img, t_odom, poses, compressed=compressed)
    assert is_bag(bag)
    run = read_bag(bag)
    np.testing.assert_array_equal(run.frames, frames)
    np.testing.assert_allclose(run.t, t_img, atol=1e-9)
    # nearest odometry message: t_img[i] = 100 + 0.2 i is nearest to odom message 4 i (+0.01 s)
    np.testing.assert_allclose(run.odom, poses[::4], atol=1e-9)
    assert run.meta["source"]["image_topic"] == "/camera"
    topics = {t.topic: (t.msgtype, t.count) for t in bag_topics(bag)}
    img_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    assert topics == {"/camera": (img_type, 5), "/odom": ("nav_msgs/msg/Odometry", 20)}


def test_bgr_encoding(tmp_path):
    frames, t_img, t_odom, poses = scene(3)
    bag = write_bag(tmp_path / "b", 2, frames, t_img, t_odom, poses, encoding="bgr8")
    np.testing.assert_array_equal(read_bag(bag).frames, frames)


def test_missing_topic_lists_topics(tmp_path):
    frames, t_img, t_odom, poses = scene(2)
    bag = write_bag(tmp_path / "m", 1, frames, t_img, t_odom, poses)
    with pytest.raises(InputError, match=r"m\.bag.*no topic '/cam'.*/camera") as info:
        read_bag(bag, image_topic="/cam")
    assert "/odom (nav_msgs/msg/Odometry)" in str(info.value)
    with pytest.raises(InputError, match="not sensor_msgs"):
        read_bag(bag, image_topic="/odom")


def test_never_overlapping_timestamps(tmp_path):
    frames, t_img, t_odom, poses = scene(3)
    bag = write_bag(tmp_path / "o", 2, frames, t_img, t_odom + 500.0, poses)
    with pytest.raises(InputError, match="never come within"):
        read_bag(bag)


def test_frames_of_different_sizes(tmp_path):
    frames, t_img, t_odom, poses = scene(3)
    mixed = [frames[0], frames[1], frames[2][:10]]
    bag = write_bag(tmp_path / "s2", 2, mixed, t_img, t_odom, poses, compressed=True)
    with pytest.raises(InputError, match=r"s2: frame 2 \(/camera\): frame size 32x10"):
        read_bag(bag)


def test_nan_odometry(tmp_path):
    frames, t_img, t_odom, poses = scene(3)
    poses[5, 0] = np.nan
    bag = write_bag(tmp_path / "n", 1, frames, t_img, t_odom, poses)
    with pytest.raises(InputError, match=r"odometry 5 \(/odom\): odometry pose is not finite"):
        read_bag(bag)


def test_backwards_header_stamps(tmp_path):
    frames, t_img, t_odom, poses = scene(4)
    bag2 = tmp_path / "back2"
    _write_out_of_order(bag2, frames, t_img, t_odom, poses)
    with pytest.raises(InputError, match=r"frame 2 \(/camera\): timestamps go backwards"):
        read_bag(bag2)


def _write_out_of_order(path: Path, frames, t_img, t_odom, poses) -> None:
    """Recording times increase, but frame 2's header stamp is earlier than frame 1's."""
    stamped = t_img.copy()
    stamped[2] = stamped[1] - 0.05
    from rosbags.rosbag2 import Writer

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    with Writer(path, version=9) as w:
        c = w.add_connection("/camera", "sensor_msgs/msg/Image", typestore=store)
        o = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        for i, (tr, ts) in enumerate(zip(t_img, stamped, strict=True)):
            f = frames[i]
            h = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=int(ts), nanosec=int((ts % 1) * 1e9)),
                frame_id="c",
            )
            msg = T["sensor_msgs/msg/Image"](
                header=h,
                height=f.shape[0],
                width=f.shape[1],
                encoding="rgb8",
                is_bigendian=0,
                step=f.shape[1] * 3,
                data=f.reshape(-1),
            )
            w.write(c, int(tr * 1e9), store.serialize_cdr(msg, "sensor_msgs/msg/Image"))
        odom_bag = write_bag(path.with_name("odomsrc"), 2, frames, [], t_odom, poses)
        from rosbags.highlevel import AnyReader

        with AnyReader([odom_bag]) as r:
            for _, tr, raw in r.messages():
                w.write(o, tr, raw)


def test_truncated_raw_image(tmp_path):
    frames, t_img, t_odom, poses = scene(2)
    path = tmp_path / "trunc"
    from rosbags.rosbag2 import Writer

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    src = write_bag(tmp_path / "src", 2, frames, [], t_odom, poses)
    with Writer(path, version=9) as w:
        c = w.add_connection("/camera", "sensor_msgs/msg/Image", typestore=store)
        o = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        h = T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=100, nanosec=0), frame_id="c"
        )
        msg = T["sensor_msgs/msg/Image"](
            header=h,
            height=24,
            width=32,
            encoding="rgb8",
            is_bigendian=0,
            step=96,
            data=frames[0].reshape(-1)[:500],
        )
        w.write(c, 100 * 10**9, store.serialize_cdr(msg, "sensor_msgs/msg/Image"))
        from rosbags.highlevel import AnyReader

        with AnyReader([src]) as r:
            for _, tr, raw in r.messages():
                w.write(o, tr, raw)
    with pytest.raises(InputError, match=r"frame 0 \(/camera\): truncated image"):
        read_bag(path)


def test_not_a_bag(tmp_path):
    p = tmp_path / "x.bag"
    p.write_bytes(b"#ROSBAG V2.0\nrubbish")
    with pytest.raises(InputError, match="x.bag"):
        bag_topics(p)
    with pytest.raises(InputError, match="not found"):
        read_bag(tmp_path / "nothing.bag")


def test_frames_without_nearby_odometry_are_dropped(tmp_path):
    frames, t_img, t_odom, poses = scene(5)
    bag = write_bag(tmp_path / "d", 2, frames, t_img, t_odom[:9], poses[:9])  # to 100.41 s
    run = read_bag(bag, tolerance=0.02)
    np.testing.assert_array_equal(run.frames, frames[:3])  # 100.0, 100.2, 100.4
    assert run.meta["source"]["dropped_frames"] == 2
