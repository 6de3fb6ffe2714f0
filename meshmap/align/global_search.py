"""Global stage: a similarity from the sensor map to the layout without a starting guess.

Rotation hypotheses come from the maps' wall-orientation spectra (the circular
cross-correlation of their gradient-orientation histograms, mod 180 deg, each peak
taken both ways round); around each, a correlative search over angles x log-spaced
scales finds the best translations of every candidate by one FFT over all
translations on a coarse fitness map of the layout (the best and the local maxima
nearly as good: a room scanned alone fits every room of its size, and each is kept
to be refined, judged and listed). A hypothesis scores the mean
fitness of the sensor's walls minus ``free_weight`` times the share of the sensor's
free space that lands on layout walls or outside: walls alone reward a partial scan
squeezed into any room whose walls it can reach, free space does not fit there. The free
space scored is what lies within the sensor's own walls (:func:`walled_in`): what a depth camera saw through
windows and glass fans out beyond them, lands outside the building when the scan is placed right, and made a
copy shrunk into a bigger room score better than the right placement. The
best hypotheses are refined at full resolution by a similarity-constrained gradient
ascent on finer fitness maps (of the distance to the layout's wall faces, the last
only for the sensor's walls next to its free space) and ranked by the same score.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

import cv2
import numpy as np

from meshmap.align.config import SearchConfig
from meshmap.align.fitness import distance_map, fitness_map, gradient_map, mean_fitness, sample, sample_sided, side_of
from meshmap.align.hints import Hints
from meshmap.align.similarity import Similarity
from meshmap.geometry import smooth_1d

WORKERS = 2  # threads of the coarse correlations: on 2 cores they cut the coarse search by a quarter to a third (E5)
COVER = 0.5  # m (layout): --near's point lies within this of the cells the scan explored (beyond how far the scan's
# middle lies from them): the user knows a point of the place scanned, so a placement in the next room is no answer


@dataclass(frozen=True)
class Hypothesis:
    similarity: Similarity
    score: float  # walls - free_weight * (1 - free), at the finest refinement sigma
    walls: float = 0.0  # mean fitness of the sensor's occupied cells
    free: float = 0.0  # share of the sensor's free cells landing on the layout's free space
    outside: bool = False  # kept although the user's hint rules it out (none refined stays in it)


def global_search(sensor_xy: np.ndarray, sensor_free_xy: np.ndarray, layout_occupied: np.ndarray,
                  layout_free: np.ndarray, layout_distance: Callable[[], np.ndarray], nominal_scale: float, res: float,
                  cfg: SearchConfig, hints: Hints = Hints(), sensor_wall_xy: np.ndarray | None = None,
                  sensor_wall_sides: np.ndarray | None = None,
                  layout_sided: Callable[[], np.ndarray] | None = None,
                  middle: np.ndarray | None = None) -> list[Hypothesis]:
    """Best similarity hypotheses, best first, taking sensor pixels to layout pixels.

    ``sensor_xy`` (N, 2) are the sensor's occupied cells, ``sensor_free_xy`` (M, 2) its free
    cells (those within its own walls: :func:`walled_in`), ``sensor_wall_xy`` the occupied cells next
    to its free space (the walls it saw, fitted by the last refinement; default and when empty: all
    occupied cells);
    ``layout_distance`` gives the layout's distance M_d (px) to its wall faces (called when the refinements need
    it: the coarse search does not, and it may be computed meanwhile). With ``layout_sided``, giving
    the distance to the faces looking along each of :data:`~meshmap.align.fitness.SIDES`
    (:func:`~meshmap.align.fitness.sided_face_distance`; called when the last refinement needs it, so that it
    may be computed meanwhile), and ``sensor_wall_sides``, unit vectors from
    each of ``sensor_wall_xy`` to the free space it faces ((0, 0): free either side), the last refinement
    matches each wall cell to the faces looking its way only (a partition's two faces would pull a wall's band
    of cells onto its middle), one with free space either side to every face.
    ``nominal_scale`` is the resolutions' ratio (sensor px size / layout px size) and
    ``res`` the layout's metres per pixel. ``middle`` (sensor px) is the point ``--room``'s region must hold,
    the middle a placement is printed and named by (default: the explored cells' mean).
    """
    pts = subsample(sensor_xy, cfg.max_points)
    free_pts = subsample(sensor_free_xy, cfg.max_points)
    same = _Duplicates(pts, tolerance=cfg.distinct / res)
    near = _Near(hints, sensor_xy, sensor_free_xy, nominal_scale, res, cfg, middle) if hints.placed else None
    coarse = _coarse_search(sensor_xy, sensor_free_xy, layout_occupied, layout_free, nominal_scale, res, cfg, hints,
                            near)
    # a floor of look-alike rooms: every room a small scan fits is a hypothesis (the coarse score is flat among them)
    hyps = same.drop(coarse, cfg.hypotheses, cfg.max_hypotheses, cfg.alike)
    # ... and the likeliest scales get hypotheses of their own: at 0.32 m cells a scan shrunk to half fits among a
    # floor's many walls as well as at its own size, and those placements can fill the list (held out: in 11 of 114
    # right-building cases the right one was found and not kept)
    lo, hi = np.log(cfg.known_scale_range) + [-1e-9, 1e-9]  # (the search's scales are these ends' exp(log))
    hyps = same.merge(hyps, same.drop([h for h in coarse if lo <= np.log(h.similarity.scale / nominal_scale) <= hi],
                                      cfg.likely))
    bounds = cfg.scale_bounds(nominal_scale)
    F = layout_free.astype(np.float32)
    seen = sensor_wall_xy is not None and len(sensor_wall_xy)
    walls = subsample(sensor_wall_xy, cfg.max_points) if seen else pts
    sides = None if not seen or sensor_wall_sides is None or layout_sided is None else \
        subsample(sensor_wall_sides, cfg.max_points)  # (the same choice of points as the walls')
    M_d = layout_distance()
    for k, sigma in enumerate(cfg.refine_sigmas):
        last, step = k == len(cfg.refine_sigmas) - 1, (sigma / res) ** 2
        # the last, finest fit only to the walls the sensor saw: clutter and the far side of thick walls pull it
        # off; each on the faces looking its way, where the sensor says that
        fit, normals = (walls, sides) if last else (pts, None)
        M_f = fitness_map(layout_occupied, sigma / res, M_d=M_d) if normals is None else \
            fitness_map(None, sigma / res, M_d=np.concatenate([layout_sided(), M_d[None]]))
        M_g = gradient_map(M_f) if normals is None else [gradient_map(m) for m in M_f]
        # a blur k times the finest's is k times smoother: k times fewer points climb it as surely (the finer fits
        # go on from there), though never fewer than ``coarse_points``; each is scored on all points (the finest,
        # the sided one among them, climbs on all)
        climb = subsample(fit, max(int(np.ceil(len(fit) / (sigma / cfg.refine_sigmas[-1]))), cfg.coarse_points))
        hyps = [_refine(h.similarity, fit, free_pts, M_f, M_g, F, step, bounds, cfg.free_weight, normals, climb)
                for h in hyps]
        if near is not None:  # a refinement that slid out of the hint is no answer to it (unless none stays in:
            # then the hint's lower bars do not apply to them)
            hyps = [h for h in hyps if near(h.similarity)] or [dataclasses.replace(h, outside=True) for h in hyps]
        hyps = same.drop(hyps, cfg.keep, cfg.max_keep, 1 - cfg.ambiguity)
    return hyps


def walled_in(occupied: np.ndarray, free: np.ndarray, core: float, gap: float = 2.0,
              open_sides: int = 1, step: int = 1) -> np.ndarray:
    """The sensor's free cells within its own walls: without the free space that leaked beyond them.

    A depth camera sees the floor behind windows, glass walls and open doors from poses near them: free
    space fans out beyond the walls as far as its range reaches. Placed where it truly is, the fan lands
    outside the building or across a wall, where the search's free-space term counts it against the right
    placement; a copy of the scan shrunk into a bigger room tucks it inside (heldout.py's degraded one-room
    scans: 16 % of a room's free cells outside the building at its truth). A free cell is inside when at
    most ``open_sides`` of the four rays along the axes from it leave the explored area (meet an unknown
    cell open to the map's border, or the border) before they meet a wall (an occupied cell, grown by
    ``gap`` px to close a ragged wall's pinholes): a room's cells meet walls all round but for a gap, a
    leak's meet one only back towards the room. Unknown cells enclosed by known ones (floor unseen under
    furniture, clutter's shadows) open no ray. The inside is closed by ``core`` px (what stands in a room is
    within it) and opened by twice that (the neck of a fan, the strip along a wall a ray slipped past, are
    not), and the free cells within twice ``core`` of it are kept: a room's own up to its walls. All the
    free cells when nothing is inside (a scan too small or too open to have one). With ``step`` > 1 all this
    is done on blocks of ``step`` x ``step`` cells (a block is a wall where any of its cells is, else free
    where any is; lengths in cells as given), a quarter of the time at 2: the rays need no finer cells.
    """
    if step > 1:
        h, w = free.shape
        H, W = -(-h // step), -(-w // step)
        occ, fr = (cv2.resize(np.pad(m, ((0, H * step - h), (0, W * step - w))).view(np.uint8) * np.uint8(255),
                              (W, H), interpolation=cv2.INTER_AREA) > 0 for m in (occupied, free))  # any of a block
        inside = walled_in(occ, fr & ~occ, core / step, gap / step, open_sides)
        return free & cv2.resize(inside.view(np.uint8), (W * step, H * step),
                                 interpolation=cv2.INTER_NEAREST)[:h, :w].view(bool)
    unknown = ~(occupied | free)
    count, labels = cv2.connectedComponents(unknown.view(np.uint8), connectivity=4)
    open_label = np.zeros(count, bool)
    open_label[np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]]] = True
    open_label[0] = False  # the known cells
    wall = distance_map(occupied) <= gap
    stop = wall | open_label[labels]  # a wall, or unexplored open to the border
    inside = free & ~wall & (_rays_open(stop, wall) <= open_sides)  # a free cell in a grown wall would stop its
    inside |= free & wall & (distance_map(inside) <= gap)  # own rays, but on a room's side of it, it is in the room
    depth = distance_map(distance_map(inside) > core)  # into the inside grown by core: > core is its closing
    inside &= depth > 2 * core
    return free & (distance_map(inside) <= 2 * core) if inside.any() else free


def _rays_open(stop: np.ndarray, wall: np.ndarray) -> np.ndarray:
    """How many of the four rays along the axes from each cell meet the border, or a ``stop`` cell that is no
    ``wall``, before a wall: per axis the index of the next stop ahead and the last behind, each ray's end."""
    opened, open_stop = np.zeros(stop.shape, np.uint8), ~wall
    for axis in (0, 1):
        n = stop.shape[axis]
        index = np.arange(n, dtype=np.int32).reshape((-1, 1) if axis == 0 else (1, -1))
        ends = np.pad(open_stop, [(1, 1), (0, 0)] if axis == 0 else [(0, 0), (1, 1)], constant_values=True)  # the
        # border opens either way; index k of the map is k + 1 here
        back = (slice(None, None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, None, -1))
        ahead = np.minimum.accumulate(np.where(stop, index, np.int32(n))[back], axis=axis)[back] + 1
        behind = np.maximum.accumulate(np.where(stop, index, np.int32(-1)), axis=axis) + 1
        opened += np.take_along_axis(ends, ahead, axis)
        opened += np.take_along_axis(ends, behind, axis)
    return opened


def orientation_spectrum(occupied: np.ndarray, blur: float = 1.5, bins: int = 180) -> np.ndarray:
    """Histogram of wall orientations (mod 180 deg) weighted by gradient magnitude, unit sum; the gradient of the
    map blurred by a Gaussian of ``blur`` px."""
    img = cv2.GaussianBlur(occupied.astype(np.float32), (0, 0), blur)
    gx = cv2.Sobel(img, cv2.CV_32F, 1, 0)
    gy = cv2.Sobel(img, cv2.CV_32F, 0, 1)
    mag = cv2.magnitude(gx, gy)  # np.hypot: 15 ms more on a 1600 px plan
    keep = mag > 0.05 * mag.max()
    theta = np.mod(np.arctan2(gy[keep], gx[keep]), np.pi)
    hist = np.bincount((theta / np.pi * bins).astype(int) % bins, weights=mag[keep], minlength=bins)
    hist = smooth_1d(hist, 1.0, mode="wrap")
    return hist / max(hist.sum(), 1e-12)


def rotation_hypotheses(sensor_occupied: np.ndarray, layout_occupied: np.ndarray, count: int,
                        blur: tuple[float, float], clip: float) -> np.ndarray:
    """Angles (radians) that bring the sensor's wall orientations onto the layout's, both ways round: the
    ``count`` highest peaks of the two spectra's circular correlation, each at least half the highest.

    ``blur`` (px of each map, the sensor's first) is the same length on both, so that a wall's staircase of
    pixels counts as the wall it draws: at 1.5 px a slanted wall of a plan drawn at 0.02 m/px (a 0.05 m
    drawing scaled up) was a staircase of steps along the axes, its own orientation a tenth of theirs (the
    search reads both at 0.05 m cells, blurred by 1.5: :func:`orientation_map`). The
    layout's spectrum is clipped at ``clip`` of its peak, so that it says which orientations its walls take
    more than how much of each: lines a plan draws along its page's axes (dimension chains closing strips off,
    a box round the building) outweighed a five-fold floor's slanted walls, whose rotations fell under half
    the highest peak and were never searched.
    """
    hs, hl = orientation_spectrum(sensor_occupied, blur[0]), orientation_spectrum(layout_occupied, blur[1])
    hl = np.minimum(hl, clip * hl.max())
    bins = len(hs)
    corr = np.real(np.fft.ifft(np.conj(np.fft.fft(hs)) * np.fft.fft(hl)))  # corr[k] = sum hs[i] hl[i + k]
    peaks = np.flatnonzero((corr >= np.roll(corr, 1)) & (corr > np.roll(corr, -1)) & (corr >= 0.5 * corr.max()))
    peaks = peaks[np.argsort(-corr[peaks])][:count]
    angles = peaks * np.pi / bins
    return np.concatenate([angles, angles + np.pi])


class _Near:
    """``--near``: whether a similarity puts the scan's explored middle within the radius of the point and the
    scan covers the point (the cell landing on it within ``reach`` sensor px of an explored one, ``COVER``);
    ``--room`` (``Hints.within``): whether it puts the middle on the room's pixels.
    Explored cells are those of the coarse search's grid (sensor px), the middle is theirs (of the free space
    the search scores: floor seen through a window is no place the user was)."""

    def __init__(self, hints: Hints, sensor_xy: np.ndarray, sensor_free_xy: np.ndarray, nominal_scale: float,
                 res: float, cfg: SearchConfig, middle: np.ndarray | None = None):
        cell = nominal_scale * res / cfg.coarse_cell  # coarse cells per sensor px
        self.explored = np.vstack([_unique_cells(sensor_xy, cell), _unique_cells(sensor_free_xy, cell)])
        self.centre = self.explored.mean(0)
        # --room: the middle a placement is named by lands in the room (default: the explored cells' mean)
        self.within, self.middle = hints.within, self.centre if middle is None else np.asarray(middle, float)
        self.point, self.radius = (None, 0.0) if hints.near is None else (np.asarray(hints.near, float), hints.radius)
        off = np.sqrt(((self.explored - self.centre) ** 2).sum(1).min())  # how far the middle lies from them
        self.reach = off + COVER / res / nominal_scale

    def __call__(self, sim: Similarity) -> bool:
        if self.within is not None:
            col, row = np.rint(sim(self.middle[None])[0]).astype(int)
            h, w = self.within.shape
            return bool(0 <= row < h and 0 <= col < w and self.within[row, col])
        if np.hypot(*(sim(self.centre[None])[0] - self.point)) > self.radius:
            return False
        q = sim.inverse()(self.point[None])[0]
        return bool(np.sqrt(((self.explored - q) ** 2).sum(1).min()) <= self.reach)


def _coarse_search(sensor_xy, sensor_free_xy, layout_occupied, layout_free, nominal_scale, res,
                   cfg: SearchConfig, hints: Hints = Hints(), near: _Near | None = None) -> list[Hypothesis]:
    factor = cfg.coarse_cell / res  # layout px per coarse cell, nominally
    h, w = layout_occupied.shape
    size = (max(1, round(w / factor)), max(1, round(h / factor)))  # (cols, rows)
    small = cv2.resize(layout_occupied.astype(np.float32), size, interpolation=cv2.INTER_AREA) > 0
    F = cv2.resize(layout_free.astype(np.float32), size, interpolation=cv2.INTER_AREA)  # free share per cell
    ratio = np.array([w / size[0], h / size[1]])  # the coarse map's true layout px per cell, per axis
    M_f = fitness_map(small, cfg.sigma / cfg.coarse_cell)
    if hints.rotation is None:
        (sensor, sensor_blur), (layout, layout_blur) = (orientation_map(m, r, cfg) for m, r in (
            (_rasterise(sensor_xy), nominal_scale * res), (layout_occupied, res)))
        base = rotation_hypotheses(sensor, layout, cfg.max_orientations, (sensor_blur, layout_blur),
                                   cfg.orientation_clip)
        offsets = np.deg2rad(np.arange(-cfg.angle_span, cfg.angle_span + 1e-9, cfg.angle_step))
    else:
        base = np.array([hints.rotation])
        offsets = np.arange(-hints.tolerance, hints.tolerance + 1e-9, np.deg2rad(cfg.angle_step))
    angles = (base[:, None] + offsets[None, :]).ravel()
    lo, hi = cfg.scale_range
    scales = nominal_scale * np.exp(np.arange(np.log(lo), np.log(hi) + 1e-9, np.log1p(cfg.scale_step)))
    cell = nominal_scale / factor
    occ, free = _unique_cells(sensor_xy, cell), _unique_cells(sensor_free_xy, cell)
    centre = np.vstack([occ, free]).mean(0)  # of the explored cells: the centre a placement is judged by
    if near is not None and near.within is not None:
        centre = near.middle  # (--room's: the one it is named by)
    # --near's point and radius in coarse cells, the reach of the scan's cover in sensor px
    target = None if near is None or near.point is None else (near.point / ratio, near.radius / ratio.mean(), near.reach)
    within = None if hints.within is None else cv2.dilate(  # the room's coarse cells, and those touching them
        (cv2.resize(hints.within.astype(np.float32), size, interpolation=cv2.INTER_AREA) > 0).view(np.uint8),
        np.ones((3, 3), np.uint8)).view(bool)
    found, floor = [], -np.inf
    with ThreadPoolExecutor(WORKERS) as pool, _opencv_threads(1):  # the angles' DFTs side by side
        for scale in scales[np.argsort(np.abs(np.log(scales / nominal_scale)), kind="stable")]:  # the likeliest first
            found += _correlate(occ, free, angles, scale, M_f, F, ratio, cfg.free_weight, target, centre, pool,
                                cfg.peaks, cfg.distinct / cfg.coarse_cell, cfg.alike, floor, within)
            best = max((h.score for h in found), default=-np.inf) + cfg.free_weight  # in the correlation's units
            floor = best - cfg.alike * abs(best)  # lesser peaks below it are never kept: none is looked for
    return found


def _correlate(occ: np.ndarray, free: np.ndarray, angles: np.ndarray, scale: float, M_f: np.ndarray,
               F: np.ndarray, ratio: np.ndarray, free_weight: float, near: tuple[np.ndarray, float] | None,
               centre: np.ndarray, pool: ThreadPoolExecutor, peaks: int = 1, spacing: float = 1.0, close: float = 0.0,
               floor: float = -np.inf, within: np.ndarray | None = None) -> list[Hypothesis]:
    """For each angle, the translation maximising the coarse score of the sensor's cells and up to ``peaks`` - 1
    more that do locally, within ``close`` of it and above ``floor`` (:func:`_peaks`, ``spacing`` in coarse cells;
    one FFT each).

    The score is linear in the maps, so walls on ``M_f`` and free space on the layout's free
    share ``F`` are one correlation of the sum of both weighted spectra. ``scale`` is layout
    px per sensor px, ``ratio`` the layout px per coarse cell along x and y; ``near`` (a point and
    a radius in coarse cells), when given, keeps only translations that put the sensor's
    ``centre`` (sensor px) within the radius of the point and whose explored cells (``occ`` and ``free``)
    cover it: the cell landing on the point lies within the reach (sensor px) of one of them; ``within`` (a mask
    of coarse cells) instead keeps those putting the centre on one of its cells.
    """
    pts = np.vstack([occ, free])
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    x = scale / ratio[0] * (c * pts[:, 0] - s * pts[:, 1])  # coarse cells
    y = scale / ratio[1] * (s * pts[:, 0] + c * pts[:, 1])
    x0, y0 = x.min(1, keepdims=True), y.min(1, keepdims=True)
    ix, iy = np.rint(x - x0).astype(int), np.rint(y - y0).astype(int)
    th, tw = iy.max() + 1, ix.max() + 1
    H, W = M_f.shape
    shape = (cv2.getOptimalDFTSize(H + th), cv2.getOptimalDFTSize(W + tw))
    # OpenCV's float32 DFTs (packed real spectra, only the template's rows transformed first): 1.5 times
    # numpy's, which is slower in float32 than in float64
    k = np.arange(len(angles))[:, None]
    maps, templates, weights = [cv2.dft(_padded(m, shape), nonzeroRows=H) for m in (M_f, F)], [], []
    for part, weight in ((slice(0, len(occ)), 1.0), (slice(len(occ), None), free_weight)):
        t = np.zeros((len(angles), th, tw), bool)
        t[k, iy[:, part], ix[:, part]] = True
        templates.append(t)  # each cell once, weighed by the count of its angle's cells in the spectra's sum
        weights.append(weight / np.maximum(np.count_nonzero(t.reshape(len(angles), -1), axis=1), 1))
    corr = np.empty((len(angles), *shape), np.float32)

    def correlate(first: int) -> None:  # every WORKERS-th angle from ``first``: OpenCV's DFTs release the GIL
        padded = np.zeros(shape, np.float32)
        for a in range(first, len(angles), WORKERS):
            products = []
            for m, t in zip(maps, templates):
                padded[:th, :tw] = t[a]
                products.append(cv2.mulSpectrums(m, cv2.dft(padded, nonzeroRows=th), 0, conjB=True))
            spectrum = cv2.addWeighted(products[0], weights[0][a], products[1], weights[1][a], 0.0)
            corr[a] = cv2.idft(spectrum, flags=cv2.DFT_REAL_OUTPUT | cv2.DFT_SCALE)

    list(pool.map(correlate, range(WORKERS)))  # (list: a worker's exception is raised here)
    corr = corr.reshape(len(angles), -1)
    cx = scale / ratio[0] * (c[:, 0] * centre[0] - s[:, 0] * centre[1]) - x0[:, 0]  # the centre's template cell
    cy = scale / ratio[1] * (s[:, 0] * centre[0] + c[:, 0] * centre[1]) - y0[:, 0]
    if within is not None:  # the translations (dx, dy) taking the centre's cell onto a cell of the room
        ry, rx = np.nonzero(within)
        dy, dx = (ry[None, :] - np.rint(cy)[:, None]).astype(int), (rx[None, :] - np.rint(cx)[:, None]).astype(int)
        allowed = np.zeros(corr.shape, bool)
        allowed[np.broadcast_to(k, dy.shape), (dy % shape[0]) * shape[1] + dx % shape[1]] = True
        corr = np.where(allowed, corr, -np.inf)
    if near is not None:  # the translations (dx, dy) taking the centre's cell within the radius of the point ...
        (px, py), r, reach = near
        oy, ox = np.mgrid[-np.ceil(r):np.ceil(r) + 1, -np.ceil(r):np.ceil(r) + 1].reshape(2, -1)
        disc = ox ** 2 + oy ** 2 <= max(r, 0.5) ** 2
        dy, dx = np.rint(py - cy)[:, None] + oy[disc], np.rint(px - cx)[:, None] + ox[disc]  # (angles, disc)
        # ... that land a cell the scan explored, or one within its reach, on the point: template cell (tx, ty)
        grown = int(np.ceil(reach * scale / ratio.mean()))
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grown + 1, 2 * grown + 1))
        explored = np.stack([cv2.dilate((a | b).astype(np.uint8), kernel)
                             for a, b in zip(*templates)]).astype(bool)
        tx, ty = np.rint(px - dx).astype(int), np.rint(py - dy).astype(int)
        at = (tx >= 0) & (tx < tw) & (ty >= 0) & (ty < th)
        angle = np.broadcast_to(k, at.shape)
        covers = np.zeros_like(at)
        covers[at] = explored[angle[at], ty[at], tx[at]]
        allowed = np.zeros(corr.shape, bool)
        allowed[angle[covers],
                ((dy.astype(int) % shape[0]) * shape[1] + dx.astype(int) % shape[1])[covers]] = True
        corr = np.where(allowed, corr, -np.inf)
    out = []
    for k, i in _peaks(corr.reshape(len(angles), *shape), peaks, spacing, close, floor):
        dy, dx = np.unravel_index(i, shape)
        dy = dy - shape[0] if dy > shape[0] - th else dy
        dx = dx - shape[1] if dx > shape[1] - tw else dx
        # coarse cell (ix + dx, iy + dy) <- sensor point; coarse cell centre k is layout px (k + 0.5) * ratio - 0.5
        sim = Similarity.from_params(scale, angles[k], (dx - x0[k, 0] + 0.5) * ratio[0] - 0.5,
                                     (dy - y0[k, 0] + 0.5) * ratio[1] - 0.5)
        out.append(Hypothesis(sim, float(corr[k, i]) - free_weight))
    return out


