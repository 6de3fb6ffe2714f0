"""Nonrigid stage (paper, sec. III-B, Alg. 1): coherent gradient ascent of the control points on M_f."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshmap.align.fitness import FAR, distance_map, sample
from meshmap.geometry import squared_distances


def coherency_weights(X: np.ndarray, sigma: float) -> np.ndarray:
    """W with w_ij = exp(-|x_i - x_j|^2 / 2 sigma_n^2), rows normalised to sum 1 (sigma in px)."""
    W = np.exp(-squared_distances(X, X) / (2.0 * sigma * sigma))
    return W / np.maximum(W.sum(-1, keepdims=True), 1e-300)


@dataclass(frozen=True)
class Ascent:
    X: np.ndarray  # (K, 2) optimised positions
    iterations: int
    converged: bool  # the largest motion fell below min_motion before max_iteration


def coherent_ascent(X: np.ndarray, M_g: np.ndarray, W: np.ndarray, step: float, min_motion: float,
                    max_iteration: int, columns: np.ndarray | None = None) -> list[Ascent]:
    """Alg. 1: dX = step * M_g(X'); dX' = W @ dX; X' += dX' until max |dx'| < min_motion (px).

    ``W`` (K, K) are the coherency weights (:func:`coherency_weights`). ``columns`` (B, K) bool gives
    a batch of B ascents of the same points, each stopped on its own: in ascent b the points j with
    ``columns[b, j]`` pull, each row of W renormalised over them, so a point outside the columns moves
    with its neighbours but never pulls them (held out of the ascent); default one ascent of every point.
    One ``Ascent`` per batch. They start from ``X``, (K, 2), or each from its own positions, (B, K, 2).
    ``step`` (px^2) turns the gradient (fitness per px) into a motion in px.
    """
    K = len(W)
    columns = np.ones((1, K), bool) if columns is None else np.asarray(columns, bool)
    B = len(columns)
    # ascent b's weights are W * columns[b] / (W @ columns[b]) by row: all B products are one of W with the
    # (K, 2B) motions masked by their columns, about 3 times faster than B products with 2 columns each
    norm = np.maximum((W @ columns.T.astype(float)).T[..., None], 1e-300)  # (B, K, 1): each row's weight over
    # the points that pull
    mask = columns[..., None].astype(float)
    # the product in float32, 2.5 times faster than in float64 (a wrong building's 2000 iterations of 600 points
    # took minutes): the gradient it spreads is float32 already (M_g, sampled by remap at float32 positions)
    W32 = W.astype(np.float32)
    Xb = np.broadcast_to(np.asarray(X, float), (B, K, 2)).copy()
    iterations, converged = np.full(B, max_iteration), np.zeros(B, bool)
    for iteration in range(1, max_iteration + 1):
        motion = (mask * (step * sample(M_g, Xb.reshape(-1, 2)).reshape(B, K, 2))).astype(np.float32)
        dX = (W32 @ motion.transpose(1, 0, 2).reshape(K, 2 * B)).reshape(K, B, 2).transpose(1, 0, 2) / norm
        dX[converged] = 0.0  # stopped ascents stay where they stopped
        Xb += dX
        done = ~converged & (np.sqrt((dX[..., 0] ** 2 + dX[..., 1] ** 2).max(-1, initial=0.0)) < min_motion)
        iterations[done], converged[done] = iteration, True
        if converged.all():
            break
    return [Ascent(x, int(n), bool(c)) for x, n, c in zip(Xb, iterations, converged)]


def wall_middle(X: np.ndarray, occupied: np.ndarray, free_distance: np.ndarray, radius: float) -> np.ndarray:
    """Each point (x, y) moved to the mean of the occupied cells within ``radius`` px of its cell that face the
    free space on its side (the way away from free space, the gradient of ``free_distance``, the distance in
    px of every cell to the nearest free one, less than 90 degrees from its own): across a wall seen from one
    side, the middle of its band of cells; of a thin wall seen from both, the middle of this side's half;
    along a wall, where it was."""
    if not len(X) or not (free_distance == 0).any():
        return X
    h, w = occupied.shape
    r = int(np.ceil(radius))
    dy, dx = np.mgrid[-r:r + 1, -r:r + 1]
    disc = dx * dx + dy * dy <= radius * radius
    x0, y0 = (np.clip(np.rint(X[:, k]).astype(int), 0, n - 1) for k, n in ((0, w), (1, h)))
    cx, cy = np.clip(x0[:, None] + dx[disc], 0, w - 1), np.clip(y0[:, None] + dy[disc], 0, h - 1)  # (K, disc)
    away = _away_from_free(free_distance, cx, cy), _away_from_free(free_distance, x0, y0)
    on = occupied[cy, cx] & ((away[0] * away[1][:, None]).sum(-1) > 0)
    n = on.sum(1)
    mean = np.c_[(on * cx).sum(1), (on * cy).sum(1)] / np.maximum(n, 1)[:, None]
    return np.where(n[:, None] > 0, mean, X)


def free_side(X: np.ndarray, free_distance: np.ndarray) -> np.ndarray:
    """Unit vectors (K, 2) from each point's cell towards the free space it faces: down the gradient of
    ``free_distance`` (px to the nearest free cell); (0, 0) where that is flat (no free space near)."""
    h, w = free_distance.shape
    x, y = (np.clip(np.rint(X[:, k]).astype(int), 0, n - 1) for k, n in ((0, w), (1, h)))
    toward = -_away_from_free(free_distance, x, y).astype(float)
    length = np.linalg.norm(toward, axis=1, keepdims=True)
    return np.divide(toward, length, out=np.zeros_like(toward), where=length > 0)


def _away_from_free(free_distance: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(..., 2): the gradient of ``free_distance`` at the cells (x, y), by central differences there only."""
    d, (h, w) = free_distance, free_distance.shape
    return np.stack([d[y, np.minimum(x + 1, w - 1)] - d[y, np.maximum(x - 1, 0)],
                     d[np.minimum(y + 1, h - 1), x] - d[np.maximum(y - 1, 0), x]], -1)


def with_counterpart(X: np.ndarray, M_d: np.ndarray, max_distance: float) -> np.ndarray:
    """Mask of points within ``max_distance`` px of an occupied cell of the target (M_d sampled at X)."""
    return sample(M_d, X, outside=FAR) <= max_distance


def cross_validation_folds(count: int, folds: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random folds of ``count`` points: (fold (count,) int, columns (1 + folds, count) bool).

    Row 0 of ``columns`` takes every point, row 1 + f every point but those of fold f, as
    ``coherency_weights`` takes them.
    """
    fold = np.random.default_rng(seed).permutation(count) % max(folds, 1)
    return fold, np.vstack([np.ones(count, bool), fold[None, :] != np.arange(folds)[:, None]])


def held_out_gain(M_d: np.ndarray, Y: np.ndarray, Y_held_out: np.ndarray, cap: float,
                  unchecked: np.ndarray | None = None) -> np.ndarray:
    """How much closer (px) each held-out point came to the target's walls under the warp than under the
    similarity: distances capped at ``cap`` px, so points without a counterpart (furniture) weigh nothing.

    The check measures where the ascent without a point put it, ``Y_held_out``; the points ``unchecked``
    (bool) are those the warp kept puts far from there (an ascent that drifts metres along the walls goes
    where each fold's does not): the check says nothing about the warp there, and they count as having
    lost their walls, -``cap``."""
    d = [np.minimum(sample(M_d, p, outside=FAR), cap) for p in (Y, Y_held_out)]
    return np.where(unchecked, -cap, d[0] - d[1]) if unchecked is not None else d[0] - d[1]


def free_space_gain(layout_free: np.ndarray, Y: np.ndarray, free_before: np.ndarray, free_after: np.ndarray,
                    cap: float) -> tuple[np.ndarray, np.ndarray]:
    """The sensor's free cells against the layout's free space, per point of Y (px): the sum over the free
    cells nearest to it of how much shallower (px, capped at ``cap``) they land in the layout's walls or
    outside under the warp (``free_after``) than under the similarity (``free_before``), and how many of
    them land off its free space either way. The ascent never looks at free space, so this is a measure
    it cannot have fitted."""
    if not len(free_before) or not len(Y):
        return np.zeros(len(Y)), np.zeros(len(Y))
    both = np.vstack([free_before, free_after])
    (c0, r0), (c1, r1) = (np.clip(np.floor(both.min(0) - cap - 2), 0, None).astype(int),
                          np.ceil(both.max(0) + cap + 3).astype(int))
    crop = layout_free[r0:r1, c0:c1]
    if not crop.size:  # everything lands beyond the layout either way
        return np.zeros(len(Y)), np.zeros(len(Y))
    depth = distance_map(crop)  # the distance to free space, exact up to ``cap`` there
    d = [np.minimum(sample(depth, p - [c0, r0], outside=FAR), cap) for p in (free_before, free_after)]
    off = (d[0] > 0) | (d[1] > 0)
    if not off.any():
        return np.zeros(len(Y)), np.zeros(len(Y))
    nearest = _nearest(free_before[off], Y)
    return (np.bincount(nearest, weights=d[0][off] - d[1][off], minlength=len(Y)),
            np.bincount(nearest, minlength=len(Y)).astype(float))


def _nearest(points: np.ndarray, sites: np.ndarray, block: int = 4096) -> np.ndarray:
    """Index of the nearest of ``sites`` (K, 2) to each point (N, 2): all pairs, a block of points at a time
    (K is the control points, a few hundred; a k-d tree would load scipy for it)."""
    return np.concatenate([squared_distances(p, sites).argmin(1)
                           for p in np.array_split(points, max(1, -(-len(points) // block)))])


def warp_share(Y: np.ndarray, gain: np.ndarray, free_gain: np.ndarray, free_off: np.ndarray, nodes: np.ndarray,
               region: float | None) -> np.ndarray:
    """Share (0 to 1) of the warp's motion to keep at each of ``nodes`` (px): 1 where, around it (Gaussian
    of ``region`` px at ``Y``), the held-out points' mean ``gain`` is positive and stays so with the free
    cells' mean ``free_gain`` (over the ``free_off`` cells off the layout's free space) added, else 0,
    smoothed with the same Gaussian so that the kept and the dropped parts join without folds. ``region``
    None decides for the whole map at once.

    The held-out points say whether the warp fits walls it was not fitted to; the free space can only
    veto it (shelves along the walls pull a warp past them): a warp that slides walls along themselves
    leaves the points' distances as they were and may still put a few free cells less deep in a wall."""
    if region is None:
        wall = gain.mean()
        return np.full(len(nodes), float(wall > 0 and wall + free_gain.sum() / max(free_off.sum(), 1.0) > 0))

    def gaussian(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.exp(-squared_distances(a, b) / (2.0 * region * region))

    G = gaussian(Y, Y)
    wall = G @ gain / G.sum(1)
    better = ((wall > 0) & (wall + G @ free_gain / np.maximum(G @ free_off, 1e-9) > 0)).astype(float)
    K = gaussian(nodes, Y)
    return (K @ better) / np.maximum(K.sum(1), 1e-300)
