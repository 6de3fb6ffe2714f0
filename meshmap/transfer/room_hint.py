"""Rooms by name: the room a user names as where a scan was made, and the room a layout point lies in.

``--room NAME`` says the scan was made in the layout's room NAME, as the plan prints it: its name
("Kitchen", "Salle TP"), its number ("C012", "Room 101") or both ("C012 Salle TP"), in any letter case
and spacing. The rooms are the layout's as ``meshmap label`` labels with
(:func:`~meshmap.transfer.layout_rooms.layout_rooms`: the drawing's polygons, segmentation for the
rest, names from the drawing's texts and from NAMES.json). The hint is that the scan's middle lands in the
room (``Hints.within``, :meth:`RoomIndex.region`), whatever part of it the scan covers: a placement in the
room next door is no answer to it, and a scan of one end of a corridor is one.

The other way round, :meth:`RoomIndex.at` names the room a placement's middle lands in, so that the
placements an ambiguous answer lists say which room each is (a user knows the room they scanned
better than its coordinates).
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from meshmap.errors import MeshmapError
from meshmap.layouts import Layout
from meshmap.layouts.texts import parse_label
from meshmap.occupancy import OccupancyMap

SLACK = 0.5  # m beyond the room's floor: a scan's middle (of all it explored, floor seen through
# the door too) may lie just outside the room it was made in
LISTED = 12  # rooms named in the one-line error of a name that fits none


def _key(text: str) -> str:
    """A name as compared: compatibility-composed (a CAD tool's decomposed "Ku\u0308che" is "Küche"), any case,
    any spacing."""
    return " ".join(unicodedata.normalize("NFKC", text).casefold().split())


def _natural(text: str) -> list:
    """Sort key putting "office 2" before "office 10"."""
    return [(0, int(t), "") if t.isdigit() else (1, 0, t) for t in re.split(r"(\d+)", text.casefold()) if t]


@dataclass(frozen=True)
class RoomIndex:
    """A layout's room labels (layout px, 0 = none) with their names and numbers."""

    labels: np.ndarray
    names: dict[int, str]
    numbers: dict[int, str]

    def title(self, room: int) -> str:
        """As the plan prints it: number and name ("C012 Salle TP"), either alone, or "" for neither."""
        return " ".join(filter(None, (self.numbers.get(room), self.names.get(room))))

    def find(self, query: str, path: str | Path | None = None) -> int:
        """The one room printed as ``query`` (its name, its number or both, either order); a one-line error
        naming ``path`` when none is, or several are."""
        rooms = sorted(set(self.names) | set(self.numbers))
        if not rooms:
            raise MeshmapError(path, f"--room {query!r}: the layout names no rooms (no room texts or outlines "
                                     "named: give NAMES.json with --names, or --near X Y)")
        q, said = _key(query), parse_label(query)  # "Room 101", "101 Salle TP 71 m²": as a room's text reads
        if not q:
            raise MeshmapError(path, "--room is empty: give the room's name or number as the plan prints it")
        hits = [r for r in rooms if q in {_key(t) for t in (self.names.get(r, ""), self.numbers.get(r, ""),
                                                             self.title(r),
                                                             f"{self.names.get(r, '')} {self.numbers.get(r, '')}")}
                or (said.number and _key(said.number) == _key(self.numbers.get(r, ""))
                    and _key(said.name) in ("", _key(self.names.get(r, ""))))]
        if not hits:
            titles = sorted({self.title(r) for r in rooms}, key=_natural)
            more = f" and {len(titles) - LISTED} more" if len(titles) > LISTED else ""
            raise MeshmapError(path, f"--room {query!r} names no room of the layout; its rooms: "
                                     f"{', '.join(titles[:LISTED])}{more}")
        if len(hits) > 1:
            numbered = len({self.numbers.get(r) for r in hits} - {None, ""}) == len(hits)  # a number tells them apart
            raise MeshmapError(path, f"--room {query!r} names {len(hits)} rooms of the layout ("
                                     + ", ".join(self.title(r) for r in hits[:LISTED])
                                     + ("): give its number, or --near X Y" if numbered else
                                        "), which the plan does not tell apart: give --near X Y"))
        return hits[0]

    def region(self, room: int, layout: OccupancyMap) -> np.ndarray:
        """Where the middle of a scan made in ``room`` may land (``Hints.within``): its floor and ``SLACK``
        beyond, layout px (the pixels :meth:`at` names it by)."""
        return ndimage.distance_transform_edt(self.labels != room) <= SLACK / layout.resolution

    def at(self, layout: OccupancyMap, x: float, y: float) -> str | None:
        """The title of the room the layout point (metres) lies in, or on a wall or in a doorway the nearest room
        within ``SLACK`` (where ``--room`` of that name takes a scan's middle), or None (none, or one unnamed)."""
        col, row = np.rint(layout.world_to_pixel(np.array([x, y], float))).astype(int)
        reach = SLACK / layout.resolution
        r0, c0, span = max(row - int(reach), 0), max(col - int(reach), 0), int(reach) + 1
        window = self.labels[r0:max(row + span, 0), c0:max(col + span, 0)]
        rows, cols = np.nonzero(window)
        distance = np.hypot(rows + r0 - row, cols + c0 - col)
        if not len(distance) or distance.min() > reach:
            return None
        k = int(np.argmin(distance))
        return self.title(int(window[rows[k], cols[k]])) or None


def named_rooms(plan: Layout, names_path: str | Path | None = None, segment=None, user: np.ndarray | None = None,
                user_names: dict[int, str] | None = None):
    """The layout's rooms as ``meshmap label`` finds and names them: its
    :class:`~meshmap.transfer.layout_rooms.LayoutRooms` (``user``, the user's own room image, or the drawing's
    polygons and ``segment``, default ``LABELLING``, for the rest), their :class:`RoomIndex` (names from
    ``user_names``, the drawing's texts and, over them, NAMES.json at ``names_path``) and the warnings of both."""
    from meshmap.transfer.layout_rooms import LABELLING, layout_rooms
    from meshmap.transfer.names import name_rooms, read_names

    found = layout_rooms(plan, segment or LABELLING, user)
    names, warnings = {**(user_names or {}), **found.names}, list(found.warnings)
    if names_path is not None:
        given, unplaced = name_rooms(found.labels, read_names(names_path, plan.shape, plan.map.world_to_pixel))
        names.update(given)
        warnings += unplaced
    return found, RoomIndex(found.labels, names, dict(found.numbers)), warnings


def room_index(plan: Layout, names_path: str | Path | None = None) -> RoomIndex:
    """The layout's rooms by name, as ``meshmap label`` finds and names them (:func:`named_rooms`)."""
    return named_rooms(plan, names_path)[1]
