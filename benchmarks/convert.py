"""Wall time and peak memory of `meshmap convert` on a ~500k-face synthetic scan.

Target (issue #2): <= 10 s and <= 2 GiB on a 2-core machine. The scan is made
by the generator (office plan, +Y up, tilt, bend, noise, holes), written as
binary PLY, and converted by the real command in a child process, so the
numbers include reading the file and writing the map.

    python benchmarks/convert.py [--faces 500000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from meshmap.synth import ScanConfig, generate_scan, office_plan


def make_scan(target_faces: int, directory: Path) -> tuple[Path, int]:
    """Generate an office scan with about ``target_faces`` faces (face size found by bisection)."""
    plan = office_plan(seed=1, width=30.0, depth=16.0)
    lo, hi = 0.02, 0.5
    for _ in range(12):
        size = (lo * hi) ** 0.5
        scan = generate_scan(plan, ScanConfig(seed=1, up="y", tilt_deg=1.5, face_size=size, scanned_rooms="all"))
        n = len(scan.mesh.faces)
        if abs(n - target_faces) < 0.05 * target_faces:
            break
        lo, hi = (lo, size) if n < target_faces else (size, hi)
    path = directory / "scan.ply"
    scan.mesh.export(path)
    return path, n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faces", type=int, default=500_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        mesh, n = make_scan(args.faces, tmp)
        print(f"scan: {n} faces, {mesh.stat().st_size / 2**20:.1f} MiB PLY")
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "meshmap.cli", "convert", str(mesh), "-o", str(tmp / "map.png"), "-q"],
                           check=True, stdout=subprocess.DEVNULL)
            times.append(time.perf_counter() - t0)
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 2**20  # KiB -> GiB
        print(f"convert wall time: best {min(times):.2f} s, median {sorted(times)[len(times) // 2]:.2f} s "
              f"(target <= 10 s)")
        print(f"convert peak memory: {peak:.2f} GiB (target <= 2 GiB)")


if __name__ == "__main__":
    main()
