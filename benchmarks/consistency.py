"""Consistency of direct vs transferred room segmentation of sensor maps (paper, sec. IV-C).

    python benchmarks/consistency.py [OUT_DIR] [--data ../shared/data/halmstad] [--only E5]

Every Halmstad sensor map is aligned to its layout (``meshmap.align.align``; the
alignments are cached in OUT_DIR) and segmented twice:

* *direct*: the morphological segmentation of the sensor map itself;
* *transferred*: the layout's segmentation carried over by
  :func:`meshmap.transfer.transfer.transfer_rooms` (transition points, padding,
  segmentation of the padded map, majority vote).

Both are brought into the layout frame (each free layout cell takes the label of
the sensor cell the inverse alignment sends it to), and their borders (cells
where two different non-zero labels touch) are compared across maps.

The measure (the paper's): a *border line* is a place in the layout where some
segmentation may put a border. For each border line and each map, the map
*covers* it when the map's free space covers at least half of the line's cells
and, for a line between two layout rooms, also covers both rooms (each at
least ``min(30 % of the room, 4 m^2)``: a doorway seen from the corridor with
nothing scanned behind it is not a border the map can show), and *hits* it
when at least half of those covered cells lie within ``--near`` (0.3 m) of one
of the map's borders. The hit number of the line is
``h = hits / covers`` (over the maps that cover it) and its consistency
``c = |1 - 2 h|``: 1 when every covering map agrees (always a border, or never),
0 when half of them do. The consistency of a method is the mean ``c`` over its
border lines. Two sets of border lines are reported:

* ``layout borders``: the borders between the rooms of the layout's segmentation
  (one line per connected stretch of border between two rooms);
* ``all borders`` (closest to the paper, which compiles its lines from the
  sensor maps' segmentations, not the layout's): the layout borders plus, for
  each method, the groups of that method's borders (in the layout frame, over
  all maps) further than ``--near`` from every layout border; a group is the
  connected component of those border cells dilated by ``--near``, covered by a
  map when the map's free space covers half its cells and hit when the map has
  border cells inside it.

Also reported: ``agree``, the share of covered layout cells whose transferred
label is the layout room they are in (how faithfully the transfer carries the
layout's rooms, not only its borders).

Only maps whose alignment the verdict accepted are used. The paper reports
81.56 % (direct) vs 95.97 % (transferred) on its four environments, with DuDe-2D
as the direct method and border lines grouped by eye.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from meshmap.align import Alignment, align  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.occupancy import OccupancyMap  # noqa: E402
from meshmap.transfer.rooms import preview  # noqa: E402
from meshmap.transfer.segment import segment_rooms  # noqa: E402
from meshmap.transfer.transfer import transfer_rooms  # noqa: E402

RES = 0.02  # m/px of the layouts (and the sensor maps' nominal resolution, as the align benchmark)
DEFAULT_DATA = REPO.parent / "shared" / "data" / "halmstad"
METHODS = ("direct", "transferred")


ROOM_COVER = (0.3, 4.0)  # a line's rooms count as covered from min(30 % of the room, 4 m^2)


@dataclass
class MapSegmentations:
    name: str
    covered: np.ndarray            # (H, W) bool, layout cells the sensor map's free space covers
    borders: dict[str, np.ndarray]  # method -> (H, W) bool, border cells in the layout frame
    room_cover: np.ndarray         # (R,) bool, which layout rooms the map covers (ROOM_COVER)


def border_cells(labels: np.ndarray) -> np.ndarray:
    """Cells with an 8-neighbour of a different non-zero label (both non-zero)."""
    p = np.pad(labels, 1)
    out = np.zeros(labels.shape, bool)
    h, w = labels.shape
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                nb = p[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
                out |= (labels > 0) & (nb > 0) & (nb != labels)
    return out


def layout_border_lines(rooms: np.ndarray) -> list[tuple[np.ndarray, tuple[int, int]]]:
    """Per connected stretch of border between two layout rooms: its (N, 2) (row, col) cells, the rooms."""
    p = np.pad(rooms.astype(np.int64), 1)
    h, w = rooms.shape
    lines = []
    key = np.zeros((h, w), np.int64)
    n = int(rooms.max()) + 1
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                nb = p[1 + dr:1 + dr + h, 1 + dc:1 + dc + w]
                hit = (rooms > 0) & (nb > 0) & (nb != rooms) & (key == 0)
                key[hit] = np.minimum(rooms, nb)[hit] * n + np.maximum(rooms, nb)[hit]
    for k in np.unique(key[key > 0]):
        count, comp = cv2.connectedComponents((key == k).astype(np.uint8), connectivity=8)
        lines += [(np.argwhere(comp == c), (int(k // n), int(k % n))) for c in range(1, count)]
    return lines


class LayoutFrame:
    """Where every free layout cell lands in a sensor map (inverse warp, nearest cell): sample labels there."""

    def __init__(self, alignment: Alignment, layout_free: np.ndarray, sensor_shape: tuple[int, int]):
        self.shape = layout_free.shape
        rows, cols = np.nonzero(layout_free)
        xy = alignment.inverse(np.stack([cols, rows], 1).astype(float))
        sc, sr = np.round(xy[:, 0]).astype(int), np.round(xy[:, 1]).astype(int)
        ok = (sc >= 0) & (sc < sensor_shape[1]) & (sr >= 0) & (sr < sensor_shape[0])
        self.rows, self.cols, self.sr, self.sc = rows[ok], cols[ok], sr[ok], sc[ok]

    def __call__(self, sensor_image: np.ndarray) -> np.ndarray:
        out = np.zeros(self.shape, sensor_image.dtype)
        out[self.rows, self.cols] = sensor_image[self.sr, self.sc]
        return out


def disk(radius_px: float) -> np.ndarray:
    r = max(int(round(radius_px)), 1)
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))


def consistency(lines: list[tuple[np.ndarray, tuple[int, int] | None]], maps: list[MapSegmentations], method: str,
                near: np.ndarray, hit_inside: bool = False) -> tuple[float, list[float]]:
    """Mean |1 - 2 h| over border lines (see the module docstring); also the per-line h."""
    near_border = {m.name: cv2.dilate(m.borders[method].astype(np.uint8), near) > 0 for m in maps}
    hs, cs = [], []
    for cells, pair in lines:
        r, c = cells[:, 0], cells[:, 1]
        covers = hits = 0
        for m in maps:
            cov = m.covered[r, c]
            if cov.mean() < 0.5 or (pair is not None and not m.room_cover[list(pair)].all()):
                continue
            covers += 1
            if hit_inside:
                hits += bool(m.borders[method][r, c].any())
            else:
                hits += near_border[m.name][r, c][cov].mean() >= 0.5
        if covers:
            h = hits / covers
            hs.append(h)
            cs.append(abs(1 - 2 * h))
    return (float(np.mean(cs)) if cs else float("nan")), hs


def extra_lines(maps: list[MapSegmentations], method: str, layout_lines: list, shape, near: np.ndarray,
                min_cells: int) -> list[tuple[np.ndarray, None]]:
    """Groups of a method's borders far from every layout border: the paper's lines the layout lacks."""
    at_layout = np.zeros(shape, np.uint8)
    for cells, _ in layout_lines:
        at_layout[cells[:, 0], cells[:, 1]] = 1
    at_layout = cv2.dilate(at_layout, near) > 0
    union = np.zeros(shape, bool)
    for m in maps:
        union |= m.borders[method] & ~at_layout
    grown = cv2.dilate(union.astype(np.uint8), near)
    count, comp = cv2.connectedComponents(grown, connectivity=8)
    out = []
    for c in range(1, count):
        cells = comp == c
        if np.count_nonzero(union & cells) >= min_cells:
            out.append(np.argwhere(cells & ~at_layout))
    return [(cells, None) for cells in out if len(cells)]


def room_cover(rooms: np.ndarray, covered: np.ndarray) -> np.ndarray:
    """Which layout rooms a map covers: at least min(30 % of the room, 4 m^2) of it (index = room id)."""
    area = np.bincount(rooms.ravel()) * RES ** 2
    seen = np.bincount(rooms[covered], minlength=len(area)) * RES ** 2
    return seen >= np.minimum(ROOM_COVER[0] * area, ROOM_COVER[1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", type=Path, help="directory for cached alignments and previews (default: temp)")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--only", default="", help="only maps whose name starts with this (e.g. E5)")
    ap.add_argument("--near", type=float, default=0.3, help="m, how near a border must be to hit a line")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="consistency_"))
    out.mkdir(parents=True, exist_ok=True)
    near = disk(args.near / RES)
    totals = {(method, kind): [] for method in METHODS for kind in ("layout", "all")}
    agreement_all: list[float] = []
    print(f"{'env':5s} {'maps':>4s} | {'layout lines':>12s} {'direct':>7s} {'transf.':>7s} | "
          f"{'all lines d/t':>13s} {'direct':>7s} {'transf.':>7s} | {'agree':>6s} | s/map align (or load), direct, transfer")
    for layout_path in sorted(args.data.glob("maps/*/layout/*_layout.png")):
        env = layout_path.stem.replace("_layout", "")
        sensors = [s for s in sorted((args.data / "maps" / env / "pseudo_occupancy").glob("*.png"))
                   if s.stem.startswith(args.only) or env.startswith(args.only)]
        if not sensors:
            continue
        layout = OccupancyMap.load(layout_path, RES)
        rooms = segment_rooms(layout.free, layout.resolution)
        cv2.imwrite(str(out / f"{env}_layout_rooms.png"), preview(rooms, layout.grid))
        lines = layout_border_lines(rooms)
        maps: list[MapSegmentations] = []
        agreement: list[float] = []
        clock = {"align": 0.0, "direct": 0.0, "transferred": 0.0}
        for path in sensors:
            sensor = OccupancyMap.load(path, RES)
            cache = out / f"{path.stem}.alignment.json"
            t0 = time.perf_counter()
            A = Alignment.load(cache) if cache.is_file() else align(sensor, layout)
            if not cache.is_file():
                A.save(cache)
            clock["align"] += time.perf_counter() - t0
            if not A.accepted:
                print(f"  {path.stem}: alignment rejected, left out")
                continue
            res = RES * Similarity(A.similarity).scale  # the sensor map's metres per cell, from the alignment
            t0 = time.perf_counter()
            direct = segment_rooms(sensor.free, res)
            clock["direct"] += time.perf_counter() - t0
            t0 = time.perf_counter()
            transferred = transfer_rooms(rooms, sensor.free, sensor.occupied, res,
                                         A.inverse, A.forward).labels
            clock["transferred"] += time.perf_counter() - t0
            frame = LayoutFrame(A, layout.free, sensor.shape)
            covered = frame(sensor.free)
            borders = {}
            for method, labels in zip(METHODS, (direct, transferred)):
                borders[method] = border_cells(frame(labels))
                cv2.imwrite(str(out / f"{path.stem}_{method}.png"), preview(labels, sensor.grid))
            maps.append(MapSegmentations(path.stem, covered, borders, room_cover(rooms, covered)))
            seen = frame(transferred)
            scored = covered & (rooms > 0) & (seen > 0)
            agreement.append(float(np.mean(seen[scored] == rooms[scored])) if scored.any() else float("nan"))
        if not maps:
            continue
        row = {}
        for method in METHODS:
            c_layout, h_layout = consistency(lines, maps, method, near)
            extra = extra_lines(maps, method, lines, layout.shape, near, min_cells=int(0.3 / RES))
            _, h_extra = consistency(extra, maps, method, near, hit_inside=True)
            all_c = [abs(1 - 2 * h) for h in h_layout + h_extra]
            row[method] = (c_layout, float(np.mean(all_c)), len(h_layout), len(all_c))
            totals[method, "layout"] += [abs(1 - 2 * h) for h in h_layout]
            totals[method, "all"] += all_c
        agreement_all += agreement
        d, t = row["direct"], row["transferred"]
        n = len(sensors)
        print(f"{env:5s} {len(maps):4d} | {d[2]:12d} {100 * d[0]:6.2f}% {100 * t[0]:6.2f}% | "
              f"{d[3]:>6d}/{t[3]:<6d} {100 * d[1]:6.2f}% {100 * t[1]:6.2f}% | {100 * np.nanmean(agreement):5.1f}% | "
              f"{clock['align'] / n:.1f}, {clock['direct'] / len(maps):.1f}, {clock['transferred'] / len(maps):.1f}")
    if agreement_all:
        pct = {key: 100 * np.mean(v) for key, v in totals.items()}
        print(f"{'all':5s} {'':4s} | {len(totals['direct', 'layout']):12d} {pct['direct', 'layout']:6.2f}% "
              f"{pct['transferred', 'layout']:6.2f}% | {len(totals['direct', 'all']):>6d}/"
              f"{len(totals['transferred', 'all']):<6d} {pct['direct', 'all']:6.2f}% {pct['transferred', 'all']:6.2f}% | "
              f"{100 * np.nanmean(agreement_all):5.1f}%")
        print("paper (DuDe-2D direct vs transferred, 4 environments): 81.56% vs 95.97%")
    print(f"previews and alignments in {out}")


if __name__ == "__main__":
    main()
