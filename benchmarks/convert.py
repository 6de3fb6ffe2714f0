"""Speed and peak memory of `meshmap convert` at three mesh sizes, against a process that only loads the mesh.

Targets (issue #9): at most 1.5 s for 600k faces and 4 s for 1.7 M faces on a
2-core machine, at most 1 GiB. Each scan is made by the generator (office
plan, +Y up, tilt, bend, noise, holes, all rooms), written as binary PLY, and
converted by the real command in a child process, so ``command s`` includes
starting Python, importing, reading the file and writing the map; ``cpu s`` is
its user + system time (what a busy machine does not inflate as much). The
same child process that only imports meshmap and loads the mesh is the floor:
the ratio says how much convert adds to it. ``stages s`` is the convert's own
``time:`` line (gravity, slices, viewpoints, rays; no start-up, no loading),
detailed in the last column. Each target is judged twice: ``stages`` and
``command`` say PASS or MISS (the command also on peak memory).
Times are medians of ``--repeat`` runs, one at a time.

    python benchmarks/convert.py [--faces 200000 600000 1700000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from meshmap.synth import ScanConfig, generate_scan, office_plan

TARGET_S = {600_000: 1.5, 1_700_000: 4.0}
TARGET_GIB = 1.0


def make_scan(target_faces: int, directory: Path) -> tuple[Path, int]:
    """An office scan with about ``target_faces`` faces: faces go as 1 / face size^2, corrected once."""
    plan = office_plan(seed=1, width=30.0, depth=16.0)
    size = 0.1
    for _ in range(3):
        scan = generate_scan(plan, ScanConfig(seed=1, up="y", tilt_deg=1.5, face_size=size, scanned_rooms="all"))
        n = len(scan.mesh.faces)
        if abs(n - target_faces) < 0.05 * target_faces:
            break
        size *= (n / target_faces) ** 0.5
    path = directory / f"scan_{target_faces}.ply"
    scan.mesh.export(path)
    return path, n


def run(command: list[str]) -> tuple[float, float, float, str]:
    """Wall seconds, CPU seconds (user + system), peak resident GiB and stdout of one child process."""
    t0 = time.perf_counter()
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    seconds = time.perf_counter() - t0
    if status != 0:
        raise SystemExit(f"{' '.join(command)} failed")
    return seconds, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 2**20, out  # KiB -> GiB


def median(values: list[float]) -> float:
    return sorted(values)[len(values) // 2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faces", type=int, nargs="+", default=[200_000, 600_000, 1_700_000])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    load = "import sys; from meshmap.mesh_io import load_arrays; load_arrays(sys.argv[1])"
    rows, load_before = [], os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        for target in args.faces:
            mesh, n = make_scan(target, Path(tmp))
            loads, converts, cpus, totals, peak, stages = [], [], [], [], 0.0, {}
            for _ in range(args.repeat):
                loads.append(run([sys.executable, "-c", load, str(mesh)])[0])
                seconds, cpu, gib, out = run([sys.executable, "-m", "meshmap.cli", "convert", str(mesh), "-o",
                                              str(Path(tmp) / "map.png"), "-q"])
                converts.append(seconds)
                cpus.append(cpu)
                peak = max(peak, gib)
                total, detail = re.search(r"^time: ([0-9.]+) s \((.*)\)$", out, re.M).groups()
                totals.append(float(total))
                stages[float(total)] = detail  # the median run's stages are shown
            rows.append((target, n, mesh.stat().st_size / 2**20, median(loads), median(converts), median(cpus), peak,
                         median(totals), stages[median(totals)]))
    print(f"{'faces':>9} {'MiB':>6} {'load s':>7} {'command s':>9} {'cpu s':>6} {'ratio':>6} {'faces/s':>9} "
          f"{'peak GiB':>8} {'stages s':>8} {'target s':>8} {'stages':>6} {'command':>7}  stages (median run)")
    for target, n, mib, t_load, t_convert, cpu, peak, t_stages, detail in rows:
        goal = TARGET_S.get(target)
        verdicts = ["-", "-"] if goal is None else ["PASS" if t_stages <= goal else "MISS",
                                                    "PASS" if t_convert <= goal and peak <= TARGET_GIB else "MISS"]
        print(f"{n:9d} {mib:6.1f} {t_load:7.2f} {t_convert:9.2f} {cpu:6.2f} {t_convert / t_load:6.2f} "
              f"{n / t_convert:9.0f} {peak:8.2f} {t_stages:8.2f} {'-' if goal is None else f'{goal:.1f}':>8} "
              f"{verdicts[0]:>6} {verdicts[1]:>7}  {detail}")
    print(f"(median of {args.repeat}; {os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f} at the end, "
          f"{load_before:.1f} at the start; targets {', '.join(f'{k // 1000}k faces {v} s' for k, v in TARGET_S.items())}"
          f", {TARGET_GIB} GiB)")


if __name__ == "__main__":
    main()
