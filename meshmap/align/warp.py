"""The nonrigid stage's transformation model: piece-wise affine on a Delaunay triangulation.

Inside the convex hull of the control points the displacement field is the paper's
piece-wise affine interpolation of the control points' motions. To define the
mapping everywhere, the triangulation is extended to a ring of anchor points on a
box around everything that will be mapped (both images, with a margin); each
anchor's displacement is the coherency-weighted average (Gaussian of sigma_n) of
the control points' displacements, so between the hull and the box the field is a
smooth, piece-wise affine continuation. Beyond the box the displacement of the
nearest box point is kept (constant extension), so the mapping is continuous on
the whole plane. The inverse is exact: Newton's method on the piece-wise affine
forward map, which converges in a few steps where the map does not fold.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay


class PiecewiseAffine:
    """Displacement field from ``nodes`` (M, 2) with ``displacements`` (M, 2), anchors included."""

    def __init__(self, nodes: np.ndarray, displacements: np.ndarray):
        self.nodes = np.asarray(nodes, float)
        self.displacements = np.asarray(displacements, float)
        self.tri = Delaunay(self.nodes)
        self.lo, self.hi = self.nodes.min(0), self.nodes.max(0)
        T = self.tri.transform[:, :2, :]  # barycentric: lambda_{0,1} = T (p - r)
        d = self.displacements[self.tri.simplices]  # (S, 3, 2)
        D = np.stack([d[:, 0] - d[:, 2], d[:, 1] - d[:, 2]], -1)  # (S, 2, 2) columns d0 - d2, d1 - d2
        self.jacobians = np.einsum("sij,sjk->sik", D, T)  # grad of the displacement per simplex

    @classmethod
    def from_control_points(cls, src: np.ndarray, dst: np.ndarray, box: tuple[np.ndarray, np.ndarray],
                            sigma: float, anchors_per_side: int = 8) -> "PiecewiseAffine":
        """Control points ``src`` moved to ``dst``; anchors on ``box`` = (lo, hi) corners, in px."""
        lo, hi = np.minimum(box[0], src.min(0, initial=np.inf)), np.maximum(box[1], src.max(0, initial=-np.inf))
        t = np.linspace(0.0, 1.0, anchors_per_side + 1)[:-1]
        edges = [np.c_[lo[0] + t * (hi[0] - lo[0]), np.full_like(t, lo[1])],
                 np.c_[np.full_like(t, hi[0]), lo[1] + t * (hi[1] - lo[1])],
                 np.c_[hi[0] - t * (hi[0] - lo[0]), np.full_like(t, hi[1])],
                 np.c_[np.full_like(t, lo[0]), hi[1] - t * (hi[1] - lo[1])]]
        anchors = np.vstack(edges)
        disp = dst - src
        if len(src):
            logw = -((anchors[:, None, :] - src[None, :, :]) ** 2).sum(-1) / (2.0 * sigma * sigma)
            w = np.exp(logw - logw.max(1, keepdims=True))
            anchor_disp = (w @ disp) / w.sum(1, keepdims=True)
        else:
            anchor_disp = np.zeros_like(anchors)
        return cls(np.vstack([src, anchors]), np.vstack([disp, anchor_disp]))

    def _locate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.clip(p, self.lo, self.hi)
        s = self.tri.find_simplex(q)
        bad = s < 0  # on the box boundary, rounding can miss every simplex
        if bad.any():
            s[bad] = self.tri.find_simplex(q[bad], tol=1e-6)
            s[s < 0] = 0
        return q, s

    def displacement(self, p: np.ndarray) -> np.ndarray:
        q, s = self._locate(p)
        T = self.tri.transform[s]
        lam = np.einsum("nij,nj->ni", T[:, :2, :], q - T[:, 2, :])
        lam = np.c_[lam, 1.0 - lam.sum(1)]
        return np.einsum("ni,nij->nj", lam, self.displacements[self.tri.simplices[s]])

    def forward(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, float).reshape(-1, 2)
        return p + self.displacement(p)

    def inverse(self, q: np.ndarray, tol: float = 1e-6, max_iteration: int = 50) -> np.ndarray:
        q = np.asarray(q, float).reshape(-1, 2)
        p = q - self.displacement(q)
        for _ in range(max_iteration):
            r = p + self.displacement(p) - q
            if np.abs(r).max(initial=0.0) < tol:
                break
            clipped, s = self._locate(p)
            J = np.broadcast_to(np.eye(2), (len(p), 2, 2)).copy()
            inside = np.all(clipped == p, axis=1)
            J[inside] += self.jacobians[s[inside]]
            p = p - _solve2(J, r)
        return p


def _solve2(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solve the stacked 2x2 systems J x = r in closed form."""
    a, b, c, d = J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1]
    det = a * d - b * c
    return np.c_[d * r[:, 0] - b * r[:, 1], a * r[:, 1] - c * r[:, 0]] / det[:, None]
