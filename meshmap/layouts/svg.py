"""SVG floor plans: read with svgelements, rasterised into a layout.

Geometry comes from svgelements (the whole path grammar, elliptical arcs included, every
transform, ``<use>``, CSS styles; nothing ``display: none`` or ``visibility: hidden``, as a viewer
shows it), sampled into rings in the drawing's user units. What each shape is comes from the
drawing itself: the ``class`` tokens, ``id`` and Inkscape layer label (``inkscape:label``) of the
shape or its nearest tagged ancestor:

* walls: ``Wall``, ``Walls``, ``Mur``, ``Wand``, ``A-WALL...`` (or ``walls``, a regular expression
  the tags must match whole, case-insensitive: ``--svg-walls``);
* openings: ``Door``, ``Window``, ``Opening`` (and their French and German names): gaps in the
  walls, not walls; a door leaf and its swing arc are never wall;
* rooms: ``Space`` or ``Room`` groups (CubiCasa5K's ``class="Space Kitchen"``): their own closed
  shape (not one in a classed sub-group: labels, dimension marks) is the room's polygon, the class
  after ``Space`` its default name, the ``<text>`` inside the group its printed name and number
  (:mod:`meshmap.layouts.texts`);
* never walls: furniture, fixtures, dimensions, annotations, labels (``NOT_WALLS``).

When some shapes are walls, only those are painted as walls (solid, whatever their colour);
furniture, dimensions and labels are not. When nothing says what a wall is, every shape but
openings is painted as a viewer would (white page, fill and stroke composited with their
colour and opacity, even-odd fills) and the grey picture is classified with the ROS trinary
rule: dark strokes and fills are walls, white is free, translucent grey (a building's outside,
as in the Halmstad layouts) unknown; what plans draw in thin strokes besides walls is floor, as a
raster plan's reader takes it (:func:`meshmap.layouts.raster.without_drawings`: door swings,
furniture, text, hatches). Either way free space that reaches the page border, with
the openings closed (nothing tagged: through no gap up to a door's width, as a raster plan's),
is outside. ``Layout.walls`` keeps the walls whole; the map alignment fits
(``Layout.map.occupied``) has only their surface, the pixels next to the inside (a sensor sees no
more of a wall), as every reader gives it; openings are free there, gaps.

Painting: at twice the resolution, averaged down, so thin strokes are covered as an
anti-aliasing viewer covers them; fills take the fine pixels whose centres are inside,
strokes are cv2 polylines; the page's user corner (viewBox x, y) is the top-left corner of the
top-left pixel, and the fine page may have at most ``MAX_SIDE`` px per side.

Units (metres per user unit), first that applies: ``unit`` given (``--svg-unit``); the CubiCasa5K
structure (``Floorplan`` with ``Space``/``Wall`` classes: centimetres); a physical width/height
(mm, cm, m, in, pt, pc; a ``px`` page only with a printed scale) over the viewBox, times N when
the drawing prints a scale ``1:N`` (a page under 2 m without one is taken as 1:100); otherwise
``DEFAULT_UNIT``. Rooms that print their dimensions (``13'9" x 10'1"``, ``4.19 m x 3.06 m``) check
the choice: they overrule it when they disagree by more than 10 % (or when nothing else gives a
unit). The choice is said in ``Layout.notes``.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from shapely import Polygon

from meshmap.errors import MeshmapError
from meshmap.layouts import Layout, LayoutOptions, Room, drawing_resolution, rooms_mask
from meshmap.layouts.raster import (CAVITY, DOOR_WIDTH, _reaches_border,  # the one flood from the image border
                                    blank_page, enclosed_voids, fill_colours, surface_of, voids_note,
                                    without_cavities, without_drawings)
from meshmap.layouts.texts import room_dimensions, room_label, scale_of
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap, classify

__all__ = ["read_svg", "rasterise_svg", "parse_svg", "one_storey", "parse_transform", "svg_unit", "MAX_SIDE",
           "DEFAULT_UNIT"]

DEFAULT_UNIT = 0.02  # m per user unit when the drawing says nothing (the Halmstad layouts)
CUBICASA_UNIT = 0.01  # m per user unit: CubiCasa5K SVGs are in centimetres
WALLS = r"walls?|murs?|w(?:a|ä)nde?|a-wall.*"
OPENINGS = r"doors?|windows?|openings?|portes?|fen(?:e|ê)tres?|t(?:u|ü)ren?|fenster"
ROOMS = r"space|room"  # class tokens only: an id "room1" on a path is not a room
# never walls, even in a drawing that tags none: furniture, fixtures, dimensions, annotations
NOT_WALLS = (r"(?:fixed)?furniture.*|furnishings?|fixtures?|appliances?|dimensions?|dimension.+|annotations?|"
             r"texts?|labels?|text-?label.*|name-?label|grid|hatch(?:ing)?|mobilier|m(?:ö|oe)bel|einrichtung")
NO_NAME = {"undefined", "userdefined"}  # CubiCasa classes that name nothing
MAX_OPENING = 2.0  # m, widest door or window gap the walls are closed over
PHYSICAL = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254, "pt": 0.0254 / 72, "pc": 0.0254 / 6, "q": 2.5e-4,
            "px": 0.0254 / 96}
_CURVE_SAMPLES = 24
_SUPERSAMPLE = 2
MAX_SIDE = 16000  # px per side of the supersampled page (a float32 page of 1 GB)
_LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"


@dataclass
class Shape:
    """One drawn shape in user units, with what the drawing says it is."""

    rings: list[tuple[np.ndarray, bool]]  # (N, 2) user units, closed?
    role: str  # "wall", "opening", "room" (the room's own outline), "other" (never a wall) or "" (anything else)
    fill: tuple[float, float] | None  # (grey in [0, 1], alpha) or None
    stroke: tuple[float, float, float] | None  # (grey, alpha, width in user units) or None
    group: int = -1  # index of the room group it belongs to, -1 for none


@dataclass
class Drawing:
    """An SVG document as meshmap reads it: shapes, texts and room groups in user units."""

    viewbox: tuple[float, float, float, float]  # x0, y0, width, height, user units
    width: str  # the root's width attribute as written ("210mm", "946.84", "")
    shapes: list[Shape] = field(default_factory=list)
    texts: list[tuple[str, np.ndarray, int]] = field(default_factory=list)  # text, (x, y) user, room group
    groups: list[str] = field(default_factory=list)  # room groups' classes ("Space Kitchen")
    cubicasa: bool = False
    notes: list[str] = field(default_factory=list)  # what was read of it (which storey)


def read_svg(path: Path, options: LayoutOptions) -> Layout:
    """An SVG floor plan as a layout: walls, openings, inside, room polygons and texts."""
    drawing = parse_svg(path, options.svg_walls, floor=options.svg_floor)
    unit, notes, known = svg_unit(drawing, options.svg_unit)
    notes += drawing.notes
    res, chosen = drawing_resolution(drawing.viewbox[2] * unit, drawing.viewbox[3] * unit, options.resolution)
    notes += chosen
    to_px, shape = _page(drawing.viewbox, unit / res, options.svg_flip_y, path)
    walls_tagged = any(s.role == "wall" for s in drawing.shapes)
    if options.svg_walls and not walls_tagged:
        raise MeshmapError(path, f"no shape's class, id or layer label matches --svg-walls {options.svg_walls!r}")
    if walls_tagged:
        walls = _coverage([s for s in drawing.shapes if s.role == "wall"], to_px, shape) >= 0.5  # hairlines too
        grey_unknown, doors = np.zeros(shape, bool), np.zeros(shape, bool)
        notes.append(f"walls: {sum(s.role == 'wall' for s in drawing.shapes)} shapes tagged as walls")
    else:
        painted = [s for s in drawing.shapes if s.role not in ("opening", "other")]
        grey = _paint(painted, to_px, shape)
        grid = classify(grey, path=path)
        # what plans draw in thin strokes besides walls, as a raster plan's reader takes it: door swings,
        # furniture, text and hatches are floor (a sensor sees through a doorway and over a bed)
        free, drawn, _, doors = without_drawings(grey, grid == FREE, res)
        walls, grey_unknown = (grid == OCCUPIED) & ~free, (grid == UNKNOWN) & ~free
        notes.append("walls: nothing tagged as wall, every dark shape taken (--svg-walls to choose)")
        notes += drawn
    if not walls.any():
        raise MeshmapError(path, "nothing in the drawing is a wall (no dark shape; --svg-walls to say which are)")
    drawn = [s for s in drawing.shapes if s.role == "opening"]
    openings = _openings(walls, _coverage(drawn, to_px, shape) >= 0.5, MAX_OPENING / res)  # the gap, not the swing
    swing = _coverage(drawn, to_px, shape, filled=True) > 0  # a door's leaf and arc, however thin, close its doorway
    walls &= ~openings
    rooms = _rooms(drawing, to_px)
    room_mask = rooms_mask(rooms, shape)
    closed = walls | openings
    free = ~closed & ~grey_unknown
    # the page, not reaching in through the doorways: the swings tagged close theirs, and where they are floor
    # (untagged, read as a raster plan's) a front door is closed as a raster plan's is, up to a door's width
    page = _reaches_border(free & ~swing) if walls_tagged else blank_page(free & ~swing, DOOR_WIDTH / res)
    # free slivers outside the rooms (a window's or a leaf's stroke beyond the wall, which keeps the page out) are
    # no room, as in the other readers
    inside, cavities = without_cavities((free & ~page) | (room_mask & ~closed), CAVITY / res, room_mask)
    anchors = [(text, tuple(float(v) for v in to_px[:2, :2] @ xy + to_px[:2, 2])) for text, xy, _ in drawing.texts]
    voids = enclosed_voids(inside, openings | doors, room_mask, [xy for _, xy in anchors])
    if voids.any():
        inside = inside & ~voids
        notes.append(voids_note(voids, res))
    grid = np.full(shape, UNKNOWN, np.uint8)
    grid[inside | openings] = FREE
    # the walls' surface facing the inside, as every reader gives it: of the walls tagged, where they are (a
    # balcony's open side is none), else of whatever bounds the inside, as in a raster drawing
    grid[surface_of(inside, openings, walls | cavities if walls_tagged else None)] = OCCUPIED
    m = OccupancyMap(grid, float(res), path=path)
    texts: dict[str, tuple[float, float]] = {}
    for text, xy in anchors:
        texts.setdefault(text, xy)
    outside = _reaches_border(~m.free & ~walls) | voids
    return Layout(m, walls, inside, outside, openings | doors & inside, rooms=rooms, texts=texts,
                  text_anchors=anchors, drawing_to_pixel=to_px, metres_per_unit=unit, format="svg", notes=notes,
                  scale_known=known)


def rasterise_svg(path: str | Path, resolution: float, unit: float = DEFAULT_UNIT,
                  flip_y: bool = False) -> OccupancyMap:
    """The drawing as a viewer paints it, classified with the ROS rule, at ``resolution`` m/px (``unit``: metres
    per user unit): every shape, whatever it is, and the page as drawn (:func:`read_svg` makes a layout of it)."""
    path = Path(path)
    drawing = parse_svg(path)
    to_px, shape = _page(drawing.viewbox, unit / resolution, flip_y, path)
    return OccupancyMap(classify(_paint(drawing.shapes, to_px, shape), path=path), float(resolution), path=path)


def parse_svg(source: str | Path | io.StringIO, walls: str | None = None, name: str | Path | None = None,
              floor: int | None = None) -> Drawing:
    """Read an SVG (a path, or a file object with the document) into a :class:`Drawing`.

    ``walls``: regular expression the class tokens, id or layer label of wall shapes (or their
    groups) match whole, case-insensitive; default ``WALLS``. ``name``: the file errors name.
    ``floor``: the storey of a drawing of several to read (:func:`one_storey`; default as shown).
    """
    import svgelements as se

    if isinstance(source, (str, Path)):
        name = source
    if isinstance(source, (str, Path)) and not Path(source).is_file():
        raise MeshmapError(name, "no such file")
    text = Path(source).read_text(encoding="utf-8", errors="replace") if isinstance(source, (str, Path)) else source.read()
    text, floor_notes = one_storey(text, floor, name)
    try:
        doc = se.SVG.parse(io.StringIO(text), reify=True)
    except Exception as exc:  # svgelements raises what its XML parser raises
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise MeshmapError(name, f"not a readable SVG ({why})") from None
    if not isinstance(doc, se.SVG):
        raise MeshmapError(name, "not an SVG document")
    try:
        pattern = re.compile(rf"(?:{walls or WALLS})", re.IGNORECASE)
    except re.error as exc:
        raise MeshmapError(name, f"--svg-walls {walls!r} is not a regular expression ({exc})") from None
    root = np.array(_matrix(se.Matrix(doc.viewbox_transform or "")))  # user units -> svgelements' px
    to_user = np.linalg.inv(root)
    drawing = Drawing(_viewbox(doc, root, name), str(doc.values.get("attributes", {}).get("width", "")),
                      notes=floor_notes)
    classes: set[str] = set()

    def walk(node, role: str, group: int) -> None:
        own = node.values.get("attributes", {})
        cls = str(own.get("class", "")).split()
        tokens = [*cls, *(str(own[k]) for k in ("id", _LABEL) if own.get(k))]
        classes.update(cls)
        if any(pattern.fullmatch(t) for t in tokens):
            role = "wall"
        elif any(re.fullmatch(OPENINGS, t, re.IGNORECASE) for t in tokens):
            role = "opening"
        elif any(re.fullmatch(ROOMS, t, re.IGNORECASE) for t in cls):
            role, group = "room", len(drawing.groups)
            drawing.groups.append(" ".join(cls))
        elif any(re.fullmatch(NOT_WALLS, t, re.IGNORECASE) for t in tokens):
            role = "other"
        elif role == "room" and cls:
            role = ""  # a room's label, dimension marks: not its outline
        shown = str(node.values.get("visibility", "visible")).strip() not in ("hidden", "collapse")  # (inherited)
        if isinstance(node, se.Shape) and shown:
            rings = [(pts @ to_user[:2, :2].T + to_user[:2, 2], closed) for pts, closed in _rings(node)]
            if rings:
                drawing.shapes.append(Shape(rings, role, *_style(node, to_user), group))
        elif isinstance(node, se.Text) and shown and node.text and node.text.strip():
            xy = np.array(_matrix(node.transform)) @ [_length(node.x, node), _length(node.y, node), 1.0]
            drawing.texts.append((" ".join(node.text.split()), (to_user @ xy)[:2], group))
        if isinstance(node, (se.Group, se.Use, se.SVG)):
            for child in node:
                walk(child, role, group)

    walk(doc, "", -1)
    drawing.cubicasa = "Floorplan" in classes and bool({"Space", "Wall"} & classes)
    return drawing


def one_storey(text: str, floor: int | None = None, name: str | Path | None = None) -> tuple[str, list[str]]:
    """The SVG document showing one storey of several, and a note saying which.

    A CubiCasa5K drawing of a house has a ``Floorplan`` group per storey, each at the same place
    on the page and all but one hidden (``display: none``), as its editor shows them. ``floor``
    (1 = the first in the document) is shown and the others hidden; by default the drawing is
    read as shown. A drawing of one storey (or none tagged) comes back as it is.
    """
    import xml.etree.ElementTree as ET

    root = None
    if "Floorplan" in text:
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:  # svgelements' parser, more lenient, says whether it is readable at all
            if floor is not None:
                raise MeshmapError(name, f"not a readable SVG ({exc})") from None
    floors = [] if root is None else [g for g in root.iter() if "Floorplan" in (g.get("class") or "").split()]
    if floor is not None and not 1 <= floor <= max(len(floors), 1):  # untagged: one storey
        raise MeshmapError(name, f"--svg-floor {floor}: the drawing has {max(len(floors), 1)} storey"
                                 f"{'s' * (len(floors) > 1)} (CubiCasa5K Floorplan groups)")
    if len(floors) < 2:
        return text, []
    parent = {child: node for node in root.iter() for child in node}

    def hidden(node) -> bool:
        return node.get("display") == "none" or bool(re.search(r"display\s*:\s*none", node.get("style") or ""))

    def chain(node):  # the node and its ancestors
        while node is not None:
            yield node
            node = parent.get(node)

    shown = [k for k, g in enumerate(floors) if not any(hidden(n) for n in chain(g))]
    if floor is None:
        which = ", ".join(str(k + 1) for k in shown) or "none"
        return text, [f"storeys: {len(floors)} in the drawing, read as shown: {which} (--svg-floor N for another)"]
    for k, g in enumerate(floors):
        if k == floor - 1:
            for node in chain(g):
                node.attrib.pop("display", None)
                node.set("style", re.sub(r"display\s*:\s*none\s*;?", "", node.get("style") or ""))
        else:
            g.set("style", f"{g.get('style') or ''};display: none")
    for prefix, uri in re.findall(r'xmlns:?([\w-]*)="([^"]+)"', text[:4000]):
        ET.register_namespace(prefix, uri)  # written back with the document's own prefixes
    return ET.tostring(root, encoding="unicode"), [f"storeys: {len(floors)} in the drawing, {floor} read (--svg-floor)"]


def parse_transform(text: str) -> np.ndarray:
    """An SVG ``transform`` attribute as a 3x3 matrix (user -> parent units), parsed by svgelements."""
    import svgelements as se

    return np.array(_matrix(se.Matrix(text or "")))


# --------------------------------------------------------------------------- internals
def _matrix(m) -> list[list[float]]:
    return [[m.a, m.c, m.e], [m.b, m.d, m.f], [0.0, 0.0, 1.0]]


def _viewbox(doc, root: np.ndarray, name) -> tuple[float, float, float, float]:
    vb = doc.viewbox
    if vb is not None and vb.width and vb.height:
        return float(vb.x), float(vb.y), float(vb.width), float(vb.height)
    if doc.width and doc.height and doc.values.get("attributes", {}).get("width"):
        return 0.0, 0.0, float(doc.width) / root[0, 0], float(doc.height) / root[1, 1]
    raise MeshmapError(name, "the SVG has neither a viewBox nor a width and height")


def _rings(shape) -> list[tuple[np.ndarray, bool]]:
    """A shape's subpaths as polylines in svgelements' px: curves and arcs sampled, closed or open."""
    import svgelements as se

    path = abs(se.Path(shape))
    out = []
    for sub in path.as_subpaths():
        pts, closed = [], False
        for seg in sub:
            if isinstance(seg, se.Move):
                pts.append((seg.end.x, seg.end.y))
            elif isinstance(seg, se.Close):
                closed = True
            elif isinstance(seg, se.Line):
                pts.append((seg.end.x, seg.end.y))
            elif seg.end is not None:
                pts.extend(np.asarray(seg.npoint(np.linspace(0, 1, _CURVE_SAMPLES + 1)[1:])).tolist())
        if len(pts) >= 2:
            out.append((np.asarray(pts, float), closed))
    return out


def _style(shape, to_user: np.ndarray) -> tuple[tuple[float, float] | None, tuple[float, float, float] | None]:
    opacity = float(shape.values.get("opacity", 1.0) or 1.0)
    fill = shape.fill if shape.fill is not None and shape.fill.value is not None else None
    stroke = shape.stroke if shape.stroke is not None and shape.stroke.value is not None else None
    scale = np.sqrt(abs(np.linalg.det(to_user[:2, :2])))  # svgelements' px -> user units
    return ((_grey(fill), fill.opacity * opacity) if fill is not None else None,
            (_grey(stroke), stroke.opacity * opacity, float(shape.stroke_width or 1.0) * scale)
            if stroke is not None else None)


def _grey(colour) -> float:
    """Luma of an svgelements colour in [0, 1]; white for a room's fill colour (``raster.fill_colours``: a light
    colour, as a plan paints its rooms; a mid blue's luma is a grey the ROS rule reads as unknown)."""
    if fill_colours(np.array([[colour.blue, colour.green, colour.red]], np.uint8))[0][0]:
        return 1.0
    return (0.299 * colour.red + 0.587 * colour.green + 0.114 * colour.blue) / 255.0


