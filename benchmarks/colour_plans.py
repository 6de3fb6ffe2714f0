"""Floor plans whose rooms are painted in colours or shaded grey, as plans paint them: read like the grey plan?

    python benchmarks/colour_plans.py [--data ../shared/data] [--seed 0] [--quality 75]
                                      [--paint colours|greys|corridor]

Each of the 12 ipa_room_segmentation plans (``ipa_floorplans/NAME.png``) is painted: every room of
its truth (``NAME_gt.png``'s white regions) in a colour drawn from ``PALETTE`` (pastels to mid tones,
CIE L* 66-97), or with ``--paint greys`` in a light grey drawn from ``GREYS`` (5-15 % tints), or with
``--paint corridor`` only its largest room (the corridor, in the offices) in such a grey; the walls, the
outside and the door thresholds as drawn; written as PNG and as JPEG
(``--quality``). Each is read by ``meshmap.layouts.read_layout`` with no option and compared with the
grey plan's reading: the share of its inside read as inside (and of what is read, the share that is),
its wall-surface length, and the rooms the default segmentation finds (ipa recall and precision against
the truth, as ``benchmarks/ipa_plans.py``). Halmstad's two layouts are painted by the rooms their grey
reading segments into, written as JPEG, and every one of the 18 sensor maps aligned to both (``align()``,
the shipped configuration): the verdicts and how far apart the two alignments put the map's walls (m).
Nothing here is fitted: the fills' bars are the reader's constants, chosen from what colours and tints are
(``meshmap.layouts.raster.FILL_LIGHTNESS``, ``FILL_CHROMA``, ``FILL_GREY``, ``FILL_WIDTH``), not on these plans.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from ipa_plans import RES, score, truth_rooms  # noqa: E402
from meshmap.errors import MeshmapError  # noqa: E402
from meshmap.layouts import LayoutOptions, read_layout  # noqa: E402
from meshmap.transfer.segment import SegmentConfig, segment_rooms  # noqa: E402

PALETTE = np.array([  # RGB: light blue, mint, beige, light yellow, lavender, pink, salmon, pale cyan, sand, mid blue
    (200, 225, 250), (205, 240, 205), (240, 225, 200), (255, 248, 195), (225, 210, 240), (250, 215, 225),
    (250, 190, 170), (200, 240, 240), (225, 205, 160), (140, 180, 230)], np.uint8)
GREYS = np.array([217, 222, 228, 235, 242], np.uint8)  # 15 % to 5 % tints
PAINTS = ("colours", "greys", "corridor")


def paint(grey: np.ndarray, rooms: np.ndarray, seed: int, how: str = "colours") -> np.ndarray:
    """The plan in colour (BGR): every room's white pixels in a colour of the palette (``how`` "colours"), in a
    grey of ``GREYS`` ("greys") or only the largest room's in such a grey ("corridor"); the rest as drawn."""
    rng = np.random.default_rng(seed)
    n = int(rooms.max()) + 1
    colours = PALETTE[rng.integers(len(PALETTE), size=n)][:, ::-1] if how == "colours" else \
        np.repeat(GREYS[rng.integers(len(GREYS), size=n)][:, None], 3, 1)
    img = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    on = (rooms > 0) & (grey == grey.max())  # the plan's white (two of the laser plans' is 254)
    if how == "corridor":
        on &= rooms == np.bincount(rooms[on]).argmax()
    img[on] = colours[rooms[on]]
    return img


def compare(base, plan) -> tuple[float, float, float]:
    """Share of the grey reading's inside read as inside, share of what is read that is, wall ratio."""
    both = (base.inside & plan.inside).sum()
    return (float(both / base.inside.sum()), float(both / max(plan.inside.sum(), 1)),
            float(plan.map.occupied.sum() / base.map.occupied.sum()))


