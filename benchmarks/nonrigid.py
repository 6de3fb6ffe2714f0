"""Does the nonrigid stage's cross-validation rule keep the warp only where it helps? Leave-one-building-out.

    python benchmarks/nonrigid.py [--data ../shared/data/halmstad] [--synthetic 2] [--no-halmstad]

Buildings: Halmstad E5 (office) and HIH (apartment), real sensor maps scored by their
hand-annotated keypoints (benchmarks/halmstad.py's scoring), and generated offices and
apartments (meshmap.synth, each plan one building) scanned bent (6 deg heading drift,
3 % scale drift end to end) and unbent (none), converted to sensor maps and scored by
the generator's exact truth at their wall vertices. Per map: RMS error (m) of the best
similarity fitted to the truth (annotations), of the global similarity alone, of the
nonrigid stage always kept, and of the warp kept by the rule (OptimizeConfig.folds,
.region) with each region size below. Per held-out building the rule's region is the
one that did best on the other buildings (mean ratio of the building median to its
similarity-only median), so nothing reported on a building was chosen on it.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import halmstad  # noqa: E402  (the keypoint scoring of the Halmstad benchmark)

from meshmap.align import AlignConfig, align  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.occupancy import OccupancyMap  # noqa: E402

REGIONS = {"rule, whole map": None, "rule, 1 m regions": 1.0, "rule, 2 m regions": 2.0, "rule, 4 m regions": 4.0}
ALWAYS = "nonrigid always"




def configs() -> dict[str, AlignConfig]:
    base = AlignConfig()
    out = {ALWAYS: dataclasses.replace(base, optimize=dataclasses.replace(base.optimize, folds=0))}
    for name, region in REGIONS.items():
        out[name] = dataclasses.replace(base, optimize=dataclasses.replace(base.optimize, region=region))
    return out


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(e))))


def score_map(sensor: OccupancyMap, layout: OccupancyMap, src: np.ndarray, dst: np.ndarray,
              cfgs: dict[str, AlignConfig], res: float) -> tuple[dict[str, float], dict[str, str], float]:
    """RMS error (m) per row for one map: truth points ``src`` (sensor px) -> ``dst`` (layout px)."""
    errors, kept, seconds = {"best similarity": rms(np.linalg.norm(Similarity.fit(src, dst)(src) - dst, axis=1)) * res}, {}, []
    for name, cfg in cfgs.items():
        t = time.perf_counter()
        a = align(sensor, layout, cfg)
        seconds.append(time.perf_counter() - t)
        errors.setdefault("similarity only", rms(np.linalg.norm(Similarity(a.similarity)(src) - dst, axis=1)) * res)
        errors[name] = rms(np.linalg.norm(a.forward(src) - dst, axis=1)) * res
        kept[name] = f"{a.nonrigid.get('kept', 1.0):.2f}"
    return errors, kept, float(np.median(seconds))


def halmstad_buildings(data: Path, cfgs: dict[str, AlignConfig]) -> dict[str, list[dict[str, float]]]:
    out = {}
    for env, n in halmstad.ENVS.items():
        layout = OccupancyMap.load(data / "maps" / env / "layout" / f"{env}_layout.png", halmstad.RES)
        kl = halmstad.keypoints(data, f"{env}_layout", layout.shape[0])
        for i in range(1, n + 1):
            name = f"{env}_{i:02d}"
            sensor = OccupancyMap.load(data / "maps" / env / "pseudo_occupancy" / f"{name}.png", halmstad.RES)
            ks = halmstad.keypoints(data, name, sensor.shape[0])
            a = halmstad.associations(data, name, f"{env}_layout")
            _, keep = halmstad.robust_similarity(ks[a[:, 0]], kl[a[:, 1]])
            errors, kept, s = score_map(sensor, layout, ks[a[keep, 0]], kl[a[keep, 1]], cfgs, halmstad.RES)
            out.setdefault(env, []).append(errors)
            _progress(name, errors, kept, s)
    return out


def synthetic_buildings(plans: int, cfgs: dict[str, AlignConfig]) -> dict[str, list[dict[str, float]]]:
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.synth import WALL, ScanConfig, apartment_plan, generate_scan, office_plan

    out = {}
    for seed in range(plans):
        for make in (office_plan, apartment_plan):
            plan = make(200 + seed)
            layout = plan.layout_map()
            building = f"{make.__name__[:-5]}-{200 + seed}"
            for bent in (True, False):
                for k in range(2):
                    cfg = ScanConfig(seed=1000 * seed + 10 * k + bent, bend_deg=6.0 * bent, scale_drift=0.03 * bent)
                    scan = generate_scan(plan, cfg)
                    c = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
                    wall = np.flatnonzero(scan.kind == WALL)[::4]
                    src = mesh_to_pixels(c.map, np.asarray(scan.mesh.vertices)[wall])
                    dst = layout.world_to_pixel(scan.true_xy[wall])
                    errors, kept, s = score_map(c.map, layout, src, dst, cfgs, layout.resolution)
                    out.setdefault(building, []).append(errors)
                    _progress(f"{building} {'bent' if bent else 'unbent'} {k}", errors, kept, s)
    return out


def _progress(name: str, errors: dict[str, float], kept: dict[str, str], seconds: float) -> None:
    print(f"  {name}: " + ", ".join(f"{k} {v:.3f}" for k, v in errors.items())
          + " | kept " + " ".join(kept.values()) + f" | {seconds:.2f} s", flush=True)


def leave_one_building_out(buildings: dict[str, list[dict[str, float]]]) -> dict[str, str]:
    """The rule's region for each building, chosen on the others."""
    def cost(rule: str, names: list[str]) -> float:
        return float(np.mean([np.median([m[rule] for m in buildings[b]])
                              / np.median([m["similarity only"] for m in buildings[b]]) for b in names]))

    return {b: min(REGIONS, key=lambda r: cost(r, [o for o in buildings if o != b])) for b in buildings}


