"""A floor plan drawn as CAD programs export plans: DXF and SVG in several drawing conventions, with exact truth.

The plan's rasters are drawn as vectors: the outlines of its wall mass (a ring round each piece of wall
and round each hole in one, on the cells' edges), a swing at every doorway (the arc and the leaf, open 90
degrees into a room), its rooms' outlines and their names at their middles; in the frame of
``plan.layout_map()`` (metres, x right, y up) scaled to the drawing's unit. Each writer returns the map
from that frame to the drawing's units (what ``Layout.drawing_to_pixel`` takes), so that a scan's truth
(``SyntheticScan.true_xy``) can be put on the layout read from the file.

Conventions (:data:`CONVENTIONS`):

* ``aia-m``: DXF in metres ($INSUNITS 6), the walls' rings as closed polylines on A-WALL, the swings on
  A-DOOR, the rooms' outlines on A-AREA and their names (TEXT) on A-AREA-IDEN;
* ``hatch-mm``: DXF in millimetres with no $INSUNITS, the walls one solid HATCH of all their rings on
  "Wände" and nothing else, the swings on "Türen", the rooms on "Räume", their names as MTEXT on
  "Beschriftung";
* ``weights-cm``: DXF in centimetres ($INSUNITS 5), no layer named: the walls on "L1" at 0.5 mm, the
  swings and the names (TEXT) on "L2" at 0.18 mm, no room outlines;
* ``block-rotated``: DXF in metres, the whole plan drawn in millimetres in one block (walls, swings and
  names on layer 0) inserted once on A-WALL at scale 0.001, turned ``TURN`` degrees; no room outlines;
* ``plain-svg``: an SVG whose page is given in millimetres (user units mm, y down), the walls one black path
  filled even-odd, the swings stroked 10 mm, the names as ``<text>``; no classes, no room outlines.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from meshmap.synth.plans import FloorPlan

__all__ = ["CONVENTIONS", "TURN", "doorways", "export_plan", "plan_vectors"]

CONVENTIONS = ("aia-m", "hatch-mm", "weights-cm", "block-rotated", "plain-svg")
TURN = 30.0  # degrees the block-rotated export turns the plan
SVG_MARGIN = 1.0  # m of page round the plan
Swing = tuple[np.ndarray, float, float, float, np.ndarray]  # hinge (m), radius (m), start and end angle (degrees,
# counter-clockwise), the leaf's tip (m)


def plan_vectors(plan: FloorPlan) -> tuple[list[np.ndarray], list[Swing], list[tuple[str, np.ndarray, np.ndarray]]]:
    """The plan's wall rings, door swings and rooms ((name, outline, middle)), metres of ``plan.layout_map()``."""
    to_world = plan.layout_map().pixel_to_world
    rooms = []
    for rid, (x, y) in plan.room_points().items():
        own = _rings(plan.rooms == rid, to_world)
        rooms.append((plan.names[rid], max(own, key=lambda r: abs(_area(r))), to_world(np.array([[x, y]]))[0]))
    return _rings(plan.walls, to_world), _swings(plan, to_world), rooms


def export_plan(plan: FloorPlan, convention: str, stem: str | Path) -> tuple[Path, Callable[[np.ndarray], np.ndarray]]:
    """Write ``plan`` in ``convention`` (:data:`CONVENTIONS`) at ``stem`` plus its suffix (.dxf or .svg); returns
    the file and the map from the plan's metres ((N, 2)) to the drawing's units."""
    if convention not in CONVENTIONS:
        raise ValueError(f"unknown convention {convention!r} (one of {', '.join(CONVENTIONS)})")
    walls, swings, rooms = plan_vectors(plan)
    if convention == "plain-svg":
        path = Path(stem).with_suffix(".svg")
        return path, _svg(walls, swings, rooms, path)
    path = Path(stem).with_suffix(".dxf")
    return path, _dxf(convention, walls, swings, rooms, path)


def _rings(mask: np.ndarray, to_world) -> list[np.ndarray]:
    """The closed outlines (metres) of a mask's pieces and holes, on the cells' edges, straight runs one segment."""
    from skimage import measure

    out = []
    for ring in measure.find_contours(np.pad(mask, 1).astype(float), 0.5):
        xy = measure.approximate_polygon(ring[:, ::-1] - 1.0, tolerance=0.05)
        if len(xy) >= 4:
            out.append(to_world(xy))
    return out


def doorways(doors: np.ndarray, free: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, float]]:
    """Where a swing is drawn at each doorway (a piece of ``doors``, in any direction), in px (x, y) of the masks:
    (hinge, along the doorway from it, towards the room it opens into (``free`` on that side), width px). The
    hinge is at one end of the doorway on the room's side."""
    out = []
    n, comp = cv2.connectedComponents(doors.view(np.uint8), connectivity=8)
    for i in range(1, n):
        ys, xs = np.nonzero(comp == i)
        p = np.c_[xs, ys].astype(float)
        c = p.mean(0)
        along = np.linalg.svd(p - c, full_matrices=False)[2][0]
        normal = along[::-1] * np.array([-1.0, 1.0])
        width, thick = (np.ptp((p - c) @ v) + 1 for v in (along, normal))
        probe = np.rint(c + normal * (thick / 2 + 3)).astype(int)  # which side is a room's floor
        inside = 0 <= probe[1] < free.shape[0] and 0 <= probe[0] < free.shape[1] and free[probe[1], probe[0]]
        side = normal if inside else -normal
        out.append((c - along * width / 2 + side * thick / 2, along, side, float(width)))
    return out