def _peaks(corr: np.ndarray, count: int, spacing: float, close: float,
           floor: float = -np.inf) -> list[tuple[int, int]]:
    """Each image's best value and, where it reaches ``floor``, up to ``count`` - 1 more local maxima within
    ``close`` (a share of the best's magnitude) of it and above ``floor``, none within ``spacing`` cells of a
    better one (the images wrap round, as the circular correlations they are), as (image, flat index) pairs.

    A floor of look-alike rooms has one peak per room a small scan fits: the best alone would drop every
    room but one before anything judged them. Only values near the best are looked at, so a scan with one
    sharp peak costs what the best alone does.
    """
    n, H, W = corr.shape
    flat = corr.reshape(n, -1)
    best = flat.argmax(1)
    top = flat[np.arange(n), best]
    found = np.isfinite(top)  # -inf: every translation ruled out by a --near hint
    rich = found & (top >= floor) & (count > 1)
    out = [(int(k), int(best[k])) for k in np.flatnonzero(found & ~rich)]
    if not rich.any():
        return out
    rich = np.flatnonzero(rich)
    r, i = np.nonzero(flat[rich] >= np.maximum(top[rich] - close * np.abs(top[rich]), floor)[:, None])
    k = rich[r]
    v = flat[k, i]
    y, x = np.divmod(i, W)
    local = np.ones(len(i), bool)  # a shoulder of a better peak is no room of its own
    for dy, dx in ((0, 1), (0, -1), (1, 0), (-1, 0)):
        local &= v >= corr[k, (y + dy) % H, (x + dx) % W]
    k, i, y, x, v = k[local], i[local], y[local], x[local], v[local]
    order = np.lexsort((-v, k))  # by image, best first
    k, i, y, x = k[order], i[order], y[order], x[order]
    alive = np.ones(len(k), bool)
    for _ in range(count):  # greedy: each image's best still alive, then nothing within the spacing of it
        first = np.flatnonzero(alive)[np.unique(k[alive], return_index=True)[1]] if alive.any() else []
        if not len(first):
            break
        out += list(zip(k[first].tolist(), i[first].tolist()))
        pick = np.full((n, 2), np.nan)
        pick[k[first]] = np.c_[y[first], x[first]]
        d = np.abs(np.c_[y, x] - pick[k])
        d = np.minimum(d, np.array([H, W]) - d)  # round the wrap
        alive &= ~(np.hypot(*d.T) <= spacing)  # NaN (an image with no pick left) compares False
    return out


