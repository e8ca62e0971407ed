"""Image and time helpers shared by the source readers and the run format.

PNG/JPEG decoding with truncation checks, PNG encoding, reading frame files into one array,
and the timestamp checks and nearest-time matching that pair frames with poses.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import cv2
import numpy as np

from lostmetric.errors import InputError
from lostmetric.jsonfile import require_regular_file

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_PNG_END = b"IEND\xaeB`\x82"


def decode_image(data: bytes, source: str | os.PathLike, where: str | None = None) -> np.ndarray:
    """Decode PNG or JPEG bytes to an RGB uint8 (H, W, 3) array; raise `InputError` if bad.

    Truncated files are caught by their missing end marker (PNG ``IEND``, JPEG ``EOI``), since
    decoders may return a partly grey image for them without an error.
    """
    if data.startswith(_PNG_MAGIC):
        if not data.rstrip(b"\x00").endswith(_PNG_END):
            raise InputError("truncated PNG image (no IEND chunk at the end)", source, where)
    elif data.startswith(b"\xff\xd8"):
        if not data.rstrip(b"\x00").endswith(b"\xff\xd9"):
            raise InputError("truncated JPEG image (no end-of-image marker)", source, where)
    else:
        raise InputError("not a PNG or JPEG image", source, where)
    buf = np.frombuffer(data, dtype=np.uint8)
    img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    if img is None:
        raise InputError("the image could not be decoded", source, where)
    if data.startswith(_PNG_MAGIC) and len(data) > 24 and data[24] == 16:  # IHDR bit depth
        raw = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
        if raw is not None and raw.max() < 256:
            raise InputError(
                "a 16-bit PNG whose values all lie below 256 (8-bit data stored in 16 bits): it "
                "would read as black; save it as 8-bit",
                source,
                where,
            )
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def memory_limit() -> int:
    """Bytes of frames we decode into memory at most: 80% of the physical memory."""
    try:
        return int(0.8 * os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 * 2**30


def read_frames(
    files: Sequence[str | os.PathLike], progress: Callable[[], object] | None = None
) -> np.ndarray:
    """Read image files into one uint8 (n, H, W, 3) RGB array.

    Parameters
    ----------
    files : sequence of path-like
        PNG or JPEG files, in frame order.
    progress : callable, optional
        Called with no argument after each frame (for a progress bar).
    """
    frames: np.ndarray | None = None
    for i, f in enumerate(files):
        try:
            data = require_regular_file(f).read_bytes()
        except InputError as exc:
            raise InputError(exc.what, f, f"frame {i}") from None
        except OSError as exc:
            raise InputError(f"cannot read image ({exc.strerror})", f, f"frame {i}") from exc
        img = decode_image(data, f, f"frame {i}")
        if frames is None:
            need = len(files) * img.nbytes
            if need > memory_limit():
                raise InputError(
                    f"{len(files)} frames of {img.shape[1]}x{img.shape[0]} need "
                    f"{need / 2**30:.1f} GiB, more than {memory_limit() / 2**30:.1f} GiB "
                    "(80% of this machine's memory)",
                    Path(f).parent,
                )
            frames = np.empty((len(files), *img.shape), dtype=np.uint8)
        elif img.shape != frames.shape[1:]:
            raise InputError(
                f"frame size {img.shape[1]}x{img.shape[0]} differs from the first frame's "
                f"{frames.shape[2]}x{frames.shape[1]}",
                f,
                f"frame {i}",
            )
        frames[i] = img
        if progress is not None:
            progress()
    if frames is None:
        return np.empty((0, 0, 0, 3), dtype=np.uint8)
    return frames


def encode_png(
    frame: np.ndarray, source: str | os.PathLike | None = None, where: str | None = None
) -> bytes:
    """PNG bytes of an RGB uint8 (H, W, 3) frame; raise `InputError` if it cannot be encoded."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    if not ok:
        raise InputError("could not encode frame as PNG", source, where)
    return buf.tobytes()


def check_increasing(
    t: np.ndarray, source: str | os.PathLike | None, where: Callable[[int], str]
) -> None:
    """Raise `InputError` at the first timestamp (seconds) that does not increase.

    ``where(i)`` names element ``i`` in the message (for example ``lambda i: f"line {i + 2}"``).
    """
    t = np.asarray(t)
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise InputError(
            f"timestamps go backwards or repeat ({t[i]:.6f} s after {t[i - 1]:.6f} s)",
            source,
            where(i),
        )


def match_nearest(
    frame_t: np.ndarray, pose_t: np.ndarray, tolerance: float
) -> tuple[np.ndarray, np.ndarray]:
    """Match each frame time to the nearest pose time (both sorted, seconds).

    Returns
    -------
    keep : ndarray of int
        Indices of frames with a pose within ``tolerance`` seconds.
    pose_index : ndarray of int
        The matched pose of each kept frame.
    """
    j = np.clip(np.searchsorted(pose_t, frame_t), 1, max(len(pose_t) - 1, 1))
    if len(pose_t) == 1:
        near = np.zeros(len(frame_t), dtype=np.intp)
    else:
        near = np.where(np.abs(pose_t[j - 1] - frame_t) <= np.abs(pose_t[j] - frame_t), j - 1, j)
    ok = np.abs(pose_t[near] - frame_t) <= tolerance
    return np.flatnonzero(ok), near[ok]


def refuse_repeated(paths: Iterable[str | os.PathLike], why: str) -> None:
    """Refuse a file or folder given twice among ``paths`` (compared resolved, so ``p.csv`` and
    ``./p.csv`` are one); ``why`` says what it would do. Copies are distinct files."""
    seen: set[Path] = set()
    for name in paths:
        key = Path(name).expanduser().resolve()
        if key in seen:
            raise InputError(f"is given twice: {why}", name)
        seen.add(key)
