"""The alignment entry point (paper, sec. III): global search, control points, coherent ascent, verdict.

Every global hypothesis close to the best gets the nonrigid stage and the verdict; the best
by the verdict's score is the answer. Its status is ``accepted`` when the verdict accepts it
and no other accepted placement, distinct from it (``VerdictConfig.distinct``), scores nearly
as well; ``ambiguous`` when one does (the alternatives are listed); ``rejected`` otherwise.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
from threadpoolctl import threadpool_limits

from meshmap.align.alignment import Alignment
from meshmap.align.config import AlignConfig, OptimizeConfig
from meshmap.align.control_points import control_points
from meshmap.align.fitness import distance_map, fitness_map, gradient_map
from meshmap.align.global_search import Hints, Hypothesis, global_search
from meshmap.align.optimize import Ascent, coherency_weights, coherent_ascent, with_counterpart
from meshmap.align.similarity import Similarity
from meshmap.align.verdict import judge, verdict_terms
from meshmap.align.warp import PiecewiseAffine
from meshmap.errors import MeshmapError
from meshmap.occupancy import OccupancyMap
from meshmap.progress import Clock

__all__ = ["align"]

MIN_OCCUPIED_CELLS = 50
MIN_EXTENT = 1.0  # m, the sensor's occupied cells must span at least this


def align(sensor: OccupancyMap, layout: OccupancyMap, cfg: AlignConfig = AlignConfig(),
          hints: Hints = Hints()) -> Alignment:
    """Align a partial sensor map to a layout (paper, sec. III); the result says how far to trust it.

    ``hints`` (layout px, radians) restrict the search to placements covering a layout point
    and to rotations near a given one.
    """
    _check_alignable(sensor, "sensor map")
    _check_alignable(layout, "layout")
    clock = Clock()
    px = layout.metres_to_pixels
    cells, free = (np.argwhere(m)[:, ::-1].astype(float) for m in (sensor.occupied, sensor.free))
    M_d = distance_map(layout.occupied)  # DT of the layout's occupied cells
    hypotheses = global_search(cells, free, layout.occupied, layout.free, M_d,  # no initial guess
                               sensor.resolution / layout.resolution, layout.resolution, cfg.search, hints)
    clock("global")
    M_g = gradient_map(fitness_map(layout.occupied, sigma=px(cfg.optimize.sigma_f), M_d=M_d))  # of exp(-d^2/2sf^2)
    X = control_points(sensor.occupied, sensor.free, sensor.metres_to_pixels(cfg.points.min_distance),
                       sensor.metres_to_pixels(cfg.points.band), cfg.points)  # Good Features to Track
    top = hypotheses[0].score
    contenders = [h for h in hypotheses if h.score >= top - (1 - cfg.search.ambiguity) * abs(top)]
    maps = (distance_map(sensor.occupied), distance_map(layout.free))  # reverse fitness; free-space contradiction
    with threadpool_limits(limits=1):  # tiny LAPACK calls (Delaunay) stall for seconds on busy OpenBLAS threads
        results = [_nonrigid_and_verdict(h, X, M_d, M_g, sensor, maps, layout, cfg) for h in contenders]
    centre = np.argwhere(~sensor.unknown).mean(0)[::-1][None]  # the explored area's centre, sensor px
    placements = [_placement(r, centre, layout) for r in results]
    i, status, rivals = judge(placements, cfg.verdict)
    best = results[i]
    best.status, best.accepted = status, status == "accepted"
    best.alternatives = [placements[j] for j in [i] + rivals] if rivals else []
    clock("nonrigid_and_verdict")
    best.timings = clock.laps
    best.hypotheses = [{"similarity": h.similarity.matrix.tolist(), "score": h.score, "walls": h.walls, "free": h.free,
                        **({"placement": placements[k]} if k < len(placements) else {})}
                       for k, h in enumerate(hypotheses)]  # the first len(placements) are the contenders
    best.inputs = {name: {"path": None if m.path is None else str(m.path), "resolution": m.resolution,
                          "shape": list(m.shape)} for name, m in (("sensor", sensor), ("layout", layout))}
    best.parameters = asdict(cfg)
    return best


def _nonrigid_and_verdict(h: Hypothesis, X: np.ndarray, M_d: np.ndarray, M_g: np.ndarray, sensor: OccupancyMap,
                          maps: tuple[np.ndarray, np.ndarray], layout: OccupancyMap, cfg: AlignConfig) -> Alignment:
    """From one global hypothesis: the nonrigid stage (unless disabled), then the verdict."""
    S = h.similarity
    X, warp, ascents = _nonrigid(S, X, M_d, M_g, sensor.shape, layout, cfg.optimize, cfg.nonrigid)
    a = Alignment(S.matrix, warp, X, 0.0, 0.0, False, sensor.shape, layout.shape,  # the verdict fills in
                  ascents=[{"iterations": r.iterations, "converged": r.converged} for r in ascents])
    px = sensor.metres_to_pixels  # the sensor's metres: shrinking a map must not loosen the verdict
    k = len(X)
    distortion = float(np.sqrt(np.mean(np.sum(a.warp.displacements[:k] ** 2, 1)))) / S.scale * sensor.resolution if k else 0.0
    t = verdict_terms(sensor.occupied, sensor.free, ~sensor.unknown, maps[0], layout.occupied, M_d, maps[1], a.forward,
                      a.inverse, sigma_layout=px(cfg.verdict.sigma) * S.scale, sigma_sensor=px(cfg.verdict.sigma),
                      tolerance_layout=px(cfg.verdict.tolerance) * S.scale, distortion=distortion,
                      area=float(np.log10(max((~sensor.unknown).sum() * sensor.resolution ** 2, 1e-3))), cfg=cfg.verdict)
    a.fitness_forward, a.fitness_reverse = t.forward, t.reverse
    a.terms, a.score = asdict(t), cfg.verdict.score(t)
    return a


def _placement(a: Alignment, centre: np.ndarray, layout: OccupancyMap) -> dict:
    """Where a placement puts the sensor map: its explored area's centre (layout metres), rotation, scale, score."""
    S = Similarity(a.similarity)
    x, y = layout.pixel_to_world(a.forward(centre))[0]
    return {"score": round(a.score, 4), "x": round(float(x), 3), "y": round(float(y), 3),
            "rotation_deg": round(float(np.degrees(S.angle)), 2), "scale": round(S.scale, 4),
            "similarity": a.similarity.tolist(), "terms": a.terms}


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
