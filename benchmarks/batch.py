"""Throughput of ``meshmap batch``: the same generated scans serially, then on 1 and 2 Dask workers.

Generates SCANS scans (offices and flats, two scans of each floor, most rooms scanned) and times

* a plain serial loop of ``label_file`` (what ``meshmap label --intermediate`` runs), in one process;
* ``run_batch`` with 1 worker and with 2 workers, each into a fresh OUT_DIR (cluster start-up,
  hashing, fusion and the index page included).

Prints scans per minute, the speed-up of 2 workers over 1 (target >= 1.7x on 2 cores), the
batch's overhead over the serial loop (target <= 10 %), split into the seconds per scan on a
worker against the loop's and the fixed cost (cluster start-up, fusion, index), with the load
average, since the machine is shared: run it when it is quiet.

    python benchmarks/batch.py [--scans 8]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from meshmap.batch import run_batch  # noqa: E402
from meshmap.label import label_file  # noqa: E402
from meshmap.synth import ScanConfig, apartment_plan, generate_scan, office_plan  # noqa: E402


def make_scans(root: Path, n: int) -> Path:
    """``n`` scans, two per floor, and their manifest."""
    rows = ["id,mesh,layout,rooms,names,floor"]
    for i in range(n):
        floor = f"floor{i // 2}"
        make = office_plan if (i // 2) % 2 == 0 else apartment_plan
        plan = make(200 + i // 2)
        if not (root / floor).exists():
            plan.save(root / floor)
        cfg = ScanConfig(seed=300 + i, up="yz"[i % 2], scanned_fraction=(0.8, 1.0), face_size=0.12)
        generate_scan(plan, cfg).save(root / f"scan{i}")
        rows.append(f"scan{i},scan{i}/scan.ply,{floor}/layout.yaml,{floor}/rooms.png,{floor}/names.json,{floor}")
    manifest = root / "manifest.csv"
    manifest.write_text("\n".join(rows) + "\n")
    return manifest


def serial(root: Path, n: int) -> tuple[float, list[float], list[float]]:
    """Wall seconds of the loop, each scan's, and each scan's CPU seconds."""
    t0, each, cpu = time.perf_counter(), [], []
    for i in range(n):
        floor = root / f"floor{i // 2}"
        t, c = time.perf_counter(), time.process_time()
        label_file(root / f"scan{i}" / "scan.ply", floor / "layout.yaml", root / "serial" / f"scan{i}.ply",
                   rooms_path=floor / "rooms.png", names_path=floor / "names.json", intermediate=True,
                   progress=False)
        each.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return time.perf_counter() - t0, each, cpu


def batch(manifest: Path, out: Path, workers: int) -> tuple[float, list[float], list[float]]:
    """Wall seconds of the run, each scan's task, and each task's CPU seconds."""
    t0 = time.perf_counter()
    result = run_batch(manifest, out, workers=workers, progress=False, log=lambda _: None)
    seconds = time.perf_counter() - t0
    bad = [r["id"] for r in result.records if r["status"] != "labelled"]
    if bad:
        raise SystemExit(f"not labelled: {bad}")
    return seconds, [r["seconds"] for r in result.records], [r["cpu_seconds"] for r in result.records]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scans", type=int, default=8)
    args = parser.parse_args()
    n = args.scans
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        manifest = make_scans(root, n)
        load_before = os.getloadavg()
        times = {"serial label loop": serial(root, n)}
        for workers in (1, 2):
            times[f"batch, {workers} worker{'s' * (workers > 1)}"] = batch(manifest, root / f"out{workers}", workers)
        load_after = os.getloadavg()
    print(f"{'run':<20} {'scans':>5} {'seconds':>8} {'scans/min':>9} {'median s/scan':>13} {'CPU s/scan':>10} "
          f"{'fixed s':>7}")
    for (name, (seconds, each, cpu)), workers in zip(times.items(), (1, 1, 2)):
        fixed = seconds - sum(each) / workers  # start-up, hashing, fusion, index: what the scans do not explain
        print(f"{name:<20} {n:>5} {seconds:>8.1f} {60 * n / seconds:>9.1f} {np.median(each):>13.2f} "
              f"{np.median(cpu):>10.2f} {fixed:>7.1f}")
    (one, one_each, one_cpu), (two, _, _), (loop, loop_each, loop_cpu) = (
        times[k] for k in ("batch, 1 worker", "batch, 2 workers", "serial label loop"))
    print(f"speed-up 2 workers / 1 worker: {one / two:.2f}x (target >= 1.7x); overhead of the 1-worker batch over "
          f"the serial loop: {100 * (one - loop) / loop:+.1f} % in all (target <= 10 %), "
          f"{100 * (sum(one_each) - sum(loop_each)) / sum(loop_each):+.1f} % in the scans' own seconds, "
          f"{100 * (sum(one_cpu) - sum(loop_cpu)) / sum(loop_cpu):+.1f} % in their CPU seconds")
    print(f"load average (1, 5, 15 min) before: {', '.join(f'{v:.2f}' for v in load_before)}; "
          f"after: {', '.join(f'{v:.2f}' for v in load_after)}; {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
