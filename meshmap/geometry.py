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


def squared_distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, M) squared distances between 2D points ``a`` (N, 2) and ``b`` (M, 2): the axes' squares added, as
    ``((a[:, None] - b[None]) ** 2).sum(-1)`` adds them to the bit, but without numpy's reduction over an axis of
    two, which takes 20 times as long."""
    return (a[:, None, 0] - b[None, :, 0]) ** 2 + (a[:, None, 1] - b[None, :, 1]) ** 2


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


def pieces_of(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The 8-connected pieces of ``mask``: each pixel's piece (0 off the mask), each piece's size, the longer
    side of its bounding box in px (infinite for 0, which is no piece), and its pixel count."""
    _, comp, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8), connectivity=8)
    size = np.maximum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]).astype(float)
    size[0] = np.inf
    return comp, size, stats[:, cv2.CC_STAT_AREA]


def specks(mask: np.ndarray, extent: float) -> np.ndarray:
    """The cells of the 8-connected pieces of ``mask`` (bool) spanning less than ``extent`` cells along both axes."""
    out = np.zeros(mask.shape, bool)
    if mask.any():  # the pieces within the box around them (a scan fills a part of its map: HIH's a sixteenth)
        rows, cols = bounding_box(mask)
        comp, size, _ = pieces_of(np.ascontiguousarray(mask[rows, cols]))
        out[rows, cols] = (size < extent)[comp]
    return out


def centroid(mask: np.ndarray) -> np.ndarray:
    """The mean (x, y) of a boolean raster's True cells, by its image moments: the cells' exact sums over their
    count, as ``np.argwhere(mask).mean(0)[::-1]`` gives, in half the time."""
    m = cv2.moments(np.ascontiguousarray(mask).view(np.uint8), binaryImage=True)
    return np.array([m["m10"], m["m01"]]) / m["m00"]


def bounding_box(mask: np.ndarray, margin: int = 0) -> tuple[slice, slice]:
    """(rows, cols) slices of the box around the mask's True cells grown by ``margin`` cells, cut at the
    image's edge; empty for an empty mask (with no margin)."""
    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(mask, np.uint8))
    return slice(max(y - margin, 0), y + h + margin), slice(max(x - margin, 0), x + w + margin)


def smooth_1d(values: np.ndarray, sigma: float, mode: str = "nearest") -> np.ndarray:
    """A 1-D array (a histogram) smoothed by a Gaussian of ``sigma`` samples, truncated at 4 sigma, beyond its
    ends ``mode`` ``"nearest"`` (the end values repeated) or ``"wrap"`` (periodic): scipy.ndimage's
    gaussian_filter1d to the bit (its kernel, its symmetric sum's order) without importing scipy, which
    costs the alignment command a third of its second."""
    radius = int(4.0 * sigma + 0.5)
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 / (sigma * sigma) * x ** 2)
    kernel = kernel / kernel.sum()
    values = np.asarray(values, float)
    padded = np.pad(values, radius, mode="edge" if mode == "nearest" else mode)
    n = len(values)
    out = padded[radius:radius + n] * kernel[radius]
    for j in range(radius, 0, -1):  # the outermost pair first, as scipy's correlate1d adds them
        out += (padded[radius - j:radius - j + n] + padded[radius + j:radius + j + n]) * kernel[radius - j]
    return out


def _zhang_suen_table() -> np.ndarray:
    """Per 8-neighbourhood code (weights 1, 2, ..., 128 on the NW, N, NE, E, SE, S, SW, W neighbours): 1 if
    Zhang and Suen's first sub-iteration deletes the centre, 2 if the second does, 3 if both."""
    nw, n, ne, e, se, s, sw, w = (np.arange(256)[None, :] >> np.arange(8)[:, None]) & 1
    ring = np.stack([n, ne, e, se, s, sw, w, nw])  # P2 ... P9, clockwise from north
    count = ring.sum(0)
    crossings = ((ring == 0) & (np.roll(ring, -1, axis=0) == 1)).sum(0)  # 0 -> 1 around the ring
    thin = (count >= 2) & (count <= 6) & (crossings == 1)
    first = thin & (n * e * s == 0) & (e * s * w == 0)
    second = thin & (n * e * w == 0) & (n * s * w == 0)
    return (first + 2 * second).astype(np.uint8)


_ZHANG_SUEN = _zhang_suen_table()


def skeletonize(mask: np.ndarray) -> np.ndarray:
    """The one-pixel-wide skeleton of a boolean raster: Zhang and Suen's parallel thinning (Comm. ACM 27(3),
    1984), without scikit-image's, whose import loads scipy (a third of a second of an alignment command).

    Each sub-iteration looks only at the pixels a deletion can have changed: a pixel none of whose
    neighbours was deleted keeps its neighbourhood and stays as it was.
    """
    image = np.pad(np.asarray(mask, bool), 1).view(np.uint8).ravel()
    width = mask.shape[1] + 2
    offsets = np.array([-width - 1, -width, -width + 1, 1, width + 1, width, width - 1, -1])  # NW ... W
    weights = 1 << np.arange(8)
    todo = np.flatnonzero(image)
    changed = True
    while changed:
        changed = False
        for sub_iteration in (1, 2):
            kind = _ZHANG_SUEN[image[todo[:, None] + offsets] @ weights]  # all before any deletion: parallel
            gone = todo[(kind & sub_iteration) > 0]
            if len(gone):
                image[gone], changed = 0, True
                near = (gone[:, None] + offsets).ravel()
                todo = np.sort(np.concatenate([todo[(kind > 0) & ((kind & sub_iteration) == 0)], near[image[near] > 0]]))
                todo = todo[np.r_[True, todo[1:] != todo[:-1]]]
    return image.reshape(mask.shape[0] + 2, width)[1:-1, 1:-1].astype(bool)
