"""Raster layouts: ROS map YAML + image, or a bare image read with the ROS trinary rule."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.layouts import Layout, LayoutOptions
from meshmap.occupancy import FREE, UNKNOWN, OccupancyMap


def read_raster(path: Path, options: LayoutOptions) -> Layout:
    """A ROS map YAML or a bare image (which needs ``options.resolution``) as a layout."""
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    m = OccupancyMap.load(path, options.resolution)
    return layout_from_map(m, "ros" if path.suffix.lower() in {".yaml", ".yml"} else "image")


def layout_from_map(m: OccupancyMap, fmt: str, page_is_outside: bool = False, **fields) -> Layout:
    """A layout whose walls are the map's occupied cells and inside its free cells.

    ``page_is_outside``: free space reaching the image border is a drawing's blank page,
    not a room, and becomes outside (unknown in ``map``).
    """
    if page_is_outside:
        m.grid = _border_free_unknown(m.grid)
    outside = _reaches_border(~m.free & ~m.occupied)
    return Layout(m, m.occupied, m.free, outside, np.zeros(m.shape, bool), format=fmt, **fields)


def _border_free_unknown(grid: np.ndarray) -> np.ndarray:
    free = (grid == FREE).astype(np.uint8)
    out = grid.copy()
    out[_reaches_border(free.astype(bool))] = UNKNOWN
    return out


def _reaches_border(mask: np.ndarray) -> np.ndarray:
    """The 4-connected components of ``mask`` that touch the image border."""
    _, comp = cv2.connectedComponents(mask.astype(np.uint8), connectivity=4)
    edge = np.unique(np.concatenate([comp[0], comp[-1], comp[:, 0], comp[:, -1]]))
    return np.isin(comp, edge[edge > 0])
