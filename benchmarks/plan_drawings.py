"""Plans that draw what architectural and estate plans draw besides walls: do the scans align as to the same plan
without it?

    python benchmarks/plan_drawings.py [--draw swings|furniture|furniture-at-walls|text|bold-text|sheet|dimensions|dimensions-touching|dashes|hatches] [--cache /tmp/meshmap-heldout2]
                                       [--resolution 0.02] [--seed 0] [--jpeg QUALITY]
                                       [--only NAME[,NAME]]

heldout.py's generated floors (five flats, an office floor, offices in rows, a mirrored and a five-fold
symmetric floor) and their four scans each (part and one room, clean and degraded; made from heldout.py's
seeds and cached under ``--cache`` as it caches them). Each floor's plan image is drawn again at
``--resolution`` (a plan scanned or exported for print: 0.02 m/px is 1:100 at 127 dpi), once as it is and
once with, in 1 px anti-aliased lines in the walls' grey,

* ``swings``: a swing at every door, a leaf as wide as the doorway open at 90 degrees into the room the door
  opens to and the quarter arc its edge sweeps;
* ``furniture``: the outlines of two pieces of furniture in every room (beds, tables, sofas: rectangles of
  0.8-2 m a side at random places in the room, a fixed seed per floor plus ``--seed``, overlapping as drawn
  furniture does), standing free; ``furniture-at-walls``: the same, each with a side on a wall;
* ``text``: every room's name and size printed about its middle (:func:`print_names`: a font and a letter height per
  floor, drawn from ``--seed``); ``bold-text``: the same in bold (strokes 3 px);
* ``sheet``: both plans on a white page 2 m wider each way (:func:`on_a_sheet`), the drawn one with a frame round the
  sheet and a title block joined to it (:func:`frame`); ``dimensions``: the same page, the drawn one with a chain
  of dimensions along each side of the building (:func:`dimension`); ``dimensions-touching``: the same with the
  extension lines drawn from the facade, the outer walls drawn their 0.25 m thick on both;
* ``dashes``: a dashed rectangle standing free in every room, as plans draw what lies above the cut
  (:func:`dashed`);
* ``hatches``: tiles in every bathroom, kitchen and corridor, boards in every living room (:func:`hatch`).

Both are read by ``meshmap.layouts.read_layout`` with no option and every scan aligned to both (``align()``,
the shipped configuration). Printed per scan: status and RMS error (m) of the scan's truth against each (of
an ambiguous answer, its listed placement nearest the truth, the similarity alone), how many were drawn and
how many pieces the reader took as floor (overlapping outlines make one piece, one against a wall several);
then the counts of right answers accepted, ambiguous and refused, and of answers more than 1 m off.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import heldout as H  # noqa: E402
from meshmap.align import AlignConfig, align  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.layouts import LayoutOptions, read_layout  # noqa: E402

SUCCESS = 1.0  # m RMS


def floors():
    from meshmap.synth import apartment_plan, office_plan
    from meshmap.synth.plans import mirrored_plan, pentagon_plan, row_office_plan

    flats = [(12.0, 9.0), (9.0, 7.0), (15.0, 11.0), (13.5, 10.0), (10.5, 8.0)]
    out = [(f"flat_{k + 1}", "home", apartment_plan(k + 1, width=w, depth=d), 200 + k) for k, (w, d) in enumerate(flats)]
    return out + [("office_gen", "office", office_plan(1, width=24.0, depth=14.0), 300),
                  ("rows", "office", row_office_plan(), 301), ("mirror", "office", mirrored_plan(office_plan(2, width=22.0)), 302),
                  ("pentagon", "office", pentagon_plan(), 303)]


def answer(case, building, cfg=AlignConfig()) -> tuple[str, float]:
    """The status of ``case`` aligned to ``building``'s layout and the RMS error (m) of its truth: of the answer
    given or, when ambiguous, of the listed placement nearest the truth (its similarity), as a user would choose."""
    a = align(case.sensor, building.layout, cfg)
    error = H.rms(case, building, a.forward)
    if a.status == "ambiguous":
        error = min([error] + [H.rms(case, building, Similarity(np.array(p["similarity"]))) for p in a.alternatives])
    return a.status, error


def finer(image: np.ndarray, k: float) -> np.ndarray:
    """The plan drawn ``k`` times finer (each pixel a k x k block, as a finer rendering of the same drawing)."""
    return cv2.resize(image, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST)


def draw_swings(image: np.ndarray, doors: np.ndarray, free: np.ndarray, k: float, grey: int) -> int:
    """Draw a swing at each door (``doors``, ``free``: the plan's masks at its own resolution; a door in any
    direction, :func:`meshmap.synth.exports.doorways`) into ``image`` (``k`` times finer), in place; returns
    how many."""
    from meshmap.synth.exports import doorways

    found = doorways(doors, free)
    for c, along, side, width in found:
        hinge = (c + 0.5) * k - 0.5
        tip = hinge + side * width * k
        px = lambda v: tuple(int(t) for t in np.rint(v * 16))  # 4 fractional bits
        cv2.line(image, px(hinge), px(tip), grey, 1, cv2.LINE_AA, shift=4)
        a0, a1 = (np.degrees(np.arctan2(v[1], v[0])) for v in (along, side))
        lo, hi = sorted((a0, a1))
        lo, hi = (hi, lo + 360) if hi - lo > 180 else (lo, hi)
        cv2.ellipse(image, px(hinge), (int(round(width * k * 16)),) * 2, 0, lo, hi, grey, 1, cv2.LINE_AA, shift=4)
    return len(found)


def furnish(image: np.ndarray, plan, k: float, grey: int, rng: np.random.Generator, per_room: int = 2,
            at_walls: bool = False) -> int:
    """Draw ``per_room`` furniture outlines in every room of ``plan`` into ``image`` (``k`` times finer), in place:
    rectangles of 0.8-2 m a side, each wholly on the room's floor, a pixel off its walls or (``at_walls``) with
    one side on a wall's face (a bed's head, a sofa's back, a counter); returns how many."""
    count = 0
    for rid in plan.names:
        floor = (plan.rooms == rid).view(np.uint8)
        room = cv2.erode(floor, np.ones((3, 3), np.uint8)).view(bool)
        if at_walls:  # the room's cells with a wall left of them or above them
            left, above = np.zeros_like(room), np.zeros_like(room)
            left[:, 1:], above[1:] = floor[:, :-1] == 0, floor[:-1] == 0
            room = floor.view(bool) & (left | above)
        ys, xs = np.nonzero(room)
        if len(xs) < 20:
            continue
        for _ in range(per_room):
            w, h = rng.uniform(0.8, 2.0, 2) / plan.resolution
            for _ in range(20):  # a place where it fits
                i = rng.integers(len(xs))
                x0, y0 = xs[i], ys[i]
                x1, y1 = int(x0 + w), int(y0 + h)
                if y1 < room.shape[0] and x1 < room.shape[1] and floor[y0:y1 + 1, x0:x1 + 1].all() and \
                        (at_walls or room[y0:y1 + 1, x0:x1 + 1].all()):
                    on_wall = at_walls and floor[y0, x0 - 1] == 0, at_walls and floor[y0 - 1, x0] == 0
                    corner = (int(x0 * k) - on_wall[0], int(y0 * k) - on_wall[1])  # the wall side on its face
                    cv2.rectangle(image, corner, (int(x1 * k), int(y1 * k)), grey, 1, cv2.LINE_AA)
                    count += 1
                    break
    return count


FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_PLAIN, cv2.FONT_HERSHEY_COMPLEX,
         cv2.FONT_HERSHEY_SIMPLEX | cv2.FONT_ITALIC)


def print_names(image: np.ndarray, plan, k: float, grey: int, rng: np.random.Generator, stroke: int = 1) -> int:
    """Print every room's name (in capitals) and its size below it (``3.20 x 4.10``, the room's box in metres) into
    ``image`` (``k`` times finer), in place, as estate plans label rooms: 1 px anti-aliased strokes of one font for the
    plan (of ``FONTS``), letters 0.2-0.35 m high, narrowed to fit 85 % of the room's width, about its middle (strokes
    ``stroke`` px wide: 3 is bold, 0.06 m at 0.02 m/px); returns how many texts (two a room)."""
    font, height = FONTS[rng.integers(len(FONTS))], rng.uniform(0.2, 0.35) / plan.resolution * k  # px of the image
    count = 0
    for rid, name in plan.names.items():
        ys, xs = np.nonzero(plan.rooms == rid)
        if len(xs) < 20:
            continue
        w, h = (np.ptp(v) + 1 for v in (xs, ys))
        lines = [name.upper(), f"{w * plan.resolution:.2f} x {h * plan.resolution:.2f}"]
        cx, cy = (np.median(v) * k for v in (xs, ys))
        row = cy - height * 0.8
        for text in lines:
            size = cv2.getTextSize(text, font, 1.0, 1)[0]
            scale = min(height / size[1], 0.85 * w * k / size[0])
            tw, th = (v * scale for v in size)
            cv2.putText(image, text, (int(cx - tw / 2), int(row + th / 2)), font, scale, grey, stroke, cv2.LINE_AA)
            row += 1.6 * height
            count += 1
    return count


