"""Camera runs from ROS 1 bags (``.bag`` files) and ROS 2 bags (folders), through rosbags.

No ROS install is needed. Frames come from an image topic (``sensor_msgs/Image`` with an 8-bit
``rgb8``, ``bgr8``, ``rgba8``, ``bgra8`` or ``mono8`` encoding, or ``sensor_msgs/CompressedImage``
holding PNG or JPEG) and poses from an odometry topic (``nav_msgs/Odometry``: x, y and the yaw of
the orientation quaternion). A message's time is its ``header.stamp``, or its recording time when
the stamp is zero. Each frame takes the odometry message nearest in time, within ``tolerance``
seconds; frames with none that near are dropped (counted in ``run.meta["source"]``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lostmetric.errors import InputError
from lostmetric.sources.common import check_increasing, decode_image, match_nearest
from lostmetric.sources.run import Run

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
ODOM_TYPES = ("nav_msgs/msg/Odometry",)
_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "8UC3": 3, "8UC1": 1}


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag: message type and message count."""

    topic: str
    msgtype: str
    count: int


def is_bag(path: str | os.PathLike) -> bool:
    """True for a ROS 1 ``.bag`` file or a ROS 2 bag folder (with ``metadata.yaml``)."""
    path = Path(path)
    return (path.is_file() and path.suffix == ".bag") or (path / "metadata.yaml").is_file()


def _reader(path: Path):
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    if not path.exists():
        raise InputError("file not found", path)
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except (AnyReaderError, OSError, ValueError, KeyError) as exc:
        raise InputError(f"not a readable ROS bag ({exc})", path) from exc
    return reader


def bag_topics(path: str | os.PathLike) -> list[TopicInfo]:
    """List the topics of a bag, sorted by name."""
    path = Path(path)
    reader = _reader(path)
    try:
        return sorted(
            (
                TopicInfo(t, info.msgtype or "", int(info.msgcount))
                for t, info in reader.topics.items()
            ),
            key=lambda x: x.topic,
        )
    finally:
        reader.close()


def _pick(
    topics: list[TopicInfo], wanted: str | None, types: tuple[str, ...], what: str, path: Path
) -> str:
    listing = ", ".join(f"{t.topic} ({t.msgtype})" for t in topics) or "none"
    if wanted is not None:
        match = [t for t in topics if t.topic == wanted]
        if not match:
            raise InputError(f"no topic {wanted!r} in the bag; topics: {listing}", path)
        if match[0].msgtype not in types:
            raise InputError(
                f"topic {wanted!r} is {match[0].msgtype}, not {' or '.join(types)}", path
            )
        return wanted
    cands = [t.topic for t in topics if t.msgtype in types]
    if len(cands) != 1:
        how = "no" if not cands else "more than one"
        raise InputError(
            f"{how} {what} topic ({' or '.join(types)}); name one. Topics: {listing}", path
        )
    return cands[0]


def _stamp(msg, logtime_ns: int) -> float:
    st = msg.header.stamp
    sec = getattr(st, "sec", 0) + getattr(st, "nanosec", 0) * 1e-9
    return sec if sec > 0 else logtime_ns * 1e-9


def _decode(msg, msgtype: str, path: Path, where: str) -> np.ndarray:
    if msgtype.endswith("CompressedImage"):
        return decode_image(bytes(msg.data), path, where)
    enc = msg.encoding
    ch = _CHANNELS.get(enc)
    if ch is None:
        raise InputError(
            f"unsupported image encoding {enc!r} (8-bit rgb8/bgr8/rgba8/bgra8/mono8)", path, where
        )
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < w * ch or data.size < h * step:
        raise InputError(
            f"truncated image: {data.size} bytes for {w}x{h} {enc} (step {step})", path, where
        )
    img = data[: h * step].reshape(h, step)[:, : w * ch].reshape(h, w, ch)
    if enc in ("bgr8", "bgra8"):
        img = img[..., 2::-1]
    elif ch == 1:
        img = np.repeat(img, 3, axis=2)
    return np.ascontiguousarray(img[..., :3])


