"""DXF CAD drawings as layouts (ezdxf): walls, openings, room polygons and room labels.

What the drawing says, read through its layers and blocks (names matched word by word,
case-insensitive, in several languages; block references expanded, an entity on layer
``0`` inside a block taking the reference's layer):

* **units**: the header's $INSUNITS; without it (or 0, unitless) the unit among m, cm, mm,
  in and ft that makes the building's extent, its door widths and its text heights
  plausible (:func:`guess_unit`), said in ``Layout.notes``; ``--dxf-unit`` overrides both;
* **walls**: LINE, LWPOLYLINE, POLYLINE, ARC, CIRCLE, ELLIPSE and SPLINE, the outlines of walls
  drawn filled or banded (HATCH and MPOLYGON boundaries, SOLID, TRACE and 3DFACE, polylines drawn
  wide: :func:`_outlines`) and the lines of multilines (MLINE), on wall and column layers
  (``WALL_WORDS``: wall, mur, wand, muro, parete, pared, seinä, vägg, стена, A-WALL,
  column, poteau, ...) or on the layers ``--dxf-layers`` matches; when no layer name says
  wall, the heaviest line weight among the layers that are not rooms, openings, texts or
  furniture; with all weights equal the colour that draws the most line length (walls are
  drawn twice and round every room), else all of those layers. A choice by name, weight or
  colour gives way to every layer not named as something else when it encloses no room (a
  layer of new partitions, the building's outline on another) or when that parts the room
  labels into more rooms (outer walls drawn heavy, the partitions light);
* **openings**: door and window layers and blocks (door, tür, porte, puerta, window, fenêtre,
  glass, crystal, ...) and the arcs of door swings (of door radius, turning 10-100 degrees:
  ajar to wide open) wherever they are drawn: gaps, not walls (``Layout.openings``);
* **rooms**: closed polylines on room, area, space and zone layers (``ROOM_WORDS``) become
  :class:`~meshmap.layouts.Room` polygons in layout px, named and numbered from the TEXT,
  MTEXT and attribute texts inside them (:mod:`meshmap.layouts.texts`); dimensions, areas
  and scales are not names.

The raster covers what was read plus ``MARGIN`` at ``resolution``; its ROS origin makes
``pixel_to_world`` give drawing coordinates in metres and ``Layout.drawing_to_pixel`` takes
drawing units to px. Inside is the free space the page cannot reach through gaps narrower
than a door (and every room polygon); free space narrower than ``CAVITY`` outside the room polygons
(between a wall's two lines, between room zones drawn on the walls' faces) is wall, not room. A wall
line is a face: drawn ``WALL_WIDTH`` wide to close the gaps where lines miss each other, its half on the
inside's side is the inside's again (where that joins no two pieces of it), so the wall surface is the
line's own pixels.
"""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.layouts import DEFAULT_RESOLUTION, Layout, LayoutOptions, Room, drawing_resolution, rooms_mask
from meshmap.occupancy import OccupancyMap
from meshmap.units import UNITS as MESH_UNITS

# Layer and block names, matched at the start of a word of the name (words split at anything
# but letters), so "A-WALL-EXT" is a wall layer and "Furniture" is not a door (tür).
WALL_WORDS = ("wall", "mur", "wand", "wände", "waende", "mauer", "muro", "parete", "pared", "tabique", "paroi",
              "cloison", "partition", "seinä", "seina", "vägg", "vagg", "vegg", "væg", "muur", "ściana", "sciana",
              "stěna", "stena", "стен", "стін", "column", "colonne", "columna", "colonna", "pillar", "pilar",
              "pilastro", "poteau", "stütze", "stuetze", "pfeiler", "pelare", "søjle", "pylväs", "kolom", "колон",
              "cols", "壁", "墙", "牆", "柱")  # COLS: the US National CAD Standard's columns (A-COLS, S-COLS)
OPENING_WORDS = ("door", "tür", "tuer", "türe", "porte", "puerta", "porta", "deur", "dør", "dörr", "ovi", "drzwi",
                 "двер", "window", "win", "fenster", "fenêtre", "fenetre", "ventana", "finestra", "raam", "vindu",
                 "fönster", "ikkuna", "okno", "окн", "glass", "glaz", "glazing", "crystal", "cristal", "vitr", "verre",
                 "glas", "vetro", "curtain", "opening", "öffnung", "ouverture", "abertura", "apertura", "门", "窗")
ROOM_WORDS = ("room", "raum", "räume", "zimmer", "area", "space", "spce", "zone", "pièce", "piece", "salle",
              "local", "espace", "stanza", "vano", "ambiente", "habitaci", "recinto", "estancia", "rum", "huone",
              "tila", "ruimte", "vertrek", "pomieszcz", "помещ", "комнат", "房间", "room-")