def _length(value, node) -> float:
    """A text coordinate: a number, or a length in em of the text's font size."""
    if isinstance(value, (int, float)):
        return float(value)
    m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(em)?\s*", str(value))
    if not m:
        return 0.0
    return float(m.group(1)) * (float(getattr(node, "font_size", 16.0) or 16.0) if m.group(2) else 1.0)


def svg_unit(drawing: Drawing, unit: float | None) -> tuple[float, list[str], bool]:
    """Metres per user unit, what was assumed, in the order of the module docstring, and whether the drawing's
    size follows from it (a unit given, CubiCasa5K's centimetres, a physical page at its printed or a 1:1
    scale, the rooms' printed dimensions), not from a guess (a page's 1:100, ``DEFAULT_UNIT``); the rooms'
    printed dimensions (``13'9" x 10'1"`` in a room group) check the choice and overrule one they contradict."""
    if unit is not None:
        if not unit > 0:
            raise MeshmapError(None, f"--svg-unit must be a positive number of metres per unit, got {unit}")
        return unit, [f"{unit:g} m per SVG unit (given)"], True
    chosen, notes, known = _unit_from_structure(drawing)
    printed = _printed_unit(drawing)
    if printed is None:
        return (DEFAULT_UNIT if chosen is None else chosen), notes, known
    per_unit, rooms = printed
    if chosen is not None and abs(per_unit / chosen - 1) <= 0.1:
        return chosen, [*notes, f"the printed dimensions of {rooms} rooms agree to "
                                f"{abs(per_unit / chosen - 1) * 100:.1f} %"], True
    return per_unit, [f"{per_unit:.4g} m per unit from the printed dimensions of {rooms} rooms"
                      + (f" (not {chosen:g}: {'; '.join(notes)})" if chosen is not None else "")], True