def read_bag(
    path: str | os.PathLike,
    *,
    image_topic: str | None = None,
    odom_topic: str | None = None,
    tolerance: float = 0.05,
    name: str | None = None,
    progress=None,
) -> Run:
    """Read a camera run from a ROS 1 or ROS 2 bag.

    Parameters
    ----------
    path : path-like
        ``.bag`` file (ROS 1) or bag folder (ROS 2).
    image_topic, odom_topic : str, optional
        Topics to read; by default the bag's only image topic and only odometry topic.
    tolerance : float
        Largest image-to-odometry time difference accepted, in seconds.
    name : str, optional
        Run name; by default the bag's file or folder name without suffix.
    progress : callable, optional
        Called after each image message.
    """
    path = Path(path)
    from rosbags.highlevel import AnyReaderError

    reader = _reader(path)
    try:
        topics = [TopicInfo(t, i.msgtype or "", int(i.msgcount)) for t, i in reader.topics.items()]
        img_topic = _pick(topics, image_topic, IMAGE_TYPES, "image", path)
        od_topic = _pick(topics, odom_topic, ODOM_TYPES, "odometry", path)
        expected = max(1, next(t.count for t in topics if t.topic == img_topic))
        buf: np.ndarray | None = None  # frames, preallocated from the topic's message count
        n_img = 0
        frame_t: list[float] = []
        odom_t: list[float] = []
        odom: list[tuple[float, ...]] = []
        conns = [c for c in reader.connections if c.topic in (img_topic, od_topic)]
        for conn, logtime, raw in reader.messages(connections=conns):
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except AnyReaderError as exc:
                n = n_img if conn.topic == img_topic else len(odom)
                raise InputError(
                    f"message cannot be decoded ({exc})", path, f"{conn.topic} message {n}"
                ) from exc
            if conn.topic == img_topic:
                where = f"frame {n_img} ({img_topic})"
                img = _decode(msg, conn.msgtype, path, where)
                if buf is None:
                    buf = np.empty((expected, *img.shape), dtype=np.uint8)
                elif img.shape != buf.shape[1:]:
                    raise InputError(
                        f"frame size {img.shape[1]}x{img.shape[0]} differs from the first "
                        f"frame's {buf.shape[2]}x{buf.shape[1]}",
                        path,
                        where,
                    )
                if n_img == len(buf):
                    buf = np.concatenate([buf, np.empty_like(buf)])
                buf[n_img] = img
                n_img += 1
                frame_t.append(_stamp(msg, logtime))
                if progress is not None:
                    progress()
            else:
                p, q = msg.pose.pose.position, msg.pose.pose.orientation
                odom_t.append(_stamp(msg, logtime))
                odom.append((p.x, p.y, q.x, q.y, q.z, q.w))
    except (AnyReaderError, OSError) as exc:
        raise InputError(f"bag cannot be read ({exc})", path) from exc
    finally:
        reader.close()
    if buf is None:
        raise InputError(f"no messages on image topic {img_topic!r}", path)
    if not odom:
        raise InputError(f"no messages on odometry topic {od_topic!r}", path)
    frame_t_arr, odom_t_arr = np.asarray(frame_t), np.asarray(odom_t)
    check_increasing(frame_t_arr, path, lambda i: f"frame {i} ({img_topic})")
    check_increasing(odom_t_arr, path, lambda i: f"odometry {i} ({od_topic})")
    od = np.asarray(odom, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(od).all(axis=1))
    if bad.size:
        raise InputError(
            "odometry pose is not finite (NaN)", path, f"odometry {bad[0]} ({od_topic})"
        )
    scale = np.abs(od[:, 2:]).max(axis=1, keepdims=True)
    huge = scale[:, 0] > 1e150  # its norm would overflow: scale it first
    od[huge, 2:] /= scale[huge]
    zero = np.flatnonzero(np.linalg.norm(od[:, 2:], axis=1) < 1e-9)
    if zero.size:
        raise InputError(
            "odometry orientation quaternion is zero", path, f"odometry {zero[0]} ({od_topic})"
        )
    keep, idx = match_nearest(frame_t_arr, odom_t_arr, tolerance)
    if keep.size == 0:
        raise InputError(
            f"image timestamps ({frame_t_arr[0]:.3f}..{frame_t_arr[-1]:.3f} s) and odometry "
            f"timestamps ({odom_t_arr[0]:.3f}..{odom_t_arr[-1]:.3f} s) never come within "
            f"{tolerance} s",
            path,
        )
    frames = buf[:n_img] if keep.size == n_img else buf[keep]
    yaw = Rotation.from_quat(od[idx, 2:]).as_euler("ZYX")[:, 0]
    return Run(
        name=name or path.resolve().name.removesuffix(".bag"),
        t=frame_t_arr[keep],
        odom=np.column_stack([od[idx, 0], od[idx, 1], yaw]),
        frames=frames,
        kind="camera",
        meta={
            "source": {
                "reader": "bag",
                "path": path.name,
                "image_topic": img_topic,
                "odom_topic": od_topic,
                "dropped_frames": int(n_img - keep.size),
            }
        },
    )


read_run = read_bag  # the name every reader module offers
