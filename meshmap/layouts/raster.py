"""Raster layouts: a robot map (ROS YAML + image) or a drawing (a bare image of a floor plan).

A ROS map keeps its own thresholds (the trinary rule of its YAML). A bare image is read as
a *drawing* (:func:`read_drawing`), as people draw plans rather than as robots save maps:

* **inside** is the bright free space: grey at or above a threshold taken from the image's
  own histogram (half-way from its bright mode down to the next grey it holds), so JPEG
  noise and anti-aliasing around the paper white do not matter and no grey is assumed;
* **outside** is every non-free region reaching the image border in the grey of the border
  (the histogram basin around it), whatever that grey is: mid grey, black, transparent;
  a white page around the building (most of the border free) is outside too;
* **walls** are whatever bounds the inside, in any grey: lines, solid thick walls, filled
  pillars and courtyards, and free slivers narrower than ``CAVITY`` (between a wall's two
  lines), all kept whole in ``Layout.walls``; the map's wall *surface*
  (``Layout.map.occupied``) is only the one-pixel boundary facing the inside, which is all
  a sensor can see of a wall (a scan's wall must not fit anywhere inside a solid mass);
* **specks**, pieces standing free in the building smaller than ``SPECK`` both ways (the legs
  of furniture drawn in, dots, marks), are floor: no wall is that small;
* **door swings**, a door's leaf and the quarter arc it sweeps drawn in hairlines, are floor
  (:func:`door_swings`): a sensor sees through the doorway and no wall along the arc; so are the
  pieces standing free drawn in hairlines (furniture, fixtures, text), in plans drawn fine enough to
  tell a hairline from a wall;
* **colour fills**, rooms painted in a light colour (estate and presentation plans colour each room),
  are floor too (:func:`colour_fills`), read as the page's white: the grey threshold then lies where
  the same plan's in grey would. So are rooms shaded light grey (:func:`grey_fills`: a corridor, a
  zone), where the shading is room-wide and does not reach the image border (the page's own tone);
* **hatched floors**, a bathroom's tiles or a room's boards drawn in hairlines wall to wall
  (:func:`hatched_floors`), are floor: hairlines closer together than ``CAVITY`` over a region at least
  ``HATCHED`` wide (a flight of stairs is narrower, and stays).

``LayoutOptions.layout_reading`` (``--layout-reading ros|drawing``) forces either reading.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.fileio import read_image
from meshmap.geometry import bounding_box, pieces_of, smooth_1d
from meshmap.layouts import Layout, LayoutOptions
from meshmap.occupancy import FREE, UNKNOWN, OccupancyMap, as_uint8, grey_image, read_ros_yaml

ROS_SUFFIXES = {".yaml", ".yml"}
HISTOGRAM_SIGMA = 1.0  # grey levels: smoothing of the histogram before its modes are read
MODE_MASS = 0.002  # share of the pixels a histogram mode needs (thin lines hold ~0.3 %)
MODE_WIDTHS = 4  # a darker mode counts only beyond this many half-widths of the bright mode
PAGE_BORDER = 0.5  # share of free border pixels above which the free space at the border is a blank page
FRAME = 0.8  # share of the image's width and height a frame drawn round the sheet spans (a margin in from its edge)
CAVITY = 0.6  # m: free space narrower than this (between a wall's two lines) is wall, not room
DOOR_WIDTH = 1.2  # m, the widest gap in an outer wall that still closes the building off from a blank page
SPECK = 0.25  # m: a drawn piece standing free and smaller than this (both ways) is no wall: a structural pillar
# is larger; chair and table legs, dots and marks are not
HATCHED = 1.5  # m: the narrowest floor a plan hatches (tiles in a bathroom, boards in a room) that is read as floor;
# stairs' treads hatch a flight 0.9-1.2 m wide, and stay
PIECE = 1.0  # m: pieces standing free up to this size are said (pillars and furniture alike); a piece of text (letters
# touching) is no longer
DASH_GAP = 0.5  # m: the widest gap between two dashes of a dashed line (0.1-0.3 m at 1:50-1:100); a doorway
# between two walls in line is wider
LETTER = 0.5  # m: the tallest text a plan prints in its rooms (names, sizes: 0.2-0.35 m at 1:100); a wall drawn as
# thin as a letter's strokes and standing free is longer than that and dark along it
FILL_LIGHTNESS = 60.0  # CIE L*: a colour at least this light is a room's fill, not a wall: walls drawn in colour
# are dark or strong to stand out on white (pure red is L* 53, blue 32), fills pale (pastels 80-98) ...
FILL_CHROMA = 8.0  # ... and at least this colourful (CIE a*b* chroma): greys are 0, JPEG's colour noise on them a
# few units, pastel fills 15-30
THINNEST_WALL = 0.1  # m: strokes thinner than this are hairlines (a door's swing, furniture), not walls (0.1 m is
# 1 mm at 1:100); furniture is looked for only where that is 4 px or more: coarser, a table's outline and a
# room's walls are drawn alike (a wall drawn thinner still, as E5's, has a solid core: ``solid_cores``)
HAIRLINE_SHARE = 0.5  # a piece standing free this much hairline (the rest: where its lines cross or overlap) is
# drawn, not built: a bed's or a table's outline; a pillar is solid or drawn as heavy as the walls
FURNITURE = 4.0  # m: the longest side of a piece of furniture (a kitchen's counter, a meeting table) ...
FOOTPRINT = 4.0  # m^2: ... and the most floor its outline closes off (a bed is 3.2, a sofa 2, a wardrobe 1.2)
SWING_RADIUS = (0.5, 1.3)  # m: a door's leaf and so the radius of its swing's arc
SEAM_DARKER = 5.0  # CIE L*: a seam between two fills is at most this much darker than the darker of them
FILL_GREY = 215  # 8-bit grey: the darkest a room's grey shading is (10-15 % tints are 230-217); darker is no floor:
# a robot map's unknown is 205 (ROS map_saver's), the ipa laser plans leave unexplored areas inside at 204-211 ...
FILL_WIDTH = 0.8  # m: ... in a piece at least this wide: a hallway is 0.9 m or more, a wall mass or pillar that a
# plan fills light grey is thinner
POCKET = 2.0  # m: the widest strip of page a dimension chain touching the facade closes off (chains stand 0.8-1.5 m
# off it) ...
POCKET_SHARE = 0.5  # ... whose boundary is more than this share lines joined to the page (ink thinner than a
# wall) ...
FACADE_SHARE = 0.1  # ... and at least this share wall: the facade (a strip's is 35-45 %, 15 % where a window takes
# half its side)
READINGS = ("ros", "drawing")


def read_raster(path: Path, options: LayoutOptions) -> Layout:
    """A ROS map YAML or a bare image (which needs ``options.resolution``) as a layout.

    The YAML's thresholds apply to a ROS map, the drawing reading to a bare image, unless
    ``options.layout_reading`` says ``"ros"`` or ``"drawing"``.
    """
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    ros = path.suffix.lower() in ROS_SUFFIXES
    reading = options.layout_reading or ("ros" if ros else "drawing")
    if reading not in READINGS:
        raise MeshmapError(path, f"unknown layout reading {reading!r} (one of {', '.join(READINGS)})")
    fmt = "ros" if ros else "image"
    if reading == "ros":
        return layout_from_map(OccupancyMap.load(path, options.resolution), fmt)
    if ros:                                                    # the YAML's metadata, its image read as a drawing
        meta = read_ros_yaml(path, options.resolution)
        m = OccupancyMap(np.zeros((0, 0), np.uint8), meta["resolution"], meta["origin"], meta["mesh_to_map"])
        image_path, negate = meta["image"], meta["negate"]
    elif options.resolution is None:
        raise MeshmapError(path, "a bare layout image needs its resolution (metres per pixel)")
    else:
        m, image_path, negate = OccupancyMap(np.zeros((0, 0), np.uint8), options.resolution), path, False
    image = read_image(image_path)
    grey, alpha = grey_image(image, image_path)
    if negate:
        grey = 255 - grey
    inside, walls, outside, surface, doors, notes = read_drawing(grey, alpha, m.resolution, image_path,
                                                                 fills=None if negate else colour_fills(image))
    m = OccupancyMap.from_masks(surface, inside, m.resolution, origin=m.origin, mesh_to_map=m.mesh_to_map, path=path)
    return Layout(m, walls, inside, outside, doors, format=fmt, notes=notes)


def read_drawing(grey: np.ndarray, alpha: np.ndarray | None = None, resolution: float = 0.05,
                 path: Path | None = None, fills: np.ndarray | None = None):
    """Inside, walls, outside and wall surface of a drawn floor plan (see the module docstring).

    Parameters
    ----------
    grey : (H, W) uint8
        The plan in grey, 255 = white.
    alpha : (H, W) uint8, optional
        Its alpha channel: transparent pixels are never free.
    resolution : float
        Metres per pixel: a white page reaches in through gaps wider than ``DOOR_WIDTH`` only.
    path : path, optional
        For error messages.
    fills : (H, W) bool, optional
        Pixels painted in a light colour (:func:`colour_fills`): free, read as the page's white (255) so that
        a room's pastel is no darker grey for the threshold to stop above.

    Returns
    -------
    inside, walls, outside, surface, doors : (H, W) bool
        ``surface`` is the boundary of ``inside``: the non-inside pixels 4-adjacent to it; ``doors`` the doors
        drawn in their doorways (each swing's doorway and open leaf), floor, the openings of the layout.
    notes : list of str
        What the reading assumed, said out loud.
    """
    paper = np.ones(grey.shape, bool) if alpha is None else alpha > 0
    filled = paper & fills if fills is not None and fills.any() else None
    if filled is not None:  # read as if painted white: the threshold then lies where the grey plan's would
        grey = np.where(filled, np.uint8(255), grey)
    hist = cv2.calcHist([grey], [0], paper.view(np.uint8), [256], [0, 256]).ravel().astype(float)  # (np.bincount
    # of grey[paper]: the same counts, in twice the time)
    threshold, bright = free_threshold(hist)
    shaded = None
    if (unshaded := without_shading(grey, paper, threshold, resolution)) is not None:
        white, threshold, bright, shaded = unshaded
        tints = np.percentile(grey[shaded], [1, 99]).astype(int)  # (said below)
        grey = white
    free = paper & (grey >= threshold)
    notes = [f"read as a drawing: free = grey >= {threshold:g} (half-way from its white {bright} "
             "to the next grey)"]
    if filled is not None:
        notes.append(f"{filled.sum() * resolution ** 2:.1f} m^2 painted in light colours (L* >= {FILL_LIGHTNESS:g}, "
                     f"chroma >= {FILL_CHROMA:g}) taken as floor")
    if shaded is not None:
        notes.append(f"{shaded.sum() * resolution ** 2:.1f} m^2 shaded light grey (greys {tints[0]}-{tints[1]}, pieces "
                     f"at least {FILL_WIDTH:g} m wide away from the image border) taken as floor")
    free, drawn, pieces, doors = without_drawings(grey, free, resolution)
    notes += drawn
    comp, size, _ = pieces or pieces_of(~free)
    speck = size < SPECK / resolution
    if speck.any():  # a sensor sees the floor round a table's legs, and nothing at a mark on the paper
        free |= speck[comp]
        notes.append(f"{speck.sum()} specks smaller than {SPECK:g} m standing free (furniture legs, marks) taken "
                     "as floor")
    pieces = int(np.count_nonzero(~speck & (size < PIECE / resolution)))
    if pieces:  # said, not guessed at: a pillar and a plant pot look alike
        notes.append(f"{pieces} pieces {SPECK:g}-{PIECE:g} m across standing free kept as walls (pillars, or furniture "
                     "drawn in)")
    frame = sheet_frame(free, paper, resolution)
    page = free if frame is None else free | frame
    if frame is not None:  # the page inside it is the page
        notes.append("a frame round the sheet (and what it joins: a title block) is no wall")
    border = _border(page)
    outside = np.zeros(grey.shape, bool)
    if border.mean() > PAGE_BORDER:                            # a white page around the building
        outside |= blank_page(page, DOOR_WIDTH / resolution)
        notes.append("the white page at the image border is outside")
        marks = page_drawings(page & paper, outside, grey, resolution)
        if marks is not None:  # the page reaches in behind them, up to the building
            page = page | marks
            outside |= blank_page(page, DOOR_WIDTH / resolution)
            notes.append("lines drawn in hairlines on the page, standing free and enclosing nothing (dimensions, "
                         "boundaries), are no wall")
        pockets, count = page_pockets(page & paper, outside, resolution)
        if count:
            outside |= pockets
            notes.append(f"{count} strips of page closed off between the facade and hairlines drawn on the page "
                         f"touching it (dimension chains; {pockets.sum() * resolution ** 2:.1f} m^2) are outside")
    edge = _border(~page & paper)
    if edge.any():                                             # the border's own grey, reaching in from it
        level = int(np.bincount(_border(grey)[edge]).argmax())
        lo, hi = _basin(_smooth(hist), level)
        outside |= _reaches_border(~free & ((grey >= lo) & (grey <= hi) | ~paper))
        notes.append(f"outside = grey {lo}-{hi} reaching the image border")
    elif not paper.all():
        outside |= _reaches_border(~paper)
    inside, _ = without_cavities(free & ~outside, CAVITY / resolution)
    if not inside.any():
        raise MeshmapError(path, "the drawing has no free space inside a building (no bright region away from "
                                 "the page); if it is a robot map, read it with --layout-reading ros")
    surface = surface_of(inside)
    if not surface.any():
        raise MeshmapError(path, "the drawing's free space has no walls around it")
    walls = ~inside & ~outside | surface
    return inside, walls, outside, surface, doors & inside, notes


def without_drawings(grey: np.ndarray, free: np.ndarray, resolution: float):
    """``free`` with what a plan draws in hairlines besides its walls taken as floor, the notes saying so,
    :func:`~meshmap.geometry.pieces_of` the ink left where it was computed for it (else None), and the doors
    drawn in their doorways (:func:`door_swings`' radii, which room segmentation closes them with): door swings
    (:func:`door_swings`) and, in plans drawn fine enough to tell a hairline from a wall, furniture and fixtures
    outlined standing free (:func:`outlines`) or against the walls (:func:`outlines_at_walls`), and text; coarser,
    text printed bold alone. A sensor sees none of them as a wall: through a doorway, over a bed."""
    notes = []
    thin, wide = hairlines(~free, resolution)
    runs = _runs(thin)
    swings, doors, count = door_swings(thin, resolution, runs)
    if count:  # (the blob where leaf meets arc, wider than a hairline, is left a speck standing free)
        free = free | swings
        notes.append(f"{count} door swings (hairline arcs of {SWING_RADIUS[0]:g}-{SWING_RADIUS[1]:g} m about a hinge, "
                     "with their leaves) taken as floor")
    pieces = comp, size, area = pieces_of(~free)
    if THINNEST_WALL / resolution < 4:  # coarser, a table's outline and a room's walls are drawn alike: only the
        # text printed bold, which holds its letters' counters whatever its strokes' width, is told from walls
        # (no pixel taken as hairline, every piece is judged as bold text alone)
        text = outlines(comp, size, area, np.zeros_like(thin), grey, free, resolution)[1]
        if not text.any():
            return free, notes, pieces, doors
        notes.append(f"{text.sum()} pieces of text and symbols standing free (bold) taken as floor")
        return free | text[comp], notes, None, doors
    drawn, text, dashes = outlines(comp, size, area, thin & ~free, grey, free, resolution)
    if drawn.any():
        free = free | drawn[comp]
        if (drawn & ~text & ~dashes).any():
            notes.append(f"{(drawn & ~text & ~dashes).sum()} outlines standing free drawn in hairlines (furniture, "
                         "fixtures) taken as floor")
        if text.any():
            notes.append(f"{text.sum()} pieces of text and symbols standing free (in hairlines, or bold) taken as "
                         "floor")
        if dashes.any():
            notes.append(f"{dashes.sum()} dashes of dashed lines standing free (what lies above or below the cut) "
                         "taken as floor")
    against, count = outlines_at_walls(free, thin & ~free, wide, grey, resolution,
                                       None if swings.any() or drawn.any() else runs)  # (the runs of what is left)
    if count:
        free = free | against
        notes.append(f"{count} hairline pieces against the walls closing off under {FOOTPRINT:g} m^2 (furniture, "
                     "fixtures, counters) taken as floor")
    hatch = hatched_floors(thin & ~free, wide, resolution)
    if hatch is not None:
        free = free | hatch
        notes.append(f"{hatch.sum() * resolution ** 2:.1f} m^2 of floor hatched in hairlines (tiles, boards) taken "
                     "as floor")
    # where their lines crossed, blobs wider than a hairline are left standing free: the pieces are others
    return free, notes, None if drawn.any() or count or hatch is not None else pieces, doors


def hatched_floors(thin: np.ndarray, wide: np.ndarray, resolution: float) -> np.ndarray | None:
    """The hairlines (``thin``) with which a plan hatches a floor, a bathroom's tiles, a room's boards: where they lie
    closer together than ``CAVITY`` (closed over that width) over a region at least ``HATCHED`` wide, but for the
    pixels touching the walls (``wide``: a wall's anti-aliased rim is hairline too); None if none.

    Read as ink, a tiled bathroom was wall mass with slivers of cavity, all of it lost (9.1 of 9.2 m^2). A wall's two
    hairlines close into a band as narrow as the wall; stairs' treads hatch a flight 0.9-1.2 m wide, and stay.
    The regions are found in cells of 4 px (any hairline in a cell marks it), where the closing is cheap.
    """
    if not thin.any():
        return None
    f = 4
    h, w = thin.shape
    cells = cv2.resize(np.pad(thin, ((0, -h % f), (0, -w % f))).view(np.uint8) * np.uint8(255), None, fx=1 / f,
                       fy=1 / f, interpolation=cv2.INTER_AREA) > 0  # (x 255: a mean of one pixel in 16 is 16, not 0)
    k = int(CAVITY / resolution / f) | 1
    dense = cv2.morphologyEx(cells.view(np.uint8), cv2.MORPH_CLOSE,
                             cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))).view(bool)
    broad = cv2.distanceTransform(dense.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5) >= HATCHED / 2 / resolution / f
    if not broad.any():
        return None
    count, pieces = cv2.connectedComponents(dense.view(np.uint8), connectivity=8)
    keep = np.zeros(count, bool)
    keep[pieces[broad]] = True
    keep[0] = False
    region = cv2.resize(keep[pieces].view(np.uint8), (w + -w % f, h + -h % f), interpolation=cv2.INTER_NEAREST)
    lines = region[:h, :w].view(bool) & thin
    at_wall = cv2.dilate(wide.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    hatch = lines & ~at_wall
    # and where each line ends on a wall: a stub there would stand out of its face as the plan does not draw it
    return hatch | lines & at_wall & cv2.dilate(hatch.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)


def door_swings(thin: np.ndarray, resolution: float, runs=None) -> tuple[np.ndarray, np.ndarray, int]:
    """The door swings among a plan's hairlines (``thin``, :func:`hairlines`): pieces that are a quarter circle's
    arc of a radius in ``SWING_RADIUS`` about a hinge, with or without the leaf from the hinge to one end, in any
    orientation, or two such mirrored (a double door, its arcs meeting in the doorway's middle); returns their
    pixels, each swing's two radii drawn 2 px wide (its doorway and its leaf open: the door standing in its
    doorway, which room segmentation closes it with) and how many doors. ``runs``: :func:`_runs` of ``thin``,
    when known.

    Architectural plans draw every door so; read as ink, leaf and arc close the doorway and put 2.5 door widths
    of wall where a sensor sees none (``benchmarks/plan_drawings.py``).
    """
    _, xs, ys, _, starts, ends, side = runs or _runs(thin)
    swings, doors, count = np.zeros_like(thin), np.zeros(thin.shape, np.uint8), 0
    if not len(xs):
        return swings, doors.view(bool), count
    lo, hi = (r / resolution for r in SWING_RADIUS)
    # an arc bulges 0.29 of its radius off its chord: a straight stroke (a wall drawn thin, between its junctions)
    # spreads a pixel or so across itself, and is no swing
    n = np.diff(np.r_[starts, len(xs)]).astype(float)
    mx, my = (np.add.reduceat(v.astype(float), starts) / n for v in (xs, ys))
    sxx, syy, sxy = (np.add.reduceat(a.astype(float) * b, starts) / n - ma * mb
                     for a, b, ma, mb in ((xs, xs, mx, mx), (ys, ys, my, my), (xs, ys, mx, my)))
    minor = (sxx + syy) / 2 - np.sqrt(((sxx - syy) / 2) ** 2 + sxy ** 2)  # the covariance's smaller eigenvalue
    for j in np.flatnonzero((side >= 0.7 * lo) & (side <= 2.2 * hi + 3) & (minor >= 4.0)):
        p = np.c_[xs[starts[j]:ends[j]], ys[starts[j]:ends[j]]].astype(float)
        single = _swing(p, lo, hi)
        found = [single] if single is not None else _double_swing(p, lo, hi)
        if not found:
            continue
        for hinge, r, heading, span in found:  # the quarter disk each arc bounds: its hairlines are the leaf and arc
            reach = int(np.ceil(r)) + 2
            hx, hy = np.rint(hinge).astype(int)
            box = slice(max(hy - reach, 0), max(hy + reach + 1, 0)), slice(max(hx - reach, 0), max(hx + reach + 1, 0))
            gy, gx = np.mgrid[box]
            within = (np.hypot(gx - hinge[0], gy - hinge[1]) <= r + 2) & (np.abs(np.angle(np.exp(
                1j * (np.arctan2(gy - hinge[1], gx - hinge[0]) - heading)))) <= span / 2 + np.deg2rad(5))
            swings[box] |= thin[box] & within
            # the arc's ends (its pixels' extreme turns about the heading, which leans to the leaf's side)
            arc = thin[box] & within & (np.abs(np.hypot(gx - hinge[0], gy - hinge[1]) - r) <= max(1.5, 0.05 * r))
            turn = np.angle(np.exp(1j * (np.arctan2(gy - hinge[1], gx - hinge[0]) - heading)))[arc]
            for end in (heading + turn.min(), heading + turn.max()) if len(turn) else ():
                tip = hinge + r * np.array([np.cos(end), np.sin(end)])
                cv2.line(doors, *(tuple(int(v) for v in np.rint(q * 16)) for q in (hinge, tip)), 1, 2, cv2.LINE_8,
                         shift=4)
        count += 1
    return swings, doors.view(bool), count


def _runs(mask: np.ndarray):
    """The 8-connected pieces of a sparse ``mask`` as runs of their pixels: the label image, the pixels' x and y
    sorted by piece, each run's label, start and end, and each piece's size (the longer side of its box, px).
    (connectedComponentsWithStats takes 10 times as long on a 1585 px plan.)"""
    comp = cv2.connectedComponents(mask.view(np.uint8), connectivity=8)[1]
    ys, xs = _nonzero(mask)
    order = np.argsort(comp[ys, xs], kind="stable")
    ys, xs = ys[order], xs[order]
    labels = comp[ys, xs]
    starts = np.flatnonzero(np.diff(labels, prepend=-1))
    ends = np.r_[starts[1:], len(xs)]
    side = np.maximum(*(np.maximum.reduceat(v, starts) - np.minimum.reduceat(v, starts) + 1 for v in (xs, ys))) \
        if len(xs) else np.zeros(0, int)
    return comp, xs, ys, labels[starts], starts, ends, side


def _nonzero(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.nonzero`` of a 2-D bool mask (rows, columns, in its order), 10 times as fast where it is sparse."""
    p = cv2.findNonZero(mask.view(np.uint8))
    p = np.zeros((0, 2), np.intp) if p is None else p.reshape(-1, 2).astype(np.intp)  # (x, y) rows
    return p[:, 1], p[:, 0]


def hairlines(ink: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """The ink's hairlines (strokes thinner than ``THINNEST_WALL``: what an opening of the ink by the widest
    odd kernel a wall's width keeps leaves, within 2 px of the floor) and the rest of it (walls, solid pieces,
    the outside)."""
    k = max(3, (int(THINNEST_WALL / resolution) - 1) | 1)
    wide = cv2.morphologyEx(ink.view(np.uint8), cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    floor_side = cv2.dilate((~ink).view(np.uint8), np.ones((5, 5), np.uint8)).view(bool)  # a hairline's every pixel
    return ink & ~wide.view(bool) & floor_side, wide.view(bool)


def solid_cores(grey: np.ndarray, free: np.ndarray, box: tuple[slice, slice], dark: int | None = None) -> np.ndarray:
    """The ink in ``box`` whose solid core (its pixels darker than half-way from the page's white to the walls'
    darkest grey, ``dark`` or the darkest tenth of the box's ink within 3 px of the floor: :func:`darkest`) is
    3 px wide or more: a wall's, however thin it is drawn (Halmstad E5's 3 px lines at 0.02 m/px), never a
    hairline's (anti-aliased, a 1 px line spreads over 2-3 px of ink, one or two of them dark), which is what
    tells the two apart where they are as wide in ink. A box holding a hairline alone needs the plan's
    ``dark``: its own darkest is the line's, which a line between two pixel rows draws half grey."""
    g, f = grey[box], free[box]
    ink = ~f
    if not f.any() or dark is None and (dark := darkest(g, f)) is None:
        return ink
    solid = g <= (dark + _grey_quantile(g[f], 0.5)) / 2  # (half-way from the page's white)
    core = cv2.morphologyEx(solid.view(np.uint8), cv2.MORPH_OPEN, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3)))
    return ink & core.view(bool)


def darkest(grey: np.ndarray, free: np.ndarray) -> int | None:
    """The walls' darkest grey: the darkest tenth of the ink within 3 px of the floor (None: no such ink)."""
    near = ~free & cv2.dilate(free.view(np.uint8), np.ones((7, 7), np.uint8)).view(bool)
    return _grey_quantile(grey[near], 0.1) if near.any() else None


def _grey_quantile(values: np.ndarray, q: float) -> int:
    """The ``q`` quantile of uint8 ``values`` (from their histogram: a tenth of np.percentile's time)."""
    return int(np.searchsorted(np.cumsum(np.bincount(values, minlength=256)), q * values.size))


def outlines(comp: np.ndarray, size: np.ndarray, area: np.ndarray, thin: np.ndarray, grey: np.ndarray,
             free: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which of the pieces standing free (``comp``, ``size``, ``area``: :func:`~meshmap.geometry.pieces_of` of the ink) are
    drawn in hairlines (``thin``), at least ``HAIRLINE_SHARE`` of their ink, ``SPECK`` to ``FURNITURE`` long, and
    are no wall: outlines enclosing more floor than they ink, at least ``SPECK`` squared (a bed's, a table's, a
    bathtub's outline; not a building whose walls are drawn as pairs of hairlines, which encloses its rooms), or
    text and symbols, up to ``PIECE`` long (letters touch in few fonts; a wall drawn as a pair of
    hairlines, unfilled, is one piece longer than that), strokes spreading across their piece's long axis (a
    tenth of their spread along it or more: no straight line) with no solid core ``LETTER`` long
    (:func:`solid_cores` of ``grey``, ``free``: a wall drawn thin runs its core along it, a letter's anti-aliased
    strokes are 3 px dark where they curve or meet, or along a stroke, never longer than the letter is tall),
    or the dashes of dashed lines: straight strokes without that core with another piece of such ink (or a
    speck: a dash-dot line's dot) in line with them, within half ``THINNEST_WALL`` of their line and ``DASH_GAP``
    beyond an end (a dashed line's gaps are 0.1-0.3 m, a doorway between two walls 0.6 m or more); and which of
    them are text, which dashes. The cores are judged against the plan's walls' grey (:func:`darkest`).

    Read as ink, such an outline is wall the sensor never sees, standing in the floor it does (heldout.py's 36
    scans of nine generated floors drawn with two a room at 0.02 m/px: 6 right answers accepted of 16,
    ``benchmarks/plan_drawings.py``); so is a room's printed name, and the white between its letters and lines
    is narrower than a room (``CAVITY``); a dashed line draws what lies above or below the cut (upper cabinets,
    beams, a roof's edge), no wall. A wall standing free, however thin it is drawn, encloses nothing and has a
    solid core (Halmstad E5's are 3 px lines at 0.02 m/px); furniture drawn against a wall is part of it.
    Text printed bold is no hairline: a word of it is text when it holds its letters' counters
    (:func:`_bold_text`), and so are a line of small pieces holding two between them and the pieces beside text
    (:func:`_rest_of_text`).
    """
    least = SPECK / resolution
    hairline = np.bincount(comp[thin], minlength=len(size)) >= HAIRLINE_SHARE * area
    out = hairline & (size >= least) & (size <= FURNITURE / resolution)
    bold = ~hairline & (size >= least) & (size <= PIECE / resolution)
    bold[0] = False
    text, dashes = np.zeros_like(out), np.zeros_like(out)
    if not (out.any() or bold.any()):
        return out, text, dashes
    in_line = out | (size < least)  # what a dash may have in line with it
    dark = darkest(grey[::2, ::2], free[::2, ::2])  # (a plan's walls' grey, from a quarter of its pixels)
    for i, box, piece, xy in _each_piece(comp, bold):
        text[i] = _bold_text(piece, xy, LETTER / resolution) and not _long_core(grey, comp, i, box, free,
                                                                               LETTER / resolution, dark)
    for i, box, piece, xy in _each_piece(comp, out):
        if np.count_nonzero(piece & ~_reaches_border(piece)) >= max(area[i], least ** 2):  # (the floor it encloses)
            continue
        out[i] = False
        if _long_core(grey, comp, i, box, free, LETTER / resolution, dark):
            continue
        (minor, major), vectors = np.linalg.eigh(np.cov(xy.T.astype(float)))
        if minor >= 0.01 * major:  # (a tenth of the spread: variances)
            out[i] = text[i] = size[i] <= PIECE / resolution
        else:
            dashes[i] = _in_line(comp, i, xy, vectors[:, 1], in_line, THINNEST_WALL / 2 / resolution,
                                 DASH_GAP / resolution)
    text = _rest_of_text(comp, size, ~out & ~text, text, least, LETTER / resolution)
    return out | dashes | text, text, dashes


def _rest_of_text(comp: np.ndarray, size: np.ndarray, free_standing: np.ndarray, text: np.ndarray, least: float,
                  letter: float) -> np.ndarray:
    """``text`` (a bool per piece of ``comp``) with the pieces under a ``letter`` (px) among ``free_standing`` that
    are text too: a line of them, each within a quarter of a letter of the next, holding two counters between
    them as a word does (:func:`_bold_text`: a number whose digits hold one each, 3.30 x 4.50 with the 4 filled),
    and those beside text, a letter or two too small to hold two (R, 11, 9), as far along the line as they go
    (through the specks between, pieces under ``least``: a dot, an x)."""
    text = text.copy()
    rest = free_standing & (size <= letter)
    rest[0] = False
    gap = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * int(letter / 4) + 1,) * 2)
    big = rest & (size >= least)
    if big.any():  # (a line of specks alone is floor already)
        _, line, stats, _ = cv2.connectedComponentsWithStats(cv2.dilate(rest[comp].view(np.uint8), gap), connectivity=8)
        for g in np.unique(line[big[comp]]):
            x, y, w, h = stats[g, :4]
            box = slice(y, y + h), slice(x, x + w)
            members = np.unique(comp[box][(line[box] == g) & rest[comp[box]]])
            ink = np.isin(comp[box], members)
            if len(members) > 1 and _bold_text(np.pad(~ink, 1, constant_values=True), np.argwhere(ink)[:, ::-1],
                                               letter):
                text[members], rest[members] = True, False
    while text.any() and rest.any():
        beside = np.unique(comp[cv2.dilate(text[comp].view(np.uint8), gap).view(bool) & rest[comp]])
        if not len(beside):
            break
        text[beside], rest[beside] = True, False
    return text

def _bold_text(floor: np.ndarray, xy: np.ndarray, letter: float) -> bool:
    """Whether a piece standing free, drawn solid (its ``floor``: :func:`_each_piece`; its pixels ``xy``), is a word
    printed bold: letters touching (a word is one piece), their counters at least two holes in it (O, A, R, 0, 6,
    8, 9), each under half a ``letter`` (px) either way, and the piece a line of letters, neither straight nor as
    broad as it is long (its spread across under two thirds of its spread along: a word of two letters is half
    again as long as it is high). No wall standing free encloses two small holes; a pillar or a stub drawn solid
    encloses none, and a column or a shaft drawn as a box with its diagonals is square."""
    holes = (floor & ~_reaches_border(floor)).view(np.uint8)
    stats = cv2.connectedComponentsWithStats(holes, connectivity=4)[2][1:]
    if len(stats) < 2 or (np.maximum(stats[:, 2], stats[:, 3]) > letter / 2).any():
        return False
    minor, major = np.linalg.eigvalsh(np.cov(xy.T.astype(float)))
    return bool(0.01 * major <= minor <= (2 / 3) ** 2 * major)  # (variances)


def _in_line(comp: np.ndarray, i: int, xy: np.ndarray, direction: np.ndarray, drawn: np.ndarray, aligned: float,
             gap: float) -> bool:
    """Whether a piece ``drawn`` other than ``i`` (straight, its pixels ``xy`` along ``direction``) lies in line with
    it beyond one of its ends: within ``aligned`` px across the line, ``gap`` px along it."""
    middle = xy.mean(0)
    half = np.abs((xy - middle) @ direction).max()
    steps = np.arange(1.0, gap + 1.0)
    normal = direction[::-1] * np.array([-1.0, 1.0])
    probes = [middle + s * direction * (half + t) + a * normal for s in (-1, 1) for t in steps
              for a in np.linspace(-aligned, aligned, 3)]
    x, y = np.rint(np.array(probes)).astype(int).T
    on = (x >= 0) & (y >= 0) & (x < comp.shape[1]) & (y < comp.shape[0])
    labels = comp[y[on], x[on]]
    return bool(drawn[labels[(labels != i) & (labels != 0)]].any())


def _each_piece(comp: np.ndarray, chosen: np.ndarray):
    """For each piece of ``comp`` ``chosen`` (a bool per label): its label, box, the box's floor padded by a pixel of
    floor (True: not the piece) and its pixels' (x, y)."""
    ys, xs = _nonzero(chosen[comp])
    label = comp[ys, xs]
    for i in np.flatnonzero(chosen):
        on = label == i
        box = slice(ys[on].min(), ys[on].max() + 1), slice(xs[on].min(), xs[on].max() + 1)
        yield i, box, np.pad(comp[box] != i, 1, constant_values=True), np.c_[xs[on], ys[on]]


def _long_core(grey: np.ndarray, comp: np.ndarray, i: int, box: tuple[slice, slice], free: np.ndarray, length: float,
               dark: int | None = None) -> bool:
    """Whether piece ``i`` of ``comp`` (in ``box``) has a solid core (:func:`solid_cores`) ``length`` px long or more,
    judged in its box grown by 2 px (the floor beside a straight line's)."""
    box = tuple(slice(max(b.start - 2, 0), b.stop + 2) for b in box)
    core = (solid_cores(grey, free, box, dark) & (comp[box] == i)).view(np.uint8)
    stats = cv2.connectedComponentsWithStats(core, connectivity=8)[2][1:]
    return bool((np.maximum(stats[:, 2], stats[:, 3]) >= length).any())


def outlines_at_walls(free: np.ndarray, thin: np.ndarray, wide: np.ndarray, grey: np.ndarray,
                      resolution: float, runs=None) -> tuple[np.ndarray, int]:
    """The hairline pieces (``thin``) drawn against the walls (``wide``) that close off nothing but a piece of
    furniture's footprint: up to ``FURNITURE`` long, with no solid core (:func:`solid_cores` of ``grey``: a wall
    drawn as thin has one), touching at least two pieces of floor (``free``), all but the largest of them under
    ``FOOTPRINT`` and at least ``CAVITY`` wide (a bed's, a sofa's, a counter's outline, a wall one of its sides;
    not the white between a wall's two lines); and how many. ``runs``: :func:`_runs` of ``thin``, when known.

    A hairline between two rooms closes off more, and stays.
    """
    comp, xs, ys, labels, starts, ends, side = runs or _runs(thin)
    # touching the walls, but mostly off them: a wall's anti-aliased rim is a hairline along it all its length
    at_wall = cv2.dilate(wide.view(np.uint8), np.ones((3, 3), np.uint8))[ys, xs]
    along = np.add.reduceat(at_wall.astype(int), starts) if len(xs) else np.zeros(0, int)
    run = np.flatnonzero((along > 0) & (along <= 0.5 * (ends - starts)) & (side <= FURNITURE / resolution)
                         & (side >= SPECK / resolution))
    if not len(run):
        return np.zeros_like(free), 0
    px, py = (np.concatenate([v[starts[j]:ends[j]] for j in run]) for v in (xs, ys))
    near = slice(max(py.min() - 4, 0), py.max() + 5), slice(max(px.min() - 4, 0), px.max() + 5)
    cored = np.zeros(comp.max() + 1, bool)
    cored[comp[near][solid_cores(grey, free, near) & thin[near]]] = True
    run = run[~cored[labels[run]]]
    if not len(run):
        return np.zeros_like(free), 0
    floor = cv2.connectedComponents(free.view(np.uint8), connectivity=4)[1]  # (with stats: 3 times as long)
    floor_area = np.bincount(floor.ravel()) * resolution ** 2
    floor_area[0] = 0.0
    out = np.zeros(comp.max() + 1, bool)
    for j in run:
        i, px, py = labels[j], xs[starts[j]:ends[j]], ys[starts[j]:ends[j]]
        box = slice(max(py.min() - 1, 0), py.max() + 2), slice(max(px.min() - 1, 0), px.max() + 2)
        piece = cv2.dilate((comp[box] == i).view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
        sides = np.unique(floor[box][piece])
        sides = sides[sides > 0][np.argsort(floor_area[sides[sides > 0]])]
        # all but the largest small, and each as wide as a footprint: the white between a wall's two lines is
        # narrower than CAVITY (a wall drawn as a pair of hairlines beside a solid one is no furniture)
        out[i] = len(sides) >= 2 and floor_area[sides[-2]] <= FOOTPRINT and all(
            cv2.distanceTransform((floor[box] == f).view(np.uint8), cv2.DIST_L2, 3).max() * 2 >= CAVITY / resolution
            for f in sides[:-1])
    return out[comp], int(out.sum())


def _double_swing(p: np.ndarray, lo: float, hi: float) -> list[tuple[np.ndarray, float, float, float]]:
    """A double door's two swings (:func:`_swing` of each half of the pixels ``p``, across the doorway's middle,
    along the piece's long axis), hinged at the doorway's two ends; [] when ``p`` is none (a half circle's
    two quarter arcs are hinged at one point)."""
    c = p.mean(0)
    along = (p - c) @ np.linalg.svd(p - c, full_matrices=False)[2][0]
    halves = [_swing(p[half], lo, hi) for half in (along < 0, along >= 0)]
    if any(h is None for h in halves):
        return []
    (h1, r1, *_), (h2, r2, *_) = halves
    return halves if np.hypot(*(h1 - h2)) >= 1.5 * (r1 + r2) / 2 else []


def _swing(p: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, float, float, float] | None:
    """A swing's hinge, radius (px, in [lo, hi]), the heading of its arc's middle from the hinge and the angle
    the piece spans about it, when the pixels ``p`` (x, y) are one; else None.

    The arc's two ends are the piece's farthest pair (with the leaf: the leaf's tip and the arc's end at the
    wall), and the hinge the apex of the right isosceles triangle over them, on either side; the piece is a
    swing when it lies within the radius of the hinge, at least half of it on the arc, which spans 70-110 deg.
    """
    if len(p) < 2:
        return None
    a = p[np.argmax(((p - p.mean(0)) ** 2).sum(1))]
    b = p[np.argmax(((p - a) ** 2).sum(1))]  # the farthest pair (nearly)
    r = np.hypot(*(b - a)) / np.sqrt(2)
    if not lo <= r <= hi:
        return None
    for hinge in ((a + b) / 2 + np.array([-1, 1]) * (b - a)[::-1] / 2, (a + b) / 2 - np.array([-1, 1]) * (b - a)[::-1] / 2):
        d = np.hypot(*(p - hinge).T)
        heading = np.arctan2(*(p - hinge).mean(0)[::-1])
        turn = np.angle(np.exp(1j * (np.arctan2(p[:, 1] - hinge[1], p[:, 0] - hinge[0]) - heading)))
        on_arc = np.abs(d - r) <= max(1.5, 0.05 * r)
        if d.max() <= r + 2 and on_arc.mean() >= 0.5 and np.deg2rad(70) <= np.ptp(turn[on_arc]) <= np.deg2rad(110):
            return hinge, r, heading, float(np.ptp(turn))
    return None


def colour_fills(image: np.ndarray) -> np.ndarray | None:
    """The pixels of a colour image painted in a light colour, CIE L* >= ``FILL_LIGHTNESS`` and chroma >=
    ``FILL_CHROMA``: the rooms of a plan that colours them; None for an image without colour.

    Read as grey, a room's pastel is a grey between the page's white and the walls', and the half-way rule of
    :func:`free_threshold` stops above it: such a plan had no inside at all.
    """
    if image.ndim != 3 or image.shape[2] < 3:
        return None
    # a grey image stored in colour (Halmstad's, the ipa plans) has no fill: looked for on every 4th pixel of every
    # 4th row, where a room's fill cannot hide (a 1585 px plan: 1 ms, the whole image 10 ms)
    b, g, r = cv2.split(np.ascontiguousarray(image[::4, ::4]))[:3]
    if not (cv2.countNonZero(cv2.absdiff(b, g).reshape(-1)) or cv2.countNonZero(cv2.absdiff(g, r).reshape(-1))):
        return None
    fills, L = fill_colours(np.ascontiguousarray(as_uint8(image[..., :3])))
    # where two fills meet (a doorway between rooms of two colours), anti-aliasing and JPEG's chroma blur mix them
    # into a line of light grey (blue and yellow: chroma 2) that would be read as a wall across the doorway: a
    # pixel between fills (their closing) as light as the darkest of them near it is a seam; a thin wall's pixels
    # blurred into the fills either side are darker than both
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    between = cv2.morphologyEx(fills.view(np.uint8), cv2.MORPH_CLOSE, disk).view(bool) & ~fills
    darkest = cv2.erode(np.where(fills, L, np.uint8(255)), disk)
    return fills | (between & (L.astype(np.int16) >= darkest.astype(np.int16) - SEAM_DARKER * 255 / 100))


def grey_fills(grey: np.ndarray, paper: np.ndarray, threshold: float,
               resolution: float) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The rooms of a plan shaded light grey: the pieces of grey from ``FILL_GREY`` up to the free ``threshold``
    (:func:`free_threshold`) that are at least ``FILL_WIDTH`` wide somewhere and do not reach the image border,
    and their tint (each pixel's 3 x 3 mean grey; 0 elsewhere); (None, None) when there are none.

    A plan shading its corridor or a zone in grey has that grey as the next one below its white, and the
    half-way rule reads the shading as wall: a shaded corridor is lost, rooms all shaded leave no inside.
    Width tells a room from what else a plan draws in light grey, the anti-aliased edges of its lines and
    light-grey walls and pillars; a piece reaching the image border is the page's own tone (the outside).
    A piece is taken within ``FILL_WIDTH`` of where it is that wide: its corners, not what it touches beyond
    them (a light-grey wall drawn against the shading without a line between). The greys are those of the
    plan's 3 x 3 means: a tint's pixels scatter by a few levels (JPEG, scanning), its pieces' do not.
    """
    if threshold <= FILL_GREY:
        return None, None
    grey = grey if paper.all() else np.where(paper, grey, np.uint8(0))
    radius = FILL_WIDTH / resolution / 2
    # looked for first in means over blocks of a third of the radius, of which a piece that wide holds 2 x 2 whole
    # (the square inside its disc is 4.2 blocks a side): most plans have none (office_g: 2 ms, not 30)
    k = max(1, int(radius / 3))
    blocks = cv2.resize(grey, (max(1, grey.shape[1] // k), max(1, grey.shape[0] // k)), interpolation=cv2.INTER_AREA)
    light = (blocks >= FILL_GREY) & (blocks < threshold)
    if not (light[:-1, :-1] & light[1:, :-1] & light[:-1, 1:] & light[1:, 1:]).any():
        return None, None
    mean = cv2.blur(grey, (3, 3))
    band = (mean >= FILL_GREY) & (mean < threshold)
    core = cv2.distanceTransform(band.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5) >= radius
    if not core.any():
        return None, None
    comp = cv2.connectedComponents(band.view(np.uint8), connectivity=8)[1]
    wide = np.zeros(comp.max() + 1, bool)
    wide[comp[core]] = True
    wide[np.r_[comp[0], comp[-1], comp[:, 0], comp[:, -1]]] = False  # (label 0, not band, with them)
    near = cv2.distanceTransform((~core).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5) <= 2 * radius
    fills = wide[comp] & near
    if not fills.any():
        return None, None
    return fills, np.where(fills, mean, np.uint8(0))


def without_shading(grey: np.ndarray, paper: np.ndarray, threshold: float, resolution: float):
    """The drawing with its rooms shaded light grey (:func:`grey_fills`) read as the page's white: the grey, its
    free threshold and white, and the shaded pixels; None when nothing is shaded.

    Each round paints the shading found white and reads the threshold again: the next grey is then another
    tint's, now below the white (a plan shading rooms in 5 tints takes 3 rounds), or the walls'.
    """
    shaded, tint, white = None, None, grey
    while True:
        fills, tone = grey_fills(white, paper, threshold, resolution)
        if fills is None:
            break
        shaded, tint = (fills, tone) if shaded is None else (shaded | fills, np.where(fills, tone, tint))
        white = np.where(fills, np.uint8(255), white)
        threshold, _ = free_threshold(np.bincount(white[paper], minlength=256).astype(float))
    return None if shaded is None else (*_unshaded(grey, paper, shaded, tint), shaded)


def _unshaded(grey: np.ndarray, paper: np.ndarray, fills: np.ndarray, tint: np.ndarray):
    """The drawing with its shading (:func:`grey_fills`) read as the page's white, its free threshold and white.

    The fills' own pixels are white. At their rim, within 2 px, a pixel mixes the tint (the nearest fill's)
    with what borders it (its wall's grey): it is read as the same mix of white, as the plan unshaded draws it,
    so that a wall is as thick as there; the rim is left out of the histogram the threshold, and so the walls'
    grey, are read from.
    """
    grow = np.ones((5, 5), np.uint8)
    rim = cv2.dilate(fills.view(np.uint8), grow).view(bool) & ~fills & paper
    out = np.where(fills, np.uint8(255), grey)
    threshold, bright = free_threshold(np.bincount(out[paper & ~rim], minlength=256).astype(float))
    wall = max(2 * threshold - bright, 0.0)  # the next grey below the white: the threshold is half-way to it
    # (labels number the fills' pixels in raster order, as nonzero does)
    nearest = cv2.distanceTransformWithLabels((~fills).view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_5,
                                              labelType=cv2.DIST_LABEL_PIXEL)[1]
    t, g = np.r_[0.0, tint[fills]][nearest[rim]], grey[rim].astype(float)
    # where the next grey is no wall's, as light as the tint or nearly (a light-grey zone beside the shading), there
    # is no mix to undo: the tint's own greys are white
    mix = t - wall >= (bright - wall) / 4
    read = np.where(mix, wall + (g - wall) * (bright - wall) / np.maximum(t - wall, 1.0), np.where(g >= FILL_GREY, 255, g))
    out[rim] = np.clip(np.rint(read), 0, 255).astype(np.uint8)
    return out, threshold, bright


def fill_colours(bgr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which of the colours (..., 3) uint8 BGR are a room's fill, CIE L* >= ``FILL_LIGHTNESS`` and chroma >=
    ``FILL_CHROMA``, and their lightness (8 bit: L* x 255 / 100)."""
    lab = cv2.cvtColor(np.ascontiguousarray(bgr).reshape(-1, 1, 3), cv2.COLOR_BGR2Lab).reshape(bgr.shape)
    a, b = (lab[..., k].astype(np.int16) - 128 for k in (1, 2))  # a*, b* (8 bit: + 128)
    L = lab[..., 0]
    return (L >= FILL_LIGHTNESS * 255 / 100) & (a * a + b * b >= FILL_CHROMA ** 2), L


def free_threshold(hist: np.ndarray) -> tuple[float, int]:
    """The grey at and above which a drawing is free, from its 256-bin histogram.

    The bright mode is the brightest mode holding at least ``MODE_MASS`` of the pixels;
    the threshold lies half-way between it and the next darker mode beyond its own spread
    (``MODE_WIDTHS`` half-widths at half maximum), or half-way to black when there is none.

    Returns
    -------
    threshold : float
    bright : int
        The bright mode's grey.
    """
    s = _smooth(hist)
    modes = np.flatnonzero((s >= np.r_[0.0, s[:-1]]) & (s >= np.r_[s[1:], 0.0]) & (s >= MODE_MASS * s.sum()))
    bright = int(modes[-1]) if len(modes) else int(np.argmax(s))
    below = np.flatnonzero(s[:bright + 1] < s[bright] / 2)
    half_width = bright - (int(below[-1]) if len(below) else 0)
    darker = modes[modes < bright - MODE_WIDTHS * half_width]
    return (bright + (int(darker[-1]) if len(darker) else 0)) / 2, bright


def surface_of(inside: np.ndarray, openings: np.ndarray | None = None, walls: np.ndarray | None = None) -> np.ndarray:
    """The wall surface of an inside: the pixels outside it 4-adjacent to it (what a sensor sees of a wall).

    ``openings`` (doors, windows, glass) are gaps, not walls, also where they close the building off from
    the page: a sensor sees through them or past them, so they and what lies beyond them are no surface.
    ``walls``, where a drawing draws them (SVG, DXF): only those are surface. A room drawn beyond its walls
    (a balcony, a terrace, an entrance's step: 10-25 % of CubiCasa apartments' surface) ends in the open,
    with nothing there to see; in a raster drawing whatever bounds the inside is its wall.
    """
    if openings is not None:
        inside = inside & ~openings
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    surface = cv2.dilate(inside.view(np.uint8), cross).view(bool) & ~inside
    if openings is not None:
        surface &= ~openings
    return surface if walls is None else surface & walls


def sheet_frame(free: np.ndarray, paper: np.ndarray, resolution: float) -> np.ndarray | None:
    """The frame a drawing sheet draws round its page, with what joins it (a title block's boxes); None if none.

    A piece of ink whose box spans ``FRAME`` of the image either way and draws each of its four sides as one
    line, unbroken and at most 1.5 ``THINNEST_WALL`` thick, with no other line along it within ``DOOR_WIDTH``
    inside (ink on half the side's length or more in a row), round other ink longer than ``FURNITURE`` (the
    building). A building's outer wall is thicker, or drawn as two lines, or broken by its doorways. Read as a
    wall, the frame closed the page off from the image border, and the page inside it was all inside.
    """
    line = max(3, int(round(1.5 * THINNEST_WALL / resolution)))  # a 1 mm pen at 1:100, anti-aliased; a facade is 0.2 m
    # (looked for where the page is white at the image border or two lines in, of which a frame covers one at most:
    # a 1585 px plan in 0.1 ms)
    if min(free.shape) <= 6 * line or max(_border(free).mean(), _border(free[2 * line:-2 * line, 2 * line:-2 * line]).mean()) \
            <= PAGE_BORDER:
        return None
    h, w = free.shape
    ink = ~free & paper
    n, comp, stats, _ = cv2.connectedComponentsWithStats(ink.view(np.uint8), connectivity=8)
    x, y, bw, bh = (stats[:, k] for k in range(4))
    inner = max(1, int(round(DOOR_WIDTH / resolution)))
    building = np.maximum(bw, bh) >= FURNITURE / resolution
    for i in np.flatnonzero((bw >= FRAME * w) & (bh >= FRAME * h)):
        if i == 0 or min(bw[i], bh[i]) <= 2 * (line + inner):  # (0: the free space)
            continue
        box = slice(y[i], y[i] + bh[i]), slice(x[i], x[i] + bw[i])
        piece, drawn = comp[box] == i, ink[box]
        for side, everything in ((piece, drawn), (piece[::-1], drawn[::-1]), (piece.T, drawn.T), (piece.T[::-1], drawn.T[::-1])):
            # rows from the side inwards: the frame's line, after at most 2 of its anti-aliased fringe (and of what
            # pokes out of the box's edge, a letter in the title block)
            full = np.r_[side[:line + 3].mean(1) >= 0.98, False]
            start = int(np.argmax(full))
            end = start + int(np.argmin(full[start:]))
            if not full.any() or start > 2 or end - start > line or everything[end:end + inner].mean(1).max() >= 0.5:
                break
        else:
            within = (x > x[i]) & (y > y[i]) & (x + bw < x[i] + bw[i]) & (y + bh < y[i] + bh[i]) & building
            if within.any():
                return comp == i
    return None


def page_drawings(free: np.ndarray, page: np.ndarray, grey: np.ndarray, resolution: float) -> np.ndarray | None:
    """What a sheet draws on its page round the building in hairlines (:func:`hairlines`), standing free: the
    pieces of ink touching the white page (``page``), at least ``HAIRLINE_SHARE`` hairline, enclosing no floor
    a ``CAVITY`` wide, with no solid core ``LETTER`` long (:func:`solid_cores` of ``grey``: a wall drawn thin has
    one along it), in plans drawn fine enough to tell a hairline from a wall (as :func:`without_drawings`):
    dimension chains, their extension lines stopping short of the facade as drafting standards draw them,
    boundary and fence lines; None if none.

    Read as walls, a dimension chain 1 m off a facade closed off the strip between them, narrower than the disk
    the page is rolled in with (``DOOR_WIDTH``), and the strip was inside: a flat dimensioned on all four sides
    read 40 % more floor. A building drawn in hairlines encloses its rooms; what stands in them does not touch
    the page.
    """
    if THINNEST_WALL / resolution < 4:
        return None
    thin, _ = hairlines(~free, resolution)
    comp, size, area = pieces_of(~free)
    marks = _touching(comp, len(size), page) & (np.bincount(comp[thin], minlength=len(size)) >= HAIRLINE_SHARE * area)
    if not marks.any():
        return None
    for i, box, floor, _ in _each_piece(comp, marks):
        marks[i] = not opening(floor & ~_reaches_border(floor), CAVITY / resolution).any() and \
            not _long_core(grey, comp, i, box, free, LETTER / resolution)
    return marks[comp] if marks.any() else None


def page_pockets(free: np.ndarray, page: np.ndarray, resolution: float) -> tuple[np.ndarray | None, int]:
    """The page closed off between a building's facade and hairlines drawn on the page touching it: the strips a
    dimension chain whose extension lines start at the facade (as many plans draw them, without the drafting gap
    :func:`page_drawings` reads) closes off, each with what is printed in it, and how many (None and 0 if none).

    A pocket is a piece of free space (its holes filled) at most ``POCKET`` wide, whose boundary is at least
    ``FACADE_SHARE`` wall (ink as wide as ``THINNEST_WALL``, :func:`hairlines`, in pieces longer than ``LETTER``:
    the facade) and more than ``POCKET_SHARE`` the other ink joined to the white ``page`` (the lines drawn on it).
    A strip against a straight facade is always more than half lines: its three other sides are the chain's. A
    room is bounded by walls; a room on the facade by walls and the facade, with its windows' hairlines; in a
    building drawn in hairlines alone, whose rooms are all hairline joined to the page, nothing is as wide as a
    wall and nothing is taken. Read as inside, a flat dimensioned on four sides held 40-60 % more floor, in
    rooms 1 m deep along its facades. Wider pieces stay: with no limit, a flat whose outer walls are drawn as thin
    as its chains lost all its floor.
    """
    if THINNEST_WALL / resolution < 4:
        return None, 0
    comp, size, _ = pieces_of(hairlines(~free, resolution)[1])
    walls = (size >= LETTER / resolution)[comp] & (comp > 0)  # (not the blobs where a chain's lines cross)
    comp, size, _ = pieces_of(~free & ~walls)
    drawn = _touching(comp, len(size), page)[comp]
    _, comp, stats, _ = cv2.connectedComponentsWithStats((free & ~page).view(np.uint8), connectivity=4)
    widest = POCKET / resolution
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    pockets, count = np.zeros_like(free), 0
    big = stats[:, 4] >= (CAVITY / resolution) ** 2  # (smaller is wall anyway: narrower than CAVITY)
    big[0] = False  # (the ink and the page)
    for i in np.flatnonzero(big):  # (an L round a corner, where two chains' lines meet, is as narrow as a strip)
        x, y, w, h = stats[i, :4]
        box = slice(max(y - 1, 0), y + h + 1), slice(max(x - 1, 0), x + w + 1)
        piece = comp[box] == i
        filled = ~_reaches_border(~piece)  # with what is printed in it (its holes)
        ring = cv2.dilate(filled.view(np.uint8), cross).view(bool) & ~filled
        if not ring.any() or 2 * _distance(filled).max() > widest:
            continue
        if (ring & drawn[box]).mean(where=ring) > POCKET_SHARE and (ring & walls[box]).mean(where=ring) >= FACADE_SHARE:
            pockets[box] |= filled
            count += 1
    return (pockets, count) if count else (None, 0)


def _touching(comp: np.ndarray, count: int, mask: np.ndarray) -> np.ndarray:
    """A bool per piece of ``comp`` (``count`` labels; 0 is none): whether it touches ``mask`` (8-adjacent)."""
    touching = np.zeros(count, bool)
    touching[comp[cv2.dilate(mask.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool) & (comp > 0)]] = True
    return touching


def blank_page(free: np.ndarray, door: float) -> np.ndarray:
    """The free space reaching the image border through gaps wider than ``door`` px: a disk of that
    diameter rolled in from beyond the border stays out of the doorways in the outer walls. (Beyond the border
    is page: a margin narrower than the disk, a plan cropped close, is covered from there; rolled from the
    image's own pixels, a 0.3-0.6 m margin was inside.)"""
    pad = int(np.ceil(door / 2)) + 1
    return rolled(np.pad(free, pad, constant_values=True), door, _reaches_border)[pad:-pad, pad:-pad]


def without_cavities(inside: np.ndarray, width: float, keep: np.ndarray | None = None):
    """``inside`` without its parts narrower than ``width`` px (outside ``keep``): the gap between a
    wall's two lines, strips between rooms drawn on a wall's two faces. Returns (inside, cavities).

    Computed in ``inside``'s box with a ring of background around it: every distance in the opening is to a
    cell in there, so the result is the whole image's, in a fraction of its distance transforms.
    """
    box = bounding_box(inside, margin=1)
    cavities = np.zeros_like(inside)
    cavities[box] = inside[box] & ~rolled(inside[box], width)
    if keep is not None:
        cavities &= ~keep
    return inside & ~cavities, cavities


def enclosed_voids(inside: np.ndarray, openings: np.ndarray, keep: np.ndarray,
                   labels: list[tuple[float, float]]) -> np.ndarray:
    """The pieces of ``inside`` that no room of the building reaches and nothing names: walled in by the
    building (within its largest piece's footprint, holes filled), no opening on their rim, no pixel of
    ``keep`` (the drawing's room polygons) and no label (``labels``: (x, y) px) in them. A courtyard, a light
    well or a shaft, drawn white and walled in as a vector plan draws them, is no room: nobody walks or scans
    it, and read as inside it was a room of its own (a five-fold floor's courtyard: 14 % more floor)."""
    from scipy import ndimage

    count, comp = cv2.connectedComponents(inside.view(np.uint8), connectivity=4)
    if count <= 2:
        return np.zeros_like(inside)
    area = np.bincount(comp.ravel(), minlength=count)
    main = int(np.argmax(area[1:])) + 1
    footprint = ndimage.binary_fill_holes(comp == main)
    reached = np.zeros(count, bool)  # pieces an opening touches, a room polygon covers or a label is in
    near = cv2.dilate(openings.view(np.uint8), np.ones((5, 5), np.uint8)).view(bool)
    reached[np.unique(comp[near | keep])] = True
    at = np.round(np.asarray(labels, float).reshape(-1, 2)).astype(int)
    at = at[(at[:, 0] >= 0) & (at[:, 0] < inside.shape[1]) & (at[:, 1] >= 0) & (at[:, 1] < inside.shape[0])]
    reached[comp[at[:, 1], at[:, 0]]] = True
    walled = np.bincount(comp[footprint].ravel(), minlength=count) == area  # every pixel within the footprint
    void = walled & ~reached
    void[[0, main]] = False
    return void[comp]


def voids_note(voids: np.ndarray, resolution: float) -> str:
    """What :func:`enclosed_voids` took out, said."""
    count = cv2.connectedComponents(voids.view(np.uint8), connectivity=4)[0] - 1
    return (f"{count} piece{'s' * (count != 1)} of floor walled in, reached by no door and named by nothing "
            f"(courtyards, light wells, shafts; {voids.sum() * resolution ** 2:.1f} m^2) taken as outside")


def rolled(mask: np.ndarray, width: float, centres=None) -> np.ndarray:
    """What a disk ``width`` px across covers rolling inside ``mask`` (a morphological opening), with the
    corners it cannot reach: pieces of ``mask`` beside what it covers, smaller than ``width``^2."""
    covered = opening(mask, width, centres)
    count, comp, stats, _ = cv2.connectedComponentsWithStats((mask & ~covered).view(np.uint8), connectivity=4)
    corner = np.zeros(count, bool)
    corner[comp[cv2.dilate(covered.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)]] = True
    corner &= stats[:, cv2.CC_STAT_AREA] < width * width
    corner[0] = False
    return covered | corner[comp]


def opening(mask: np.ndarray, width: float, keep=None) -> np.ndarray:
    """The morphological opening of ``mask`` by a disk ``width`` px across (two distance transforms):
    what the disk covers rolling inside it; ``keep`` (a function of the centres' mask) selects centres."""
    centres = _distance(mask) > width / 2
    if keep is not None:
        centres = keep(centres)
    return (_distance(~centres) <= width / 2) & mask


def _distance(mask: np.ndarray) -> np.ndarray:
    """Distance (px) of every pixel of ``mask`` to the nearest pixel outside it; the image's edge is no obstacle."""
    return cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def _smooth(hist: np.ndarray) -> np.ndarray:
    return smooth_1d(hist, HISTOGRAM_SIGMA, mode="nearest")


def _basin(s: np.ndarray, level: int) -> tuple[int, int]:
    """The grey range around ``level`` over which the smoothed histogram falls away from it."""
    lo = hi = level
    while lo > 0 and s[lo - 1] <= s[lo]:
        lo -= 1
    while hi < 255 and s[hi + 1] <= s[hi]:
        hi += 1
    return lo, hi


def layout_from_map(m: OccupancyMap, fmt: str, page_is_outside: bool = False, **fields) -> Layout:
    """A layout whose walls are the map's occupied cells and inside its free cells.

    ``page_is_outside``: free space reaching the image border is a drawing's blank page,
    not a room, and becomes outside (unknown in ``map``).
    """
    if page_is_outside:
        m.grid = _border_free_unknown(m.grid)
    outside = _reaches_border(~m.free & ~m.occupied)
    return Layout(m, m.occupied, m.free, outside, np.zeros(m.shape, bool), format=fmt, **fields)


def _border_free_unknown(grid: np.ndarray) -> np.ndarray:
    free = (grid == FREE).astype(np.uint8)
    out = grid.copy()
    out[_reaches_border(free.astype(bool))] = UNKNOWN
    return out


def _border(image: np.ndarray) -> np.ndarray:
    """The image's border pixels, one after another."""
    return np.concatenate([image[0], image[-1], image[1:-1, 0], image[1:-1, -1]])


def _reaches_border(mask: np.ndarray) -> np.ndarray:
    """The 4-connected components of ``mask`` that touch the image border."""
    count, comp = cv2.connectedComponents(mask.astype(np.uint8), connectivity=4)
    edge = np.zeros(count, bool)
    edge[_border(comp)] = True
    edge[0] = False
    return edge[comp]
