"""One map per floor: the accepted scans' sensor maps pulled into the layout frame and fused; scan-to-scan transforms.

The layout is the common frame (the paper's prior-knowledge transfer): scan A's
pixel ``p`` lies at layout pixel ``A.forward(p)``, which is scan B's pixel
``B.inverse(A.forward(p))``. The fused map takes, at every layout pixel, the
sensor cells that the inverse warps put there.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from meshmap.align.alignment import Alignment
from meshmap.align.similarity import Similarity
from meshmap.errors import MeshmapError
from meshmap.occupancy import OccupancyMap

PAIR_POINTS = 500  # wall cells of scan A a pair's similarity is fitted to
CHUNK = 1 << 20  # layout samples mapped at once (bounds the memory of a large floor)


@dataclass
class FusedFloor:
    """The floor's fused map on the layout grid and how many scans saw each cell."""

    map: OccupancyMap  # at the layout's resolution and origin
    seen: np.ndarray  # (H, W) uint16: scans that saw the cell (free or occupied)
    occupied_votes: np.ndarray  # (H, W) uint16: scans that saw it occupied
    scans: list[str]


def in_layout(sensor: OccupancyMap, alignment: Alignment, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The sensor map pulled into the layout grid: ``(occupied, free)``, (H, W) bool each.

    Every layout pixel covered by the warped sensor map is sampled ``k x k``
    times (``k`` sensor pixels per layout pixel, at least 1) through the exact
    inverse warp, so no sensor wall slips between the samples of a coarser
    layout. A pixel is occupied if a sample is, else free if a sample is.
    """
    occupied, free = np.zeros(shape, bool), np.zeros(shape, bool)
    rows, cols = np.nonzero(~sensor.unknown)
    if not len(rows):
        return occupied, free
    # the warp is one-to-one, so the image of the known cells' box lies within the image of its outline
    r0, r1, c0, c1 = rows.min() - 1, rows.max() + 1, cols.min() - 1, cols.max() + 1
    xs, ys = np.arange(c0, c1 + 1), np.arange(r0, r1 + 1)
    outline = np.vstack([np.c_[xs, np.full_like(xs, r0)], np.c_[xs, np.full_like(xs, r1)],
                         np.c_[np.full_like(ys, c0), ys], np.c_[np.full_like(ys, c1), ys]])
    box = alignment.forward(outline)
    lo = np.maximum(np.floor(box.min(axis=0)).astype(int) - 1, 0)
    hi = np.minimum(np.ceil(box.max(axis=0)).astype(int) + 2, np.array(shape[::-1]))
    if np.any(hi <= lo):
        return occupied, free
    k = max(1, int(np.ceil(1.0 / Similarity(alignment.similarity).scale)))  # sensor px per layout px
    offsets = (np.arange(k) + 0.5) / k - 0.5
    gx = (np.arange(lo[0], hi[0])[:, None] + offsets).ravel()
    gy = (np.arange(lo[1], hi[1])[:, None] + offsets).ravel()
    X, Y = np.meshgrid(gx, gy)
    samples = np.c_[X.ravel(), Y.ravel()]
    state = np.zeros(len(samples), np.uint8)  # 0 unknown, 1 free, 2 occupied
    code = np.where(sensor.occupied, 2, np.where(sensor.free, 1, 0)).astype(np.uint8)
    for start in range(0, len(samples), CHUNK):
        ij = np.rint(alignment.inverse(samples[start:start + CHUNK])).astype(np.int64)
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < code.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < code.shape[0])
        state[start:start + CHUNK][ok] = code[ij[ok, 1], ij[ok, 0]]
    h, w = hi[1] - lo[1], hi[0] - lo[0]
    cells = state.reshape(h, k, w, k).max(axis=(1, 3))
    occupied[lo[1]:hi[1], lo[0]:hi[0]] = cells == 2
    free[lo[1]:hi[1], lo[0]:hi[0]] = cells == 1
    return occupied, free


def fuse(layout: OccupancyMap, scans: dict[str, tuple[OccupancyMap, Alignment]]) -> FusedFloor:
    """Fuse sensor maps on the layout grid: a cell is occupied when at least as many scans saw it
    occupied as saw it free (a wall one scan places a pixel off from another's stays a wall)."""
    seen = np.zeros(layout.shape, np.uint16)
    votes = np.zeros(layout.shape, np.uint16)
    for sensor, alignment in scans.values():
        occupied, free = in_layout(sensor, alignment, layout.shape)
        seen += occupied | free
        votes += occupied
    occupied = (votes > 0) & (2 * votes >= seen)
    fused = OccupancyMap.from_masks(occupied, (seen > 0) & ~occupied, layout.resolution, origin=layout.origin)
    return FusedFloor(fused, seen, votes, list(scans))


def preview(layout: OccupancyMap, floor: FusedFloor) -> np.ndarray:
    """BGR picture: the layout's walls light blue, cells by how many scans saw them (light to dark green),
    fused walls black."""
    image = np.full((*layout.shape, 3), 255, np.uint8)
    image[layout.occupied] = (235, 200, 160)
    n = max(int(floor.seen.max()), 1)
    shade = (floor.seen[floor.seen > 0].astype(float) / n)[:, None]
    image[floor.seen > 0] = np.rint((1 - shade) * (200, 240, 200) + shade * (60, 150, 40)).astype(np.uint8)
    image[floor.map.occupied] = 0
    return image


def seen_image(seen: np.ndarray) -> np.ndarray:
    """The seen counts as a PNG-able image: uint8 while they fit, else uint16."""
    return seen.astype(np.uint8) if seen.max(initial=0) < 256 else seen


def pairs(scans: dict[str, tuple[OccupancyMap, Alignment]]) -> list[dict]:
    """Sensor-to-sensor transforms through the layout, for every two scans (paper, sec. IV: A.forward, B.inverse).

    Each pair has the best-fit similarity (3x3, scan A px -> scan B px) over
    A's wall cells and how far the exact composed warp departs from it (RMS and
    largest, px of B); B -> A is the inverse matrix. The exact mapping is
    ``meshmap map-points OUT_DIR IN.csv --from A --to B``.
    """
    out = []
    for a, b in itertools.combinations(scans, 2):
        (sensor_a, align_a), (_, align_b) = scans[a], scans[b]
        rows, cols = np.nonzero(sensor_a.occupied)
        pick = np.linspace(0, len(rows) - 1, min(PAIR_POINTS, len(rows))).astype(int)
        src = np.c_[cols[pick], rows[pick]].astype(float)
        dst = align_b.inverse(align_a.forward(src))
        fit = Similarity.fit(src, dst)
        error = np.linalg.norm(fit(src) - dst, axis=1)
        out.append({"from": a, "to": b, "similarity": np.round(fit.matrix, 8).tolist(),
                    "scale": round(fit.scale, 6), "rotation_deg": round(float(np.degrees(fit.angle)), 4),
                    "translation_px": [round(float(v), 3) for v in fit.matrix[:2, 2]],
                    "rms_px": round(float(np.sqrt(np.mean(error ** 2))), 3),
                    "max_px": round(float(error.max()), 3), "points": len(src)})
    return out


def scan_files(out_dir: str | Path, scan_id: str) -> tuple[Path, Path]:
    """A labelled scan's sensor map YAML and alignment JSON in a batch's OUT_DIR."""
    folder = Path(out_dir) / scan_id
    files = folder / f"{scan_id}_map.yaml", folder / f"{scan_id}_alignment.json"
    if not folder.is_dir():
        raise MeshmapError(folder, f"no scan {scan_id!r} in this batch output")
    for f in files:
        if not f.is_file():
            raise MeshmapError(f, f"scan {scan_id!r} has no alignment (see its _batch.json for why)")
    return files


def map_between(out_dir: str | Path, scan_a: str, scan_b: str, xy: np.ndarray) -> np.ndarray:
    """Scan A's sensor-map pixels -> scan B's, exactly, through the layout: B.inverse(A.forward(xy))."""
    a, b = (Alignment.load(scan_files(out_dir, s)[1]) for s in (scan_a, scan_b))
    return b.inverse(a.forward(xy))


def write_floor(folder: Path, layout: OccupancyMap, floor: FusedFloor, pair_list: list[dict], info: dict) -> dict:
    """OUT_DIR/FLOOR/: map.png + map.yaml (ROS), seen.png (scans per cell), preview.png, floor.json, pairs.json."""
    from meshmap.fileio import atomic_group, stage, write_image, write_json

    info = {**info, "scans": floor.scans, "resolution": layout.resolution, "origin": list(layout.origin),
            "cells_seen": int((floor.seen > 0).sum()), "cells_seen_twice": int((floor.seen > 1).sum()),
            "files": {"map": "map.yaml", "seen": "seen.png", "preview": "preview.png", "pairs": "pairs.json"}}
    with atomic_group() as staged:
        floor.map.save_staged(staged, folder / "map.png")
        write_image(stage(staged, folder / "seen.png"), seen_image(floor.seen))
        write_image(stage(staged, folder / "preview.png"), preview(layout, floor))
        write_json(stage(staged, folder / "floor.json"), info)
        write_json(stage(staged, folder / "pairs.json"), {
            "format": "meshmap-pairs", "version": 1,
            "note": "similarity: 3x3 matrix taking scan 'from' sensor-map pixels (x, y) to scan 'to' pixels, the "
                    "least-squares fit to the exact map through the layout (to.inverse(from.forward(p))); rms_px, "
                    "max_px: how far the exact map departs from it, in pixels of 'to'; the reverse pair is the "
                    "inverse matrix. Exact: meshmap map-points OUT_DIR IN.csv --from A --to B.",
            "pairs": pair_list})
    return info


def fuse_floors(out_dir: Path, jobs: list, records: dict[str, dict]) -> list[dict]:
    """Fuse every floor with an accepted scan into OUT_DIR/FLOOR/; returns each floor's floor.json."""
    from meshmap.layouts import read_layout

    infos = []
    for floor_id in dict.fromkeys(job.floor for job in jobs):
        members = [j for j in jobs if j.floor == floor_id]
        accepted = [j.id for j in members if records[j.id]["status"] == "labelled"
                    and records[j.id].get("verdict") == "accepted"]
        if not accepted:
            continue
        layout = read_layout(members[0].layout, members[0].layout_options).map
        scans = {}
        for scan_id in accepted:
            map_yaml, alignment_json = scan_files(out_dir, scan_id)
            scans[scan_id] = OccupancyMap.load(map_yaml), Alignment.load(alignment_json)
        fused = fuse(layout, scans)
        infos.append(write_floor(out_dir / floor_id, layout, fused, pairs(scans),
                                 {"floor": floor_id, "layout": str(members[0].layout)}))
    return infos
