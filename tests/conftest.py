"""Test-wide settings: no test reads or writes the user's lostmetric folder.

With ``LOSTMETRIC_TEST_PROFILE=ci`` (what ``.ci/run`` sets) Hypothesis draws the same examples
on every run, so that a landing is judged by the code, not by the draw; elsewhere it draws anew
each run and keeps looking.

Each test process, and every process it starts, may allocate at most
``LOSTMETRIC_TEST_MEMORY_GIB`` GiB of data (default 12; 0 lifts the cap), so that a runaway
search fails its test with a MemoryError instead of taking the machine's memory until the kernel
kills the run. The cap is ``RLIMIT_DATA`` (writable private memory), not ``RLIMIT_AS``: address
space that is only reserved, as Chromium reserves terabytes of it, does not count.
"""

import os
import resource

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True)
settings.load_profile(os.environ.get("LOSTMETRIC_TEST_PROFILE", "default"))


def pytest_configure(config):
    gib = float(os.environ.get("LOSTMETRIC_TEST_MEMORY_GIB", "12"))
    if gib <= 0:
        return
    cap = int(gib * 2**30)
    soft, hard = resource.getrlimit(resource.RLIMIT_DATA)
    if soft == resource.RLIM_INFINITY or soft > cap:
        resource.setrlimit(resource.RLIMIT_DATA, (cap, hard))


@pytest.fixture(autouse=True)
def _private_home(tmp_path_factory, monkeypatch):
    """``LOSTMETRIC_HOME`` in the session's temporary folder; a test may set its own."""
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path_factory.getbasetemp() / "lostmetric-home"))


@pytest.fixture(autouse=True)
def _no_warm_up(monkeypatch):
    """No background compiling when a test makes a dataset (its own tests turn it back on)."""
    monkeypatch.setenv("LOSTMETRIC_WARMUP", "0")
