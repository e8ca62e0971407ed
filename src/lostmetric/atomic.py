"""Atomic file output: write to a temporary sibling, then rename over the target."""

from __future__ import annotations

import contextlib
import glob
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from lostmetric.errors import InputError


def _umask() -> int:
    """The process umask, read from ``/proc`` where it can be: setting it to read it would
    leave it at 0 for a moment, for every thread."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync(path: Path) -> None:
    """Flush ``path`` (a file, or a folder's entries) to disk, where the system allows it."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _fsync_tree(root: Path) -> None:
    """Flush every file under ``root``, then each folder's entries, deepest first."""
    for folder, _, files in os.walk(root, topdown=False):
        for name in files:
            _fsync(Path(folder, name))
        _fsync(Path(folder))


def _blame_target(exc: BaseException, prefix: Path, target: Path) -> None:
    """Name ``target``, not our temporary file or folder (``prefix``...), in an ``OSError``;
    one that names no file (a write to a full disk) is given ``target``'s name."""
    if not isinstance(exc, OSError):
        return
    if exc.filename is None:
        exc.filename = os.fspath(target)
        return
    for attr in ("filename", "filename2"):
        name = getattr(exc, attr, None)
        if isinstance(name, str | bytes | os.PathLike) and os.fsdecode(name).startswith(
            os.fspath(prefix)
        ):
            setattr(exc, attr, os.fspath(target))


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path next to ``target``; on success rename it to ``target``.

    On an exception the temporary file is removed and ``target`` is left untouched. The file is
    flushed to disk before the rename and the folder after it, so a power cut leaves the old file
    or the whole new one, not an empty one under the target's name.
    ``suffix`` keeps an extension that writers such as matplotlib or NumPy look at.
    """
    target = Path(target)
    prefix = target.parent / f".{target.name}."
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(
            prefix=prefix.name, suffix=suffix or target.suffix, dir=target.parent
        )
    except OSError as exc:
        _blame_target(exc, prefix, target)
        raise
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        try:  # an existing file keeps its mode, as when it is written over in place
            mode = stat.S_IMODE(os.stat(target).st_mode)
        except OSError:
            mode = 0o666 & ~_umask()
        os.chmod(tmp_path, mode)
        _fsync(tmp_path)
        os.replace(tmp_path, target)
        _fsync(target.parent)
    except BaseException as exc:
        tmp_path.unlink(missing_ok=True)
        _blame_target(exc, prefix, target)
        raise


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def sweep_stale(target: str | os.PathLike) -> None:
    """Remove what a killed `atomic_dir` of ``target`` left: its temporary folder, and put back
    the previous ``target`` if the kill came between the two renames."""
    target = Path(target)
    if not target.parent.is_dir():
        return
    for leftover in target.parent.glob(f".{glob.escape(target.name)}.*-*"):
        kind, _, rest = leftover.name[len(target.name) + 2 :].partition("-")
        pid = rest.split("-")[0]
        if kind not in ("tmp", "old") or not pid.isdigit() or _pid_alive(int(pid)):
            continue
        if kind == "old" and not target.exists():
            os.replace(leftover, target)
        else:
            shutil.rmtree(leftover, ignore_errors=True)


def check_dir_target(
    target: str | os.PathLike,
    markers: tuple[str, ...] = (),
    ours: Callable[[Path], bool] | None = None,
) -> None:
    """Refuse (`InputError`) to replace ``target`` unless it is missing, an empty folder, or a
    folder holding one of ``markers`` (a folder we wrote before): never a file, never a folder
    of someone else's files. With ``ours`` (does a top-level entry look like one we write?), a
    marked folder that also holds other entries is refused too: replacing it would delete them.
    """
    target = Path(target)
    if not target.exists() and not target.is_symlink():
        return
    if not target.is_dir() or target.is_symlink():
        raise InputError("exists and is not a folder; will not replace it with one", target)
    if any(target.iterdir()) and not any((target / m).exists() for m in markers):
        raise InputError(
            f"folder is not empty and holds no {' or '.join(markers) or 'output of ours'}; "
            "will not replace it (name a new folder)",
            target,
        )
    if ours is not None:
        foreign = sorted(e.name for e in target.iterdir() if not ours(e))
        if foreign:
            more = f" and {len(foreign) - 1} more" if len(foreign) > 1 else ""
            raise InputError(
                f"holds {foreign[0]!r}{more}, which lostmetric does not write there; will not "
                "replace the folder and delete them (move them out, or name a new folder)",
                target,
            )


@contextlib.contextmanager
def atomic_dir(
    target: str | os.PathLike,
    markers: tuple[str, ...] = (),
    ours: Callable[[Path], bool] | None = None,
) -> Iterator[Path]:
    """Yield a temporary directory next to ``target``; on success it replaces ``target``.

    ``target`` must be missing, empty, or hold one of ``markers`` and, with ``ours``, nothing
    else (see `check_dir_target`).
    A killed run leaves the old ``target`` or the new one; its leftovers are swept next time.
    Every file and folder of the new one is flushed to disk before the rename, and the parent
    folder after it, as in `atomic_path`.
    """
    target = Path(target)
    check_dir_target(target, markers, ours)
    prefix = target.parent / f".{target.name}."
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        sweep_stale(target)
        tmp = Path(tempfile.mkdtemp(prefix=f"{prefix.name}tmp-{os.getpid()}-", dir=target.parent))
    except OSError as exc:
        _blame_target(exc, prefix, target)
        raise
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        _fsync_tree(tmp)
        if target.exists():
            old = target.with_name(f".{target.name}.old-{os.getpid()}")
            os.replace(target, old)
            os.replace(tmp, target)
            _fsync(target.parent)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, target)
            _fsync(target.parent)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        _blame_target(exc, prefix, target)
        raise


def write_text(target: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``target`` atomically (UTF-8)."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
