"""Room segmentation of an occupancy map (layout or sensor map).

Two of the methods surveyed by Bormann et al., "Room Segmentation: Survey,
Implementation, and Analysis", ICRA 2016 (the segmentation the paper's
sec. IV-C transfers, ref. [26]):

* *morphological*: erode the free space one cell at a time; after every
  erosion, each connected component whose area lies within the room-area
  bounds is recorded as a room and takes no further part in the erosion;
  the remaining free cells are then filled by a wavefront from the rooms.
* *distance*: threshold the distance-to-obstacle map at every level, keep
  the level that yields the most components within the bounds, and fill
  from those.

Erosion by ``k`` one-cell disk steps is the set of free cells further than
``k`` cells from any obstacle, so every erosion level is a threshold of one
Euclidean distance transform; removing a recorded component does not change
how the others erode (disjoint components never share a structuring element),
so both methods are one pass over the levels of the same distance map.

All functions are pure: boolean masks and label images in, ``uint16`` label
images out (0 = no room). Areas are in square metres, converted to cells with
the map's resolution in one place (:func:`_area_cells`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import cv2
import numpy as np
from skimage.segmentation import watershed

Method = Literal["morphological", "distance"]

# Room-area bounds, m^2. ipa_room_segmentation (Bormann et al.'s implementation) uses
# 0.8-47 (morphological) and 0.35-163 (distance). 47 m^2 lets a 65 m^2 flat (Halmstad HIH)
# become one room before its doors close, so the morphological upper bound here is 30 m^2:
# E5's offices and corridors and HIH's four rooms separate (benchmarks/segment_layouts.py).
BOUNDS = {"morphological": (0.8, 30.0), "distance": (0.35, 163.0)}


@dataclass(frozen=True)
class SegmentConfig:
    """Parameters of the room segmentation, in metres."""

    method: Method = "morphological"
    min_area: float | None = None  # m^2, smallest room (None: Bormann's default for the method)
    max_area: float | None = None  # m^2, largest room (None: Bormann's default for the method)

    def bounds(self) -> tuple[float, float]:
        lo, hi = BOUNDS[self.method]
        return (lo if self.min_area is None else self.min_area, hi if self.max_area is None else self.max_area)


def segment_rooms(free: np.ndarray, resolution: float, cfg: SegmentConfig = SegmentConfig()) -> np.ndarray:
    """Segment the free space of a map into rooms (Bormann et al., ICRA 2016).

    Parameters
    ----------
    free : (H, W) bool
        Free cells; everything else (occupied, unknown) is an obstacle.
    resolution : float
        Metres per cell.
    cfg : SegmentConfig
        Method and room-area bounds.

    Returns
    -------
    (H, W) uint16
        Room ids 1..N, 0 outside every room.
    """
    lo, hi = cfg.bounds()
    if cfg.method == "morphological":
        return morphological_segmentation(free, resolution, lo, hi)
    if cfg.method == "distance":
        return distance_segmentation(free, resolution, lo, hi)
    raise ValueError(f"unknown segmentation method {cfg.method!r}")


def morphological_segmentation(free: np.ndarray, resolution: float, min_area: float = 0.8,
                               max_area: float = 30.0) -> np.ndarray:
    """Morphological room segmentation (Bormann et al., ICRA 2016, sec. III-A).

    The free space is eroded by one-cell disk steps; after each step every
    connected component whose area (of the eroded component, as in
    ipa_room_segmentation) lies in ``[min_area, max_area]`` m^2 becomes a room
    seed and is removed from further erosion. The free space is then filled
    from the seeds by :func:`wavefront_fill`.

    Parameters
    ----------
    free : (H, W) bool
        Free cells.
    resolution : float
        Metres per cell.
    min_area, max_area : float
        Room-area bounds in m^2 (defaults 0.8 and 30; ipa_room_segmentation's are 0.8
        and 47, see ``BOUNDS``).

    Returns
    -------
    (H, W) uint16
        Room ids 1..N in order of discovery, 0 = no room.
    """
    return _by_levels(free, resolution, min_area, max_area, pick="all")


def distance_segmentation(free: np.ndarray, resolution: float, min_area: float = 0.35,
                          max_area: float = 163.0) -> np.ndarray:
    """Distance-transform room segmentation (Bormann et al., ICRA 2016, sec. III-B).

    The distance-to-obstacle map is thresholded at every level; the level
    with the most connected components of area in ``[min_area, max_area]``
    m^2 gives the room seeds, which :func:`wavefront_fill` grows over the
    free space.

    Parameters and return value as :func:`morphological_segmentation`
    (defaults: ipa_room_segmentation's 0.35 and 163 m^2).
    """
    return _by_levels(free, resolution, min_area, max_area, pick="best")


def wavefront_fill(seeds: np.ndarray, free: np.ndarray, distance: np.ndarray | None = None) -> np.ndarray:
    """Grow labelled seeds over the free space (Bormann's wavefront step).

    The growth is a watershed on the negated distance-to-obstacle map, so two
    fronts meet where the free space is narrowest between them (the doorway)
    rather than half-way between the seeds. Free cells no seed can reach stay 0.

    Parameters
    ----------
    seeds : (H, W) int
        Seed labels, 0 = unlabelled.
    free : (H, W) bool
        Cells the fronts may cover.
    distance : (H, W) float, optional
        Distance-to-obstacle map of ``free`` (computed if not given).

    Returns
    -------
    (H, W) uint16
    """
    free = np.asarray(free, bool)
    seeds = np.where(free, seeds, 0)
    if not seeds.any():
        return np.zeros(free.shape, np.uint16)
    if distance is None:
        distance = obstacle_distance(free)
    return watershed(-distance, markers=seeds.astype(np.int32), mask=free).astype(np.uint16)


def obstacle_distance(free: np.ndarray) -> np.ndarray:
    """Euclidean distance of every free cell to the nearest non-free cell, in cells.

    Cells beyond the array's edge count as obstacles.
    """
    padded = np.pad(np.asarray(free, np.uint8), 1)
    return cv2.distanceTransform(padded, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]


def relabel(labels: np.ndarray) -> np.ndarray:
    """Renumber the non-zero labels to 1..N in order of first appearance (row-major)."""
    flat = labels.ravel()
    ids, first = np.unique(flat, return_index=True)
    keep = ids != 0
    order = ids[keep][np.argsort(first[keep])]
    lut = np.zeros(int(flat.max()) + 1 if flat.size else 1, np.uint16)
    lut[order] = np.arange(1, len(order) + 1, dtype=np.uint16)
    return lut[labels]


# --------------------------------------------------------------------------- internals
def _area_cells(area_m2: float, resolution: float) -> float:
    """The one place an area in m^2 becomes a number of cells."""
    return area_m2 / (resolution * resolution)


def _by_levels(free: np.ndarray, resolution: float, min_area: float, max_area: float, pick: str) -> np.ndarray:
    free = np.asarray(free, bool)
    out = np.zeros(free.shape, np.uint16)
    if not free.any():
        return out
    lo, hi = _area_cells(min_area, resolution), _area_cells(max_area, resolution)
    rows, cols = np.nonzero(free)
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    f = free[r0:r1, c0:c1]                                     # work on the free space's bounding box
    dist = obstacle_distance(f)
    seeds = np.zeros(f.shape, np.int32)
    best, best_count, n = None, 0, 0
    for level in range(int(np.ceil(dist.max()))):
        mask = dist > level                                    # free space eroded `level` times
        if pick == "all":
            mask &= seeds == 0                                 # recorded rooms erode no further
        count, comp, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8), connectivity=8)
        area = stats[1:, cv2.CC_STAT_AREA]
        ok = np.flatnonzero((area >= lo) & (area <= hi)) + 1
        if pick == "all":
            if len(ok) == 0:
                continue
            lut = np.zeros(count, np.int32)
            lut[ok] = np.arange(n + 1, n + 1 + len(ok))
            n += len(ok)
            seeds = np.where(lut[comp] > 0, lut[comp], seeds)
            # A recorded room's descendants at deeper levels are inside `seeds`, excluded above.
        elif len(ok) > best_count:
            lut = np.zeros(count, np.int32)
            lut[ok] = np.arange(1, len(ok) + 1)
            best, best_count = lut[comp], len(ok)
    if pick == "best":
        if best is None:
            return out
        seeds = best
    labels = wavefront_fill(seeds, f, dist).astype(np.int32)
    # Free components no front reached (never within the bounds at any level) become rooms of
    # their own when they are large enough; smaller ones stay 0 as in ipa_room_segmentation.
    count, comp, stats, _ = cv2.connectedComponentsWithStats((f & (labels == 0)).view(np.uint8), connectivity=8)
    big = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= lo) + 1
    if len(big):
        lut = np.zeros(count, np.int32)
        lut[big] = labels.max() + np.arange(1, len(big) + 1)
        labels = np.where(labels == 0, lut[comp], labels)
    out[r0:r1, c0:c1] = labels
    return relabel(out)
