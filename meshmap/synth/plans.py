"""Floor plans with exact ground truth: wall, door and room rasters.

A :class:`FloorPlan` is a set of rasters over one grid, indexed ``[row, col]``
with row 0 at the top. Its metric frame is the one of :meth:`FloorPlan.layout_map`
(ROS convention, see :mod:`meshmap`): with the default origin a cell ``(row, col)``
spans ``x in [col, col + 1] * res`` and ``y in [H - row - 1, H - row] * res``.

Plans are procedural (:func:`office_plan`, :func:`apartment_plan`) or derived
from any layout map (:func:`plan_from_layout`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from meshmap.fileio import atomic_group, stage, write_image, write_json
from meshmap.layouts.raster import surface_of
from meshmap.occupancy import OccupancyMap

DOOR_WIDTH = (0.8, 1.0)  # m, range of door-opening widths
MARGIN = 1.0  # m of outside drawn around a procedural building


@dataclass
class FloorPlan:
    """Rasters of one floor: walls, door openings and rooms.

    Parameters
    ----------
    walls : (H, W) bool
        Full-height wall cells, drawn with their thickness.
    doors : (H, W) bool
        Door-opening cells: gaps in walls, disjoint from ``walls`` and ``rooms``.
    rooms : (H, W) uint16
        Room id per cell; 0 = none (outside, walls, doors).
    names : dict[int, str]
        Room name per room id; names are unique.
    resolution : float
        Metres per cell.
    origin : (3,) float
        ROS origin of :meth:`layout_map`: metric pose of the lower-left corner
        of the lower-left cell.
    """

    walls: np.ndarray
    doors: np.ndarray
    rooms: np.ndarray
    names: dict[int, str]
    resolution: float = 0.05
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    meta: dict = field(default_factory=dict, compare=False)

    @property
    def shape(self) -> tuple[int, int]:
        return self.walls.shape

    @property
    def inside(self) -> np.ndarray:
        """Cells inside the building that are not wall: rooms and door openings."""
        return (self.rooms > 0) | self.doors

    def layout_map(self) -> OccupancyMap:
        """The plan as a layout, as :func:`meshmap.layouts.read_layout` reads a drawing: the walls' surface
        facing the inside occupied (all a sensor sees of a wall), the inside free, the rest (the walls'
        mass, outside) unknown. ``walls`` keeps the mass."""
        return OccupancyMap.from_masks(surface_of(self.inside), self.inside, self.resolution, origin=tuple(self.origin))

    def room_points(self) -> dict[int, tuple[float, float]]:
        """A point well inside each room, in pixels ``(x, y) = (col, row)``.

        The point is the room cell farthest from the room's border, so it lies
        inside even for non-convex rooms.
        """
        points = {}
        for rid in self.names:
            mask = np.pad(self.rooms == rid, 1).astype(np.uint8)
            if not mask.any():
                continue
            dist = cv2.distanceTransform(mask, cv2.DIST_L2, 5)
            r, c = np.unravel_index(int(np.argmax(dist)), dist.shape)
            points[rid] = (float(c - 1), float(r - 1))
        return points

    def adjacency(self) -> dict[int, set[int]]:
        """Rooms connected through a door opening: ``{room id: {neighbour ids}}``."""
        graph: dict[int, set[int]] = {rid: set() for rid in self.names}
        n, labels = cv2.connectedComponents(self.doors.astype(np.uint8), connectivity=8)
        if n <= 1:
            return graph
        grown = cv2.dilate(labels.astype(np.float32), np.ones((3, 3), np.uint8), iterations=2).astype(np.int32)
        near = (grown > 0) & (self.rooms > 0)
        pairs = np.unique(np.stack([grown[near], self.rooms[near].astype(np.int32)], 1), axis=0)
        for door in np.unique(pairs[:, 0]):
            touched = [int(r) for r in pairs[pairs[:, 0] == door, 1] if int(r) in graph]
            for a in touched:
                graph[a].update(t for t in touched if t != a)
        return graph

    def save(self, directory: str | Path) -> dict[str, Path]:
        """Write ``layout.png`` + ``layout.yaml``, ``rooms.png`` (uint16) and ``names.json``.

        ``names.json`` maps each room name to ``[x, y]``, a point inside the
        room in layout pixels (x = col, y = row).
        """
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        image, yaml_path = self.layout_map().save(directory / "layout.png")
        points = self.room_points()
        names = {self.names[rid]: [x, y] for rid, (x, y) in sorted(points.items())}
        with atomic_group() as staged:
            write_image(stage(staged, directory / "rooms.png"), self.rooms.astype(np.uint16))
            write_json(stage(staged, directory / "names.json"), names)
        return {"layout": image, "yaml": yaml_path, "rooms": directory / "rooms.png",
                "names": directory / "names.json"}


# ---------------------------------------------------------------- drawing
class _Canvas:
    """Rasterise axis-aligned walls given in metres (x right, y up, origin at the lower-left corner)."""

    def __init__(self, width: float, height: float, resolution: float, margin: float = MARGIN):
        self.res = resolution
        self.margin = margin
        self.width, self.height = width, height
        self.h = int(round((height + 2 * margin) / resolution))
        self.w = int(round((width + 2 * margin) / resolution))
        self.walls = np.zeros((self.h, self.w), bool)
        self.doors = np.zeros((self.h, self.w), bool)

    def _span(self, lo: float, hi: float) -> tuple[int, int]:
        return int(round((lo + self.margin) / self.res)), int(round((hi + self.margin) / self.res))

    def _rect(self, x0: float, y0: float, x1: float, y1: float) -> tuple[slice, slice]:
        c0, c1 = self._span(min(x0, x1), max(x0, x1))
        r0, r1 = self._span(min(y0, y1), max(y0, y1))
        return slice(self.h - r1, self.h - r0), slice(c0, c1)

    def wall(self, x0: float, y0: float, x1: float, y1: float, thickness: float) -> None:
        """A wall along an axis-aligned centre line, drawn ``thickness`` wide."""
        t = thickness / 2
        if y0 == y1:
            self.walls[self._rect(min(x0, x1) - t, y0 - t, max(x0, x1) + t, y0 + t)] = True
        else:
            self.walls[self._rect(x0 - t, min(y0, y1) - t, x0 + t, max(y0, y1) + t)] = True

    def outline(self, thickness: float) -> None:
        """The outer walls of the whole width x height rectangle."""
        w, h = self.width, self.height
        self.wall(0, 0, w, 0, thickness), self.wall(0, h, w, h, thickness)
        self.wall(0, 0, 0, h, thickness), self.wall(w, 0, w, h, thickness)

    def door(self, x: float, y: float, horizontal: bool, width: float, thickness: float) -> None:
        """Cut an opening of ``width`` centred at ``(x, y)`` in a wall of ``thickness``."""
        t, d = thickness / 2 + self.res, width / 2
        box = self._rect(x - d, y - t, x + d, y + t) if horizontal else self._rect(x - t, y - d, x + t, y + d)
        self.doors[box] |= self.walls[box]
        self.walls[box] = False

    def plan(self, names_at: list[tuple[str, float, float]], resolution: float, **meta) -> FloorPlan:
        """Label rooms as the free components holding the named seed points ``(name, x, y)``."""
        free = (~self.walls & ~self.doors).astype(np.uint8)
        _, labels = cv2.connectedComponents(free, connectivity=4)
        rooms = np.zeros(labels.shape, np.uint16)
        names = {}
        for rid, (name, x, y) in enumerate(names_at, start=1):
            row, col = self.h - 1 - int((y + self.margin) / self.res), int((x + self.margin) / self.res)
            label = labels[row, col]
            if label == 0 or label == labels[0, 0]:
                raise ValueError(f"room seed {name!r} is not inside a closed room")
            rooms[labels == label] = rid
            names[rid] = name
        return FloorPlan(self.walls, self.doors, rooms, names, resolution, meta=meta)


def _splits(rng: np.random.Generator, length: float, lo: float, hi: float) -> np.ndarray:
    """Cut ``length`` into pieces between ``lo`` and ``hi``; returns the cut positions incl. 0 and length."""
    n = max(1, int(np.round(length / ((lo + hi) / 2))))
    while n > 1 and length / n < lo:
        n -= 1
    widths = rng.uniform(lo, hi, n)
    widths *= length / widths.sum()
    return np.concatenate([[0.0], np.cumsum(widths)])


def _snap(value: float, resolution: float) -> float:
    return float(np.round(value / resolution) * resolution)


def office_plan(seed: int = 0, resolution: float = 0.05, width: float = 20.0, depth: float = 12.0) -> FloorPlan:
    """An office floor: a corridor along the long axis with offices on both sides.

    Parameters
    ----------
    seed : int
        Seed of the layout's random choices (room widths, door positions).
    resolution : float
        Metres per cell.
    width, depth : float
        Outer size of the building in metres (x, y).

    Returns
    -------
    FloorPlan
        Rooms ``corridor``, ``office 1`` ... and one ``meeting room``.
    """
    rng = np.random.default_rng(seed)
    snap = lambda v: _snap(v, resolution)  # noqa: E731
    outer, inner = 0.25, snap(rng.choice([0.10, 0.15]))
    cv = _Canvas(width, depth, resolution)
    cv.outline(outer)
    corridor = rng.uniform(1.8, 2.4)
    y_lo = snap(depth / 2 - corridor / 2 + rng.uniform(-0.5, 0.5))
    y_hi = snap(y_lo + corridor)
    cv.wall(0, y_lo, width, y_lo, inner), cv.wall(0, y_hi, width, y_hi, inner)
    seeds = [("corridor", width / 2, (y_lo + y_hi) / 2)]
    meeting = int(rng.integers(2))  # side that gets the meeting room
    number = 0
    for side, (a, b) in enumerate([(0.0, y_lo), (y_hi, depth)]):
        cuts = [snap(v) for v in _splits(rng, width, 2.6, 4.2)]
        if side == meeting and len(cuts) > 3:  # merge two offices into a meeting room
            k = int(rng.integers(1, len(cuts) - 2))
            del cuts[k + 1]
        for x in cuts[1:-1]:
            cv.wall(x, a, x, b, inner)
        for i, (x0, x1) in enumerate(zip(cuts[:-1], cuts[1:])):
            w = rng.uniform(*DOOR_WIDTH)
            dx = np.clip(rng.uniform(x0 + 0.3 + w / 2, x1 - 0.3 - w / 2), x0 + w / 2 + 0.2, x1 - w / 2 - 0.2)
            cv.door(snap(dx), y_lo if side == 0 else y_hi, True, w, inner)
            big = side == meeting and (x1 - x0) > 5.0
            if not big:
                number += 1
            name = "meeting room" if big else f"office {number}"
            seeds.append((name, (x0 + x1) / 2, (a + b) / 2))
    return cv.plan(seeds, resolution, kind="office", seed=seed)


def apartment_plan(seed: int = 0, resolution: float = 0.05, width: float = 12.0, depth: float = 9.0) -> FloorPlan:
    """A flat: hall, living room, kitchen, two bedrooms and a bathroom.

    Parameters
    ----------
    seed : int
        Seed of the layout's random choices (partition positions, doors).
    resolution : float
        Metres per cell.
    width, depth : float
        Outer size of the flat in metres (x, y).

    Returns
    -------
    FloorPlan
        Rooms ``hall``, ``living room``, ``kitchen``, ``bedroom 1``,
        ``bedroom 2`` and ``bathroom``.
    """
    rng = np.random.default_rng(seed)
    snap = lambda v: _snap(v, resolution)  # noqa: E731
    outer, inner = 0.25, snap(rng.choice([0.10, 0.15]))
    cv = _Canvas(width, depth, resolution)
    cv.outline(outer)
    a = snap(width * rng.uniform(0.33, 0.4))  # bedrooms | hall
    h = snap(a + rng.uniform(1.4, 1.8))  # hall | living + kitchen
    b2 = snap(depth * rng.uniform(0.36, 0.42))  # bedroom 2 | bathroom
    b1 = snap(b2 + rng.uniform(2.0, 2.4))  # bathroom | bedroom 1
    k = snap(depth * rng.uniform(0.55, 0.62))  # living | kitchen
    cv.wall(a, 0, a, depth, inner), cv.wall(h, 0, h, depth, inner)
    cv.wall(0, b2, a, b2, inner), cv.wall(0, b1, a, b1, inner), cv.wall(h, k, width, k, inner)
    door = lambda lo, hi: snap(rng.uniform(lo + 0.7, hi - 0.7))  # noqa: E731
    cv.door(a, door(0, b2), False, rng.uniform(*DOOR_WIDTH), inner)  # bedroom 2
    cv.door(a, door(b2, b1), False, rng.uniform(*DOOR_WIDTH), inner)  # bathroom
    cv.door(a, door(b1, depth), False, rng.uniform(*DOOR_WIDTH), inner)  # bedroom 1
    cv.door(h, door(0, k), False, rng.uniform(*DOOR_WIDTH), inner)  # living room
    cv.door(h, door(k, depth), False, rng.uniform(*DOOR_WIDTH), inner)  # kitchen
    cv.door(door(h, width), k, True, 1.0, inner)  # living room <-> kitchen
    seeds = [("hall", (a + h) / 2, depth / 2), ("living room", (h + width) / 2, k / 2),
             ("kitchen", (h + width) / 2, (k + depth) / 2), ("bedroom 1", a / 2, (b1 + depth) / 2),
             ("bedroom 2", a / 2, b2 / 2), ("bathroom", a / 2, (b2 + b1) / 2)]
    return cv.plan(seeds, resolution, kind="apartment", seed=seed)


def plan_from_layout(layout: OccupancyMap, door_kernel: float = 1.0, min_room_area: float = 0.5) -> FloorPlan:
    """Derive a floor plan from a layout map.

    Parameters
    ----------
    layout : OccupancyMap
        Walls occupied, inside free (e.g. a CAD layout read as a ROS map).
    door_kernel : float
        m, length of the closing that bridges door openings. The closing uses
        a horizontal and a vertical line of this length (a disc would also
        fill every concave room corner), so openings in axis-aligned walls
        narrower than ``door_kernel`` become doors.
    min_room_area : float
        m^2; free components smaller than this are not rooms.

    Returns
    -------
    FloorPlan
        ``walls`` = occupied cells; ``doors`` = free cells the closing of the
        walls adds; ``rooms`` = 4-connected components of the remaining free
        cells, named ``room 1``, ``room 2`` ... by decreasing area.
    """
    walls = layout.occupied
    inside = layout.free
    k = max(3, int(round(layout.metres_to_pixels(door_kernel))) | 1)
    wall8 = np.pad(walls, k).astype(np.uint8)
    closed = np.zeros(wall8.shape, bool)
    for kernel in (np.ones((1, k), np.uint8), np.ones((k, 1), np.uint8)):  # lines: a disc would fill corners
        closed |= cv2.morphologyEx(wall8, cv2.MORPH_CLOSE, kernel) > 0
    doors = closed[k:-k, k:-k] & ~walls & inside
    n, labels, stats, _ = cv2.connectedComponentsWithStats((inside & ~doors).astype(np.uint8), connectivity=4)
    areas = stats[1:, cv2.CC_STAT_AREA] * layout.resolution**2
    order = [i + 1 for i in np.argsort(-areas, kind="stable") if areas[i] >= min_room_area]
    lut = np.zeros(n, np.uint16)
    lut[order] = np.arange(1, len(order) + 1)
    rooms = lut[labels]
    names = {rid: f"room {rid}" for rid in range(1, len(order) + 1)}
    return FloorPlan(walls.copy(), doors, rooms, names, float(layout.resolution), tuple(layout.origin),
                     meta={"kind": "layout"})


def row_office_plan(offices: int = 8, resolution: float = 0.05, office_width: float = 3.0,
                    office_depth: float = 4.0, corridor: float = 2.0) -> FloorPlan:
    """A repetitive floor: a corridor between two rows of identical offices, every door at the same place.

    Any part of one office fits every other office equally well: the test of an aligner
    that must say "ambiguous" rather than pick one.
    """
    width, depth, inner = offices * office_width, 2 * office_depth + corridor, 0.1
    cv = _Canvas(width, depth, resolution)
    cv.outline(0.25)
    y_lo, y_hi = office_depth, office_depth + corridor
    cv.wall(0, y_lo, width, y_lo, inner), cv.wall(0, y_hi, width, y_hi, inner)
    seeds = [("corridor", width / 2, depth / 2)]
    for i in range(offices):
        x0 = i * office_width
        if i:
            cv.wall(x0, 0, x0, y_lo, inner), cv.wall(x0, y_hi, x0, depth, inner)
        for side, (y, mid) in enumerate(((y_lo, y_lo / 2), (y_hi, (y_hi + depth) / 2))):
            cv.door(_snap(x0 + 0.7 * office_width, resolution), y, True, 0.9, inner)
            seeds.append((f"office {2 * i + side + 1}", x0 + office_width / 2, mid))
    return cv.plan(seeds, resolution, kind="office", style="rows")


def mirrored_plan(plan: FloorPlan) -> FloorPlan:
    """The plan's left half and its mirror image: a floor with a mirror symmetry (rooms renumbered)."""
    half = plan.shape[1] // 2
    walls, doors = (np.hstack([m[:, :half], m[:, :half][:, ::-1]]) for m in (plan.walls, plan.doors))
    inside = np.hstack([plan.inside[:, :half], plan.inside[:, :half][:, ::-1]])
    return _rooms_of(walls, doors, inside, plan.resolution, kind=plan.meta.get("kind", "office"), style="mirror")


