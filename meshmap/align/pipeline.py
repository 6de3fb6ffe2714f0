"""The alignment entry point (paper, sec. III): global search, control points, coherent ascent, verdict.

Every global hypothesis close to the best gets the nonrigid stage and the verdict; the best
by the verdict's score is the answer. Its status is ``accepted`` when the verdict accepts it
and no other placement, distinct from it (``VerdictConfig.distinct``), scores nearly as well;
``ambiguous`` when one does (the alternatives are listed); ``rejected`` otherwise.
"""

from __future__ import annotations

import dataclasses
import time
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from meshmap.align.alignment import Alignment
from meshmap.align.config import AlignConfig, OptimizeConfig
from meshmap.align.control_points import control_points
from meshmap.align.fitness import distance_map, face_distance, fitness_map, gradient_map, sided_face_distance
from meshmap.align.global_search import Hypothesis, global_search, similarity_ascent, subsample, walled_in
from meshmap.align.hints import Hints
from meshmap.align.optimize import (Ascent, coherency_weights, coherent_ascent, cross_validation_folds,
                                    free_side, free_space_gain, held_out_gain, wall_middle, warp_share,
                                    with_counterpart)
from meshmap.align.similarity import Similarity
from meshmap.align.verdict import Cells, distinct, judge, verdict_terms
from meshmap.align.warp import PiecewiseAffine
from meshmap.errors import MeshmapError
from meshmap.geometry import bounding_box, centroid, specks
from meshmap.occupancy import UNKNOWN, OccupancyMap
from meshmap.progress import Clock

__all__ = ["align", "prepare_sensor", "SensorSide"]

MIN_OCCUPIED_CELLS = 50
MIN_EXTENT = 1.0  # m, the sensor's occupied cells must span at least this
SENSOR_MARGIN = 0.5  # m kept around the sensor's known cells (more than the verdict's and the corners' reach)
RAY_CELL = 0.04  # m: the search's free space within the sensor's walls (``walled_in``) is found on cells no finer
# (its pinholes are 0.1 m, its core 0.32 m): cell by cell, on E5's 0.02 m maps, it cost 0.08 s, a tenth of the
# command; on blocks of 2 x 2 0.02 s
FREE_CELLS = 20_000  # sensor free cells sampled to check the warp against the layout's free space
# what every contender's verdict shares: distances (px) to the sensor's occupied cells, to its cells not free and
# to the layout's free space, the cells mapped, the sensor's free cells the warp is checked with
Shared = tuple[np.ndarray, np.ndarray, np.ndarray, Cells, np.ndarray]


def align(sensor: OccupancyMap, layout: OccupancyMap, cfg: AlignConfig = AlignConfig(),
          hints: Hints = Hints(), prepared: SensorSide | None = None) -> Alignment:
    """Align a partial sensor map to a layout (paper, sec. III); the result says how far to trust it.

    ``hints`` (layout px, radians) restrict the search to placements putting the sensor's middle
    near a layout point (``--near``) or in a room (``--room``), and to rotations near a given one.
    ``prepared``: :func:`prepare_sensor` of this sensor map with this configuration's search, when made
    before (``meshmap align`` makes it while the plan is read).
    """
    if prepared is None:
        _check_alignable(sensor, "sensor map")  # (first, as the user names them)
    elif prepared.made_of != _made_of(sensor, cfg):
        raise ValueError("prepared: prepare_sensor of another sensor map or search configuration")
    _check_alignable(layout, "layout")
    # the layout cut to what it holds, with the reach of its widest fitness map (as the sensor map is)
    l0, layout_part = _content(layout, layout.metres_to_pixels(3 * max(cfg.search.sigma, *cfg.optimize.sigma_f)),
                               step=max(1, round(layout.metres_to_pixels(cfg.search.coarse_cell))))
    # small BLAS calls stall for seconds on busy OpenBLAS threads; what needs one map alone, or no verdict yet,
    # runs on the other core
    with threadpool_limits(limits=1), ThreadPoolExecutor(1) as pool:
        faces = pool.submit(face_distance, layout_part.occupied, layout_part.free)  # DT of the layout's wall faces
        prepared = prepare_sensor(sensor, cfg) if prepared is None else prepared
        near = None if hints.near is None else tuple(np.asarray(hints.near) - l0)  # in the cut layout's pixels
        (c0, r0), (h, w) = l0.astype(int), layout_part.shape
        within = None if hints.within is None else hints.within[r0:r0 + h, c0:c0 + w]
        best = _moved(_align(prepared, layout_part, faces, cfg, dataclasses.replace(hints, near=near, within=within),
                             pool), prepared.corner, l0, sensor.shape, layout.shape)
    for p in _placements(best):  # where the middle of the scan lands, in the whole layout's metres
        p["x"], p["y"] = (round(float(v), 3) for v in layout.pixel_to_world(np.asarray(p.pop("xy_px")) + l0))
    best.inputs = {name: {"path": None if m.path is None else str(m.path), "resolution": m.resolution,
                          "shape": list(m.shape)} for name, m in (("sensor", sensor), ("layout", layout))}
    best.inputs["sensor"]["specks"] = prepared.specks  # occupied cells aligned as unknown
    if best.status == "accepted" and (best.hinted or hints.rotation is not None):  # would the maps alone say so? (a
        best.unhinted = _unhinted(sensor, layout, cfg, best, prepared)  # symmetric floor's place passes the bar,
        # and so do its twins the hints ruled out; a place the hint's bars ruled out, ``hinted`` False, was judged
        # unhinted)
    return best


