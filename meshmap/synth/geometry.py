"""Vectorised building blocks of the synthetic mesh: subdivided quads, rectangles and boundary runs.

All functions work in the plan's local metric frame: cell ``(row, col)`` of an
``(H, W)`` grid spans ``x in [col, col + 1] * res``, ``y in [H - row - 1, H - row] * res``,
z up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Z = np.array([0.0, 0.0, 1.0])


@dataclass
class Quads:
    """A batch of parallelograms ``o + a u + b v`` (a, b in [0, 1]) facing ``u x v``.

    Each quad is subdivided into ``nu x nv`` cells of two triangles.
    """

    o: np.ndarray  # (Q, 3)
    u: np.ndarray  # (Q, 3)
    v: np.ndarray  # (Q, 3)

    def __len__(self) -> int:
        return len(self.o)

    @staticmethod
    def concat(parts: list["Quads"]) -> "Quads":
        parts = [p for p in parts if len(p)]
        if not parts:
            e = np.zeros((0, 3))
            return Quads(e, e, e)
        return Quads(*(np.concatenate([getattr(p, k) for p in parts]) for k in "ouv"))

    @property
    def normals(self) -> np.ndarray:
        n = np.cross(self.u, self.v)
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)

    def shifted(self, dz: float) -> "Quads":
        """The quads raised by ``dz``."""
        return Quads(self.o + [0.0, 0.0, dz], self.u, self.v)

    def clip_z(self, bottom: float, top: float | None) -> "Quads":
        """The parts between heights ``bottom`` and ``top`` (None: no limit).

        Horizontal quads are kept or dropped whole; the others must have their
        height along ``v`` (walls, box sides), which is cut to the range.
        """
        top = np.inf if top is None else top
        z0 = self.o[:, 2]
        z1 = z0 + self.v[:, 2]
        flat = (self.u[:, 2] == 0) & (self.v[:, 2] == 0)
        if not np.all(flat | ((self.u[:, 2] == 0) & (self.v[:, 2] > 0))):
            raise ValueError("clip_z needs horizontal quads or quads rising along v")
        lo, hi = np.maximum(z0, bottom), np.minimum(z1, top)
        keep = np.where(flat, (z0 >= bottom) & (z0 <= top), hi > lo + 1e-9)
        cut = ~flat & ((lo > z0) | (hi < z1))  # the others stay bit for bit as they were
        o, v = self.o.copy(), self.v.copy()
        o[cut, 2], v[cut, 2] = lo[cut], hi[cut] - lo[cut]
        return Quads(o[keep], self.u[keep], v[keep])

    def mesh(self, face_size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Triangulate with cells of at most ``face_size`` metres a side.

        Returns
        -------
        vertices : (V, 3) float
        faces : (F, 3) int64, counter-clockwise seen from the normal side
        vertex_quad, face_quad : (V,), (F,) int64
            The quad each vertex / face comes from.
        """
        q_count = len(self)
        nu = np.maximum(1, np.ceil(np.linalg.norm(self.u, axis=1) / face_size - 1e-9)).astype(np.int64)
        nv = np.maximum(1, np.ceil(np.linalg.norm(self.v, axis=1) / face_size - 1e-9)).astype(np.int64)
        n_vert = (nu + 1) * (nv + 1)
        v_off = np.concatenate([[0], np.cumsum(n_vert)[:-1]])
        vq = np.repeat(np.arange(q_count), n_vert)
        k = np.arange(int(n_vert.sum())) - v_off[vq]
        i, j = k // (nv[vq] + 1), k % (nv[vq] + 1)
        verts = self.o[vq] + (i / nu[vq])[:, None] * self.u[vq] + (j / nv[vq])[:, None] * self.v[vq]
        n_cell = nu * nv
        fq = np.repeat(np.arange(q_count), n_cell)
        c = np.arange(int(n_cell.sum())) - np.concatenate([[0], np.cumsum(n_cell)[:-1]])[fq]
        i, j = c // nv[fq], c % nv[fq]
        v00 = v_off[fq] + i * (nv[fq] + 1) + j
        v10 = v00 + nv[fq] + 1
        tris = np.stack([np.stack([v00, v10, v10 + 1], 1), np.stack([v00, v10 + 1, v00 + 1], 1)], 1)
        return verts, tris.reshape(-1, 3), vq, np.repeat(fq, 2)


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of True along axis 1: ``(line, start, stop)`` with ``stop`` exclusive."""
    m = np.pad(mask.astype(np.int8), ((0, 0), (1, 1)))
    d = np.diff(m, axis=1)
    line, start = np.nonzero(d == 1)
    _, stop = np.nonzero(d == -1)
    return line, start, stop


def rectangles(mask: np.ndarray) -> np.ndarray:
    """Cover a boolean raster with disjoint axis-aligned rectangles.

    Row runs with identical column spans in consecutive rows are merged.
    Returns (N, 4) int rows ``(r0, r1, c0, c1)``, ``r1``/``c1`` exclusive.
    """
    row, c0, c1 = runs(mask)
    if len(row) == 0:
        return np.zeros((0, 4), np.int64)
    order = np.lexsort((row, c1, c0))
    row, c0, c1 = row[order], c0[order], c1[order]
    new = np.ones(len(row), bool)
    new[1:] = (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1]) | (row[1:] != row[:-1] + 1)
    group = np.cumsum(new) - 1
    first = np.nonzero(new)[0]
    r1 = np.zeros(len(first), np.int64)
    np.maximum.at(r1, group, row + 1)
    return np.stack([row[first], r1, c0[first], c1[first]], 1)


def horizontal_quads(rects: np.ndarray, shape: tuple[int, int], res: float, z: float | np.ndarray,
                     up: bool) -> Quads:
    """Quads over cell rectangles at height ``z``, facing up (floors) or down (ceilings, undersides)."""
    h = shape[0]
    r0, r1, c0, c1 = (rects[:, k].astype(float) for k in range(4))
    n = len(rects)
    z = np.broadcast_to(np.asarray(z, float), (n,))
    o = np.stack([c0 * res, (h - r1) * res, z], 1)
    ex = np.stack([(c1 - c0) * res, np.zeros(n), np.zeros(n)], 1)
    ey = np.stack([np.zeros(n), (r1 - r0) * res, np.zeros(n)], 1)
    return Quads(o, ex, ey) if up else Quads(o, ey, ex)


def boundary_quads(solid: np.ndarray, view: np.ndarray, res: float, z0: float, z1: float) -> Quads:
    """Vertical quads on the cell edges between ``solid`` cells and ``view`` cells.

    Each quad faces into the ``view`` cell and spans heights ``[z0, z1]``;
    collinear edges are merged into one quad per maximal run.
    """
    h, w = solid.shape
    s = np.pad(solid, 1)
    v = np.pad(view, 1)
    parts = []
    # vertical cell edges x = c * res between cells (r, c-1) and (r, c); runs along rows
    for normal, mask in (((1, 0), s[1:-1, :-1] & v[1:-1, 1:]), ((-1, 0), v[1:-1, :-1] & s[1:-1, 1:])):
        c, r0, r1 = runs(mask.T)
        x = c * res
        ya, yb = (h - r1) * res, (h - r0) * res
        parts.append(_segments(np.stack([x, ya], 1), np.stack([x, yb], 1), normal, z0, z1))
    # horizontal cell edges y = (h - r) * res between cells (r-1, c) and (r, c); runs along columns
    for normal, mask in (((0, -1), s[:-1, 1:-1] & v[1:, 1:-1]), ((0, 1), v[:-1, 1:-1] & s[1:, 1:-1])):
        r, c0, c1 = runs(mask)
        y = (h - r) * res
        parts.append(_segments(np.stack([c0 * res, y], 1), np.stack([c1 * res, y], 1), normal, z0, z1))
    return Quads.concat(parts)


def _segments(a: np.ndarray, b: np.ndarray, normal: tuple[int, int], z0: float, z1: float) -> Quads:
    """Vertical quads on segments ``a``-``b`` facing ``normal``: ``u = z x n`` runs along the segment."""
    n = len(a)
    u_dir = np.array([-normal[1], normal[0]], float)
    start = np.where(((a - b) @ u_dir < 0)[:, None], a, b)
    length = np.abs((b - a) @ u_dir)
    o = np.column_stack([start, np.full(n, z0)])
    u = np.column_stack([length[:, None] * u_dir, np.zeros(n)])
    v = np.tile([0.0, 0.0, z1 - z0], (n, 1))
    return Quads(o, u, v)


def boxes(lo: np.ndarray, hi: np.ndarray, bottom: bool = False) -> Quads:
    """Axis-aligned boxes ``lo``-``hi`` (N, 3) as top + four sides (+ bottom), facing outwards."""
    n = len(lo)
    if n == 0:
        return Quads.concat([])
    x0, y0, z0 = lo.T
    x1, y1, z1 = hi.T
    zero = np.zeros(n)
    dx = np.stack([x1 - x0, zero, zero], 1)
    dy = np.stack([zero, y1 - y0, zero], 1)
    dz = np.stack([zero, zero, z1 - z0], 1)
    parts = [
        Quads(np.stack([x0, y0, z1], 1), dx, dy),  # top, +z
        Quads(np.stack([x0, y0, z0], 1), dx, dz),  # -y
        Quads(np.stack([x1, y1, z0], 1), -dx, dz),  # +y
        Quads(np.stack([x1, y0, z0], 1), dy, dz),  # +x
        Quads(np.stack([x0, y1, z0], 1), -dy, dz),  # -x
    ]
    if bottom:
        parts.append(Quads(np.stack([x0, y0, z0], 1), dy, dx))  # -z
    return Quads.concat(parts)