def _refine(sim: Similarity, pts: np.ndarray, free_pts: np.ndarray, M_f: np.ndarray, M_g: np.ndarray,
            F: np.ndarray, step: float, scale_bounds: tuple[float, float], free_weight: float,
            normals: np.ndarray | None, climb: np.ndarray) -> Hypothesis:
    """The hypothesis of ``sim`` climbed on the points ``climb`` (``pts`` or some of them; with ``normals``,
    ``pts``), scored on ``pts``."""
    sim = similarity_ascent(sim, climb, M_g, step, scale_bounds, normals=normals)
    walls = mean_fitness(M_f, sim(pts)) if normals is None else \
        float(sample_sided(M_f, sim(pts), side_of(normals, sim.rotation)).mean())
    free = mean_fitness(F, sim(free_pts))
    return Hypothesis(sim, walls - free_weight * (1.0 - free), walls, free)


def similarity_ascent(sim: Similarity, pts: np.ndarray, M_g: np.ndarray, step: float,
                      scale_bounds: tuple[float, float], min_motion: float = 0.05,
                      max_iteration: int = 200, normals: np.ndarray | None = None) -> Similarity:
    """Gradient ascent of the mean fitness with every point's motion constrained to one similarity
    whose scale stays within ``scale_bounds`` (shrinking a map onto a few walls also raises its fitness).

    With ``normals`` (unit vectors, source frame: each point's free side) ``M_g`` is one gradient map per
    side of :data:`~meshmap.align.fitness.SIDES` and a last one of every face, and each point climbs the one
    its normal turns to (:func:`~meshmap.align.fitness.side_of`)."""
    fit, y = Similarity.fitter(pts, scale_bounds=scale_bounds), sim(pts)
    for _ in range(max_iteration):
        g = sample(M_g, y) if normals is None else sample_sided(M_g, y, side_of(normals, sim.rotation))
        new = fit(y + step * g)
        moved = new(pts)
        if np.abs(moved - y).max() < min_motion:
            return new
        sim, y = new, moved
    return sim


