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

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.geometry import dilate, face_normals
from meshmap.fileio import atomic_group, stage, write_image
from meshmap.gravity import Gravity, GravityConfig, estimate_gravity
from meshmap.mesh_io import load_mesh
from meshmap.occupancy import UNKNOWN, OccupancyMap
from meshmap.raycast import RayCaster
from meshmap.slicing import rasterise_segments, rasterise_triangles, slice_segments, vote
from meshmap.progress import Clock, stage_bar
from meshmap.viewpoints import medial_axis_viewpoints, scanned_floor


MAX_CELLS = 100_000_000  # a 500 x 500 m floor at 0.05 m; beyond that the mesh is likely not in metres


@dataclass(frozen=True)
class ConvertConfig:
    resolution: float = 0.05  # m per cell
    heights: tuple[float, ...] | None = None  # m above floor; None: derived from floor and ceiling
    up: str = "auto"  # "auto" | "x" | "y" | "z"
    n_heights: int = 5  # slices when heights are derived
    clutter_top: float = 1.1  # m, tables, counters and sofas stay below the lowest slice
    lamp_clearance: float = 0.7  # m below the ceiling, hanging lamps stay above the highest slice
    lintel_height: float = 1.95  # m, highest slice stays below door lintels
    default_ceiling: float = 2.6  # m, assumed where no ceiling was scanned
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


@dataclass
class ConvertResult:
    map: OccupancyMap
    gravity: Gravity
    heights: tuple[float, ...]
    viewpoints: np.ndarray  # (N, 2) pixels (x, y)
    n_faces: int
    seconds: dict[str, float]

    def summary(self) -> list[str]:
        up = ", ".join(f"{v:+.3f}" for v in self.gravity.up)
        ceiling = "not scanned" if self.gravity.ceiling is None else f"{self.gravity.ceiling:.2f} m above floor"
        occ, free = int(self.map.occupied.sum()), int(self.map.free.sum())
        area = self.map.resolution ** 2
        return [
            f"mesh: {self.n_faces} faces; up = ({up}); ceiling {ceiling}",
            f"slices at {', '.join(f'{h:.2f}' for h in self.heights)} m; {len(self.viewpoints)} viewpoints",
            f"map: {self.map.shape[1]} x {self.map.shape[0]} cells at {self.map.resolution} m; "
            f"{occ * area:.1f} m^2 occupied, {free * area:.1f} m^2 free",
            f"time: {sum(self.seconds.values()):.1f} s ("
            + ", ".join(f"{k} {v:.1f}" for k, v in self.seconds.items()) + ")",
        ]


def convert(vertices: np.ndarray, faces: np.ndarray, cfg: ConvertConfig = ConvertConfig(),
            progress: Callable[[str], None] | None = None, path=None) -> ConvertResult:
    """Convert a triangle mesh (metres) to an occupancy map."""
    if cfg.resolution <= 0:
        raise MeshmapError(None, f"resolution must be positive, got {cfg.resolution} m")
    if cfg.heights is not None and min(cfg.heights) <= 0:
        raise MeshmapError(None, f"slice heights are metres above the floor and must be positive, got {cfg.heights}")
    step = progress or (lambda _: None)
    clock = Clock()
    step("gravity")
    gravity = estimate_gravity(vertices, faces, cfg.up, cfg.gravity, path=path)
    level = vertices @ gravity.rotation.T
    level[:, 2] -= gravity.floor
    front = gravity.winding * face_normals(level, faces)[0]  # normals towards where each face was seen from
    heights = cfg.heights or slice_heights(gravity.ceiling, cfg)
    frame = _map_frame(level, heights, cfg, path)
    clock("gravity")

    step("slices")
    slices = np.stack([rasterise_segments(slice_segments(level, faces, h), frame.world_to_pixel, frame.shape)
                       for h in heights])
    occupied = vote(slices, cfg.vote_fraction)
    clock("slices")

    step("viewpoints")
    floor = scanned_floor(_upward_cells(level, faces, front, frame, cfg, -0.1, 0.1),
                          round(frame.metres_to_pixels(cfg.floor_close)),
                          round(frame.metres_to_pixels(cfg.min_floor_area ** 0.5) ** 2))
    if not floor.any():
        raise MeshmapError(path, "no floor found at the detected floor height")
    walkable = floor & ~dilate(slices.any(axis=0), round(frame.metres_to_pixels(cfg.clearance)))
    viewpoints = medial_axis_viewpoints(walkable if walkable.any() else floor,
                                        frame.metres_to_pixels(cfg.clearance), frame.metres_to_pixels(cfg.spacing))
    clock("viewpoints")

    step("ray casting")
    seen = free_space(RayCaster(level, faces), front, frame, viewpoints, heights, occupied, cfg)
    seen &= dilate(floor | _upward_cells(level, faces, front, frame, cfg, 0.1, cfg.clutter_top),
                    round(frame.metres_to_pixels(cfg.support_reach)))
    clock("rays")

    frame.grid = OccupancyMap.from_masks(occupied, seen | floor, cfg.resolution).grid
    frame.mesh_to_map = gravity.mesh_to_level
    return ConvertResult(frame, gravity, tuple(heights), viewpoints, len(faces), clock.laps)


