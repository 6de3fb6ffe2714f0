"""Horizontal slices of a levelled mesh, rasterised and voted into occupied cells.

The paper (sec. IV, data collection) slices each mesh at several heights and
keeps the "most frequently sliced" cells: walls cross every slice between
clutter and ceiling, furniture and hanging lamps cross only some.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def slice_segments(vertices: np.ndarray, faces: np.ndarray, height: float) -> np.ndarray:
    """Line segments where the plane ``z = height`` cuts the mesh.

    Parameters
    ----------
    vertices : (V, 3) float, levelled (z up).
    faces : (F, 3) int

    Returns
    -------
    (S, 2, 2) float
        Segment end points (x, y) in metres.
    """
    z = vertices[:, 2][faces]
    above = z > height
    crossing = above.any(axis=1) & ~above.all(axis=1)
    tri = vertices[faces[crossing]]
    above = above[crossing]
    ends = []
    # each crossing triangle has exactly two edges with one end on each side
    for a, b in ((0, 1), (1, 2), (2, 0)):
        cut = above[:, a] != above[:, b]
        pa, pb = tri[:, a], tri[:, b]
        t = (height - pa[:, 2]) / np.where(cut, pb[:, 2] - pa[:, 2], 1.0)
        ends.append((pa[:, :2] + t[:, None] * (pb[:, :2] - pa[:, :2]), cut))
    points = np.stack([p for p, _ in ends], axis=1)  # (S, 3 edges, 2)
    cuts = np.stack([c for _, c in ends], axis=1)
    order = np.argsort(~cuts, axis=1, kind="stable")[:, :2]
    return np.take_along_axis(points, order[:, :, None], axis=1)


def rasterise_segments(segments: np.ndarray, world_to_pixel, shape: tuple[int, int]) -> np.ndarray:
    """Cells touched by the segments, sampled at half-cell steps.

    ``world_to_pixel`` maps metric (x, y) to pixel (x, y) = (col, row).
    """
    mask = np.zeros(shape, bool)
    if len(segments) == 0:
        return mask
    p0 = world_to_pixel(segments[:, 0])
    p1 = world_to_pixel(segments[:, 1])
    steps = np.ceil(2.0 * np.linalg.norm(p1 - p0, axis=1)).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(segments)), steps)
    t = (np.arange(steps.sum()) - np.repeat(np.cumsum(steps) - steps, steps)) / np.repeat(np.maximum(steps - 1, 1), steps)
    pts = np.rint(p0[seg] + t[:, None] * (p1[seg] - p0[seg])).astype(np.int64)
    inside = (pts[:, 0] >= 0) & (pts[:, 0] < shape[1]) & (pts[:, 1] >= 0) & (pts[:, 1] < shape[0])
    mask[pts[inside, 1], pts[inside, 0]] = True
    return mask


def vote(slices: np.ndarray, min_fraction: float = 0.5, tolerance_cells: int = 1) -> np.ndarray:
    """Occupied cells: hit by at least ``min_fraction`` of the slices.

    A slice counts for a cell if it hits within ``tolerance_cells`` of it, so a
    noisy wall wandering across a cell boundary still collects every vote; the
    cell itself must be hit by at least one slice, which keeps walls thin.

    Parameters
    ----------
    slices : (K, H, W) bool
    """
    k = len(slices)
    structure = np.ones((2 * tolerance_cells + 1,) * 2, bool)
    near = np.stack([ndimage.binary_dilation(s, structure) for s in slices])
    need = max(1, int(np.ceil(min_fraction * k - 1e-9)))
    return (near.sum(axis=0) >= need) & slices.any(axis=0)


def rasterise_triangles(triangles: np.ndarray, world_to_pixel, shape: tuple[int, int]) -> np.ndarray:
    """Cells covered by the (x, y) footprints of triangles, sampled at half-cell spacing.

    Parameters
    ----------
    triangles : (N, 3, 2) float, metres.
    """
    mask = np.zeros(shape, bool)
    if len(triangles) == 0:
        return mask
    px = world_to_pixel(triangles.reshape(-1, 2)).reshape(-1, 3, 2)
    edge = np.linalg.norm(px - np.roll(px, 1, axis=1), axis=2).max(axis=1)
    n = np.clip(np.ceil(2.0 * edge).astype(np.int64), 1, 64)
    for k in np.unique(n):
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = i + j <= k
        bary = np.stack([i[keep], j[keep], k - i[keep] - j[keep]], axis=1) / k  # (B, 3)
        pts = np.einsum("bv,nvc->nbc", bary, px[n == k]).reshape(-1, 2)
        pts = np.rint(pts).astype(np.int64)
        inside = (pts[:, 0] >= 0) & (pts[:, 0] < shape[1]) & (pts[:, 1] >= 0) & (pts[:, 1] < shape[0])
        mask[pts[inside, 1], pts[inside, 0]] = True
    return mask
