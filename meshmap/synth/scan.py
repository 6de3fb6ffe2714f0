"""Synthetic Tango-style scans of a floor plan, with per-vertex ground truth.

:func:`generate_scan` builds the mesh a phone scanner would export after
walking through some rooms of a :class:`~meshmap.synth.plans.FloorPlan`: walls
extruded to the ceiling, door lintels, floors, a partial ceiling, furniture and
lamps, then surface noise, holes and stray fragments, then a SLAM-like bend and
scale drift and a random pose (yaw, translation, gravity tilt, +Z or +Y up).
"""

from __future__ import annotations

import zipfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

import cv2
import numpy as np
import trimesh
from scipy.spatial import cKDTree

from meshmap.errors import MeshmapError
from meshmap.fileio import atomic_group, stage
from meshmap.synth.geometry import Quads, boundary_quads, boxes, horizontal_quads, rectangles
from meshmap.synth.plans import FloorPlan

# Kind codes of vertices and faces (int8).
WALL, FLOOR, CEILING, FURNITURE, TALL_FURNITURE, CLUTTER = 0, 1, 2, 3, 4, 5
KIND_NAMES = {WALL: "wall", FLOOR: "floor", CEILING: "ceiling", FURNITURE: "furniture",
              TALL_FURNITURE: "tall furniture", CLUTTER: "clutter"}
_COLOURS = np.array([[222, 216, 204], [150, 112, 80], [240, 240, 236], [120, 84, 60], [92, 70, 58],
                     [170, 60, 60]], float)  # RGB per kind


@dataclass
class ScanConfig:
    """How a synthetic scan is made. Lengths in metres, angles in degrees."""

    seed: int = 0
    scanned_rooms: Sequence[int | str] | Literal["all"] | None = None  # None: random connected subset
    scanned_fraction: tuple[float, float] = (0.6, 0.8)  # share of rooms in the random subset
    face_size: float = 0.2  # m, longest side of the quad cells (triangle legs)
    ceiling_height: float | None = None  # m; None: uniform in [2.5, 3.0]
    door_height: float = 2.05  # m, underside of the lintels
    ceiling_fraction: float = 0.5  # share of the scanned area with ceiling
    ceiling_blob: float = 1.5  # m, size of the ceiling patches
    furniture: bool = True
    lamp_probability: float = 0.5  # per scanned room
    lamp_length: tuple[float, float] = (0.3, 0.7)  # m, ceiling to lamp bottom
    noise: float = 0.015  # m, standard deviation of the Gaussian vertex noise (per axis)
    hole_fraction: float = 0.05  # share of the surface area removed in patches
    hole_radius: tuple[float, float] = (0.2, 0.6)  # m
    strays: int = 20  # floating fragments, some outside the walls
    bend_deg: float = 3.0  # heading drift end to end along the long axis (sign random)
    scale_drift: float = 0.02  # relative scale change end to end along the long axis (sign random)
    yaw_deg: float | None = None  # None: uniform in [0, 360)
    translation: tuple[float, float, float] | None = None  # m, None: random
    tilt_deg: float = 1.5  # gravity tilt about a random horizontal axis
    up: Literal["z", "y"] = "z"  # mesh axis closest to true up (+Y as in OBJ / glTF exports)
    # Real scans as they come (issue #9):
    scan_top: float | None = None  # m; nothing above is scanned (hand-held scans stop at ~1.2-1.4 m); None: all
    scan_top_rooms: Sequence[int] | None = None  # rooms scanned only up to scan_top (None: all), the others whole
    scan_bottom: float = 0.0  # m; nothing below is scanned (0.8 or more: the upper half of rooms, no floor)
    storeys: int = 1  # copies of the scanned rooms stacked, each with its own furniture
    slab: float = 0.3  # m, ceiling of one storey to floor of the next
    flip_fraction: float = 0.0  # share of faces whose winding (normal) is reversed at random
    double_walls: float = 0.0  # m; > 0: a second layer of every wall this far behind it (fused scans)
    unit: float = 1.0  # mesh units per metre (100: centimetres)


