"""Mesh to 2D occupancy map: gravity, slices, viewpoints, ray casting, vote, write.

The paper (sec. IV, data collection) made its maps from Tango meshes by hand,
choosing ray-casting spots interactively. This pipeline is automatic:

1. gravity: up axis, tilt, floor and ceiling from the mesh (:mod:`meshmap.gravity`);
2. slices at several heights between clutter and ceiling; a cell is occupied
   where most slices cut the mesh (:mod:`meshmap.slicing`);
3. viewpoints along the medial axis of the scanned floor (:mod:`meshmap.viewpoints`);
4. free space: horizontal rays from every viewpoint at every slice height,
   free up to the first surface hit within range (:mod:`meshmap.raycast`);
   rays that hit nothing prove nothing, so space the scan never saw stays unknown,
   and free space stays over what the scan saw from above (floor, furniture tops),
   so rays through doorways and holes do not free rooms the scan never entered;
5. write the map as PNG/PGM + ROS YAML with ``mesh_to_map``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
from scipy import ndimage

from meshmap.errors import MeshmapError
from meshmap.geometry import corner_range, corners, dilate, face_normals, transform
from meshmap.fileio import atomic_group, stage, write_image
from meshmap.gravity import Gravity, GravityConfig, estimate_gravity
from meshmap.mesh_io import load_arrays
from meshmap.occupancy import UNKNOWN, OccupancyMap
from meshmap.raycast import RayCaster
from meshmap.slicing import (WallHeights, rasterise_segments, rasterise_triangles, slice_segments, vote_bands,
                             wall_heights)
from meshmap.units import mesh_scale
from meshmap.progress import Clock, stage_bar
from meshmap.viewpoints import medial_axis_viewpoints, scanned_floor


MAX_CELLS = 100_000_000  # a 500 x 500 m floor at 0.05 m; beyond that the mesh is likely not in metres


@dataclass(frozen=True)
class ConvertConfig:
    resolution: float = 0.05  # m per cell
    heights: tuple[float, ...] | None = None  # m above floor; None: derived from the scan's walls
    up: str = "auto"  # "auto" | "x" | "y" | "z"
    unit: str | float | None = None  # mesh unit: "m", "cm", "mm", "in" or metres per unit; None: m, or a guess
    storey: int | None = None  # which storey of a multi-storey scan; None: all (convert(): the lowest)
    n_heights: int = 5  # slices per band when heights are derived
    clutter_top: float = 1.1  # m, tables, counters and sofas stay below the lowest slice
    lamp_clearance: float = 0.7  # m below the ceiling, hanging lamps stay above the highest slice
    lintel_height: float = 1.95  # m, highest slice stays below door lintels
    default_ceiling: float = 2.6  # m, assumed where no ceiling was scanned
    wall_top_margin: float = 0.1  # m, highest slice at least this far below the top of the scanned wall
    wall_bottom_margin: float = 0.1  # m, lowest slice at least this far above the bottom of the scanned wall
    min_band: float = 0.25  # m, a band lower than this is lowered (towards the clutter) to keep this much wall
    wall_column: float = 0.25  # m, columns of the wall-height histogram
    wall_bin: float = 0.1  # m, height bins of the wall-height histogram
    wall_reach: float = 0.5  # m, a column's wall top is the highest within this reach (holes at the top)
    min_wall_top: float = 1.1  # m, vertical surfaces ending lower are furniture, not walls
    min_wall_length: float = 1.0  # m of occupied cells, fewer is a map without walls (an error)
    max_flipped: float = 0.1  # share of the floor facing down beyond which faces are taken as two-sided
    vote_fraction: float = 0.5  # occupied where at least this share of slices cut
    floor_close: float = 0.15  # m, gaps in the scanned floor closed before finding viewpoints
    min_floor_area: float = 1.0  # m^2, smaller floor islands are strays
    clearance: float = 0.3  # m, viewpoints at least this far from walls and floor edges
    spacing: float = 1.0  # m between viewpoints
    n_rays: int = 720  # azimuths per viewpoint and height
    max_range: float = 8.0  # m, hits farther than this are not trusted (phone depth sensors see ~4 m)
    support_reach: float = 0.3  # m, free space reaches this far beyond surfaces seen from above
    margin: float = 0.5  # m of map around the scanned floor
    gravity: GravityConfig = field(default_factory=GravityConfig)


@dataclass(frozen=True)
class SliceBand:
    """Slice heights (m above the floor) for the cells of one region, and why."""

    heights: tuple[float, ...]
    share: float  # of the scan's wall columns voting with this band
    reason: str

    def describe(self) -> str:
        return (f"slices {min(self.heights):.2f}-{max(self.heights):.2f} m ({len(self.heights)}) over "
                f"{self.share:.0%} of the walls: {self.reason}")


@dataclass
class ConvertResult:
    map: OccupancyMap
    gravity: Gravity
    heights: tuple[float, ...]  # every slice height, all bands
    viewpoints: np.ndarray  # (N, 2) pixels (x, y)
    n_faces: int
    seconds: dict[str, float]
    bands: tuple[SliceBand, ...] = ()
    storey: int = 0
    notes: tuple[str, ...] = ()  # what was guessed or estimated (unit, floor height), said out loud
    scale: float = 1.0  # metres per mesh unit (given with --unit or guessed)

    def summary(self) -> list[str]:
        up = ", ".join(f"{v:+.3f}" for v in self.gravity.up)
        ceiling = "not scanned" if self.gravity.ceiling is None else f"{self.gravity.ceiling:.2f} m above floor"
        occ, free = int(self.map.occupied.sum()), int(self.map.free.sum())
        area = self.map.resolution ** 2
        storeys = (f"; storey {self.storey} of {len(self.gravity.storeys)}, floor at {self.gravity.floor:.2f} m"
                   if len(self.gravity.storeys) > 1 else "")
        return [
            f"mesh: {self.n_faces} faces; up = ({up}); ceiling {ceiling}{storeys}",
            *self.notes,
            *(band.describe() for band in self.bands),
            f"{len(self.heights)} slices at {', '.join(f'{h:.2f}' for h in self.heights)} m; "
            f"{len(self.viewpoints)} viewpoints",
            f"map: {self.map.shape[1]} x {self.map.shape[0]} cells at {self.map.resolution} m; "
            f"{occ * area:.1f} m^2 occupied, {free * area:.1f} m^2 free",
            f"time: {sum(self.seconds.values()):.2f} s ("
            + ", ".join(f"{k} {v:.2f}" for k, v in self.seconds.items()) + ")",
        ]


def convert(vertices: np.ndarray, faces: np.ndarray, cfg: ConvertConfig = ConvertConfig(),
            progress: Callable[[str], None] | None = None, path=None) -> ConvertResult:
    """Convert a triangle mesh to an occupancy map (of storey ``cfg.storey``, the lowest by default)."""
    return convert_storeys(vertices, faces, dataclasses.replace(cfg, storey=cfg.storey or 0), progress, path)[0]


def convert_storeys(vertices: np.ndarray, faces: np.ndarray, cfg: ConvertConfig = ConvertConfig(),
                    progress: Callable[[str], None] | None = None, path=None) -> list[ConvertResult]:
    """Convert a triangle mesh to occupancy maps, one per storey (only ``cfg.storey`` if set)."""
    if not 0 < cfg.resolution < np.inf:  # NaN too
        raise MeshmapError(None, f"resolution must be positive, got {cfg.resolution} m")
    if cfg.heights is not None and not all(0 < h < np.inf for h in cfg.heights):
        raise MeshmapError(None, f"slice heights are metres above the floor and must be positive, got {cfg.heights}")
    step = progress or (lambda _: None)
    clock = Clock()
    step("gravity")
    scale, unit_note = mesh_scale(vertices, cfg.unit, path)                       # before anything costly
    vertices = vertices * scale if scale != 1.0 else vertices
    normals, area = face_normals(vertices, faces)
    gravity = estimate_gravity(vertices, faces, cfg.up, cfg.gravity, path=path, normals=(normals, area))
    level = transform(vertices, gravity.rotation)
    normals = transform(normals, gravity.rotation)
    z_lo, z_hi = corner_range(corners(level[:, 2], faces))
    _check_cells(level[:, :2].min(axis=0), level[:, :2].max(axis=0), cfg.resolution, path)  # before the histograms
    storeys = range(len(gravity.storeys)) if cfg.storey is None else [cfg.storey]
    if cfg.storey is not None and not 0 <= cfg.storey < len(gravity.storeys):
        raise MeshmapError(path, f"no storey {cfg.storey}: the scan has {len(gravity.storeys)} "
                                 f"(floors at {', '.join(f'{f:.2f}' for f, _ in gravity.storeys)} m)")
    clock("gravity")
    results = []
    for k in storeys:
        floor, ceiling = gravity.storeys[k]
        top = gravity.storeys[k + 1][0] - 0.3 if k + 1 < len(gravity.storeys) else np.inf
        inside = (z_hi > floor - 0.3) & (z_lo < top)
        inside = slice(None) if inside.all() else inside  # no copies of a one-storey mesh
        storey = dataclasses.replace(gravity, floor=floor, ceiling=ceiling)
        notes = [unit_note] if unit_note else []
        if gravity.floor_source != "scanned":
            notes.append(f"floor at {floor:.2f} m {gravity.floor_source}")
        storey_level = level.copy()
        storey_level[:, 2] -= floor
        z_range = (z_lo[inside] - floor, z_hi[inside] - floor)  # exactly corner_range(storey_level[:, 2][faces])
        results.append(_convert_storey(storey_level, faces[inside], normals[inside], area[inside], z_range, storey,
                                       cfg, step, clock, path, k, tuple(notes), scale))
        clock = Clock()
    return results


def _convert_storey(level, faces, normals, area, z_range, gravity: Gravity, cfg: ConvertConfig, step, clock, path,
                    storey: int, notes: tuple[str, ...], scale: float) -> ConvertResult:
    """One storey: ``level`` is levelled with z = height above this storey's floor, ``z_range`` of each face."""
    front = gravity.winding * normals                                  # towards where each face was seen from
    flipped = _flipped_share(z_range, front, area, cfg)
    if flipped > cfg.max_flipped:  # normals flip from face to face: which side was seen is unknown
        front = None
        notes += (f"normals: {flipped:.0%} of the floor's faces point down; every face taken as two-sided",)
    walls = wall_heights(level, faces, normals, area, cfg.wall_column, cfg.wall_bin, min_top=cfg.min_wall_top)
    bands, column_band = slice_bands(walls, gravity.ceiling, gravity.floor_source == "scanned", cfg, path)
    heights = sorted({h for band in bands for h in band.heights})
    # the scanned floor's extent, or the ceiling's where no floor was scanned
    seen_at = 0.0 if gravity.floor_source == "scanned" else gravity.ceiling
    frame = _map_frame(level, heights, cfg, path, seen_at)
    region = _cell_regions(walls, column_band, frame)
    clock("gravity")

    step("slices")
    later = np.searchsorted(heights, z_range[0] - 1e-4)  # faces spanning a slice height: the others are not cut
    spans = np.flatnonzero((later < len(heights)) & (np.asarray(heights)[np.minimum(later, len(heights) - 1)]
                                                     <= z_range[1] + 1e-4))
    cut = faces[spans], (z_range[0][spans], z_range[1][spans])
    slices = np.stack([rasterise_segments(slice_segments(level, cut[0], h, cut[1]), frame.world_to_pixel, frame.shape)
                       for h in heights])
    members = [np.searchsorted(heights, band.heights) for band in bands]
    occupied = vote_bands(slices, members, region, cfg.vote_fraction)
    _check_walls(occupied, frame, walls, bands, cfg, path)
    clock("slices")

    step("viewpoints")
    seen_above = _horizontal_cells(level, faces, z_range, front, normals, frame, cfg, -0.1, 0.1, up=True)
    if gravity.floor_source != "scanned":  # no floor: the rooms' extent is what the scan saw overhead
        seen_above |= _horizontal_cells(level, faces, z_range, front, normals, frame, cfg, 1.8, np.inf, up=False)
    floor = scanned_floor(seen_above, round(frame.metres_to_pixels(cfg.floor_close)),
                          round(frame.metres_to_pixels(cfg.min_floor_area ** 0.5) ** 2))
    if not floor.any():
        raise MeshmapError(path, "no floor found at the detected floor height")
    walkable = floor & ~dilate(slices.any(axis=0), round(frame.metres_to_pixels(cfg.clearance)))
    viewpoints = medial_axis_viewpoints(walkable if walkable.any() else floor,
                                        frame.metres_to_pixels(cfg.clearance), frame.metres_to_pixels(cfg.spacing))
    clock("viewpoints")

    step("ray casting")
    # horizontal rays only meet faces spanning their height
    caster, ray_front = RayCaster(level, faces[spans]), None if front is None else front[spans]
    vp_region = region[np.clip(np.rint(viewpoints[:, 1]).astype(int), 0, frame.shape[0] - 1),
                       np.clip(np.rint(viewpoints[:, 0]).astype(int), 0, frame.shape[1] - 1)]
    seen = np.zeros(frame.shape, bool)
    for b, band in enumerate(bands):  # each viewpoint looks at the heights of its region's band
        mine = vp_region == b if len(bands) > 1 else np.ones(len(viewpoints), bool)
        if mine.any():
            seen |= free_space(caster, ray_front, frame, viewpoints[mine], band.heights, occupied, cfg)
    seen &= dilate(floor | _horizontal_cells(level, faces, z_range, front, normals, frame, cfg, 0.1, cfg.clutter_top, up=True),
                   round(frame.metres_to_pixels(cfg.support_reach)))
    clock("rays")

    frame.grid = OccupancyMap.from_masks(occupied, seen | floor, cfg.resolution).grid
    frame.mesh_to_map = gravity.mesh_to_level @ np.diag([scale, scale, scale, 1.0])  # mesh units -> levelled metres
    return ConvertResult(frame, gravity, tuple(heights), viewpoints, len(faces), clock.laps, tuple(bands), storey,
                         notes, scale)