OTHER_WORDS = ("furn", "möbel", "moebel", "mobil", "meuble", "mueble", "equip", "fixture", "appliance", "plumb",
               "sanit", "text", "txt", "anno", "label", "dim", "cote", "cota", "bemaß", "bemass", "hatch",
               "schraff", "hach", "grid", "axe", "axis", "achse", "defpoints", "title", "frame", "cartouche",
               "floor", "flooring", "boden", "sol", "stair", "escal", "treppe", "roof", "dach", "toit", "projection",
               "hidden", "elec", "hvac", "light", "ceiling", "plafond", "decke", "viewport", "symbol", "cancel",
               "table", "tisch", "desk", "chair", "stuhl", "sofa", "couch", "bench", "shelf", "shelv", "regal",
               "schrank", "cabinet", "border", "rahmen", "cadre", "sheet", "plot", "furniture", "furnishing",
               "mobilier", "mobiliario", "möblierung", "einrichtung", "dimension", "bemaßung", "bemassung", "cotation",
               "annotation", "equipment", "sanitary", "plumbing", "electrical", "power", "schraffur", "virtual",
               "virtuell", "imaginary", "fictive", "demo", "demolition", "demolish", "abbruch", "rückbau", "démolition",
               "demolished", "demolir", "demolición", "demolizione",
               # the US National CAD Standard's abbreviations: floor (A-FLOR-PATT, -STRS), patterns, fixtures,
               # equipment, ceiling, lighting, symbols, details, casework, stairs, elevations, sections, title
               # blocks, non-plotting, revisions, legends, schedules, keynotes
               "flor", "patt", "fixt", "eqpm", "clng", "lite", "symb", "detl", "case", "strs", "elev", "sect", "ttlb",
               "nplt", "revs", "legn", "schd", "keyn")  # whole words: a stem here takes only the _ENDINGS
WALL_WIDTH = 0.05  # m, drawn width of a wall line: it closes the small gaps where a drawing's lines miss each
# other and keeps the page out; its half on the inside's side is given back to the inside (a line is a face)
MARGIN = 1.0  # m around the drawing
DOOR_WIDTH = (0.5, 1.3)  # m, plausible door widths (a swing arc's radius, a door block's size)
LEAF_TOLERANCE = 0.05  # m: a door's leaf starts this close to its swing's hinge
DOOR_SWING = (10.0, 100.0)  # degrees an arc of a door swing turns: drawn ajar (a leaf 15-40 degrees open) to wide open
EXTENT = (3.0, 500.0)  # m, plausible building extents
TEXT_HEIGHT = (0.05, 1.5)  # m, plausible model-space text heights of a plan
TYPICAL_EXTENT = 30.0  # m: the tie-break between units that all look plausible
MAX_PIXELS = 20000  # px per side of the raster
ROOM_AREA = 4.0  # m^2: walls enclosing less enclose no room (a choice of walls that does gives way, see _enclosing)
TRIAL_RESOLUTION = 0.1  # m/px at which the wall choices are tried against each other
# $INSUNITS code -> metres (AutoCAD's table; 0 = unitless)
UNITS = {1: 0.0254, 2: 0.3048, 3: 1609.344, 4: 0.001, 5: 0.01, 6: 1.0, 7: 1000.0, 8: 2.54e-8, 9: 2.54e-5,
         10: 0.9144, 11: 1e-10, 12: 1e-9, 13: 1e-6, 14: 0.1, 15: 10.0, 16: 100.0, 17: 1e9, 18: 1.495978707e11,
         19: 9.4607e15, 20: 3.0857e16, 21: 0.3048006096, 22: 0.0254000508, 23: 0.9144018288, 24: 1609.347219}
GUESSED_UNITS = {**MESH_UNITS, "ft": 0.3048}  # m per unit: a scan's units and feet
ENTITIES = {"LINE", "LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE",
            "HATCH", "MPOLYGON", "SOLID", "TRACE", "3DFACE"}  # the last drawn by their outlines (:func:`_outlines`)
EXPANDED = {"INSERT", "MLINE"}  # drawn by the entities they stand for (a block's, a multiline's lines)
TEXTS = {"TEXT", "MTEXT", "ATTRIB"}