class _Duplicates:
    """Hypotheses are the same when they place the sensor's points within ``tolerance`` px of each other."""

    def __init__(self, pts: np.ndarray, tolerance: float):
        mu, sd = pts.mean(0), pts.std(0)
        self.probe = mu + np.array([[0, 0], [sd[0], 0], [-sd[0], 0], [0, sd[1]], [0, -sd[1]]])
        self.tolerance = tolerance

    def drop(self, hyps: list[Hypothesis], limit: int, most: int = 0, close: float = 0.0) -> list[Hypothesis]:
        """Best first, each hypothesis kept only if it differs from every better one: the ``limit`` best
        and, up to ``most`` in all, any more scoring within ``close`` (a share of the best's magnitude) of the best."""
        hyps, most = sorted(hyps, key=lambda h: -h.score), max(limit, most)
        if not hyps or not most:
            return []
        bar = hyps[0].score - close * abs(hyps[0].score)
        placed = self._placed(hyps)
        kept = [0]
        for i in range(1, len(hyps)):
            if len(kept) == most or (len(kept) >= limit and hyps[i].score < bar):
                break
            if self._differ(placed[i:i + 1], placed[kept]).all():
                kept.append(i)
        return [hyps[i] for i in kept]

    def merge(self, hyps: list[Hypothesis], more: list[Hypothesis]) -> list[Hypothesis]:
        """``hyps`` and those of ``more`` that differ from every one of them, in that order."""
        if not hyps or not more:
            return hyps + more
        new = self._differ(self._placed(more), self._placed(hyps)).all(1)
        return hyps + [h for h, n in zip(more, new) if n]

    def _differ(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(len(a), len(b)) bool: whether each of the placements ``a`` differs from each of ``b`` (probes, px)."""
        return np.abs(a[:, None] - b[None]).max((2, 3)) > self.tolerance

    def _placed(self, hyps: list[Hypothesis]) -> np.ndarray:
        """Where each hypothesis puts the probes: (N, probes, 2) px."""
        M = np.stack([h.similarity.matrix for h in hyps])
        return np.einsum("nij,pj->npi", M[:, :2, :2], self.probe) + M[:, None, :2, 2]


@contextmanager
def _opencv_threads(n: int):
    """OpenCV's own threads set to ``n`` meanwhile: its parallel loops inside each small DFT fight the workers
    that run whole DFTs side by side (two workers with OpenCV's two threads each: 1.3 times one, not 2). The
    setting is the process's: what else runs meanwhile (the pipeline's second core) runs with it too."""
    before = cv2.getNumThreads()
    cv2.setNumThreads(n)
    try:
        yield
    finally:
        cv2.setNumThreads(before)


def _padded(image: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    out = np.zeros(shape, np.float32)
    out[:image.shape[0], :image.shape[1]] = image
    return out


def subsample(xy: np.ndarray, n: int) -> np.ndarray:
    """``n`` of the points (all when fewer), the same ones on every call."""
    if len(xy) <= n:
        return xy
    return xy[np.random.default_rng(0).choice(len(xy), n, replace=False)]


def _unique_cells(xy: np.ndarray, cell: float) -> np.ndarray:
    """One point per occupied cell of size ``1/cell`` source px (its centre), to weigh walls, not clutter."""
    if not len(xy):
        return xy.reshape(0, 2)
    ij = np.floor(xy * cell).astype(int)
    lo = ij.min(0)
    grid = np.zeros(tuple(ij.max(0) - lo + 1), bool)  # a raster, not np.unique: free space has 1e5-1e6 cells
    grid[ij[:, 0] - lo[0], ij[:, 1] - lo[1]] = True
    return (np.argwhere(grid) + lo + 0.5) / cell


def orientation_map(occupied: np.ndarray, res: float, cfg: SearchConfig) -> tuple[np.ndarray, float]:
    """The map whose wall orientations are read (one finer than ``orientation_cell`` at that cell: a cell is
    occupied if any of its pixels is) and the blur (px of it) that is ``orientation_blur``."""
    k = cfg.orientation_cell / res
    if k > 1:  # (an E5 layout's spectrum at 0.02 m/px took 50 ms of the command, at 0.05 m 8 ms)
        size = (max(1, round(occupied.shape[1] / k)), max(1, round(occupied.shape[0] / k)))
        res *= occupied.shape[1] / size[0]  # (the cell as resized, near orientation_cell)
        occupied = cv2.resize(occupied.astype(np.float32), size, interpolation=cv2.INTER_AREA) > 0
    return occupied, cfg.orientation_blur / res


def _rasterise(xy: np.ndarray) -> np.ndarray:
    ij = np.rint(xy).astype(int)
    ij -= ij.min(0)
    out = np.zeros((ij[:, 1].max() + 1, ij[:, 0].max() + 1), bool)
    out[ij[:, 1], ij[:, 0]] = True
    return out