def slice_heights(ceiling: float | None, cfg: ConvertConfig = ConvertConfig()) -> tuple[float, ...]:
    """Slice heights between clutter and ceiling, below lintels and lamps, where walls reach the ceiling."""
    top = min((ceiling or cfg.default_ceiling) - cfg.lamp_clearance, cfg.lintel_height)
    top = max(top, cfg.clutter_top + 0.2)
    return tuple(float(h) for h in np.linspace(cfg.clutter_top, top, cfg.n_heights))


def slice_bands(walls: WallHeights, ceiling: float | None, floor_scanned: bool = True,
                cfg: ConvertConfig = ConvertConfig(), path=None) -> tuple[list[SliceBand], np.ndarray]:
    """The slice band of every wall column: from above the clutter to below the top of its scanned wall.

    Where walls reach the ceiling this is :func:`slice_heights`; where the scan
    stops lower (hand-held scans stop at the height the phone was held) the
    band ends ``wall_top_margin`` below the wall's top, and is lowered towards
    the clutter to keep ``min_band`` of wall. Where the floor was scanned,
    walls stand on it (what is missing lower down was hidden by furniture);
    a scan without a floor begins higher, and the band ``wall_bottom_margin``
    above the median bottom of its walls. Each
    column takes the highest top within ``wall_reach``, so a hole at the top
    of one column does not lower it.

    Returns the distinct bands and, per wall column, the index of its band
    (-1 for no wall). With ``cfg.heights`` every column has that one band.
    """
    if cfg.heights is not None:
        band = SliceBand(tuple(float(h) for h in sorted(cfg.heights)), 1.0, "given (--heights)")
        return [band], np.zeros(walls.top.shape, int)
    if not walls.walls.any():
        if walls.vertical_area < 0.5:
            raise MeshmapError(path, f"no walls: the scan has {walls.vertical_area:.2f} m^2 of vertical surface")
        raise MeshmapError(path, f"no walls: vertical surfaces ({walls.vertical_area:.1f} m^2) end at "
                           f"{walls.vertical_top:.2f} m, none stands {cfg.min_wall_top:.2f} m tall: try --heights "
                           + _suggest_heights(walls.vertical_top))
    near = 2 * round(cfg.wall_reach / walls.column) + 1
    top = np.where(walls.walls, ndimage.maximum_filter(np.nan_to_num(walls.top, nan=-np.inf), size=near), np.nan)
    bottom = 0.0 if floor_scanned else float(np.nanmedian(walls.bottom))
    standard = slice_heights(ceiling, cfg)
    limit = "ceiling" if ceiling is not None else f"assumed ceiling {cfg.default_ceiling:.2f} m"
    hi = np.minimum(np.floor((top - cfg.wall_top_margin) / 0.05 + 1e-6) * 0.05, standard[-1])
    lo = np.maximum(cfg.clutter_top, bottom + cfg.wall_bottom_margin)
    short = hi - lo < cfg.min_band
    lo = np.where(short, np.maximum(hi - cfg.min_band, bottom + cfg.wall_bottom_margin), lo)
    usable = walls.walls & (hi - lo >= cfg.min_band / 2)
    if not usable.any():
        raise MeshmapError(path, f"no walls to slice: walls stand {np.nanmedian(walls.bottom):.2f}-"
                           f"{np.nanmedian(walls.top):.2f} m above the floor: try --heights")
    keys = np.stack([lo, hi], axis=-1)[usable]
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    column_band = np.full(walls.top.shape, -1)
    column_band[usable] = inverse.ravel()
    counts = np.bincount(inverse.ravel(), minlength=len(unique))
    bands = []
    for (b_lo, b_hi), count in zip(unique, counts):
        if b_lo == standard[0] and b_hi == standard[-1]:
            heights, why = standard, (f"walls reach the {limit}; clutter below {cfg.clutter_top:.2f} m, lamps "
                                      f"{cfg.lamp_clearance:.2f} m below the ceiling, door lintels above "
                                      f"{cfg.lintel_height:.2f} m")
        else:
            heights = tuple(float(h) for h in np.linspace(b_lo, b_hi, cfg.n_heights))
            why = []
            if b_hi < standard[-1]:
                why.append(f"walls scanned up to {b_hi + cfg.wall_top_margin:.2f} m")
            if b_lo > cfg.clutter_top:
                why.append(f"walls scanned from {b_lo - cfg.wall_bottom_margin:.2f} m")
            elif b_lo < cfg.clutter_top:
                why.append(f"lowered into the clutter to keep {cfg.min_band:.2f} m of wall")
            why = "; ".join(why)
        bands.append(SliceBand(heights, count / usable.sum(), why))
    order = np.argsort([-b.share for b in bands], kind="stable")
    rank = np.empty(len(order), int)
    rank[order] = np.arange(len(order))
    return [bands[i] for i in order], np.where(column_band >= 0, rank[np.maximum(column_band, 0)], -1)


