"""Horizontal slices of a levelled mesh, rasterised and voted into occupied cells.

The paper (sec. IV, data collection) slices each mesh at several heights and
keeps the "most frequently sliced" cells: walls cross every slice between
clutter and ceiling, furniture and hanging lamps cross only some. Where the
scan's walls stand, and how high, comes from the scan itself (the wall-height
histogram of :func:`wall_heights`), so the slices stay on scanned wall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from meshmap.geometry import corner_mean, corner_range, corners


def slice_segments(vertices: np.ndarray, faces: np.ndarray, height: float,
                   z_range: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Line segments where the plane ``z = height`` cuts the mesh.

    Parameters
    ----------
    vertices : (V, 3) float, levelled (z up).
    faces : (F, 3) int
    z_range : ((F,), (F,)) float, optional
        Lowest and highest z of each face, if the caller has them.

    Returns
    -------
    (S, 2, 2) float
        Segment end points (x, y) in metres.
    """
    z_lo, z_hi = corner_range(corners(vertices[:, 2], faces)) if z_range is None else z_range
    crossing = (z_hi > height) & (z_lo <= height)
    tri = corners(vertices, faces[crossing])
    above = tri[:, :, 2] > height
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


def vote_bands(slices: np.ndarray, bands: list[np.ndarray], region: np.ndarray, min_fraction: float = 0.5,
               tolerance_cells: int = 1) -> np.ndarray:
    """:func:`vote` per region: cells where ``region == b`` vote with the slices ``bands[b]`` only.

    Parameters
    ----------
    slices : (K, H, W) bool
    bands : list of int arrays, indices into ``slices``
    region : (H, W) int, index into ``bands`` (-1: no band, never occupied)
    """
    structure = np.ones((2 * tolerance_cells + 1,) * 2, bool)
    near = np.stack([ndimage.binary_dilation(s, structure) for s in slices]).astype(np.uint8)
    occupied = np.zeros(region.shape, bool)
    for b, members in enumerate(bands):
        need = max(1, int(np.ceil(min_fraction * len(members) - 1e-9)))
        occupied |= (region == b) & (near[members].sum(axis=0) >= need) & slices[members].any(axis=0)
    return occupied


def vote(slices: np.ndarray, min_fraction: float = 0.5, tolerance_cells: int = 1) -> np.ndarray:
    """Occupied cells: hit by at least ``min_fraction`` of the slices.

    A slice counts for a cell if it hits within ``tolerance_cells`` of it, so a
    noisy wall wandering across a cell boundary still collects every vote; the
    cell itself must be hit by at least one slice, which keeps walls thin.

    Parameters
    ----------
    slices : (K, H, W) bool
    """
    return vote_bands(slices, [np.arange(len(slices))], np.zeros(slices.shape[1:], int), min_fraction, tolerance_cells)