@dataclasses.dataclass(frozen=True)
class SensorSide:
    """What the alignment needs of the sensor map alone (:func:`prepare_sensor`), in the cut map's pixels."""

    map: OccupancyMap  # without its specks, cut to its known cells and ``SENSOR_MARGIN``
    corner: np.ndarray  # (x, y) px of the cut in the whole map
    specks: int  # occupied cells left out as specks
    to_free: np.ndarray  # px from every cell to the nearest free one
    cells: np.ndarray  # (N, 2) occupied cells
    free: np.ndarray  # (M, 2) free cells within the sensor's own walls (``global_search.walled_in``)
    walls: np.ndarray  # (K, 2) the wall cells it saw, on their walls' middles (``SearchConfig.wall_middle``)
    sides: np.ndarray  # (K, 2) the way each of ``walls`` faces (``optimize.free_side``)
    centre: np.ndarray  # (x, y) the explored area's middle
    seconds: float  # what preparing it took
    made_of: tuple  # the whole map's shape and resolution and the configuration it was prepared with


def prepare_sensor(sensor: OccupancyMap, cfg: AlignConfig = AlignConfig()) -> SensorSide:
    """The sensor map checked (a one-line error for one that cannot be aligned), its specks left out, cut to what
    it holds, and its cells, free space and walls as the search takes them (``cfg.search``, sensor metres)."""
    t, made_of = time.perf_counter(), _made_of(sensor, cfg)
    _check_alignable(sensor, "sensor map")
    occupied = int(np.count_nonzero(sensor.occupied))
    sensor = _without_specks(sensor, cfg.speck)
    _check_alignable(sensor, f"sensor map without its specks (occupied pieces under {cfg.speck:g} m)")
    # cut to what it holds: every image-wide step (distance and fitness maps, FFTs, corners) costs by the pixel
    corner, m = _content(sensor, sensor.metres_to_pixels(SENSOR_MARGIN),
                         step=max(1, round(sensor.metres_to_pixels(cfg.search.coarse_cell))))
    search, px = cfg.search, m.metres_to_pixels
    to_free = distance_map(m.free)
    seen = m.occupied & (to_free <= px(search.wall_band))
    inside = m.free if search.free_core is None else \
        walled_in(m.occupied, m.free, px(search.free_core), px(search.pinhole), step=max(1, int(px(RAY_CELL))))
    cells, free, walls = (np.argwhere(c)[:, ::-1].astype(float) for c in (m.occupied, inside, seen))
    walls = subsample(walls, search.max_points)
    sides = free_side(walls, to_free)  # (before moving to the middle of its wall)
    if search.wall_middle is not None:
        walls = wall_middle(walls, m.occupied, to_free, px(search.wall_middle))
    return SensorSide(m, corner, occupied - int(np.count_nonzero(sensor.occupied)), to_free, cells, free, walls,
                      sides, centroid(~m.unknown), time.perf_counter() - t, made_of)


