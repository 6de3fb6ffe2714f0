"""Segment every Halmstad layout and write a coloured preview of each (Bormann et al.'s methods).

Usage::

    python benchmarks/segment_layouts.py OUT_DIR [--data ../shared/data/halmstad] [--method both]

Reads ``maps/ENV/layout/ENV_layout.png`` at 0.02 m/px (dark = walls, mid grey =
outside, white = inside), writes ``OUT_DIR/ENV_<method>.png`` and prints the
room count, the room areas and the time per layout and method.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np

from meshmap import OccupancyMap
from meshmap.transfer.rooms import preview, room_table
from meshmap.transfer.segment import SegmentConfig, segment_rooms

LAYOUT_RESOLUTION = 0.02  # m/px, as the dataset's CONVENTIONS.md states
DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "halmstad"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="directory for the previews")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--method", choices=["morphological", "distance", "both"], default="both")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    methods = ["morphological", "distance"] if args.method == "both" else [args.method]
    layouts = sorted(args.data.glob("maps/*/layout/*_layout.png"))
    if not layouts:
        raise SystemExit(f"no layouts under {args.data}/maps/*/layout/")
    print(f"{'layout':8s} {'method':14s} {'rooms':>5s} {'seconds':>8s}  areas m^2 (largest first)")
    for path in layouts:
        occ = OccupancyMap.load(path, LAYOUT_RESOLUTION)
        env = path.stem.replace("_layout", "")
        for method in methods:
            t0 = time.perf_counter()
            rooms = segment_rooms(occ.free, occ.resolution, SegmentConfig(method))
            seconds = time.perf_counter() - t0
            table = room_table(rooms, occ.resolution)
            areas = sorted((r["area_m2"] for r in table), reverse=True)
            cv2.imwrite(str(args.out / f"{env}_{method}.png"), preview(rooms, occ.grid, table))
            print(f"{env:8s} {method:14s} {len(table):5d} {seconds:8.2f}  "
                  + " ".join(f"{a:.1f}" for a in areas[:12]) + (" ..." if len(areas) > 12 else ""))
            assert np.all(rooms[~occ.free] == 0)


if __name__ == "__main__":
    main()