def print_table(buildings: dict[str, list[dict[str, float]]]) -> None:
    chosen = leave_one_building_out(buildings)
    rows = ["best similarity", "similarity only", ALWAYS, "rule (held out)"]
    print("\nPer building: median / worst RMS error (m) over its maps; the rule's region chosen on the other buildings")
    print(f"{'building':16s} {'maps':>4s} " + " ".join(f"{r:>17s}" for r in rows) + "  region chosen")
    total = {r: [] for r in rows}
    for b, maps in buildings.items():
        cells = []
        for r in rows:
            v = [m[chosen[b] if r == "rule (held out)" else r] for m in maps]
            total[r] += v
            cells.append(f"{np.median(v):8.3f} /{max(v):7.3f}")
        print(f"{b:16s} {len(maps):4d} " + " ".join(f"{c:>17s}" for c in cells) + f"  {chosen[b]}")
    print(f"{'all':16s} {len(total[rows[0]]):4d} "
          + " ".join(f"{f'{np.median(v):8.3f} /{max(v):7.3f}':>17s}" for v in total.values()))
    print("\nEvery rule variant (median / worst per building)")
    print(f"{'building':16s} " + " ".join(f"{r:>19s}" for r in REGIONS))
    for b, maps in buildings.items():
        print(f"{b:16s} " + " ".join(f"{f'{np.median([m[r] for m in maps]):8.3f} /{max(m[r] for m in maps):7.3f}':>19s}"
                                     for r in REGIONS))
    worse = {r: sum(np.median([m[r] for m in maps]) > np.median([m["similarity only"] for m in maps]) + 1e-4
                    for maps in buildings.values()) for r in (ALWAYS, *REGIONS)}
    print("buildings whose median got worse than the similarity alone: "
          + ", ".join(f"{r} {n}" for r, n in worse.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO / ".." / "shared" / "data" / "halmstad")
    parser.add_argument("--synthetic", type=int, default=2, help="generated plans of each kind (4 scans each)")
    parser.add_argument("--no-halmstad", action="store_true")
    args = parser.parse_args()
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()[0]:.2f}")
    cfgs = configs()
    buildings = {}
    if not args.no_halmstad:
        if not (args.data / "maps").is_dir():
            raise SystemExit(f"no Halmstad data at {args.data} (--no-halmstad to skip)")
        buildings.update(halmstad_buildings(args.data, cfgs))
    buildings.update(synthetic_buildings(args.synthetic, cfgs))
    print_table(buildings)
    print(f"load average after {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
