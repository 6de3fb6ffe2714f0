"""DXF CAD drawings rasterised into occupancy maps (ezdxf).

Walls are the LINE, LWPOLYLINE, POLYLINE, ARC, CIRCLE, ELLIPSE and SPLINE entities of
the model space (block references expanded) on the wall layers: layers whose name
matches ``layers`` (a regular expression, case-insensitive; default: names containing
"wall", "mur" or "wand"; if no layer matches the default, every layer). Curves are
flattened to within a tenth of a pixel. Lengths come from the header's $INSUNITS; a
drawing without units needs ``unit`` (metres per drawing unit). The raster covers the
walls' extent plus ``margin``; inside that extent cells are free, the margin unknown,
and the map's ROS origin is set so that ``pixel_to_world`` gives drawing coordinates in
metres.
"""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.layouts import DEFAULT_RESOLUTION, Layout, LayoutOptions
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

DEFAULT_LAYERS = r"wall|mur|wand"
WALL_WIDTH = 0.05  # m, drawn width of a wall line
MARGIN = 1.0  # m around the walls
# $INSUNITS code -> metres (AutoCAD's table; 0 = unitless)
UNITS = {1: 0.0254, 2: 0.3048, 3: 1609.344, 4: 0.001, 5: 0.01, 6: 1.0, 7: 1000.0, 8: 2.54e-8, 9: 2.54e-5,
         10: 0.9144, 11: 1e-10, 12: 1e-9, 13: 1e-6, 14: 0.1, 15: 10.0, 16: 100.0, 17: 1e9, 18: 1.495978707e11,
         19: 9.4607e15, 20: 3.0857e16, 21: 0.3048006096, 22: 0.0254000508, 23: 0.9144018288, 24: 1609.347219}
ENTITIES = {"LINE", "LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE"}


def read_dxf_layout(path: Path, options: LayoutOptions) -> Layout:
    """A DXF floor plan as a layout: the wall layers drawn, the margin outside, TEXT/MTEXT labels."""
    from meshmap.layouts.raster import layout_from_map
    from meshmap.transfer.names import dxf_labels

    res = DEFAULT_RESOLUTION if options.resolution is None else options.resolution
    m = rasterise_dxf(path, res, layers=options.dxf_layers, unit=options.dxf_unit)
    texts = dxf_labels(path, m.world_to_pixel, options.dxf_unit)
    _, scale = read_dxf(path, options.dxf_unit)
    return layout_from_map(m, "dxf", page_is_outside=True, texts=texts, metres_per_unit=scale)


def rasterise_dxf(path: str | Path, resolution: float, layers: str | None = None,
                  unit: float | None = None) -> OccupancyMap:
    """An occupancy map of the drawing's walls at ``resolution`` m/px."""
    from ezdxf import path as dxfpath

    path = Path(path)
    doc, scale = read_dxf(path, unit)
    pattern = re.compile(layers or DEFAULT_LAYERS, re.IGNORECASE)
    entities = list(_flatten(doc.modelspace()))
    walls = [e for e in entities if pattern.search(e.dxf.layer)]
    if not walls and layers is None:
        walls = entities
    tol = 0.1 * resolution / scale
    polylines = []
    for e in walls:
        try:
            pts = np.array([(v.x, v.y) for v in dxfpath.make_path(e).flattening(tol)], float)
        except (TypeError, ValueError):
            continue
        if len(pts) >= 2:
            polylines.append(pts * scale)
    if not polylines:
        raise MeshmapError(path, f"no wall lines on layers matching {pattern.pattern!r}")
    allpts = np.vstack(polylines)
    lo, hi = allpts.min(0) - MARGIN, allpts.max(0) + MARGIN
    w, h = (int(np.ceil(v)) for v in (hi - lo) / resolution)
    if max(w, h) > 20000:
        raise MeshmapError(path, f"rasterising {hi[0] - lo[0]:.1f} x {hi[1] - lo[1]:.1f} m at {resolution} m/px "
                                 f"gives {w}x{h} px")
    grid = np.full((h, w), UNKNOWN, np.uint8)
    m = int(round(MARGIN / resolution))
    grid[m:h - m, m:w - m] = FREE
    width = max(1, int(round(WALL_WIDTH / resolution)))
    for pts in polylines:
        px = np.c_[(pts[:, 0] - lo[0]) / resolution - 0.5, h - 0.5 - (pts[:, 1] - lo[1]) / resolution]
        cv2.polylines(grid, [np.round(px * 16).astype(np.int32)], False, OCCUPIED, width, cv2.LINE_8, shift=4)
    return OccupancyMap(grid, float(resolution), origin=(float(lo[0]), float(lo[1]), 0.0), path=path)


def read_dxf(path: str | Path, unit: float | None = None):
    """The ezdxf document and its metres per drawing unit ($INSUNITS, or ``unit`` when given)."""
    import ezdxf

    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    try:
        doc = ezdxf.readfile(str(path))
    except (IOError, ezdxf.DXFError) as exc:
        raise MeshmapError(path, f"not a readable DXF ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    scale = unit if unit is not None else UNITS.get(int(doc.header.get("$INSUNITS", 0)))
    if scale is None:
        raise MeshmapError(path, "the drawing has no units ($INSUNITS); give metres per drawing unit")
    return doc, scale


def _flatten(space):
    """Entities of a layout with block references expanded (recursively)."""
    for e in space:
        if e.dxftype() == "INSERT":
            yield from _flatten(e.virtual_entities())
        elif e.dxftype() in ENTITIES:
            yield e
