"""Held-out evaluation of ``meshmap align`` and its verdict, one building left out at a time.

    python benchmarks/heldout.py [--cache /tmp/meshmap-heldout2] [--only NAME[,NAME]] [--reuse] [--plans DIR]
                                 [--keep-weights] [--known-scale] [--against DIGEST] [--shift PX]

Buildings: Halmstad E5 (office) and HIH (home) with their real sensor maps and
hand-annotated keypoints; the 12 ipa plans (offices, labs) read as drawings by
meshmap.layouts, as a user's plan would be (the scans are made of the whole wall mass,
the alignment sees the wall surfaces facing the inside); generated floors of meshmap.synth: flats of
five sizes (homes), an office floor, a floor of identical offices in rows, a mirrored
floor and a five-fold symmetric (pentagon) floor; and, never fitted on, only judged by the shipped verdict,
the real SVG (CubiCasa5K) and DXF plans of ../shared/data/real_plans read by meshmap.layouts (their scans'
wrong-building cases use the other buildings' layouts), and so is every SVG and DXF plan in ``--plans DIR``
(plans the team has never seen: named ``plan_<file name>``, a home below ``HOME_AREA`` of inside, else an
office, for the fitted buildings their wrong-building cases pair them with; their other wrong-building case is
the next of these plans). Every plan and generated floor gets
two synthetic scans (meshmap.synth.generate_scan: a furnished, bent scan of a connected
part of the rooms, and a scan of one room only) converted to sensor maps by
meshmap.convert, each map also degraded as a phone's sensor maps (meshmap.synth.degrade:
wall dropout, leaks through glass, ragged walls, clutter, holes, specks; a random level
per map): synthetic scans are otherwise far cleaner than real maps; their truth is the scan's wall vertices, in the sensor map and in
the layout. The data are made from fixed seeds and cached under --cache.

Every sensor map is aligned to its own building's layout (right-building cases) and to
the layout of another building of the same kind, homes against homes and offices
against offices (wrong-building cases). Each alignment keeps every placement it judged
(the contenders); the verdict's weights and threshold are then fitted on all buildings
but one (logistic regression of right placements against wrong-building placements,
the threshold just above every wrong-building placement) and the building left out is
judged with them, as the pipeline would (:func:`meshmap.align.verdict.judge`); with
``--keep-weights`` only the two bars are fitted so, the shipped weights kept (as ``--known-scale`` does).

A right-building case succeeds when its best placement is within 1 m RMS of the truth
and accepted; a wrong-building case when it is rejected. "accepted wrong" counts
accepted placements more than 1 m off (wrong building, or the wrong place in the right
one; each is named below the table, with its score and the bar it passed), "refused right"
right-building cases rejected (the user gets nothing although the layout is right), "ambiguous" answers listing several placements. Errors are of the
right-building cases: of the placement given (the nonrigid result) or, for an ambiguous
answer, of the listed placement closest to the truth as the user gets it who chooses it
from the list (aligned again with --near X Y --rotation DEG as listed; its similarity's
error if that is not accepted); "ref" is the best similarity fitted to the truth. Each table ends with what
the nonrigid stage did to the right answers: per building, their median error against that of their similarity
alone (the warp's cross-validation judged by the truth, whatever the verdict). A wrong-building answer that is
ambiguous lists placements a user with the wrong plan may pick: each whose seen walls pass a hint's bar is aligned
again with its place and rotation as hints, and the tables count those accepted so (and how many of them say they
were accepted on the hint alone, ``Alignment.on_hint``). The fit on all buildings is
printed last: it is the shipped VerdictConfig.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from halmstad import ENVS, associations, keypoints, robust_similarity  # noqa: E402

from meshmap.align import AlignConfig, VerdictConfig, align  # noqa: E402
from meshmap.align.fitness import distance_map  # noqa: E402
from meshmap.align.hints import Hints  # noqa: E402
from meshmap.align.optimize import free_side  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.align.config import TERMS  # noqa: E402
from meshmap.align.verdict import distinct, judge  # noqa: E402
from meshmap.errors import MeshmapError  # noqa: E402
from meshmap.layouts import LayoutOptions, read_layout  # noqa: E402
from meshmap.occupancy import UNKNOWN, OccupancyMap  # noqa: E402

SHARED = REPO / ".." / "shared" / "data"
IPA = ["office_a", "office_c", "office_d", "office_f", "office_g", "office_h", "office_i",
       "Freiburg52_scan", "Freiburg101_scan", "lab_a_scan", "lab_d_scan", "lab_f_scan"]
# real SVG and DXF plans (../shared/data/real_plans, a development sample not to tune on): read by
# meshmap.layouts as a user's plan is, scanned, aligned and judged, never fitted on (the school's DXF has no
# walls, only its facade: nothing to align to)
REAL = {"cubicasa_10052": ("home", "cubicasa/colorful_10052/model.svg"),
        "cubicasa_maclaurin": ("home", "cubicasa/maclaurin_example/model.svg"),
        "barcelona_pavilion": ("office", "dxf/barcelona_pavilion_plan.dxf")}
PLAN, PLAN_SUFFIXES = "plan_", (".svg", ".dxf")  # --plans: vector plans, whose units give their size
ENCLOSED = 0.75  # a one-room scan is of a room walled in at least this share of its rim (not a balcony)
HOME_AREA = 300.0  # m^2 of inside: a --plans plan smaller is paired with homes, a larger one with offices
SUCCESS = 1.0  # m RMS
ONE_ROOM = "_room"  # in the name of a one-room scan's case
TRUTH = 0.5  # m RMS: a synthetic scan whose truth no similarity fits better is not a case (its next seed is)
WORSE = 0.002  # m: a warp this much worse than its similarity made the answer worse
BEHIND = 0.1  # m behind a wall's face, across it: where a sensor's hits thin out (:func:`solidity`)
PROFILE = (0.05, 0.1, 0.15, 0.2, 0.3)  # m behind the face (:func:`wall_profile`), a cell or more of every map
FACE = 1.5  # cells from free space: a wall's face (next to it, or diagonally)
# what each term means for a right placement: more fitness, walls explained, area seen and floor bounded speak for
# it, more contradiction and distortion against it
SIGNS = np.array([1, 1, -1, 1, -1, 1, 1, 1])


@dataclass
class Case:
    building: str
    name: str
    sensor: OccupancyMap
    src: np.ndarray  # (N, 2) sensor px with known layout positions ...
    dst: np.ndarray  # ... (N, 2) layout px of the right building


@dataclass
class Building:
    name: str
    kind: str  # home or office
    layout: OccupancyMap
    cases: list[Case] = field(default_factory=list)
    fitted_on: bool = True  # False: never in a fit of the verdict, only judged (by the shipped one)
    scale_known: bool = False  # its layout's units give its size (``Layout.scale_known``): searched as align does


@dataclass
class Result:
    case: str
    building: str  # whose sensor map
    layout: str  # whose layout
    right: bool  # the layout is the sensor map's own building
    placements: list[dict]  # every contender: terms, x, y, rotation_deg, error (m, right cases) ...
    best_error: float  # m, the pipeline's answer (nonrigid) when its best placement is chosen
    reference: float  # m, the best similarity fitted to the truth
    seconds: float
    chosen: dict | None = None  # right cases: {placement index: [status, error m]} of each placement within
    # SUCCESS of the truth chosen as a user would from an ambiguous answer's list (--near X Y --rotation DEG)
    near: float | None = None  # right cases: m, the error of the best placement with --near at the scan's true
    # middle, as a user who knows the room gets it with --near X Y --force from a refusal
    similarity_error: float | None = None  # right cases: m, the best placement's similarity alone (before the
    # warp), to tell what the nonrigid stage did
    picked: dict | None = None  # wrong-building cases: {placement index: [status, on the hint alone]} of each
    # placement whose seen walls pass the hint's bar, aligned again as the user with the wrong plan who picks it
    # from the list does (--near X Y --rotation DEG)


# ------------------------------------------------------------------ data
def drawing(path: Path, resolution: float = 0.05) -> tuple[OccupancyMap, OccupancyMap, bool]:
    """A plan read as users' plans are (meshmap.layouts, a bare image is a drawing): the map align sees
    (occupied = wall surfaces facing the inside), the plan the scans are made of (its whole wall mass, its
    doors and windows gaps a scan walks and sees through) and whether its units give its size."""
    layout = read_layout(path, LayoutOptions(resolution=resolution))
    mass = OccupancyMap.from_masks(layout.walls, layout.inside | layout.openings, resolution, origin=layout.map.origin)
    return layout.map, mass, layout.scale_known


def halmstad(env: str, kind: str, n: int) -> Building:
    data, res = SHARED / "halmstad", 0.02
    layout = OccupancyMap.load(data / "maps" / env / "layout" / f"{env}_layout.png", res)
    kl = keypoints(data, f"{env}_layout", layout.shape[0])
    b = Building(env, kind, layout)
    for i in range(1, n + 1):
        name = f"{env}_{i:02d}"
        sensor = OccupancyMap.load(data / "maps" / env / "pseudo_occupancy" / f"{name}.png", res)
        ks = keypoints(data, name, sensor.shape[0])
        a = associations(data, name, f"{env}_layout")
        _, keep = robust_similarity(ks[a[:, 0]], kl[a[:, 1]])
        b.cases.append(Case(env, name, sensor, ks[a[keep, 0]], kl[a[keep, 1]]))
    return b


def synthetic(name: str, kind: str, plan, cache: Path, seed: int, layout: OccupancyMap | None = None) -> Building:
    """Two scans of a plan (part of it, furnished and bent; one room), converted to sensor maps, cached, and
    both maps again with a real sensor's faults (meshmap.synth.degrade, a random level from clean to very noisy).

    The layout aligned to is ``layout`` (the plan's own drawing) or the plan saved as a map and read
    as a drawing, as a user's layout would be."""
    from meshmap.convert import convert
    from meshmap.synth import ScanConfig, generate_scan
    from meshmap.synth.degrade import SensorNoise, degrade

    if layout is None:
        saved = plan.save(cache / f"{name}_plan")
        layout = read_layout(saved["yaml"], LayoutOptions(layout_reading="drawing")).map
    b = Building(name, kind, layout)
    areas = {r: (plan.rooms == r).sum() * plan.resolution ** 2 for r in plan.names}
    rooms = ([r for r, a in areas.items() if 10 <= a <= 80 and enclosed(plan, r) >= ENCLOSED]
             or [max(areas, key=areas.get)])
    fraction = (0.25, 0.45) if len(areas) > 12 else (0.5, 0.7)
    for what in ("part", "room"):
        d = cache / f"{name}_{what}"
        for attempt in range(5):
            if (d / "truth.npz").is_file():
                break
            s = seed + 1000 * attempt
            cfg = (ScanConfig(seed=s, scanned_fraction=fraction) if what == "part" else
                   ScanConfig(seed=s + 1, scanned_rooms=[int(np.random.default_rng(s).choice(rooms))], bend_deg=1.0))
            scan = generate_scan(plan, cfg)
            try:
                result = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
                if result.map.occupied.sum() < 250:  # 12.5 m of wall at 0.05 m: a 10 m^2 room has 13 m
                    raise MeshmapError(None, f"{result.map.occupied.sum()} occupied cells")
            except MeshmapError as exc:  # a laser map's tiny rooms: no floor, no walls
                print(f"  {name} {what} seed {s}: {exc}; the next seed", flush=True)
                continue
            src, dst = wall_truth(scan, result.map, layout)
            ref = np.sqrt(np.mean(np.sum((Similarity.fit(src, dst)(src) - dst) ** 2, 1))) * layout.resolution
            if ref > TRUTH:  # seen in one-room scans of halls: to look into in convert; no case to judge by
                print(f"  {name} {what} seed {s}: its truth fits no similarity within {ref:.2f} m; the next seed")
                continue
            d.mkdir(parents=True, exist_ok=True)
            result.map.save(d / "map.png")
            np.savez(d / "truth.npz", src=src, dst=dst)
        t = np.load(d / "truth.npz")
        b.cases.append(Case(name, f"{name}_{what}", OccupancyMap.load(d / "map.yaml"), t["src"], t["dst"]))
    for k, clean in enumerate(list(b.cases)):  # each again as a phone's sensor would map it, at a random level
        rng = np.random.default_rng(seed + 10 * k + 7)
        noisy = degrade(clean.sensor, SensorNoise.random(rng), seed=seed + 10 * k + 7)
        b.cases.append(Case(name, f"{clean.name}_noisy", noisy, clean.src, clean.dst))
    return b


def wall_truth(scan, sensor: OccupancyMap, layout: OccupancyMap) -> tuple[np.ndarray, np.ndarray]:
    """A scan's truth: 3000 of its wall vertices (a fixed choice), in the sensor map made of it and in the
    layout (sensor px, layout px)."""
    from meshmap.label import mesh_to_pixels
    from meshmap.synth import WALL

    wall = np.flatnonzero(scan.kind == WALL)
    wall = wall[np.random.default_rng(0).choice(len(wall), min(3000, len(wall)), replace=False)]
    return mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])


