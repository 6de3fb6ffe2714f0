"""A real sensor's faults on a clean synthetic sensor map, so that it looks and measures like a Tango map.

A map converted from a synthetic scan (:func:`meshmap.synth.generate_scan`, then
:func:`meshmap.convert.convert`) is far cleaner than the Halmstad Tango maps: whole thin
walls, free space that stops at them, nothing in the rooms but the furniture's footprints.
:func:`degrade` adds what the real maps show, each effect drawn from its own seeded random
field (lengths in metres, so the same at any resolution):

- wall dropout: runs of wall missing (walls never faced, too far, too dark or glass for the
  depth camera), left unknown;
- leaks: free space fanning out through runs of see-through wall (windows, glass walls and
  doors; their frame seen or not) as a depth camera sees the floor behind them from poses
  near them: ray-like and range-limited. Walls missing from the map but there (unseen)
  stop the rays as the walls still seen do: the floor behind an unseen wall is unseen too;
- ragged walls: walls displaced locally (drift and depth error along the wall), thickened
  by a varying amount (depth noise across the wall: 1-4 px at 0.02 m) and rough edged;
- clutter: blobs of occupied cells, speckled, with unknown shadows, on free cells, mostly
  along the walls (furniture, shelves, boxes, people);
- holes: unknown blobs in the rooms' free space (floor never seen: under tables, dark or
  shiny floors);
- specks: isolated occupied cells in and around the explored area (depth outliers).

No effect moves the map as a whole: the wall cells that are kept move by at most
``SensorNoise.jitter``, so a scan's truth (its wall vertices' sensor pixels) stays valid.

The defaults are a moderate Tango-like level (``SensorNoise.at(0.5)``); ``SensorNoise.at(1)``
is about twice as noisy, ``SensorNoise.at(0)`` changes nothing, and :meth:`SensorNoise.random`
draws a level and varies each effect around it, so that an evaluation covers clean to very
noisy maps. The amounts and ranges were chosen by eye from the Halmstad maps (E5, HIH) and
physical reasoning (gap share of wall length, leak range, clutter area share), not fitted to
the verdict's terms on them; ``benchmarks/sensor_noise.py`` checks that degraded synthetic
maps span the real maps' range of the verdict's terms and image statistics.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

__all__ = ["SensorNoise", "degrade"]

SPECK_REACH = 0.5  # m: specks land within this of the explored area (depth outliers are near what was seen)


@dataclass(frozen=True)
class SensorNoise:
    """How noisy a sensor map is made by :func:`degrade`: lengths in metres, shares in [0, 1].

    The defaults are a moderate Tango-like level; :meth:`at` scales every amount (``AMOUNTS``) with a level
    in [0, 1], :meth:`random` draws one.
    """

    dropout: float = 0.2  # share of the wall length missing: glass, walls never faced, too far or dark for depth
    dropout_run: float = 2.0  # m, typical length of a missing run (Halmstad: gaps of 0.5-5 m)
    window: float = 0.08  # share of the wall length seen through (windows, glass walls and doors): leaks pass it
    leak_range: float = 1.5  # m, how far free space fans out beyond a gap (depth range left past the wall)
    leak_views: float = 1.0  # poses per m of see-through wall from which free space leaks (the walk passing by)
    jitter: float = 0.02  # m, largest local displacement of a wall cell (drift and depth error along the wall)
    thickness: float = 0.05  # m, largest extra thickness walls grow (depth noise across the wall)
    roughness: float = 0.03  # m, cell-by-cell raggedness of the wall edges (spurs, bites)
    jitter_run: float = 0.3  # m, length over which jitter and thickness vary along a wall
    clutter: float = 0.03  # share of the free area under clutter blobs (furniture, shelves, boxes, people)
    clutter_size: float = 0.4  # m, typical size of a clutter blob
    clutter_fill: float = 0.6  # share of a blob's cells occupied; the rest unknown (its shadow, under it)
    clutter_at_walls: float = 0.7  # preference of clutter for the walls (0: anywhere; 1: mostly along them)
    holes: float = 0.02  # share of the free area unknown in blobs (floor unseen: under tables, dark or shiny)
    hole_size: float = 0.5  # m, typical size of a hole
    specks: float = 0.2  # spurious occupied cells per m^2 of explored area (depth outliers, passers-by)

    AMOUNTS = ("dropout", "window", "leak_range", "jitter", "thickness", "roughness", "clutter", "holes", "specks")

    @classmethod
    def at(cls, level: float) -> "SensorNoise":
        """Every effect's amount scaled with ``level``: 0 = clean, 0.5 = the defaults, 1 = twice as noisy."""
        return cls()._scaled({k: 2.0 * level for k in cls.AMOUNTS})

    @classmethod
    def random(cls, rng: np.random.Generator, level: tuple[float, float] = (0.0, 1.0)) -> "SensorNoise":
        """A level drawn uniformly from ``level`` (see :meth:`at`), each amount again varied by a factor in
        [0.5, 1.5], so that maps differ in which fault dominates as real ones do."""
        base = 2.0 * rng.uniform(*level)
        return cls()._scaled({k: base * rng.uniform(0.5, 1.5) for k in cls.AMOUNTS})

    def _scaled(self, factors: dict[str, float]) -> "SensorNoise":
        shares = {"dropout", "window", "clutter", "holes"}  # at most 0.9 (a map keeps some of itself)
        return dataclasses.replace(self, **{k: min(getattr(self, k) * f, 0.9) if k in shares else getattr(self, k) * f
                                            for k, f in factors.items()})