def _made_of(sensor: OccupancyMap, cfg: AlignConfig) -> tuple:
    """What :func:`prepare_sensor` depends on besides the map's cells: its size and resolution, the specks' extent
    and the search (its scale range aside, which a plan's units set)."""
    return sensor.shape, sensor.resolution, cfg.speck, dataclasses.replace(cfg.search, scale_range=(0.0, 0.0))


def _unhinted(sensor: OccupancyMap, layout: OccupancyMap, cfg: AlignConfig, told: Alignment,
              prepared: SensorSide) -> dict:
    """What the maps alone answer of a scan accepted where or which way round the user said: aligned again without
    the hints, its status, how many placements it lists, whether it accepts the same placement (:func:`distinct`)
    and, accepted, where (its middle in layout metres, its rotation)."""
    alone = align(sensor, layout, cfg, prepared=prepared)
    told.timings["unhinted"] = round(float(sum(alone.timings.values()) - alone.timings["sensor"]), 3)  # (the
    # summary's seconds count it; the sensor map was prepared once for both)
    mine, theirs = told.own_placement(), alone.own_placement()
    same = alone.status == "accepted" and None not in (mine, theirs) and not distinct(mine, theirs, cfg.verdict)
    where = {k: theirs[k] for k in ("x", "y", "rotation_deg")} if alone.status == "accepted" and theirs else {}
    return {"status": alone.status, "placements": len(alone.alternatives) or int(alone.status == "accepted"),
            "same": bool(same), **where}


def _align(scan: SensorSide, layout: OccupancyMap, faces: Future, cfg: AlignConfig, hints: Hints,
           pool: ThreadPoolExecutor) -> Alignment:
    """:func:`align` of the cut maps: the sensor's side prepared, the layout's face distances (``faces``, M_d) on
    their way from ``pool``, which takes what else needs one map alone or no verdict yet."""
    clock = Clock()
    sensor, to_free, walls, sides, centre = scan.map, scan.to_free, scan.walls, scan.sides, scan.centre
    thin = round(layout.metres_to_pixels(cfg.search.thin_wall))
    sided = pool.submit(sided_face_distance, layout.occupied, layout.free, thin) if cfg.search.sided else None
    # of the maps alone (after the face distances on the same thread: the coarse search needs neither)
    inputs = pool.submit(lambda: _nonrigid_inputs(sensor, layout, faces.result(), to_free, cfg))
    hypotheses = global_search(scan.cells, scan.free, layout.occupied, layout.free, faces.result,  # no initial guess
                               sensor.resolution / layout.resolution, layout.resolution, cfg.search, hints, walls,
                               None if sided is None else sides, None if sided is None else sided.result,
                               middle=centre)
    clock("global")
    M_d = faces.result()
    top = hypotheses[0].score
    contenders = [h for h in hypotheses if h.score >= top - (1 - cfg.search.ambiguity) * abs(top)]
    sigma = layout.metres_to_pixels(cfg.search.refine_sigmas[-1])
    own_faces = pool.submit(_sided_gradients, layout, M_d, thin, sigma,  # where the contenders put the walls
                            _window([h.similarity(walls) for h in contenders], layout.shape, 6 * sigma)) \
        if cfg.search.sided_answer and not cfg.search.sided and len(walls) else None  # (``sided`` refined all)
    M_g, (corners, X), shared = inputs.result()  # the control points as found, and on their walls' middles
    results = [_nonrigid_and_verdict(h, corners, X, M_d, M_g, sensor, shared, layout, cfg) for h in contenders]
    placements = [_placement(r, centre[None], layout) for r in results]
    # a rotation alone places nothing; placements the hint rules out (kept as none stayed in it) get no hint's bar
    hinted = hints.placed and not hypotheses[0].outside
    i, status, rivals = judge(placements, cfg.verdict, hinted=hinted)
    best = results[i]
    if own_faces is not None:  # the verdict's choice on the faces looking each wall's way (its bars were
        # fitted on placements matched to either face)
        on_own = _on_own_faces(best, walls, sides, *own_faces.result(), sigma, sensor, layout, cfg)
        if on_own is not None:
            free_cells = shared[-1]  # (the cells of the sensor's free space, as the nonrigid stage checks)
            best = _with_geometry(best, _warped(on_own, X, M_d, M_g, sensor, layout, cfg, free_cells)[0])
            placements[i].update({k: v for k, v in _placement(best, centre[None], layout).items()
                                  if k not in ("score", "terms")})
    best.status, best.accepted, best.hinted = status, status == "accepted", hinted
    best.alternatives = [placements[j] for j in [i] + rivals] if status == "ambiguous" else []
    clock("nonrigid_and_verdict")
    best.timings = {"sensor": round(scan.seconds, 4), **clock.laps}
    best.hypotheses = [{"similarity": h.similarity.matrix.tolist(), "score": h.score, "walls": h.walls, "free": h.free,
                        **({"placement": placements[k]} if k < len(placements) else {})}
                       for k, h in enumerate(hypotheses)]  # the first len(placements) are the contenders
    best.parameters = dataclasses.asdict(cfg)
    return best


