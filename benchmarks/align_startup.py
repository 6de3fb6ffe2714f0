"""Where the seconds of one ``meshmap align SENSOR LAYOUT -o OUT`` go, step by step, in fresh processes.

    python benchmarks/align_startup.py [--data ../shared/data/halmstad] [--maps E5_01 HIH_01] [--repeat 5]

Each run is a new Python process doing what the command does, in its order, timing each step:
importing ``meshmap.cli`` (numpy, OpenCV), importing the alignment (no scipy: OpenCV and numpy do
its triangulation and FFTs), reading the sensor map and the layout, ``align()``, writing ALIGNMENT.json
and the layout's one-line summary (its wall length is a skeleton, meshmap.geometry's). Python's own
start-up and exit are timed as ``python -c pass``; the whole process less its steps is the start-up and exit with these modules loaded.
Prints each step's median over the runs and maps, with the load average (the machine is shared).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
RES = 0.02  # m per px, the Halmstad maps

STEPS = r"""
import json, sys, time
laps, t = {}, time.perf_counter()
def lap(name):
    global t
    now = time.perf_counter()
    laps[name], t = now - t, now
from meshmap.cli import build_parser
lap("import meshmap.cli (numpy, OpenCV)")
sensor_path, layout_path, out, res = sys.argv[1:5]
args = build_parser().parse_args(["align", sensor_path, layout_path, "-o", out, "--src-resolution", res,
                                  "--dst-resolution", res])
lap("parse the arguments")
from meshmap.align import AlignConfig, align
from meshmap.fileio import atomic_group, stage, write_json
from meshmap.layouts import LayoutOptions, read_layout
from meshmap.occupancy import OccupancyMap
lap("import the alignment")
sensor = OccupancyMap.load(args.sensor, args.src_resolution)
lap("read the sensor map")
plan = read_layout(args.layout, LayoutOptions(args.dst_resolution))
lap("read the layout")
alignment = align(sensor, plan.map, AlignConfig())
lap("align()")
with atomic_group() as staged:
    write_json(stage(staged, args.output), alignment.to_json())
lap("write ALIGNMENT.json")
plan.summary()
lap("the layout's summary")
print(json.dumps(laps))
import gc
gc.freeze()  # as the console script (meshmap.cli.run) ends
"""


def python_start() -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - t


def steps(sensor: Path, layout: Path, out: Path) -> dict[str, float]:
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", STEPS, str(sensor), str(layout), str(out), str(RES)],
                          capture_output=True, text=True, cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)})
    if proc.returncode:
        raise SystemExit(f"{sensor.name}: {proc.stderr.strip()}")
    laps = json.loads(proc.stdout)
    laps["whole process"] = time.perf_counter() - t
    return laps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO / ".." / "shared" / "data" / "halmstad")
    parser.add_argument("--maps", nargs="+", default=["E5_01", "E5_07", "HIH_01"])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    if not (args.data / "maps").is_dir():
        raise SystemExit(f"no Halmstad data at {args.data}")
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()[0]:.2f}")
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for name in args.maps:
                env = name.split("_")[0]
                maps = args.data / "maps" / env
                laps = steps(maps / "pseudo_occupancy" / f"{name}.png", maps / "layout" / f"{env}_layout.png",
                             Path(tmp) / "a.json")
                runs.append({"python -c pass": python_start(), **laps})
    names = list(runs[0])
    print(f"\nSeconds per step of 'meshmap align' ({len(args.maps)} maps x {args.repeat}; "
          f"load average {os.getloadavg()[0]:.2f} now)")
    print(f"{'step':38s} {'median':>7s} {'min':>6s} {'max':>6s}")
    for name in names:
        v = [r[name] for r in runs]
        if name == "whole process":
            rest = [r[name] - sum(x for k, x in r.items() if k not in ("whole process", "python -c pass"))
                    for r in runs]
            print(f"{'start-up and exit (whole - steps)':38s} {np.median(rest):7.3f} {min(rest):6.3f} {max(rest):6.3f}")
        print(f"{name:38s} {np.median(v):7.3f} {min(v):6.3f} {max(v):6.3f}")


if __name__ == "__main__":
    main()
