"""Gravity: the up axis, the floor and the ceiling, from the mesh alone.

Indoor scans are dominated by large horizontal planes: the floor, facing up,
and (where scanned) the ceiling, facing down. The up axis is the coordinate
axis along which the largest single plane lies (phone and tablet exports put
up along +Y, as OBJ and glTF do, or +Z), unless that plane is a wall (a small
room narrower than it is tall, :func:`_up_candidate`); its tilt comes from a
plane fit to the floor, the lowest large upward-facing plane. Walls then give
the yaw that makes them axis-aligned in the map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshmap.errors import MeshmapError
from meshmap.geometry import corner_mean, corners, face_normals, transform

AXES = {"x": 0, "y": 1, "z": 2}
AUTO_AXES = ("y", "z")  # what scanning apps export; x only when asked for


@dataclass(frozen=True)
class GravityConfig:
    horizontal_deg: float = 15.0  # a face within this angle of up counts as horizontal
    plane_bin: float = 0.05  # m, height bin when looking for the largest plane
    min_floor_area: float = 2.0  # m^2, smaller than this is not a floor
    min_ceiling_fraction: float = 0.05  # of the floor area; door lintels' undersides stay below it
    min_ceiling_height: float = 2.15  # m above the floor, above door lintels
    door_head: float = 2.05  # m above the floor: the undersides of door lintels, when no floor was scanned
    assumed_ceiling: float = 2.6  # m above the floor, when neither floor nor door heads were scanned
    min_storey_height: float = 2.2  # m, floor to floor of storeys
    min_storey_fraction: float = 0.3  # of the lowest floor's area, for another storey's floor
    twin_fraction: float = 0.7  # a wall's twin across the room has this share of its area or more (a door or two less)
    max_two_sided: float = 0.25  # share of the other horizontal faces facing down (lintels, lamps): tops seen above
    min_tops: float = 1.0  # m^2 of tops (a table's worth) for the tops to tell up from a wall's normal
    search_faces: int = 300_000  # the up-axis search looks at every k-th face of larger meshes


@dataclass(frozen=True)
class Gravity:
    """Where gravity points in a mesh.

    Attributes
    ----------
    rotation : (3, 3) float
        Takes mesh coordinates to a levelled frame with +z up and walls along x and y.
    up : (3,) float
        Unit up vector in mesh coordinates (``rotation[2]``).
    floor : float
        Floor height in the levelled frame (metres along ``up``).
    ceiling : float or None
        Ceiling height above the floor, None where no ceiling was scanned.
    winding : float
        +1 if face normals (right-handed winding) point into the space the
        surfaces were seen from, as scanners export them; -1 if inverted.
    floor_source : str
        How the floor height was found: "scanned", or how it was estimated
        where the scan has no floor (the upper half of rooms).
    storeys : tuple of (float, float or None)
        Floor height (levelled frame) and ceiling height (above that floor) of
        each storey, lowest first; the first is ``(floor, ceiling)``.
    """

    rotation: np.ndarray
    floor: float
    ceiling: float | None
    winding: float = 1.0
    floor_source: str = "scanned"
    storeys: tuple[tuple[float, float | None], ...] = ()

    @property
    def up(self) -> np.ndarray:
        return self.rotation[2]

    @property
    def mesh_to_level(self) -> np.ndarray:
        """4x4 matrix: mesh coordinates to levelled coordinates with z = height above floor."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[2, 3] = -self.floor
        return m


