"""Nonrigid stage (paper, sec. III-B, Alg. 1): coherent gradient ascent of the control points on M_f."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshmap.align.fitness import FAR, GradientMap, sample


def coherency_weights(X: np.ndarray, sigma: float) -> np.ndarray:
    """W with w_ij = exp(-|x_i - x_j|^2 / 2 sigma_n^2), rows normalised to sum 1 (sigma in px)."""
    d2 = ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1)
    W = np.exp(-d2 / (2.0 * sigma * sigma))
    return W / W.sum(1, keepdims=True)


@dataclass(frozen=True)
class Ascent:
    X: np.ndarray  # (K, 2) optimised positions
    iterations: int
    converged: bool  # the largest motion fell below min_motion before max_iteration


def coherent_ascent(X: np.ndarray, M_g: GradientMap, W: np.ndarray, step: float, min_motion: float,
                    max_iteration: int) -> Ascent:
    """Alg. 1: dX = step * M_g(X'); dX' = W @ dX; X' += dX' until max |dx'| < min_motion (px).

    ``step`` (px^2) turns the gradient (fitness per px) into a motion in px.
    """
    X = np.array(X, float)
    for iteration in range(1, max_iteration + 1):
        dX = W @ (step * M_g(X))
        X += dX
        if np.sqrt((dX * dX).sum(1).max(initial=0.0)) < min_motion:
            return Ascent(X, iteration, True)
    return Ascent(X, max_iteration, False)


def with_counterpart(X: np.ndarray, M_d: np.ndarray, max_distance: float) -> np.ndarray:
    """Mask of points within ``max_distance`` px of an occupied cell of the target (M_d sampled at X)."""
    return sample(M_d, X, outside=FAR) <= max_distance
