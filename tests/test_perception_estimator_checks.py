"""scikit-learn's estimator contract for every perception module."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.cluster import AgglomerativeClustering
from sklearn.datasets import make_blobs
from sklearn.utils.estimator_checks import parametrize_with_checks

from lostmetric.perception import MODULES
from lostmetric.perception.plugins import NearestCentroidPredictor

# check_clustering fits 3 blobs and sets only a parameter called n_clusters, so the modules
# are checked with n_classes=3 (the default of 8 would split the blobs).
ESTIMATORS = [cls(n_classes=3, random_state=0) for cls in MODULES.values()] + [
    NearestCentroidPredictor(AgglomerativeClustering(n_clusters=3)),
    MODULES["kmeans"](n_classes=3, random_state=0, algorithm="macqueen"),
]

# No check is expected to fail: every module passes all of them, so none is declared.


@parametrize_with_checks(ESTIMATORS)
def test_sklearn_contract(estimator, check):
    check(estimator)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_predict_takes_any_real_dtype_whatever_the_fit_had(name):
    X, _ = make_blobs(300, n_features=16, centers=4, random_state=0)
    for fit_dtype in (np.float32, np.float64):
        est = MODULES[name](n_classes=4, random_state=0).fit(X.astype(fit_dtype))
        same = est.predict(X.astype(fit_dtype))
        for other in (X.astype(np.float32), X, X.astype(fit_dtype).tolist()):
            np.testing.assert_array_equal(est.predict(other), same)
