"""Small geometry shared by the stages: triangle normals, per-face corner reductions, raster dilation."""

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
    v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
    a, b = v1 - v0, v2 - v0
    cross = np.empty_like(a)  # np.cross, written out: several times faster on (F, 3)
    cross[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    cross[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    cross[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    double_area = np.sqrt(np.einsum("ij,ij->i", cross, cross))
    normals = cross / np.where(double_area > 0, double_area, 1.0)[:, None]
    return normals, 0.5 * double_area


def transform(points: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``points @ matrix.T`` for (N, 3) points and a (3, 3) matrix, by einsum, not BLAS.

    OpenBLAS hands a tall (N, 3) x (3, 3) product to all its threads, which
    stall on a shared machine (0.6 s instead of 0.07 s for 1.7 M rows).
    """
    return np.einsum("ij,kj->ik", points, matrix)


def corners(values: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``values[faces]``: the (F, 3, ...) corner values of each face, gathered by ``np.take``.

    ``np.take`` gathers rows about twice as fast as fancy indexing (0.05 s
    instead of 0.1 s for the corners of 1.7 M faces).
    """
    return np.take(values, faces, axis=0)


def corner_range(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest of each face's three corner values, ``values`` (F, 3, ...).

    Three element-wise minima: a reduction along a length-3 axis is several
    times slower in numpy.
    """
    a, b, c = values[:, 0], values[:, 1], values[:, 2]
    return np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)


def corner_mean(values: np.ndarray) -> np.ndarray:
    """Mean of each face's three corner values (centroids of ``vertices[faces]``)."""
    return (values[:, 0] + values[:, 1] + values[:, 2]) / 3.0


def dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    """Grow a boolean raster by a disk of ``radius`` cells (unchanged for radius <= 0)."""
    if radius <= 0:
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


def bounding_box(mask: np.ndarray, margin: int = 0) -> tuple[slice, slice]:
    """(rows, cols) slices of the box around the mask's True cells grown by ``margin`` cells, cut at the
    image's edge; empty for an empty mask (with no margin)."""
    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(mask, np.uint8))
    return slice(max(y - margin, 0), y + h + margin), slice(max(x - margin, 0), x + w + margin)
