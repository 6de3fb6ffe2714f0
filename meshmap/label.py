"""Label every vertex of a scan with its room: convert, align, segment the layout, look up.

The paper (sec. IV-C, Fig. 1) segments the clean layout rather than the noisy
scan and carries the result over through the alignment. Here it goes all the
way to the mesh: each vertex -> sensor map (``mesh_to_map``) -> layout
(forward warp of the alignment) -> the layout room under it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
from scipy import ndimage

from meshmap.align import AlignConfig, Alignment, align
from meshmap.align.hints import ON_HINT, Hints
from meshmap.convert import ConvertConfig, ConvertResult, convert
from meshmap.errors import MeshmapError
from meshmap.geometry import face_normals
from meshmap.gravity import Gravity
from meshmap.layouts import Layout
from meshmap.occupancy import OccupancyMap
from meshmap.transfer.layout_rooms import LABELLING
from meshmap.transfer.rooms import room_colour
from meshmap.transfer.segment import SegmentConfig, segment_rooms

UNLABELLED_COLOUR = (160, 160, 160)
UNLABELLED_NAME = "no room"  # the GLB node and report legend row of vertices in no room


@dataclass(frozen=True)
class LabelConfig:
    convert: ConvertConfig = field(default_factory=ConvertConfig)
    align: AlignConfig = field(default_factory=AlignConfig)
    segment: SegmentConfig = LABELLING  # the layout's rooms where it draws none
    wall_probe: float = 0.2  # m, a wall vertex is looked up this far in front of its surface
    wall_reach: float = 0.5  # m, a point on a wall (or just beyond) takes the nearest room this close


class RefusedAlignment(MeshmapError):
    """The alignment's verdict refused the scan; ``alignment`` says how (fitness, verdict) for a batch's table."""

    def __init__(self, path, problem: str, alignment: Alignment):
        super().__init__(path, problem)
        self.alignment = alignment


@dataclass
class Labelling:
    """Per-vertex rooms of a mesh and how they were found."""

    room_id: np.ndarray  # (V,) int32, 0 = none
    layout_xy: np.ndarray  # (V, 2) layout pixels (x, y)
    rooms: np.ndarray  # (H, W) layout room labels used
    converted: ConvertResult
    alignment: Alignment


def label_vertices(vertices: np.ndarray, faces: np.ndarray, layout: OccupancyMap, rooms: np.ndarray | None = None,
                   cfg: LabelConfig = LabelConfig(), force: bool = False,
                   progress: Callable[[str], None] | None = None, path=None, hints: Hints = Hints(),
                   name_at: Callable[[float, float], str | None] | None = None) -> Labelling:
    """Room id of every vertex (paper, sec. IV-C and Fig. 1, carried on to the mesh).

    Parameters
    ----------
    layout : OccupancyMap
        The floor plan as a map (walls occupied, inside free).
    rooms : (H, W) int, optional
        Room labels on the layout's grid (0 = no room); segmented from the
        layout when not given.
    force : bool
        Label even when the alignment's verdict is "rejected" or "ambiguous" (then with the best placement).
    hints : Hints
        Where the scan is in the layout, if known (``--near`` or ``--room``, ``--rotation``).
    name_at : callable, optional
        The name of the room a layout point (metres) is in, or None: an answer not accepted says which room
        each placement it lists is in (:meth:`meshmap.align.Alignment.name_places`).
    """
    step = progress or (lambda _: None)
    step("convert")
    converted = convert(vertices, faces, cfg.convert, path=path)                         # sensor map + mesh_to_map
    step("align")
    alignment = align(converted.map, layout, cfg.align, hints)                           # similarity + coherent warp
    if name_at is not None and alignment.status != "accepted":
        alignment.name_places(name_at)
    if alignment.refusal() and not force:
        raise RefusedAlignment(path, alignment.refusal(), alignment)
    step("rooms")
    if rooms is None:
        rooms = segment_rooms(layout.free, layout.resolution, cfg.segment)               # segment the layout
    layout_xy = alignment.forward(mesh_to_pixels(converted.map, vertices))               # vertex -> map -> layout
    probe = cfg.wall_probe / converted.scale                                             # metres -> mesh units
    probes = alignment.forward(mesh_to_pixels(converted.map, wall_probes(vertices, faces, converted.gravity, probe)))
    room_id = room_at(rooms, probes, layout.metres_to_pixels(cfg.wall_reach))            # layout room in front
    return Labelling(room_id, layout_xy, rooms, converted, alignment)


def wall_probes(vertices: np.ndarray, faces: np.ndarray, gravity: Gravity, distance: float) -> np.ndarray:
    """Where to look up each vertex's room: ``distance`` (mesh units) in front of wall-like surfaces, else the vertex.

    A wall belongs to the room it faces, and a thin wall's two faces belong to
    two rooms: looking a little in front of the surface keeps the lookup on
    the right side even when the alignment is a few centimetres off. The
    front is where the surface was seen from (``gravity.winding``).
    """
    normals, areas = face_normals(vertices, faces)
    weighted = gravity.winding * normals * areas[:, None]
    vertex_n = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(vertex_n, faces[:, k], weighted)
    up = gravity.up
    horizontal = vertex_n - np.outer(vertex_n @ up, up)
    length = np.linalg.norm(horizontal, axis=1)
    wall = length > 0.8 * np.linalg.norm(vertex_n, axis=1)
    probes = vertices.copy()
    probes[wall] += distance * horizontal[wall] / length[wall, None]
    return probes


def mesh_to_pixels(sensor: OccupancyMap, vertices: np.ndarray) -> np.ndarray:
    """Mesh vertices (mesh units) to sensor-map pixels (x, y) through the map's ``mesh_to_map``."""
    m = sensor.mesh_to_map
    return sensor.world_to_pixel(vertices @ m[:2, :3].T + m[:2, 3])


