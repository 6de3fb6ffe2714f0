"""The alignment entry point (paper, sec. III): global search, control points, coherent ascent, verdict."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
from threadpoolctl import threadpool_limits

from meshmap.align.alignment import Alignment
from meshmap.align.config import AlignConfig, OptimizeConfig
from meshmap.align.control_points import control_points
from meshmap.align.fitness import distance_map, fitness_map, gradient_map
from meshmap.align.global_search import Hypothesis, global_search
from meshmap.align.optimize import Ascent, coherency_weights, coherent_ascent, with_counterpart
from meshmap.align.similarity import Similarity
from meshmap.align.verdict import verdict
from meshmap.align.warp import PiecewiseAffine
from meshmap.errors import MeshmapError
from meshmap.occupancy import OccupancyMap
from meshmap.progress import Clock

__all__ = ["align"]

MIN_OCCUPIED_CELLS = 50
MIN_EXTENT = 1.0  # m, the sensor's occupied cells must span at least this


def align(sensor: OccupancyMap, layout: OccupancyMap, cfg: AlignConfig = AlignConfig()) -> Alignment:
    """Align a partial sensor map to a layout (paper, sec. III); the result says how far to trust it."""
    _check_alignable(sensor, "sensor map")
    _check_alignable(layout, "layout")
    clock = Clock()
    px = layout.metres_to_pixels
    cells, free = (np.argwhere(m)[:, ::-1].astype(float) for m in (sensor.occupied, sensor.free))
    M_d = distance_map(layout.occupied)  # DT of the layout's occupied cells
    hypotheses = global_search(cells, free, layout.occupied, layout.free, M_d,  # no initial guess
                               sensor.resolution / layout.resolution, layout.resolution, cfg.search)
    clock("global")
    M_g = gradient_map(fitness_map(layout.occupied, sigma=px(cfg.optimize.sigma_f), M_d=M_d))  # of exp(-d^2/2sf^2)
    X = control_points(sensor.occupied, sensor.free, sensor.metres_to_pixels(cfg.points.min_distance),
                       sensor.metres_to_pixels(cfg.points.band), cfg.points)  # Good Features to Track
    contenders = [h for h in hypotheses if h.score >= cfg.search.ambiguity * hypotheses[0].score]
    sensor_M_d = distance_map(sensor.occupied)  # for the reverse fitness
    with threadpool_limits(limits=1):  # tiny LAPACK calls (Delaunay) stall for seconds on busy OpenBLAS threads
        results = [_nonrigid_and_verdict(h, X, M_d, M_g, sensor, sensor_M_d, layout, cfg) for h in contenders]
    best = max(results, key=lambda r: cfg.verdict.score(r.fitness_forward, r.fitness_reverse))
    clock("nonrigid_and_verdict")
    best.timings = clock.laps
    best.hypotheses = [{"similarity": h.similarity.matrix.tolist(), "score": h.score} for h in hypotheses]
    best.inputs = {name: {"path": None if m.path is None else str(m.path), "resolution": m.resolution,
                          "shape": list(m.shape)} for name, m in (("sensor", sensor), ("layout", layout))}
    best.parameters = asdict(cfg)
    return best


def _nonrigid_and_verdict(h: Hypothesis, X: np.ndarray, M_d: np.ndarray, M_g: np.ndarray, sensor: OccupancyMap,
                          sensor_M_d: np.ndarray, layout: OccupancyMap, cfg: AlignConfig) -> Alignment:
    """From one global hypothesis: the nonrigid stage (unless disabled), then the verdict."""
    S = h.similarity
    X, warp, ascents = _nonrigid(S, X, M_d, M_g, sensor.shape, layout, cfg.optimize, cfg.nonrigid)
    a = Alignment(S.matrix, warp, X, 0.0, 0.0, False, sensor.shape, layout.shape,  # the verdict fills in
                  ascents=[{"iterations": r.iterations, "converged": r.converged} for r in ascents])
    sigma = sensor.metres_to_pixels(cfg.verdict.sigma)  # the sensor's metres: shrinking a map must not loosen it
    v = verdict(sensor.occupied, ~sensor.unknown, sensor_M_d, layout.occupied, M_d, a.forward, a.inverse,
                sigma_layout=sigma * S.scale, sigma_sensor=sigma, cfg=cfg.verdict)
    a.fitness_forward, a.fitness_reverse, a.accepted = v.fitness_forward, v.fitness_reverse, v.accepted
    return a


def _nonrigid(S: Similarity, X: np.ndarray, M_d: np.ndarray, M_g: np.ndarray, src_shape: tuple[int, int],
              layout: OccupancyMap, opt: OptimizeConfig,
              enabled: bool) -> tuple[np.ndarray, PiecewiseAffine, list[Ascent]]:
    """Sec. III-B: coherent ascent of S(X), the counterpart gate, a second ascent; the piece-wise affine warp.

    Returns the control points kept (source px), the warp (identity when ``enabled`` is False) and the ascents run.
    """
    px = layout.metres_to_pixels
    Y = S(X)
    X_opt, ascents = Y, []
    if enabled and len(X):
        ascents.append(_ascend(Y, M_g, layout, opt))
        if opt.counterpart is not None:
            keep = with_counterpart(ascents[-1].X, M_d, px(opt.counterpart))  # the rest would pull to wrong walls
            if not keep.all():
                X, Y = X[keep], Y[keep]
                ascents.append(_ascend(Y, M_g, layout, opt))
        X_opt = ascents[-1].X
    warp = PiecewiseAffine.from_control_points(Y, X_opt, _box(S, src_shape, layout.shape), sigma=px(opt.sigma_n))
    return X, warp, ascents


def _ascend(Y: np.ndarray, M_g: np.ndarray, layout: OccupancyMap, opt: OptimizeConfig) -> Ascent:
    """Alg. 1 from positions Y (destination px), with the coherency weights of Y."""
    px = layout.metres_to_pixels
    W = coherency_weights(Y, sigma=px(opt.sigma_n))  # w_ij, fixed during the ascent
    return coherent_ascent(Y, M_g, W, step=opt.step / layout.resolution ** 2, min_motion=px(opt.min_motion),
                           max_iteration=opt.max_iteration)


def _box(S: Similarity, src_shape: tuple[int, int], dst_shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Both images in destination px, grown on every side by their largest side: where the warp is exact."""
    h, w = src_shape
    corners = np.vstack([S(np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])),
                         [[-0.5, -0.5], [dst_shape[1] - 0.5, dst_shape[0] - 0.5]]])
    lo, hi = corners.min(0), corners.max(0)
    margin = (hi - lo).max()
    return lo - margin, hi + margin


def _check_alignable(m: OccupancyMap, what: str) -> None:
    n = int(m.occupied.sum())
    if n == 0:
        raise MeshmapError(m.path, f"the {what} has no occupied cells")
    yx = np.argwhere(m.occupied)
    extent = float(np.hypot(*(yx.max(0) - yx.min(0)))) * m.resolution
    if n < MIN_OCCUPIED_CELLS or extent < MIN_EXTENT:
        raise MeshmapError(m.path, f"the {what} is too small to align ({n} occupied cells spanning {extent:.2f} m; "
                                   f"needs {MIN_OCCUPIED_CELLS} cells over {MIN_EXTENT} m)")
