"""Plot rasters of an inference map: each grid cell's area, and the areas' outlines."""

from __future__ import annotations

import cv2
import numpy as np

from lostmetric.arrays import unique_ints
from lostmetric.inference_map.grid import _owners_on_grid


def area_raster(
    xy: np.ndarray,
    location_area: np.ndarray,
    growth_radius: float,
    cell_size: float | None = None,
    max_cells: int = 4_000_000,
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """The area index of each grid cell (-1 outside every region), for plots.

    Parameters
    ----------
    xy : numpy.ndarray of shape (n, 2)
        Locations, metres.
    location_area : numpy.ndarray of shape (n,)
        Area index of each location.
    growth_radius : float
        Metres.
    cell_size : float, optional
        Cell side in metres (default ``growth_radius / 25``), coarsened to at most
        ``max_cells`` cells.
    max_cells : int

    Returns
    -------
    grid : numpy.ndarray of shape (rows, cols)
        Row 0 is the smallest y.
    extent : tuple
        ``(xmin, xmax, ymin, ymax)`` in metres, as matplotlib's ``imshow`` takes it.
    """
    c = cell_size or growth_radius / 25
    lo = xy.min(axis=0) - growth_radius
    hi = xy.max(axis=0) + growth_radius
    shape = np.maximum(np.ceil((hi - lo) / c).astype(int), 1)
    if shape[0] * shape[1] > max_cells:
        c = float(np.sqrt((hi - lo).prod() / max_cells)) * 1.001
        shape = np.maximum(np.ceil((hi - lo) / c).astype(int), 1)
        while shape[0] * shape[1] > max_cells:  # each side's ceil can add a row or column
            c *= 1.001
            shape = np.maximum(np.ceil((hi - lo) / c).astype(int), 1)
    owner = _owners_on_grid(xy, growth_radius, lo, c, (0, shape[0]), (0, shape[1]))
    grid = np.where(owner >= 0, location_area[np.maximum(owner, 0)], -1)
    return grid, (lo[0], lo[0] + shape[0] * c, lo[1], lo[1] + shape[1] * c)


def area_outlines(
    grid: np.ndarray, extent: tuple[float, float, float, float], n_areas: int
) -> list[list[np.ndarray]]:
    """Each area's outline on a raster (``area_raster``): closed polygons (k, 2) in metres."""
    x0, x1, y0, y1 = extent
    sx = (x1 - x0) / grid.shape[1]
    sy = (y1 - y0) / grid.shape[0]
    result: list[list[np.ndarray]] = [[] for _ in range(n_areas)]
    for a in unique_ints(grid[grid >= 0]).tolist():
        mask = (grid == a).astype(np.uint8)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        for cnt in contours:
            pts = cnt.reshape(-1, 2).astype(float)
            result[a].append(
                np.column_stack([x0 + (pts[:, 0] + 0.5) * sx, y0 + (pts[:, 1] + 0.5) * sy])
            )
    return result