def degrade(map: OccupancyMap, noise: SensorNoise = SensorNoise(), seed: int = 0) -> OccupancyMap:
    """A clean sensor map with a real sensor's faults (see the module); same size, resolution and origin.

    Parameters
    ----------
    map : OccupancyMap
        A clean sensor map (occupied = walls seen, free = floor seen).
    noise : SensorNoise
        How much of each fault; ``SensorNoise.at(0)`` returns ``map``'s grid unchanged.
    seed : int
        The random fields' seed: the same seed, map and noise give the same result.
    """
    # a generator per fault, each drawing the same whatever the others' amounts: with one seed, changing one
    # fault's amount leaves the others as they were
    rng = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(7)]
    px = map.metres_to_pixels
    shape = map.shape
    walls, free = map.occupied, map.free
    dropped = _lowest(walls, _field(shape, px(noise.dropout_run), rng[0]), noise.dropout)
    kept = walls & ~dropped
    glass = _lowest(walls, _field(shape, px(noise.dropout_run), rng[1]), noise.window)
    leaks = _leaks(walls & ~glass, free, glass, px(noise.leak_range), noise.leak_views * map.resolution,
                   rng[2]) & ~free
    ragged = _ragged(kept, px(noise.jitter), px(noise.thickness), px(noise.roughness), px(noise.jitter_run), rng[3])
    grid = map.grid.copy()
    grid[walls] = UNKNOWN  # the walls as seen: dropped runs unknown (or free seen through), the rest moved
    grid[leaks] = FREE
    grid[ragged & ~dropped] = OCCUPIED
    floor = free & (grid == FREE)
    holes = _lowest(floor, _blobs(shape, px(noise.hole_size), rng[4]), noise.holes)
    grid[holes] = UNKNOWN
    near_wall = np.exp(-_distance(walls) / max(px(noise.clutter_size), 1.0))  # 1 at a wall, 0.37 a blob away
    blobs = _lowest(floor & ~holes, _blobs(shape, px(noise.clutter_size), rng[5])
                    - 3.0 * noise.clutter_at_walls * near_wall, noise.clutter)  # the blobs' field has unit spread
    grid[blobs] = np.where(rng[5].random(int(blobs.sum())) < noise.clutter_fill, OCCUPIED, UNKNOWN)
    grid[_specks(grid != UNKNOWN, px(SPECK_REACH), noise.specks * map.resolution ** 2, rng[6])] = OCCUPIED
    return dataclasses.replace(map, grid=grid, path=None, extra=dict(map.extra))


def _field(shape: tuple[int, int], length: float, rng: np.random.Generator) -> np.ndarray:
    """A smooth random field over ``shape`` (zero mean, unit spread) varying over about ``length`` px: white
    noise on a grid ``length`` px apart, interpolated (bicubic)."""
    step = max(float(length), 1.0)
    h, w = shape
    coarse = rng.standard_normal((int(h / step) + 4, int(w / step) + 4)).astype(np.float32)
    size = (int(np.ceil(coarse.shape[1] * step)), int(np.ceil(coarse.shape[0] * step)))
    f = cv2.resize(coarse, size, interpolation=cv2.INTER_CUBIC)[:h, :w]
    return (f - f.mean()) / (f.std() + 1e-9)


def _blobs(shape: tuple[int, int], size: float, rng: np.random.Generator) -> np.ndarray:
    """A field whose low parts are blobs of about ``size`` px with ragged edges (a finer field added)."""
    f = _field(shape, size, rng) + 0.4 * _field(shape, size / 4, rng)
    return f / f.std()