@dataclass
class ScanPose:
    """The layout-to-mesh map: a smooth bend with scale drift, then a rigid pose.

    A layout point ``p`` (metres) has coordinates ``s = (p - centre) . axis`` and
    ``t = (p - centre) . perp(axis)``. Heading drifts as ``theta(s) = k s`` and scale as
    ``m(s) = 1 + beta s``; the point moves to ``gamma(s) + t m(s) n(s)`` where
    ``gamma(s) = int_0^s m e^{i theta}`` is the bent axis and ``n(s)`` its normal.
    Height is kept; then ``mesh = scale (rotation @ (x, y, z) + translation)``.
    """

    centre: np.ndarray  # (2,) m
    axis: np.ndarray  # (2,) unit, long axis of the building
    bend: float  # k, rad per m
    drift: float  # beta, 1 per m
    rotation: np.ndarray  # (3, 3)
    translation: np.ndarray  # (3,)
    scale: float = 1.0  # mesh units per metre

    def bend_xy(self, xy: np.ndarray) -> np.ndarray:
        """Apply the bend and scale drift to layout points (N, 2); returns (N, 2)."""
        xy = np.asarray(xy, float)
        a = np.asarray(self.axis, float)
        b = np.array([-a[1], a[0]])
        d = xy - self.centre
        s, t = d @ a, d @ b
        k, beta = float(self.bend), float(self.drift)
        if abs(k) < 1e-12:
            gamma = s + beta * s**2 / 2 + 0j
            e = np.ones_like(s) + 0j
        else:
            e = np.exp(1j * k * s)
            gamma = (e - 1) / (1j * k) + beta * (s * e / (1j * k) + (e - 1) / k**2)
        w = gamma + 1j * t * (1 + beta * s) * e
        return self.centre + w.real[:, None] * a + w.imag[:, None] * b

    def apply(self, xy: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Layout points (N, 2) at heights (N,) above the floor to mesh coordinates (N, 3)."""
        xy = np.atleast_2d(np.asarray(xy, float))
        z = np.broadcast_to(np.asarray(z, float), (len(xy),))
        p = np.column_stack([self.bend_xy(xy), z])
        return self.scale * (p @ np.asarray(self.rotation).T + np.asarray(self.translation))

    @property
    def up(self) -> np.ndarray:
        """True up (unit) in mesh coordinates."""
        return np.asarray(self.rotation)[:, 2].copy()


@dataclass
class SyntheticScan:
    """A synthetic mesh and its exact ground truth.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        The scan in mesh coordinates (metres), RGBA vertex colours, ``process=False``.
    true_xy : (V, 2) float
        Each vertex's noise-free position in the layout frame of
        ``plan.layout_map()`` (metres, x right, y up), before bend and pose.
    true_z : (V,) float
        Noise-free height above the floor (metres).
    kind, face_kind : (V,), (F,) int8
        ``WALL``, ``FLOOR``, ``CEILING``, ``FURNITURE``, ``TALL_FURNITURE`` or ``CLUTTER``.
    room : (V,) uint16
        Room id at the vertex's true layout position, 0 if none. Vertices on
        a cell edge (walls, rectangle borders) take the cell their face looks
        into, so a wall vertex carries the room the wall faces.
    up : (3,) float
        True up, unit, in mesh coordinates.
    scanned : (H, W) bool
        Cells of the scanned rooms (door openings excluded).
    scanned_rooms : tuple of int
        Ids of the scanned rooms.
    pose : ScanPose
        The layout-to-mesh map; :meth:`layout_to_mesh` applies it.
    ceiling_height : float
        Metres.
    config : ScanConfig
    storey : (V,) int8
        Storey of each vertex, 0 = lowest; ``true_z`` is the height above that storey's floor,
        which lies ``storey * storey_height`` above the lowest floor.
    storey_height : float
        Metres, floor to floor (ceiling height plus slab).
    """

    mesh: trimesh.Trimesh
    true_xy: np.ndarray
    true_z: np.ndarray
    kind: np.ndarray
    face_kind: np.ndarray
    room: np.ndarray
    up: np.ndarray
    scanned: np.ndarray
    scanned_rooms: tuple[int, ...]
    pose: ScanPose
    ceiling_height: float
    config: ScanConfig = field(default_factory=ScanConfig)
    storey: np.ndarray | None = None
    storey_height: float = 0.0

    def __post_init__(self):
        if self.storey is None:
            self.storey = np.zeros(len(self.true_z), np.int8)

    def layout_to_mesh(self, xy_m: np.ndarray, z: np.ndarray | float = 0.0) -> np.ndarray:
        """Map layout-frame points (N, 2, metres) at heights ``z`` above the lowest floor into the mesh frame (N, 3)."""
        return self.pose.apply(xy_m, z)

    def save(self, directory: str | Path) -> tuple[Path, Path]:
        """Write ``scan.ply`` (binary, RGBA vertex colours) and ``ground_truth.npz``; both or neither."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        ply, npz = directory / "scan.ply", directory / "ground_truth.npz"
        cfg = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.config).items()}
        cfg["scanned_rooms"] = str(cfg["scanned_rooms"])
        # only what a scan in metres of one storey does not have, so such scans keep their bytes
        extra = {} if self.pose.scale == 1.0 else {"scale": self.pose.scale}
        if self.storey.any():
            extra |= {"storey": self.storey, "storey_height": self.storey_height}
        with atomic_group() as staged:
            stage(staged, ply).write_bytes(trimesh.exchange.ply.export_ply(self.mesh, encoding="binary"))
            _write_npz(
                stage(staged, npz), true_xy=self.true_xy, true_z=self.true_z, kind=self.kind,
                face_kind=self.face_kind, room=self.room, up=self.up, scanned=self.scanned,
                scanned_rooms=np.asarray(self.scanned_rooms, np.uint16),
                centre=self.pose.centre, axis=self.pose.axis, bend=self.pose.bend, drift=self.pose.drift,
                rotation=self.pose.rotation, translation=self.pose.translation,
                ceiling_height=self.ceiling_height, config=np.array(repr(cfg)), **extra)
        return ply, npz

    @classmethod
    def load(cls, directory: str | Path) -> "SyntheticScan":
        """Read a scan written by :meth:`save` (the config comes back as defaults)."""
        directory = Path(directory)
        ply, npz = directory / "scan.ply", directory / "ground_truth.npz"
        for p in (ply, npz):
            if not p.is_file():
                raise MeshmapError(p, "no such file")
        mesh = trimesh.load(ply, process=False)
        g = np.load(npz)
        pose = ScanPose(g["centre"], g["axis"], float(g["bend"]), float(g["drift"]), g["rotation"], g["translation"],
                        float(g["scale"]) if "scale" in g else 1.0)
        storey = g["storey"] if "storey" in g else None
        return cls(mesh, g["true_xy"], g["true_z"], g["kind"], g["face_kind"], g["room"], g["up"], g["scanned"],
                   tuple(int(r) for r in g["scanned_rooms"]), pose, float(g["ceiling_height"]), storey=storey,
                   storey_height=float(g["storey_height"]) if "storey_height" in g else 0.0)