def solidity(sensor: OccupancyMap, depth: float = BEHIND, band: float = 0.1) -> float:
    """The share of the walls' cells next to free space (within ``band`` m of it) whose cell ``depth`` m behind,
    across the wall away from the free space, is occupied too: how deep a wall's band of hits stays solid. A
    sensor's hits thin out behind the face (the Halmstad maps: 0.20-0.47); ``degrade`` grows walls evenly, above
    level 0.5 solider than any real map's."""
    return float(behind(sensor, (depth,), band)[0])


def wall_profile(sensor: OccupancyMap, depths: tuple[float, ...] = PROFILE) -> np.ndarray:
    """The share of the wall cells on a face (a cell, or a diagonal one, from free space) whose cell each of
    ``depths`` m behind, across the wall, is occupied too (:func:`behind`): how a wall's hits thin out behind it."""
    return behind(sensor, depths, FACE * sensor.resolution)


def behind(sensor: OccupancyMap, depths: tuple[float, ...], band: float) -> np.ndarray:
    """For each of ``depths`` (m), the share of the walls' cells within ``band`` m of free space whose cell that
    far behind, across the wall away from the free space, is occupied too (0 where no cell is seen)."""
    to_free = distance_map(sensor.free)
    seen = np.argwhere(sensor.occupied & (to_free <= sensor.metres_to_pixels(band)))[:, ::-1].astype(float)
    if not len(seen):
        return np.zeros(len(depths))
    sides = free_side(seen, to_free)
    facing = sides.any(1)  # (a cell with free space either way has no way behind it)
    seen, sides = seen[facing], sides[facing]
    h, w = sensor.shape
    out = []
    for depth in depths:
        q = np.rint(seen - sides * sensor.metres_to_pixels(depth)).astype(int)
        q = q[(q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)]
        out.append(float(sensor.occupied[q[:, 1], q[:, 0]].mean()) if len(q) else 0.0)
    return np.array(out)


