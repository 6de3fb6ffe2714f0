"""Viewpoints for ray casting: a pseudo trajectory along the medial axis of the scanned floor.

A scanner walked through the rooms it scanned; the middle of the scanned floor
is where it most likely was, and from there every scanned wall is in view.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from skimage.morphology import medial_axis


def scanned_floor(floor_cells: np.ndarray, close_cells: int, min_area_cells: int) -> np.ndarray:
    """Clean a raster of floor cells: close small gaps and holes, drop small islands."""
    disk = _disk(close_cells)
    floor = ndimage.binary_closing(np.pad(floor_cells, close_cells), disk)[close_cells:-close_cells or None,
                                                                            close_cells:-close_cells or None]
    labels, n = ndimage.label(floor)
    if n == 0:
        return floor
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return sizes[labels] >= min_area_cells


def medial_axis_viewpoints(walkable: np.ndarray, clearance_cells: float, spacing_cells: float) -> np.ndarray:
    """Points on the medial axis of ``walkable``, about ``spacing_cells`` apart.

    Points closer than ``clearance_cells`` to the edge are skipped, except that
    every walkable region keeps at least its most central point.

    Returns
    -------
    (N, 2) float
        Pixel points (x, y) = (col, row).
    """
    # seeded: medial_axis breaks ties at random, from a new OS-seeded generator on every call by default,
    # so the same mesh gave maps a cell or two apart (and a batch's results differed from a serial run's)
    skeleton, distance = medial_axis(walkable, return_distance=True, rng=0)
    rows, cols = np.nonzero(skeleton & (distance >= clearance_cells))
    # keep the most central skeleton cell in each spacing x spacing block
    order = np.argsort(-distance[rows, cols], kind="stable")
    rows, cols = rows[order], cols[order]
    block = (rows // spacing_cells).astype(np.int64) * (walkable.shape[1] + 1) + (cols // spacing_cells).astype(np.int64)
    _, first = np.unique(block, return_index=True)
    points = [np.stack([cols[first], rows[first]], axis=1)]
    labels, n = ndimage.label(walkable)
    if n:
        centres = ndimage.maximum_position(distance, labels, index=np.arange(1, n + 1))
        points.append(np.array([(c, r) for r, c in centres]))
    return np.unique(np.concatenate(points), axis=0).astype(float)


def _disk(radius: int) -> np.ndarray:
    r = max(int(radius), 1)
    y, x = np.ogrid[-r:r + 1, -r:r + 1]
    return x * x + y * y <= r * r