def _cell_regions(walls: WallHeights, column_band: np.ndarray, frame: OccupancyMap) -> np.ndarray:
    """Band index per map cell: the band of the nearest wall column."""
    if (column_band >= 0).all():
        nearest = column_band
    else:
        rows, cols = ndimage.distance_transform_edt(column_band < 0, return_distances=False, return_indices=True)
        nearest = column_band[rows, cols]
    h, w = frame.shape
    centres = frame.pixel_to_world(np.stack(np.meshgrid(np.arange(w), np.arange(h)), -1).reshape(-1, 2))
    return nearest[walls.index(centres)].reshape(h, w)


def _flipped_share(z_range, front, area, cfg: ConvertConfig) -> float:
    """Share of the floor's area (horizontal faces within 10 cm of it) whose front faces down."""
    floor = ((np.abs(front[:, 2]) > np.cos(np.radians(cfg.gravity.horizontal_deg)))
             & (z_range[0] > -0.1) & (z_range[1] < 0.1))
    total = area[floor].sum()
    return float(area[floor & (front[:, 2] < 0)].sum() / total) if total > 0 else 0.0


def _check_walls(occupied: np.ndarray, frame: OccupancyMap, walls: WallHeights, bands, cfg: ConvertConfig,
                 path) -> None:
    """A map without walls is an error that says what the scan has, not a result."""
    if occupied.sum() * cfg.resolution >= cfg.min_wall_length:
        return
    top = float(np.nanmedian(walls.top)) if walls.walls.any() else walls.vertical_top
    lo, hi = min(min(b.heights) for b in bands), max(max(b.heights) for b in bands)
    found = f"only {occupied.sum() * cfg.resolution:.1f} m" if occupied.any() else "nothing"
    raise MeshmapError(path, f"no walls in the map: walls end at {top:.2f} m; {found} between {lo:.2f} and {hi:.2f} m: "
                       "try --heights " + _suggest_heights(top))


