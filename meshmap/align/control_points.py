"""Control points X of the sensor map (paper, Fig. 4): Good Features to Track on its occupied cells."""

from __future__ import annotations

import cv2
import numpy as np

from meshmap.align.config import PointsConfig


def control_points(occupied: np.ndarray, min_distance: float, cfg: PointsConfig) -> np.ndarray:
    """(K, 2) float points (x, y) in source pixels, on occupied cells, at least ``min_distance`` px apart."""
    walls = occupied.astype(np.uint8) * 255
    corners = cv2.goodFeaturesToTrack(walls, maxCorners=cfg.max_points, qualityLevel=cfg.quality,
                                      minDistance=max(1.0, min_distance), mask=walls, blockSize=cfg.block_size)
    return np.zeros((0, 2)) if corners is None else corners.reshape(-1, 2).astype(float)