def _lowest(mask: np.ndarray, field: np.ndarray, share: float) -> np.ndarray:
    """The cells of ``mask`` where ``field`` is among its lowest ``share``: smooth fields give runs and blobs."""
    if share <= 0 or not mask.any():
        return np.zeros_like(mask)
    return mask & (field <= np.quantile(field[mask], share))


def _distance(mask: np.ndarray) -> np.ndarray:
    """Every cell's distance (px) to the nearest cell of ``mask`` (large everywhere when it is empty)."""
    if not mask.any():
        return np.full(mask.shape, 1e9, np.float32)
    return cv2.distanceTransform((~mask).astype(np.uint8), cv2.DIST_L2, 5)


def _leaks(blocking: np.ndarray, free: np.ndarray, gaps: np.ndarray, reach: float, views_per_px: float,
           rng: np.random.Generator) -> np.ndarray:
    """Cells a depth camera sees from poses on ``free`` cells within ``reach / 2`` px of the ``gaps`` (about
    ``views_per_px`` per gap cell): rays from each pose out to a random range up to ``reach`` px, stopped by
    the ``blocking`` cells. No cell seen is farther than ``reach`` from ``free``."""
    seen = np.zeros(free.shape, bool)
    n = int(np.ceil(gaps.sum() * views_per_px))
    poses = np.argwhere(free & (_distance(gaps) <= reach / 2)) if reach >= 2 and n else np.zeros((0, 2), int)
    if not len(poses):
        return seen
    r = int(np.ceil(reach))
    padded, seen = np.pad(blocking.astype(np.float32), r), np.pad(seen, r)
    k = min(n, len(poses))
    for (row, col), radius in zip(poses[rng.choice(len(poses), k, replace=False)], reach * rng.uniform(0.5, 1.0, k)):
        seen[row:row + 2 * r + 1, col:col + 2 * r + 1] |= _visible(padded[row:row + 2 * r + 1, col:col + 2 * r + 1],
                                                                    radius)  # the window centred on the pose
    return seen[r:-r, r:-r]


def _visible(window: np.ndarray, radius: float) -> np.ndarray:
    """Cells of a square window seen from its centre within ``radius`` px: in polar coordinates a ray is
    blocked from its first cell touching an obstacle on."""
    r = window.shape[0] // 2
    rays = max(int(np.ceil(4 * np.pi * r)), 8)  # two samples per cell on the outer circle
    polar = cv2.warpPolar(window, (r + 1, rays), (r, r), r + 1, cv2.WARP_POLAR_LINEAR | cv2.INTER_LINEAR)
    clear = ~np.maximum.accumulate(polar > 0, axis=1)
    back = cv2.warpPolar(clear.astype(np.float32), window.shape[::-1], (r, r), r + 1,
                         cv2.WARP_POLAR_LINEAR | cv2.WARP_INVERSE_MAP | cv2.INTER_NEAREST)
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    return (back > 0.5) & (np.hypot(xx, yy) <= radius)


def _ragged(walls: np.ndarray, jitter: float, thickness: float, roughness: float, run: float,
            rng: np.random.Generator) -> np.ndarray:
    """Walls moved locally by at most ``jitter`` px (a smooth field), grown by a smoothly varying amount up to
    ``thickness`` px plus up to ``roughness`` px cell by cell."""
    h, w = walls.shape
    dx, dy = (np.clip(_field(walls.shape, run, rng), -2, 2) * (jitter / 2) for _ in range(2))
    grow = thickness * (0.5 + np.clip(_field(walls.shape, run, rng), -2, 2) / 4) + roughness * rng.random((h, w))
    if jitter > 0:
        long = np.maximum(np.hypot(dx, dy) / jitter, 1.0)  # |displacement| <= jitter
        gy, gx = np.mgrid[0:h, 0:w].astype(np.float32)
        walls = cv2.remap(walls.astype(np.uint8), gx + dx / long, gy + dy / long, cv2.INTER_NEAREST,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0) > 0
    return walls | (_distance(walls) <= grow) if (thickness > 0 or roughness > 0) else walls


def _specks(known: np.ndarray, reach: float, per_cell: float, rng: np.random.Generator) -> np.ndarray:
    """About ``per_cell`` times the known area's cells, at random within ``reach`` px of it."""
    specks = np.zeros(known.shape, bool)
    cells = np.flatnonzero(_distance(known) <= reach)
    n = min(int(round(per_cell * known.sum())), len(cells))
    specks.flat[cells[rng.choice(len(cells), n, replace=False)]] = True
    return specks