def _suggest_heights(top: float) -> str:
    """Three slice heights below ``top`` for the error messages (0.2 to 0.6 m below it)."""
    return " ".join(f"{h:.1f}" for h in np.round(np.linspace(max(0.3, top - 0.6), max(0.4, top - 0.2), 3), 1))


def free_space(caster: RayCaster, normals: np.ndarray, frame: OccupancyMap, viewpoints: np.ndarray, heights,
               occupied: np.ndarray, cfg: ConvertConfig) -> np.ndarray:
    """Cells seen from the viewpoints: the union of visibility polygons at every height.

    Each polygon joins the first hits of horizontal rays around one viewpoint,
    pulled back by half a cell so the hit surface's own cell is not freed.
    A ray counts only if it ends within ``max_range`` on the front of a face
    next to an ``occupied`` cell and crosses no occupied cell before it.
    Scanned surfaces face the space they were seen from, so a ray that meets
    the back of a face, or slips through a hole in a wall, has left the
    scanned space; one that hits nothing or only a stray fragment proves
    nothing either. Such rays contribute their viewpoint only.
    ``normals`` point to the front of each face; None: faces are two-sided.
    """
    azimuth = np.linspace(0.0, 2.0 * np.pi, cfg.n_rays, endpoint=False)
    directions = np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros_like(azimuth)], axis=1)
    centres = frame.pixel_to_world(viewpoints)
    n_vp, n_h = len(centres), len(heights)
    # rays (height, viewpoint, azimuth): Embree gets float32 copies, the rest broadcasts
    origins = np.empty((n_h, n_vp, cfg.n_rays, 3), np.float32)
    origins[..., :2] = centres[None, :, None]
    origins[..., 2] = np.asarray(heights, float)[:, None, None]
    dirs = np.broadcast_to(directions.astype(np.float32), origins.shape)
    dist, face = caster.first_hits(origins.reshape(-1, 3), dirs.reshape(-1, 3))
    dist = dist.reshape(n_h, n_vp, cfg.n_rays)
    start, heading = centres[None, :, None], directions[:, :2]  # (x, y) of the ray origins and directions

    def along(d: np.ndarray) -> np.ndarray:
        return frame.world_to_pixel(start + d[..., None] * heading)

    hit = np.rint(along(np.where(np.isfinite(dist), dist, 0.0)))
    col = np.clip(hit[..., 0].astype(np.int64), 0, frame.shape[1] - 1)
    row = np.clip(hit[..., 1].astype(np.int64), 0, frame.shape[0] - 1)
    confirmed = (dist <= cfg.max_range) & dilate(occupied, 1)[row, col]
    if normals is not None:
        confirmed &= (np.einsum("ij,ij->i", normals[face], np.tile(directions, (n_vp * n_h, 1))) < 0
                      ).reshape(dist.shape)  # the front of the face
    reach = dist - 1.5 * cfg.resolution  # no wall crossed on the way, e.g. through a hole
    limit = np.where(confirmed, reach, -1.0).max(axis=0)
    confirmed &= _first_occupied(occupied, frame, centres, directions, limit) >= reach
    dist = np.where(confirmed, np.maximum(dist - 0.5 * cfg.resolution, 0.0), 0.0)
    polygons = np.rint(along(dist) * 16).astype(np.int32).reshape(-1, cfg.n_rays, 1, 2)
    canvas = np.zeros(frame.shape, np.uint8)
    for polygon in polygons:  # one call per polygon: fillPoly XORs overlapping polygons of one call
        cv2.fillPoly(canvas, [polygon], 1, lineType=cv2.LINE_8, shift=4)
    return canvas.astype(bool)