def on_a_sheet(image: np.ndarray, resolution: float, margin: float = 2.0, facade: float = 0.0) -> tuple[np.ndarray, int]:
    """The plan as a sheet prints it: its outside white, on a page ``margin`` m wider each way; and that in px. With
    ``facade`` (m), the outer walls drawn solid that much thicker, outwards: the generated plans draw a wall's
    face alone, one cell, the rest of its mass in the outside's grey."""
    pad = int(round(margin / resolution))
    outside = image == 205  # (the generated plans' outside grey)
    thick = outside & (cv2.distanceTransform((image >= 128).view(np.uint8), cv2.DIST_L2, 5) <= facade / resolution)
    page = np.where(thick, 0, np.where(outside, 255, image)).astype(np.uint8)
    return cv2.copyMakeBorder(page, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255), pad


def frame(image: np.ndarray, resolution: float, grey: int, rng: np.random.Generator) -> int:
    """Draw a frame round the sheet ``image`` in place, as CAD sheets do: a line 0.04-0.08 m thick (a 0.4-0.8 mm
    pen at 1:100) 0-1 m in from the image's edge, a title block of three rows joined to its lower right corner
    (4 x 1.2 m, in the margin below the plan) with the plan's name, scale and date printed in it; returns 1."""
    h, w = image.shape
    inset = int(rng.uniform(0.0, 1.0) / resolution)
    thick = max(1, int(round(rng.uniform(0.04, 0.08) / resolution)))
    x0, y0, x1, y1 = inset, inset, w - 1 - inset, h - 1 - inset
    cv2.rectangle(image, (x0, y0), (x1, y1), grey, thick, cv2.LINE_AA)
    bw, bh = int(4.0 / resolution), int(1.2 / resolution)
    cv2.rectangle(image, (x1 - bw, y1 - bh), (x1, y1), grey, thick, cv2.LINE_AA)
    for row, text in enumerate(("FLOOR PLAN", "SCALE 1:100", "2026-12-24")):
        y = y1 - bh + int((row + 1) * bh / 3)
        if row < 2:
            cv2.line(image, (x1 - bw, y), (x1, y), grey, 1, cv2.LINE_AA)
        scale = 0.25 / resolution / cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 1.0, 1)[0][1]
        cv2.putText(image, text, (x1 - bw + int(0.2 / resolution), y - int(0.1 / resolution)), cv2.FONT_HERSHEY_SIMPLEX,
                    scale, grey, 1, cv2.LINE_AA)
    return 1


