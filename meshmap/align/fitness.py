"""The layout's interpretation (paper, Fig. 5): M_o -> M_d = DT(M_o) -> M_f -> M_g."""

from __future__ import annotations

import cv2
import numpy as np


FAR = 1e6  # px, the distance transform beyond the image


def distance_map(occupied: np.ndarray) -> np.ndarray:
    """M_d = DT(M_o): distance (px) of every cell to the nearest occupied cell."""
    return cv2.distanceTransform(np.where(occupied, 0, 255).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def face_distance(occupied: np.ndarray, free: np.ndarray) -> np.ndarray:
    """M_d of a layout: distance (px) of every cell to the nearest wall face, where its occupied cells
    meet the free space (or a one-pixel gap before it: anti-aliased lines).

    A sensor's wall cells straddle the wall's face, which lies half a pixel from the centres of the
    layout's cells on either side of it (its surface pixels and the inside's last ones): the distance
    to the nearer row of those centres plus half a pixel. The distance to the occupied cells' centres
    (:func:`distance_map`) would let a sensor wall sit anywhere inside a wall drawn solid and, drawn as
    its surface, half a pixel into it: the similarity's scale 0.5 % too large on a 10 m floor at
    0.05 m/px, whose outer walls are seen from inside only. Without free space next to the walls it
    is that distance.
    """
    front = _face_front(occupied, free)
    back = occupied & _grown(front)  # the occupied side
    if not back.any():
        return distance_map(occupied)
    return distance_map(front | back) + np.float32(0.5)


def _grown(mask: np.ndarray) -> np.ndarray:
    """``mask`` and its 4-neighbours."""
    return cv2.dilate(mask.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))) > 0


