"""Same maps before and after a change to convert: generated scans converted, saved, compared.

    python benchmarks/convert_maps.py OUT_DIR [--compare EARLIER_DIR] [--cases 12]

Converts ``--cases`` generated scans (office and apartment plans, +Y and +Z up,
seeds 100...) with the default configuration and writes each grid to
``OUT_DIR/case_NN.npz``. With ``--compare`` each grid is compared with the one
an earlier version wrote: the share of cells that differ, and of occupied
cells that differ, per case, and the worst case.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from meshmap.convert import convert
from meshmap.occupancy import OCCUPIED
from meshmap.synth import ScanConfig, apartment_plan, generate_scan, office_plan


def cases(n: int):
    for i in range(n):
        seed = 100 + i
        plan = (office_plan if i % 2 else apartment_plan)(seed)
        yield f"case_{i:02d}", generate_scan(plan, ScanConfig(seed=seed, up="yz"[i % 3 == 0], tilt_deg=1.5))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--compare", type=Path)
    parser.add_argument("--cases", type=int, default=12)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"{'case':8} {'faces':>8} {'seconds':>8} {'cells':>8} {'differ':>8} {'occ differ':>10}")
    worst = 0.0
    for name, scan in cases(args.cases):
        t0 = time.perf_counter()
        grid = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map.grid
        seconds = time.perf_counter() - t0
        np.savez_compressed(args.out / f"{name}.npz", grid=grid)
        differ = occ_differ = "-"
        if args.compare:
            before = np.load(args.compare / f"{name}.npz")["grid"]
            if before.shape != grid.shape:
                differ = occ_differ = f"shape {before.shape}"
                worst = 1.0
            else:
                d = (before != grid).mean()
                occ = (before == OCCUPIED) | (grid == OCCUPIED)
                od = ((before == OCCUPIED) != (grid == OCCUPIED))[occ].mean()
                worst = max(worst, d)
                differ, occ_differ = f"{d:.4f}", f"{od:.4f}"
        print(f"{name:8} {len(scan.mesh.faces):8d} {seconds:8.2f} {grid.size:8d} {differ:>8} {occ_differ:>10}")
    if args.compare:
        print(f"worst share of differing cells: {worst:.4f}")


if __name__ == "__main__":
    main()