def read_dxf_layout(path: Path, options: LayoutOptions) -> Layout:
    """A DXF floor plan as a layout (see the module docstring)."""
    from meshmap.layouts.raster import CAVITY, blank_page, enclosed_voids, surface_of, voids_note, without_cavities

    if options.dxf_layers is not None:
        try:
            re.compile(options.dxf_layers)
        except re.error as exc:
            raise MeshmapError(path, f"--dxf-layers {options.dxf_layers!r} is not a regular expression ({exc})") from None
    doc = open_dxf(path)
    scale, notes = drawing_unit(doc, options.dxf_unit, path)
    tol = 0.1 * (options.resolution or DEFAULT_RESOLUTION) / scale  # curves flattened to a tenth of a pixel or finer
    items = list(_flatten(doc.modelspace(), EXTENT[0] / scale, hidden_layers(doc)))
    openings = [e for e, layer, blocks in items if e.dxftype() in ENTITIES and _is_opening(e, layer, blocks, scale)]
    swings = [e for e in openings if _door_swing(e, scale)]
    leaves = _leaves(items, openings, swings, scale, tol)
    if leaves:  # drawn where walls are (a floor drawn as a block, every line on its layer): the doors' leaves
        openings += [e for e, _, _ in items if id(e) in leaves]
        items = [item for item in items if id(item[0]) not in leaves]
    rings = [(ring, layer) for e, layer, _ in items if _is_room(e, layer)
             for ring in [_path_points(e, tol)] if len(ring) >= 3]
    swung = {id(e) for e in swings}
    unswung = _polylines([e for e in openings if id(e) not in swung], tol)  # the openings but the swings
    opening_lines = unswung + _polylines(swings, tol)
    labels = _labels(items, lambda p: p)  # drawing units: the wall choice is tried before the raster is known
    walls, how = _enclosing(_wall_entities(items, options.dxf_layers, scale, doc), opening_lines,
                            [r for r, _ in rings], [xy for _, _, xy in labels], scale, tol)
    wall_lines = _polylines(walls, tol)
    if not wall_lines and not rings:
        raise MeshmapError(path, "no wall lines and no room polygons in the drawing"
                           + (f" on layers matching {options.dxf_layers!r}" if options.dxf_layers else ""))
    drawn = np.vstack([*wall_lines, *opening_lines, *(r for r, _ in rings)]) * scale    # metres
    lo, hi = drawn.min(0) - MARGIN, drawn.max(0) + MARGIN
    res, chosen = drawing_resolution(*(hi - lo), options.resolution)
    notes += chosen
    w, h = (int(np.ceil(v)) for v in (hi - lo) / res)
    if max(w, h) > MAX_PIXELS:
        raise MeshmapError(path, f"rasterising {hi[0] - lo[0]:.1f} x {hi[1] - lo[1]:.1f} m at {res} m/px gives "
                                 f"{w}x{h} px; if the units are wrong, give --dxf-unit (metres per drawing unit)")
    to_px = np.array([[scale / res, 0, -lo[0] / res - 0.5], [0, -scale / res, h - 0.5 + lo[1] / res], [0, 0, 1]])

    def px(points: np.ndarray) -> np.ndarray:
        return points @ to_px[:2, :2].T + to_px[:2, 2]

    width = max(1, int(round(WALL_WIDTH / res)))
    openings_mask = _draw((h, w), [px(p) for p in opening_lines], width)
    wall = _draw((h, w), [px(p) for p in wall_lines], width)  # a door leaf ending on a jamb leaves the jamb whole
    rooms = [Room(px(ring), kind=layer) for ring, layer in rings]
    filled = rooms_mask(rooms, (h, w))
    # doors and windows are gaps for a sensor but still close the building off from the page
    outside = blank_page(~wall & ~openings_mask, DOOR_WIDTH[1] / res) & ~filled
    inside, cavities = without_cavities(~wall & ~outside, CAVITY / res, filled)
    if not inside.any():
        raise MeshmapError(path, f"the drawing's walls enclose no space ({how}); choose the wall layers with "
                                 "--dxf-layers")
    texts = [(text, label, tuple(float(v) for v in px(np.array(xy)))) for text, label, xy in labels]
    voids = enclosed_voids(inside, openings_mask, filled, [xy for _, _, xy in texts])
    if voids.any():
        inside, outside = inside & ~voids, outside | voids
        notes.append(voids_note(voids, res))
    # a wall line is the wall's face: the inside reaches it, not the edge of its drawn width (which took a pixel
    # off every face: the inside read 2-3 % small, the faces' surface a pixel in front of them)
    margin = wall & ~_draw((h, w), [px(p) for p in wall_lines], 1) & ~openings_mask  # (none at 1 px wide)
    before = inside
    for _ in range(width if margin.any() else 0):  # (OpenCV draws thickness t at most t px either side)
        taken = _own_margin(inside, margin, outside)
        if not taken.any():
            break
        inside = inside | taken
    inside &= ~_corners(inside, inside & ~before)
    _name_rooms(rooms, texts)
    origin = (float(lo[0]), float(lo[1]), 0.0)
    solid = wall & ~inside | cavities & ~openings_mask
    m = OccupancyMap.from_masks(surface_of(inside, openings_mask, solid), inside, res, origin=origin, path=path)
    notes += [how, f"{len(walls)} wall and {len(openings)} opening entities, {len(rooms)} room polygons"]
    # the layout's openings, which room segmentation closes: each swing's doorway and open leaf (its two radii,
    # not its arc: the floor the door sweeps is the room's it opens into), the other openings as drawn
    doors = _draw((h, w), [px(p) for p in unswung + _radii(swings)], width)
    return Layout(m, solid, inside, outside, doors & ~wall, rooms=rooms,
                  texts={_text(label): xy for _, label, xy in reversed(texts)},
                  text_anchors=[(text, xy) for text, _, xy in texts], drawing_to_pixel=to_px, metres_per_unit=scale,
                  format="dxf", notes=notes, scale_known=True)  # a unit of length, given, stated or told by its sizes


