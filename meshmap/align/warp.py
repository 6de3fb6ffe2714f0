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

The triangulation is OpenCV's (``cv2.Subdiv2D``, already loaded), not scipy's: importing
scipy.spatial costs a third of a second of every ``meshmap align`` command. Where the
Delaunay triangulation is not unique (four control points on a circle: corners on the
pixel grid often are), either valid choice may be taken.
"""

from __future__ import annotations

import cv2
import numpy as np

from meshmap.geometry import squared_distances


class PiecewiseAffine:
    """Displacement field from ``nodes`` (M, 2) with ``displacements`` (M, 2), anchors included."""

    def __init__(self, nodes: np.ndarray, displacements: np.ndarray, triangles: np.ndarray | None = None):
        self.nodes = np.asarray(nodes, float)
        self.displacements = np.asarray(displacements, float)
        self.tri = Delaunay(self.nodes, triangles)  # ``triangles``: a saved one (see :func:`is_delaunay`)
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
            logw = -squared_distances(anchors, src) / (2.0 * sigma * sigma)
            w = np.exp(logw - logw.max(1, keepdims=True))
            anchor_disp = (w @ disp) / w.sum(1, keepdims=True)
        else:
            anchor_disp = np.zeros_like(anchors)
        return cls(np.vstack([src, anchors]), np.vstack([disp, anchor_disp]))

    def _locate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The points clipped to the box, their triangles and barycentric coordinates there."""
        q = np.clip(p, self.lo, self.hi)
        return q, *self.tri.locate(q)  # on the box boundary, rounding may leave a point just off its triangle

    def _displacement(self, s: np.ndarray, lam: np.ndarray) -> np.ndarray:
        return np.einsum("ni,nij->nj", lam, self.displacements[self.tri.simplices[s]])

    def displacement(self, p: np.ndarray) -> np.ndarray:
        return self._displacement(*self._locate(p)[1:])

    def forward(self, p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, float).reshape(-1, 2)
        return p + self.displacement(p)

    def inverse(self, q: np.ndarray, tol: float = 1e-6, max_iteration: int = 50) -> np.ndarray:
        q = np.asarray(q, float).reshape(-1, 2)
        p = q - self.displacement(q)
        for _ in range(max_iteration):
            clipped, s, lam = self._locate(p)  # once for the residual and the Jacobian
            r = p + self._displacement(s, lam) - q
            if np.abs(r).max(initial=0.0) < tol:
                break
            J = np.broadcast_to(np.eye(2), (len(p), 2, 2)).copy()
            inside = (clipped[:, 0] == p[:, 0]) & (clipped[:, 1] == p[:, 1])
            J[inside] += self.jacobians[s[inside]]
            p = p - _solve2(J, r)
        return p


