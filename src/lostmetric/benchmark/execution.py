"""Run independent tasks on local processes (joblib loky) or a Dask distributed cluster.

Results are handed to ``on_result`` in the calling process as each task finishes, so the caller
can persist them at once; the order of completion differs between backends but every task's
result is a pure function of the task, so the collected results do not.
"""

from __future__ import annotations

import os
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

from lostmetric.errors import InputError, InputWarning
from lostmetric.progress import progress_bar

WORKER_IDLE_SECONDS = 10.0
"""Local workers exit after 10 s without a task (loky's default is 300 s)."""

PARENT_POLL_SECONDS = 0.5
"""A local worker checks this often that the main process lives, and exits if it was killed
(SIGKILL leaves no chance to stop workers; loky alone lets them idle for 40 s or more)."""

_watchdog: threading.Thread | None = None


def default_jobs() -> int:
    """Number of local worker processes: all cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def client_security(
    ca_file: str | os.PathLike | None = None,
    cert: str | os.PathLike | None = None,
    key: str | os.PathLike | None = None,
):
    """Dask ``Security`` of a client: the files given, else Dask's configuration.

    Parameters
    ----------
    ca_file, cert, key : path-like, optional
        PEM files: the certificate authority that signed the scheduler's certificate, this
        client's certificate and its private key. Missing ones come from Dask's configuration
        (``distributed.comm.tls.ca-file``, ``.client.cert``, ``.client.key``).
    """
    from distributed.security import Security

    given = {"tls_ca_file": ca_file, "tls_client_cert": cert, "tls_client_key": key}
    kwargs = {k: os.fspath(v) for k, v in given.items() if v is not None}
    try:
        return Security(**kwargs) if kwargs else Security()
    except (OSError, ValueError) as exc:
        raise InputError(f"unusable TLS settings ({exc})") from None


def _loopback(address: str) -> bool:
    host = address.split("://", 1)[1].rsplit(":", 1)[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.")


def connect(address: str, timeout: float = 5.0, security=None):
    """Connect a Dask ``Client`` to ``address``; an unreachable scheduler raises ``InputError``.

    ``tls://`` needs a certificate authority (``security``, or Dask's configuration); a plain
    ``tcp://`` scheduler off this machine draws an `InputWarning`: anyone who can reach it can
    run code on its workers and on this client.
    """
    from distributed import Client

    if not address.startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://", "ucx://")):
        raise InputError(
            f"scheduler address {address!r} must look like tls://HOST:PORT (or tcp://HOST:PORT)"
        )
    security = client_security() if security is None else security
    if address.startswith("tls://") and not security.tls_ca_file:
        raise InputError(
            f"{address}: tls:// needs the scheduler's certificate authority "
            "(--tls-ca-file, or Dask's distributed.comm.tls.ca-file)"
        )
    if address.startswith("tcp://") and not _loopback(address):
        warnings.warn(
            f"{address} is plain tcp://: tasks travel unencrypted and anyone who can reach the "
            "scheduler can run code; use tls:// with certificates",
            InputWarning,
            stacklevel=2,
        )
    try:
        return Client(address, timeout=timeout, set_as_default=False, security=security)
    except (OSError, TimeoutError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"cannot reach Dask scheduler at {address} ({reason[:160]})") from None


def run_tasks(
    fn: Callable[[Any], Any],
    tasks: Sequence[Any],
    *,
    keys: Sequence[str] | None = None,
    on_result: Callable[[Any], None] | None = None,
    scheduler: str | Any | None = None,
    n_jobs: int | None = None,
    progress: bool = False,
    description: str = "configurations",
) -> list[Any]:
    """Run ``fn`` over ``tasks`` and return the results in task order.

    Parameters
    ----------
    fn : callable
        A module-level (picklable) function of one task.
    tasks : sequence
        Picklable task objects.
    keys : sequence of str, optional
        Unique names of the tasks (Dask task keys); default their positions.
    on_result : callable, optional
        Called in this process with each result as soon as it arrives.
    scheduler : str or distributed.Client, optional
        ``tcp://HOST:PORT`` of a Dask scheduler (or a connected client); ``None`` runs locally.
    n_jobs : int, optional
        Local processes; default all cores. ``1`` runs in this process.
    progress : bool
        Show a rich progress bar with the estimated time left.
    """
    tasks = list(tasks)
    keys = [str(i) for i in range(len(tasks))] if keys is None else list(keys)
    results: list[Any] = [None] * len(tasks)
    with progress_bar(description, len(tasks), progress) as advance:
        for i, result in _iterate(fn, tasks, keys, scheduler, n_jobs):
            results[i] = result
            if on_result is not None:
                on_result(result)
            advance()
    return results


def _iterate(fn, tasks, keys, scheduler, n_jobs) -> Iterable[tuple[int, Any]]:
    if not tasks:
        return iter(())
    if scheduler is not None:
        return _iterate_dask(fn, tasks, keys, scheduler)
    jobs = default_jobs() if n_jobs is None else int(n_jobs)
    if jobs == 1 or len(tasks) == 1:
        return (_indexed(fn, i, t) for i, t in enumerate(tasks))
    return _iterate_loky(fn, tasks, jobs)


def _indexed(fn, i, task):
    """``(i, fn(task))``, with BLAS and OpenMP on one thread on every backend.

    The sums of a multi-threaded BLAS depend on its thread count (Fuzzy C-Means' centres do
    on more than 896 samples), and loky gives each of its workers ``cores // workers`` threads
    while this process has all: one thread everywhere makes a task's numbers the same on any
    backend and any number of workers.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        return i, fn(task)


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL_SECONDS)
        if os.getppid() != parent:
            os._exit(1)


def watch_parent(parent: int) -> None:
    """Worker initializer: exit this worker as soon as its main process ``parent`` dies.

    A worker whose main process died while it was starting has been handed to another parent
    already: it exits at once (without a watchdog it stayed until something else ended it).
    """
    global _watchdog
    if os.getppid() != parent:
        os._exit(1)
    if _watchdog is None:
        _watchdog = threading.Thread(target=_watch_parent, args=(parent,), daemon=True)
        _watchdog.start()


def _iterate_loky(fn, tasks, jobs) -> Iterator[tuple[int, Any]]:
    from joblib import Parallel, delayed, parallel_config

    with parallel_config(
        backend="loky",
        idle_worker_timeout=WORKER_IDLE_SECONDS,
        initializer=watch_parent,
        initargs=(os.getpid(),),
    ):
        parallel = Parallel(n_jobs=jobs, return_as="generator_unordered")
        yield from parallel(delayed(_indexed)(fn, i, t) for i, t in enumerate(tasks))


def _iterate_dask(fn, tasks, keys, scheduler) -> Iterator[tuple[int, Any]]:
    from distributed import as_completed

    own = isinstance(scheduler, str)
    client = connect(scheduler) if own else scheduler
    try:
        with client.as_current():
            names = [f"lostmetric-{k}" for k in keys]
            futures = [
                client.submit(_indexed, fn, i, t, key=name, pure=False)
                for i, (t, name) in enumerate(zip(tasks, names, strict=True))
            ]
            try:
                for future in as_completed(futures):
                    yield future.result()
            finally:
                pending = [f for f in futures if not f.done()]
                if pending:
                    client.cancel(pending)
    finally:
        if own:
            client.close()