def _nonrigid_inputs(sensor: OccupancyMap, layout: OccupancyMap, M_d: np.ndarray, to_free: np.ndarray, cfg: AlignConfig
                     ) -> tuple[list[np.ndarray], tuple[np.ndarray, np.ndarray], Shared]:
    """M_g of exp(-d^2 / 2 sigma_f^2) (one per ascent); the control points X (Good Features to Track), as found
    and moved to the middle of their walls (``OptimizeConfig.wall_middle``; ``to_free``: the sensor's distance
    map of its free space); and what every contender's verdict shares (:data:`Shared`)."""
    M_g = [gradient_map(fitness_map(layout.occupied, sigma=layout.metres_to_pixels(s), M_d=M_d))
           for s in cfg.optimize.sigma_f]
    px = sensor.metres_to_pixels
    X = control_points(sensor.occupied, sensor.free, px(cfg.points.min_distance), px(cfg.points.band), cfg.points)
    middle = X if cfg.optimize.wall_middle is None else wall_middle(X, sensor.occupied, to_free,
                                                                    px(cfg.optimize.wall_middle))
    shared = (distance_map(sensor.occupied), distance_map(~sensor.free), distance_map(layout.free),
              Cells.sample(sensor.occupied, sensor.free, ~sensor.unknown, layout.occupied, px(cfg.verdict.sigma),
                           cfg.verdict), _sample_cells(sensor.free, FREE_CELLS))
    return M_g, (X, middle), shared


def _window(points: list[np.ndarray], shape: tuple[int, int], margin: float) -> tuple[slice, slice]:
    """The rows and columns of a map of ``shape`` around every point (x, y) of ``points``, ``margin`` px beyond."""
    q = np.concatenate(points)
    lo = np.clip(np.floor(q.min(0) - margin), 0, np.array(shape[::-1]) - 1).astype(int)
    hi = np.clip(np.ceil(q.max(0) + margin) + 1, lo + 1, shape[::-1]).astype(int)
    return slice(lo[1], hi[1]), slice(lo[0], hi[0])


def _sided_gradients(layout: OccupancyMap, M_d: np.ndarray, thin: int, sigma: float, window: tuple[slice, slice]
                     ) -> tuple[list[np.ndarray], np.ndarray]:
    """M_g at ``sigma`` px of the faces looking each way of ``SIDES`` and, last, of every face (``M_d``), in
    ``window`` of the layout (beyond it the points it was cut around feel no face), and the window's corner."""
    part = OccupancyMap(layout.grid[window], layout.resolution)
    sided = np.concatenate([sided_face_distance(part.occupied, part.free, thin), M_d[window][None]])
    return [gradient_map(m) for m in fitness_map(None, sigma, M_d=sided)], np.array([w.start for w in window[::-1]])