def room_at(rooms: np.ndarray, xy: np.ndarray, reach_px: float) -> np.ndarray:
    """Room id at pixel points; on walls and doors, the nearest room within ``reach_px``.

    Wall surfaces lie on wall cells, which belong to no room; they take the
    room they bound. Points farther than ``reach_px`` from every room get 0.
    """
    ij = np.rint(xy).astype(np.int64)
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < rooms.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < rooms.shape[0])
    out = np.zeros(len(xy), np.int32)
    if not inside.any():
        return out
    # nearest-room fill, on the part of the layout the points (and their reach) cover
    pad = int(np.ceil(reach_px)) + 1
    c0, r0 = np.maximum(ij[inside].min(axis=0) - pad, 0)
    c1, r1 = np.minimum(ij[inside].max(axis=0) + pad + 1, rooms.shape[::-1])
    crop = rooms[r0:r1, c0:c1]
    distance, (near_r, near_c) = ndimage.distance_transform_edt(crop == 0, return_indices=True)
    filled = np.where(distance <= reach_px, crop[near_r, near_c], 0)
    out[inside] = filled[ij[inside, 1] - r0, ij[inside, 0] - c0]
    return out


def vertex_colours(room_id: np.ndarray) -> np.ndarray:
    """(V, 4) uint8 RGBA: each room in its colour (as in every room picture), no room grey."""
    ids = np.unique(room_id)
    lut = np.zeros((int(ids.max()) + 1, 4), np.uint8)
    lut[:] = (*UNLABELLED_COLOUR, 255)
    for i in ids[ids > 0]:
        lut[i] = (*room_colour(int(i)), 255)
    return lut[room_id]


def labelled_preview(layout: OccupancyMap, labelling: Labelling) -> np.ndarray:
    """Top view of the labelled mesh over the layout: every vertex a dot in its room's colour (BGR)."""
    image = cv2.cvtColor(np.where(layout.occupied, 0, np.where(layout.free, 250, 215)).astype(np.uint8),
                         cv2.COLOR_GRAY2BGR)
    rgba = vertex_colours(labelling.room_id)
    ij = np.rint(labelling.layout_xy).astype(np.int64)
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < image.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < image.shape[0])
    image[ij[ok, 1], ij[ok, 0]] = rgba[ok, 2::-1]
    return image


