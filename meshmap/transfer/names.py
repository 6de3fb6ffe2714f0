"""Room names: points in the layout that name the room they fall in.

Names come from a JSON file or from the ``<text>`` labels of an SVG layout:

* ``{"Kitchen": [x, y]}``: a point in pixels, ``(x, y) = (col, row)``;
* ``{"Kitchen": {"xy": [x, y], "units": "m"}}``: a point in metric map
  coordinates, converted with the map's origin and resolution
  (``"units": "px"`` is the same as the bare list);
* an SVG: every ``<text>`` element's anchor ``(x, y)`` (or its first
  ``<tspan>``'s), through every transform, as :mod:`meshmap.layouts.svg`
  reads them (svgelements), into the pixels of
  :func:`meshmap.layouts.svg.rasterise_svg` (``unit / resolution`` pixels per
  user unit, from the viewBox's corner), so names land where the walls are.

:func:`name_rooms` assigns them to the rooms of a label image; a name outside
every room, or a second name for a room, is a warning, not an error.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Callable

import numpy as np

from meshmap.errors import MeshmapError
from meshmap.fileio import read_json

Points = dict[str, tuple[float, float]]
SVG_UNIT = 0.02  # m per SVG user unit: the fallback of a drawing that says nothing (meshmap.layouts.svg)


def read_names(path: str | Path, shape: tuple[int, int] | None = None,
               world_to_pixel: Callable[[np.ndarray], np.ndarray] | None = None, resolution: float | None = None,
               svg_unit: float = SVG_UNIT, svg_flip_y: bool = False, dxf_unit: float | None = None) -> Points:
    """Read room names from NAMES.json, an SVG layout's <text> or a DXF drawing's TEXT/MTEXT; points in pixels.

    Parameters
    ----------
    path : path
        ``.json`` (see module docstring), ``.svg`` or ``.dxf``.
    shape : (H, W), optional
        Size of the raster the SVG was rendered to; scales the viewBox only
        when ``resolution`` is not given (then up to a pixel off at the far
        edge, the raster's size being rounded up).
    world_to_pixel : callable, optional
        Metric map coordinates to pixels (``OccupancyMap.world_to_pixel``);
        needed for points given in metres.
    resolution, svg_unit, svg_flip_y : optional
        How the SVG was rasterised (m/px, m per user unit, flipped), as
        :func:`meshmap.layouts.read_layout` was called.
    """
    path = Path(path)
    if path.suffix.lower() == ".svg":
        if not path.is_file():
            raise MeshmapError(path, "no such file")
        return svg_labels(path.read_text(errors="replace"), resolution, svg_unit, svg_flip_y, shape=shape, source=path)
    if path.suffix.lower() == ".dxf":
        if world_to_pixel is None:
            raise MeshmapError(path, "DXF room names need the map the drawing was rasterised to")
        from meshmap.layouts.dxf import dxf_labels

        return dxf_labels(path, world_to_pixel, dxf_unit)
    return parse_names(read_json(path), world_to_pixel, source=path)


def parse_names(data: object, world_to_pixel: Callable[[np.ndarray], np.ndarray] | None = None,
                source: str | Path | None = None) -> Points:
    """Validate a names mapping and convert every point to pixels."""
    if not isinstance(data, dict):
        raise MeshmapError(source, 'names must be a JSON object {"Name": [x, y], ...}')
    out: Points = {}
    for name, value in data.items():
        units = "px"
        if isinstance(value, dict):
            units = str(value.get("units", "px")).lower()
            value = value.get("xy")
        try:
            xy = np.asarray(value, float).reshape(2)
        except (TypeError, ValueError):
            raise MeshmapError(source, f"room {name!r}: expected [x, y] or {{\"xy\": [x, y], \"units\": \"m\"}}, "
                               f"got {value!r}") from None
        if not np.all(np.isfinite(xy)):
            raise MeshmapError(source, f"room {name!r}: point {value!r} is not finite")
        if units in {"m", "metre", "metres", "meter", "meters"}:
            if world_to_pixel is None:
                raise MeshmapError(source, f"room {name!r}: a point in metres needs the map's origin and resolution")
            xy = np.asarray(world_to_pixel(xy), float).reshape(2)
        elif units not in {"px", "pixel", "pixels"}:
            raise MeshmapError(source, f"room {name!r}: units must be 'px' or 'm', got {units!r}")
        out[str(name)] = (float(xy[0]), float(xy[1]))
    return out


def svg_labels(svg: str, resolution: float | None = None, unit: float | None = SVG_UNIT, flip_y: bool = False,
               shape: tuple[int, int] | None = None, source: str | Path | None = None) -> Points:
    """The ``<text>`` labels of an SVG and their anchor points in raster pixels.

    Parameters
    ----------
    svg : str
        The SVG document.
    resolution, unit, flip_y : optional
        The raster of ``rasterise_svg(svg, resolution, unit, flip_y)``:
        ``unit / resolution`` pixels per user unit from the viewBox's corner
        (``unit`` None: as :mod:`meshmap.layouts.svg` reads it from the drawing).
    shape : (H, W), optional
        Without ``resolution``: the raster's size, the viewBox scaled to it.
        Without either, points are in user units from the viewBox's corner.
    """
    from meshmap.layouts.svg import parse_svg, svg_unit

    drawing = parse_svg(io.StringIO(svg), name=source)
    x0, y0, w, h = drawing.viewbox
    if w <= 0 or h <= 0:
        raise MeshmapError(source, f"the SVG's viewBox is {w:g} x {h:g} units")
    if resolution is not None:
        kx = ky = (svg_unit(drawing, unit)[0]) / resolution   # px per user unit
        height = math.ceil(h * ky)                             # the raster's rows, rounded up as rasterise_svg does
    elif shape is not None:
        kx, ky, height = shape[1] / w, shape[0] / h, shape[0]
    else:
        kx, ky, height = 1.0, 1.0, h
    m = np.array([[kx, 0, -x0 * kx], [0, ky, -y0 * ky], [0, 0, 1.0]])
    if flip_y:                                                 # the raster's rows upside down
        m = np.array([[1, 0, 0], [0, -1, height], [0, 0, 1.0]]) @ m
    out: Points = {}
    for text, xy, _ in drawing.texts:
        p = m[:2, :2] @ xy + m[:2, 2]
        out.setdefault(text, (float(p[0]) - 0.5, float(p[1]) - 0.5))  # pixel centres at +0.5
    return out


def name_rooms(labels: np.ndarray, points: Points) -> tuple[dict[int, str], list[str]]:
    """Name each room after the point that falls in it.

    Returns
    -------
    names : dict
        Room id -> name.
    warnings : list of str
        One line per name outside every room (or outside the image) and per
        room given more than one name (the first is kept).
    """
    names: dict[int, str] = {}
    warnings: list[str] = []
    h, w = labels.shape
    for name, (x, y) in points.items():
        col, row = int(round(x)), int(round(y))
        room = int(labels[row, col]) if 0 <= row < h and 0 <= col < w else 0
        if room == 0:
            warnings.append(f"name {name!r} at ({x:.1f}, {y:.1f}) px is outside every room; ignored")
        elif room in names:
            warnings.append(f"room {room} is named both {names[room]!r} and {name!r}; keeping {names[room]!r}")
        else:
            names[room] = name
    return names, warnings