def _on_own_faces(a: Alignment, walls: np.ndarray, sides: np.ndarray, M_g: list[np.ndarray], corner: np.ndarray,
                  sigma: float, sensor: OccupancyMap, layout: OccupancyMap, cfg: AlignConfig) -> Similarity | None:
    """The similarity of ``a`` refined once more (at ``sigma`` px, ``M_g``'s), each of the wall cells the sensor
    saw (``walls``, facing ``sides``: :func:`~meshmap.align.optimize.free_side`) matched to the faces looking its
    way only (:func:`~meshmap.align.fitness.sided_face_distance`; ``M_g``, its gradient maps, cover the layout
    from ``corner``, x y): across a partition a wall's band of cells fits either face as well, and a room scanned
    alone settles on the far ones, 1-6 % large. None when that moves the walls by less than a quarter of a layout
    pixel (RMS): the answer stands as judged."""
    S, bounds = Similarity(a.similarity), cfg.search.scale_bounds(sensor.resolution / layout.resolution)
    refined = similarity_ascent(Similarity(_shift(-corner) @ S.matrix), walls, M_g, sigma ** 2, bounds, normals=sides)
    refined = Similarity(_shift(corner) @ refined.matrix)
    moved = np.sqrt(np.mean(np.sum((refined(walls) - S(walls)) ** 2, 1)))
    return refined if moved >= 0.25 else None


def _with_geometry(judged: Alignment, refined: Alignment) -> Alignment:
    """The answer as judged (its status, score and terms) with the refined one's similarity and warp."""
    return dataclasses.replace(judged, similarity=refined.similarity, warp=refined.warp,
                               control_points=refined.control_points, ascents=refined.ascents,
                               nonrigid=refined.nonrigid)


def _content(m: OccupancyMap, margin: float, step: int = 1) -> tuple[np.ndarray, OccupancyMap]:
    """The map cut to the bounding box of its known cells grown by ``margin`` px, its corner (x, y) moved
    back to a multiple of ``step`` px, and that corner."""
    rows, cols = bounding_box(~m.unknown, margin=int(np.ceil(margin)))
    r0, c0 = rows.start // step * step, cols.start // step * step
    part = np.ascontiguousarray(m.grid[r0:rows.stop, c0:cols.stop])
    return np.array([c0, r0], float), OccupancyMap(part, m.resolution, path=m.path)


def _moved(a: Alignment, src_corner: np.ndarray, dst_corner: np.ndarray, src_shape: tuple[int, int],
           dst_shape: tuple[int, int]) -> Alignment:
    """The alignment of two cut maps as that of the whole ones, whose pixels are the cut ones' plus the corners."""
    def moved(matrix) -> np.ndarray:
        return _shift(dst_corner) @ np.asarray(matrix) @ _shift(-src_corner)

    a.similarity = moved(a.similarity)
    a.warp = PiecewiseAffine(a.warp.nodes + dst_corner, a.warp.displacements)
    a.control_points = a.control_points + src_corner
    a.src_shape, a.dst_shape = src_shape, dst_shape
    a.hypotheses = [{**h, "similarity": moved(h["similarity"]).tolist()} for h in a.hypotheses]
    for p in _placements(a):
        p["similarity"] = moved(p["similarity"]).tolist()
    return a


def _shift(by: np.ndarray) -> np.ndarray:
    """The 3x3 homogeneous matrix moving points (x, y) by ``by``."""
    m = np.eye(3)
    m[:2, 2] = by
    return m


def _placements(a: Alignment) -> list[dict]:
    """The placements judged (the alternatives are some of them, the same dicts), each once."""
    return list({id(p): p for p in [h["placement"] for h in a.hypotheses if "placement" in h] + a.alternatives}.values())