def dimension(image: np.ndarray, resolution: float, grey: int, rng: np.random.Generator, touching: bool = False) -> int:
    """Draw dimension chains round the building on the sheet ``image`` in place, as construction plans do: on each
    side a line 0.8-1.5 m off the facade, extension lines every 2.5-4 m from 0.1-0.3 m off it (the drafting gap;
    ``touching``: from the facade itself, as many plans draw them) to 0.2 m past the line, a tick at each and the
    length printed over each span, 1 px anti-aliased; returns how many chains (4)."""
    ys, xs = np.nonzero(image < 128)
    box = (xs.min(), ys.min(), xs.max(), ys.max())
    px = lambda m: int(round(m / resolution))  # noqa: E731
    off, gap, step = px(rng.uniform(0.8, 1.5)), px(rng.uniform(0.1, 0.3)), px(rng.uniform(2.5, 4.0))
    gap = 0 if touching else gap
    for side in range(4):
        horizontal = side < 2
        a0, a1 = (box[0], box[2]) if horizontal else (box[1], box[3])
        face = (box[1], box[3], box[0], box[2])[side]
        out = -1 if side in (0, 2) else 1
        at = face + out * off
        ticks = np.r_[np.arange(a0, a1, step), a1]

        def xy(a, b):  # a along the side, b across it
            return (int(a), int(b)) if horizontal else (int(b), int(a))
        cv2.line(image, xy(a0, at), xy(a1, at), grey, 1, cv2.LINE_AA)
        for t in ticks:
            cv2.line(image, xy(t, face + out * gap), xy(t, at + out * px(0.2)), grey, 1, cv2.LINE_AA)
            cv2.line(image, xy(t - 4, at + 4), xy(t + 4, at - 4), grey, 1, cv2.LINE_AA)
        for t0, t1 in zip(ticks[:-1], ticks[1:]):
            text = f"{(t1 - t0) * resolution:.2f}"
            scale = 0.15 / resolution / cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 1.0, 1)[0][1]
            width = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)[0][0]
            if horizontal:
                cv2.putText(image, text, (int((t0 + t1 - width) / 2), at - px(0.08)), cv2.FONT_HERSHEY_SIMPLEX, scale,
                            grey, 1, cv2.LINE_AA)
    return 4


def dashed(image: np.ndarray, plan, k: float, grey: int, rng: np.random.Generator) -> int:
    """Draw in every room of ``plan`` a dashed outline standing free into ``image`` (``k`` times finer), in place, as
    plans draw what lies above the cut (upper cabinets, a beam, a skylight): a rectangle of 0.6-1 x 1.2-2.5 m wholly
    on the room's floor, its perimeter in dashes of one length (0.3-0.6 m) and gap (0.1-0.25 m) per floor, 1 px
    anti-aliased; returns how many rectangles."""
    dash, gap = rng.uniform(0.3, 0.6) / plan.resolution * k, rng.uniform(0.1, 0.25) / plan.resolution * k
    count = 0
    for rid in plan.names:
        room = cv2.erode((plan.rooms == rid).view(np.uint8), np.ones((5, 5), np.uint8)).view(bool)
        ys, xs = np.nonzero(room)
        if len(xs) < 20:
            continue
        w, h = rng.uniform(1.2, 2.5) / plan.resolution, rng.uniform(0.6, 1.0) / plan.resolution
        w, h = (w, h) if rng.random() < 0.5 else (h, w)
        for _ in range(20):
            i = rng.integers(len(xs))
            x0, y0, x1, y1 = xs[i], ys[i], int(xs[i] + w), int(ys[i] + h)
            if y1 < room.shape[0] and x1 < room.shape[1] and room[y0:y1 + 1, x0:x1 + 1].all():
                corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], float) * k
                at = 0.0  # where along the perimeter the pattern is, carried round the corners
                for a, b in zip(corners[:-1], corners[1:]):
                    length = np.linalg.norm(b - a)
                    u = (b - a) / length
                    for t in np.arange(-at, length, dash + gap):
                        t0, t1 = max(t, 0.0), min(t + dash, length)
                        if t1 > t0:
                            p0, p1 = (np.rint((a + u * v) * 16).astype(int) for v in (t0, t1))
                            cv2.line(image, tuple(p0), tuple(p1), grey, 1, cv2.LINE_AA, shift=4)
                    at = (at + length) % (dash + gap)
                count += 1
                break
    return count