def slice_heights(ceiling: float | None, cfg: ConvertConfig = ConvertConfig()) -> tuple[float, ...]:
    """Slice heights between clutter and ceiling, below lintels and lamps."""
    top = min((ceiling or cfg.default_ceiling) - cfg.lamp_clearance, cfg.lintel_height)
    top = max(top, cfg.clutter_top + 0.2)
    return tuple(float(h) for h in np.linspace(cfg.clutter_top, top, cfg.n_heights))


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
    ``normals`` point to the front of each face.
    """
    azimuth = np.linspace(0.0, 2.0 * np.pi, cfg.n_rays, endpoint=False)
    directions = np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros_like(azimuth)], axis=1)
    centres = frame.pixel_to_world(viewpoints)
    n_vp, n_h = len(centres), len(heights)
    origins = np.concatenate([np.repeat(centres, cfg.n_rays, axis=0), np.zeros((n_vp * cfg.n_rays, 1))], axis=1)
    origins = np.tile(origins, (n_h, 1))
    origins[:, 2] = np.repeat(np.asarray(heights, float), n_vp * cfg.n_rays)
    dirs = np.tile(directions, (n_vp * n_h, 1))
    dist, face = caster.first_hits(origins, dirs)
    hit = np.rint(frame.world_to_pixel(origins[:, :2] + np.where(np.isfinite(dist), dist, 0.0)[:, None] * dirs[:, :2]))
    col = np.clip(hit[:, 0].astype(np.int64), 0, frame.shape[1] - 1)
    row = np.clip(hit[:, 1].astype(np.int64), 0, frame.shape[0] - 1)
    confirmed = (dist <= cfg.max_range) & dilate(occupied, 1)[row, col]
    confirmed &= np.einsum("ij,ij->i", normals[face], dirs) < 0  # the front of the face
    wall = np.tile(_first_occupied(occupied, frame, centres, directions, cfg.max_range).ravel(), n_h)
    confirmed &= wall >= dist - 1.5 * cfg.resolution  # no wall crossed on the way, e.g. through a hole
    dist = np.where(confirmed, np.maximum(dist - 0.5 * cfg.resolution, 0.0), 0.0)
    ends = origins[:, :2] + dist[:, None] * dirs[:, :2]
    polygons = np.rint(frame.world_to_pixel(ends) * 16).astype(np.int32).reshape(-1, cfg.n_rays, 1, 2)
    canvas = np.zeros(frame.shape, np.uint8)
    for polygon in polygons:  # one call per polygon: fillPoly XORs overlapping polygons of one call
        cv2.fillPoly(canvas, [polygon], 1, lineType=cv2.LINE_8, shift=4)
    return canvas.astype(bool)


def convert_file(mesh_path: str | Path, out: str | Path, cfg: ConvertConfig = ConvertConfig(),
                 preview: bool = False, progress: bool = True) -> ConvertResult:
    """Read a mesh file, convert it, and write OUT (+ .yaml, + _preview.png) atomically."""
    out = Path(out)
    if out.suffix.lower() not in {".png", ".pgm"}:
        raise MeshmapError(out, "output must end in .png or .pgm")
    with stage_bar(["load", "gravity", "slices", "viewpoints", "ray casting", "write"], progress) as step:
        step("load")
        mesh = load_mesh(mesh_path)
        result = convert(np.asarray(mesh.vertices, float), np.asarray(mesh.faces), cfg, step, path=mesh_path)
        step("write")
        with atomic_group() as staged:
            result.map.save_staged(staged, out)
            if preview:
                write_image(stage(staged, out.with_name(out.stem + "_preview.png")), preview_image(result))
    return result


def preview_image(result: ConvertResult) -> np.ndarray:
    """The map with the viewpoints (the pseudo trajectory) drawn in red."""
    image = result.map.preview()
    image[result.map.grid == UNKNOWN] = (230, 220, 200)
    for x, y in np.rint(result.viewpoints).astype(int):
        cv2.circle(image, (int(x), int(y)), 2, (0, 0, 220), -1)
    return image


def _map_frame(level, heights, cfg: ConvertConfig, path=None) -> OccupancyMap:
    """An all-unknown map covering the scanned floor plus a margin."""
    band = level[(level[:, 2] > -0.1) & (level[:, 2] < max(heights) + 0.1)]
    band = band if len(band) else level
    floor_v = level[np.abs(level[:, 2]) < 0.1]
    floor_v = floor_v if len(floor_v) else band
    lo = np.maximum(floor_v[:, :2].min(axis=0) - 1.0, band[:, :2].min(axis=0)) - cfg.margin
    hi = np.minimum(floor_v[:, :2].max(axis=0) + 1.0, band[:, :2].max(axis=0)) + cfg.margin
    w, h = np.ceil((hi - lo) / cfg.resolution).astype(int)
    if w * h > MAX_CELLS:
        raise MeshmapError(path, f"the scan spans {hi[0] - lo[0]:.0f} x {hi[1] - lo[1]:.0f} m, a map of {w} x {h} "
                           f"cells at {cfg.resolution} m; is the mesh in metres?")
    return OccupancyMap(np.full((h, w), UNKNOWN, np.uint8), cfg.resolution, (float(lo[0]), float(lo[1]), 0.0))


def _upward_cells(level, faces, front, frame: OccupancyMap, cfg: ConvertConfig, bottom: float, top: float) -> np.ndarray:
    """Cells under upward-facing horizontal faces lying between heights ``bottom`` and ``top``."""
    z = level[:, 2][faces]
    keep = (front[:, 2] > np.cos(np.radians(cfg.gravity.horizontal_deg))) & (z.min(axis=1) > bottom) & (z.max(axis=1) < top)
    return rasterise_triangles(level[faces[keep]][:, :, :2], frame.world_to_pixel, frame.shape)


def _first_occupied(occupied: np.ndarray, frame: OccupancyMap, centres: np.ndarray, directions: np.ndarray,
                    max_range: float) -> np.ndarray:
    """Distance from each centre along each 2D direction to the first occupied cell (inf if none).

    Returns (n_centres, n_directions), marched every half cell.
    """
    t = np.arange(1, int(2 * frame.metres_to_pixels(max_range)) + 2, dtype=np.float32) * 0.5  # pixels
    step = np.stack([directions[:, 0], -directions[:, 1]], 1).astype(np.float32)  # rows grow downwards
    padded = np.pad(occupied, 1)  # out-of-map samples land on the empty border
    limit = np.array([occupied.shape[1] + 1, occupied.shape[0] + 1])
    out = np.full((len(centres), len(directions)), np.inf)
    for i, c in enumerate(frame.world_to_pixel(centres)):
        cols = np.clip(np.rint(c[0] + 1 + step[:, :1] * t), 0, limit[0]).astype(np.intp)
        rows = np.clip(np.rint(c[1] + 1 + step[:, 1:] * t), 0, limit[1]).astype(np.intp)
        hit = padded[rows, cols]
        first = hit.argmax(axis=1)
        out[i] = np.where(hit[np.arange(len(first)), first], t[first] * frame.resolution, np.inf)
    return out
