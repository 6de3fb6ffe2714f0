"""Small geometry shared by the stages: triangle normals, raster dilation."""

from __future__ import annotations

import cv2
import numpy as np


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (right-handed winding) and areas of triangles; degenerate faces get a zero normal.

    Returns
    -------
    normals : (F, 3) float
    areas : (F,) float, square metres.
    """
    tri = vertices[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    double_area = np.linalg.norm(cross, axis=1)
    normals = cross / np.where(double_area > 0, double_area, 1.0)[:, None]
    return normals, 0.5 * double_area


def dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    """Grow a boolean raster by a disk of ``radius`` cells (unchanged for radius <= 0)."""
    if radius <= 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)
