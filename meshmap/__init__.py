"""meshmap: indoor 3D scans to 2D occupancy maps, aligned to floor plans.

Coordinate conventions, used throughout the package:

* Images and grids are indexed ``[row, col]`` with row 0 at the top.
* Points in pixels are ``(x, y) = (col, row)``, origin at the centre of the
  top-left pixel.
* Metric map coordinates follow ROS ``map_server``: ``origin`` is the metric
  position of the lower-left corner of the lower-left pixel, x to the right,
  y up. ``OccupancyMap.pixel_to_world`` / ``world_to_pixel`` convert.
* Heights (z) are metres above the detected floor.
"""

import functools

from meshmap.errors import MeshmapError

__all__ = ["MeshmapError", "OccupancyMap"]
__version__ = "0.1.0"


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 over meshmap's own sources: what other code made (a fix between releases, an edited checkout) is
    made again, not reused (a batch's results, the plans read and kept: the version alone stayed 0.1.0 while
    --room changed its meaning)."""
    import hashlib
    from pathlib import Path

    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def __getattr__(name: str):
    """``OccupancyMap`` on first use: importing the package loads no numpy, so the command line can
    configure the numerical libraries before they load (see :mod:`meshmap.cli`)."""
    if name != "OccupancyMap":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from meshmap.occupancy import OccupancyMap

    globals()[name] = OccupancyMap  # once imported, an ordinary attribute
    return OccupancyMap