def _nonrigid_and_verdict(h: Hypothesis, corners: np.ndarray, X: np.ndarray, M_d: np.ndarray, M_g: list[np.ndarray],
                          sensor: OccupancyMap, shared: Shared,
                          layout: OccupancyMap, cfg: AlignConfig) -> Alignment:
    """From one global hypothesis: the nonrigid stage (unless disabled) of the control points X, moved to their
    walls' middles, then the verdict's terms and score; the evidence counts the ``corners`` (every control point
    as found) that the similarity puts on a wall."""
    S = h.similarity
    sensor_distance, sensor_bound_distance, layout_free_distance, cells, free_cells = shared
    a, whole = _warped(S, X, M_d, M_g, sensor, layout, cfg, free_cells)
    # the verdict judges the placement with the whole warp, as it was calibrated: on a wrong building the
    # ascent drifts and shows it, where the similarity the cross-validation keeps would hide it
    placement = dataclasses.replace(a, warp=whole)
    px = sensor.metres_to_pixels  # the sensor's metres: shrinking a map must not loosen the verdict
    k = len(a.control_points)
    motion = np.sqrt(np.mean(np.sum(whole.displacements[:k] ** 2, 1))) if k else 0.0
    t = verdict_terms(cells, sensor_distance, sensor_bound_distance, M_d, layout_free_distance, placement.forward,
                      _inverse_near(placement),
                      sigma_layout=px(cfg.verdict.sigma) * S.scale, sigma_sensor=px(cfg.verdict.sigma),
                      tolerance_layout=px(cfg.verdict.tolerance) * S.scale,
                      distortion=float(np.log10(cfg.verdict.distortion_floor + motion / S.scale * sensor.resolution)),
                      area=float(np.log10(max((~sensor.unknown).sum() * sensor.resolution ** 2, 1e-3))),
                      control_points=corners, similarity=S, cfg=cfg.verdict)
    a.fitness_forward, a.fitness_reverse = t.forward, t.reverse
    a.terms, a.score = dataclasses.asdict(t), cfg.verdict.score(t)
    return a


def _warped(S: Similarity, X: np.ndarray, M_d: np.ndarray, M_g: list[np.ndarray], sensor: OccupancyMap,
            layout: OccupancyMap, cfg: AlignConfig, free_cells: np.ndarray) -> tuple[Alignment, PiecewiseAffine]:
    """The nonrigid stage from ``S`` (:func:`_nonrigid`): the alignment, its verdict not filled in, and the whole
    warp, before its cross-validation kept some of it."""
    X, warp, whole, ascents, kept = _nonrigid(S, X, M_d, M_g, sensor, layout, cfg.optimize, cfg.nonrigid, free_cells)
    return Alignment(S.matrix, warp, X, 0.0, 0.0, False, sensor.shape, layout.shape,
                     ascents=[{"iterations": r.iterations, "converged": r.converged} for r in ascents],
                     nonrigid=kept), whole


def _placement(a: Alignment, centre: np.ndarray, layout: OccupancyMap) -> dict:
    """Where a placement puts the sensor map: its explored area's centre (``x``, ``y``: layout metres; ``xy_px``:
    layout px until :func:`align` turns them into the whole layout's metres), rotation, scale, score, terms."""
    S = Similarity(a.similarity)
    q = a.forward(centre)
    x, y = layout.pixel_to_world(q)[0]
    return {"score": round(a.score, 4), "x": float(x), "y": float(y), "xy_px": q[0].tolist(),
            "rotation_deg": round(float(np.degrees(S.angle)), 2), "scale": round(S.scale, 4),
            "similarity": a.similarity.tolist(), "terms": a.terms}


def _inverse_near(a: Alignment) -> Callable[[np.ndarray], np.ndarray]:
    """``a.inverse`` for the points that can land on the sensor image, the similarity's inverse for the rest.

    The warp moves no point farther than its largest node displacement, so a point whose similarity
    inverse is farther than that (in sensor px) off the image is off it under the exact inverse too,
    and the verdict drops it either way; Newton's method runs only for the others.
    """
    S_inv = Similarity(a.similarity).inverse()
    reach = np.abs(a.warp.displacements).max(initial=0.0) * np.sqrt(2) / Similarity(a.similarity).scale + 2.0
    hi = np.array(a.src_shape[::-1]) - 1 + reach

    def inverse(q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, float).reshape(-1, 2)
        p = S_inv(q)
        near = np.all((p >= -reach) & (p <= hi), axis=1)
        p[near] = a.inverse(q[near])
        return p

    return inverse


