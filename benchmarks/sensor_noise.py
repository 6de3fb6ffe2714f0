"""Real and synthetic sensor maps at their true pose: the verdict's terms and simple image statistics.

    python benchmarks/sensor_noise.py [--cache /tmp/meshmap-heldout] [--draws 3] [--picture noise.png]

Checks that :func:`meshmap.synth.degrade` makes synthetic sensor maps measure like real ones,
not that it matches any one map. Real maps: the Halmstad E5 and HIH Tango maps at the
similarity fitted to their annotated keypoints (annotation mistakes trimmed, as
benchmarks/halmstad.py). Synthetic maps: the scans of benchmarks/heldout.py (the ipa plans and
the generated floors, two scans each, cached under --cache as that benchmark caches them) at
the similarity fitted to their truth (the scan's wall vertices; a scan whose truth fits no
similarity within 0.5 m RMS is left out and named), clean, degraded at levels
0.25, 0.5 (the defaults), 0.75 and 1 (``SensorNoise.at``), and ``--draws`` random levels
each (``SensorNoise.random``). Every map's terms are those of
:func:`meshmap.align.verdict.verdict_terms` with the default VerdictConfig and the similarity
as the warp (distortion is 0 and not printed). Image statistics: the share of the known
cells occupied, the walls' mean thickness (occupied cells per skeleton cell), the median wall
run (half of the skeleton's length lies in connected pieces at least this long), the share of the
walls' cells next to free space whose cell 0.1 m behind, across the wall, is occupied too (how deep a
wall's band of hits stays solid: a sensor's spread thins out, walls grown evenly do not), the share of
free cells more than 1 m from the layout's free space (outside the true building). The wall profile: of
the wall cells on a face (next to free space), the share whose cell 0.05 to 0.3 m behind, across the wall, is
occupied (each row's median).

Each cell prints min / median / max over the row's maps. The noise's amounts were chosen by
eye, not fitted to these numbers; the last lines say where the degraded maps' range covers the
real maps'. ``--picture`` draws a real map (E5_05) beside a synthetic one (office_gen, part) clean
and degraded at levels 0.5 and 1, all at the real map's metres per pixel.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from skimage.morphology import skeletonize

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from heldout import PROFILE, Building, buildings, solidity, wall_profile  # noqa: E402

from meshmap.align import VerdictConfig  # noqa: E402
from meshmap.align.config import PointsConfig  # noqa: E402
from meshmap.align.control_points import control_points  # noqa: E402
from meshmap.align.fitness import distance_map, face_distance  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.align.verdict import Cells, verdict_terms  # noqa: E402
from meshmap.fileio import write_image  # noqa: E402
from meshmap.occupancy import OccupancyMap  # noqa: E402
from meshmap.synth import SensorNoise, degrade  # noqa: E402

LEVELS = (0.25, 0.5, 0.75, 1.0)
TERMS = ("forward", "reverse", "contradiction", "explained", "area", "evidence", "bounds")
STATS = ("occupied", "thickness m", "wall run m", "behind 0.1 m", "free out")
OUTSIDE = 1.0  # m from the layout's free space: outside the building
TRUTH = 0.5  # m RMS: a scan whose truth fits no similarity better is left out (named)


@dataclass
class LayoutMaps:
    """A layout's distance maps (px): to its walls and to its free space."""

    layout: OccupancyMap
    walls: np.ndarray
    free: np.ndarray

    @classmethod
    def of(cls, layout: OccupancyMap) -> "LayoutMaps":
        return cls(layout, face_distance(layout.occupied, layout.free), distance_map(layout.free))  # as align's


def measure(sensor: OccupancyMap, maps: LayoutMaps, S: Similarity, cfg: VerdictConfig = VerdictConfig(),
            points: PointsConfig = PointsConfig()) -> dict:
    """The verdict's terms of ``sensor`` placed by ``S`` (sensor px -> layout px) and its image statistics."""
    px = sensor.metres_to_pixels
    known = ~sensor.unknown
    cells = Cells.sample(sensor.occupied, sensor.free, known, maps.layout.occupied, px(cfg.sigma), cfg)
    t = verdict_terms(cells, distance_map(sensor.occupied), distance_map(~sensor.free), maps.walls, maps.free, S,
                      S.inverse(), sigma_layout=px(cfg.sigma) * S.scale,
                      sigma_sensor=px(cfg.sigma), tolerance_layout=px(cfg.tolerance) * S.scale,
                      distortion=float(np.log10(cfg.distortion_floor)),
                      area=float(np.log10(max(known.sum() * sensor.resolution ** 2, 1e-3))),
                      control_points=control_points(sensor.occupied, sensor.free, px(points.min_distance),
                                                    px(points.band), points), similarity=S, cfg=cfg)
    skeleton = skeletonize(sensor.occupied)
    n, label = cv2.connectedComponents(sensor.occupied.astype(np.uint8), connectivity=8)
    length = np.bincount(label[skeleton], minlength=n)[1:] * sensor.resolution  # m of skeleton per piece
    free = np.argwhere(sensor.free)[:, ::-1].astype(float)
    q = np.rint(S(free)).astype(int)
    h, w = maps.free.shape
    inside = (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)
    far = np.ones(len(q), bool)
    far[inside] = maps.free[q[inside, 1], q[inside, 0]] * maps.layout.resolution > OUTSIDE
    return {**{k: getattr(t, k) for k in TERMS},
            "occupied": sensor.occupied.sum() / max(known.sum(), 1),
            "thickness m": sensor.occupied.sum() / max(skeleton.sum(), 1) * sensor.resolution,
            "wall run m": _weighted_median(length, length) if len(length) else 0.0,
            "behind 0.1 m": solidity(sensor),
            "free out": float(far.mean()) if len(far) else 0.0,
            "profile": wall_profile(sensor)}


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    order = np.argsort(values)
    c = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(c, c[-1] / 2)])