@dataclass
class LabelOutcome:
    """What ``meshmap label`` wrote and what it has to say."""

    paths: list[Path]
    legend: list[dict]
    summary: dict
    warnings: list[str]

    def lines(self) -> list[str]:
        total = sum(r["vertices"] for r in self.legend) + self.summary["unlabelled_vertices"]
        rows = [f"  {r['id']:>4}  {r['name'] or '-':<20} {r['vertices']:>8} vertices ({100 * r['vertices'] / total:.1f} %)"
                for r in self.legend]
        a = self.summary["alignment"]
        status = a.get("status", "accepted" if a["accepted"] else "rejected")
        return [f"read {self.summary['layout_read']}", self.summary["layout_rooms"],
                f"alignment {status if a['accepted'] else status.upper() + ' (forced)'}"
                f"{' ' + ON_HINT + ';' if a.get('on_hint') else ':'} forward fitness "
                f"{a['fitness_forward']:.3f}, reverse {a['fitness_reverse']:.3f}, scale {a['scale']:.3f}, "
                f"rotation {a['rotation_deg']:.1f} deg",
                f"{len(self.legend)} rooms; {self.summary['unlabelled_vertices']} of {total} vertices in no room",
                *rows, *(f"wrote {p}" for p in self.paths)]


def label_file(mesh_path: str | Path, layout_path: str | Path, out: str | Path, layout_resolution: float | None = None,
               rooms_path: str | Path | None = None, names_path: str | Path | None = None, per_room: bool = False,
               intermediate: bool = False, force: bool = False, cfg: LabelConfig = LabelConfig(),
               progress: bool = True, glb: bool = False, layout_options=None,
               plan: Layout | None = None, near: tuple[float, ...] | None = None,
               rotation: tuple[float, ...] | None = None, room: str | None = None) -> LabelOutcome:
    """Read a mesh and a layout, label every vertex, and write OUT.ply, OUT.json, OUT_preview.png and the
    layout's rooms as OUT.geojson atomically.

    The layout's rooms are the drawing's own room polygons where it has them, segmented elsewhere
    (:func:`meshmap.transfer.layout_rooms.layout_rooms`), unless ``rooms_path`` gives them;
    ``layout_options`` (a :class:`meshmap.layouts.LayoutOptions`) says how to read the layout,
    unless ``plan`` is the layout already read (a batch worker reads each layout once).

    ``intermediate`` also writes the sensor map (OUT_map.png/.yaml), the
    alignment (OUT_alignment.json), its overlay and the layout's rooms;
    ``per_room`` writes OUT_rooms/ROOM.ply, one mesh per room; ``glb`` OUT.glb,
    one node per room (:mod:`meshmap.glb`). OUT.html is the report page. ``near`` (layout
    metres [, radius]) and ``rotation`` (degrees [, tolerance]) narrow the alignment's search, as does ``room``,
    the name of the layout's room the scan was made in (:mod:`meshmap.transfer.room_hint`), instead of ``near``.
    """
    import time

    from meshmap.align.overlay import render_overlay
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.fileio import atomic_group, stage, write_image, write_json
    from meshmap.glb import write_labelled_glb
    from meshmap.mesh_io import load_arrays
    from meshmap.ply import write_labelled_ply
    from meshmap.progress import stage_bar
    from meshmap.report import report_html
    from meshmap.transfer.geojson import rooms_geojson
    from meshmap.transfer.room_hint import named_rooms
    from meshmap.transfer.rooms import load_rooms_image, preview, read_room_names, room_table

    out = Path(out)
    if out.suffix.lower() != ".ply":
        raise MeshmapError(out, "output must end in .ply")
    problem = Hints.problem(near, rotation, room)
    if problem:
        raise MeshmapError(None, problem)
    t0 = time.perf_counter()
    with stage_bar(["load", "convert", "align", "rooms", "write"], progress) as step:
        step("load")
        if plan is None:
            options = layout_options or LayoutOptions()
            plan = read_layout(layout_path, replace(options, resolution=layout_resolution or options.resolution))
        layout = plan.map
        user = None if rooms_path is None else load_rooms_image(rooms_path, layout.shape)
        # the drawing's rooms first, segmentation for the rest; NAMES.json over the drawing's own texts
        found, index, warnings = named_rooms(plan, names_path, cfg.segment, user,
                                             read_room_names(rooms_path) if rooms_path is not None else {})
        names = index.names
        within = None if room is None else index.region(index.find(room, layout_path), layout)
        vertices, faces = load_arrays(mesh_path)
        # a plan in its own units: the mesh, in metres, is at scale 1 to it
        cfg = replace(cfg, align=cfg.align.for_layout(plan.scale_known))
        labelling = label_vertices(vertices, faces, layout, found.labels, cfg, force, step, path=mesh_path,
                                   hints=Hints.from_user(layout, near, rotation, within),
                                   name_at=lambda x, y: index.at(layout, x, y))
        table = room_table(labelling.rooms, layout.resolution, names, found.numbers)
        outlines = {i: room for i, room in enumerate(plan.rooms, start=1)} if user is None else {}
        counts = np.bincount(labelling.room_id, minlength=int(labelling.rooms.max()) + 1)
        legend = [{"id": r["id"], "name": r["name"], "colour": r["colour"], "vertices": int(counts[r["id"]]),
                   "area_m2": r["area_m2"]} for r in table if counts[r["id"]] > 0]
        summary = {
            "mesh": str(mesh_path), "layout": str(layout_path), "vertices": len(vertices), "faces": len(faces),
            "legend": legend, "unlabelled_vertices": int(counts[0]), "layout_read": plan.summary(),
            "layout_rooms": found.summary(),
            "alignment": labelling.alignment.summary(),
            "verdict": labelling.alignment.status, "forced": bool(force),
            "convert": {"up": labelling.converted.gravity.up.round(5).tolist(), "heights": labelling.converted.heights,
                        "ceiling": labelling.converted.gravity.ceiling,
                        "mesh_to_map": labelling.converted.map.mesh_to_map.tolist()},
            "timings": {"convert": labelling.converted.seconds, "align": labelling.alignment.timings},
            "seconds": round(time.perf_counter() - t0, 2),
        }

        step("write")
        colours = vertex_colours(labelling.room_id)
        pictures = {"_preview": labelled_preview(layout, labelling),  # OUT<key>.png, also on the report page
                    "_overlay": render_overlay(labelling.converted.map, plan, labelling.alignment),
                    "_layout_rooms": preview(labelling.rooms, layout.grid, table, plan.openings)}
        page = report_html(vertices, faces, labelling.room_id, summary,
                           {key: cv2.imencode(".png", image)[1].tobytes() for key, image in pictures.items()}, out.name)
        written: list[Path] = []
        with atomic_group() as staged:
            write_labelled_ply(stage(staged, out), vertices, faces, colours, labelling.room_id, labelling.layout_xy,
                               comment=f"meshmap label: room_id 0 = no room; layout_x/y in pixels of {layout_path}")
            write_json(stage(staged, out.with_suffix(".json")), summary)
            write_image(stage(staged, out.with_name(out.stem + "_preview.png")), pictures["_preview"])
            write_json(stage(staged, out.with_suffix(".geojson")), rooms_geojson(labelling.rooms, table, plan, outlines))
            stage(staged, out.with_suffix(".html")).write_text(page, encoding="utf-8")
            if glb:
                write_labelled_glb(stage(staged, out.with_suffix(".glb")), vertices, faces, colours, labelling.room_id,
                                   {0: UNLABELLED_NAME} | {r["id"]: r["name"] for r in legend}, labelling.converted.gravity.up)
            if intermediate:
                labelling.converted.map.save_staged(staged, out.with_name(out.stem + "_map.png"))
                write_json(stage(staged, out.with_name(out.stem + "_alignment.json")), labelling.alignment.to_json())
                for key in ("_overlay", "_layout_rooms"):
                    write_image(stage(staged, out.with_name(out.stem + key + ".png")), pictures[key])
            if per_room:
                face_room = _face_rooms(faces, labelling.room_id)
                for room in legend:
                    sub = faces[face_room == room["id"]]
                    keep, remap = np.unique(sub, return_inverse=True)
                    name = _slug(room["name"] or f"room_{room['id']}")
                    write_labelled_ply(stage(staged, out.with_name(out.stem + "_rooms") / f"{room['id']:03d}_{name}.ply"),
                                       vertices[keep], remap.reshape(-1, 3), colours[keep], labelling.room_id[keep],
                                       labelling.layout_xy[keep])
            written = [final for _, final in staged]
    return LabelOutcome(written, legend, summary, warnings)


def _face_rooms(faces: np.ndarray, room_id: np.ndarray) -> np.ndarray:
    """(F,) the room at least two of a face's vertices are in; -1 when all three differ (no room's face)."""
    a, b, c = room_id[faces].T
    return np.where((a == b) | (a == c), a, np.where(b == c, b, -1))


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name.lower()).strip("_") or "room"
