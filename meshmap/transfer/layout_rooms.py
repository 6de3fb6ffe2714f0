"""The rooms of a layout: the drawing's own room polygons first, segmentation for what they leave.

A plan that outlines its rooms (CubiCasa5K ``Space`` polygons, DXF room zones) is not
segmented: each polygon is a room, grown over the strip of floor between its outline and
the walls (``GROW``). Segmentation (:func:`~meshmap.transfer.segment.segment_rooms`) runs on
the inside the polygons leave, with the openings closed, so a door is where two rooms meet,
not a room of its own. Names and numbers come from the drawing's room polygons and from its
texts (:mod:`meshmap.layouts.texts`: dimensions, areas, scales and level marks name nothing).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from shapely import Polygon

from meshmap.layouts import Layout, rooms_mask
from meshmap.layouts.texts import parse_label, room_label
from meshmap.transfer.segment import SegmentConfig, segment_rooms, wavefront_fill

GROW = 0.3  # m, how far a drawn room reaches over unlabelled floor towards its walls
# how ``meshmap label`` segments: the distance variant, as Bormann's morphological rule records any connected
# free space under the upper area bound as one room, and a hall with the bedroom behind it is often under it
# (benchmarks/label.py --segment: 2 of 20 generated plans merged, none with the distance variant)
LABELLING = SegmentConfig(method="distance")


@dataclass
class LayoutRooms:
    """Room labels of a layout and what names them."""

    labels: np.ndarray  # (H, W) uint16, 0 = no room
    names: dict[int, str] = field(default_factory=dict)  # room id -> name
    numbers: dict[int, str] = field(default_factory=dict)  # room id -> room number
    from_drawing: int = 0  # rooms from the drawing's polygons: id i is Layout.rooms[i - 1]; segmented ids follow
    warnings: list[str] = field(default_factory=list)

    def summary(self) -> str:
        n = len(np.unique(self.labels[self.labels > 0]))
        return (f"rooms: {self.from_drawing} from the drawing, {n - self.from_drawing} segmented; "
                f"{len(self.names)} named, {len(self.numbers)} numbered")


def layout_rooms(plan: Layout, cfg: SegmentConfig = SegmentConfig(), labels: np.ndarray | None = None) -> LayoutRooms:
    """Rooms of a layout: the drawing's polygons, segmentation of the rest, names from the drawing.

    Parameters
    ----------
    plan : Layout
        The layout read by :func:`meshmap.layouts.read_layout`.
    cfg : SegmentConfig
        How to segment the inside the drawing's rooms leave.
    labels : (H, W) int, optional
        The user's own room labels: kept as they are, only named.
    """
    res = plan.resolution
    if labels is not None:
        out = LayoutRooms(np.asarray(labels, np.uint16))
    else:
        drawn = drawn_rooms(plan, GROW / res)
        left = plan.inside & (drawn == 0)  # what the drawing's rooms leave
        # segmented with the doors drawn (a DXF's swings and leaves, an SVG's doors) standing in their doorways,
        # then grown over them: a room ends at its door, not at its narrowest place
        segmented = segment_rooms(left & ~plan.openings, res, cfg)
        if (left & plan.openings).any():
            segmented = wavefront_fill(segmented, left)
        n = len(plan.rooms)
        out = LayoutRooms(np.where(segmented > 0, segmented.astype(np.int64) + n, drawn).astype(np.uint16),
                          from_drawing=len(np.unique(drawn[drawn > 0])))
        for i, room in enumerate(plan.rooms, start=1):
            if room.name:
                out.names[i] = room.name
            if room.number:
                out.numbers[i] = room.number
    _name_from_texts(out, plan)
    return out


def drawn_rooms(plan: Layout, grow: float) -> np.ndarray:
    """The drawing's room polygons as labels 1..N (Layout.rooms order) on the inside, each grown by ``grow`` px
    (4-connected steps) over unlabelled inside floor; a smaller room drawn over a larger one keeps its cells."""
    labels = np.zeros(plan.shape, np.int32)
    order = sorted(range(len(plan.rooms)), key=lambda i: -Polygon(plan.rooms[i].polygon).area)
    for i in order:
        labels[rooms_mask([plan.rooms[i]], plan.shape, holes=True)] = i + 1
    labels[~plan.inside] = 0
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    for _ in range(int(round(grow))):  # over the inside only: a room does not reach through its wall
        free = plan.inside & (labels == 0)
        if not free.any():
            break
        labels = np.where(free, cv2.dilate(labels.astype(np.uint16), cross), labels)
    return labels.astype(np.uint16)


def _name_from_texts(rooms: LayoutRooms, plan: Layout) -> None:
    """Name and number the rooms the drawing leaves unnamed from the texts inside them (first name, first
    number in drawing order); a name outside every room, or a second name for a room, is a warning."""
    anchors = plan.text_anchors or list(plan.texts.items())
    h, w = rooms.labels.shape
    found: dict[int, list[str]] = {}
    for text, (x, y) in anchors:
        col, row = int(round(x)), int(round(y))
        room = int(rooms.labels[row, col]) if 0 <= row < h and 0 <= col < w else 0
        if room == 0:
            if parse_label(text):
                rooms.warnings.append(f"text {text!r} at ({x:.1f}, {y:.1f}) px is outside every room; ignored")
            continue
        found.setdefault(room, []).append(text)
    for room, texts in found.items():
        label = room_label(texts)
        names = {parse_label(t).name for t in texts} - {""}
        if label.name and room not in rooms.names:
            rooms.names[room] = label.name
            if len(names) > 1:
                rooms.warnings.append(f"room {room} is named {' and '.join(sorted(map(repr, names)))}; "
                                      f"keeping {label.name!r}")
        if label.number and room not in rooms.numbers:
            rooms.numbers[room] = label.number