def rows(bs: list[Building], draws: int) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {}
    for b in bs:
        maps = LayoutMaps.of(b.layout)
        real = b.name in ("E5", "HIH")
        for case in b.cases:
            if case.name.endswith("_noisy"):  # heldout's own degraded copies: this benchmark degrades the clean ones
                continue
            S = Similarity.fit(case.src, case.dst)
            rms = np.sqrt(np.mean(np.sum((S(case.src) - case.dst) ** 2, 1))) * b.layout.resolution
            if rms > TRUTH:
                print(f"  {case.name}: left out, its truth fits a similarity only within {rms:.2f} m RMS")
                continue
            if real:
                out.setdefault(f"{b.name} real", []).append(measure(case.sensor, maps, S))
                continue
            out.setdefault("synthetic clean", []).append(measure(case.sensor, maps, S))
            seed = 1000 * len(out["synthetic clean"])
            for level in LEVELS:
                out.setdefault(f"degraded {level:g}", []).append(
                    measure(degrade(case.sensor, SensorNoise.at(level), seed), maps, S))
            rng = np.random.default_rng(seed)
            for d in range(draws):
                out.setdefault("degraded random", []).append(
                    measure(degrade(case.sensor, SensorNoise.random(rng), seed + 1 + d), maps, S))
        print(f"  {b.name}: {len(b.cases)} maps", flush=True)
    return out


def table(out: dict[str, list[dict]], keys: tuple[str, ...]) -> None:
    print(f"{'maps':18s} {'n':>4s} " + " ".join(f"{k:>20s}" for k in keys))
    for name, ms in out.items():
        cells = []
        for k in keys:
            v = np.array([m[k] for m in ms])
            cells.append(f"{v.min():6.3f} {np.median(v):6.3f} {v.max():6.3f}")
        print(f"{name:18s} {len(ms):4d} " + " ".join(f"{c:>20s}" for c in cells))


def profile_table(out: dict[str, list[dict]]) -> None:
    """The median over each row's maps of the share occupied at each depth behind a wall's face."""
    print(f"{'maps':18s} {'n':>4s} " + " ".join(f"{d:6.2f}" for d in PROFILE))
    for name, ms in out.items():
        print(f"{name:18s} {len(ms):4d} " + " ".join(f"{v:6.2f}" for v in np.median([m['profile'] for m in ms], 0)))


def coverage(out: dict[str, list[dict]], keys: tuple[str, ...]) -> None:
    real = [m for name, ms in out.items() if name.endswith("real") for m in ms]
    degraded = [m for name, ms in out.items() if name.startswith("degraded") for m in ms]
    if not real:
        print("no real maps (../shared/data/halmstad): nothing to compare")
        return
    for k in keys:
        r, d = np.array([m[k] for m in real]), np.array([m[k] for m in degraded])
        covered = np.mean((r >= d.min()) & (r <= d.max()))
        print(f"{k:14s} real {r.min():7.3f} .. {r.max():7.3f}   degraded {d.min():7.3f} .. {d.max():7.3f}   "
              f"real maps inside the degraded range {covered:5.0%}   degraded inside the real range "
              f"{np.mean((d >= r.min()) & (d <= r.max())):5.0%}")


def picture(bs: list[Building], path: Path) -> None:
    """E5_05 beside office_gen's part scan: clean, level 0.5, level 1; each cropped to what it has seen."""
    cases = {c.name: c.sensor for b in bs for c in b.cases}
    real, synthetic = cases["E5_05"], cases["office_gen_part"]
    maps = [real] + [degrade(synthetic, SensorNoise.at(level), seed=1) for level in (0.0, 0.5, 1.0)]
    tiles = []
    for m in maps:
        rows, cols = np.flatnonzero((~m.unknown).any(1)), np.flatnonzero((~m.unknown).any(0))
        crop = m.grid[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
        f = m.resolution / real.resolution
        tiles.append(cv2.resize(crop, None, fx=f, fy=f, interpolation=cv2.INTER_NEAREST))
    h = max(t.shape[0] for t in tiles)
    write_image(path, np.hstack([np.pad(t, ((0, h - t.shape[0]), (0, 20)), constant_values=255) for t in tiles]))
    print(f"picture: {path} (E5_05 real; office_gen part clean, level 0.5, level 1)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-heldout"),
                        help="benchmarks/heldout.py's cache of synthetic sensor maps (made if missing)")
    parser.add_argument("--draws", type=int, default=3, help="random noise levels per synthetic map")
    parser.add_argument("--picture", type=Path, help="draw a real map beside a synthetic one, clean and degraded")
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    bs = buildings(args.cache)
    if args.picture and any(b.name == "E5" for b in bs):
        picture(bs, args.picture)
    out = rows(bs, args.draws)
    print("\nThe verdict's terms at the true pose (min median max)")
    table(out, TERMS)
    print("\nImage statistics (min median max)")
    table(out, STATS)
    print("\nWall profile: the share of the wall cells on a face whose cell this far behind (m), across the wall, is "
          "occupied (median)")
    profile_table(out)
    print("\nWhere the degraded maps (every level and draw) cover the real ones")
    coverage(out, TERMS + STATS)


if __name__ == "__main__":
    main()
