"""File-level entry points of ``meshmap segment`` and ``meshmap transfer``: read, compute, write atomically."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions, read_layout
from meshmap.occupancy import OccupancyMap
from meshmap.transfer.names import name_rooms, read_names
from meshmap.transfer.rooms import (load_rooms_image, preview, read_room_names, room_table, rooms_paths,
                                    save_rooms)
from meshmap.transfer.segment import SegmentConfig, segment_rooms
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
                 labels: str | Path | None = None) -> Outcome:
    """Segment a map (or take the user's own label image) and write ROOMS.png, ROOMS.json, ROOMS_preview.png.

    An SVG or DXF layout is rasterised (``meshmap.layouts``; the blank page around the
    building is taken as outside) and, unless ``names`` is given, the drawing's text labels
    (SVG ``<text>``, DXF TEXT/MTEXT) name the rooms.
    """
    _check_bounds(cfg)
    plan = read_layout(map_path, LayoutOptions(resolution=resolution))
    occ = plan.map
    _check_output(out)
    if labels is not None:
        rooms = load_rooms_image(labels, occ.shape)                        # the user's ids are kept
    else:
        rooms = segment_rooms(occ.free, occ.resolution, cfg)
    warnings: list[str] = []
    room_names: dict[int, str] = read_room_names(labels) if labels is not None else {}
    points = plan.texts if names is None else read_names(names, occ.shape, occ.world_to_pixel)
    if points:  # NAMES.json, else the drawing's own text labels
        given, warnings = name_rooms(rooms, points)
        room_names.update(given)
    table = room_table(rooms, occ.resolution, room_names)
    meta = {"map": str(map_path), "resolution": occ.resolution,
            "method": "user labels" if labels is not None else cfg.method}
    paths = save_rooms(out, rooms, table, preview(rooms, occ.grid, table), meta)
    return Outcome(paths, table, warnings)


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
    meta = {"map": str(sensor_path), "resolution": sensor.resolution, "method": "transfer",
            "alignment": str(alignment_path), "layout_rooms": str(rooms_path),
            "transition_points": int(len(result.points)),
            "padded": int((result.radii > 0).sum())}
    paths = save_rooms(out, result.labels, table, preview(result.labels, sensor.grid, table), meta)
    notes.append(f"{len(result.points)} transition points, {int((result.radii > 0).sum())} inside the sensor map")
    return Outcome(paths, table, [], notes)


def _check_output(out: str | Path) -> None:
    png, _, _ = rooms_paths(out)
    if png.is_dir():
        raise MeshmapError(out, "is a directory; give the output image's path")


def _check_bounds(cfg: SegmentConfig) -> None:
    lo, hi = cfg.bounds()
    if not 0 <= lo < hi:
        raise MeshmapError(None, f"room-area bounds must satisfy 0 <= --min-area < --max-area, got {lo} and {hi} m^2")
