"""Constant training signatures (a covered camera, a blank scan) make one class, and say so."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lostmetric.errors import InputWarning
from lostmetric.perception.plugins import make_module


@pytest.mark.parametrize("module", ["leader", "gcs"])
def test_constant_signatures_warn_and_make_one_class(module):
    X = np.full((40, 8), 3.5, dtype=np.float32)
    est = make_module(module, n_classes=5, random_state=0)
    with pytest.warns(InputWarning, match="all 40 training signatures are the same"):
        est.fit(X)
    assert np.unique(est.predict(X)).size == 1


@pytest.mark.parametrize("module", ["leader", "gcs"])
def test_one_differing_value_does_not_warn(module):
    X = np.full((40, 8), 3.5, dtype=np.float32)
    X[17, 3] = np.nextafter(X[17, 3], np.inf, dtype=X.dtype)
    est = make_module(module, n_classes=5, random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", InputWarning)
        est.fit(X)


def test_fcm_refuses_constant_signatures_saying_so():
    """Before, they reached the iteration and were refused as distances out of float range."""
    from lostmetric.errors import InputError

    X = np.full((40, 8), 3.5, dtype=np.float32)
    with pytest.raises(InputError, match="all 40 training signatures are the same"):
        make_module("fcm", n_classes=5, random_state=0).fit(X)