def estimate_gravity(vertices: np.ndarray, faces: np.ndarray, up: str = "auto",
                     cfg: GravityConfig = GravityConfig(), path=None,
                     normals: tuple[np.ndarray, np.ndarray] | None = None) -> Gravity:
    """Detect up axis (with its tilt), floor height, ceiling height, wall yaw and face winding.

    Parameters
    ----------
    vertices : (V, 3) float
    faces : (F, 3) int
    up : {"auto", "x", "y", "z", "-x", "-y", "-z"}
        The coordinate axis closest to up; "auto" chooses between +Y and +Z.
        The tilt is always detected.
    normals : ((F, 3), (F,)), optional
        :func:`~meshmap.geometry.face_normals` of the mesh, if the caller has them.
    """
    normals, area = face_normals(vertices, faces) if normals is None else normals
    keep = area > 1e-12
    if not keep.all():
        faces, normals, area = faces[keep], normals[keep], area[keep]
    centroids = corner_mean(corners(vertices, faces))
    cos_h = np.cos(np.radians(cfg.horizontal_deg))

    sign = -1.0 if up.startswith("-") else 1.0
    candidates = [up.lstrip("-")] if up.lstrip("-") in AXES else AUTO_AXES
    every = -(-len(area) // cfg.search_faces) if len(candidates) > 1 else 1
    found = []
    for name in candidates:  # which axis: every k-th face of a large mesh tells
        direction = _refine_direction(normals[::every], area[::every], np.eye(3)[AXES[name]], cos_h)
        found.append((name, direction, _facing_planes(normals[::every], area[::every], centroids[::every], direction,
                                                      cos_h, cfg.plane_bin, every)))
    name, direction, planes = found[_up_candidate([p for _, _, p in found], cfg)]
    if every > 1:
        direction = _refine_direction(normals, area, np.eye(3)[AXES[name]], cos_h)
        planes = _facing_planes(normals, area, centroids, direction, cos_h, cfg.plane_bin)
    plane_area = float(planes.area.max())
    if plane_area < cfg.min_floor_area:
        raise MeshmapError(path, f"no floor found (largest horizontal plane is {plane_area:.2f} m^2)")
    up_vec = sign * direction

    floor_mask, floor, winding = _floor_faces(normals, area, centroids, up_vec, cos_h, cfg)
    offset, source = 0.0, "scanned"
    if area[floor_mask].sum() < cfg.min_floor_area:  # the plane found is the ceiling, the floor lies below it
        floor_mask, offset, winding, source = _floor_from_above(normals, area, centroids, up_vec, cos_h, cfg, path)
    normals = normals * winding
    up_vec = _fit_plane_normal(vertices[faces[floor_mask]].reshape(-1, 3), up_vec)
    floor = float(np.median(centroids[floor_mask] @ up_vec)) + offset

    floors = _storey_floors(normals, area, centroids, up_vec, floor, cos_h, cfg,
                            min_area=cfg.min_storey_fraction * area[floor_mask].sum()) if source == "scanned" else [floor]
    storeys = []
    for k, f in enumerate(floors):
        # the top storey takes every face: no mask, no copies of a one-storey mesh's arrays
        below_next = centroids @ up_vec < floors[k + 1] - cfg.plane_bin if k + 1 < len(floors) else slice(None)
        storeys.append((f, _ceiling_height(normals[below_next], area[below_next], centroids[below_next], up_vec, f,
                                           cos_h, cfg, min_area=max(1.0, cfg.min_ceiling_fraction
                                                                    * area[floor_mask].sum()))))
    rotation = _levelling_rotation(up_vec, normals, area)
    return Gravity(rotation, floor, storeys[0][1], winding, source, tuple(storeys))


def _floor_from_above(normals, area, centroids, up_vec, cos_h, cfg, path):
    """A scan without a floor (the upper half of rooms): the floor from the door heads or the ceiling.

    The largest downward plane is the ceiling; the undersides of door lintels
    are the most common downward height a little below it, ``door_head``
    above the floor. Returns the ceiling's faces (for the tilt), the floor's
    offset from their plane, the winding and how the floor was found.
    """
    h = centroids @ up_vec
    dots = normals @ up_vec
    horizontal = np.abs(dots) > cos_h
    if area[horizontal].sum() < cfg.min_floor_area:
        raise MeshmapError(path, "no floor found (no large horizontal plane below the walls)")
    pair, lo = _plane_histogram(h[horizontal], area[horizontal], cfg.plane_bin)
    ceiling = lo + (int(np.argmax(pair)) + 1) * cfg.plane_bin
    mask = horizontal & (np.abs(h - ceiling) < 2 * cfg.plane_bin)
    if area[mask].sum() < cfg.min_floor_area:
        raise MeshmapError(path, "no floor found (no large horizontal plane below the walls)")
    winding = 1.0 if (area[mask] * dots[mask]).sum() <= 0 else -1.0  # a ceiling faces down
    heads = horizontal & (dots * winding < 0) & (h < ceiling - 0.15) & (h > ceiling - 1.2)
    if heads.any():
        head_pair, head_lo = _plane_histogram(h[heads], area[heads], cfg.plane_bin)
        i = int(np.argmax(head_pair))
        if head_pair[i] >= 0.1:  # m^2, a door or two
            head = head_lo + (i + 1) * cfg.plane_bin
            return mask, head - ceiling - cfg.door_head, winding, (
                f"estimated {cfg.door_head:.2f} m below the door heads ({head - ceiling:+.2f} m from the ceiling): "
                "the scan has no floor")
    return mask, -cfg.assumed_ceiling, winding, (
        f"estimated {cfg.assumed_ceiling:.2f} m below the ceiling (no door heads found): the scan has no floor")


def _storey_floors(normals, area, centroids, up_vec, floor, cos_h, cfg, min_area) -> list[float]:
    """Floor heights of the storeys: the floor and large upward planes a storey or more above it.

    A storey's floor has walls standing on it (as much wall in the metre
    above it as above the lowest floor, within ``min_storey_fraction``); the
    ceiling of a mesh whose normals flip at random looks up too, but nothing
    stands on it.
    """
    h_all = centroids @ up_vec
    dots = normals @ up_vec
    up = dots > cos_h
    wall_h, wall_area = h_all[np.abs(dots) < 0.5], area[np.abs(dots) < 0.5]

    def walls_on(f: float) -> float:
        return float(wall_area[(wall_h > f + 0.3) & (wall_h < f + 1.3)].sum())

    floors = [floor]
    h = h_all[up]
    above = h > floor + cfg.min_storey_height
    if not above.any():
        return floors
    pair, lo = _plane_histogram(h[above], area[up][above], cfg.plane_bin)
    heights = lo + (np.arange(len(pair)) + 1) * cfg.plane_bin
    for i in np.flatnonzero(pair >= max(min_area, cfg.min_floor_area)):
        if heights[i] > floors[-1] + cfg.min_storey_height:
            f = float(np.median(h[np.abs(h - heights[i]) < 2 * cfg.plane_bin]))
            if walls_on(f) >= cfg.min_storey_fraction * walls_on(floor):
                floors.append(f)
    return floors


def _refine_direction(normals, area, direction, cos_h, iterations: int = 3) -> np.ndarray:
    """Area-weighted mean of the (sign-folded) normals of faces near ``direction``."""
    for _ in range(iterations):
        dots = normals @ direction
        near = np.abs(dots) > cos_h
        if not near.any():
            return direction
        mean = (normals[near] * (np.sign(dots[near]) * area[near])[:, None]).sum(axis=0)  # folded, area-weighted
        direction = mean / np.linalg.norm(mean)
    return direction


@dataclass(frozen=True)
class _Planes:
    """Horizontal surfaces along a candidate up direction: index 0 faces along it, 1 against it."""

    area: np.ndarray  # (2,) m^2 of the largest plane facing each way
    height: np.ndarray  # (2,) m along the direction, of those planes
    rest: np.ndarray  # (2,) m^2 of the other horizontal faces facing each way

    def twinned(self, fraction: float, within: float) -> bool:
        """Whether the largest plane faces a twin (``fraction`` of its area or more) closer than ``within`` (m)."""
        return bool(self.area.min() >= fraction * self.area.max() and abs(self.height[1] - self.height[0]) < within)

    @property
    def two_sided(self) -> float:
        """Share of the other horizontal faces facing the less common way."""
        return float(self.rest.min() / max(self.rest.sum(), 1e-12))


def _facing_planes(normals, area, centroids, direction, cos_h, bin_size, weight: float = 1.0) -> _Planes:
    """The largest horizontal planes facing each way along ``direction``, and the rest of the horizontal faces.

    ``weight`` scales the areas (every k-th face of a large mesh stands for k).
    """
    dots = normals @ direction
    h = centroids @ direction
    out = np.zeros((2, 2))
    rest = np.abs(dots) > cos_h
    for k, facing in enumerate((dots > cos_h, dots < -cos_h)):
        if facing.any():
            pair, lo = _plane_histogram(h[facing], area[facing], bin_size)
            i = int(np.argmax(pair))
            out[:, k] = weight * pair[i], lo + (i + 1) * bin_size
            rest &= np.abs(h - out[1, k]) > 2 * bin_size
    return _Planes(out[0], out[1], weight * np.array([area[rest & (dots > 0)].sum(), area[rest & (dots < 0)].sum()]))


def _up_candidate(planes: list[_Planes], cfg: GravityConfig) -> int:
    """Index of the candidate up axis, from the horizontal surfaces along each (:func:`_facing_planes`).

    The up axis is the one along which the largest horizontal plane lies: the
    floor, or in a scan of the upper half of rooms the ceiling. Not in a small
    furnished room narrower than it is tall: no floor is seen under furniture,
    and a long wall is larger. Two signs tell walls from floors. A corridor's
    long wall faces its twin (as large, but for its doors) closer than a storey
    is tall (``door_head``); floor and ceiling never do. And besides the floor
    and the ceiling, the horizontal surfaces are tops seen from above (nobody
    scans the underside of a table): all but a few lintels and lamps face one
    way, while besides two walls the surfaces facing along their normal
    (furniture fronts and backs, the ends of what stands along other walls)
    face both ways.
    """
    walls = [p.twinned(cfg.twin_fraction, cfg.door_head) for p in planes]
    keep = [k for k, wall in enumerate(walls) if not wall] or list(range(len(planes)))
    best = max(keep, key=lambda k: planes[k].area.max())
    one_sided = [k for k in keep if planes[k].two_sided < cfg.max_two_sided and planes[k].rest.max() >= cfg.min_tops]
    if planes[best].two_sided >= cfg.max_two_sided and one_sided:
        best = max(one_sided, key=lambda k: planes[k].area.max())
    return best


def _plane_histogram(heights, area, bin_size):
    """Area per height bin, each bin summed with the next (a plane may straddle two)."""
    lo = heights.min()
    bins = np.floor((heights - lo) / bin_size).astype(np.int64)
    hist = np.bincount(bins, weights=area)
    return hist + np.concatenate([hist[1:], [0.0]]), lo


def _floor_faces(normals, area, centroids, up_vec, cos_h, cfg):
    """Faces of the floor, its height, and the winding its normals reveal.

    The floor is the lowest large horizontal plane, facing either way, below
    the middle of the walls (a ceiling over walls is no floor); tabletops sit
    higher. Its faces point up in a mesh wound as scanners wind them (normals
    into the space they were seen from), down in an inverted one.
    """
    h = centroids @ up_vec
    dots = normals @ up_vec
    horizontal = np.abs(dots) > cos_h
    walls = np.abs(dots) < 0.2
    if area[horizontal].sum() < cfg.min_floor_area:
        return horizontal & False, 0.0, 1.0
    pair, lo = _plane_histogram(h[horizontal], area[horizontal], cfg.plane_bin)
    heights = lo + (np.arange(len(pair)) + 1) * cfg.plane_bin
    big = (pair >= max(cfg.min_floor_area, 0.3 * pair.max())) & (heights < np.median(h[walls]) if walls.any() else True)
    if not big.any():
        return horizontal & False, 0.0, 1.0
    floor = heights[int(np.flatnonzero(big)[0])]
    mask = horizontal & (np.abs(h - floor) < 2 * cfg.plane_bin)
    winding = 1.0 if (area[mask] * dots[mask]).sum() >= 0 else -1.0
    return mask, floor, winding


def _fit_plane_normal(points: np.ndarray, up_vec: np.ndarray) -> np.ndarray:
    """Least-squares plane normal through the floor points, oriented like ``up_vec``.

    A trimmed refit drops points off the plane (rugs, floor clutter).
    """
    for _ in range(2):
        centre = points.mean(axis=0)
        _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
        n = vt[2] * np.sign(vt[2] @ up_vec)
        r = np.abs((points - centre) @ n)
        points = points[r <= np.quantile(r, 0.9)]
    return n / np.linalg.norm(n)


def _ceiling_height(normals, area, centroids, up_vec, floor, cos_h, cfg, min_area: float) -> float | None:
    """Height above the floor of the largest downward plane over ``min_ceiling_height`` (None if under ``min_area``)."""
    facing = normals @ up_vec < -cos_h
    if not facing.any():
        return None
    h = centroids[facing] @ up_vec - floor
    above = h > cfg.min_ceiling_height
    if area[facing][above].sum() < min_area:
        return None
    h, a = h[above], area[facing][above]
    pair, lo = _plane_histogram(h, a, cfg.plane_bin)
    i = int(np.argmax(pair))
    if pair[i] < min_area:
        return None
    bins = np.floor((h - lo) / cfg.plane_bin).astype(np.int64)
    return float(np.median(h[(bins == i) | (bins == i + 1)]))


def _levelling_rotation(up_vec, normals, area) -> np.ndarray:
    """Rotation taking ``up_vec`` to +z, with the dominant wall direction along +x."""
    z = up_vec / np.linalg.norm(up_vec)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    basis = np.stack([x, y, z])
    n = transform(normals, basis)
    wall = np.abs(n[:, 2]) < 0.2
    if wall.any():
        # walls meet at right angles: the angle of sum(a * exp(4i theta)) / 4 is their yaw
        c1, s1 = n[wall, 0], n[wall, 1]
        r2 = c1 * c1 + s1 * s1
        c2, s2 = (c1 * c1 - s1 * s1) / r2, 2 * c1 * s1 / r2  # cos, sin of 2 theta: no trigonometry on every wall
        a = area[wall]
        yaw = np.arctan2(a @ (2 * c2 * s2), a @ (c2 * c2 - s2 * s2)) / 4.0
        c, s = np.cos(yaw), np.sin(yaw)
        basis = np.stack([c * x + s * y, -s * x + c * y, z])
    return basis
