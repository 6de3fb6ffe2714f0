"""Every room of generated floors scanned alone: does ``meshmap align`` place it, list it or refuse it?

    python benchmarks/rooms.py [--cache /tmp/meshmap-rooms] [--only NAME[,NAME]]

A room scanned alone is where the aligner is weakest: a rectangle fits every room of its size, so a floor
of look-alike rooms has many right-looking places and the answer should be ``ambiguous`` listing the
scan's own room, never ``accepted`` somewhere else. ``benchmarks/heldout.py`` scans one room of each
building; this scans every room of 8-40 m^2 of floors it does not use (flats and offices of other seeds,
a longer row of identical offices, a smaller five-fold floor), each with meshmap.synth.generate_scan (the
room alone, furnished, 1 degree of drift), converted by meshmap.convert and again degraded as a phone's
sensor maps (meshmap.synth.degrade, a random level from clean to very noisy), and aligns it to its floor's
layout read as a drawing, as a user's plan is, with the shipped configuration. Nothing is fitted here: the
verdict's bars are those heldout.py fitted on its own buildings, so every number is held out.

Per floor and in total: ``accepted`` right (within 1 m), ``ambiguous`` listing a placement within 1 m,
``ambiguous`` not listing one, ``refused`` with a right placement among those judged and without one,
and ``acc.wrong``: accepted more than 1 m off (a wrong room given as the answer: the failure that must not
happen). Every answer not accepted is aligned again as its message tells the user, with ``--near X Y`` at the
middle of the room scanned (its default radius, 3 m), and counted again: accepted within 1 m; ambiguous still
(a rectangular room fits as well turned round) but accepted once ``--rotation DEG`` of its placement nearest the
truth is added, as the user who picks it from the list and the overlay does; accepted wrong; or still not
accepted, its best placement within 1 m (what ``--force`` would then label with) or not. Then again with
``--room NAME``, the room's name as the floor's NAMES.json gives it (:mod:`meshmap.transfer.room_hint`: the
room as ``meshmap label`` segments the layout), counted the same way, and whether the room so found holds the
truth's middle of the scan. Of the answers so accepted, right and wrong, those that say they were accepted on
the hint alone (``Alignment.on_hint``) are counted: every one should, as only the scans the maps alone do not
accept are aligned again.
Every room of 16-80 m^2 (corridors and halls too) is also scanned in part: the map of the room alone cut to
the half of it at one end of its long axis (``one_end``), clean and degraded, and tabled apart: a user who
scanned one end of a corridor, whose ``--room corridor`` must not exclude the right placement (as ``--near``
at the room's middle, which the scan does not cover, it did).
Scans are made from fixed seeds and cached under --cache.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from heldout import wall_truth  # noqa: E402  (a scan's truth, as heldout.py samples it)
from meshmap.align import align  # noqa: E402
from meshmap.align.hints import Hints  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.errors import MeshmapError  # noqa: E402
from meshmap.layouts import LayoutOptions, read_layout  # noqa: E402
from meshmap.occupancy import UNKNOWN, OccupancyMap  # noqa: E402
from meshmap.transfer.room_hint import room_index  # noqa: E402

SUCCESS = 1.0  # m
AREA = (8.0, 40.0)  # m^2, rooms scanned (smaller ones have too little wall to align; larger are halls)
PART_AREA = (16.0, 80.0)  # m^2, rooms also scanned in part, one end of them (corridors and halls too)
PART = 0.5  # the share of the room's length along its long axis that a part scan explores
COLUMNS = ("accepted", "ambiguous listed", "ambiguous not listed", "refused listed", "refused not listed", "acc.wrong")
NEAR = ("accepted", "accepted choosing the rotation listed", "acc.wrong", "not accepted, best within 1 m",
        "not accepted, best farther")


def floors():
    """The floors scanned: none is one of heldout.py's (other seeds, sizes and repetitions)."""
    from meshmap.synth import apartment_plan, office_plan
    from meshmap.synth.plans import pentagon_plan, row_office_plan

    return {**{f"flat_s{k}": apartment_plan(k, width=w, depth=d)
               for k, (w, d) in ((6, (11.0, 8.5)), (7, (13.0, 9.5)), (8, (10.0, 8.0)))},
            "office_s5": office_plan(5, width=26.0, depth=14.0), "office_s6": office_plan(6),
            "rows_12": row_office_plan(offices=12, office_width=3.2, office_depth=3.8),
            "pentagon_10": pentagon_plan(radius=10.0)}