def _write_npz(path: Path, **arrays: np.ndarray) -> None:
    """``np.savez_compressed`` with fixed zip timestamps, so equal arrays give equal bytes."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)


# ------------------------------------------------------------------ scanned rooms
def choose_rooms(plan: FloorPlan, cfg: ScanConfig, rng: np.random.Generator) -> tuple[int, ...]:
    """The scanned room ids: ``cfg.scanned_rooms`` resolved, or a random connected subset."""
    ids = sorted(plan.names)
    if cfg.scanned_rooms == "all":
        return tuple(ids)
    if cfg.scanned_rooms is not None:
        by_name = {n: r for r, n in plan.names.items()}
        chosen = []
        for r in cfg.scanned_rooms:
            rid = by_name.get(r) if isinstance(r, str) else int(r)
            if rid not in plan.names:
                raise ValueError(f"no room {r!r} in the plan")
            chosen.append(rid)
        return tuple(sorted(set(chosen)))
    graph = plan.adjacency()
    target = max(1, int(round(rng.uniform(*cfg.scanned_fraction) * len(ids))))
    chosen = [int(rng.choice(ids))]
    while len(chosen) < target:
        frontier = sorted({n for r in chosen for n in graph[r]} - set(chosen))
        if not frontier:
            break
        chosen.append(int(rng.choice(frontier)))
    return tuple(sorted(chosen))


# ------------------------------------------------------------------ furniture
@dataclass(frozen=True)
class _Item:
    kind: int
    height: tuple[float, float]  # m
    long: tuple[float, float]  # m
    short: tuple[float, float]  # m
    against_wall: bool


_ITEMS = {
    "desk": _Item(FURNITURE, (0.72, 0.76), (1.2, 1.6), (0.6, 0.8), True),
    "table": _Item(FURNITURE, (0.72, 0.78), (0.9, 1.6), (0.7, 1.0), False),
    "big table": _Item(FURNITURE, (0.72, 0.76), (2.0, 3.0), (1.0, 1.2), False),
    "sofa": _Item(FURNITURE, (0.42, 0.55), (1.6, 2.2), (0.8, 0.95), True),
    "bed": _Item(FURNITURE, (0.45, 0.55), (1.9, 2.1), (0.9, 1.6), True),
    "counter": _Item(FURNITURE, (0.86, 0.92), (1.6, 3.0), (0.6, 0.65), True),
    "cabinet": _Item(FURNITURE, (0.8, 1.0), (0.8, 1.2), (0.4, 0.5), True),
    "wardrobe": _Item(TALL_FURNITURE, (1.8, 2.1), (0.8, 1.6), (0.5, 0.6), True),
    "shelf": _Item(TALL_FURNITURE, (1.8, 2.1), (0.8, 1.2), (0.3, 0.4), True),
    "fridge": _Item(TALL_FURNITURE, (1.8, 1.9), (0.6, 0.7), (0.6, 0.7), True),
}
# Per room type: (item, probability).
_FURNISHING = {
    "office": [("desk", 1.0), ("desk", 0.5), ("shelf", 1.0), ("shelf", 0.5), ("cabinet", 0.5)],
    "meeting room": [("big table", 1.0), ("shelf", 1.0), ("cabinet", 0.5)],
    "corridor": [("shelf", 0.7), ("cabinet", 0.7), ("shelf", 0.5)],
    "living room": [("sofa", 1.0), ("table", 1.0), ("shelf", 1.0), ("cabinet", 0.6)],
    "kitchen": [("counter", 1.0), ("fridge", 1.0), ("table", 0.8)],
    "bedroom": [("bed", 1.0), ("wardrobe", 1.0), ("desk", 0.5)],
    "bathroom": [("counter", 1.0), ("cabinet", 0.5)],
    "hall": [("wardrobe", 1.0), ("cabinet", 0.5)],
}


def _furnishing(name: str, area: float, rng: np.random.Generator) -> list[str]:
    for prefix, items in _FURNISHING.items():
        if name.startswith(prefix):
            return [item for item, p in items if rng.random() < p]
    generic = ["table", "desk", "shelf", "wardrobe", "sofa", "cabinet"]
    return list(rng.choice(generic, size=int(np.clip(area / 8, 1, 6))))


def _window_sum(ii: np.ndarray, h: int, w: int) -> np.ndarray:
    """Sums of all ``h x w`` windows from an integral image; index = top-left corner."""
    return ii[h:, w:] - ii[:-h, w:] - ii[h:, :-w] + ii[:-h, :-w]


def _touches_wall(wall_ii: np.ndarray, shape: tuple[int, int], h: int, w: int, sides: str, g: int = 2) -> np.ndarray:
    """For each ``h x w`` footprint, whether a ``g``-cell strip beside it on one of ``sides`` is mostly wall.

    ``sides`` is ``"tb"`` (top or bottom strip, along the ``w`` side) or ``"lr"``.
    """
    hh, ww = shape
    touch = np.zeros(shape, bool)
    if sides == "tb":
        strip = _window_sum(wall_ii, g, w) >= 0.8 * g * w  # top-left (r, c) of a g x w strip
        touch[g:, :] |= strip[: hh - g, :ww]  # strip above: rows r - g .. r
        touch[: hh - g, :] |= strip[h: h + hh - g, :ww]  # strip below: rows r + h .. r + h + g
    else:
        strip = _window_sum(wall_ii, h, g) >= 0.8 * g * h
        touch[:, g:] |= strip[:hh, : ww - g]
        touch[:, : ww - g] |= strip[:hh, w: w + ww - g]
    return touch


def place_furniture(plan: FloorPlan, rooms: Sequence[int], rng: np.random.Generator,
                    door_clearance: float = 0.9, gap: float = 0.3) -> list[tuple[int, int, int, int, float, int]]:
    """Footprints of furniture in the given rooms, as cell boxes.

    Returns
    -------
    list of (r0, r1, c0, c1, height, kind)
        Cell rectangles (end exclusive), height in metres, kind code.
        Items stay ``door_clearance`` from door openings and ``gap`` apart;
        items marked against_wall touch a wall along their long side.
    """
    res = plan.resolution
    disk = lambda m: cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * int(m / res) + 1,) * 2)  # noqa: E731
    near_door = cv2.dilate(plan.doors.astype(np.uint8), disk(door_clearance)) > 0
    wall_ii = cv2.integral(plan.walls.astype(np.uint8)).astype(np.int64)
    placed = []
    taken = np.zeros(plan.shape, np.uint8)
    for rid in rooms:
        room = plan.rooms == rid
        area = room.sum() * res**2
        for name in _furnishing(plan.names[rid], area, rng):
            item = _ITEMS[name]
            lo, sh = (int(round(rng.uniform(*r) / res)) for r in (item.long, item.short))
            blocked = ~room | near_door | (cv2.dilate(taken, disk(gap)) > 0)
            if not item.against_wall:
                blocked |= cv2.dilate((~room).astype(np.uint8), disk(0.5)) > 0
            ii = cv2.integral(blocked.astype(np.uint8)).astype(np.int64)
            cands = []
            for h, w, sides in ((sh, lo, "tb"), (lo, sh, "lr")):
                ok = _window_sum(ii, h, w) == 0  # index = top-left corner of the footprint
                if item.against_wall:
                    ok &= _touches_wall(wall_ii, ok.shape, h, w, sides)
                r, c = np.nonzero(ok)
                step = max(1, len(r) // 400)
                cands += [(int(a), int(a) + h, int(b), int(b) + w) for a, b in zip(r[::step], c[::step])]
            if not cands:
                continue
            r0, r1, c0, c1 = cands[int(rng.integers(len(cands)))]
            taken[r0:r1, c0:c1] = 1
            placed.append((r0, r1, c0, c1, float(rng.uniform(*item.height)), item.kind))
    return placed


# ------------------------------------------------------------------ generation
def generate_scan(plan: FloorPlan, cfg: ScanConfig | None = None) -> SyntheticScan:
    """Make a synthetic scan of the plan.

    Parameters
    ----------
    plan : FloorPlan
        The building; its layout frame is the frame of ``true_xy``.
    cfg : ScanConfig, optional
        What is scanned, mesh density, defects, distortion and pose
        (default ``ScanConfig()``).

    Returns
    -------
    SyntheticScan
        The mesh and per-vertex ground truth.
    """
    cfg = cfg if cfg is not None else ScanConfig()
    rng = np.random.default_rng(cfg.seed)
    ceiling = float(cfg.ceiling_height if cfg.ceiling_height is not None else rng.uniform(2.5, 3.0))
    scanned_ids = choose_rooms(plan, cfg, rng)
    scanned = np.isin(plan.rooms, scanned_ids)
    doors = _doors_of(plan, scanned)
    storey_height = ceiling + cfg.slab
    parts = []  # (quads, kind, storey)
    for k in range(cfg.storeys):  # each storey: the same rooms, its own furniture and lamps
        furniture = place_furniture(plan, scanned_ids, rng) if cfg.furniture else []
        storey = _surfaces(plan, scanned, doors, furniture, ceiling, cfg, rng)
        storey.append((_lamps(plan, scanned_ids, ceiling, cfg, rng), CLUTTER))
        if cfg.double_walls > 0:
            walls = Quads.concat([q for q, kind in storey if kind == WALL])
            vertical = walls.normals[:, 2] == 0
            behind = Quads(walls.o[vertical] - cfg.double_walls * walls.normals[vertical], walls.u[vertical],
                           walls.v[vertical])
            storey.append((behind, WALL))
        parts += [(_clip(q, plan, cfg).shifted(k * storey_height), kind, k) for q, kind in storey]

    quads = Quads.concat([q for q, _, _ in parts])
    quad_kind = np.concatenate([np.full(len(q), kind, np.int8) for q, kind, _ in parts])
    quad_storey = np.concatenate([np.full(len(q), k, np.int8) for q, _, k in parts])
    verts, faces, vq, fq = quads.mesh(cfg.face_size)
    kind, face_kind, normals, storey = quad_kind[vq], quad_kind[fq], quads.normals[vq], quad_storey[vq]
    probe = _room_probe(verts, vq, quads, plan.resolution)
    faces, keep_v, keep_f = _holes(verts, faces, cfg, rng)
    verts, normals, kind, probe, storey = verts[keep_v], normals[keep_v], kind[keep_v], probe[keep_v], storey[keep_v]
    face_kind = face_kind[keep_f]

    sv, sf, sn = _strays(plan, scanned | doors, ceiling, cfg, rng)
    faces = np.concatenate([faces, sf + len(verts)])
    verts, normals, probe = (np.concatenate(p) for p in ((verts, sv), (normals, sn), (probe, sv[:, :2])))
    kind = np.concatenate([kind, np.full(len(sv), CLUTTER, np.int8)])
    storey = np.concatenate([storey, np.zeros(len(sv), np.int8)])
    face_kind = np.concatenate([face_kind, np.full(len(sf), CLUTTER, np.int8)])

    room = _lookup(plan.rooms, probe, plan.resolution)
    true_xy, true_z = _local_to_layout(verts[:, :2], plan.origin), verts[:, 2] - storey * storey_height
    noise = rng.normal(0.0, cfg.noise, (len(verts), 3)) if cfg.noise > 0 else np.zeros((len(verts), 3))
    pose = _pose(plan, cfg, rng)
    mesh_v = pose.apply(true_xy + noise[:, :2], verts[:, 2] + noise[:, 2])
    if cfg.flip_fraction > 0:  # last, so the same seed gives the same scan but for the flips
        flip = rng.random(len(faces)) < cfg.flip_fraction
        faces[flip] = faces[flip][:, ::-1]
    layout_normals = np.column_stack([_local_to_layout(normals[:, :2], (0.0, 0.0, plan.origin[2])), normals[:, 2]])
    mesh = trimesh.Trimesh(mesh_v, faces, vertex_colors=_colours(kind, room, layout_normals, rng), process=False)
    return SyntheticScan(mesh, true_xy, true_z, kind, face_kind, room, pose.up, scanned, scanned_ids, pose,
                         ceiling, cfg, storey, storey_height)


def _clip(quads: Quads, plan: FloorPlan, cfg: ScanConfig) -> Quads:
    """What the scanner saw of ``quads``: from ``scan_bottom`` up to ``scan_top`` (in ``scan_top_rooms``)."""
    if cfg.scan_top_rooms is None or cfg.scan_top is None:
        return quads.clip_z(cfg.scan_bottom, cfg.scan_top)
    # the room a quad belongs to: the cell a quarter cell in front of its centre
    probe = (quads.o + (quads.u + quads.v) / 2)[:, :2] + 0.25 * plan.resolution * quads.normals[:, :2]
    low = np.isin(_lookup(plan.rooms, probe, plan.resolution), list(cfg.scan_top_rooms))
    return Quads.concat([Quads(quads.o[low], quads.u[low], quads.v[low]).clip_z(cfg.scan_bottom, cfg.scan_top),
                         Quads(quads.o[~low], quads.u[~low], quads.v[~low]).clip_z(cfg.scan_bottom, None)])


def _doors_of(plan: FloorPlan, scanned: np.ndarray) -> np.ndarray:
    """Cells of the door openings that touch a scanned room."""
    _, label = cv2.connectedComponents(plan.doors.astype(np.uint8), connectivity=8)
    near = cv2.dilate(scanned.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=2) > 0
    seen = np.unique(label[near & plan.doors])
    return np.isin(label, seen[seen > 0])


def _surfaces(plan: FloorPlan, scanned: np.ndarray, doors: np.ndarray, furniture: list, ceiling: float,
              cfg: ScanConfig, rng: np.random.Generator) -> list[tuple[Quads, int]]:
    """Everything seen from the scanned rooms, as (quads, kind): walls, lintels, floor, ceiling, furniture."""
    res, shape = plan.resolution, plan.shape
    door_h = min(cfg.door_height, ceiling - 0.1)
    visible = scanned | doors
    under = np.zeros(shape, bool)  # no floor is seen under furniture
    for r0, r1, c0, c1, _, _ in furniture:
        under[r0:r1, c0:c1] = True
    # The ceiling covers cfg.ceiling_fraction of the visible area in smooth blobs.
    blobs = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), cfg.ceiling_blob / res)
    has_ceiling = np.zeros(shape, bool)
    if cfg.ceiling_fraction >= 1:
        has_ceiling = visible
    elif cfg.ceiling_fraction > 0 and visible.any():
        has_ceiling = visible & (blobs >= np.quantile(blobs[visible], 1 - cfg.ceiling_fraction))
    parts = [
        (boundary_quads(plan.walls, scanned, res, 0.0, ceiling), WALL),
        (boundary_quads(plan.walls, doors, res, 0.0, door_h), WALL),  # door jambs
        (boundary_quads(doors, scanned, res, door_h, ceiling), WALL),  # lintel fronts
        (horizontal_quads(rectangles(doors), shape, res, door_h, up=False), WALL),  # lintel undersides
        (horizontal_quads(rectangles(visible & ~under), shape, res, 0.0, up=True), FLOOR),
        (horizontal_quads(rectangles(has_ceiling), shape, res, ceiling, up=False), CEILING),
    ]
    h = shape[0]
    for r0, r1, c0, c1, height, kind in furniture:  # boxes without bottoms
        lo, hi = np.array([[c0 * res, (h - r1) * res, 0.0]]), np.array([[c1 * res, (h - r0) * res, height]])
        parts.append((_unseen_sides_removed(boxes(lo, hi), plan.walls, res), kind))
    return parts


def _unseen_sides_removed(box: Quads, walls: np.ndarray, res: float) -> Quads:
    """Drop the sides of a box that stand against a wall: no scanner sees the back of a wardrobe."""
    front = (box.o + (box.u + box.v) / 2)[:, :2] + 0.5 * res * box.normals[:, :2]
    col = np.clip((front[:, 0] / res).astype(int), 0, walls.shape[1] - 1)
    row = np.clip(walls.shape[0] - 1 - (front[:, 1] / res).astype(int), 0, walls.shape[0] - 1)
    keep = ~walls[row, col]
    return Quads(box.o[keep], box.u[keep], box.v[keep])


def _room_probe(verts: np.ndarray, vq: np.ndarray, quads: Quads, res: float) -> np.ndarray:
    """Points a quarter cell from each vertex, into the cell its face looks into and towards its quad's centre.

    Vertices on cell edges (walls, rectangle borders) then fall in the cell they belong to.
    """
    centre = (quads.o + (quads.u + quads.v) / 2)[vq, :2]
    to_centre = centre - verts[:, :2]
    to_centre /= np.maximum(np.linalg.norm(to_centre, axis=1, keepdims=True), 1e-12)
    return verts[:, :2] + 0.25 * res * (to_centre + quads.normals[vq, :2])


def _lamps(plan: FloorPlan, rooms: Sequence[int], ceiling: float, cfg: ScanConfig,
           rng: np.random.Generator) -> Quads:
    """Hanging lamps: a shade (with bottom) on a thin cord, near the middle of some scanned rooms."""
    res, h = plan.resolution, plan.shape[0]
    points = plan.room_points()
    lo, hi = [], []
    for rid in rooms:
        if rid not in points or rng.random() >= cfg.lamp_probability:
            continue
        x, y = points[rid]
        cx = (x + 0.5) * res + rng.uniform(-0.3, 0.3)
        cy = (h - y - 0.5) * res + rng.uniform(-0.3, 0.3)
        length = rng.uniform(*cfg.lamp_length)
        shade, size, cord = min(0.2, length / 2), rng.uniform(0.25, 0.4) / 2, 0.015
        bottom = ceiling - length
        lo += [[cx - size, cy - size, bottom], [cx - cord, cy - cord, bottom + shade]]
        hi += [[cx + size, cy + size, bottom + shade], [cx + cord, cy + cord, ceiling]]
    return boxes(np.array(lo, float).reshape(-1, 3), np.array(hi, float).reshape(-1, 3), bottom=True)


def _holes(verts: np.ndarray, faces: np.ndarray, cfg: ScanConfig,
           rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Remove round patches of faces until ``cfg.hole_fraction`` of the area is gone.

    Returns the kept faces (re-indexed), the kept-vertex mask and the kept-face mask.
    """
    tri = verts[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    keep_f = np.ones(len(faces), bool)
    target = cfg.hole_fraction * area.sum()
    if target > 0 and len(faces):
        centroids = tri.mean(axis=1)
        tree = cKDTree(centroids)
        p = area / area.sum()
        removed = 0.0
        for _ in range(500):
            centres = centroids[rng.choice(len(faces), size=8, p=p)]
            radii = rng.uniform(*cfg.hole_radius, size=8)
            for hit in tree.query_ball_point(centres, radii):
                hit = np.asarray(hit, np.int64)
                removed += area[hit][keep_f[hit]].sum()
                keep_f[hit] = False
            if removed >= target:
                break
    kept = faces[keep_f]
    keep_v = np.zeros(len(verts), bool)
    keep_v[kept.ravel()] = True
    index = np.cumsum(keep_v) - 1
    return index[kept], keep_v, keep_f


def _strays(plan: FloorPlan, visible: np.ndarray, ceiling: float, cfg: ScanConfig,
            rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Small floating triangle clusters: most inside the scanned space, some outside the walls.

    Returns vertices (local frame), faces and per-vertex normals.
    """
    res, h = plan.resolution, plan.shape[0]
    building = (plan.walls | plan.inside).astype(np.uint8)
    dist = cv2.distanceTransform(np.pad(1 - building, 1, constant_values=1), cv2.DIST_L2, 5)[1:-1, 1:-1] * res
    outside = (building == 0) & (dist > 0.3) & (dist < 2.0)
    verts, faces = [], []
    for i in range(cfg.strays):
        out = i % 5 in (1, 3) and outside.any()  # two in five float outside the walls
        rows, cols = np.nonzero(outside if out else visible)
        if len(rows) == 0:
            continue
        j = int(rng.integers(len(rows)))
        centre = np.array([(cols[j] + rng.random()) * res, (h - rows[j] - rng.random()) * res,
                           rng.uniform(0.2, 2.2) if out else rng.uniform(0.3, ceiling - 0.3)])
        n = int(rng.integers(3, 13))
        faces.append(np.arange(3 * n).reshape(n, 3) + sum(len(v) for v in verts))
        verts.append(centre + rng.normal(0.0, 0.07, (3 * n, 3)))
    if not verts:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros((0, 3))
    verts, faces = np.concatenate(verts), np.concatenate(faces)
    tri = verts[faces]
    fn = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-12)
    return verts, faces, np.repeat(fn, 3, axis=0)


def _lookup(rooms: np.ndarray, xy_local: np.ndarray, res: float) -> np.ndarray:
    """Room id of the cell holding each local-frame point; 0 outside the raster."""
    h, w = rooms.shape
    col = np.floor(xy_local[:, 0] / res).astype(np.int64)
    row = h - 1 - np.floor(xy_local[:, 1] / res).astype(np.int64)
    ok = (row >= 0) & (row < h) & (col >= 0) & (col < w)
    out = np.zeros(len(xy_local), np.uint16)
    out[ok] = rooms[row[ok], col[ok]]
    return out


def _local_to_layout(xy: np.ndarray, origin: Sequence[float]) -> np.ndarray:
    """Plan-local metres (origin at the grid's lower-left corner) to the layout map frame."""
    c, s = np.cos(origin[2]), np.sin(origin[2])
    return np.column_stack([c * xy[:, 0] - s * xy[:, 1] + origin[0], s * xy[:, 0] + c * xy[:, 1] + origin[1]])


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: rotation by ``angle`` (rad) about the unit ``axis``."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # z-up (x, y, z) -> y-up (x, z, -y)


def _pose(plan: FloorPlan, cfg: ScanConfig, rng: np.random.Generator) -> ScanPose:
    """Bend along the building's long axis (PCA of the inside cells), then yaw, tilt and up-axis swap."""
    rows, cols = np.nonzero(plan.inside)
    if len(rows) < 2:
        rows, cols = np.indices(plan.shape).reshape(2, -1)
    xy = plan.layout_map().pixel_to_world(np.column_stack([cols, rows])[:: max(1, len(rows) // 20000)])
    mean = xy.mean(axis=0)
    _, vecs = np.linalg.eigh(np.cov((xy - mean).T))
    axis = vecs[:, 1] * (1 if vecs[0, 1] >= 0 else -1)
    s = (xy - mean) @ axis
    length = max(float(s.max() - s.min()), plan.resolution)
    centre = mean + (s.max() + s.min()) / 2 * axis
    bend = rng.choice([-1, 1]) * np.radians(cfg.bend_deg) / length
    drift = rng.choice([-1, 1]) * cfg.scale_drift / length
    yaw = np.radians(cfg.yaw_deg) if cfg.yaw_deg is not None else rng.uniform(0, 2 * np.pi)
    r_yaw = _axis_rotation(np.array([0.0, 0.0, 1.0]), yaw)
    phi = rng.uniform(0, 2 * np.pi)
    r_tilt = _axis_rotation(np.array([np.cos(phi), np.sin(phi), 0.0]), np.radians(cfg.tilt_deg))
    swap = Y_UP if cfg.up == "y" else np.eye(3)
    if cfg.up not in ("y", "z"):
        raise ValueError(f"up must be 'z' or 'y', got {cfg.up!r}")
    if cfg.translation is not None:
        t = np.asarray(cfg.translation, float)
    else:
        t = swap @ np.array([rng.uniform(-10, 10), rng.uniform(-10, 10), -rng.uniform(1.0, 1.6)])
    return ScanPose(centre, axis, float(bend), float(drift), swap @ r_tilt @ r_yaw, t, float(cfg.unit))


def _colours(kind: np.ndarray, room: np.ndarray, normals: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """RGBA per vertex: a base colour per kind, a tint per room, Lambert shading and speckle."""
    tint = rng.uniform(-18, 18, (int(room.max(initial=0)) + 1, 3))
    light = np.array([0.3, 0.5, 0.81])
    shade = 0.7 + 0.3 * np.abs(normals @ light)
    rgb = _COLOURS[kind] * shade[:, None] + tint[room] + rng.normal(0, 5, (len(kind), 3))
    return np.column_stack([np.clip(rgb, 0, 255), np.full(len(kind), 255)]).astype(np.uint8)