def _check_cells(lo: np.ndarray, hi: np.ndarray, resolution: float, path) -> tuple[int, int]:
    """The map's width and height in cells for the extent ``lo``..``hi`` (m); an error beyond ``MAX_CELLS``."""
    w, h = np.ceil((hi - lo) / resolution).astype(int)
    if w * h > MAX_CELLS:
        raise MeshmapError(path, f"the scan spans {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} m, a map of {w} x {h} "
                           f"cells at {resolution} m; is the mesh in metres (--unit) and the resolution right?")
    return int(w), int(h)


def convert_file(mesh_path: str | Path, out: str | Path, cfg: ConvertConfig = ConvertConfig(),
                 preview: bool = False, progress: bool = True) -> list[ConvertResult]:
    """Read a mesh file, convert it, and write OUT (+ .yaml, + _preview.png) atomically.

    A scan of several storeys gives ``OUT_storey0``, ``OUT_storey1``, ... (all
    or none), unless ``cfg.storey`` picks one, which is written as OUT.
    """
    out = Path(out)
    if out.suffix.lower() not in {".png", ".pgm"}:
        raise MeshmapError(out, "output must end in .png or .pgm")
    with stage_bar(["load", "gravity", "slices", "viewpoints", "ray casting", "write"], progress) as step:
        step("load")
        vertices, faces = load_arrays(mesh_path)
        results = convert_storeys(vertices, faces, cfg, step, path=mesh_path)
        step("write")
        with atomic_group() as staged:
            for result in results:
                target = out if len(results) == 1 else out.with_name(f"{out.stem}_storey{result.storey}{out.suffix}")
                if len(result.gravity.storeys) > 1 or result.gravity.floor_source != "scanned":
                    lowest = result.gravity.storeys[0][0]
                    result.map.extra = {"storey": result.storey,
                                        "floor_height": round(result.gravity.floor - lowest, 4),
                                        "floor_source": result.gravity.floor_source}
                result.map.save_staged(staged, target)
                if preview:
                    write_image(stage(staged, target.with_name(target.stem + "_preview.png")), preview_image(result))
    return results


