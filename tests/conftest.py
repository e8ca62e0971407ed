"""Test-wide settings: no test reads or writes the user's lostmetric folder."""

import pytest


@pytest.fixture(autouse=True)
def _private_home(tmp_path_factory, monkeypatch):
    """``LOSTMETRIC_HOME`` in the session's temporary folder; a test may set its own."""
    monkeypatch.setenv("LOSTMETRIC_HOME", str(tmp_path_factory.getbasetemp() / "lostmetric-home"))


@pytest.fixture(autouse=True)
def _no_warm_up(monkeypatch):
    """No background compiling when a test makes a dataset (its own tests turn it back on)."""
    monkeypatch.setenv("LOSTMETRIC_WARMUP", "0")