def ipa(data: Path, tmp: Path, seed: int, quality: int, how: str) -> None:
    cfg = SegmentConfig()
    print(f"ipa plans painted ({how}, seed {seed}), read as PNG and as JPEG q{quality}; inside: of the grey plan's "
          "(recall / precision), walls: length against the grey plan's")
    print(f"{'plan':18s} {'rooms':>5s} {'grey rec':>8s} {'prec':>6s} | {'PNG in':>6s} {'/ of':>6s} {'walls':>5s} "
          f"{'rec':>6s} {'prec':>6s} | {'JPEG in':>7s} {'/ of':>6s} {'walls':>5s} {'rec':>6s} {'prec':>6s} {'s':>5s}")
    rows = []
    for path in sorted(p for p in (data / "ipa_floorplans").glob("*.png") if not p.stem.endswith(("_gt", "_furnitures"))):
        truth = truth_rooms(path.with_name(path.stem + "_gt.png"))
        base = read_layout(path, LayoutOptions(RES))
        grey_score = score(truth, segment_rooms(base.inside, RES, cfg))
        img = paint(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE), truth, seed, how)
        row = [*grey_score[:2]]
        for suffix, params in ((".png", []), (".jpg", [cv2.IMWRITE_JPEG_QUALITY, quality])):
            out = tmp / f"{path.stem}{suffix}"
            cv2.imwrite(str(out), img, params)
            t = time.perf_counter()
            try:
                plan = read_layout(out, LayoutOptions(RES))
            except MeshmapError as e:  # no inside: nothing read, nothing segmented
                print(f"  {e}")
                row += [0.0, 0.0, 0.0, 0.0, 0.0]
                continue
            finally:
                seconds = time.perf_counter() - t
            row += [*compare(base, plan), *score(truth, segment_rooms(plan.inside, RES, cfg))[:2]]
        rows.append(row)
        print(f"{path.stem:18s} {int(truth.max()):5d} {row[0]:8.3f} {row[1]:6.3f} | {row[2]:6.3f} {row[3]:6.3f} "
              f"{row[4]:5.2f} {row[5]:6.3f} {row[6]:6.3f} | {row[7]:7.3f} {row[8]:6.3f} {row[9]:5.2f} {row[10]:6.3f} "
              f"{row[11]:6.3f} {seconds:5.2f}")
    r = np.array(rows)
    for name, v in (("mean", r.mean(0)), ("worst", np.where(np.isin(np.arange(r.shape[1]), [4, 9]),
                                                             r[np.argmax(np.abs(np.log(np.maximum(r, 1e-9))), 0),
                                                               np.arange(r.shape[1])],
                                                             r.min(0)))):
        print(f"{name:18s} {'':5s} {v[0]:8.3f} {v[1]:6.3f} | {v[2]:6.3f} {v[3]:6.3f} {v[4]:5.2f} {v[5]:6.3f} "
              f"{v[6]:6.3f} | {v[7]:7.3f} {v[8]:6.3f} {v[9]:5.2f} {v[10]:6.3f} {v[11]:6.3f}")


def halmstad(data: Path, tmp: Path, seed: int, quality: int, how: str) -> None:
    from meshmap.align import align
    from meshmap.occupancy import OccupancyMap

    res = 0.02
    print(f"\nHalmstad's layouts painted ({how}) by their grey reading's rooms, as JPEG q{quality}; each sensor map "
          "aligned to both")
    print(f"{'map':8s} {'grey':>9s} {'painted':>9s} {'apart m':>8s}")
    apart = []
    for env, n in (("E5", 14), ("HIH", 4)):
        path = data / "halmstad" / "maps" / env / "layout" / f"{env}_layout.png"
        base = read_layout(path, LayoutOptions(res))
        rooms = segment_rooms(base.inside, res, SegmentConfig())
        grey = cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), cv2.COLOR_BGRA2GRAY)
        painted = tmp / f"{env}_painted.jpg"
        cv2.imwrite(str(painted), paint(grey, rooms, seed, how), [cv2.IMWRITE_JPEG_QUALITY, quality])
        plan = read_layout(painted, LayoutOptions(res))
        inside, of, walls = compare(base, plan)
        print(f"{env}: painted plan's inside {inside:.3f} of the grey plan's ({of:.3f} of it is), walls {walls:.2f}")
        for i in range(1, n + 1):
            sensor = OccupancyMap.load(data / "halmstad" / "maps" / env / "pseudo_occupancy" / f"{env}_{i:02d}.png", res)
            a, b = align(sensor, base.map), align(sensor, plan.map)
            ys, xs = np.nonzero(sensor.occupied)
            pts = np.c_[xs, ys][:: max(1, len(xs) // 2000)].astype(float)
            d = float(np.median(np.linalg.norm(a.forward(pts) - b.forward(pts), axis=1))) * res
            apart.append(d)
            print(f"{env}_{i:02d}   {a.status:>9s} {b.status:>9s} {d:8.3f}", flush=True)
    print(f"median apart {np.median(apart):.3f} m, largest {max(apart):.3f} m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quality", type=int, default=75, help="JPEG quality of the painted plans")
    parser.add_argument("--paint", choices=PAINTS, default="colours", help="every room in a colour, in a light grey, "
                        "or only the largest in a light grey")
    parser.add_argument("--no-halmstad", action="store_true", help="only the ipa plans' readings")
    args = parser.parse_args()
    if not (args.data / "ipa_floorplans").is_dir():
        raise SystemExit(f"no ipa_floorplans in {args.data}")
    with tempfile.TemporaryDirectory() as tmp:
        ipa(args.data, Path(tmp), args.seed, args.quality, args.paint)
        if not args.no_halmstad:
            halmstad(args.data, Path(tmp), args.seed, args.quality, args.paint)


if __name__ == "__main__":
    main()