def _solve2(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solve the stacked 2x2 systems J x = r in closed form."""
    a, b, c, d = J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1]
    det = a * d - b * c
    return np.c_[d * r[:, 0] - b * r[:, 1], a * r[:, 1] - c * r[:, 0]] / det[:, None]


class Delaunay:
    """The Delaunay triangulation of ``points`` (N, 2) by ``cv2.Subdiv2D``, with scipy.spatial.Delaunay's
    ``simplices`` (S, 3) and barycentric ``transform`` (S, 3, 2): lambda_{0,1} = T[:2] (p - T[2]).

    ``simplices``, when given (a saved triangulation), are taken as they are. Raises ValueError when the
    points span no triangle (fewer than three distinct, or collinear).
    """

    def __init__(self, points: np.ndarray, simplices: np.ndarray | None = None):
        points = np.asarray(points, float).reshape(-1, 2)
        if len(points) < 3 or not np.isfinite(points).all():
            raise ValueError(f"{len(points)} points, or not finite")
        simplices = self._triangulate(points) if simplices is None else np.asarray(simplices, int)
        r = points[simplices]  # (S, 3, 2)
        A = np.stack([r[:, 0] - r[:, 2], r[:, 1] - r[:, 2]], -1)  # columns r0 - r2, r1 - r2
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        keep = det != 0  # float32 rounding can make a sliver of three nearly collinear points
        if not keep.any():
            raise ValueError("the points are collinear")
        self.points, self.simplices, A, det = points, simplices[keep], A[keep], det[keep]
        inverse = np.stack([np.stack([A[:, 1, 1], -A[:, 0, 1]], -1), np.stack([-A[:, 1, 0], A[:, 0, 0]], -1)], 1)
        self.transform = np.concatenate([inverse / det[:, None, None], r[keep, 2][:, None, :]], 1)
        self._start = None  # the walk's first guesses and the triangles' neighbours, on the first locate

    @staticmethod
    def _triangulate(points: np.ndarray) -> np.ndarray:
        # moved and scaled (which changes no Delaunay triangle) to span 0 to 2^16: float32, Subdiv2D's
        # precision, resolves the most from the corner, and its in-circle test's tolerance is absolute
        extent = float(np.ptp(points, axis=0).max())
        p = np.ascontiguousarray((points - points.min(0)) * (2.0 ** 16 / max(extent, 1e-300)), np.float32)
        # Subdiv2D starts from a triangle around its rectangle: a rectangle far larger than the points keeps
        # that triangle's corners out of the circles of their hull's flat triangles, which it would drop
        reach = 1000 * 2 ** 16
        subdiv = cv2.Subdiv2D((-reach, -reach, 2 * reach, 2 * reach))
        subdiv.insert(p)
        triangles = subdiv.getTriangleList()  # the corners' coordinates, without the outer virtual vertices
        if not len(triangles):
            raise ValueError("the points are collinear")
        # corners back to point indices (a point inserted twice is the first of them)
        keys = p.view(np.int64).ravel()
        order = np.argsort(keys, kind="stable")
        corner = np.ascontiguousarray(np.asarray(triangles, np.float32).reshape(-1, 2)).view(np.int64).ravel()
        return order[np.searchsorted(keys[order], corner)].reshape(-1, 3)

    def barycentric(self, s: np.ndarray, q: np.ndarray) -> np.ndarray:
        """(N, 3) barycentric coordinates of the points ``q`` (N, 2) in their triangles ``s`` (N,)."""
        T = np.take(self.transform, s, axis=0)  # (np.take, the products and sums written out: twice as fast as
        # fancy indexing, einsum and a sum over an axis of two, to the bit)
        dx, dy = q[:, 0] - T[:, 2, 0], q[:, 1] - T[:, 2, 1]
        lam = np.empty((len(T), 3))
        lam[:, 0] = T[:, 0, 0] * dx + T[:, 0, 1] * dy
        lam[:, 1] = T[:, 1, 0] * dx + T[:, 1, 1] * dy
        lam[:, 2] = 1.0 - (lam[:, 0] + lam[:, 1])
        return lam

    def locate(self, q: np.ndarray, eps: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
        """The triangle of each point (N, 2) and the point's barycentric coordinates (N, 3) in it, by a walk
        towards it from a coarse raster's guess (the visibility walk, which ends on a Delaunay
        triangulation); a point outside the triangles gets the one at the edge it lies beyond."""
        q = np.asarray(q, float).reshape(-1, 2)
        if self._start is None:
            self._start, self.neighbors = self._raster(), _neighbours(self.simplices)
        raster, origin, cell = self._start
        ij = np.clip(((q - origin) / cell).astype(int), 0, np.array(raster.shape[::-1]) - 1)
        s = raster[ij[:, 1], ij[:, 0]]
        todo, found = np.arange(len(q)), np.empty((len(q), 3))
        for _ in range(len(self.simplices) + 1):
            lam = self.barycentric(s[todo], q[todo])
            worst = lam.argmin(1)
            nxt = self.neighbors[s[todo], worst]
            move = (lam[np.arange(len(todo)), worst] < -eps) & (nxt >= 0)
            found[todo[~move]] = lam[~move]
            todo = todo[move]
            s[todo] = nxt[move]
            if not len(todo):
                return s, found
        found[todo] = self.barycentric(s[todo], q[todo])  # a walk that went round in circles: where it is
        return s, found

    def _raster(self, size: int = 256) -> tuple[np.ndarray, np.ndarray, float]:
        """Each cell of a grid over the points: a triangle near it, where the walk starts."""
        origin = self.points.min(0)
        cell = max(float((self.points.max(0) - origin).max()) / (size - 1), 1e-12)
        raster = np.zeros((size, size), np.int32)
        corners = np.rint((self.points[self.simplices] - origin) / cell).astype(np.int32)
        for k, triangle in enumerate(corners):
            cv2.fillConvexPoly(raster, triangle, k)
        return raster, origin, cell


def _neighbours(simplices: np.ndarray) -> np.ndarray:
    """(S, 3): the triangle across the edge opposite each corner, -1 on the hull."""
    edges = np.sort(np.stack([simplices[:, [1, 2, 0]], simplices[:, [2, 0, 1]]], -1).reshape(-1, 2), 1)
    keys = edges[:, 0] * (simplices.max() + 1) + edges[:, 1]
    order = np.argsort(keys, kind="stable")
    pair = np.flatnonzero(keys[order][1:] == keys[order][:-1])  # an inner edge is in exactly two triangles
    out = np.full(len(keys), -1)
    out[order[pair]], out[order[pair + 1]] = order[pair + 1] // 3, order[pair] // 3
    return out.reshape(-1, 3)


def is_delaunay(points: np.ndarray, triangles: np.ndarray, reference: np.ndarray, tolerance: float = 1e-9) -> bool:
    """Whether ``triangles`` (S, 3) of ``points`` are a Delaunay triangulation as ``reference`` is (one
    of the points' Delaunay triangulations): as many, indices in range, covering the same area, and no
    point inside any triangle's circumcircle by more than ``tolerance`` of its radius. Where four points
    are cocircular either split passes."""
    t = np.asarray(triangles)
    if t.shape != np.shape(reference) or t.min(initial=0) < 0 or t.max(initial=0) >= len(points):
        return False

    def area(tri: np.ndarray) -> np.ndarray:
        a, b, c = (points[tri[:, k]] for k in range(3))
        return np.abs((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])) / 2

    areas = area(t)
    if (areas == 0).any() or not np.isclose(areas.sum(), area(np.asarray(reference)).sum(), rtol=1e-9):
        return False
    a, b, c = (points[t[:, k]] for k in range(3))
    d = 2 * (a[:, 0] * (b[:, 1] - c[:, 1]) + b[:, 0] * (c[:, 1] - a[:, 1]) + c[:, 0] * (a[:, 1] - b[:, 1]))
    sq = [(p * p).sum(1) for p in (a, b, c)]
    centre = np.c_[sq[0] * (b[:, 1] - c[:, 1]) + sq[1] * (c[:, 1] - a[:, 1]) + sq[2] * (a[:, 1] - b[:, 1]),
                   sq[0] * (c[:, 0] - b[:, 0]) + sq[1] * (a[:, 0] - c[:, 0]) + sq[2] * (b[:, 0] - a[:, 0])] / d[:, None]
    radius = np.hypot(*(a - centre).T)
    return all((np.hypot(*(points[None, :, :] - centre[i:i + 256, None, :]).transpose(2, 0, 1))
                >= radius[i:i + 256, None] * (1 - tolerance)).all() for i in range(0, len(t), 256))