def preview_image(result: ConvertResult) -> np.ndarray:
    """The map with the viewpoints (the pseudo trajectory) drawn in red."""
    image = result.map.preview()
    image[result.map.grid == UNKNOWN] = (230, 220, 200)
    for x, y in np.rint(result.viewpoints).astype(int):
        cv2.circle(image, (int(x), int(y)), 2, (0, 0, 220), -1)
    return image


def _map_frame(level, heights, cfg: ConvertConfig, path=None, seen_at: float | None = 0.0) -> OccupancyMap:
    """An all-unknown map covering the scanned floor (the surface at height ``seen_at``) plus a margin."""
    band = level[(level[:, 2] > -0.1) & (level[:, 2] < max(heights) + 0.1)]
    band = band if len(band) else level
    floor_v = level[np.abs(level[:, 2] - seen_at) < 0.1] if seen_at is not None else band
    floor_v = floor_v if len(floor_v) else band
    lo = np.maximum(floor_v[:, :2].min(axis=0) - 1.0, band[:, :2].min(axis=0)) - cfg.margin
    hi = np.minimum(floor_v[:, :2].max(axis=0) + 1.0, band[:, :2].max(axis=0)) + cfg.margin
    w, h = _check_cells(lo, hi, cfg.resolution, path)
    return OccupancyMap(np.full((h, w), UNKNOWN, np.uint8), cfg.resolution, (float(lo[0]), float(lo[1]), 0.0))


