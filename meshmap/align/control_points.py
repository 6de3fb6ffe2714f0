"""Control points X of the sensor map (paper, Fig. 4): Good Features to Track on its occupied cells.

Only occupied cells that border free space are offered to the detector: the walls as
the sensor saw them, not the inside of thick clutter blobs.
"""

from __future__ import annotations

import cv2
import numpy as np

from meshmap.align.config import PointsConfig
from meshmap.geometry import dilate


def control_points(occupied: np.ndarray, free: np.ndarray, min_distance: float, band: float,
                   cfg: PointsConfig) -> np.ndarray:
    """(K, 2) float points (x, y) in source px on occupied cells within ``band`` px of free space,
    at least ``min_distance`` px apart."""
    (r0, c0), (r1, c1) = _bounds(occupied, pad=int(round(band)) + cfg.block_size + 2)  # the rest is empty
    occupied, free = occupied[r0:r1, c0:c1], free[r0:r1, c0:c1]
    walls = (dilate(free, max(1, int(round(band)))) & occupied).astype(np.uint8) * 255
    if not walls.any():
        walls = occupied.astype(np.uint8) * 255
    corners = cv2.goodFeaturesToTrack(walls, maxCorners=cfg.max_points, qualityLevel=cfg.quality,
                                      minDistance=max(1.0, min_distance), mask=walls, blockSize=cfg.block_size)
    return np.zeros((0, 2)) if corners is None else corners.reshape(-1, 2).astype(float) + [c0, r0]


def _bounds(mask: np.ndarray, pad: int) -> tuple[tuple[int, int], tuple[int, int]]:
    """(row, col) corners of the mask's bounding box grown by ``pad``, within the image (end exclusive)."""
    rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    if not len(rows):
        return (0, 0), mask.shape
    return ((max(rows[0] - pad, 0), max(cols[0] - pad, 0)),
            (min(rows[-1] + pad + 1, mask.shape[0]), min(cols[-1] + pad + 1, mask.shape[1])))