def _unit_from_structure(drawing: Drawing) -> tuple[float | None, list[str], bool]:
    """Metres per user unit from the drawing's structure or page size (None with the default's note), and
    whether it is the drawing's own (not a scale assumed)."""
    if drawing.cubicasa:
        return CUBICASA_UNIT, ["CubiCasa5K structure: 1 unit = 1 cm assumed (--svg-unit to override)"], True
    m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*", drawing.width)
    scale = next((s for s in (scale_of(t) for t, _, _ in drawing.texts) if s), None)
    if m and m.group(2).lower() in PHYSICAL and (m.group(2).lower() != "px" or scale):
        page = float(m.group(1)) * PHYSICAL[m.group(2).lower()]  # the page's width in metres as printed
        per_unit = page / drawing.viewbox[2]
        side = max(drawing.viewbox[2:]) * per_unit
        if scale:
            return per_unit * scale, [f"page {drawing.width} wide at the printed scale 1:{scale:g}: "
                                      f"{per_unit * scale:g} m per unit"], True
        if side >= 2.0:
            return per_unit, [f"page {drawing.width} wide at 1:1: {per_unit:g} m per unit"], True
        return per_unit * 100, [f"page {drawing.width} wide and no printed scale: 1:100 assumed, "
                                f"{per_unit * 100:g} m per unit (--svg-unit to override)"], False
    return None, [f"no physical size: {DEFAULT_UNIT:g} m per unit assumed (--svg-unit to override)"], False


