"""The overlay picture (paper, Fig. 6 style): the layout as read, warped sensor map in colour, motion arrows.

Given a :class:`~meshmap.layouts.Layout`, the layout part shows what was read and a legend band
below the map (``Layout.summary()`` included); given only its OccupancyMap, the map in grey. An
ambiguous or rejected alignment also shows the other placements it lists (its ``alternatives``, or
the placements judged of a refusal): the rim of what the scan explored under each, every placement
numbered at its centre as ``meshmap align`` prints them (and the room it lands in below, where the plan names
it), so that a user sees which to choose with ``--near`` or ``--room``.
"""

from __future__ import annotations

import unicodedata

import cv2
import numpy as np

from meshmap.align.alignment import Alignment
from meshmap.align.similarity import Similarity
from meshmap.occupancy import OccupancyMap

OCCUPIED_BGR = (40, 40, 220)  # sensor walls
FREE_BGR = (200, 235, 200)  # sensor free space, blended half over the layout
ARROW_BGR = (200, 90, 0)  # control point motions of the nonrigid stage
LISTED_BGR = (200, 0, 200)  # the rim of the scan's explored area under the other placements an answer lists
# the layout as read (meshmap.layouts.Layout)
INSIDE_BGR = (245, 245, 245)
UNREAD_BGR = (215, 215, 215)  # neither inside, outside nor wall (enclosed, unreachable space)
OUTSIDE_BGR = (235, 222, 205)  # tinted, with HATCH_BGR hatching every HATCH px
HATCH_BGR = (190, 165, 140)
HATCH = 8
WALL_MASS_BGR = (150, 150, 150)
WALL_SURFACE_BGR = (55, 55, 55)  # the wall surfaces alignment fits to (Layout.map occupied)
OPENING_BGR = (0, 140, 255)
LEGEND = [(INSIDE_BGR, "inside"), (WALL_SURFACE_BGR, "wall surface (fitness)"), (WALL_MASS_BGR, "wall mass"),
          (OUTSIDE_BGR, "outside"), (OPENING_BGR, "opening"), (FREE_BGR, "sensor free"),
          (OCCUPIED_BGR, "sensor wall"), (ARROW_BGR, "control point motion")]
FONT, FONT_SCALE, LINE = cv2.FONT_HERSHEY_SIMPLEX, 0.4, 15  # legend text; LINE px per text line


