"""Segmentation transfer from a layout to an aligned sensor map (paper, sec. IV-C).

The layout is segmented once (clean map, :mod:`meshmap.transfer.segment`); its
segmentation reaches every aligned sensor map this way (:func:`transfer_rooms`)::

    T   = transition_points(layout_rooms)                # doorways on the layout's Voronoi graph
    T_s = to_sensor(T.xy)                                 # through the inverse warp
    M_d = distance_map(sensor_occupied)                   # distance transform of the sensor map
    F_p = pad(sensor_free, T_s, radii(M_d, T_s))          # black disks of radius M_d at each point
    R   = segment_rooms(F_p)                              # morphological segmentation, padded map
    L   = vote(R, layout_rooms, to_layout)                # each region: its layout room by majority

The padding enforces the layout's borders on the sensor map while the disk
radii, read from the sensor map's own distance map, make it robust to noise
and small alignment errors. Three additions to the paper, each measured on the
Halmstad maps with ``benchmarks/consistency.py``:

* a disk's radius is ``M_d`` or, where larger, the distance from the point to
  the mapped ends of its border line (an opening beside a wall's end has an
  off-centre skeleton point, and ``M_d`` alone leaves it half open);
* the padded map is segmented with a small upper room area (10 m^2): its
  regions only carry votes, so over-segmenting costs nothing, while a partial
  map's few connected rooms are small enough to pass 30 m^2 as one region;
* the disks' own cells take the layout room they map to (among rooms some
  region voted for), so the border inside a disk is the layout's, not wherever
  two wavefronts happen to meet.

All functions are pure; the alignment enters only as two callables on
``(N, 2)`` pixel points ``(x, y) = (col, row)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import cv2
import numpy as np
from skimage.morphology import skeletonize

from meshmap.align.fitness import distance_map
from meshmap.transfer.segment import SegmentConfig, obstacle_distance, segment_rooms, wavefront_fill

PointMap = Callable[[np.ndarray], np.ndarray]
_NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


@dataclass(frozen=True)
class TransferConfig:
    """Parameters of the segmentation transfer, in metres of the sensor map."""

    # Segmentation of the padded sensor map. Its regions only carry votes, so over-segmenting is
    # harmless (pieces of one room take the same layout id) and under-segmenting is not; a partial
    # map's few connected rooms are small, so the upper room-area bound is 10 m^2, not 30.
    segment: SegmentConfig = field(default_factory=lambda: SegmentConfig(max_area=10.0))
    pad_margin: float = 0.1      # m, added to a disk's radius so it overlaps the walls it closes between
    max_pad_radius: float = 1.5  # m, cap on a disk (M_d is large where the sensor map saw no wall)
    min_support: float = 1 / 3   # share of a region's cells that must land in layout rooms for it to be labelled
    vote_stride: int = 2         # cells, sampling step of the vote


@dataclass
class Transitions:
    """Transition points between layout rooms: one per border, on the Voronoi graph."""

    xy: np.ndarray     # (N, 2) float, layout pixels (x, y)
    pairs: np.ndarray  # (N, 2) int, the two room ids each point separates (smaller first)
    ends: np.ndarray   # (N, 2, 2) float, the two ends of each border line (x, y), layout pixels


@dataclass
class TransferResult:
    labels: np.ndarray        # (H, W) uint16, sensor map, layout room ids, 0 = no room
    regions: np.ndarray       # (H, W) uint16, segmentation of the padded sensor map (before the vote)
    transitions: Transitions  # in the layout
    points: np.ndarray        # (N, 2) transition points in the sensor map
    radii: np.ndarray         # (N,) disk radii in sensor pixels (0 = point outside the sensor map)
    room_of_region: dict[int, int]


def transfer_rooms(layout_rooms: np.ndarray, sensor_free: np.ndarray, sensor_occupied: np.ndarray,
                   resolution: float, to_sensor: PointMap, to_layout: PointMap,
                   cfg: TransferConfig = TransferConfig()) -> TransferResult:
    """Transfer a layout's room segmentation to an aligned sensor map (paper, sec. IV-C).

    Parameters
    ----------
    layout_rooms : (H, W) int
        Layout room ids, 0 = no room; the cells of its rooms are the layout's
        free space (its Voronoi graph is their skeleton).
    sensor_free, sensor_occupied : (h, w) bool
        Free and occupied cells of the sensor map.
    resolution : float
        Metres per sensor-map cell.
    to_sensor : callable
        ``(N, 2)`` layout pixels -> ``(N, 2)`` sensor pixels (the inverse alignment).
    to_layout : callable
        ``(N, 2)`` sensor pixels -> ``(N, 2)`` layout pixels (the forward alignment).
    cfg : TransferConfig

    Returns
    -------
    TransferResult
        ``labels`` holds the layout's room ids on the sensor map's free cells.
    """
    sensor_free = np.asarray(sensor_free, bool)
    T = transition_points(layout_rooms)                                               # doorways
    T_s = np.asarray(to_sensor(T.xy), float).reshape(-1, 2) if len(T.xy) else np.zeros((0, 2))
    M_d = distance_map(np.asarray(sensor_occupied, bool))                             # sensor distance map
    reach = border_reach(T, T_s, to_sensor)
    radii = pad_radii(M_d, T_s, cfg.pad_margin / resolution, cfg.max_pad_radius / resolution, reach)
    padded = pad(sensor_free, T_s, radii)                                              # black disks
    regions = segment_rooms(padded, resolution, cfg.segment)                           # padded map
    regions = _label_leftovers(regions, padded)
    room_of_region = vote(regions, layout_rooms, to_layout, cfg.vote_stride, cfg.min_support)
    lut = np.zeros(int(regions.max()) + 1, np.int32)
    for region, room in room_of_region.items():
        lut[region] = room
    rooms = lut[regions]
    outside = (regions > 0) & (rooms == 0)                  # regions that are not in any layout room
    seen = np.unique(lut[lut > 0])
    rooms = rooms + _disk_labels(sensor_free & ~padded, layout_rooms, to_layout, seen)  # layout's border in a disk
    labels = wavefront_fill(rooms, sensor_free & ~outside)  # the rest of the disks: the rooms beside them
    return TransferResult(labels, regions, T, T_s, radii, room_of_region)


def transition_points(rooms: np.ndarray, free: np.ndarray | None = None) -> Transitions:
    """Transition points between the regions of a segmented layout (paper, sec. IV-C).

    The layout's Voronoi graph is approximated by the skeleton of its free
    space. A border is a connected set of cells where two rooms touch; its
    transition point is the skeleton cell on it with the smallest distance to
    the nearest obstacle (the middle of the doorway). A border the skeleton
    does not cross gets the border cell furthest from obstacles (the middle
    of the border line).

    Parameters
    ----------
    rooms : (H, W) int
        Room ids, 0 = no room.
    free : (H, W) bool, optional
        Free cells; only those in a room count (default: every room cell).

    Returns
    -------
    Transitions
    """
    rooms = np.asarray(rooms)
    free = rooms > 0 if free is None else np.asarray(free, bool) & (rooms > 0)
    if not free.any():
        return Transitions(np.zeros((0, 2)), np.zeros((0, 2), int), np.zeros((0, 2, 2)))
    rows, cols = np.nonzero(free)
    r0, c0 = max(rows.min() - 1, 0), max(cols.min() - 1, 0)
    r1, c1 = rows.max() + 2, cols.max() + 2
    lab = np.where(free, rooms, 0)[r0:r1, c0:c1].astype(np.int64)
    f = free[r0:r1, c0:c1]
    dist = obstacle_distance(np.asarray(free[r0:r1, c0:c1]))
    skeleton = skeletonize(f)
    # Border cells and the room across: for each 8-neighbour, a differing non-zero label.
    padded = np.pad(lab, 1)
    other = np.zeros_like(lab)
    for dr, dc in _NEIGHBOURS:
        nb = padded[1 + dr:1 + dr + lab.shape[0], 1 + dc:1 + dc + lab.shape[1]]
        hit = (lab > 0) & (nb > 0) & (nb != lab) & (other == 0)
        other[hit] = nb[hit]
    border = other > 0
    if not border.any():
        return Transitions(np.zeros((0, 2)), np.zeros((0, 2), int), np.zeros((0, 2, 2)))
    lo, hi = np.minimum(lab, other), np.maximum(lab, other)
    xy, pairs, ends = [], [], []
    br, bc = np.nonzero(border)
    key = lo[br, bc] * (int(lab.max()) + 1) + hi[br, bc]
    for k in np.unique(key):
        sel = key == k
        mask = np.zeros(lab.shape, np.uint8)
        mask[br[sel], bc[sel]] = 1
        n, comp = cv2.connectedComponents(mask, connectivity=8)
        for c in range(1, n):
            cells = comp == c
            on_skeleton = cells & skeleton
            if on_skeleton.any():
                rr, cc = np.nonzero(on_skeleton)
                i = np.argmin(dist[rr, cc])
            else:
                rr, cc = np.nonzero(cells)
                i = np.argmax(dist[rr, cc])
            xy.append((cc[i] + c0, rr[i] + r0))
            pairs.append((int(lo[rr[i], cc[i]]), int(hi[rr[i], cc[i]])))
            br_, bc_ = np.nonzero(cells)                                # the border line's two ends
            a = np.argmax((br_ - rr[i]) ** 2 + (bc_ - cc[i]) ** 2)
            b = np.argmax((br_ - br_[a]) ** 2 + (bc_ - bc_[a]) ** 2)
            ends.append(((bc_[a] + c0, br_[a] + r0), (bc_[b] + c0, br_[b] + r0)))
    return Transitions(np.asarray(xy, float), np.asarray(pairs, int), np.asarray(ends, float).reshape(-1, 2, 2))


def border_reach(T: Transitions, points: np.ndarray, to_sensor: PointMap) -> np.ndarray:
    """How far each mapped transition point is from the mapped ends of its border line (sensor cells).

    On a door in a straight wall this is the half-width of the door, the same as
    ``M_d``; where a border runs from a wall's end to another wall at a slant it
    is longer than ``M_d`` at the point, and a disk of this radius still closes
    the whole opening.
    """
    if len(T.xy) == 0:
        return np.zeros(0)
    ends = np.asarray(to_sensor(T.ends.reshape(-1, 2)), float).reshape(-1, 2, 2)
    return np.linalg.norm(ends - np.asarray(points, float)[:, None], axis=2).max(1)


def pad_radii(M_d: np.ndarray, points: np.ndarray, margin: float, max_radius: float,
              reach: np.ndarray | None = None) -> np.ndarray:
    """Disk radius at each point: ``M_d`` there (the paper's radius), or the border's ``reach`` if
    larger, plus ``margin``, at most ``max_radius`` (all in cells).

    Points outside the map get radius 0 (no disk).
    """
    r = _at(M_d, points, np.nan).astype(float)  # NaN: outside the map
    if reach is not None:
        r = np.where(np.isnan(r), r, np.fmax(r, reach))
    return np.where(np.isnan(r), 0.0, np.minimum(r + margin, max_radius))


def pad(free: np.ndarray, points: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The free space with a black (occupied) disk at every point of positive radius."""
    disks = np.zeros(free.shape, np.uint8)
    for (x, y), r in zip(np.asarray(points, float).reshape(-1, 2), radii):
        if r > 0:
            cv2.circle(disks, (int(round(x)), int(round(y))), int(round(r)), 1, -1)
    return np.asarray(free, bool) & (disks == 0)


def vote(regions: np.ndarray, layout_rooms: np.ndarray, to_layout: PointMap, stride: int = 2,
         min_support: float = 1 / 3) -> dict[int, int]:
    """The layout room of every sensor region: the room most of its cells map to (forward warp).

    A region whose cells land in layout rooms less than ``min_support`` of the
    time (outside the building, in walls) gets room 0.

    Returns
    -------
    dict
        Region id -> layout room id (0 = none).
    """
    ids = np.unique(regions)
    ids = ids[ids != 0]
    if len(ids) == 0:
        return {}
    rows, cols = np.nonzero(regions)
    lab = regions[rows, cols].astype(np.int64)
    stride = max(int(stride), 1)
    keep = (rows % stride == 0) & (cols % stride == 0)
    sampled = np.bincount(lab[keep], minlength=int(ids.max()) + 1)
    keep |= sampled[lab] == 0                                   # regions too small for the grid: all cells
    rows, cols, lab = rows[keep], cols[keep], lab[keep]
    room = _at(layout_rooms, to_layout(np.stack([cols, rows], 1).astype(float))).astype(np.int64)
    total = np.bincount(lab, minlength=int(ids.max()) + 1)
    out = {int(i): 0 for i in ids}
    nz = room > 0
    if nz.any():
        n_rooms = int(room.max()) + 1
        pair, count = np.unique(lab[nz] * n_rooms + room[nz], return_counts=True)
        region_of, room_of = pair // n_rooms, pair % n_rooms
        order = np.lexsort((-count, region_of))                 # per region, largest count first
        first = np.ones(len(order), bool)
        first[1:] = region_of[order][1:] != region_of[order][:-1]
        support = np.bincount(region_of, count, minlength=len(total))
        for j in order[first]:
            r = int(region_of[j])
            if support[r] >= min_support * total[r]:
                out[r] = int(room_of[j])
    return out


def _disk_labels(disk_cells: np.ndarray, layout_rooms: np.ndarray, to_layout: PointMap,
                 allowed: np.ndarray) -> np.ndarray:
    """Disk cells take the layout room they map to, so a border inside a disk follows the layout's.

    Only rooms some region voted for (``allowed``) count: a room seen only through its doorway
    does not appear as a sliver inside the disk.
    """
    out = np.zeros(disk_cells.shape, np.int32)
    rows, cols = np.nonzero(disk_cells)
    if len(rows) == 0:
        return out
    room = _at(layout_rooms, to_layout(np.stack([cols, rows], 1).astype(float)))
    out[rows, cols] = np.where(np.isin(room, allowed), room, 0)
    return out


def _at(image: np.ndarray, xy: np.ndarray, default=0) -> np.ndarray:
    """``image`` at the pixels nearest to points ``(x, y)``; ``default`` outside it (or at NaN)."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    h, w = image.shape[:2]
    with np.errstate(invalid="ignore"):
        col, row = np.round(xy[:, 0]), np.round(xy[:, 1])
        inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)  # False at NaN
    out = np.full(len(xy), default, image.dtype)
    out[inside] = image[row[inside].astype(int), col[inside].astype(int)]
    return out


def _label_leftovers(regions: np.ndarray, free: np.ndarray) -> np.ndarray:
    """Give free components the segmentation left unlabelled ids of their own, so they vote too."""
    rest = np.asarray(free, bool) & (regions == 0)
    if not rest.any():
        return regions
    n, comp = cv2.connectedComponents(rest.view(np.uint8), connectivity=8)
    out = regions.astype(np.int64)
    out[rest] = comp[rest] + int(regions.max())
    return out.astype(np.uint32) if out.max() > 65535 else out.astype(np.uint16)