def _nonrigid(S: Similarity, X: np.ndarray, M_d: np.ndarray, M_g: list[np.ndarray], sensor: OccupancyMap,
              layout: OccupancyMap, opt: OptimizeConfig, enabled: bool,
              free_cells: np.ndarray) -> tuple[np.ndarray, PiecewiseAffine, PiecewiseAffine, list[Ascent], dict]:
    """Sec. III-B: coherent ascent of S(X) (X on the middle of the walls it lies on), once per ``opt.sigma_f``
    (coarse to fine, each from where the last ended, on its gradient map of ``M_g``), each followed by its
    counterpart gate and, when that drops points, by the same ascent again; the piece-wise affine warp, kept only
    where control points held out of the ascent say it brought them closer to the layout's walls (where it put
    them, near where their fold's ascent did) and the sensor's free space landing off the layout's free space
    does not outweigh that (:func:`~meshmap.align.optimize.warp_share`).

    ``free_cells`` (sensor px) are the free cells the warp is checked with.
    Returns the control points kept (source px), the warp (identity when ``enabled`` is False), the whole
    warp before the cross-validation, the ascents run with every point and what was kept of the warp and
    why (``nonrigid`` of ALIGNMENT.json).
    """
    px = layout.metres_to_pixels
    Y = S(X)
    box = _box(S, sensor.shape, layout.shape)
    if not (enabled and len(X)):
        why = "the nonrigid stage is off" if not enabled else "there are no control points"
        none = PiecewiseAffine.from_control_points(Y, Y, box, sigma=px(opt.sigma_n))
        return X, none, none, [], {"kept": 0.0, "summary": f"similarity kept, because {why}"}
    fold, columns = cross_validation_folds(len(X), opt.folds)  # every point, then each fold left out
    start, runs = Y, []
    for gradient, sigma, gate in zip(M_g, opt.sigma_f, opt.counterpart):
        runs.append(_ascend(Y, start, gradient, columns, layout, opt, sigma))
        if gate is not None:  # the rest would pull to wrong walls
            gated = columns & np.stack([with_counterpart(a.X, M_d, px(gate)) for a in runs[-1]])
            if not np.array_equal(gated, columns):
                columns = gated
                runs.append(_ascend(Y, start, gradient, columns, layout, opt, sigma))
        start = np.stack([a.X for a in runs[-1]])  # the next, finer ascent goes on from here
    final = runs[-1]
    kept = columns[0]
    full = PiecewiseAffine.from_control_points(Y[kept], final[0].X[kept], box, sigma=px(opt.sigma_n))
    if opt.folds < 2:
        return X[kept], full, full, [r[0] for r in runs], {"kept": 1.0, "summary": "nonrigid kept (not cross-validated)"}
    held_out = np.stack([a.X for a in final[1:]])[fold, np.arange(len(X))]  # each point from its fold's ascent
    cap = px(opt.counterpart[-1] or opt.sigma_f[-1])  # m: farther has no counterpart
    unchecked = np.sqrt(np.sum((full.forward(Y) - held_out) ** 2, 1)) > px(opt.agreement)  # checked elsewhere
    gain = held_out_gain(M_d, Y, held_out, cap=cap, unchecked=unchecked)
    free = S(free_cells)
    free_gain, free_off = free_space_gain(layout.free, Y, free, full.forward(free), cap=cap)
    share = warp_share(Y, gain, free_gain, free_off, Y[kept], None if opt.region is None else px(opt.region))
    warp = full if share.min() == 1.0 else PiecewiseAffine.from_control_points(
        Y[kept], Y[kept] + share[:, None] * (final[0].X[kept] - Y[kept]), box, sigma=px(opt.sigma_n))
    decision = _decision(share, gain, free_gain.sum() / max(free_off.sum(), 1.0), int(unchecked.sum()),
                         opt.agreement, layout.resolution)
    return X[kept], warp, full, [r[0] for r in runs], decision


