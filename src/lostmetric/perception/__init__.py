"""Perception space modules: classifiers that turn signatures into perception classes.

Every module is a scikit-learn clusterer with ``n_classes`` (the paper's N), ``random_state``,
``fit``, ``predict``, ``fit_predict``, ``labels_`` and ``cluster_centers_``.
"""

from lostmetric.perception.fcm import CentreCollapseWarning, FuzzyCMeans
from lostmetric.perception.gcs import GrowingCellStructures
from lostmetric.perception.kmeans import KMeansModule
from lostmetric.perception.leader import Leader
from lostmetric.perception.plugins import MODULES, make_module, resolve_module

__all__ = [
    "MODULES",
    "CentreCollapseWarning",
    "FuzzyCMeans",
    "GrowingCellStructures",
    "KMeansModule",
    "Leader",
    "make_module",
    "resolve_module",
]
