"""Read the ipa_room_segmentation floor plans as drawings, segment their rooms, score against the truth.

    python benchmarks/ipa_plans.py [--data ../shared/data/ipa_floorplans] [--method morphological]

Every ``NAME.png`` (0.05 m/px) is read by ``meshmap.layouts.read_layout`` with no option (a bare
image is a drawing) and its inside segmented by ``meshmap.transfer.segment`` with the method's
default bounds. The truth is ``NAME_gt.png``: its white regions (read by the same drawing rule),
4-connected, are the rooms; regions under ``MIN_ROOM`` m^2 are specks of the laser maps, not rooms.
Scores as in the ipa evaluation (Bormann et al., ICRA 2016), on the pixels free in the truth:
recall = mean over truth rooms of (best overlap with a segment / room area), precision = mean
over segments of (best overlap with a room / segment area), and segments / rooms. The reader's
own columns: the share of the truth's free pixels it reads as inside, its wall-surface length
(m), and the length of wall faces next to free space a ROS-threshold reading finds (what
meshmap read before).
Nothing here is tuned on these plans: the reader's threshold comes from each image's histogram.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from meshmap.fileio import read_image  # noqa: E402
from meshmap.layouts import LayoutOptions, read_layout  # noqa: E402
from meshmap.layouts.raster import read_drawing  # noqa: E402
from meshmap.occupancy import grey_image  # noqa: E402
from meshmap.transfer.segment import SegmentConfig, segment_rooms  # noqa: E402

RES = 0.05  # m per px (the data's README)
MIN_ROOM = 1.0  # m^2, smallest truth region counted as a room
CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def truth_rooms(path: Path) -> np.ndarray:
    """The truth's rooms: 4-connected free regions of ``NAME_gt.png`` of at least ``MIN_ROOM``, ids 1..N."""
    grey, alpha = grey_image(read_image(path), path)
    free = read_drawing(grey, alpha, RES, path)[0]
    count, comp, stats, _ = cv2.connectedComponentsWithStats(free.view(np.uint8), connectivity=4)
    keep = np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] * RES * RES >= MIN_ROOM) + 1
    lut = np.zeros(count, np.int32)
    lut[keep] = np.arange(1, len(keep) + 1)
    return lut[comp]


def score(truth: np.ndarray, segments: np.ndarray) -> tuple[float, float, int, int]:
    """ipa recall and precision of ``segments`` against ``truth`` on the truth's room pixels; counts."""
    on = truth > 0
    t, s = truth[on], segments[on].astype(np.int64)
    nt, ns = int(truth.max()) + 1, int(s.max()) + 1
    overlap = np.bincount(t * ns + s, minlength=nt * ns).reshape(nt, ns)[1:, 1:]   # rooms x segments
    room_area = np.bincount(t, minlength=nt)[1:]
    seg_area = overlap.sum(0)                                  # each segment's pixels on truth rooms
    seg = seg_area > 0
    recall = float(np.mean(overlap.max(1) / room_area)) if overlap.shape[1] else 0.0
    precision = float(np.mean(overlap.max(0)[seg] / seg_area[seg])) if seg.any() else 0.0
    return recall, precision, len(room_area), int(seg.sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data" / "ipa_floorplans")
    parser.add_argument("--method", choices=["morphological", "distance"], default="morphological")
    args = parser.parse_args()
    plans = sorted(p for p in args.data.glob("*.png") if not p.stem.endswith(("_gt", "_furnitures")))
    if not plans:
        raise SystemExit(f"no plans in {args.data}")
    cfg = SegmentConfig(method=args.method)
    print(f"ipa floor plans read as drawings, {args.method} segmentation (bounds {cfg.bounds()} m^2)")
    print(f"{'plan':18s} {'rooms':>5s} {'segs':>5s} {'ratio':>5s} {'recall':>6s} {'precis':>6s} {'inside':>6s} "
          f"{'wall m':>7s} {'ROS m':>6s} {'read s':>6s} {'seg s':>6s}")
    rows = []
    for path in plans:
        t0 = time.perf_counter()
        plan = read_layout(path, LayoutOptions(RES))
        t1 = time.perf_counter()
        segments = segment_rooms(plan.inside, RES, cfg)
        t2 = time.perf_counter()
        truth = truth_rooms(path.with_name(path.stem + "_gt.png"))
        recall, precision, n_rooms, n_segs = score(truth, segments)
        cover = float((plan.inside & (truth > 0)).sum() / (truth > 0).sum())
        wall = float(plan.map.occupied.sum()) * RES
        ros = read_layout(path, LayoutOptions(RES, layout_reading="ros")).map
        faces = ros.occupied & cv2.dilate(ros.free.view(np.uint8), CROSS).view(bool)  # walls next to free cells
        rows.append((recall, precision, n_segs / n_rooms, cover))
        print(f"{path.stem:18s} {n_rooms:5d} {n_segs:5d} {n_segs / n_rooms:5.2f} {recall:6.3f} {precision:6.3f} "
              f"{cover:6.3f} {wall:7.0f} {float(faces.sum()) * RES:6.0f} {t1 - t0:6.2f} {t2 - t1:6.2f}")
    r = np.array(rows)
    print(f"{'mean':18s} {'':5s} {'':5s} {r[:, 2].mean():5.2f} {r[:, 0].mean():6.3f} {r[:, 1].mean():6.3f} "
          f"{r[:, 3].mean():6.3f}")
    worst_ratio = r[np.argmax(np.abs(np.log(r[:, 2]))), 2]
    print(f"{'worst':18s} {'':5s} {'':5s} {worst_ratio:5.2f} {r[:, 0].min():6.3f} {r[:, 1].min():6.3f} "
          f"{r[:, 3].min():6.3f}")


if __name__ == "__main__":
    main()
