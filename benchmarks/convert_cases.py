"""convert on generated scans of real scans' troubles, against exact truth: one row per case and storey.

    python benchmarks/convert_cases.py [--seeds 3]

Each case (low walls, low walls in some rooms, coarse triangles with flipped
normals and doubled walls, two storeys, the upper half only, centimetres) is
generated with ``--seeds`` seeds other than the tests' (100, 101, ...), so
these numbers are held out from the thresholds the tests check. Per storey:

* ``recall band``: wall surface between the lowest and highest slice within
  one cell of an occupied cell; ``recall all``: the same at any height (the
  walls the scan saw);
* ``precision``: occupied cells within two cells of a wall or tall furniture;
* ``floor err``: the map's floor against the true floor (cm);
* ``bands``: the slice bands chosen, ``s``: seconds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh
from scipy import ndimage

from meshmap.convert import convert_storeys
from meshmap.synth import TALL_FURNITURE, WALL, ScanConfig, apartment_plan, generate_scan, office_plan

CASES = {
    "low walls": (apartment_plan, dict(scan_top=1.37, ceiling_fraction=0.0)),
    "low walls in some rooms": (apartment_plan, dict(scanned_rooms="all", scan_top=1.3, scan_top_rooms=(4, 5, 6))),
    "coarse flipped doubled": (apartment_plan, dict(up="y", face_size=0.08, flip_fraction=0.5, double_walls=0.03)),
    "two storeys": (office_plan, dict(storeys=2)),
    "upper half only": (apartment_plan, dict(scan_bottom=1.3, ceiling_fraction=1.0)),
    "centimetres": (apartment_plan, dict(up="y", unit=100.0)),
}


def points_on(scan, kinds, storey, per_m2=1000):
    keep = np.isin(scan.face_kind, kinds) & (scan.storey[scan.mesh.faces[:, 0]] == storey)
    sub = trimesh.Trimesh(scan.mesh.vertices, scan.mesh.faces[keep], process=False)
    return trimesh.sample.sample_surface(sub, int(sub.area / scan.pose.scale ** 2 * per_m2), seed=0)[0]


def to_map(result, points):
    m = result.map.mesh_to_map
    level = points @ m[:3, :3].T + m[:3, 3]
    return np.rint(result.map.world_to_pixel(level[:, :2])).astype(int), level[:, 2]


def inside(shape, ij):
    return (ij[:, 0] >= 0) & (ij[:, 0] < shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < shape[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    print(f"{'case':24} {'seed':>4} {'storey':>6} {'recall band':>11} {'recall all':>10} {'precision':>9} "
          f"{'floor err':>9} {'s':>5}  bands")
    worst = {"recall band": 1.0, "recall all": 1.0, "precision": 1.0}
    for name, (make_plan, options) in CASES.items():
        for seed in range(100, 100 + args.seeds):
            scan = generate_scan(make_plan(seed), ScanConfig(seed=seed, **options))
            t0 = time.perf_counter()
            results = convert_storeys(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
            seconds = time.perf_counter() - t0
            for r in results:
                near = ndimage.binary_dilation(r.map.occupied, np.ones((3, 3), bool))
                ij, z = to_map(r, points_on(scan, [WALL], r.storey))
                ok = inside(r.map.shape, ij)
                hit = np.zeros(len(ij), bool)
                hit[ok] = near[ij[ok, 1], ij[ok, 0]]
                band = (z >= min(r.heights)) & (z <= max(r.heights))
                truth = np.zeros(r.map.shape, bool)
                ij, _ = to_map(r, points_on(scan, [WALL, TALL_FURNITURE], r.storey))
                ok = inside(r.map.shape, ij)
                truth[ij[ok, 1], ij[ok, 0]] = True
                precision = (ndimage.distance_transform_edt(~truth)[r.map.occupied] <= 2.0).mean()
                _, floor = to_map(r, scan.layout_to_mesh(scan.true_xy[:100], r.storey * scan.storey_height))
                row = {"recall band": hit[band].mean(), "recall all": hit.mean(), "precision": precision}
                worst = {k: min(worst[k], row[k]) for k in worst}
                bands = "; ".join(f"{min(b.heights):.2f}-{max(b.heights):.2f} ({b.share:.0%})" for b in r.bands)
                print(f"{name:24} {seed:4d} {r.storey:6d} {row['recall band']:11.3f} {row['recall all']:10.3f} "
                      f"{precision:9.3f} {100 * abs(np.median(floor)):9.1f} {seconds:5.1f}  {bands}")
    print("worst: " + ", ".join(f"{k} {v:.3f}" for k, v in worst.items()))


if __name__ == "__main__":
    main()