def _decision(share: np.ndarray, gain: np.ndarray, free_gain: float, unchecked: int, agreement: float,
              res: float) -> dict:
    """What of the warp was kept and why, for ALIGNMENT.json and the summary."""
    mean = float(share.mean()) if len(share) else 0.0

    def closer(px: float, what: str) -> str:
        return f"{what} {abs(px) * res * 1000:.0f} mm {'closer to' if px > 0 else 'farther from'}"

    elsewhere = f" ({unchecked} of them put more than {agreement:g} m from where they were checked)" if unchecked else ""
    evidence = (f"{closer(gain.mean(), 'control points held out of the ascent came')} the layout's walls{elsewhere}, "
                f"{closer(free_gain, 'free cells off its free space landed')} it")
    if mean == 1.0:
        text = f"nonrigid kept: {evidence}"
    elif mean == 0.0:
        text = f"similarity kept, because under the warp {evidence}"
    else:
        text = f"nonrigid kept on {100 * mean:.0f} % of the map, similarity elsewhere: under the warp {evidence}"
    return {"kept": round(mean, 4), "held_out_wall_gain_m": round(float(gain.mean()) * res, 5),
            "held_out_points": int(len(gain)), "held_out_unchecked": unchecked,
            "free_space_gain_m": round(float(free_gain) * res, 5), "summary": text}


def _ascend(Y: np.ndarray, start: np.ndarray, M_g: np.ndarray, columns: np.ndarray, layout: OccupancyMap,
            opt: OptimizeConfig, sigma_f: float) -> list[Ascent]:
    """Alg. 1 from positions ``start`` (destination px; (K, 2), or (B, K, 2) one per ascent) with the coherency
    weights of the control points' positions Y under the similarity: one ascent per row of ``columns`` (the
    points that pull), on the gradient map ``M_g`` of ``sigma_f`` (m)."""
    px = layout.metres_to_pixels
    W = coherency_weights(Y, sigma=px(opt.sigma_n))  # w_ij, fixed during the ascent
    return coherent_ascent(start, M_g, W, step=opt.step * px(sigma_f) ** 2, min_motion=px(opt.min_motion),
                           max_iteration=opt.max_iteration, columns=columns)


def _sample_cells(mask: np.ndarray, n: int) -> np.ndarray:
    """Up to ``n`` of the mask's cells (x, y), a fixed random choice."""
    xy = np.argwhere(mask)[:, ::-1].astype(float)
    return xy if len(xy) <= n else xy[np.random.default_rng(0).choice(len(xy), n, replace=False)]


def _box(S: Similarity, src_shape: tuple[int, int], dst_shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Both images in destination px, grown on every side by their largest side: where the warp is exact."""
    h, w = src_shape
    corners = np.vstack([S(np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])),
                         [[-0.5, -0.5], [dst_shape[1] - 0.5, dst_shape[0] - 0.5]]])
    lo, hi = corners.min(0), corners.max(0)
    margin = (hi - lo).max()
    return lo - margin, hi + margin


def _without_specks(m: OccupancyMap, extent: float) -> OccupancyMap:
    """The map with its specks (occupied pieces spanning less than ``extent`` m either way) unknown.

    A real sensor's depth outliers and passers-by leave specks all over its free space. No plan draws them:
    taken as walls they are control points the warp drags onto the layout's walls, and cells no placement
    explains, so that a right placement of a noisy scan looks as unexplained as a wrong one of a clean scan.
    """
    small = specks(m.occupied, m.metres_to_pixels(extent))
    if not small.any():
        return m
    grid = m.grid.copy()
    grid[small] = UNKNOWN
    return dataclasses.replace(m, grid=grid)


def _check_alignable(m: OccupancyMap, what: str) -> None:
    occupied = m.occupied
    n = np.count_nonzero(occupied)
    if n == 0:
        raise MeshmapError(m.path, f"the {what} has no occupied cells")
    rows, cols = bounding_box(occupied)  # (np.argwhere of a plan's walls: 7 ms)
    extent = float(np.hypot(rows.stop - rows.start - 1, cols.stop - cols.start - 1)) * m.resolution
    if n < MIN_OCCUPIED_CELLS or extent < MIN_EXTENT:
        raise MeshmapError(m.path, f"the {what} is too small to align ({n} occupied cells spanning {extent:.2f} m; "
                                   f"needs {MIN_OCCUPIED_CELLS} cells over {MIN_EXTENT} m)")
