"""File-level entry points of ``meshmap segment`` and ``meshmap transfer``: read, compute, write atomically."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions, read_layout
from meshmap.occupancy import OccupancyMap
from meshmap.transfer.geojson import rooms_geojson
from meshmap.transfer.layout_rooms import layout_rooms
from meshmap.transfer.names import name_rooms, read_names
from meshmap.transfer.rooms import (load_rooms_image, preview, read_room_names, room_table, rooms_paths,
                                    save_rooms)
from meshmap.transfer.segment import SegmentConfig
from meshmap.transfer.transfer import TransferConfig, transfer_rooms


@dataclass
class Outcome:
    """What a command wrote and what it has to say."""

    paths: tuple[Path, ...]
    table: list[dict]
    warnings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def summary(self) -> list[str]:
        named = sum(1 for r in self.table if r["name"])
        return [*self.notes, f"{len(self.table)} rooms ({named} named)",
                *(f"wrote {p}" for p in self.paths)]


def segment_file(map_path: str | Path, out: str | Path, resolution: float | None = None,
                 cfg: SegmentConfig = SegmentConfig(), names: str | Path | None = None,
                 labels: str | Path | None = None, layout: LayoutOptions = LayoutOptions()) -> Outcome:
    """Segment a map (or take the user's own label image) and write ROOMS.png, ROOMS.json, ROOMS_preview.png
    and ROOMS.geojson.

    A layout that outlines its rooms (SVG ``Space`` polygons, DXF room zones) gives those rooms; the inside
    they leave is segmented with the openings closed (:func:`~meshmap.transfer.layout_rooms.layout_rooms`).
    Unless ``names`` is given, the drawing's texts name and number the rooms (dimensions, areas, scales and
    level marks name nothing).
    """
    _check_bounds(cfg)
    _check_output(out)
    plan = read_layout(map_path, replace(layout, resolution=resolution) if resolution is not None else layout)
    occ = plan.map
    user = load_rooms_image(labels, occ.shape) if labels is not None else None    # the user's ids are kept
    found = layout_rooms(plan, cfg, user)
    room_names = {**(read_room_names(labels) if labels is not None else {}), **found.names}
    warnings = list(found.warnings)
    if names is not None:  # NAMES.json (or another drawing's texts) over the drawing's own
        given, warnings = name_rooms(found.labels, read_names(names, occ.shape, occ.world_to_pixel))
        room_names.update(given)
    table = room_table(found.labels, occ.resolution, room_names, found.numbers)
    if not table:  # a segmentation without rooms is no result
        raise MeshmapError(map_path, "no rooms: no free space of the layout makes a room of "
                                     f"{cfg.bounds()[0]:g} to {cfg.bounds()[1]:g} m^2 (--min-area, --max-area)")
    outlines = {i: room for i, room in enumerate(plan.rooms, start=1)} if user is None else {}
    meta = {"map": str(map_path), "resolution": occ.resolution,
            "method": "user labels" if labels is not None else cfg.method,
            "rooms_from_drawing": found.from_drawing}
    paths = save_rooms(out, found.labels, table, preview(found.labels, occ.grid, table, plan.openings), meta,
                       rooms_geojson(found.labels, table, plan, outlines))
    return Outcome(paths, table, warnings, [f"read {plan.summary()}", found.summary()])


def transfer_file(alignment_path: str | Path, rooms_path: str | Path, sensor_path: str | Path, out: str | Path,
                  resolution: float | None = None, force: bool = False,
                  cfg: TransferConfig = TransferConfig()) -> Outcome:
    """Transfer a layout's rooms to an aligned sensor map (paper, sec. IV-C) and write them like ``segment``."""
    from meshmap.align import Alignment  # lazily: only this command needs the alignment package

    _check_bounds(cfg.segment)
    alignment = Alignment.load(alignment_path)
    notes = []
    why = alignment.refusal()
    if why:
        if not force:
            raise MeshmapError(alignment_path, f"{why}; transferring through it would mislabel rooms")
        notes.append(f"warning: {why}; transferring anyway (--force)")
    rooms = load_rooms_image(rooms_path, tuple(alignment.dst_shape))
    sensor = OccupancyMap.load(sensor_path, resolution)
    if tuple(sensor.shape) != tuple(alignment.src_shape):
        raise MeshmapError(sensor_path, f"sensor map is {sensor.shape[1]}x{sensor.shape[0]} px but the alignment "
                           f"was made for {alignment.src_shape[1]}x{alignment.src_shape[0]} px")
    made_for = (alignment.inputs.get("sensor") or {}).get("path")
    if made_for and Path(made_for).name != Path(sensor_path).name:
        notes.append(f"warning: the alignment was made for {Path(made_for).name}, not {Path(sensor_path).name}")
    _check_output(out)
    result = transfer_rooms(rooms, sensor.free, sensor.occupied, sensor.resolution,
                            alignment.inverse, alignment.forward, cfg)
    table = room_table(result.labels, sensor.resolution, read_room_names(rooms_path))
    if not table:
        raise MeshmapError(sensor_path, "no layout room landed on the sensor map's free space")
    meta = {"map": str(sensor_path), "resolution": sensor.resolution, "method": "transfer",
            "alignment": str(alignment_path), "layout_rooms": str(rooms_path),
            "transition_points": int(len(result.points)),
            "padded": int((result.radii > 0).sum())}
    paths = save_rooms(out, result.labels, table, preview(result.labels, sensor.grid, table), meta)
    notes.append(f"{len(result.points)} transition points, {int((result.radii > 0).sum())} inside the sensor map")
    return Outcome(paths, table, [], notes)


def _check_output(out: str | Path) -> None:
    png, _, _ = rooms_paths(out)
    if Path(out).is_dir() or png.is_dir():
        raise MeshmapError(out, "is a directory; give the output image's path")
    if Path(out).suffix.lower() not in {".png", ""}:  # not silently ROOMS.png beside a ROOMS.jpg asked for
        raise MeshmapError(out, "the room label image must be a .png (16-bit ids)")


def _check_bounds(cfg: SegmentConfig) -> None:
    lo, hi = cfg.bounds()
    if not 0 <= lo < hi:
        raise MeshmapError(None, f"room-area bounds must satisfy 0 <= --min-area < --max-area, got {lo} and {hi} m^2")