def room_scans(name: str, plan, cache: Path, seed: int):
    """The floor's layout read as a drawing, and (room name, kind, sensor map, truth src px, truth dst px) of every
    room of ``plan`` in AREA (kinds clean and degraded), and of one end of every room in PART_AREA (part clean and
    part degraded)."""
    from meshmap.convert import convert
    from meshmap.synth import ScanConfig, generate_scan
    from meshmap.synth.degrade import SensorNoise, degrade

    layout = read_layout(plan.save(cache / name / "plan")["yaml"], LayoutOptions(layout_reading="drawing"))
    out = []
    for k, (room, label) in enumerate(sorted(plan.names.items())):
        area = (plan.rooms == room).sum() * plan.resolution ** 2
        whole, part = AREA[0] <= area <= AREA[1], PART_AREA[0] <= area <= PART_AREA[1]
        if not (whole or part):
            continue
        d = cache / name / f"room_{room}"
        if not (d / "truth.npz").is_file():
            scan = generate_scan(plan, ScanConfig(seed=seed + k, scanned_rooms=[room], bend_deg=1.0))
            try:
                result = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
            except MeshmapError as exc:  # a room too small or bare to make a map of
                print(f"  {name} {label}: {exc}", flush=True)
                continue
            src, dst = wall_truth(scan, result.map, layout.map)
            d.mkdir(parents=True, exist_ok=True)
            result.map.save(d / "map.png")
            np.savez(d / "truth.npz", src=src, dst=dst)
        truth = np.load(d / "truth.npz")
        clean = OccupancyMap.load(d / "map.yaml")
        maps = {"clean": (clean, truth["src"], truth["dst"])} if whole else {}
        if part:
            maps["part clean"] = one_end(clean, plan.rooms == room, plan.resolution, truth["src"], truth["dst"])
        for kind, (m, src, dst) in maps.items():
            noise_seed = seed + k + 7 + 100 * kind.startswith("part")
            noisy = degrade(m, SensorNoise.random(np.random.default_rng(noise_seed)), seed=noise_seed)
            out += [(label, kind, m, src, dst), (label, kind.replace("clean", "degraded"), noisy, src, dst)]
    return layout, out


def one_end(sensor: OccupancyMap, room: np.ndarray, res: float, src: np.ndarray, dst: np.ndarray):
    """The sensor map of a whole room cut to the ``PART`` of it at one end of its long axis (what the truth puts
    there, and 0.3 m beyond for the walls across it), with the truth's points there: a user who scanned one end of
    a corridor or a hall. ``room``: the room's layout pixels, ``res`` their metres."""
    rows, cols = np.nonzero(room)
    xy = np.c_[cols, rows].astype(float)
    axis = np.linalg.svd(xy - xy.mean(0), full_matrices=False)[2][0]  # the room's long axis, layout px
    along = (xy - xy.mean(0)) @ axis
    cut = along.min() + PART * (along.max() - along.min())
    truth = Similarity.fit(src, dst)  # sensor px -> layout px (the scan drifts 1 degree: near enough to cut by)
    ij = np.argwhere(np.ones(sensor.shape, bool))
    beyond = (truth(ij[:, ::-1].astype(float)) - xy.mean(0)) @ axis > cut + 0.3 / res
    grid = sensor.grid.copy()
    grid[ij[beyond, 0], ij[beyond, 1]] = UNKNOWN
    kept = (truth(src) - xy.mean(0)) @ axis <= cut
    return OccupancyMap(grid, sensor.resolution, sensor.origin, path=sensor.path), src[kept], dst[kept]


def rms(mapping, src: np.ndarray, dst: np.ndarray, res: float) -> float:
    """RMS error (m) of a mapping of the truth's sensor px ``src`` against their layout px ``dst``."""
    return float(np.sqrt(np.mean(np.sum((mapping(src) - dst) ** 2, 1)))) * res


def outcome(a, src: np.ndarray, dst: np.ndarray, res: float) -> tuple[str, float]:
    """The column of COLUMNS an answer falls in, and the error (m) of the placement given."""
    def error(mapping) -> float:
        return rms(mapping, src, dst, res)

    given = error(a.forward)
    judged = [error(Similarity(np.asarray(h["placement"]["similarity"]))) for h in a.hypotheses if "placement" in h]
    listed = [error(Similarity(np.asarray(p["similarity"]))) for p in a.alternatives]
    if a.status == "accepted":
        return ("accepted" if given < SUCCESS else "acc.wrong"), given
    if a.status == "ambiguous":
        return ("ambiguous listed" if min(listed, default=np.inf) < SUCCESS else "ambiguous not listed"), given
    return ("refused listed" if min(judged, default=np.inf) < SUCCESS else "refused not listed"), given