def hatch(image: np.ndarray, plan, k: float, grey: int, rng: np.random.Generator) -> int:
    """Hatch floors into ``image`` (``k`` times finer), in place, as plans draw them: a grid of tiles (0.3-0.6 m, one
    size per floor) from wall to wall in every bathroom, kitchen and corridor, and boards (lines 0.15-0.25 m apart
    along the room's longer side) in every living room, 1 px anti-aliased, stopping a cell short of the doorways
    (as a hatch stops at the door's line); returns how many rooms."""
    tile, board = rng.uniform(0.3, 0.6) / plan.resolution * k, rng.uniform(0.15, 0.25) / plan.resolution * k
    doors = finer(cv2.dilate(plan.doors.view(np.uint8), np.ones((3, 3), np.uint8)), k).view(bool)
    count = 0
    for rid, name in plan.names.items():
        kind = "tiles" if any(w in name for w in ("bath", "kitchen", "corridor")) else \
            "boards" if "living" in name else None
        if kind is None:
            continue
        room = finer((plan.rooms == rid).view(np.uint8), k).view(bool)
        ys, xs = np.nonzero(room)
        x0, x1, y0, y1 = (int(v) for v in (xs.min(), xs.max(), ys.min(), ys.max()))
        lines = np.zeros_like(image)
        # (the grid's first line, on the wall's face, is the wall's own line)
        if kind == "tiles":
            for x in np.arange(x0 + tile, x1, tile):
                cv2.line(lines, (int(x), y0), (int(x), y1), 255, 1, cv2.LINE_AA)
            for y in np.arange(y0 + tile, y1, tile):
                cv2.line(lines, (x0, int(y)), (x1, int(y)), 255, 1, cv2.LINE_AA)
        elif x1 - x0 >= y1 - y0:
            for y in np.arange(y0 + board, y1, board):
                cv2.line(lines, (x0, int(y)), (x1, int(y)), 255, 1, cv2.LINE_AA)
        else:
            for x in np.arange(x0 + board, x1, board):
                cv2.line(lines, (int(x), y0), (int(x), y1), 255, 1, cv2.LINE_AA)
        ink = room & ~doors & (lines > 0)  # on the room's own floor only, up to its walls and door lines
        image[ink] = np.minimum(image[ink], (255 - (255 - grey) * lines[ink].astype(float) / 255).astype(np.uint8))
        count += 1
    return count


