"""Test-wide settings: no test reads or writes the user's lostmetric folder.

With ``LOSTMETRIC_TEST_PROFILE=ci`` (what ``.ci/run`` sets) Hypothesis draws the same examples
on every run, so that a landing is judged by the code, not by the draw; elsewhere it draws anew
each run and keeps looking.
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True)
settings.load_profile(os.environ.get("LOSTMETRIC_TEST_PROFILE", "default"))


@pytest.fixture(autouse=True)
def _private_home(tmp_path_factory, monkeypatch):
    """``LOSTMETRIC_HOME`` in the session's temporary folder; a test may set its own."""
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path_factory.getbasetemp() / "lostmetric-home"))


@pytest.fixture(autouse=True)
def _no_warm_up(monkeypatch):
    """No background compiling when a test makes a dataset (its own tests turn it back on)."""
    monkeypatch.setenv("LOSTMETRIC_WARMUP", "0")
