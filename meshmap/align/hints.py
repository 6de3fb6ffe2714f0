"""What the user knows of where a scan was made: ``--near X Y [R]``, ``--room NAME``, ``--rotation DEG [TOL]``.

Checked here as words (:meth:`Hints.problem`, for the command line, ``label_file`` and a batch manifest alike),
before anything is read; turned into layout pixels and radians by :meth:`Hints.from_user` for the global
search (:mod:`meshmap.align.global_search`), which keeps the placements they allow. This module imports no
more than numpy, so that ``meshmap align`` checks its options before the search's modules load.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from meshmap.errors import MeshmapError

# what an answer accepted on the user's word is (``Alignment.on_hint``): said after "accepted"
ON_HINT = ("on the hint: the walls the scan saw fit where it was said to be made, but the maps alone do not single "
           "that place out")


@dataclass(frozen=True)
class Hints:
    """What the user knows of the placement, in layout pixels and radians (``--near``, ``--room``, ``--rotation``)."""

    near: tuple[float, float] | None = None  # layout px: the sensor's explored centre lands ...
    radius: float = 0.0  # ... within this many px of it, and the scan covers it (``global_search.COVER``)
    rotation: float | None = None  # the similarity's angle (radians) ...
    tolerance: float = np.deg2rad(10.0)  # ... within this
    # (H, W) bool, layout px (``--room``): the explored centre lands on it; the scan need cover no given point of
    # it (a scan of one end of a corridor covers none of its middle)
    within: np.ndarray | None = field(default=None, compare=False)

    @property
    def placed(self) -> bool:
        """Whether the user said where the scan was made (``--near`` or ``--room``; a rotation places nothing)."""
        return self.near is not None or self.within is not None

    @staticmethod
    def problem(near, rotation, room=None, flag: str = "--") -> str | None:
        """What is wrong with ``near`` (X Y [R]), ``rotation`` (DEG [TOL]) and ``room`` given together, in words
        naming them as ``flag`` + name (``--near`` on the command line, ``near`` in a batch manifest), or None."""
        def numbers(values):
            try:
                return [float(v) for v in values]
            except (TypeError, ValueError):
                return None

        def shown(values) -> str:  # as given: "1 2 3 4", "5.0"
            return " ".join(f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in values) \
                if isinstance(values, (list, tuple)) else repr(values)

        if near is not None and ((n := numbers(near)) is None or len(n) not in (2, 3) or (len(n) == 3 and n[2] <= 0)
                                 or not all(np.isfinite(n))):  # NaN too
            return f"{flag}near takes X Y and an optional positive R, got {shown(near)}"
        if rotation is not None and ((t := numbers(rotation)) is None or len(t) not in (1, 2)
                                     or (len(t) == 2 and t[1] <= 0) or not all(np.isfinite(t))):
            return f"{flag}rotation takes DEG and an optional positive TOL, got {shown(rotation)}"
        if room is not None and (not isinstance(room, str) or not room.strip()):
            return f"{flag}room is {'empty' if isinstance(room, str) else f'not text ({room!r})'}: give the room's " \
                   "name or number as the plan prints it"
        if near is not None and room is not None:
            return f"{flag}near and {flag}room both say where the scan was made: give one"
        return None

    @classmethod
    def from_user(cls, layout, near: tuple[float, ...] | None = None,
                  rotation: tuple[float, ...] | None = None, within: np.ndarray | None = None) -> "Hints":
        """From ``--near X Y [R]`` (metres in the layout's frame, R default 3) and ``--rotation DEG [TOL]``
        (degrees as printed, TOL default 10); ``within``, a mask of the layout's pixels, instead of ``near``."""
        if within is not None and (near is not None or np.shape(within) != tuple(layout.shape)):
            raise ValueError("within is a mask of the layout's pixels, given instead of near")
        kw = {} if within is None else {"within": np.asarray(within, bool)}
        if near is not None:
            kw["near"] = tuple(float(v) for v in layout.world_to_pixel(np.asarray(near[:2], float)))
            kw["radius"] = layout.metres_to_pixels(near[2] if len(near) > 2 else 3.0)
            (x, y), (h, w), r = kw["near"], layout.shape, kw["radius"]
            if not (-r <= x <= w - 1 + r and -r <= y <= h - 1 + r):  # no placement could ever satisfy it
                lo, hi = layout.pixel_to_world(np.array([[0.0, h - 1.0], [w - 1.0, 0.0]]))
                raise MeshmapError(layout.path, f"--near {near[0]:g} {near[1]:g} lies outside the layout, which "
                                                f"spans x {lo[0]:.1f} to {hi[0]:.1f} m, y {lo[1]:.1f} to {hi[1]:.1f} m")
        if rotation is not None:
            kw["rotation"] = float(np.deg2rad(rotation[0]))
            kw["tolerance"] = float(np.deg2rad(rotation[1] if len(rotation) > 1 else 10.0))
        return cls(**kw)
