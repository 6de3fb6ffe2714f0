"""Vertex label accuracy and seconds per scan of the whole label chain on generated scans.

For every scan: convert -> align -> room lookup per vertex, against the
generator's ground truth (the room at each vertex's true layout position;
vertices within 0.15 m of another room are not scored, issue #4). Layout rooms
are the plan's own (as a user's --rooms image); --segment uses the layout
segmentation instead. Targets: accuracy >= 97 % on every scan; <= 60 s for a
300k-face scan on a 2-core machine.

    python benchmarks/label.py [--seeds 4] [--segment] [--big-faces 300000]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.test_label import vertex_accuracy  # noqa: E402  (the scoring the tests use)

from meshmap.label import label_vertices  # noqa: E402
from meshmap.synth import ScanConfig, apartment_plan, generate_scan, office_plan  # noqa: E402


def run(plan, cfg: ScanConfig, segment: bool) -> tuple[float, float, int, bool]:
    scan = generate_scan(plan, cfg)
    t0 = time.perf_counter()
    lab = label_vertices(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces), plan.layout_map(),
                         None if segment else plan.rooms, force=True)
    seconds = time.perf_counter() - t0
    if segment:  # score segmented ids by the true room each predicted room overlaps most
        lut = _match(lab.rooms, plan.rooms)
        accuracy, _ = vertex_accuracy(plan, scan, lut[lab.room_id])
    else:
        accuracy, _ = vertex_accuracy(plan, scan, lab.room_id)
    return accuracy, seconds, len(scan.mesh.faces), lab.alignment.accepted


def _match(predicted: np.ndarray, truth: np.ndarray) -> np.ndarray:
    lut = np.zeros(int(predicted.max()) + 1, np.int64)
    for p in np.unique(predicted[predicted > 0]):
        t = truth[predicted == p]
        t = t[t > 0]
        lut[p] = np.bincount(t).argmax() if len(t) else 0
    return lut


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--segment", action="store_true", help="segment the layout instead of the plan's rooms")
    parser.add_argument("--big-faces", type=int, default=300_000, help="face count of the timing scan (0: skip)")
    args = parser.parse_args()
    print(f"{'plan':<10} {'seed':>4} {'up':>2} {'faces':>7} {'verdict':>8} {'accuracy':>9} {'seconds':>8}")
    accuracies, times = [], []
    for seed in range(args.seeds):
        for make in (apartment_plan, office_plan):
            for up in ("y", "z"):
                cfg = ScanConfig(seed=100 + seed, up=up, tilt_deg=1.0 + 0.5 * seed % 2)
                acc, sec, n, ok = run(make(100 + seed), cfg, args.segment)
                accuracies.append(acc)
                times.append(sec)
                print(f"{make.__name__[:-5]:<10} {seed:>4} {up:>2} {n:>7} {'accepted' if ok else 'REJECTED':>8} "
                      f"{100 * acc:>8.2f}% {sec:>8.2f}")
    print(f"accuracy: min {100 * min(accuracies):.2f} %, mean {100 * np.mean(accuracies):.2f} % (target >= 97 %); "
          f"median {np.median(times):.2f} s per scan")
    if args.big_faces:
        plan = office_plan(7, width=30.0, depth=16.0)
        size = 0.2 * (len(generate_scan(plan, ScanConfig(seed=7, scanned_rooms="all")).mesh.faces) / args.big_faces) ** 0.5
        acc, sec, n, ok = run(plan, ScanConfig(seed=7, up="y", face_size=size, scanned_rooms="all"), args.segment)
        print(f"big scan: {n} faces, {sec:.1f} s (target <= 60 s), accuracy {100 * acc:.2f} %")


if __name__ == "__main__":
    main()
