"""How far to trust an alignment (paper, sec. IV-A, extended): forward and reverse fitness with a strict sigma,
the sensor's free space the layout contradicts, the share of its walls the layout explains, the warp's
distortion, how much the sensor has seen and how much of its structure fits, and whether the layout's walls
bound the floor the sensor saw; a linear score of these terms and the acceptance rule."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Callable

import cv2
import numpy as np

from meshmap.align.config import VerdictConfig
from meshmap.align.fitness import FAR, mean_fitness_from_distance, sample


@dataclass(frozen=True)
class Terms:
    """What the verdict weighs (``VerdictConfig.weights`` follows this order)."""

    forward: float  # mean layout M_f (sigma) at the sensor's mapped occupied cells
    reverse: float  # mean sensor M_f (sigma) at the layout's occupied cells inside the sensor's explored area
    contradiction: float  # share of the sensor's free cells landing farther than the tolerance from layout free space
    explained: float  # share of the sensor's occupied cells landing within the tolerance of a layout wall
    distortion: float  # log10 (floor + RMS motion of the control points away from the similarity, m of the sensor):
    # motions span orders of magnitude (a bent real map 0.1 m, a warp forced onto a wrong building metres)
    area: float  # log10 of the sensor's explored area (m^2): the more it has seen, the less a good fit is chance
    evidence: float  # log10 (1 + control points within the tolerance of a layout wall under the similarity): how
    # much structure fits; a single rectangular room has a few dozen and fits every room of its size
    bounds: float  # as reverse, of the layout's cells' distance to where the sensor's free space ends (a wall it
    # saw, or the edge of what it saw): a layout wall on the floor the sensor saw contradicts the placement, one
    # where it saw no wall does not (glass, a wall dropped out of a noisy scan)

    def vector(self) -> np.ndarray:
        return np.array(list(asdict(self).values()))


@dataclass(frozen=True)
class Cells:
    """What the verdict maps between the two maps, the same for every placement judged (sampled once)."""

    sensor_occupied: np.ndarray  # (N, 2) px (x, y), up to ``VerdictConfig.max_points`` of each
    sensor_free: np.ndarray
    layout_occupied: np.ndarray
    seen: np.ndarray  # (H, W) bool: the sensor's known cells grown by twice the sigma

    @classmethod
    def sample(cls, sensor_occupied: np.ndarray, sensor_free: np.ndarray, sensor_known: np.ndarray,
               layout_occupied: np.ndarray, sigma_sensor: float, cfg: VerdictConfig) -> "Cells":
        rng = np.random.default_rng(0)
        grow = max(1, int(round(2 * sigma_sensor)))
        return cls(*(_cells(m, cfg.max_points, rng) for m in (sensor_occupied, sensor_free, layout_occupied)),
                   cv2.dilate(sensor_known.astype(np.uint8), np.ones((2 * grow + 1, 2 * grow + 1), np.uint8)) > 0)


def verdict_terms(cells: Cells, sensor_distance: np.ndarray, sensor_bound_distance: np.ndarray,
                  layout_distance: np.ndarray, layout_free_distance: np.ndarray,
                  forward: Callable[[np.ndarray], np.ndarray], inverse: Callable[[np.ndarray], np.ndarray],
                  sigma_layout: float, sigma_sensor: float, tolerance_layout: float, distortion: float, area: float,
                  control_points: np.ndarray, similarity: Callable[[np.ndarray], np.ndarray], cfg: VerdictConfig
                  ) -> Terms:
    """Forward: sensor cells into the layout's maps; reverse: layout cells into the sensor's (``cells``).

    Fitness maps are Gaussians (sigma, in each map's own pixels) of the maps' distance
    transforms. The reverse fitness counts only layout walls that land where the sensor
    has seen something (free or occupied, grown by twice the sigma), since a partial map
    cannot be blamed for what it never saw; ``sensor_distance`` is the distance (px) to the
    sensor's occupied cells, ``sensor_bound_distance`` to its cells not free (the bounds
    term: :class:`Terms`). ``layout_free_distance`` is every layout
    cell's distance (px) to the layout's free space: a sensor free cell farther than
    ``tolerance_layout`` px from it is inside a wall mass or outside the building.
    ``control_points`` (sensor px) count as evidence where ``similarity`` (not the warp,
    which would pull them onto any wall) puts them within ``tolerance_layout`` of a wall.
    """
    src = forward(cells.sensor_occupied)
    forward_fit = mean_fitness_from_distance(layout_distance, src, sigma_layout)
    explained = float(np.mean(sample(layout_distance, src, outside=FAR) <= tolerance_layout)) if len(src) else 0.0
    free = forward(cells.sensor_free)
    contradiction = float(np.mean(sample(layout_free_distance, free, outside=FAR) > tolerance_layout)) if len(free) else 1.0
    back = inverse(cells.layout_occupied)
    ij = np.rint(back).astype(int)
    h, w = cells.seen.shape
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)
    ok[ok] = cells.seen[ij[ok, 1], ij[ok, 0]]
    reverse_fit = mean_fitness_from_distance(sensor_distance, back[ok], sigma_sensor)
    bounds = mean_fitness_from_distance(sensor_bound_distance, back[ok], sigma_sensor)
    fits = sample(layout_distance, similarity(control_points), outside=FAR) <= tolerance_layout
    evidence = float(np.log10(1 + np.count_nonzero(fits)))
    return Terms(forward_fit, reverse_fit, contradiction, explained, distortion, area, evidence, bounds)


def _cells(mask: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    xy = np.argwhere(mask)[:, ::-1].astype(float)
    return xy if len(xy) <= n else xy[rng.choice(len(xy), n, replace=False)]


def judge(placements: list[dict], cfg: VerdictConfig, hinted: bool = False) -> tuple[int, str, list[int]]:
    """The answer among placements judged by :func:`verdict_terms`: the best's index, its status, the others listed.

    Each placement is a dict with ``terms`` (the :class:`Terms` as a dict), ``x``, ``y``
    (metres, where it puts the sensor's explored centre) and ``rotation_deg``. The best
    scores highest (:meth:`VerdictConfig.score`: how well and how much of the scan fits).
    It is ``accepted`` when its score exceeds ``cfg.threshold`` and no rival comes close:
    another placement, distinct from it and from every other rival (more than ``distinct``
    metres or ``distinct_angle`` degrees apart), within ``ambiguity`` of the way from the
    bar to the best score or within ``ambiguity_margin`` of it (whether or not it passes
    itself: a placement just below the bar still says the evidence does not single out
    one); with a rival it is ``ambiguous`` and the rivals are listed. Below the threshold
    it is ``ambiguous`` too when it fits (:meth:`VerdictConfig.fit`, how well whatever
    how much, exceeds ``cfg.fit_threshold``): too little of the scan's structure fits to
    tell this place from any other of its shape, one room alone is that; every distinct
    placement that fits is listed. Else it is ``rejected``: nothing fits. ``hinted``: the
    search was narrowed to a place by the user, whose knowledge is the evidence the maps
    lack, so a placement that fits, and whose walls the sensor saw fit past
    ``cfg.hint_threshold``, is accepted unless a rival comes close (``--near`` or ``--room``; a rotation
    alone places nothing).
    """
    terms = [list(p["terms"].values()) for p in placements]
    scores = [cfg.score(t) for t in terms]
    fits = [cfg.fit(t) for t in terms]
    order = np.argsort(scores, kind="stable")[::-1]
    best = int(order[0])
    passes = scores[best] > cfg.threshold
    if not (passes or fits[best] > cfg.fit_threshold):
        return best, "rejected", []
    placed = passes or hinted and cfg.fit(terms[best], seen=True) > cfg.hint_threshold
    if placed:  # rivals near the best score
        bar = cfg.threshold if passes else scores[best]
        close = scores[best] - max(cfg.ambiguity * (scores[best] - bar), cfg.ambiguity_margin)
        listed = [i for i in order[1:] if scores[i] > close]
    else:  # it fits, and so may others: every place that fits
        listed = [i for i in order[1:] if fits[i] > cfg.fit_threshold]
    kept = distinct_answers(placements, [best, *listed], cfg)
    return best, ("accepted" if len(kept) == 1 and placed else "ambiguous"), kept[1:]


def distinct_answers(placements: list[dict], order, cfg: VerdictConfig, most: int | None = None) -> list[int]:
    """The indices of ``order`` (into ``placements``), in that order, of the placements that are a different
    answer (:func:`distinct`) from every one kept before them, up to ``most``."""
    kept: list[int] = []
    for i in order:
        if (most is None or len(kept) < most) and all(distinct(placements[i], placements[j], cfg) for j in kept):
            kept.append(int(i))
    return kept


def distinct(a: dict, b: dict, cfg: VerdictConfig) -> bool:
    """Whether placements ``a`` and ``b`` are different answers: more than ``cfg.distinct`` m or
    ``cfg.distinct_angle`` degrees apart."""
    turn = abs((a["rotation_deg"] - b["rotation_deg"] + 180) % 360 - 180)
    return bool(np.hypot(a["x"] - b["x"], a["y"] - b["y"]) > cfg.distinct or turn > cfg.distinct_angle)