def render_overlay(sensor: OccupancyMap, layout, alignment: Alignment, step: int = 4) -> np.ndarray:
    """A BGR image in layout pixels (rows ``0..H-1``; a legend band below them when ``layout`` is a Layout).

    ``layout`` is a :class:`~meshmap.layouts.Layout` (what was read is drawn: ``INSIDE_BGR``,
    ``WALL_SURFACE_BGR``, ...) or an OccupancyMap (grey). The inverse warp is evaluated every
    ``step`` px and interpolated.
    """
    plan = None if isinstance(layout, OccupancyMap) else layout
    layout = layout if plan is None else plan.map
    h, w = layout.shape
    canvas = (cv2.cvtColor((layout.grid // 2 + 100).astype(np.uint8), cv2.COLOR_GRAY2BGR) if plan is None
              else layout_picture(plan))
    full = _inverse_map(alignment, h, w, step)
    warped = cv2.remap(sensor.grid, full[..., 0], full[..., 1], cv2.INTER_NEAREST,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=205)
    canvas[warped == 254] = (0.5 * canvas[warped == 254] + 0.5 * np.array(FREE_BGR)).astype(np.uint8)
    canvas[warped == 0] = OCCUPIED_BGR
    start = Similarity(alignment.similarity)(alignment.control_points)
    for (x0, y0), (x1, y1) in zip(start, alignment.destinations):
        cv2.arrowedLine(canvas, (int(round(x0)), int(round(y0))), (int(round(x1)), int(round(y1))), ARROW_BGR,
                        1, cv2.LINE_AA, tipLength=0.3)
        cv2.circle(canvas, (int(round(x1)), int(round(y1))), 2, ARROW_BGR, -1, cv2.LINE_AA)
    listed = _listed(alignment)
    _draw_listed(canvas, sensor, layout, listed)
    if plan is None:
        return canvas
    legend = LEGEND + ([(LISTED_BGR, "other placements listed (numbered as printed)")] if len(listed) > 1 else [])
    return np.vstack([canvas, legend_band(w, plan.summary() + rooms_listed(listed), legend)])


def rooms_listed(listed: list[dict]) -> str:
    """"; placements 1 in office 3, 2 in office 5" of the numbered placements whose middle lies in a named room
    (``Alignment.name_places``), "" for one placement or none named: the picture says which room each number is.
    A name the legend's font cannot draw (no Latin letters or digits) is left out rather than drawn blank."""
    named = [f"{k} in {as_drawn(p['room'])}" for k, p in enumerate(listed, 1) if as_drawn(p.get("room") or "").strip()]
    return f"; placements {', '.join(named)}" if len(listed) > 1 and named else ""


def _listed(alignment: Alignment) -> list[dict]:
    """The placements an answer lists, best (the one drawn in full) first: an ambiguous answer's alternatives,
    a refusal's placements judged, none for an accepted one."""
    if alignment.status == "ambiguous":
        return alignment.alternatives
    return alignment.placements_judged() if alignment.status == "rejected" else []


def _draw_listed(canvas: np.ndarray, sensor: OccupancyMap, layout: OccupancyMap, listed: list[dict]) -> None:
    """The rim of the scan's explored area under each listed placement but the first (drawn in full already),
    then every placement's number at its centre, 1 for the first, as ``meshmap align`` prints them."""
    if len(listed) < 2:
        return
    contours, _ = cv2.findContours((~sensor.unknown).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    rims = [c[:, 0].astype(float) for c in contours]
    for p in listed[1:]:
        S = Similarity(np.asarray(p["similarity"]))
        rims_there = [np.rint(S(rim)).astype(np.int32) for rim in rims]
        cv2.polylines(canvas, rims_there, True, LISTED_BGR, 1, cv2.LINE_8)  # not anti-aliased: one colour, as listed
    for k, p in enumerate(listed, 1):
        x, y = np.rint(layout.world_to_pixel(np.array([[p["x"], p["y"]]], float))[0]).astype(int)
        for colour, thickness in (((255, 255, 255), 4), ((0, 0, 0), 1)):  # a white rim: legible on any colour
            cv2.putText(canvas, str(k), (int(x) - 5, int(y) + 6), FONT, 0.6, colour, thickness, cv2.LINE_AA)


def layout_picture(plan) -> np.ndarray:
    """A BGR picture of what was read from a Layout, in the colours of ``LEGEND``."""
    h, w = plan.shape
    picture = np.empty((h, w, 3), np.uint8)
    picture[:] = UNREAD_BGR
    picture[plan.inside] = INSIDE_BGR
    rows, cols = np.indices((h, w), sparse=True)
    hatch = (rows + cols) % HATCH == 0
    picture[plan.outside] = OUTSIDE_BGR
    picture[plan.outside & hatch] = HATCH_BGR
    picture[plan.walls] = WALL_MASS_BGR
    picture[plan.openings] = OPENING_BGR
    picture[plan.map.occupied] = WALL_SURFACE_BGR
    return picture


def as_drawn(text: str) -> str:
    """``text`` as the legend can draw it: OpenCV's Hershey fonts have ASCII only ("Küche" -> "Kuche")."""
    return unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()


def legend_band(width: int, summary: str, legend: list[tuple[tuple[int, int, int], str]] = LEGEND) -> np.ndarray:
    """A white band ``width`` px wide: the ``legend`` swatches, then ``summary`` wrapped to the width."""
    ascii_text = as_drawn(summary)

    def size(text: str) -> int:
        return cv2.getTextSize(text, FONT, FONT_SCALE, 1)[0][0]

    items, x, row = [], 4, 0  # (x, row, colour, label)
    for colour, label in legend:
        need = 14 + size(label) + 12
        if x > 4 and x + need > width:
            x, row = 4, row + 1
        items.append((x, row, colour, label))
        x += need
    lines, line = [], ""
    for word in ascii_text.split():
        if line and size(f"{line} {word}") > width - 8:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    lines.append(line)
    first = row + 1
    band = np.full(((first + len(lines)) * LINE + 6, width, 3), 255, np.uint8)
    for x, row, colour, label in items:
        y = row * LINE + 4
        cv2.rectangle(band, (x, y), (x + 10, y + 10), colour, -1)
        cv2.rectangle(band, (x, y), (x + 10, y + 10), (0, 0, 0), 1)
        cv2.putText(band, label, (x + 14, y + 10), FONT, FONT_SCALE, (0, 0, 0), 1, cv2.LINE_AA)
    for i, text in enumerate(lines):
        cv2.putText(band, text, (4, (first + i) * LINE + 14), FONT, FONT_SCALE, (0, 0, 0), 1, cv2.LINE_AA)
    return band


def _inverse_map(alignment: Alignment, h: int, w: int, step: int) -> np.ndarray:
    """(h, w, 2) float32 source px of every layout pixel centre: the inverse at layout px (k * step, l * step),
    bilinearly interpolated in between (exact where the alignment is affine)."""
    ny, nx = (h - 1) // step + 2, (w - 1) // step + 2  # nodes up to and beyond the last pixel
    gy, gx = np.mgrid[0:ny, 0:nx] * float(step)
    coarse = alignment.inverse(np.c_[gx.ravel(), gy.ravel()]).reshape(ny, nx, 2)

    def weights(n: int, nodes: int) -> tuple[np.ndarray, np.ndarray]:
        u = np.arange(n) / step
        k = np.minimum(u.astype(int), nodes - 2)
        return k, (u - k)[:, None]

    ky, ty = weights(h, ny)
    kx, tx = weights(w, nx)
    rows = coarse[ky] * (1.0 - ty[..., None]) + coarse[ky + 1] * ty[..., None]  # (h, nx, 2), small
    full = np.empty((h, w, 2), np.float32)
    for r in range(0, h, 512):  # bands: no full-size float64 temporaries
        band = rows[r:r + 512]
        full[r:r + 512] = band[:, kx] * (1.0 - tx) + band[:, kx + 1] * tx
    return full
