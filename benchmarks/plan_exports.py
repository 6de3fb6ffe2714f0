"""Floor plans as CAD programs export them, DXF and SVG in several conventions: are they read as the plan they
draw, and do the scans align to them as to the plan's own image?

    python benchmarks/plan_exports.py [--cache /tmp/meshmap-heldout2] [--only NAME[,NAME]] [--export NAME[,NAME]]

heldout.py's generated floors (five flats, an office floor, offices in rows, a mirrored and a five-fold
symmetric floor) and their four scans each (part and one room, clean and degraded; made from heldout.py's
seeds and cached under ``--cache`` as it caches them). Each floor is drawn as vectors from its rasters in the
conventions of :mod:`meshmap.synth.exports`: ``aia-m`` (DXF in metres, AIA layers, room outlines),
``hatch-mm`` (DXF in mm with no $INSUNITS, walls one solid HATCH, German layers), ``weights-cm`` (DXF in cm,
anonymous layers told by line weight, no room outlines), ``block-rotated`` (the whole plan one block in mm,
inserted turned 30 degrees at scale 0.001, every line on the wall layer) and ``plain-svg`` (an SVG in mm,
walls one black path, swings stroked, names as text, no classes).

Each is read by ``meshmap.layouts.read_layout`` with no option. Printed per floor and export: the inside read
against the plan's (m^2), how many of the plan's rooms are named right (``meshmap segment``'s room holding the
room's middle carries its name) and how much of their floor (each cell's room carries its room's name),
whether the plan's units were known; then every scan aligned to it as ``meshmap
align`` aligns (``AlignConfig().for_layout(scale_known)``) and to the plan's own image (heldout.py's layout,
its scale unknown): status and RMS error (m) of the scan's truth (of an ambiguous answer, the listed placement
nearest the truth, its similarity alone). The tallies at the end count right answers accepted, ambiguous and
refused, the scans of an export that could not be read or aligned at all (its one-line error printed), and
answers more than 1 m off. The readers' rules for walls drawn filled, plans drawn as one block,
leaves drawn on the wall layer, untagged swings and doors closing rooms for segmentation were written
while looking at these drawings (development data for them, not held out); nothing was fitted on them.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import heldout as H  # noqa: E402
from plan_drawings import answer, floors  # noqa: E402

from meshmap.align import AlignConfig, align  # noqa: E402
from meshmap.errors import MeshmapError  # noqa: E402
from meshmap.layouts import LayoutOptions, read_layout  # noqa: E402
from meshmap.layouts.texts import parse_label  # noqa: E402
from meshmap.synth.exports import CONVENTIONS, export_plan, plan_vectors  # noqa: E402
from meshmap.transfer.layout_rooms import layout_rooms  # noqa: E402

SUCCESS = 1.0  # m RMS


# ------------------------------------------------------------------ judging
def named_right(layout, plan, rooms, to_drawing) -> tuple[int, float]:
    """How many of the plan's rooms the layout's rooms (``meshmap segment``'s: the drawing's polygons, segmentation
    of the rest, names from the texts) name right (the room holding its middle has its label), and the share of
    the plan's room floor whose layout room has its room's label (each plan cell's middle looked up)."""
    found = layout_rooms(layout)

    def label_of(room: int) -> tuple[str, str]:
        return found.numbers.get(room, ""), found.names.get(room, "")

    count = 0
    for name, _, middle in rooms:
        x, y = (layout.drawing_to_pixel @ np.r_[to_drawing(middle[None])[0], 1.0])[:2]
        label = parse_label(name)
        count += label_of(int(found.labels[int(round(y)), int(round(x))])) == (label.number, label.name)
    rows, cols = np.nonzero(plan.rooms)
    xy = np.c_[to_drawing(plan.layout_map().pixel_to_world(np.c_[cols, rows].astype(float))), np.ones(len(rows))]
    x, y = np.rint((xy @ layout.drawing_to_pixel.T)[:, :2]).astype(int).T
    ok = (x >= 0) & (x < layout.shape[1]) & (y >= 0) & (y < layout.shape[0])
    got = np.zeros(len(rows), int)
    got[ok] = found.labels[y[ok], x[ok]]
    want = {rid: (lab.number, lab.name) for rid, lab in ((r, parse_label(n)) for r, n in plan.names.items())}
    right = [label_of(int(g)) == want[int(t)] for g, t in zip(got, plan.rooms[rows, cols])]
    return count, float(np.mean(right))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-heldout2"))
    parser.add_argument("--only", default="", help="floors whose names contain any of these (comma-separated)")
    parser.add_argument("--export", default=",".join(CONVENTIONS),
                        help=f"of {', '.join(CONVENTIONS)} (comma-separated)")
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    kinds = args.export.split(",")
    rows = {k: [] for k in ["image", *kinds]}
    for name, kind, plan, seed in floors():
        if args.only and not any(part in name for part in args.only.split(",")):
            continue
        b = H.synthetic(name, kind, plan, args.cache, seed)
        truth_inside = plan.inside.sum() * plan.resolution ** 2
        rooms = plan_vectors(plan)[2]
        own = [answer(case, b, AlignConfig()) for case in b.cases]  # the plan's own image, its scale unknown
        rows["image"] += own
        for k in kinds:
            path, to_drawing = export_plan(plan, k, args.cache / f"{name}_export_{k}")
            try:
                layout = read_layout(path, LayoutOptions())
                align(b.cases[0].sensor, layout.map)  # (a layout with no wall surface is refused here)
            except MeshmapError as exc:  # what the user gets: one line, no result
                rows[k] += [("unreadable", np.inf)] * len(b.cases)
                print(f"{name:10s} {k:13s} {exc}", flush=True)
                continue
            read = layout.inside.sum() * layout.map.resolution ** 2
            to_px = lambda xy: (np.c_[to_drawing(xy), np.ones(len(xy))] @ layout.drawing_to_pixel.T)[:, :2]
            world = b.layout.pixel_to_world  # the truth's layout px -> world metres
            exported = H.Building(name, kind, layout.map)
            got = [answer(H.Case(c.building, c.name, c.sensor, c.src, to_px(world(c.dst))), exported,
                          AlignConfig().for_layout(layout.scale_known)) for c in b.cases]
            rows[k] += got
            named, floor = named_right(layout, plan, rooms, to_drawing)
            print(f"{name:10s} {k:13s} inside {read:6.1f} of {truth_inside:6.1f} m^2, rooms named {named:2d} of "
                  f"{len(rooms):2d} ({100 * floor:4.1f} % of their floor), units "
                  f"{'known' if layout.scale_known else 'unknown'} | "
                  + "  ".join(f"{s[:3]} {e:5.2f}/{o[0][:3]} {o[1]:5.2f}" for (s, e), o in zip(got, own)), flush=True)
    for k, got in rows.items():
        right = {s: sum(1 for st, e in got if st == s and e < SUCCESS) for s in ("accepted", "ambiguous", "rejected")}
        unreadable = sum(1 for st, _ in got if st == "unreadable")
        print(f"{k:13s} right place: {right['accepted']} accepted, {right['ambiguous']} ambiguous, "
              f"{right['rejected']} refused; unreadable {unreadable}; more than {SUCCESS:g} m off: "
              f"{sum(1 for st, e in got if e >= SUCCESS and st != 'unreadable')} of "
              f"{len(got)}; median error {np.median([e for st, e in got if st != 'unreadable'] or [np.nan]):.3f} m")


if __name__ == "__main__":
    main()