def _face_front(occupied: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The inside's side of a layout's wall faces: free cells next to its occupied ones, or a gap before them."""
    return _grown(occupied) & ~occupied & _grown(free)


SIDES = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])  # the way a wall face's free side looks: +x, -x, +y, -y


def sided_face_distance(occupied: np.ndarray, free: np.ndarray, thin: int = 0) -> np.ndarray:
    """:func:`face_distance` to the faces whose free side looks along each of ``SIDES``, (4, H, W) px.

    Two faces a partition apart (0.1 m) are one plateau of the distance to either, or two equal
    optima: a sensor wall's band of cells fits straddling the partition or on its far face, and a room
    scanned alone fits 1-6 % large (``benchmarks/rooms.py``). A sensor wall cell knows which way its
    free space lies (:func:`meshmap.align.optimize.free_side`); matched only to the faces looking that
    way, it is pulled back onto its own. A wall at most ``thin`` cells thick (free space again that
    close behind its face) is one surface, not two: a line drawn for a wall, 2-3 px on Halmstad's
    plans, stands for the whole wall, seen from both rooms; both its faces are faces of every side.
    """
    front = _face_front(occupied, free)
    faces, lines = [], np.zeros(occupied.shape, bool)
    for dx, dy in SIDES:
        facing = front & _shifted(occupied, dx, dy)  # the occupied cell behind it at (x - dx, y - dy)
        faces.append(facing | occupied & _shifted(facing, -dx, -dy))
        if thin:  # free space again j cells behind: a wall j - 1 cells thick (or j - 2 and a gap before it)
            line = facing & np.logical_or.reduce([_shifted(free, j * dx, j * dy) for j in range(2, thin + 2)])
            lines |= line | occupied & _shifted(line, -dx, -dy)
    out = np.empty((len(SIDES), *occupied.shape), np.float32)
    for k, face in enumerate(faces):
        face = face | lines
        out[k] = distance_map(face) + np.float32(0.5) if (face & occupied).any() else FAR
    return out


def side_of(normals: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The index into ``SIDES`` nearest each unit vector (N, 2) once turned by ``rotation`` (2 x 2), or
    ``len(SIDES)`` for a zero vector: a cell with free space either side (a wall one cell thin, seen from both)
    is on both faces."""
    normals = np.asarray(normals, float)
    side = np.argmax(normals @ np.asarray(rotation).T @ SIDES.T, axis=1)
    return np.where(normals.any(1), side, len(SIDES))


def sample_sided(fields, xy: np.ndarray, sides: np.ndarray, outside: float = 0.0) -> np.ndarray:
    """:func:`sample` of ``fields[sides[i]]`` at each point i: one field per side of ``SIDES`` and one of
    every face (:func:`side_of`)."""
    xy, sides = np.asarray(xy, float).reshape(-1, 2), np.asarray(sides)
    out = np.empty((len(xy), *np.shape(fields[0])[2:]))
    for k in np.unique(sides):
        at = sides == k
        out[at] = sample(fields[k], xy[at], outside)
    return out


def _shifted(mask: np.ndarray, dx: int, dy: int) -> np.ndarray:
    """out[y, x] = mask[y - dy, x - dx], False beyond the image."""
    out = np.zeros_like(mask)
    h, w = mask.shape
    out[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] = mask[max(-dy, 0):h - max(dy, 0),
                                                                     max(-dx, 0):w - max(dx, 0)]
    return out


def fitness_map(occupied: np.ndarray, sigma: float, M_d: np.ndarray | None = None) -> np.ndarray:
    """M_f = exp(-d^2 / 2 sigma^2) of M_d (computed from ``occupied`` unless given); sigma in px."""
    d = distance_map(occupied) if M_d is None else M_d
    return np.exp(-(d * d) / np.float32(2.0 * sigma * sigma)).astype(np.float32)


def gradient_map(M_f: np.ndarray) -> np.ndarray:
    """M_g = (dM_f/dx, dM_f/dy) per pixel (central differences; half the one-sided one at the border),
    shape (H, W, 2) float32."""
    M_f = np.asarray(M_f, np.float32)
    k = dict(ksize=1, scale=0.5, borderType=cv2.BORDER_REPLICATE)
    return cv2.merge([cv2.Sobel(M_f, cv2.CV_32F, 1, 0, **k), cv2.Sobel(M_f, cv2.CV_32F, 0, 1, **k)])


CV_MAX = 32767  # cv2.remap: fields and point blocks below SHRT_MAX per side


def sample(field: np.ndarray, xy: np.ndarray, outside: float = 0.0) -> np.ndarray:
    """Bilinear sub-pixel values of a (H, W) or (H, W, C) float32 field at points (x, y), blending
    towards ``outside`` beyond the image. Returns (N,) or (N, C)."""
    xy = np.asarray(xy, np.float32).reshape(-1, 1, 2)
    if not len(xy):
        return np.zeros((0, *field.shape[2:]))
    if max(field.shape[:2]) >= CV_MAX:
        return _sample_large(field, xy[:, 0], outside)
    blocks = [cv2.remap(field, xy[i:i + CV_MAX - 1], None, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                        borderValue=outside) for i in range(0, len(xy), CV_MAX - 1)]
    out = blocks[0] if len(blocks) == 1 else np.concatenate(blocks)
    return out.reshape(len(xy), *field.shape[2:]).astype(float)


def _sample_large(field: np.ndarray, xy: np.ndarray, outside: float) -> np.ndarray:
    """``sample`` for fields beyond cv2.remap's size limit (slower, the same blending at the border)."""
    from scipy.ndimage import map_coordinates

    rc = np.asarray(xy, float)[:, ::-1].T
    channels = field[..., None] if field.ndim == 2 else field
    out = np.stack([map_coordinates(channels[..., c], rc, order=1, mode="grid-constant", cval=outside)
                    for c in range(channels.shape[2])], -1).astype(float)
    return out[:, 0] if field.ndim == 2 else out


def mean_fitness(M_f: np.ndarray, xy: np.ndarray) -> float:
    """fitness := mean(M_f(x, y)) over the points (sec. IV-A)."""
    return float(sample(M_f, xy).mean()) if len(xy) else 0.0


def mean_fitness_from_distance(M_d: np.ndarray, xy: np.ndarray, sigma: float) -> float:
    """The same fitness with M_f = exp(-d^2 / 2 sigma^2) evaluated at the points only (sigma in px)."""
    if not len(xy):
        return 0.0
    d = sample(M_d, xy, outside=FAR)
    return float(np.exp(-d * d / (2.0 * sigma * sigma)).mean())
