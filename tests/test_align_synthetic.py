"""Synthetic ground truth for the alignment tests (no tests here): a layout drawn with cv2 and a sensor map
made from it by a known similarity and bend, cropped to a part of the building, with clutter."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from meshmap.align.similarity import Similarity
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

RES = 0.05  # m per px, layouts


def office_layout() -> OccupancyMap:
    """18 m x 15 m: corridor, offices of different sizes, a pillar; no symmetry."""
    h, w = 300, 360
    grid = np.full((h, w), UNKNOWN, np.uint8)
    cv2.rectangle(grid, (20, 20), (340, 280), FREE, -1)
    walls = [((20, 20), (340, 20)), ((340, 20), (340, 280)), ((340, 280), (20, 280)), ((20, 280), (20, 20)),
             ((140, 20), (140, 60)), ((140, 82), (140, 200)), ((140, 222), (140, 280)),
             ((140, 150), (238, 150)), ((262, 150), (340, 150)),
             ((250, 20), (250, 100)), ((250, 122), (250, 150)),
             ((20, 200), (58, 200)), ((82, 200), (140, 200)),
             ((20, 110), (100, 110)), ((200, 280), (200, 235))]
    for a, b in walls:
        cv2.line(grid, a, b, OCCUPIED, 2)
    cv2.rectangle(grid, (195, 205), (205, 215), OCCUPIED, -1)
    return OccupancyMap(grid, RES)


def pavilion_layout() -> OccupancyMap:
    """A different building: a round 14 m pavilion split by walls at 60 degrees, with a hexagonal core."""
    h = w = 320
    grid = np.full((h, w), UNKNOWN, np.uint8)
    c, r = (160, 160), 140
    cv2.circle(grid, c, r, FREE, -1)
    cv2.circle(grid, c, r, OCCUPIED, 2)
    corners = [np.deg2rad(60 * k + 15) for k in range(6)]
    for k, a in enumerate(corners):
        reach = r - 30 * (k % 2)
        cv2.line(grid, (int(c[0] + 50 * np.cos(a)), int(c[1] + 50 * np.sin(a))),
                 (int(c[0] + reach * np.cos(a)), int(c[1] + reach * np.sin(a))), OCCUPIED, 2)
    hexagon = np.array([(c[0] + 50 * np.cos(a), c[1] + 50 * np.sin(a)) for a in corners], np.int32)
    cv2.polylines(grid, [hexagon], True, OCCUPIED, 2)
    return OccupancyMap(grid, RES)


@dataclass
class Scan:
    sensor: OccupancyMap
    similarity: Similarity  # the known similarity part, sensor px -> layout px
    bend: float  # px of the bend at the far ends

    def truth(self, xy: np.ndarray) -> np.ndarray:
        """The true sensor px -> layout px mapping."""
        q = self.similarity(xy)
        return q + _bend(q, self.bend)


def _bend(q: np.ndarray, amplitude: float, centre: float = 180.0, half: float = 160.0) -> np.ndarray:
    """A smooth parabolic bend of the layout frame: rows shift by amplitude * ((x - centre) / half)^2."""
    return np.c_[np.zeros(len(q)), amplitude * ((q[:, 0] - centre) / half) ** 2]


def scan(layout: OccupancyMap, angle_deg: float, scale: float, bend: float = 0.0, keep_x: tuple = (0, 1),
         clutter: int = 0, seed: int = 0) -> Scan:
    """A sensor map of ``layout`` seen through a similarity (sensor px -> layout px) of ``scale`` and
    ``angle_deg`` plus a bend, keeping only the part of the building with x in ``keep_x`` (fractions)."""
    h, w = layout.shape
    side = int(np.ceil(np.hypot(h, w) / scale)) + 10
    angle = np.deg2rad(angle_deg)
    centre = np.array([side / 2, side / 2])
    sim = Similarity.from_params(scale, angle)
    t = np.array([w / 2, h / 2]) - sim(centre[None])[0]
    sim = Similarity.from_params(scale, angle, *t)
    gy, gx = np.mgrid[0:side, 0:side].astype(float)
    p = np.c_[gx.ravel(), gy.ravel()]
    s = Scan(None, sim, bend)
    q = s.truth(p).reshape(side, side, 2).astype(np.float32)
    occ = cv2.remap(layout.occupied.astype(np.float32), q[..., 0], q[..., 1], cv2.INTER_LINEAR, borderValue=0) > 0.25
    free = cv2.remap(layout.free.astype(np.uint8), q[..., 0], q[..., 1], cv2.INTER_NEAREST, borderValue=0) > 0
    inside = (q[..., 0] >= keep_x[0] * w) & (q[..., 0] <= keep_x[1] * w)
    rng = np.random.default_rng(seed)
    clutter_mask = np.zeros_like(occ)
    ys, xs = np.nonzero(free & inside & ~occ)
    for k in rng.choice(len(ys), clutter, replace=False) if clutter else []:
        clutter_mask[ys[k]:ys[k] + 4, xs[k]:xs[k] + 4] = True
    s.sensor = OccupancyMap.from_masks((occ | clutter_mask) & inside, free & inside, RES)
    return s


def l_flat_layout() -> OccupancyMap:
    """A 14 m x 10 m flat: an L-shaped living room (top and left), small rooms beside it, a half wall."""
    h, w = 220, 300
    grid = np.full((h, w), UNKNOWN, np.uint8)
    cv2.rectangle(grid, (10, 10), (290, 210), FREE, -1)
    walls = [((10, 10), (290, 10)), ((290, 10), (290, 210)), ((290, 210), (10, 210)), ((10, 210), (10, 10)),
             ((170, 10), (170, 90)), ((170, 110), (170, 210)), ((90, 90), (170, 90)), ((90, 90), (90, 210)),
             ((170, 130), (290, 130)), ((230, 10), (230, 60)), ((230, 80), (230, 130)), ((10, 150), (70, 150))]
    for a, b in walls:
        cv2.line(grid, a, b, OCCUPIED, 2)
    return OccupancyMap(grid, RES)


def room_part(layout: OccupancyMap, seed_xy: tuple[int, int], share: float) -> OccupancyMap:
    """The layout seen from one room only: the top ``share`` of the room's free cells and the walls beside them."""
    _, labels = cv2.connectedComponents(layout.free.astype(np.uint8), connectivity=4)
    room = labels == labels[seed_xy[1], seed_xy[0]]
    rows = np.nonzero(room)[0]
    kept = room & (np.arange(room.shape[0])[:, None] <= np.quantile(rows, share))
    near = cv2.dilate(kept.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    return OccupancyMap.from_masks(layout.occupied & near, kept, layout.resolution)
