"""Layouts as occupancy maps: ROS YAML or images as they are, SVG and DXF drawings rasterised."""

from __future__ import annotations

from pathlib import Path

from meshmap.errors import MeshmapError
from meshmap.occupancy import OccupancyMap

DEFAULT_RESOLUTION = 0.02  # m per pixel for rasterised drawings


def load_layout(path: str | Path, resolution: float | None = None, svg_unit: float = 0.02,
                svg_flip_y: bool = False, dxf_layers: str | None = None, dxf_unit: float | None = None) -> OccupancyMap:
    """Read a layout; ``resolution`` is needed for bare images and sets the raster of drawings."""
    path = Path(path)
    if resolution is not None and not resolution > 0:  # NaN too
        raise MeshmapError(path, f"the layout resolution must be a positive number of metres per pixel, got {resolution}")
    raster = DEFAULT_RESOLUTION if resolution is None else resolution
    suffix = path.suffix.lower()
    if suffix == ".svg":
        from meshmap.align.svg import rasterise_svg

        return rasterise_svg(path, raster, unit=svg_unit, flip_y=svg_flip_y)
    if suffix == ".dxf":
        from meshmap.align.dxf import rasterise_dxf

        return rasterise_dxf(path, raster, layers=dxf_layers, unit=dxf_unit)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    return OccupancyMap.load(path, resolution)
