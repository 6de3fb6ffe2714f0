"""Layouts: floor plans as meshmap reads them, whatever their format.

One reader, :func:`read_layout`, serves align, segment, transfer and label. It returns a
:class:`Layout`: the plan rasterised at ``resolution`` metres per pixel with what the drawing
says about it (walls, inside, outside, openings, room polygons, texts) and the transform from
the drawing's own coordinates to the raster.

Formats (:mod:`meshmap.layouts.raster`, :mod:`~meshmap.layouts.svg`, :mod:`~meshmap.layouts.dxf`):

* ROS map YAML + image: a robot map, read with its own thresholds;
* a bare image (PNG, PGM, JPEG, ...): a drawing: the bright free space is the inside, the
  grey reaching the border the outside, whatever bounds the inside the walls;
* SVG and DXF drawings: rasterised; the blank page around the building is outside.

Coordinates: as everywhere in meshmap, pixel points are ``(x, y) = (col, row)`` with the
origin at the centre of the top-left pixel; ``Layout.map`` gives metres (ROS ``map_server``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from meshmap.errors import MeshmapError
from meshmap.occupancy import OccupancyMap

__all__ = ["Layout", "LayoutOptions", "Room", "add_svg_options", "read_layout", "drawing_resolution", "rooms_mask",
           "options_from_args", "DEFAULT_RESOLUTION"]

DEFAULT_RESOLUTION = 0.02  # m per pixel for rasterised drawings
PIXEL_BUDGET = 5e6  # px: a larger drawing is rasterised coarser when no resolution is given (segmentation time)
COARSEST_RESOLUTION = 0.05  # m per pixel: the coarsest chosen for a large drawing; a 0.8 m door is still 16 px


@dataclass(frozen=True)
class LayoutOptions:
    """How to read a layout; every field has the command line option of the same name."""

    resolution: float | None = None  # m per px: raster of drawings (default DEFAULT_RESOLUTION); bare images need it
    svg_unit: float | None = None  # m per SVG user unit; None: from the drawing (meshmap.layouts.svg), else 0.02
    svg_walls: str | None = None  # regular expression of the SVG wall classes / ids / layers (default: Wall, ...)
    svg_flip_y: bool = False  # turn the SVG picture upside down (the Halmstad SVGs are stored flipped)
    svg_floor: int | None = None  # the storey of a CubiCasa5K SVG of several (1 = the first); None: as shown
    dxf_unit: float | None = None  # m per DXF drawing unit; None: from $INSUNITS
    dxf_layers: str | None = None  # regular expression of the DXF wall layers
    layout_reading: str | None = None  # "ros" or "drawing"; None: ROS for a map YAML, drawing for a bare image


@dataclass
class Room:
    """A room the drawing itself outlines."""

    polygon: np.ndarray  # (N, 2) float, exterior ring in layout px (x, y)
    holes: tuple[np.ndarray, ...] = ()  # interior rings (pillars, courtyards), layout px
    name: str = ""  # "Kitchen"; "" when the drawing names none
    number: str = ""  # "G01-02", "B-204"; "" when none
    kind: str = ""  # the drawing's own class or layer ("Space Kitchen", "ABY_Zone_ZIND")


@dataclass
class Layout:
    """A floor plan read for meshmap.

    Attributes
    ----------
    map : OccupancyMap
        What alignment and segmentation see: occupied = wall surfaces, free = the inside,
        unknown = everything else; its resolution and origin give metres.
    walls : (H, W) bool
        Everything the drawing has as wall, solid wall mass and pillars included.
    inside : (H, W) bool
        Free space inside the building.
    outside : (H, W) bool
        Space outside the building: what is not free and reaches the image border.
    openings : (H, W) bool
        Doors and windows: gaps in the walls, not walls; a door drawn with its swing is its doorway and its
        leaf open (not the arc), which room segmentation closes.
    rooms : list of Room
        Room polygons the drawing carries; empty when it carries none.
    texts : dict
        The drawing's room labels, text -> ``(x, y)`` layout px (the first of equal texts).
    text_anchors : list of (str, (x, y))
        Every text of the drawing in drawing order, repeats included ("MH" in two bedrooms);
        empty when the reader gives only ``texts``.
    drawing_to_pixel : (3, 3) float
        The drawing's own coordinates (its units) to layout px; identity for raster images.
    metres_per_unit : float or None
        Metres per drawing unit (SVG user unit, DXF unit); None for raster images.
    format : str
        ``"ros"``, ``"image"``, ``"svg"`` or ``"dxf"``.
    notes : list of str
        What was assumed while reading, said out loud.
    scale_known : bool
        Whether the raster's size follows from a unit of length of the drawing (a DXF's units, an SVG's
        physical page or centimetres, printed room dimensions, a unit option): a metric scan then fits it
        at its resolutions' ratio. False for raster images and ROS maps, whose resolution may be an
        estimate (the Halmstad layouts, taken as 0.02 m/px, are 0.83 and 1.16 of their scans' scale), and
        for drawings whose scale was assumed.
    """

    map: OccupancyMap
    walls: np.ndarray
    inside: np.ndarray
    outside: np.ndarray
    openings: np.ndarray
    rooms: list[Room] = field(default_factory=list)
    texts: dict[str, tuple[float, float]] = field(default_factory=dict)
    text_anchors: list[tuple[str, tuple[float, float]]] = field(default_factory=list)
    drawing_to_pixel: np.ndarray = field(default_factory=lambda: np.eye(3))
    metres_per_unit: float | None = None
    format: str = "image"
    notes: list[str] = field(default_factory=list)
    scale_known: bool = False

    @property
    def path(self) -> Path | None:
        return self.map.path

    @property
    def resolution(self) -> float:
        return self.map.resolution

    @property
    def shape(self) -> tuple[int, int]:
        return self.map.shape

    def names_rooms(self) -> bool:
        """Whether the drawing may name rooms: a room outline named or numbered, or any text."""
        return bool(self.texts) or any(r.name or r.number for r in self.rooms)

    def summary(self) -> str:
        """One line: what was read."""
        h, w = self.shape
        res = self.resolution
        inside_m2 = float(self.inside.sum()) * res * res
        from meshmap.geometry import bounding_box, skeletonize

        # centre-line cells x cell size, however thick; thinning is local (the image's edge is background), so
        # the walls' box gives the same skeleton without sweeping the empty rest of the image (0.06 s of 1585^2)
        wall_m = float(skeletonize(self.walls[bounding_box(self.walls)]).sum()) * res
        named = sum(1 for r in self.rooms if r.name)
        rooms = f"{len(self.rooms)} rooms from the drawing ({named} named)" if self.rooms else "no room polygons"
        unit = "" if self.metres_per_unit is None else f", {self.metres_per_unit:g} m per unit"
        return (f"{self.format} layout {w}x{h} px at {res:g} m/px{unit}: inside {inside_m2:.1f} m^2, "
                f"walls {wall_m:.1f} m, outside {float(self.outside.mean()) * 100:.0f} % of the image, {rooms}, "
                f"{len(self.texts)} texts" + "".join(f"; {n}" for n in self.notes))


def drawing_resolution(width: float, height: float, given: float | None) -> tuple[float, list[str]]:
    """Metres per pixel to rasterise a ``width`` x ``height`` m drawing at, and a note when it was chosen.

    ``given`` is kept exactly; without it ``DEFAULT_RESOLUTION``, coarser (in steps of 5 mm, up to
    ``COARSEST_RESOLUTION``) when the raster would pass ``PIXEL_BUDGET`` pixels: a 130 m school at
    0.02 m/px is 30 Mpx and minutes of segmentation.
    """
    if given is not None:
        return float(given), []
    needed = float(np.sqrt(width * height / PIXEL_BUDGET))
    if needed <= DEFAULT_RESOLUTION:
        return DEFAULT_RESOLUTION, []
    res = min(COARSEST_RESOLUTION, np.ceil(round(needed / 0.005, 6)) * 0.005)
    return res, [f"{width:.0f} x {height:.0f} m rasterised at {res:g} m/px (not {DEFAULT_RESOLUTION:g}) to stay "
                 f"near {PIXEL_BUDGET / 1e6:g} Mpx; --resolution to choose"]


def rooms_mask(rooms: list[Room], shape: tuple[int, int], holes: bool = False) -> np.ndarray:
    """(H, W) bool: the pixels inside any of the rooms' outlines (sub-pixel, as cv2 fills), their holes cut
    out of each room when ``holes``.

    One fill per room: a single ``cv2.fillPoly`` of several polygons XORs where they overlap, so a room
    drawn inside a larger one would be a hole in it.
    """
    import cv2

    mask = np.zeros(shape, np.uint8)
    for room in rooms:
        rings = (room.polygon, *room.holes) if holes else (room.polygon,)
        cv2.fillPoly(mask, [np.round(np.asarray(p) * 16).astype(np.int32) for p in rings], 1, cv2.LINE_8, shift=4)
    return mask.view(bool)


def add_svg_options(parser) -> None:
    """``--svg-unit``, ``--svg-walls``, ``--svg-flip-y`` and ``--svg-floor`` on an argparse parser (align, segment,
    label)."""
    parser.add_argument("--svg-unit", type=float, metavar="M",
                        help="metres per SVG user unit (default: from the drawing: CubiCasa5K cm, a physical "
                        "width/height, a printed 1:N scale, else 0.02)")
    parser.add_argument("--svg-walls", metavar="REGEX",
                        help="SVG wall shapes: a regular expression their class, id or layer label (or a group's) "
                        "matches whole, case-insensitive (default: Wall, Walls, Mur, Wand, A-WALL...; without any, "
                        "every dark shape)")
    parser.add_argument("--svg-flip-y", action="store_true", help="turn an SVG layout upside down (as the Halmstad SVGs)")
    parser.add_argument("--svg-floor", type=int, metavar="N",
                        help="the storey to read of an SVG drawing several (CubiCasa5K's Floorplan groups, 1 = the "
                        "first; default: the one the drawing shows)")


def add_reading_options(parser) -> None:
    """``--layout-reading``, ``--dxf-unit`` and ``--dxf-layers`` on an argparse parser (align, segment, label)."""
    parser.add_argument("--layout-reading", choices=["ros", "drawing"],
                        help="read a layout image as a robot map (its ROS thresholds) or as a drawing (bright inside, "
                        "the border's grey outside, walls whatever bounds the inside); default: ros for a map YAML, "
                        "drawing for a bare image")
    parser.add_argument("--dxf-unit", type=float, metavar="M",
                        help="metres per DXF drawing unit (default: $INSUNITS, else the unit that makes the "
                        "drawing's size, doors and texts those of a building)")
    parser.add_argument("--dxf-layers", metavar="REGEX",
                        help="DXF wall layers, a regular expression (default: wall and column layer names in several "
                        "languages, else the heaviest line weight, else the colour drawing the most line)")


MAX_EXTENT = 500.0  # m, the largest building a layout may show (the DXF unit guess's bound too)


def options_from_args(args, resolution: float | None = None) -> LayoutOptions:
    """The :class:`LayoutOptions` of the arguments :func:`add_svg_options` and :func:`add_reading_options` added."""
    return LayoutOptions(resolution, svg_unit=args.svg_unit, svg_walls=args.svg_walls, svg_flip_y=args.svg_flip_y,
                         svg_floor=args.svg_floor,
                         dxf_unit=args.dxf_unit, dxf_layers=args.dxf_layers, layout_reading=args.layout_reading)


# plans people have in formats no maintained reader reads, and what to give instead
UNREAD = {".dwg": "a DWG drawing is not read: save it as DXF from the CAD program (or convert it with the ODA "
                  "File Converter) and give the .dxf",
          ".pdf": "a PDF plan is not read: export it as SVG (vector PDFs, e.g. with Inkscape or pdftocairo -svg) "
                  "or as a PNG at a known resolution (pdftoppm -r 254 -png: 0.01 m/px at 1:100) and give that"}


def read_layout(path: str | Path, options: LayoutOptions = LayoutOptions()) -> Layout:
    """Read a floor plan (ROS YAML, image, SVG or DXF) into a :class:`Layout`: from the cache when this plan was
    read so before (:mod:`meshmap.layouts.cache`, the same to the bit), else read and kept there."""
    path = Path(path)
    if options.resolution is not None and not 0 < options.resolution < np.inf:  # NaN too
        raise MeshmapError(path, "the layout resolution must be a positive number of metres per pixel, "
                                 f"got {options.resolution}")
    suffix = path.suffix.lower()
    if suffix in UNREAD:
        raise MeshmapError(path, UNREAD[suffix])
    from meshmap.layouts.cache import Entry

    entry = Entry.of(path, options)
    layout = None if entry is None else entry.load()
    if layout is None:
        layout = _read(path, suffix, options)
        if entry is not None:
            entry.save(layout)
    return layout


def _read(path: Path, suffix: str, options: LayoutOptions) -> Layout:
    """:func:`read_layout` by the plan's format, and the check that it shows a building."""
    if suffix == ".svg":
        from meshmap.layouts.svg import read_svg

        layout = read_svg(path, options)
    elif suffix == ".dxf":
        from meshmap.layouts.dxf import read_dxf_layout

        layout = read_dxf_layout(path, options)
    else:
        from meshmap.layouts.raster import read_raster

        layout = read_raster(path, options)
    rows, cols = np.nonzero(layout.inside.any(axis=1))[0], np.nonzero(layout.inside.any(axis=0))[0]
    if len(rows):  # a wrong resolution makes rooms of hundreds of metres, a useless result
        span = max(rows[-1] - rows[0], cols[-1] - cols[0]) * layout.map.resolution
        if span > MAX_EXTENT:
            raise MeshmapError(path, f"the building's inside spans {span:.0f} m at {layout.map.resolution:g} m per "
                                     "pixel, not a building: check the resolution (or --svg-unit, --dxf-unit)")
    return layout
