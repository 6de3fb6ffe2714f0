"""Similarity transforms (rotation, uniform scale, translation) of pixel points (x, y)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Similarity:
    """``matrix`` (3x3) takes homogeneous source pixels to destination pixels."""

    matrix: np.ndarray

    @classmethod
    def from_params(cls, scale: float, angle: float, tx: float = 0.0, ty: float = 0.0) -> "Similarity":
        """``angle`` in radians, counter-clockwise in (x, y) = (col, row) coordinates."""
        c, s = scale * np.cos(angle), scale * np.sin(angle)
        return cls(np.array([[c, -s, tx], [s, c, ty], [0.0, 0.0, 1.0]]))

    @classmethod
    def fit(cls, src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None,
            scale_bounds: tuple[float, float] = (0.0, np.inf)) -> "Similarity":
        """Least-squares similarity taking ``src`` onto ``dst`` (Umeyama), optionally weighted, its scale
        clamped to ``scale_bounds``."""
        return cls.fitter(src, weights, scale_bounds)(dst)

    @classmethod
    def fitter(cls, src: np.ndarray, weights: np.ndarray | None = None,
               scale_bounds: tuple[float, float] = (0.0, np.inf)) -> Callable[[np.ndarray], "Similarity"]:
        """:meth:`fit` from ``src`` to any ``dst``, what depends on ``src`` alone computed once (an ascent fits
        the same points at every step)."""
        src = np.asarray(src, float)
        w = np.full(len(src), 1.0 / len(src)) if weights is None else np.asarray(weights, float) / np.sum(weights)
        mu_s = w @ src
        a = src - mu_s
        wa = a * w[:, None]
        var = float(wa.ravel() @ a.ravel())

        def fit(dst: np.ndarray) -> "Similarity":
            dst = np.asarray(dst, float)
            mu_d = w @ dst
            b = dst - mu_d
            # complex form: dst ~ z * src with z = scale * exp(i angle), z = sum w conj(a) b / var
            z = complex(wa.ravel() @ b.ravel(), wa[:, 0] @ b[:, 1] - wa[:, 1] @ b[:, 0]) / var
            lo, hi = scale_bounds  # (min and max, not np.clip: ten times faster on one number, every ascent step)
            z = z / abs(z) * min(max(abs(z), lo), hi) if abs(z) > 0 else complex(lo, 0.0)
            m = np.array([[z.real, -z.imag], [z.imag, z.real]])
            t = mu_d - m @ mu_s
            return cls(np.array([[m[0, 0], m[0, 1], t[0]], [m[1, 0], m[1, 1], t[1]], [0.0, 0.0, 1.0]]))

        return fit

    @property
    def scale(self) -> float:
        return float(np.hypot(self.matrix[0, 0], self.matrix[1, 0]))

    @property
    def rotation(self) -> np.ndarray:
        """The 2 x 2 rotation alone (the linear part without its scale)."""
        return self.matrix[:2, :2] / self.scale

    @property
    def angle(self) -> float:
        return float(np.arctan2(self.matrix[1, 0], self.matrix[0, 0]))

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, float)
        return xy @ self.matrix[:2, :2].T + self.matrix[:2, 2]

    def inverse(self) -> "Similarity":
        return Similarity(np.linalg.inv(self.matrix))