# what --draw draws into a plan's image (image, plan, k, grey, rng, m/px: how many drawn), and what the reader's
# notes say when it took them as floor
DRAWINGS = {
    "swings": (lambda im, plan, k, grey, rng, res: draw_swings(im, plan.doors, plan.layout_map().free, k, grey),
               ("door swings",)),
    "furniture": (lambda im, plan, k, grey, rng, res: furnish(im, plan, k, grey, rng),
                  ("standing free drawn in hairlines",)),
    "furniture-at-walls": (lambda im, plan, k, grey, rng, res: furnish(im, plan, k, grey, rng, at_walls=True),
                           ("standing free drawn in hairlines", "against the walls")),
    "text": (lambda im, plan, k, grey, rng, res: print_names(im, plan, k, grey, rng), ("text",)),
    "bold-text": (lambda im, plan, k, grey, rng, res: print_names(im, plan, k, grey, rng, stroke=3), ("text",)),
    "sheet": (lambda im, plan, k, grey, rng, res: frame(im, res, grey, rng), ("frame",)),
    "dimensions": (lambda im, plan, k, grey, rng, res: dimension(im, res, grey, rng), ("on the page",)),
    "dimensions-touching": (lambda im, plan, k, grey, rng, res: dimension(im, res, grey, rng, touching=True),
                            ("closed off between the facade",)),
    "dashes": (lambda im, plan, k, grey, rng, res: dashed(im, plan, k, grey, rng),
               ("dashes", "text", "outlines standing free")),
    "hatches": (lambda im, plan, k, grey, rng, res: hatch(im, plan, k, grey, rng), ("hatched",)),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draw", choices=list(DRAWINGS), default="swings")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-heldout2"))
    parser.add_argument("--resolution", type=float, default=0.02, help="m/px the plans are drawn at")
    parser.add_argument("--only", default="", help="floors whose names contain any of these (comma-separated)")
    parser.add_argument("--seed", type=int, default=0, help="added to each floor's seed for the furniture's places")
    parser.add_argument("--jpeg", type=int, metavar="QUALITY", help="both plans saved as JPEG of this quality (as "
                        "scanned and exported plans are), not PNG")
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    rows = []
    print(f"{'scan':24s} {'drawn':>5s} {'taken':>5s} | {'plain':>9s} {'m':>7s} | {args.draw:>9s} {'m':>7s}")
    for name, kind, plan, seed in floors():
        if args.only and not any(part in name for part in args.only.split(",")):
            continue
        b = H.synthetic(name, kind, plan, args.cache, seed)
        k = plan.resolution / args.resolution
        image = finer(cv2.imread(str(args.cache / f"{name}_plan" / "layout.png"), cv2.IMREAD_GRAYSCALE), k)
        pad = 0
        if args.draw in ("sheet", "dimensions", "dimensions-touching"):  # both on a white page; the plain one without
            # the frame, dimensions; their outer walls drawn solid (0.25 m, as generated) where chains touch them
            image, pad = on_a_sheet(image, args.resolution, facade=0.2 if args.draw == "dimensions-touching" else 0.0)
        grey = int(np.median(image[image < 128]))
        drawn = image.copy()
        rng = np.random.default_rng(seed + args.seed)
        draw, said = DRAWINGS[args.draw]
        count = draw(drawn, plan, k, grey, rng, args.resolution)
        layouts = []
        for label, img in (("plain" if not pad else "page", image), (args.draw, drawn)):
            suffix, params = (".png", []) if args.jpeg is None else \
                (f"_q{args.jpeg}.jpg", [cv2.IMWRITE_JPEG_QUALITY, args.jpeg])
            path = args.cache / f"{name}_{label}_{args.resolution:g}_{args.seed}{suffix}"
            cv2.imwrite(str(path), img, params)
            layouts.append(read_layout(path, LayoutOptions(args.resolution)))
        taken = sum(int(n.split()[0]) if n.split()[0].isdigit() else 1 for n in layouts[1].notes if any(w in n for w in said))
        for case in b.cases:
            fine = H.Case(case.building, case.name, case.sensor, case.src, (case.dst + 0.5) * k - 0.5 + pad)
            out = []
            for layout in layouts:
                out += answer(fine, H.Building(name, kind, layout.map))
            rows.append(out)
            print(f"{case.name:24s} {count:5d} {taken:5d} | {out[0]:>9s} {out[1]:7.3f} | {out[2]:>9s} {out[3]:7.3f}",
                  flush=True)
    for j, label in ((0, "plain"), (2, args.draw)):
        right = {s: sum(1 for r in rows if r[j] == s and r[j + 1] < SUCCESS) for s in ("accepted", "ambiguous", "rejected")}
        print(f"{label:7s} right place: {right['accepted']} accepted, {right['ambiguous']} ambiguous, "
              f"{right['rejected']} refused; more than {SUCCESS:g} m off: {sum(1 for r in rows if r[j + 1] >= SUCCESS)} "
              f"of {len(rows)}; median error {np.median([r[j + 1] for r in rows]):.3f} m")


if __name__ == "__main__":
    main()
