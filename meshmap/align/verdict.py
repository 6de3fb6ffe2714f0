"""How far to trust an alignment (paper, sec. IV-A): forward and reverse fitness with a strict sigma."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import cv2
import numpy as np

from meshmap.align.config import VerdictConfig
from meshmap.align.fitness import mean_fitness_from_distance


@dataclass(frozen=True)
class Verdict:
    fitness_forward: float  # mean layout M_f (sigma) at the sensor's mapped occupied cells
    fitness_reverse: float  # mean sensor M_f (sigma) at the layout's occupied cells inside the sensor's explored area
    accepted: bool


def verdict(sensor_occupied: np.ndarray, sensor_known: np.ndarray, sensor_distance: np.ndarray,
            layout_occupied: np.ndarray, layout_distance: np.ndarray,
            forward: Callable[[np.ndarray], np.ndarray], inverse: Callable[[np.ndarray], np.ndarray],
            sigma_layout: float, sigma_sensor: float, cfg: VerdictConfig) -> Verdict:
    """Forward: sensor cells into the layout's fitness map; reverse: layout cells into the sensor's.

    Fitness maps are Gaussians (sigma, in each map's own pixels) of the maps' distance
    transforms. The reverse fitness counts only layout walls that land where the sensor
    has seen something (free or occupied, grown by twice the sigma), since a partial map
    cannot be blamed for what it never saw.
    """
    rng = np.random.default_rng(0)
    src = _cells(sensor_occupied, cfg.max_points, rng)
    forward_fit = mean_fitness_from_distance(layout_distance, forward(src), sigma_layout)
    dst = _cells(layout_occupied, cfg.max_points, rng)
    back = inverse(dst)
    grow = max(1, int(round(2 * sigma_sensor)))
    seen = cv2.dilate(sensor_known.astype(np.uint8), np.ones((2 * grow + 1, 2 * grow + 1), np.uint8)) > 0
    ij = np.rint(back).astype(int)
    h, w = seen.shape
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)
    ok[ok] = seen[ij[ok, 1], ij[ok, 0]]
    reverse_fit = mean_fitness_from_distance(sensor_distance, back[ok], sigma_sensor)
    return Verdict(forward_fit, reverse_fit, bool(cfg.score(forward_fit, reverse_fit) > cfg.threshold))


def _cells(mask: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    xy = np.argwhere(mask)[:, ::-1].astype(float)
    return xy if len(xy) <= n else xy[rng.choice(len(xy), n, replace=False)]
