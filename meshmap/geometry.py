"""Small geometry shared by the mesh stages."""

from __future__ import annotations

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
