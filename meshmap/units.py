"""The unit of a mesh: given, or guessed from its size when it is obviously not metres.

Everything after loading works in metres (floor planes of square metres,
slices 1.1 m above the floor). A room is a few metres in every direction, so
a scan whose smallest extent is tens or thousands of units is in centimetres
or millimetres (or inches); guessing that is cheap, done before any costly
stage, and said out loud.
"""

from __future__ import annotations

import numpy as np

from meshmap.errors import MeshmapError

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}  # metres per unit
NAMES = {"m": "metres", "cm": "centimetres", "mm": "millimetres", "in": "inches"}
METRES_UP_TO = 30.0  # units; a scan whose smallest extent is at most this is in metres
PLAUSIBLE = (1.0, 12.0)  # m, smallest extent of an indoor scan: a low-wall room to a few storeys


def parse_unit(unit: str | float | None, path=None) -> float | None:
    """Metres per unit of ``unit`` ("m", "cm", "mm", "in" or a positive number); None stays None (guess)."""
    if unit is None:
        return None
    if isinstance(unit, str) and unit.strip().lower() in UNITS:
        return UNITS[unit.strip().lower()]
    try:
        scale = float(unit)
    except (TypeError, ValueError):
        scale = float("nan")
    if not np.isfinite(scale) or scale <= 0:
        raise MeshmapError(path, f"unit must be one of {', '.join(UNITS)} or metres per unit (> 0), got {unit!r}")
    return scale


def mesh_scale(vertices: np.ndarray, unit: str | float | None = None, path=None) -> tuple[float, str]:
    """Metres per mesh unit, and a note when it was guessed ("" when given or metres).

    The guess looks at the smallest robust extent (2nd to 98th percentile of
    the vertices along x, y and z; for a room its height or width): at most
    ``METRES_UP_TO`` units is metres; otherwise the first of centimetres,
    millimetres and inches that makes it ``PLAUSIBLE``. None of them is an error.
    """
    given = parse_unit(unit, path)
    sample = vertices[:: max(1, len(vertices) // 200_000)]
    lo, hi = np.percentile(sample, [2, 98], axis=0)
    extent = hi - lo
    smallest = float(extent.min())
    if given is not None:  # a wrong --unit would make a 1 km "room" and run out of memory, not a map
        if smallest * given > METRES_UP_TO:
            metres = " x ".join(f"{e * given:.0f}" for e in extent)
            raise MeshmapError(path, f"at {given:g} m per unit the scan spans {metres} m, not an indoor scan: "
                                     "check --unit")
        return given, ""
    if smallest <= METRES_UP_TO:
        return 1.0, ""
    size = " x ".join(f"{e:.0f}" for e in extent)
    for name in ("cm", "mm", "in"):
        if PLAUSIBLE[0] <= smallest * UNITS[name] <= PLAUSIBLE[1]:
            metres = " x ".join(f"{e * UNITS[name]:.1f}" for e in extent)
            return UNITS[name], (f"unit: {NAMES[name]}, guessed (the scan spans {size} units, {metres} m in "
                                 f"{NAMES[name]}; in metres it would be a {extent.max():.0f} m building); "
                                 "pass --unit if not")
    raise MeshmapError(path, f"the scan spans {size} units, no room in metres, centimetres, millimetres or inches: "
                             "pass --unit (m, cm, mm, in or metres per unit)")