def middle(sensor: OccupancyMap, layout: OccupancyMap, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """The truth's place of the middle of the scan's explored cells (layout metres)."""
    truth = Similarity.fit(src, dst)
    return layout.pixel_to_world(truth(np.argwhere(~sensor.unknown).mean(0)[::-1][None]))[0]


def near_outcome(sensor: OccupancyMap, layout: OccupancyMap, src: np.ndarray, dst: np.ndarray,
                 near: tuple[float, ...] | None = None, within: np.ndarray | None = None) -> tuple[str, bool]:
    """The answer aligned again with ``--near`` ``near`` (layout metres [, radius]) or ``--room`` (``within``, the
    room's region), as a column of NEAR, and whether it was accepted on the hint alone (``Alignment.on_hint``)."""
    def error(mapping) -> float:
        return rms(mapping, src, dst, layout.resolution)

    a = align(sensor, layout, hints=Hints.from_user(layout, near, within=within))
    if a.status == "ambiguous":  # the user picks the placement that is right from the list
        pick = min(a.alternatives, key=lambda p: error(Similarity(np.asarray(p["similarity"]))))
        chosen = align(sensor, layout, hints=Hints.from_user(layout, near, (pick["rotation_deg"],), within))
        if chosen.status == "accepted":
            return (NEAR[1] if error(chosen.forward) < SUCCESS else NEAR[2]), chosen.on_hint()
    if a.status == "accepted":
        return (NEAR[0] if error(a.forward) < SUCCESS else NEAR[2]), a.on_hint()
    return (NEAR[3] if error(a.forward) < SUCCESS else NEAR[4]), False


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-rooms"))
    parser.add_argument("--only", default="", help="only the floors whose name contains one of these (comma-separated)")
    args = parser.parse_args()
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()[0]:.2f}")
    groups = ("whole rooms", "one end of a room")  # kinds clean and degraded; part clean and part degraded
    tallies = {g: {} for g in groups}  # group -> floor -> Counter of COLUMNS
    errors, near, named, found = ({g: c() for g in groups} for c in (list, Counter, Counter, Counter))
    alone = {g: {"--near": Counter(), "--room": Counter()} for g in groups}  # accepted on the hint alone, by column
    seconds = []
    for i, (name, plan) in enumerate(floors().items()):
        if args.only and not any(o and o in name for o in args.only.split(",")):
            continue
        drawing, scans = room_scans(name, plan, args.cache, seed=700 + 50 * i)
        layout, rooms = drawing.map, room_index(drawing, args.cache / name / "plan" / "names.json")
        for label, kind, sensor, src, dst in scans:
            group = groups[kind.startswith("part")]
            t = time.perf_counter()
            a = align(sensor, layout)
            seconds.append(time.perf_counter() - t)
            column, error = outcome(a, src, dst, layout.resolution)
            tallies[group].setdefault(name, Counter())[column] += 1
            if column == "accepted":
                errors[group].append(error)
            told = by_name = ""
            if column != "accepted":
                at = middle(sensor, layout, src, dst)
                told, on_hint = near_outcome(sensor, layout, src, dst, tuple(at))
                alone[group]["--near"][told] += on_hint
                region = rooms.region(rooms.find(label), layout)
                by_name, on_hint = near_outcome(sensor, layout, src, dst, within=region)
                alone[group]["--room"][by_name] += on_hint
                near[group][told] += 1
                named[group][by_name] += 1
                col, row = np.rint(layout.world_to_pixel(at)).astype(int)
                found[group][bool(region[row, col])] += 1  # the room named (and 0.5 m) holds the scan's middle
            print(f"  {name:12s} {label:14s} {kind:14s} {a.status:9s} {column:20s} {error:7.2f} m, "
                  f"{len(a.alternatives)} listed, {seconds[-1]:.2f} s"
                  + (f"; --near: {told}; --room: {by_name}" if told else ""), flush=True)
    for group in groups:
        rows = tallies[group]
        if not rows:
            continue
        total = sum(rows.values(), Counter())
        print(f"\n{group:17s} {'scans':>5s} " + " ".join(f"{c:>20s}" for c in COLUMNS))
        for name, tally in [*rows.items(), ("total", total)]:
            print(f"{name:17s} {sum(tally.values()):5d} " + " ".join(f"{tally[c]:20d}" for c in COLUMNS))
        if errors[group]:
            print(f"accepted right: median error {np.median(errors[group]):.3f} m, worst {max(errors[group]):.3f} m")
        if near[group]:
            print(f"not accepted, aligned again with --near X Y at the scan's middle ({sum(near[group].values())}): "
                  + ", ".join(f"{near[group][c]} {c}" for c in NEAR))
            print(f"not accepted, aligned again with --room NAME ({sum(named[group].values())}): "
                  + ", ".join(f"{named[group][c]} {c}" for c in NEAR)
                  + f"; the room of that name (and 0.5 m beyond) holds the scan's middle for {found[group][True]} of "
                  f"{sum(found[group].values())}")
            for hint, tally in alone[group].items():  # the user's word, not the maps', made these answers
                print(f"accepted on the hint alone (saying so: Alignment.on_hint), {hint}: "
                      + ", ".join(f"{tally[c]} of the {named_count} {c}" for c in NEAR[:3]
                                  if (named_count := (near if hint == "--near" else named)[group][c])))
    if seconds:
        print(f"align(): median {np.median(seconds):.2f} s; load average after {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
