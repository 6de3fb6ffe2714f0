"""Align a partial, noisy, possibly bent sensor map to a building layout (paper, sec. III).

Points are (x, y) = (col, row) pixels as everywhere in meshmap; the alignment maps
sensor (source) pixels to layout (destination) pixels. Lengths in the configuration
are metres (see :mod:`meshmap.align.config` for which map's) and become pixels
through the maps' ``metres_to_pixels``, here and nowhere else.

The entry point :func:`align` lives in :mod:`meshmap.align.pipeline`. The names below
are imported on first use, so that the command-line parser (``meshmap.align.commands``)
does not pay for threadpoolctl and the alignment's modules before a command runs.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from meshmap.align.alignment import Alignment
    from meshmap.align.config import AlignConfig, OptimizeConfig, PointsConfig, SearchConfig, VerdictConfig
    from meshmap.align.pipeline import align, prepare_sensor

_LAZY = {
    "align": "meshmap.align.pipeline",
    "prepare_sensor": "meshmap.align.pipeline",
    "Alignment": "meshmap.align.alignment",
    "AlignConfig": "meshmap.align.config",
    "SearchConfig": "meshmap.align.config",
    "PointsConfig": "meshmap.align.config",
    "OptimizeConfig": "meshmap.align.config",
    "VerdictConfig": "meshmap.align.config",
}

__all__ = ["align", "prepare_sensor", "Alignment", "AlignConfig", "SearchConfig", "PointsConfig", "OptimizeConfig",
           "VerdictConfig"]


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value  # once imported, an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
