"""Score the rooms meshmap reads from real floor plans against their truth.json (held-out style).

Usage::

    python benchmarks/real_plans.py [--data ../shared/data/real_plans] [--out DIR]

For every ``cubicasa/*/model.svg`` with a ``truth.json`` beside it (rooms as polygons in SVG user
units with their printed labels, parsed independently of meshmap), the plan is read as ``meshmap
segment`` reads it (:func:`meshmap.layouts.read_layout`, then
:func:`meshmap.transfer.layout_rooms.layout_rooms`) and scored twice: rooms from the drawing first
(what meshmap does), and segmentation alone on the walls with the openings closed (the drawing's
room polygons ignored: what a plan without them gets). Nothing here is tuned on these plans; they
are a development sample, the judging uses others.

Scores, per plan and in total (Bormann et al., ICRA 2016, as ipa_room_segmentation evaluates):

* recall: per truth room, the share of its area covered by the one found room covering most of it;
* precision: per found room, the share of its area inside the one truth room covering most of it;
  both averaged over rooms (a room is its cells on the layout raster, walls excluded);
* count: found rooms / truth rooms;
* names: of the truth rooms with a printed name (``UNDEFINED`` is none), the share whose best
  found room carries that name (case-insensitive).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import cv2
import numpy as np

from meshmap.layouts import LayoutOptions, read_layout
from meshmap.transfer.layout_rooms import layout_rooms
from meshmap.transfer.rooms import preview, room_table
from meshmap.transfer.segment import SegmentConfig

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_plans"


def truth_labels(truth: dict, to_px: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, list[str]]:
    """The truth rooms rasterised (ids 1..N in truth order, smaller rooms over larger) and their printed names."""
    labels = np.zeros(shape, np.int32)
    rooms = truth["rooms"]
    for i in sorted(range(len(rooms)), key=lambda k: -rooms[k]["area"]):
        pts = np.asarray(rooms[i]["points"], float) @ to_px[:2, :2].T + to_px[:2, 2]
        mask = np.zeros(shape, np.uint8)
        cv2.fillPoly(mask, [np.round(pts * 16).astype(np.int32)], 1, cv2.LINE_8, shift=4)
        labels[mask > 0] = i + 1
    names = [r["name_label"] if r["name_label"].strip().upper() != "UNDEFINED" else "" for r in rooms]
    return labels, names


def score(found: np.ndarray, names: dict[int, str], truth: np.ndarray, printed: list[str],
          inside: np.ndarray) -> dict:
    """Recall, precision, count ratio and name share of ``found`` labels against ``truth`` labels."""
    cells = inside & ((found > 0) | (truth > 0))
    f, t = found[cells].astype(np.int64), truth[cells].astype(np.int64)
    overlap = np.zeros((t.max(initial=0) + 1, f.max(initial=0) + 1), np.int64)
    np.add.at(overlap, (t, f), 1)
    gt_ids = [i for i in range(1, overlap.shape[0]) if overlap[i].sum()]
    f_ids = [j for j in range(1, overlap.shape[1]) if overlap[:, j].sum()]
    recall = [overlap[i, 1:].max(initial=0) / overlap[i].sum() for i in gt_ids]
    precision = [overlap[1:, j].max(initial=0) / overlap[:, j].sum() for j in f_ids]
    right = [(names.get(int(np.argmax(overlap[i, 1:])) + 1, "") or "").casefold() == printed[i - 1].casefold()
             for i in gt_ids if printed[i - 1] and overlap[i, 1:].max(initial=0) > 0]
    named = sum(1 for i in gt_ids if printed[i - 1])
    return {"truth": len(gt_ids), "found": len(f_ids), "recall": float(np.mean(recall)) if recall else 0.0,
            "precision": float(np.mean(precision)) if precision else 0.0, "names_right": int(sum(right)),
            "names_printed": named}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--out", type=Path, help="also write each plan's room preview here")
    args = ap.parse_args()
    plans = sorted(p for p in args.data.glob("cubicasa/*/model.svg") if (p.parent / "truth.json").is_file())
    if not plans:
        raise SystemExit(f"no cubicasa/*/model.svg with truth.json under {args.data}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
    header = (f"{'plan':20s} {'rooms from':12s} {'truth':>5s} {'found':>5s} {'count':>6s} {'recall':>6s} "
              f"{'prec.':>6s} {'names':>7s} {'seconds':>7s}")
    print(header)
    totals: dict[str, list[dict]] = {"drawing": [], "segmented": []}
    for path in plans:
        truth = json.loads((path.parent / "truth.json").read_text())
        for mode in ("drawing", "segmented"):
            t0 = time.perf_counter()
            plan = read_layout(path, LayoutOptions())
            if mode == "segmented":
                plan = dataclasses.replace(plan, rooms=[])
            rooms = layout_rooms(plan, SegmentConfig())
            seconds = time.perf_counter() - t0
            gt, printed = truth_labels(truth, plan.drawing_to_pixel, plan.shape)
            s = score(rooms.labels, rooms.names, gt, printed, plan.inside | (rooms.labels > 0) | (gt > 0))
            s["seconds"] = seconds
            totals[mode].append(s)
            print(f"{path.parent.name:20s} {mode:12s} {s['truth']:5d} {s['found']:5d} {s['found'] / s['truth']:6.2f} "
                  f"{s['recall']:6.3f} {s['precision']:6.3f} {s['names_right']:3d}/{s['names_printed']:<3d} "
                  f"{seconds:7.2f}")
            if args.out:
                table = room_table(rooms.labels, plan.resolution, rooms.names, rooms.numbers)
                cv2.imwrite(str(args.out / f"{path.parent.name}_{mode}.png"),
                            preview(rooms.labels, plan.map.grid, table, plan.openings))
    for mode, rows in totals.items():
        truth_n, found_n = sum(r["truth"] for r in rows), sum(r["found"] for r in rows)
        right, printed = sum(r["names_right"] for r in rows), sum(r["names_printed"] for r in rows)
        worst = min(rows, key=lambda r: min(r["recall"], r["precision"]))
        print(f"{'total (worst plan)':20s} {mode:12s} {truth_n:5d} {found_n:5d} {found_n / truth_n:6.2f} "
              f"{np.mean([r['recall'] for r in rows]):6.3f} {np.mean([r['precision'] for r in rows]):6.3f} "
              f"{right:3d}/{printed:<3d} {np.median([r['seconds'] for r in rows]):7.2f}"
              f"   worst: recall {worst['recall']:.3f}, precision {worst['precision']:.3f}")


if __name__ == "__main__":
    main()