def shifted(case: Case, px: int) -> Case:
    """The case with its sensor map's cells moved ``px`` cells right and down (unknown cells added above and left)
    and its truth with them: the same scan, its cells elsewhere on the search's grid."""
    grid = np.pad(case.sensor.grid, ((px, 0), (px, 0)), constant_values=UNKNOWN)
    return replace(case, sensor=replace(case.sensor, grid=grid, path=None), src=case.src + px)


def enclosed(plan, room: int) -> float:
    """The share of a room's rim that is wall or door: a balcony, terrace or carport open to the outside
    has little, and a scan of it alone no walls to align."""
    inner = plan.rooms == room
    rim = (cv2.dilate(inner.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0) & ~inner
    return float((plan.walls | plan.doors)[rim].mean())


def buildings(cache: Path, plans: Path | None = None) -> list[Building]:
    from meshmap.synth import apartment_plan, office_plan, plan_from_layout
    from meshmap.synth.plans import mirrored_plan, pentagon_plan, row_office_plan

    out = []
    if (SHARED / "halmstad" / "maps").is_dir():
        out += [halmstad("E5", "office", 14), halmstad("HIH", "home", 4)]
    for k, name in enumerate(IPA):
        path = SHARED / "ipa_floorplans" / f"{name}.png"
        if path.is_file():
            seen, mass, _ = drawing(path)  # a bare image: its scale unknown
            out.append(synthetic(name, "office", plan_from_layout(mass), cache, 100 + k, layout=seen))
    flats = [(12.0, 9.0), (9.0, 7.0), (15.0, 11.0)]
    out += [synthetic(f"flat_{k + 1}", "home", apartment_plan(k + 1, width=w, depth=d), cache, 200 + k)
            for k, (w, d) in enumerate(flats)]
    out += [synthetic("office_gen", "office", office_plan(1, width=24.0, depth=14.0), cache, 300),
            synthetic("rows", "office", row_office_plan(), cache, 301),
            synthetic("mirror", "office", mirrored_plan(office_plan(2, width=22.0)), cache, 302),
            synthetic("pentagon", "office", pentagon_plan(), cache, 303)]
    # more homes (last, to leave the other buildings' pairings as they were): with four, a building held out
    # leaves too few wrong placements in homes to fit its threshold on
    out += [synthetic(f"flat_{k + 1}", "home", apartment_plan(k + 1, width=w, depth=d), cache, 200 + k)
            for k, (w, d) in ((3, (13.5, 10.0)), (4, (10.5, 8.0)))]
    for k, (name, (kind, path)) in enumerate(REAL.items()):
        if (SHARED / "real_plans" / path).is_file():
            seen, mass, known = drawing(SHARED / "real_plans" / path)
            out.append(replace(synthetic(name, kind, plan_from_layout(mass), cache, 400 + k, layout=seen),
                               fitted_on=False, scale_known=known))
    unseen = sorted(p for p in (plans.iterdir() if plans else []) if p.suffix.lower() in PLAN_SUFFIXES)
    for k, path in enumerate(unseen):
        seen, mass, known = drawing(path)
        kind = "home" if seen.free.sum() * seen.resolution ** 2 < HOME_AREA else "office"
        out.append(replace(synthetic(f"{PLAN}{path.stem}", kind, plan_from_layout(mass), cache, 500 + k, layout=seen),
                           fitted_on=False, scale_known=known))
    return out


# ------------------------------------------------------------------ aligning
def code_version() -> str:
    """A digest of the alignment code: cached alignments are reused only by the code that made them."""
    import hashlib

    files = sorted((REPO / "meshmap").rglob("*.py"))
    return hashlib.sha1(b"".join(f.read_bytes() for f in files)).hexdigest()[:12]


def run(bs: list[Building], only: str, cache: Path, reuse: bool = False) -> list[Result]:
    """Every case of the buildings named in ``only`` against its own layout and another building's; each
    alignment saved under ``cache`` and, with ``reuse``, read from there when a run saved it."""
    by_kind = {k: [b for b in bs if b.kind == k and b.fitted_on] for k in ("home", "office")}
    real = [b for b in bs if not b.fitted_on]
    results = []
    for b in bs:
        if not any(part in b.name for part in only.split(",")):
            continue
        others = [o for o in by_kind[b.kind] if o is not b]
        for j, case in enumerate(b.cases):
            wrong = [others[(bs.index(b) + j) % len(others)]]
            group = [o for o in real if o.name.startswith(PLAN) == b.name.startswith(PLAN)]  # --plans apart
            if b in group and len(group) > 1:  # and another real plan's, which its units have searched at scale ~1
                wrong.append(group[(group.index(b) + 1) % len(group)])
            for layout_of in (b, *wrong):
                path = cache / f"{case.name}__{layout_of.name}.json"
                cached = reuse and path.is_file()
                r = Result(**json.loads(path.read_text())) if cached else one(case, layout_of, layout_of is b)
                if r.right and r.chosen is None:  # (alignments cached before the choice was measured have none)
                    r.chosen, cached = choose(case, layout_of, r.placements), False
                if r.right and r.near is None:  # (nor the hint at the truth)
                    r.near, cached = hinted(case, layout_of), False
                if not r.right and r.picked is None:  # (nor the wrong plan's placements picked)
                    r.picked, cached = pick(case, layout_of, r.placements), False
                if not cached:
                    path.write_text(json.dumps(r.__dict__, default=float))
                results.append(r)
                print(f"  {case.name:24s} -> {layout_of.name:16s} {'error %6.2f m' % r.best_error if r.right else '':14s}"
                      f" {len(r.placements)} placements, {r.seconds:.2f} s", flush=True)
    return results


def config(b: Building) -> AlignConfig:
    """What ``meshmap align`` searches with on the layout of ``b``."""
    return AlignConfig().for_layout(b.scale_known)


def one(case: Case, b: Building, right: bool) -> Result:
    t = time.perf_counter()
    a = align(case.sensor, b.layout, config(b))
    seconds = time.perf_counter() - t
    placements = []
    for h in a.hypotheses:
        if "placement" not in h:
            break
        p = dict(h["placement"])
        p["error"] = rms(case, b, Similarity(np.array(p["similarity"]))) if right else float("inf")
        placements.append(p)
    best = next(i for i, p in enumerate(placements) if np.allclose(p["similarity"], a.similarity))
    similarity_error = placements[best]["error"] if right else None
    placements[best]["error"] = rms(case, b, a.forward) if right else float("inf")
    return Result(case.name, case.building, b.name, right, placements, placements[best]["error"],
                  rms(case, b, Similarity.fit(case.src, case.dst)) if right else float("nan"), seconds,
                  choose(case, b, placements) if right else None, hinted(case, b) if right else None,
                  similarity_error, None if right else pick(case, b, placements))


def choose(case: Case, b: Building, placements: list[dict]) -> dict:
    """What a user gets who picks each right placement (within SUCCESS) from the list: aligned again with its
    place and rotation as hints, the status and the error of the answer (nonrigid stage included)."""
    out = {}
    for i, p in enumerate(placements):
        if p["error"] < SUCCESS:
            a = chosen(case, b, p)
            out[str(i)] = [a.status, rms(case, b, a.forward)]
    return out


def pick(case: Case, b: Building, placements: list[dict]) -> dict:
    """What a user with the wrong plan gets who picks a placement from the list: each placement judged whose seen
    walls pass the shipped hint's bar (the others a hint cannot accept; which are listed depends on the held-out
    fold's verdict, judged later) aligned again so, its status and whether it was accepted on the hint alone
    (``Alignment.on_hint``)."""
    cfg, out = config(b).verdict, {}
    for i, p in enumerate(placements):
        if cfg.fit(list(p["terms"].values()), seen=True) > cfg.hint_threshold:
            a = chosen(case, b, p)
            out[str(i)] = [a.status, a.on_hint()]
    return out


def chosen(case: Case, b: Building, p: dict):
    """The alignment of ``case`` to ``b`` with the placement ``p``'s place and rotation as hints."""
    return align(case.sensor, b.layout, config(b),
                 hints=Hints.from_user(b.layout, (p["x"], p["y"]), (p["rotation_deg"],)))


def hinted(case: Case, b: Building) -> float:
    """m, the error of what a user who knows the room gets: aligned with --near at where the truth puts the
    middle of the scan's explored cells (the point a placement is listed by), the best placement taken."""
    centre = np.argwhere(~case.sensor.unknown).mean(0)[::-1][None]
    x, y = b.layout.pixel_to_world(Similarity.fit(case.src, case.dst)(centre)).ravel()
    return rms(case, b, align(case.sensor, b.layout, config(b), hints=Hints.from_user(b.layout, (x, y))).forward)


def rms(case: Case, b: Building, mapping) -> float:
    """m RMS of ``mapping`` (sensor px -> layout px) against the case's truth."""
    return float(np.sqrt(np.mean(np.sum((mapping(case.src) - case.dst) ** 2, 1)))) * b.layout.resolution


# ------------------------------------------------------------------ the verdict, fitted and judged
def regressed_weights(results: list[Result]) -> tuple[float, ...]:
    """:func:`fit`'s weights: the logistic regression, a term against its meaning left out, unit L1 norm."""
    pos = [p for r in results if r.right for p in r.placements if p["error"] < SUCCESS]
    neg = [p for r in results if not r.right for p in r.placements]
    X = np.array([list(p["terms"].values()) for p in pos + neg])
    y = np.r_[np.ones(len(pos)), np.zeros(len(neg))]
    used = np.ones(X.shape[1], bool)
    while True:  # a term whose weight comes out against its meaning is left out: it fits these buildings only
        weights = np.zeros(X.shape[1])
        weights[used] = logistic(X[:, used], y)
        wrong = used & (np.sign(weights) != SIGNS)
        if not wrong.any():
            break
        used &= ~wrong
    return tuple(round(float(v), 4) for v in weights / np.abs(weights).sum())  # unit L1 norm: readable


def fit(results: list[Result], base: VerdictConfig, nested: bool = True, learn_weights: bool = True) -> VerdictConfig:
    """Weights by logistic regression of right placements (< 1 m) against wrong-building ones; then the
    threshold at which the answers (:func:`judge`, ambiguity included) accept no wrong placement and the
    most right ones, raised by the margin a nested leave-one-building-out says a building it was not
    fitted on needs (:func:`margin`); and the fit threshold (on the score without its evidence) at which the
    most right-building cases are not refused and wrong-building ones rejected (each bar the middle of its
    best range). Wrong places in the right building are left out of the regression (in a symmetric floor
    they look exactly right; the ambiguity rule answers for them) but not out of the thresholds.
    ``learn_weights`` False keeps ``base``'s weights and fits the bars alone (``--known-scale``)."""
    cfg = replace(base, weights=regressed_weights(results)) if learn_weights else base
    a = Answers.of(results, cfg)

    def best_of(of, key) -> float:
        """The middle of the range of bars (between each two values ``of`` takes on the placements, and one
        beyond either end) whose tallies ``key`` ranks best; ``of(bars)`` gives the tallies at each."""
        v = np.unique([getattr(cfg, of)(list(p["terms"].values())) for r in results for p in r.placements])
        bars = np.r_[v[0] - 1e-3, (v[1:] + v[:-1]) / 2, v[-1] + 1e-3]
        ranks = key(a.tallies(cfg, **{of: bars}))
        top = np.flatnonzero(ranks == ranks.max())
        return round(float(bars[top[len(top) // 2]]), 4)

    # to accept: no wrong placement, then the most right ones (nothing rejected meanwhile: the rest is ambiguous)
    cfg = replace(cfg, fit_threshold=-np.inf)
    threshold = best_of("score", lambda c: (c[:, 1] == 0) * 1e6 + c[:, 0])
    threshold += margin(results, base, learn_weights) if nested else 0.0
    cfg = replace(cfg, threshold=round(threshold, 4))
    # to fit: the most right-building cases not refused and wrong-building ones rejected
    return replace(cfg, fit_threshold=best_of("fit", fit_objective))


def fit_objective(tallies: np.ndarray) -> np.ndarray:
    """What the fit bar is fitted to, per row of :meth:`Answers.tallies`: successes less right cases refused."""
    return tallies[:, 0] - tallies[:, 2]


def fit_plateau(results: list[Result], cfg: VerdictConfig, within: int = 2) -> tuple[float, float, int, int]:
    """How sharply the fit bar is fitted: the lowest and highest fit bars (``cfg``'s weights and accepting bar)
    whose objective in :func:`fit` (right-building cases not refused and wrong-building ones rejected) comes
    within ``within`` cases of its best, with the objective's best and its least over those bars. A plateau
    wide against the placements' spread lets third-decimal changes in them move the bar fitted."""
    a = Answers.of(results, cfg)
    bars = np.unique([cfg.fit(list(p["terms"].values())) for r in results for p in r.placements])
    key = fit_objective(a.tallies(cfg, fit=bars))
    near = bars[key >= key.max() - within]
    between = key[(bars >= near.min()) & (bars <= near.max())]
    return float(near.min()), float(near.max()), int(key.max()), int(between.min())


def margin(results: list[Result], base: VerdictConfig, learn_weights: bool = True) -> float:
    """How far above its fitted value the accepting threshold must be for no building to have a wrong
    placement accepted when it is held out of the fit: each building of ``results`` is left out of a fit on
    the others (weights and threshold) and judged with it, and the largest raise it needs is the margin.

    A threshold fitted just above every wrong placement it was fitted on is at the edge of what a building
    it has not seen may bring (a small flat inside another, scoring past it); the margin is that edge's
    width, estimated on the fitting set alone, so the building the outer fit holds out never sets it."""
    names = list(dict.fromkeys(r.building for r in results))
    raises = np.arange(0.0, 0.3, 1e-3)
    need = 0.0
    for b in names:
        inner = [r for r in results if b not in (r.building, r.layout)]
        held = [r for r in results if r.building == b]
        if not inner:
            continue
        cfg = fit(inner, base, nested=False, learn_weights=learn_weights)
        wrong = Answers.of(held, cfg).tallies(replace(cfg, fit_threshold=-np.inf), score=cfg.threshold + raises)[:, 1]
        need = max(need, float(raises[np.argmax(wrong == 0)]) if (wrong == 0).any() else raises[-1])
    return need


@dataclass
class Answers:
    """What :func:`judge` decides on, per result, for weights fixed: the best placement's score and fit, the
    best score of a placement distinct from it (its rivals), whether the best is right (within SUCCESS of
    the truth) and the case is of the right building; :meth:`tallies` answers for many bars at once."""

    score: np.ndarray
    fit: np.ndarray
    rival: np.ndarray
    ok: np.ndarray
    right: np.ndarray

    @classmethod
    def of(cls, results: list[Result], cfg: VerdictConfig) -> "Answers":
        rows = []
        for r in results:
            scores = [cfg.score(list(p["terms"].values())) for p in r.placements]
            best = int(np.argsort(scores, kind="stable")[::-1][0])
            rivals = [s for p, s in zip(r.placements, scores) if p is not r.placements[best]
                      and distinct(p, r.placements[best], cfg)]
            rows.append((scores[best], cfg.fit(list(r.placements[best]["terms"].values())), max(rivals, default=-np.inf),
                         r.placements[best]["error"] < SUCCESS, r.right))
        return cls(*map(np.array, zip(*rows)))

    def tallies(self, cfg: VerdictConfig, score=None, fit=None) -> np.ndarray:
        """(bars, 4): success, accepted wrong, refused right, ambiguous, summed over the results, for each of
        the accepting bars ``score`` (or ``cfg.threshold``) with each fit bar ``fit`` (or ``cfg.fit_threshold``).
        As :func:`judge`: accepted when the best passes and no distinct placement scores above ``close``."""
        t = np.atleast_1d(cfg.threshold if score is None else score)[:, None]
        f = np.atleast_1d(cfg.fit_threshold if fit is None else fit)[:, None]
        passes = self.score > t
        close = self.score - np.maximum(cfg.ambiguity * (self.score - t), cfg.ambiguity_margin)
        accepted = passes & (self.rival <= close)
        accepted, rejected = np.broadcast_arrays(accepted, ~passes & (self.fit <= f))
        return np.stack([np.where(self.right, accepted & self.ok, rejected), accepted & ~self.ok,
                         rejected & self.right, ~accepted & ~rejected], -1).sum(1)


def logistic(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Weights (in the terms' own units) of a class-balanced logistic regression of y on X, a little L2."""
    mu, sd = X.mean(0), X.std(0) + 1e-9
    Z = np.c_[(X - mu) / sd, np.ones(len(X))]
    w = np.zeros(Z.shape[1])
    balance = np.where(y == 1, 0.5 / max(y.sum(), 1), 0.5 / max((1 - y).sum(), 1))  # both classes weigh alike
    for _ in range(50):  # Newton's method; the L2 term keeps separable data finite
        p = 1 / (1 + np.exp(-Z @ w))
        grad = Z.T @ (balance * (p - y)) + 1e-3 * np.r_[w[:-1], 0]
        hess = (Z * (balance * p * (1 - p))[:, None]).T @ Z + 1e-3 * np.diag(np.r_[np.ones(len(w) - 1), 0])
        w -= np.linalg.solve(hess, grad)
    return w[:-1] / sd


def tallies(r: Result, status: str, error: float) -> np.ndarray:
    """success, accepted wrong, refused right, ambiguous (0 or 1 each) of one answer."""
    ok = error < SUCCESS
    return np.array([(status == "accepted" and ok) if r.right else status == "rejected",
                     status == "accepted" and not ok, status == "rejected" and r.right, status == "ambiguous"])


def outcome(r: Result, cfg: VerdictConfig) -> tuple[str, float]:
    """The answer for ``r`` under ``cfg``: its status and error, that of the placement it gives or, when
    ambiguous, of the listed placement closest to the truth as the user gets it who chooses it (:func:`choose`;
    its similarity's when that choice is not accepted)."""
    i, status, rivals = judge(r.placements, cfg)
    j = min([i] + rivals, key=lambda j: r.placements[j]["error"])
    got = (r.chosen or {}).get(str(j)) if status == "ambiguous" else None
    return status, got[1] if got and got[0] == "accepted" else r.placements[j]["error"]


def table(results: list[Result], names: list[str], fitted: dict[str, VerdictConfig]) -> None:
    head = (f"{'held out':16s} {'cases':>5s} {'success':>7s} {'acc.wrong':>9s} {'ref.right':>9s} {'ambig':>5s} "
            f"{'median m':>8s} {'worst m':>7s} {'ref m':>6s} {'median s':>8s}")
    print(head)
    for name in names + ["total"]:
        mine = [r for r in results if r.building == name or (name == "total" and r.building in names)]
        if not mine:
            continue
        counts = np.zeros(4, int)  # success, accepted wrong, refused right, ambiguous
        errors, refs = [], []
        for r in mine:
            status, error = outcome(r, fitted[r.building])
            counts += tallies(r, status, error)
            if r.right:
                errors.append(error)
                refs.append(r.reference)
        print(f"{name:16s} {len(mine):5d} {counts[0]:7d} {counts[1]:9d} {counts[2]:9d} {counts[3]:5d} "
              f"{np.median(errors):8.3f} {np.max(errors):7.2f} {np.median(refs):6.3f} "
              f"{np.median([r.seconds for r in mine]):8.2f}")
    wrong = []  # each accepted wrong answer, with its score and the bar it passed
    for r in results:
        if r.building in names and tallies(r, *outcome(r, fitted[r.building]))[1]:
            i = judge(r.placements, fitted[r.building])[0]
            off = f"{r.placements[i]['error']:.2f} m off" if r.right else "another building"
            wrong.append(f"{r.case} -> {r.layout} ({off}, score "
                         f"{fitted[r.building].score(list(r.placements[i]['terms'].values())):.4f} > "
                         f"{fitted[r.building].threshold:.4f})")
    if wrong:
        print(f"accepted wrong: {'; '.join(wrong)}")
    refused = [r for r in results if r.building in names and r.right and outcome(r, fitted[r.building])[0] == "rejected"]
    one_room = [r for r in refused if ONE_ROOM in r.case]
    found = [r for r in one_room if min(p["error"] for p in r.placements) < SUCCESS]
    print(f"refused right: {len(refused)}, of them {len(one_room)} one-room scans ({len(found)} with a placement "
          f"within {SUCCESS:g} m among those judged, {len(one_room) - len(found)} without)")
    if refused:  # which: the answer given and the nearest of those judged, in m, and how many were
        print("  " + "; ".join(f"{r.case} {r.best_error:.2f} (nearest judged {min(p['error'] for p in r.placements):.2f} "
                               f"of {len(r.placements)})" for r in refused))
    near = [r.near for r in refused if r.near is not None]
    if near:
        print(f"refused right, told where the scan was made (--near X Y at its true middle, --force): "
              f"{sum(e < SUCCESS for e in near)} of {len(near)} within {SUCCESS:g} m "
              f"(median error {np.median([e for e in near if e < SUCCESS] or [np.nan]):.3f} m)")
    ambiguous, chosen = 0, []  # errors of the right listed placements that, chosen, are accepted
    for r in results:
        if r.building in names and r.right:
            i, status, rivals = judge(r.placements, fitted[r.building])
            if status == "ambiguous":
                ambiguous += 1
                chosen += [got[1] for j, got in (r.chosen or {}).items() if int(j) in [i] + rivals and got[0] == "accepted"]
    print(f"ambiguous right: {ambiguous}, of them {len(chosen)} list a right placement that, chosen (--near X Y "
          f"--rotation DEG as listed), is accepted" + (f" (median error {np.median(chosen):.3f} m)" if chosen else ""))
    listing, taken = [], []  # wrong-building answers ambiguous: does one of their listed placements pass a hint's
    # bar, and what does the user with the wrong plan who picks each get?
    for r in results:
        if r.building in names and not r.right:
            cfg = fitted[r.building]
            i, status, rivals = judge(r.placements, cfg)
            if status == "ambiguous":
                listing.append(any(cfg.fit(list(r.placements[j]["terms"].values()), seen=True) > cfg.hint_threshold
                                   for j in [i] + rivals))
                got = [(r.picked or {}).get(str(j)) for j in [i] + rivals]
                taken.append([on_hint for status, on_hint in filter(None, got) if status == "accepted"])
    print(f"ambiguous wrong-building: {len(listing)}, of them {sum(listing)} listing a placement whose seen walls pass "
          f"a hint's bar; picked from the list (--near X Y --rotation DEG), {sum(map(bool, taken))} of them have one "
          f"accepted ({sum(map(len, taken))} placements, {sum(map(sum, taken))} on the hint alone, saying so)")
    above = []
    for name in names:  # the median error of the scans of several rooms against the best similarity's
        mine = [r for r in results if r.building == name and r.right and ONE_ROOM not in r.case]
        median = np.median([outcome(r, fitted[name])[1] for r in mine])
        if median > np.median([r.reference for r in mine]):
            above.append(f"{name} {median:.3f} > {np.median([r.reference for r in mine]):.3f}")
    print(f"scans of several rooms: median error above the best similarity's on {len(above)} of {len(names)} "
          f"buildings{': ' + ', '.join(above) if above else ''}")
    warp_against_similarity(results, names)


def warp_measured(r: Result) -> bool:
    """A right answer (the best placement within SUCCESS, whatever the verdict said of it) whose similarity
    alone's error was kept: what :func:`warp_worse` can judge."""
    return r.right and r.similarity_error is not None and r.best_error < SUCCESS


def warp_worse(r: Result, worse: float = WORSE) -> bool:
    """The nonrigid stage made the answer ``r`` (:func:`warp_measured`) more than ``worse`` m worse."""
    return r.best_error > r.similarity_error + worse


def warp_against_similarity(results: list[Result], names: list[str], worse: float = WORSE) -> None:
    """What the nonrigid stage did to the right answers (:func:`warp_measured`): each building's median error
    against its similarity alone's, and the cases it made worse by more than ``worse`` m. The verdict does not
    enter: this is the warp's cross-validation judged by the truth."""
    mine = {name: [r for r in results if r.building == name and warp_measured(r)] for name in names}
    measured = [name for name in names if mine[name]]
    if not measured:  # (alignments cached before the similarity's error was kept)
        return
    medians = {name: (np.median([r.best_error for r in mine[name]]),  # the warp's, the similarity's
                      np.median([r.similarity_error for r in mine[name]])) for name in measured}
    above = [f"{name} {warp:.3f} > {alone:.3f}" for name, (warp, alone) in medians.items() if warp > alone]
    cases = [r for name in measured for r in mine[name]]
    hurt = [f"{r.case} {r.best_error:.3f} > {r.similarity_error:.3f}" for r in cases if warp_worse(r, worse)]
    print(f"the warp against the similarity alone (right answers): median error above it on {len(above)} of "
          f"{len(measured)} buildings{': ' + ', '.join(above) if above else ''}; {len(hurt)} of {len(cases)} "
          f"answers more than {1000 * worse:g} mm worse{': ' + ', '.join(hurt) if hurt else ''}")


def against(results: list[Result], other: Path, by: float = 0.002) -> None:
    """Each right-building answer (the pipeline's, nonrigid stage included) against the same case's in another
    code's alignments (``other``: their folder under --cache): how many are better or worse by more than ``by``
    m, each of those named, and the cases whose best placement crossed SUCCESS either way (the verdict aside:
    its statuses are the tables')."""
    saved = [(r, other / f"{r.case}__{r.layout}.json") for r in results if r.right]
    pairs = [(r, Result(**json.loads(path.read_text()))) for r, path in saved if path.is_file()]
    if not pairs:
        print(f"\n(no case of this run is in {other})")
        return
    changed = sorted(((r.best_error - o.best_error, r, o) for r, o in pairs if abs(r.best_error - o.best_error) > by),
                     key=lambda t: t[0])
    crossed = [f"{r.case} {o.best_error:.2f} -> {r.best_error:.2f} m" for r, o in pairs
               if (r.best_error < SUCCESS) != (o.best_error < SUCCESS)]
    better, worse = [t for t in changed if t[0] < 0], [t for t in changed if t[0] > 0]
    print(f"\nAgainst {other} (right answers in both: {len(pairs)}): {len(better)} better and {len(worse)} worse "
          f"by more than {1000 * by:g} mm, {len(crossed)} crossing {SUCCESS:g} m"
          + "".join(f"\n  {r.case:32s} -> {r.layout:18s} {o.best_error:7.3f} -> {r.best_error:7.3f} m"
                    for _, r, o in changed)
          + ("\n  crossing: " + ", ".join(crossed) if crossed else ""))


def by_noise(results: list[Result], names: list[str], fitted: dict[str, VerdictConfig], solid: dict[str, float]
             ) -> None:
    """The generated and ipa buildings' cases (both kinds) by their sensor maps' noise: clean, degraded with walls
    no solider than the real maps' (:func:`solidity` at most the Halmstad maps' highest), degraded solider than
    any real map's; ``fitted`` judges each. "warp worse": :func:`warp_worse` answers."""
    real = [solid[r.case] for r in results if r.building in ENVS and r.case in solid]
    if not real:
        return
    bar = max(real)
    groups: dict[str, list[Result]] = {}
    for r in results:
        if r.building in names and r.building not in ENVS and r.case in solid:
            kind = "clean" if not r.case.endswith("_noisy") else \
                "degraded as real" if solid[r.case] <= bar else "solider walls"
            groups.setdefault(kind, []).append(r)
    print(f"\nBy the sensor maps' noise (walls solid 0.1 m behind their face: real maps {min(real):.2f}-{bar:.2f})")
    print(f"{'maps':18s} {'cases':>5s} {'success':>7s} {'acc.wrong':>9s} {'ref.right':>9s} {'ambig':>5s} "
          f"{'median m':>8s} {'warp worse':>10s}")
    for kind in ("clean", "degraded as real", "solider walls"):
        mine = groups.get(kind, [])
        if not mine:
            continue
        answers = [outcome(r, fitted[r.building]) for r in mine]
        each = np.array([tallies(r, status, error) for r, (status, error) in zip(mine, answers)])
        counts = each.sum(0)
        errors = [error for r, (_, error) in zip(mine, answers) if r.right]
        refused = [f"{r.case} ({solid[r.case]:.2f})" for r, t in zip(mine, each) if t[2]]
        worse = sum(warp_measured(r) and warp_worse(r) for r in mine)
        print(f"{kind:18s} {len(mine):5d} {counts[0]:7d} {counts[1]:9d} {counts[2]:9d} {counts[3]:5d} "
              f"{np.median(errors):8.3f} {worse:10d}{'   refused right: ' + ', '.join(refused) if refused else ''}")


def held_out(results: list[Result], base: VerdictConfig, learn_weights: bool = True,
             solid: dict[str, float] | None = None) -> VerdictConfig:
    """The buildings fitted on: each judged by the verdict fitted on the others (and, with ``solid``, the
    cases by their maps' noise: :func:`by_noise`), the fit on all of them, and the shipped verdict on the same
    cases (``learn_weights`` False: the shipped weights kept, the bars fitted); returns the fit on all of them."""
    names = list(dict.fromkeys(r.building for r in results))
    # a building is held out of every case it takes part in: its sensor maps and its layout
    others = {b: [r for r in results if b not in (r.building, r.layout)] for b in names}
    if not all(others.values()):  # --only: every case involves the building aligned, nothing is left to fit on
        print("\n(nothing to fit the verdict on without the building aligned: judged by the shipped VerdictConfig)")
    fitted = {b: fit(others[b], base, learn_weights=learn_weights) if others[b] else base for b in names}
    print("\nLeave one building out: the verdict fitted on the others, judged on it "
          "(right-building and wrong-building cases of its sensor maps)")
    table(results, names, fitted)
    if solid:
        by_noise(results, names, fitted, solid)
    everything = fit(results, base, learn_weights=learn_weights)
    print(f"\nterms {', '.join(TERMS)}")
    print(f"fitted on all buildings: weights {everything.weights}, threshold {everything.threshold}, "
          f"fit threshold {everything.fit_threshold}")
    print(f"shipped VerdictConfig:   weights {base.weights}, threshold {base.threshold}, "
          f"fit threshold {base.fit_threshold}")
    lo, hi, best, least = fit_plateau(results, everything)
    print(f"the fit bar's objective within 2 cases of its best ({best} of {len(results)}) from {lo:.4f} to "
          f"{hi:.4f} (at least {least} between)")
    print("\nThe shipped verdict on the same cases (fitted on them: not a held-out figure)")
    table(results, names, {b: base for b in names})
    return everything


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-heldout2"))
    parser.add_argument("--only", default="", help="only align the sensor maps of buildings whose name contains this "
                        "(or one of these, comma-separated)")
    parser.add_argument("--reuse", action="store_true",
                        help="reuse the alignments a run of the same meshmap code saved under --cache (seconds too); "
                        "every run saves its own there (runs with --only side by side, then one with --reuse: the "
                        "whole table)")
    parser.add_argument("--against", metavar="DIGEST",
                        help="also compare each right answer with another code's alignments under --cache "
                        "(aligned-DIGEST, as a run of that code saved them): which got better or worse")
    parser.add_argument("--plans", type=Path, help="a folder of SVG and DXF plans never seen, also scanned and judged")
    parser.add_argument("--known-scale", action="store_true",
                        help="align the generated and ipa buildings as plans whose units give their size (as an SVG's "
                        "or a DXF's do), fit the verdict's bars for such plans (its weights kept) leaving one building "
                        "out, and judge the real plans by the bars fitted on all of them (VerdictConfig.known_*)")
    parser.add_argument("--keep-weights", action="store_true",
                        help="fit only the verdict's bars leaving one building out, the shipped weights kept")
    parser.add_argument("--shift", type=int, default=0, metavar="PX",
                        help="move every sensor map's cells by PX cells right and down (unknown cells added above and "
                        "left), so that they fall elsewhere on the coarse search's grid (0.32 m cells): with "
                        "--against the unshifted run's digest, how many answers where the cells fall decides")
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()[0]:.2f}")
    aligned = args.cache / f"aligned-{code_version()}"  # --reuse: alignments made by this very code
    other = None if args.against is None else args.cache / f"aligned-{args.against}"
    bs = buildings(args.cache, args.plans)
    if args.shift:
        bs = [replace(b, cases=[shifted(c, args.shift) for c in b.cases]) for b in bs]
        aligned = aligned / f"shift-{args.shift}"  # (--against: the other code's unshifted alignments)
    if args.known_scale:  # (the Halmstad layouts' scale is an estimate, 0.83 and 1.16 of their scans': not known)
        bs = [replace(b, scale_known=True) for b in bs if b.name not in ENVS]
        aligned, other = aligned / "known-scale", other and other / "known-scale"
    aligned.mkdir(parents=True, exist_ok=True)
    if other is not None and not other.is_dir():  # said before the hour of aligning, not after
        raise SystemExit(f"heldout.py: no alignments under {other}")
    everywhere = run(bs, args.only, aligned, args.reuse)
    unseen = [b.name for b in bs if not b.fitted_on and any(r.building == b.name for r in everywhere)]
    results = [r for r in everywhere if r.building not in unseen]  # (no other building is paired with theirs)
    base = VerdictConfig().for_layout(args.known_scale)
    solid = {c.name: solidity(c.sensor) for b in bs for c in b.cases}
    everything = held_out(results, base, learn_weights=not (args.known_scale or args.keep_weights), solid=solid) \
        if results else base  # (--only a real plan)
    if unseen:
        judge_by, said = ((everything, "the bars fitted on all the buildings above") if args.known_scale else
                          (None, "the shipped verdict"))
        print(f"\nReal SVG and DXF plans read as a user's (never fitted on): judged by {said}")
        table(everywhere, unseen, {b.name: judge_by or VerdictConfig().for_layout(b.scale_known)
                                   for b in bs if b.name in unseen})
    if other is not None:
        against(everywhere, other)
    print(f"load average after {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