def _printed_unit(drawing: Drawing) -> tuple[float, int] | None:
    """Metres per user unit the rooms' printed dimensions give (median over the rooms' sides, each room's outline
    measured by its smallest enclosing rectangle) and the number of rooms, when at least two agree to 10 %."""
    ratios = []
    for g in range(len(drawing.groups)):
        printed = next((d for d in (room_dimensions(t) for t, _, group in drawing.texts if group == g) if d), None)
        rings = [p for s in drawing.shapes if s.group == g and s.role == "room" for p, _ in s.rings if len(p) > 2]
        if printed is None or not rings:
            continue
        box = np.asarray(Polygon(max(rings, key=lambda p: Polygon(p).area)).minimum_rotated_rectangle.exterior.coords)
        sides = np.sort(np.hypot(*np.diff(box[:3], axis=0).T))
        if sides[0] > 0:
            ratios.append(np.sort(printed) / sides)
    if len(ratios) < 2:
        return None
    ratios = np.concatenate(ratios)
    per_unit = float(np.median(ratios))
    agree = np.abs(ratios / per_unit - 1) <= 0.1
    return (per_unit, int(agree.sum() // 2)) if agree.mean() >= 0.5 else None


def _page(viewbox: tuple[float, float, float, float], k: float, flip_y: bool,
          path) -> tuple[np.ndarray, tuple[int, int]]:
    """User units -> layout px (pixel centres at integers; viewBox corner = the top-left pixel's corner), the size."""
    x0, y0, w, h = viewbox
    shape = (int(np.ceil(h * k)), int(np.ceil(w * k)))
    if min(shape) < 1 or max(shape) * _SUPERSAMPLE > MAX_SIDE:
        raise MeshmapError(path, f"rasterising {w:g} x {h:g} units at {k:g} px per unit gives {shape[1]}x{shape[0]} "
                                 f"px, painted at {_SUPERSAMPLE}x: needs 1 to {MAX_SIDE // _SUPERSAMPLE} px per side "
                                 f"(choose another resolution or --svg-unit)")
    m = np.array([[k, 0, -x0 * k - 0.5], [0, k, -y0 * k - 0.5], [0, 0, 1.0]])
    if flip_y:  # the raster's rows upside down
        m = np.array([[1, 0, 0], [0, -1, shape[0] - 1], [0, 0, 1.0]]) @ m
    return m, shape


def _fine(to_px: np.ndarray) -> np.ndarray:
    """Layout px -> the supersampled page's px (same corner, ``_SUPERSAMPLE`` times finer)."""
    s = _SUPERSAMPLE
    return np.array([[s, 0, (s - 1) / 2], [0, s, (s - 1) / 2], [0, 0, 1.0]]) @ to_px


def _paint(shapes: list[Shape], to_px: np.ndarray, shape: tuple[int, int], solid: bool = False,
           filled: bool = False) -> np.ndarray:
    """The shapes painted on a white page, as uint8 grey at the layout's size; ``solid``: all black, opaque
    (``filled``: every shape's inside too, a door's swing arc as its sector)."""
    fine = _fine(to_px)
    page = np.ones((shape[0] * _SUPERSAMPLE, shape[1] * _SUPERSAMPLE), np.float32)
    scale = np.sqrt(abs(np.linalg.det(fine[:2, :2])))
    for s in shapes:
        fill, stroke = s.fill, s.stroke
        if solid:
            fill = (0.0, 1.0) if fill is not None or stroke is None or filled else None
            stroke = (0.0, 1.0, stroke[2]) if stroke is not None else None
        _draw([(p @ fine[:2, :2].T + fine[:2, 2], c) for p, c in s.rings], fill, stroke, scale, page)
    page = cv2.resize(page, (shape[1], shape[0]), interpolation=cv2.INTER_AREA)
    return np.clip(page * 255.0 + 0.5, 0, 255).astype(np.uint8)


def _coverage(shapes: list[Shape], to_px: np.ndarray, shape: tuple[int, int], filled: bool = False) -> np.ndarray:
    """Share of each layout pixel the shapes cover, painted solid (fill and stroke; ``filled``: see ``_paint``)."""
    return 1.0 - _paint(shapes, to_px, shape, solid=True, filled=filled) / 255.0


def _draw(px: list[tuple[np.ndarray, bool]], fill, stroke, scale: float, page: np.ndarray) -> None:
    """Paint one shape: its fill (even-odd, pixels whose centres are inside), then its stroke; both drawn in
    the shape's bounding box only."""
    if fill is not None and any(len(p) > 2 for p, _ in px):  # a line has no inside
        box = _box(np.vstack([p for p, _ in px]), 0.0, page.shape)
        if box is not None:
            (r0, r1), (c0, c1) = box
            _composite(page[r0:r1, c0:c1], _fill(px, (r0, c0), (r1 - r0, c1 - c0)), *fill)
    if stroke is not None:
        width = max(1, int(round(stroke[2] * scale)))
        box = _box(np.vstack([p for p, _ in px]), width / 2 + 2, page.shape)
        if box is not None:
            (r0, r1), (c0, c1) = box
            mask = np.zeros((r1 - r0, c1 - c0), np.uint8)
            for p, closed in px:
                cv2.polylines(mask, [np.round((p - (c0, r0)) * 16).astype(np.int32)], closed, 1, width, cv2.LINE_8,
                              shift=4)
            _composite(page[r0:r1, c0:c1], mask, stroke[0], stroke[1])


def _box(pts: np.ndarray, margin: float, shape: tuple[int, int]) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """((row0, row1), (col0, col1)) of the pixels within ``margin`` of the points' bounds, on the page; None if off it."""
    lo = np.floor(pts.min(0) - margin).astype(int)
    hi = np.ceil(pts.max(0) + margin).astype(int) + 1
    c0, r0 = np.maximum(lo, 0)
    c1, r1 = np.minimum(hi, (shape[1], shape[0]))
    return None if r0 >= r1 or c0 >= c1 else ((int(r0), int(r1)), (int(c0), int(c1)))


def _fill(rings: list[tuple[np.ndarray, bool]], origin: tuple[int, int], shape: tuple[int, int]) -> np.ndarray:
    """Even-odd fill of the rings (each closed implicitly) in a (rows, cols) box whose top-left pixel is page
    pixel ``origin`` = (row, col): a pixel is in when its centre is (scanlines through pixel centres; cv2.fillPoly
    also takes every pixel the outline touches, half a pixel more on every side)."""
    h, w = shape
    starts = [p - (origin[1], origin[0]) for p, _ in rings]
    a = np.vstack(starts)
    b = np.vstack([np.roll(p, -1, axis=0) for p in starts])
    first = np.ceil(np.minimum(a[:, 1], b[:, 1])).astype(int)  # rows y with ymin <= y < ymax cross the edge
    last = np.ceil(np.maximum(a[:, 1], b[:, 1])).astype(int)
    first, last = np.clip(first, 0, h), np.clip(last, 0, h)
    n = last - first
    keep = n > 0
    a, b, first, n = a[keep], b[keep], first[keep], n[keep]
    edge = np.repeat(np.arange(len(n)), n)
    row = first[edge] + np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    t = (row - a[edge, 1]) / (b[edge, 1] - a[edge, 1])
    x = a[edge, 0] + t * (b[edge, 0] - a[edge, 0])
    col = np.clip(np.ceil(x), 0, w).astype(int)  # the crossing counts for pixel centres at or right of it
    crossings = np.zeros((h, w + 1), np.uint8)
    np.add.at(crossings, (row, col), 1)
    return (np.cumsum(crossings[:, :w], axis=1, dtype=np.uint8) & 1).astype(bool)  # parity survives the wrap


def _composite(page: np.ndarray, mask: np.ndarray, grey: float, alpha: float) -> None:
    """Composite ``grey`` at ``alpha`` where ``mask`` is set, in place (``page`` may be a view)."""
    np.copyto(page, page * np.float32(1.0 - alpha) + np.float32(grey * alpha), where=mask > 0)


def _openings(walls: np.ndarray, drawn: np.ndarray, length: float) -> np.ndarray:
    """Where the openings' drawings cut the walls: on wall pixels, or in the gap between two wall ends at most
    ``length`` px apart (a closing by a line across the gap, along or across the axes or diagonally). A door's
    leaf and swing arc in the room stay floor."""
    n, comp, stats, _ = cv2.connectedComponentsWithStats(drawn.astype(np.uint8), connectivity=8)
    out = drawn & walls
    size = int(np.ceil(length)) | 1
    c = size // 2
    lines = [np.eye(size, dtype=np.uint8), np.eye(size, dtype=np.uint8)[::-1].copy(),
             np.zeros((1, size), np.uint8) + 1, np.zeros((size, 1), np.uint8) + 1]
    for i in range(1, n):
        x, y, w, h = stats[i, :4]
        r0, r1 = max(y - c, 0), min(y + h + c, walls.shape[0])
        c0, c1 = max(x - c, 0), min(x + w + c, walls.shape[1])
        sub = walls[r0:r1, c0:c1].astype(np.uint8)
        closed = np.any([cv2.morphologyEx(sub, cv2.MORPH_CLOSE, k, borderType=cv2.BORDER_CONSTANT, borderValue=0)
                         for k in lines], axis=0)
        out[r0:r1, c0:c1] |= closed & (comp[r0:r1, c0:c1] == i)
    return out


def _rooms(drawing: Drawing, to_px: np.ndarray) -> list[Room]:
    """The room groups' outlines in layout px, named by their texts, else by their class."""
    rooms = []
    for g, kind in enumerate(drawing.groups):
        rings = [p for s in drawing.shapes if s.group == g and s.role == "room" for p, c in s.rings if len(p) > 2]
        if not rings:
            continue
        px = [p @ to_px[:2, :2].T + to_px[:2, 2] for p in rings]
        outer = max(px, key=lambda p: Polygon(p).area)
        label = room_label(t for t, _, group in drawing.texts if group == g)
        tokens = kind.split()
        default = tokens[1] if len(tokens) > 1 and tokens[1].lower() not in NO_NAME else ""
        default = re.sub(r"(?<=[a-z])(?=[A-Z])", " ", default)  # LivingRoom -> Living Room
        holes = tuple(p for p in px if p is not outer and cv2.pointPolygonTest(
            outer.astype(np.float32), (float(p[0, 0]), float(p[0, 1])), False) > 0)
        rooms.append(Room(outer, holes, label.name or default, label.number, kind))
    return rooms