def _horizontal_cells(level, faces, z_range, front, normals, frame: OccupancyMap, cfg: ConvertConfig,
                      bottom: float, top: float, up: bool) -> np.ndarray:
    """Cells under horizontal faces seen from above (``up``) or below, lying between heights ``bottom`` and ``top``.

    ``front`` None: the faces are two-sided (``normals`` either way).
    """
    z_lo, z_hi = z_range
    facing = np.abs(normals[:, 2]) if front is None else front[:, 2] if up else -front[:, 2]
    keep = (facing > np.cos(np.radians(cfg.gravity.horizontal_deg))) & (z_lo > bottom) & (z_hi < top)
    return rasterise_triangles(corners(level[:, :2], faces[keep]), frame.world_to_pixel, frame.shape)


def _first_occupied(occupied: np.ndarray, frame: OccupancyMap, centres: np.ndarray, directions: np.ndarray,
                    limit: np.ndarray) -> np.ndarray:
    """Distance from each centre along each 2D direction to the first occupied cell, if within ``limit``.

    Returns (n_centres, n_directions), marched every half cell; inf where no
    occupied cell lies within ``limit`` (metres, (n_centres, n_directions);
    below 0: not asked). The centres are cell centres (viewpoints), so every
    centre shares one table of cell offsets into a raster padded by the
    range; all rays march together, a block of steps at a time, and stop at
    their first wall or their limit.
    """
    t = np.arange(1, int(2 * frame.metres_to_pixels(max(limit.max(), 0.0))) + 2, dtype=np.float32) * 0.5  # pixels
    step = np.stack([directions[:, 0], -directions[:, 1]], 1).astype(np.float32)  # rows grow downwards
    pad = int(np.ceil(t[-1])) + 1  # out-of-map samples land on the empty border
    padded = np.pad(occupied, pad)
    width = padded.shape[1]
    index = np.int32 if padded.size < 2**31 else np.int64  # half the memory traffic of 64-bit indices
    offsets = (np.floor(step[:, 1:] * t + 0.5).astype(index) * width
               + np.floor(step[:, :1] * t + 0.5).astype(index))  # (directions, steps)
    # half-cell steps sample most cells twice: keep each cell's first sample (a straight ray never comes back)
    cells, t_m = _first_samples(offsets, t * frame.resolution)
    pixels = np.floor(frame.world_to_pixel(centres) + 0.5).astype(index) + pad
    base = pixels[:, 1] * width + pixels[:, 0]
    flat = padded.ravel()
    out = np.full(limit.size, np.inf)
    rays = np.flatnonzero(limit.ravel() >= 0)
    start, heading, reach = base[rays // len(directions)], rays % len(directions), limit.ravel()[rays]
    block = 32  # samples marched at once
    for k in range(0, cells.shape[1], block):
        hit = flat[start[:, None] + cells[heading, k:k + block]]
        met = hit.any(axis=1)
        first = t_m[heading[met], k + hit[met].argmax(axis=1)]
        out[rays[met]] = np.where(first <= reach[met], first, np.inf)  # a wall beyond the limit does not count
        go = ~met & (reach > t_m[heading, min(k + block, cells.shape[1] - 1)])
        rays, start, heading, reach = rays[go], start[go], heading[go], reach[go]
        if len(rays) == 0:
            break
    return out.reshape(limit.shape)


def _first_samples(offsets: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of ``offsets`` (cells sampled at distances ``t``), the first sample of each run of one cell.

    Returns the cells and their distances, rows padded at the end with the
    row's last cell at distance inf (never a ray's first wall: its own run came first).
    """
    keep = np.ones(offsets.shape, bool)
    keep[:, 1:] = offsets[:, 1:] != offsets[:, :-1]
    rows, steps = np.nonzero(keep)
    rank = np.cumsum(keep, axis=1)[rows, steps] - 1
    cells = np.repeat(offsets[:, -1:], rank.max() + 1, axis=1)
    cells[rows, rank] = offsets[rows, steps]
    dist = np.full(cells.shape, np.inf, t.dtype)
    dist[rows, rank] = t[steps]
    return cells, dist
