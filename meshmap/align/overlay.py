"""The overlay picture (paper, Fig. 6 style): layout in grey, warped sensor map in colour, motion arrows."""

from __future__ import annotations

import cv2
import numpy as np

from meshmap.align.alignment import Alignment
from meshmap.align.similarity import Similarity
from meshmap.occupancy import OccupancyMap

OCCUPIED_BGR = (40, 40, 220)
FREE_BGR = (200, 235, 200)
ARROW_BGR = (200, 90, 0)


def render_overlay(sensor: OccupancyMap, layout: OccupancyMap, alignment: Alignment, step: int = 4) -> np.ndarray:
    """A BGR image in layout pixels. The inverse warp is evaluated every ``step`` px and interpolated."""
    h, w = layout.shape
    canvas = cv2.cvtColor((layout.grid // 2 + 100).astype(np.uint8), cv2.COLOR_GRAY2BGR)
    full = _inverse_map(alignment, h, w, step)
    warped = cv2.remap(sensor.grid, full[..., 0], full[..., 1], cv2.INTER_NEAREST,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=205)
    canvas[warped == 254] = (0.5 * canvas[warped == 254] + 0.5 * np.array(FREE_BGR)).astype(np.uint8)
    canvas[warped == 0] = OCCUPIED_BGR
    start = Similarity(alignment.similarity)(alignment.control_points)
    for (x0, y0), (x1, y1) in zip(start, alignment.destinations):
        cv2.arrowedLine(canvas, (int(round(x0)), int(round(y0))), (int(round(x1)), int(round(y1))), ARROW_BGR,
                        1, cv2.LINE_AA, tipLength=0.3)
        cv2.circle(canvas, (int(round(x1)), int(round(y1))), 2, ARROW_BGR, -1, cv2.LINE_AA)
    return canvas


def _inverse_map(alignment: Alignment, h: int, w: int, step: int) -> np.ndarray:
    """(h, w, 2) float32 source px of every layout pixel centre: the inverse at layout px (k * step, l * step),
    bilinearly interpolated in between (exact where the alignment is affine)."""
    ny, nx = (h - 1) // step + 2, (w - 1) // step + 2  # nodes up to and beyond the last pixel
    gy, gx = np.mgrid[0:ny, 0:nx] * float(step)
    coarse = alignment.inverse(np.c_[gx.ravel(), gy.ravel()]).reshape(ny, nx, 2)

    def weights(n: int, nodes: int) -> tuple[np.ndarray, np.ndarray]:
        u = np.arange(n) / step
        k = np.minimum(u.astype(int), nodes - 2)
        return k, (u - k)[:, None]

    ky, ty = weights(h, ny)
    kx, tx = weights(w, nx)
    rows = coarse[ky] * (1.0 - ty[..., None]) + coarse[ky + 1] * ty[..., None]  # (h, nx, 2), small
    full = np.empty((h, w, 2), np.float32)
    for r in range(0, h, 512):  # bands: no full-size float64 temporaries
        band = rows[r:r + 512]
        full[r:r + 512] = band[:, kx] * (1.0 - tx) + band[:, kx + 1] * tx
    return full
