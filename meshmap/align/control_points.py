"""Control points X of the sensor map (paper, Fig. 4): Good Features to Track on its occupied cells.

Only occupied cells that border free space are offered to the detector: the walls as
the sensor saw them, not the inside of thick clutter blobs.
"""

from __future__ import annotations

import cv2
import numpy as np

from meshmap.align.config import PointsConfig
from meshmap.geometry import bounding_box, dilate


def control_points(occupied: np.ndarray, free: np.ndarray, min_distance: float, band: float,
                   cfg: PointsConfig) -> np.ndarray:
    """(K, 2) float points (x, y) in source px on occupied cells within ``band`` px of free space,
    at least ``min_distance`` px apart."""
    rows, cols = bounding_box(occupied, margin=int(round(band)) + cfg.block_size + 2)  # the rest is empty
    occupied, free = occupied[rows, cols], free[rows, cols]
    walls = (dilate(free, max(1, int(round(band)))) & occupied).astype(np.uint8) * 255
    if not walls.any():
        walls = occupied.astype(np.uint8) * 255
    corners = cv2.goodFeaturesToTrack(walls, maxCorners=cfg.max_points, qualityLevel=cfg.quality,
                                      minDistance=max(1.0, min_distance), mask=walls, blockSize=cfg.block_size)
    return np.zeros((0, 2)) if corners is None else corners.reshape(-1, 2).astype(float) + [cols.start, rows.start]