@dataclass(frozen=True)
class WallHeights:
    """Where a scan's walls begin and end, per square column of the levelled floor.

    ``bottom[i, j]`` and ``top[i, j]`` (metres above the floor, NaN where no
    wall stands) belong to the column ``x in x0 + [j, j + 1) * column``,
    ``y in y0 + [i, i + 1) * column`` (rows grow with y).
    """

    bottom: np.ndarray
    top: np.ndarray
    origin: tuple[float, float]  # (x0, y0), m
    column: float  # m
    vertical_area: float  # m^2 of vertical surface in the scan
    vertical_top: float  # m, 95 % of that area lies below this height

    @property
    def walls(self) -> np.ndarray:
        return np.isfinite(self.top)

    def index(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(row, col) of the columns holding metric points (N, 2), clipped to the grid."""
        ij = np.floor((np.asarray(xy) - self.origin) / self.column).astype(np.int64)
        return (np.clip(ij[:, 1], 0, self.top.shape[0] - 1), np.clip(ij[:, 0], 0, self.top.shape[1] - 1))


def wall_heights(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, area: np.ndarray,
                 column: float = 0.25, bin_size: float = 0.1, min_share: float = 0.5, min_run: float = 0.3,
                 min_top: float = 1.1, max_gap: float = 0.6) -> WallHeights:
    """The wall-height histogram: vertical surface area per column and height bin, and each column's wall.

    A column holds wall at a height bin when its vertical surfaces there
    cover at least ``min_share`` of a wall crossing it (``column * bin_size``);
    gaps up to ``max_gap`` (holes) are closed. Its wall is the highest run of
    such bins at least ``min_run`` tall, if that run reaches ``min_top``
    (table and cabinet sides stay lower; lamp shades are shorter).

    Parameters
    ----------
    vertices : (V, 3) float, levelled (z = height above the floor).
    faces : (F, 3) int
    normals, area : (F, 3), (F,) unit normals and areas of the faces.
    """
    vertical = np.flatnonzero(np.abs(normals[:, 2]) < 0.5)  # within 30 degrees of vertical: small noisy faces tilt
    tri = corners(vertices, faces[vertical])
    corner_lo, corner_hi = corner_range(tri)
    extent = corner_hi - corner_lo
    # a face narrower than a column counts at its centroid, its area spread over the height bins it spans;
    # wider ones are sampled
    narrow = (np.maximum(extent[:, 0], extent[:, 1]) <= column) & (extent[:, 2] <= 4 * bin_size)
    points, owner = sample_triangles(tri[~narrow], bin_size)
    keep = points[:, 2] >= 0
    share = area[vertical[~narrow]][owner] / np.bincount(owner, minlength=(~narrow).sum())[owner]
    counted = np.flatnonzero(narrow & (corner_hi[:, 2] >= 0))  # narrow faces (partly) above the floor
    z_lo, z_hi, a = np.maximum(corner_lo[counted, 2], 0.0), corner_hi[counted, 2], area[vertical[counted]]
    first = np.floor(z_lo / bin_size).astype(np.int64)
    count = np.floor(z_hi / bin_size).astype(np.int64) - first + 1
    face = np.repeat(np.arange(len(first)), count)
    bins = first[face] + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    overlap = np.minimum(z_hi[face], (bins + 1) * bin_size) - np.maximum(z_lo[face], bins * bin_size)
    height = (z_hi - z_lo)[face]
    weight = np.concatenate([a[face] * np.where(height > 0, overlap / np.maximum(height, 1e-12), count[face] == 1),
                             share[keep]])
    xy = np.concatenate([corner_mean(tri[counted, :, :2])[face], points[keep, :2]])
    z_bin = np.concatenate([bins, np.floor(points[keep, 2] / bin_size).astype(np.int64)])
    if len(z_bin) == 0:
        empty = np.full((1, 1), np.nan)
        return WallHeights(empty, empty, (0.0, 0.0), column, 0.0, 0.0)
    lo = xy.min(axis=0)
    shape = tuple(np.floor((xy.max(axis=0) - lo) / column).astype(int)[::-1] + 1)
    n_bins = int(z_bin.max()) + 1
    cell = np.floor((xy - lo) / column).astype(np.int64)
    flat = (cell[:, 1] * shape[1] + cell[:, 0]) * n_bins + z_bin
    hist = np.bincount(flat, weights=weight, minlength=shape[0] * shape[1] * n_bins).reshape(-1, n_bins)
    present = hist >= min_share * column * bin_size
    gap = max(1, int(round(max_gap / bin_size)))  # holes in the wall: the wall goes on above them
    closed = ndimage.binary_closing(np.pad(present, ((0, 0), (gap, gap))), np.ones((1, gap + 1), bool))
    closed = closed[:, gap:-gap] | present
    run = max(1, int(round(min_run / bin_size)))
    filled = np.cumsum(np.pad(closed, ((0, 0), (1, 0))), axis=1)
    full = np.zeros_like(closed)
    full[:, run - 1:] = (filled[:, run:] - filled[:, :-run]) == run  # a run of ``run`` bins ends here
    top_bin = n_bins - 1 - np.argmax(full[:, ::-1], axis=1)
    last_gap = np.maximum.accumulate(np.where(closed, -1, np.arange(n_bins)), axis=1)
    bottom_bin = last_gap[np.arange(len(top_bin)), top_bin] + 1
    top = np.where(full.any(axis=1), (top_bin + 1) * bin_size, np.nan)
    top[top < min_top] = np.nan
    # a wall runs on: a column with no wall beside it is a stray fragment or a lamp cord
    wall = np.isfinite(top).reshape(shape)
    lone = wall & (ndimage.convolve(wall.astype(np.uint8), np.ones((3, 3), np.uint8), mode="constant") < 2)
    top[lone.ravel()] = np.nan
    bottom = np.where(np.isfinite(top), bottom_bin * bin_size, np.nan)
    share = np.cumsum(hist.sum(axis=0)) / weight.sum()
    vertical_top = float((min(np.searchsorted(share, 0.95), n_bins - 1) + 1) * bin_size)
    return WallHeights(bottom.reshape(shape), top.reshape(shape), (float(lo[0]), float(lo[1])), column,
                       float(weight.sum()), vertical_top)


def sample_triangles(triangles: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on triangles about ``spacing`` apart (their corners included), and the triangle of each.

    Parameters
    ----------
    triangles : (N, 3, D) float

    Returns
    -------
    points : (M, D) float
    owner : (M,) int, index of each point's triangle.
    """
    if len(triangles) == 0:
        return np.zeros((0, triangles.shape[2])), np.zeros(0, np.int64)
    sides = [triangles[:, (i + 1) % 3] - triangles[:, i] for i in range(3)]
    edge = np.sqrt(np.maximum.reduce([np.einsum("ij,ij->i", d, d) for d in sides]))
    n = np.clip(np.ceil(edge / spacing).astype(np.int64), 1, 64)
    points, owners = [], []
    for k in np.unique(n):
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = i + j <= k
        bary = np.stack([i[keep], j[keep], k - i[keep] - j[keep]], axis=1) / k  # (B, 3)
        which = np.flatnonzero(n == k)
        points.append(np.einsum("bv,nvc->nbc", bary, triangles[which]).reshape(-1, triangles.shape[2]))
        owners.append(np.repeat(which, len(bary)))
    return np.concatenate(points), np.concatenate(owners)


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
    pts = np.rint(sample_triangles(px, 0.5)[0]).astype(np.int64)
    inside = (pts[:, 0] >= 0) & (pts[:, 0] < shape[1]) & (pts[:, 1] >= 0) & (pts[:, 1] < shape[0])
    mask[pts[inside, 1], pts[inside, 0]] = True
    return mask