def open_dxf(path: str | Path):
    """The ezdxf document, with one-line errors for a missing or unreadable file."""
    import ezdxf

    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    try:
        return ezdxf.readfile(str(path))
    except (IOError, ezdxf.DXFError) as exc:
        raise MeshmapError(path, f"not a readable DXF ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


def drawing_unit(doc, unit: float | None = None, path: Path | None = None) -> tuple[float, list[str]]:
    """Metres per drawing unit and a note saying where it came from.

    ``unit`` when given; else the header's $INSUNITS unless it makes the drawing absurd (under
    half a metre or over 5 km across); else :func:`guess_unit` from the drawing's sizes.
    """
    if unit is not None:
        if not unit > 0:
            raise MeshmapError(path, f"--dxf-unit must be a positive number of metres per drawing unit, got {unit}")
        return float(unit), [f"{unit:g} m per drawing unit (given)"]
    extent, doors, heights = _sizes(doc)
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code in UNITS and (extent == 0 or 0.5 <= extent * UNITS[code] <= 5000):
        return UNITS[code], [f"units from $INSUNITS {code}: {UNITS[code]:g} m"]
    if extent == 0:
        raise MeshmapError(path, "the drawing is empty (no geometry to take its size from)")
    name, scale = guess_unit(extent, doors, heights)
    said = [f"{extent * scale:.1f} m across"]
    if len(doors):
        said.append(f"doors {np.median(doors) * scale:.2f} m")
    if len(heights):
        said.append(f"text {np.median(heights) * scale:.2f} m high")
    why = ("no $INSUNITS" if code == 0 else f"unknown $INSUNITS {code}" if code not in UNITS
           else f"$INSUNITS {code} would make it {extent * UNITS[code]:.3g} m across")
    return scale, [f"{why}: drawing units taken as {name} ({', '.join(said)}); --dxf-unit overrides"]


def guess_unit(extent: float, doors=(), heights=()) -> tuple[str, float]:
    """The unit among ``GUESSED_UNITS`` that makes a drawing's sizes those of a building.

    Parameters
    ----------
    extent : float
        The drawing's larger side, drawing units.
    doors, heights : sequences of float
        Door widths (swing radii, door block sizes) and text heights, drawing units.

    Each size outside its plausible range (``EXTENT``, ``DOOR_WIDTH``, ``TEXT_HEIGHT``) costs its
    distance from it in log scale, doors and extent twice; among units that cost the same, the
    extent nearest ``TYPICAL_EXTENT`` wins (a 12 000-unit house is 12 m in mm sooner than 120 m in cm).

    Returns
    -------
    name, metres per unit
    """
    def miss(value, bounds):
        return max(0.0, np.log(bounds[0] / value), np.log(value / bounds[1]))

    def cost(scale):
        c = 2 * miss(extent * scale, EXTENT)
        if len(doors):
            c += 2 * miss(float(np.median(doors)) * scale, DOOR_WIDTH)
        if len(heights):
            c += miss(float(np.median(heights)) * scale, TEXT_HEIGHT)
        return round(c, 6), abs(np.log(extent * scale / TYPICAL_EXTENT))

    name = min(GUESSED_UNITS, key=lambda n: cost(GUESSED_UNITS[n]))
    return name, GUESSED_UNITS[name]


def _sizes(doc) -> tuple[float, np.ndarray, np.ndarray]:
    """The drawing's extent (larger side, 1st-99th percentile of its entities' boxes), door widths and
    text heights, in drawing units."""
    from ezdxf import bbox

    msp = doc.modelspace()
    boxes = [b for b in bbox.multi_flat((e for e in msp if e.dxftype() not in TEXTS | {"DIMENSION"}), fast=True)
             if b.has_data]
    extent = 0.0
    if boxes:
        corners = np.array([(*b.extmin.vec2, *b.extmax.vec2) for b in boxes])
        lo, hi = np.percentile(corners[:, :2], 1, axis=0), np.percentile(corners[:, 2:], 99, axis=0)
        extent = float(max(hi - lo))
    doors = [e.dxf.radius for e in msp.query("ARC") if _swing(e)]
    for e in msp.query("INSERT"):
        if _matches(e.dxf.name, OPENING_WORDS) or _matches(e.dxf.layer, OPENING_WORDS):
            b = bbox.extents(doc.blocks.get(e.dxf.name) or [], fast=True)
            if b.has_data:
                doors.append(max(b.size.x * abs(e.dxf.xscale), b.size.y * abs(e.dxf.yscale)))
    heights = [e.dxf.height for e in msp.query("TEXT")] + [e.dxf.char_height for e in msp.query("MTEXT")]
    return extent, np.array(doors, float), np.array([v for v in heights if v > 0], float)


def _words(name: str) -> list[str]:
    """A layer or block name's words: letters only, camelCase split, lower case."""
    return re.findall(r"[^\W\d_]+", re.sub(r"([a-z])([A-Z])", r"\1 \2", name).lower())


# a word is a stem with one of these endings (plurals, inflections), so "porteur" is not "porte"
_ENDINGS = ("", "s", "es", "e", "en", "n", "er", "ern", "t", "a", "as", "i", "o", "os", "ing", "ings", "age", "ages",
            "ы", "а", "и", "е", "ей", "ами")


def _matches(name: str, stems: tuple[str, ...]) -> bool:
    """Whether a layer or block name has a word that is one of ``stems`` (with an ending)."""
    words = _words(name)
    return any(w[len(s):] in _ENDINGS for w in words for s in stems if w.startswith(s)) or \
        any(s in name for s in stems if s > "\u2e80")           # CJK: no word boundaries


def _swing(e) -> bool:
    """An ARC turning a door swing's angle (its radius is checked against door widths by the caller)."""
    if e.dxftype() != "ARC":
        return False
    return DOOR_SWING[0] <= (e.dxf.end_angle - e.dxf.start_angle) % 360 <= DOOR_SWING[1]


def _door_swing(e, scale: float) -> bool:
    """An arc turning a swing's angle with a door's radius: a door's swing (not a curved window or wall)."""
    return _swing(e) and DOOR_WIDTH[0] <= e.dxf.radius * scale <= DOOR_WIDTH[1]


def _is_opening(e, layer: str, blocks: tuple[str, ...], scale: float) -> bool:
    if _matches(layer, OPENING_WORDS) or any(_matches(b, OPENING_WORDS) for b in blocks):
        return True
    return _door_swing(e, scale)


def _leaves(items, openings: list, swings: list, scale: float, tol: float) -> set[int]:
    """The ids of the entities of ``items`` that draw a door's leaf, not among ``openings``: a line or a thin
    polyline from a swing's hinge (the centre of one of ``swings``, the door swings among them; within
    ``LEAF_TOLERANCE``) into the sector it sweeps, as long as its radius (within the same: a wall's end drawn
    across the hinge is shorter), on a layer not named as something else. A door's leaf is a line
    like a wall's; inside a door's block or on a door's layer it is an opening by name, but drawn elsewhere
    (a floor drawn as one block, every line on the reference's wall layer) it stood 0.9 m into the room."""
    from scipy.spatial import cKDTree

    if not swings:  # (the drawing's lines are flattened only when there is a hinge to look at)
        return set()
    reach = LEAF_TOLERANCE / scale
    known = {id(e) for e in openings}
    shapes = [(e, np.vstack(lines)) for e, layer, _ in items if e.dxftype() in ("LINE", "LWPOLYLINE", "POLYLINE")
              and id(e) not in known and not _matches(layer, OTHER_WORDS + ROOM_WORDS)
              and (e.dxftype() == "LINE" or len(e) <= 5) for lines in [_outlines(e, tol)] if lines]
    if not shapes:
        return set()
    hinge = np.array([_xy(a.ocs().to_wcs(a.dxf.center)) for a in swings])
    ends = np.array([[_xy(a.start_point), _xy(a.end_point)] for a in swings]) - hinge[:, None]  # (K, 2, 2)
    radius = np.array([a.dxf.radius for a in swings])
    tree = cKDTree(hinge)
    out = set()
    for e, pts in shapes:
        for i in set().union(*tree.query_ball_point(pts, reach)):  # the swings whose hinge a vertex is at
            q = pts - hinge[i]
            r = np.hypot(*q.T)
            far = q[r > reach]
            s0, s1 = ends[i]
            turn = _cross(s0, s1)  # the far vertices between the arc's two ends, as seen from the hinge
            within = (_cross(s0, far) * turn >= -reach * radius[i]) & (_cross(far, s1) * turn >= -reach * radius[i])
            if len(far) and radius[i] - reach <= r.max() <= radius[i] + reach and within.all():
                out.add(id(e))
    return out


def _radii(arcs: list) -> list[np.ndarray]:
    """The two radii of each arc (drawing units): of a door's swing, its doorway and its leaf open."""
    return [np.array([_xy(a.ocs().to_wcs(a.dxf.center)), _xy(end)]) for a in arcs for end in (a.start_point, a.end_point)]


def _xy(v) -> tuple[float, float]:
    return float(v[0]), float(v[1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of the cross product of 2D vectors (broadcast)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _is_room(e, layer: str) -> bool:
    return (e.dxftype() in ("LWPOLYLINE", "POLYLINE") and _closed(e) and len(e) >= 3 and _matches(layer, ROOM_WORDS)
            and not _matches(layer, WALL_WORDS))


def _lineweight(e, doc) -> int:
    """An entity's line weight in 1/100 mm, BYLAYER resolved, defaults as AutoCAD's 0.25 mm."""
    w = e.dxf.get("lineweight", -1)
    if w == -1 and doc.layers.has_entry(e.dxf.layer):
        w = doc.layers.get(e.dxf.layer).dxf.get("lineweight", -3)
    return 25 if w < 0 else int(w)


ACI_NAMES = {1: "red", 2: "yellow", 3: "green", 4: "cyan", 5: "blue", 6: "magenta", 7: "white/black"}


def _colour(e, doc) -> int | str:
    """An entity's colour, BYLAYER resolved: an AutoCAD colour index (BYBLOCK as 7) or ``"#rrggbb"``."""
    if e.dxf.hasattr("true_color"):
        return f"#{e.dxf.true_color & 0xFFFFFF:06x}"
    c = e.dxf.get("color", 256)
    if c == 256 and doc.layers.has_entry(e.dxf.layer):
        c = abs(doc.layers.get(e.dxf.layer).dxf.get("color", 7))  # negative: the layer is off, same colour
    return 7 if c in (0, 256) else int(c)


def _colour_name(colour: int | str) -> str:
    return colour if isinstance(colour, str) else f"{ACI_NAMES.get(colour, 'colour')} (ACI {colour})"


def _length(e, tol: float) -> float:
    """An entity's drawn length in drawing units, curves flattened to ``tol``."""
    return float(sum(np.hypot(*np.diff(p, axis=0).T).sum() for p in _outlines(e, tol)))


def _wall_entities(items, layers: str | None, scale: float, doc) -> list[tuple[list, str, str]]:
    """The choices of wall entities as (entities, their layers, why), the preferred first and, when it
    differs, every layer not named as something else last (see the module docstring)."""
    geometry = [(e, layer) for e, layer, blocks in items
                if e.dxftype() in ENTITIES and not _is_opening(e, layer, blocks, scale) and not _is_room(e, layer)]

    def choice(chosen: list, why: str) -> tuple[list, str, str]:
        return [e for e, _ in chosen], ", ".join(sorted({layer for _, layer in chosen})), why

    if layers is not None:
        pattern = re.compile(layers, re.IGNORECASE)
        return [([e for e, layer in geometry if pattern.search(layer)], f"matching {layers!r}", "")]
    # a layer named as walls and as something else ("Virtual Partition", "Wall hatch") is that something else
    named = [(e, layer) for e, layer in geometry if _matches(layer, WALL_WORDS) and not _matches(layer, OTHER_WORDS)]
    rest = [(e, layer) for e, layer in geometry
            if not _matches(layer, OTHER_WORDS + ROOM_WORDS + WALL_WORDS)]
    every = [choice(named + rest, "every layer not named as something else")] if rest else []
    if named:
        return [choice(named, "by name"), *every]
    unnamed = "no layer named as walls: "
    if not rest:
        return [([], "", "no wall layers")]
    weights = np.array([_lineweight(e, doc) for e, _ in rest])
    colours = [_colour(e, doc) for e, _ in rest]
    if len(set(weights.tolist())) > 1:
        chosen = [rest[i] for i in np.flatnonzero(weights == weights.max())]
        how = f"{unnamed}the heaviest line weight, {weights.max() / 100:g} mm"
    elif len(set(colours)) > 1:  # walls, drawn twice per wall and round every room, draw the most line
        lengths = np.array([_length(e, 0.05 / scale) for e, _ in rest])
        totals = {c: lengths[[k == c for k in colours]].sum() for c in set(colours)}
        top = max(totals, key=totals.get)
        chosen = [r for r, c in zip(rest, colours) if c == top]
        how = (f"{unnamed}line weights all equal, the colour drawing the most line: {_colour_name(top)} "
               f"({totals[top] / max(lengths.sum(), 1e-12):.0%} of it)")
    else:
        return [choice(rest, unnamed + every[0][2])]
    return [choice(chosen, how), *every]


def _enclosing(choices: list[tuple[list, str, str]], opening_lines: list[np.ndarray], rings: list[np.ndarray],
               labels: list[tuple[float, float]], scale: float, tol: float) -> tuple[list, str]:
    """The wall entities of the first choice, unless the last (every layer not named as something else)
    encloses what it does not: the first less than ``ROOM_AREA`` and the last more, or the last parts the
    room labels (``labels``: anchors, drawing units) into more rooms; and a note saying which and why. Each
    is tried on a raster of ``TRIAL_RESOLUTION``; a choice's rooms are its inside with gaps up to a door's
    width closed. (Not a share of the lines' extent: two buildings on one sheet have a wide one, and every
    layer may hold a circle round the site.)"""
    walls, layers, why = choices[0]
    if len(choices) > 1:
        (first, rooms), (last, parted) = (_trial(_polylines(c[0], tol), opening_lines, rings, labels, scale)
                                          for c in (choices[0], choices[-1]))
        if first < ROOM_AREA <= last or parted > rooms:
            because = (f"enclose {first:.1f} m^2" if first < ROOM_AREA <= last else
                       f"leave the {len(labels)} room labels in {rooms} room{'s' * (rooms != 1)}, not {parted}")
            walls, layers, why = *choices[-1][:2], f"{choices[-1][2]}: layers {layers} alone ({why}) {because}"
    if not why:  # --dxf-layers
        return walls, f"walls: layers {layers}"
    return walls, f"walls: layers {layers} ({why}{'' if why == 'by name' else '; --dxf-layers to choose'})"


def _trial(wall_lines: list[np.ndarray], opening_lines: list[np.ndarray], rings: list[np.ndarray],
           labels: list[tuple[float, float]], scale: float) -> tuple[float, int]:
    """The area (m^2) the walls enclose, and how many of its rooms hold a label (drawing units in, at
    ``TRIAL_RESOLUTION``)."""
    from meshmap.layouts.raster import blank_page

    if not wall_lines:
        return 0.0, 0
    drawn = np.vstack(wall_lines) * scale
    lo, hi = drawn.min(0) - MARGIN, drawn.max(0) + MARGIN
    w, h = (int(np.ceil(v)) for v in (hi - lo) / TRIAL_RESOLUTION)
    if max(w, h) > MAX_PIXELS:
        return 0.0, 0

    def px(points: np.ndarray) -> np.ndarray:
        q = (np.asarray(points, float).reshape(-1, 2) * scale - lo) / TRIAL_RESOLUTION
        return np.c_[q[:, 0], h - q[:, 1]]

    wall = _draw((h, w), [px(p) for p in wall_lines], 1)
    gaps = _draw((h, w), [px(p) for p in opening_lines], 1)
    filled = rooms_mask([Room(px(r)) for r in rings], (h, w))
    inside = ~wall & ~(blank_page(~wall & ~gaps, DOOR_WIDTH[1] / TRIAL_RESOLUTION) & ~filled)
    door = int(np.ceil(DOOR_WIDTH[1] / TRIAL_RESOLUTION)) | 1
    closed = wall.astype(np.uint8)
    for kernel in (np.ones((1, door), np.uint8), np.ones((door, 1), np.uint8)):  # doorways closed, corners not
        closed |= cv2.morphologyEx(wall.astype(np.uint8), cv2.MORPH_CLOSE, kernel)
    _, rooms = cv2.connectedComponents((inside & ~closed.view(bool)).view(np.uint8), connectivity=4)
    at = np.round(px(np.asarray(labels, float))).astype(int) if labels else np.zeros((0, 2), int)
    at = at[(at[:, 0] >= 0) & (at[:, 0] < w) & (at[:, 1] >= 0) & (at[:, 1] < h)]
    held = rooms[at[:, 1], at[:, 0]]
    return float(inside.sum() * TRIAL_RESOLUTION ** 2), int(len(np.unique(held[held > 0])))


def _flatten(space, plan_size: float, hidden: frozenset[str] = frozenset(), layer: str | None = None,
             blocks: tuple[str, ...] = ()):
    """(entity, effective layer, enclosing block names) of a layout as a viewer shows it, block references and
    multilines expanded (a multiline's lines on its layer): nothing on a layer of ``hidden`` (turned off or
    frozen: another storey's walls, a demolished state) and no entity made invisible.

    An entity on layer "0" inside a block is drawn on the reference's layer (AutoCAD's rule). A reference
    whose texts span ``plan_size`` drawing units or more with what else it draws is a drawing of its own (a
    floor drawn as a block, an external reference bound in), not a symbol: its entities are the drawing's, in
    no block, so that its texts label its rooms (a symbol's lettering is no label, :func:`_labels`).
    """
    from ezdxf import DXFError, bbox

    for e in space:
        own = e.dxf.layer if layer is None or e.dxf.layer != "0" else layer
        kind = e.dxftype()
        if own in hidden or e.dxf.get("invisible", 0):
            continue
        if kind in EXPANDED:
            inside = blocks + (e.dxf.name,) if kind == "INSERT" else blocks
            for attrib in e.attribs if kind == "INSERT" else ():
                yield attrib, own, inside
            try:
                inner = list(e.virtual_entities())
                if kind == "INSERT" and any(i.dxftype() in TEXTS for i in inner):
                    box = bbox.extents(inner, fast=True)
                    if box.has_data and max(box.size.x, box.size.y) >= plan_size:
                        inside = blocks
            except (DXFError, ValueError, TypeError, ZeroDivisionError):  # a degenerate reference: nothing drawn
                continue
            yield from _flatten(inner, plan_size, hidden, own, inside)
        elif kind in ENTITIES or kind in TEXTS:
            yield e, own, blocks


def hidden_layers(doc) -> frozenset[str]:
    """The layers a viewer does not show: turned off or frozen."""
    return frozenset(layer.dxf.name for layer in doc.layers if layer.is_off() or layer.is_frozen())


def _path_points(e, tol: float) -> np.ndarray:
    from ezdxf import path as dxfpath

    try:
        return np.array([(v.x, v.y) for v in dxfpath.make_path(e).flattening(tol)], float).reshape(-1, 2)
    except (TypeError, ValueError):
        return np.zeros((0, 2))


def _outlines(e, tol: float) -> list[np.ndarray]:
    """What an entity draws, as polylines in drawing units (curves flattened to within ``tol``): a fill's
    outline (each boundary path of a HATCH or MPOLYGON, a SOLID's, TRACE's or 3DFACE's edges) and a
    polyline drawn wide as its band's outline, since a wall drawn so is as thick as its outline, not a
    line along its middle (CAD plans fill walls, older ones draw them as wide polylines); else its path."""
    from ezdxf import path as dxfpath
    from ezdxf.render.trace import TraceBuilder

    kind = e.dxftype()
    try:
        if kind in ("HATCH", "MPOLYGON"):
            return [p for p in (np.array([(v.x, v.y) for v in sub.flattening(tol)], float).reshape(-1, 2)
                                for sub in dxfpath.from_hatch(e)) if len(p) >= 2]
        if kind in ("LWPOLYLINE", "POLYLINE") and _wide(e):
            trace = TraceBuilder.from_polyline(e)
            if _closed(e):
                trace.close()
            bands = [np.array([(v.x, v.y) for v in ring], float) for ring in trace.polygons_wcs(e.ocs(), 0.0)]
            return [np.vstack([b, b[:1]]) for b in bands if len(b) >= 2]
    except (TypeError, ValueError, ZeroDivisionError):  # a degenerate fill or band: nothing drawn
        return []
    return [p for p in [_path_points(e, tol)] if len(p) >= 2]


def _wide(e) -> bool:
    """Whether a 2D polyline is drawn with a width (constant or at any vertex)."""
    if e.dxftype() == "LWPOLYLINE":
        return e.dxf.get("const_width", 0) > 0 or any(s > 0 or t > 0 for _, _, s, t, _ in e.get_points("xyseb"))
    return not e.is_3d_polyline and (e.dxf.get("default_start_width", 0) > 0 or e.dxf.get("default_end_width", 0) > 0
                                     or any(v.dxf.get("start_width", 0) > 0 or v.dxf.get("end_width", 0) > 0
                                            for v in e.vertices))


def _closed(e) -> bool:
    return e.closed if e.dxftype() == "LWPOLYLINE" else e.is_closed


def _polylines(entities, tol: float) -> list[np.ndarray]:
    """Entities flattened to polylines in drawing units, to within ``tol`` drawing units (:func:`_outlines`)."""
    return [p for e in entities for p in _outlines(e, tol)]


def _own_margin(inside: np.ndarray, margin: np.ndarray, outside: np.ndarray) -> np.ndarray:
    """The pixels of ``margin`` 4-adjacent to one piece of ``inside`` only, and to no such pixel of another piece's
    or of ``outside``'s: what the inside may take without joining two rooms, or a room to the page (a wall line
    drawn wide also closes the gaps where a drawing's lines miss each other, 1-2 px, which the thin line leaves
    open)."""
    _, pieces = cv2.connectedComponents(inside.view(np.uint8), connectivity=4)
    page = pieces.max() + 1
    pieces = np.where(outside, page, pieces)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    hi, lo = _neighbour_labels(pieces, inside | outside, cross)
    one = margin & ~inside & ~outside & (hi > 0) & (hi == lo)
    hi2, lo2 = _neighbour_labels(hi, one, cross)  # next to a pixel another piece (or the page) would take: a gap
    return one & (hi2 == hi) & (lo2 == hi) & (hi < page)


def _corners(inside: np.ndarray, taken: np.ndarray) -> np.ndarray:
    """The pixels of ``taken`` (by :func:`_own_margin`) that touch another piece of ``inside`` at a corner: across
    a slanted 1 px line the pieces either side touch so, and 8-connected segmentation would join them. Where no
    two rooms meet, as along a wall's outline, nothing is given back."""
    _, pieces = cv2.connectedComponents(inside.view(np.uint8), connectivity=4)
    highest, lowest = _neighbour_labels(pieces, inside, np.ones((3, 3), np.uint8))
    return taken & ((lowest < pieces) | (highest > pieces))


def _neighbour_labels(labels: np.ndarray, where: np.ndarray, kernel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The highest and the lowest of ``labels`` (positive) at ``where`` under ``kernel`` about each pixel (0 and
    more than any label where there is none)."""
    none = np.float32(labels.max() + 1)
    return (cv2.dilate(np.where(where, labels, 0).astype(np.float32), kernel),
            cv2.erode(np.where(where, labels, none).astype(np.float32), kernel))


def _draw(shape: tuple[int, int], polylines: list[np.ndarray], width: int) -> np.ndarray:
    """A mask of polylines given in px."""
    mask = np.zeros(shape, np.uint8)
    cv2.polylines(mask, [np.round(p * 16).astype(np.int32) for p in polylines], False, 1, width, cv2.LINE_8, shift=4)
    return mask.view(bool)


def _labels(items, px) -> list[tuple[str, object, tuple[float, float]]]:
    """(text, its room label, anchor px) of the drawing's texts that label a room (model-space TEXT and
    MTEXT, block attributes), in drawing order; ``px`` maps drawing units to px. A block's own TEXT
    is the same in every reference (a symbol's lettering), not a label."""
    from meshmap.layouts.texts import parse_label

    out = []
    for e, _, blocks in items:
        kind = e.dxftype()
        if kind not in TEXTS or (blocks and kind != "ATTRIB"):
            continue
        text = (e.plain_text() if kind == "MTEXT" else e.dxf.text).strip()
        label = parse_label(text)
        if label:
            aligned = kind != "MTEXT" and (e.dxf.get("halign", 0) or e.dxf.get("valign", 0)) and e.dxf.hasattr("align_point")
            anchor = e.dxf.align_point if aligned else e.dxf.insert
            x, y = px(np.array([anchor.x, anchor.y]))
            out.append((text, label, (float(x), float(y))))
    return out


def dxf_labels(path: str | Path, world_to_pixel, unit: float | None = None) -> dict[str, tuple[float, float]]:
    """A DXF drawing's room labels ("A002 Salle TD") at their anchors, through ``world_to_pixel``
    (metres -> px, the frame :func:`read_dxf_layout` gives its map)."""
    doc = open_dxf(path)
    scale = drawing_unit(doc, unit, Path(path))[0]
    found = _labels(_flatten(doc.modelspace(), EXTENT[0] / scale, hidden_layers(doc)), lambda p: np.asarray(world_to_pixel(p[None] * scale))[0])
    return {_text(label): xy for _, label, xy in reversed(found)}  # the first of equal labels


def _text(label) -> str:
    """A room label as one line: "A002 Salle TD"."""
    return " ".join(p for p in (label.number, label.name) if p)


def _name_rooms(rooms: list[Room], texts) -> None:
    """Name and number each room from the labels inside it: the smallest room holding a label takes it;
    a room's first name and first number are kept."""
    if not rooms:
        return
    contours = [r.polygon.astype(np.float32) for r in rooms]
    areas = np.array([abs(cv2.contourArea(c)) for c in contours])
    for _, label, xy in texts:
        holding = [i for i, c in enumerate(contours) if cv2.pointPolygonTest(c, xy, False) >= 0]
        if holding:
            room = rooms[min(holding, key=lambda i: areas[i])]
            room.name, room.number = room.name or label.name, room.number or label.number