def pentagon_plan(resolution: float = 0.05, radius: float = 12.0, core: float = 4.5, wall: float = 0.2) -> FloorPlan:
    """A five-fold symmetric floor: a pentagonal ring round a courtyard, cut into five equal wings by radial
    walls and each wing in two by a wall across, all doors at the same places.

    A scan of part of it fits as well 72 degrees round: the aligner must say "ambiguous".
    """
    margin = MARGIN + wall
    n = int(np.ceil(2 * (radius + margin) / resolution))
    c = np.array([n / 2, n / 2])
    corner = lambda r, k: c + r / resolution * np.array([np.cos(np.pi / 2 + 2 * np.pi * k / 5),  # noqa: E731
                                                         -np.sin(np.pi / 2 + 2 * np.pi * k / 5)])
    t = max(1, int(round(wall / resolution)))
    walls, doors, outer, inner = (np.zeros((n, n), np.uint8) for _ in range(4))
    ring = lambda r: np.round([corner(r, k) for k in range(5)]).astype(np.int32)  # noqa: E731
    cv2.fillPoly(outer, [ring(radius)], 1), cv2.fillPoly(inner, [ring(core)], 1)
    cv2.polylines(walls, [ring(radius), ring(core)], True, 1, t)
    mid = (radius + core) / 2
    for k in range(5):
        cv2.line(walls, tuple(np.round(corner(core, k)).astype(int)), tuple(np.round(corner(radius, k)).astype(int)), 1, t)
        a, b = corner(mid, k), corner(mid, k + 1)  # the wall across the wing, at mid-radius
        cv2.line(walls, tuple(np.round(a).astype(int)), tuple(np.round(b).astype(int)), 1, t)
        for p, q, at in ((a, b, 0.3), (corner(core, k), corner(radius, k), 0.3), (corner(core, k), corner(radius, k), 0.8)):
            centre, along = p + at * (q - p), (q - p) / np.linalg.norm(q - p) * 0.45 / resolution
            cv2.line(doors, tuple(np.round(centre - along).astype(int)), tuple(np.round(centre + along).astype(int)), 1, t + 2)
    inside = (outer > 0) & (inner == 0)
    doors = (doors > 0) & (walls > 0) & inside
    walls = (walls > 0) & ~doors
    return _rooms_of(walls, doors, inside | walls, resolution, kind="office", style="pentagon")


def _rooms_of(walls: np.ndarray, doors: np.ndarray, inside: np.ndarray, resolution: float, **meta) -> FloorPlan:
    """A plan whose rooms are the 4-connected free components inside, named ``room 1`` ... by decreasing area."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats((inside & ~walls & ~doors).astype(np.uint8), connectivity=4)
    order = np.argsort(-stats[1:, cv2.CC_STAT_AREA], kind="stable") + 1
    lut = np.zeros(n, np.uint16)
    lut[order] = np.arange(1, len(order) + 1)
    names = {rid: f"room {rid}" for rid in range(1, len(order) + 1)}
    return FloorPlan(walls, doors, lut[labels], names, resolution, meta=meta)
