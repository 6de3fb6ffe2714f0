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
    gy, gx = np.mgrid[0:h + step:step, 0:w + step:step].astype(float)
    src = alignment.inverse(np.c_[gx.ravel(), gy.ravel()]).reshape(*gx.shape, 2).astype(np.float32)
    full = cv2.resize(src, (gx.shape[1] * step, gx.shape[0] * step), interpolation=cv2.INTER_LINEAR)[:h, :w]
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