def _swings(plan: FloorPlan, to_world) -> list[Swing]:
    """A swing per doorway (:func:`doorways`), the leaf open 90 degrees, in metres."""
    out = []
    for hinge, along, side, width in doorways(plan.doors, plan.inside):
        h, end, tip = to_world(np.array([hinge, hinge + along * width, hinge + side * width]))
        angles = [np.degrees(np.arctan2(*(v - h)[::-1])) for v in (end, tip)]
        counter = (end - h)[0] * (tip - h)[1] - (end - h)[1] * (tip - h)[0] > 0
        start, stop = angles if counter else angles[::-1]
        out.append((h, width * plan.resolution, start, stop, tip))
    return out


def _area(ring: np.ndarray) -> float:
    x, y = ring.T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _dxf(convention: str, walls, swings, rooms, path: Path):
    import ezdxf

    doc = ezdxf.new()
    unit = {"aia-m": 1.0, "hatch-mm": 1000.0, "weights-cm": 100.0, "block-rotated": 1.0}[convention]
    if convention == "hatch-mm":
        del doc.header["$INSUNITS"]
    else:
        doc.header["$INSUNITS"] = {1.0: 6, 100.0: 5}[unit]
    layers = {"aia-m": ("A-WALL", "A-DOOR", "A-AREA", "A-AREA-IDEN"),
              "hatch-mm": ("Wände", "Türen", "Räume", "Beschriftung"),
              "weights-cm": ("L1", "L2", None, "L2"), "block-rotated": ("0", "0", None, "0")}[convention]
    if convention == "weights-cm":
        doc.layers.add("L1", lineweight=50)
        doc.layers.add("L2", lineweight=18)
    msp = doc.modelspace()
    space, scale = (doc.blocks.new("PLAN"), 1000.0) if convention == "block-rotated" else (msp, unit)
    wall, door, room, text = ({"layer": name} for name in layers)
    if convention == "hatch-mm":
        hatch = space.add_hatch(dxfattribs=wall)
        for r in walls:
            hatch.paths.add_polyline_path(r * scale, is_closed=True)
    else:
        for r in walls:
            space.add_lwpolyline(r * scale, close=True, dxfattribs=wall)
    for h, radius, start, stop, tip in swings:
        space.add_arc(h * scale, radius * scale, start, stop, dxfattribs=door)
        space.add_line(h * scale, tip * scale, dxfattribs=door)
    for name, outline, middle in rooms:
        if layers[2] is not None:
            space.add_lwpolyline(outline * scale, close=True, dxfattribs=room)
        if convention == "hatch-mm":
            space.add_mtext(name, dxfattribs={**text, "insert": tuple(middle * scale), "char_height": 250})
        else:
            space.add_text(name, dxfattribs={**text, "insert": tuple(middle * scale), "height": 0.25 * scale})
    turn = np.eye(2)
    if convention == "block-rotated":
        msp.add_blockref("PLAN", (0, 0), dxfattribs={"layer": "A-WALL", "xscale": 0.001, "yscale": 0.001,
                                                     "rotation": TURN})
        c, s = np.cos(np.radians(TURN)), np.sin(np.radians(TURN))
        turn = np.array([[c, -s], [s, c]])
    doc.saveas(path)
    return lambda xy: (np.asarray(xy, float) @ turn.T) * unit


def _svg(walls, swings, rooms, path: Path):
    lo, hi = np.vstack(walls).min(0) - SVG_MARGIN, np.vstack(walls).max(0) + SVG_MARGIN
    size = (hi - lo) * 1000.0

    def user(xy):
        xy = np.asarray(xy, float)
        return np.stack([(xy[..., 0] - lo[0]) * 1000.0, (hi[1] - xy[..., 1]) * 1000.0], -1)

    def d(ring):
        return "M " + " L ".join(f"{x:.1f},{y:.1f}" for x, y in user(ring)) + " Z"

    svg = ET.Element("svg", xmlns="http://www.w3.org/2000/svg", width=f"{size[0]:.0f}mm", height=f"{size[1]:.0f}mm",
                     viewBox=f"0 0 {size[0]:.0f} {size[1]:.0f}")
    ET.SubElement(svg, "rect", x="0", y="0", width=f"{size[0]:.0f}", height=f"{size[1]:.0f}", fill="#ffffff")
    ET.SubElement(svg, "path", d=" ".join(d(r) for r in walls), fill="#000000", **{"fill-rule": "evenodd"})
    for h, radius, start, stop, tip in swings:
        a, b = (h + radius * np.array([np.cos(np.radians(t)), np.sin(np.radians(t))]) for t in (start, stop))
        (hx, hy), (ax, ay), (bx, by), (tx, ty) = user(np.array([h, a, b, tip]))
        # counter-clockwise in metres (y up) is clockwise on the page (y down): sweep flag 0; then the leaf
        ET.SubElement(svg, "path", d=f"M {ax:.1f},{ay:.1f} A {radius * 1000:.1f},{radius * 1000:.1f} 0 0 0 {bx:.1f},"
                      f"{by:.1f} M {hx:.1f},{hy:.1f} L {tx:.1f},{ty:.1f}", fill="none", stroke="#000000",
                      **{"stroke-width": "10"})
    for name, _, middle in rooms:
        x, y = user(middle)
        label = ET.SubElement(svg, "text", x=f"{x:.0f}", y=f"{y:.0f}", **{"font-size": "250", "font-family": "Arial"})
        label.text = name
    ET.ElementTree(svg).write(path, encoding="unicode")
    return user
