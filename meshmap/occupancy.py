"""Occupancy maps: a trinary grid with its resolution and origin, read and written as ROS maps.

The grid holds the values ROS ``map_saver`` writes: 0 = occupied, 254 = free,
205 = unknown. Reading accepts any grey, RGB(A) or ROS map image and classifies
it with the ROS trinary rule, so both 205 and 127 read as unknown.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.fileio import atomic_group, read_image, stage, write_image

OCCUPIED, FREE, UNKNOWN = 0, 254, 205
OCCUPIED_THRESH, FREE_THRESH = 0.65, 0.196  # ROS map_server defaults
IMAGE_SUFFIXES = {".png", ".pgm", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"}


@dataclass
class OccupancyMap:
    """A 2D occupancy grid in metres.

    Parameters
    ----------
    grid : (H, W) uint8
        0 = occupied, 254 = free, 205 = unknown, indexed ``[row, col]``.
    resolution : float
        Metres per pixel.
    origin : (3,) float
        ROS origin ``(x, y, yaw)``: metric pose of the lower-left corner of
        the lower-left pixel.
    mesh_to_map : (4, 4) float or None
        For maps made from a mesh: takes mesh coordinates (metres) to the map
        frame (x, y as ``origin``; z = height above the floor).
    extra : dict
        More YAML keys to write (a storey's ``floor_height``, ...).
    """

    grid: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mesh_to_map: np.ndarray | None = None
    path: Path | None = field(default=None, compare=False)
    extra: dict = field(default_factory=dict, compare=False)

    @classmethod
    def from_masks(cls, occupied: np.ndarray, free: np.ndarray, resolution: float, **kw) -> "OccupancyMap":
        """Build a map from boolean masks; occupied wins where both are set."""
        grid = np.full(occupied.shape, UNKNOWN, np.uint8)
        grid[free] = FREE
        grid[occupied] = OCCUPIED
        return cls(grid, float(resolution), **kw)

    @property
    def shape(self) -> tuple[int, int]:
        return self.grid.shape

    @property
    def occupied(self) -> np.ndarray:
        return self.grid == OCCUPIED

    @property
    def free(self) -> np.ndarray:
        return self.grid == FREE

    @property
    def unknown(self) -> np.ndarray:
        return self.grid == UNKNOWN

    def metres_to_pixels(self, metres: float) -> float:
        """The one place a length in metres becomes a length in pixels."""
        return metres / self.resolution

    def pixel_to_world(self, xy: np.ndarray) -> np.ndarray:
        """Pixel points ``(x, y) = (col, row)`` to metric map coordinates."""
        xy = np.asarray(xy, float)
        h = self.shape[0]
        local = np.stack([(xy[..., 0] + 0.5) * self.resolution, (h - 0.5 - xy[..., 1]) * self.resolution], -1)
        return _rotate(local, self.origin[2]) + np.asarray(self.origin[:2])

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Metric map coordinates to pixel points ``(x, y) = (col, row)``."""
        local = _rotate(np.asarray(xy, float) - np.asarray(self.origin[:2]), -self.origin[2])
        h = self.shape[0]
        return np.stack([local[..., 0] / self.resolution - 0.5, h - 0.5 - local[..., 1] / self.resolution], -1)

    # ------------------------------------------------------------------ I/O
    @classmethod
    def load(cls, path: str | Path, resolution: float | None = None) -> "OccupancyMap":
        """Read a ROS map YAML or a bare image.

        A bare image needs ``resolution`` (metres per pixel); its origin is
        taken as (0, 0, 0).
        """
        path = Path(path)
        if not path.is_file():
            raise MeshmapError(path, "no such file")
        if path.suffix.lower() in {".yaml", ".yml"}:
            return _load_yaml(path, resolution)
        if resolution is None:
            raise MeshmapError(path, "a bare map image needs --resolution (metres per pixel)")
        if not 0 < resolution < np.inf:  # NaN too
            raise MeshmapError(path, f"resolution must be positive, got {resolution}")
        grid = classify(read_image(path), path=path)
        return cls(grid, float(resolution), path=path)

    def save(self, path: str | Path) -> tuple[Path, Path]:
        """Write the image (PGM if ``path`` ends in .pgm, else PNG) and ``<stem>.yaml``.

        Both files appear together or not at all. Returns (image, yaml) paths.
        """
        with atomic_group() as staged:
            return self.save_staged(staged, path)

    def save_staged(self, staged: list, path: str | Path) -> tuple[Path, Path]:
        """Stage the image and YAML in an :func:`~meshmap.fileio.atomic_group` of the caller's."""
        import yaml  # here and in read_ros_yaml: a command on bare images does not pay its import

        path = Path(path)
        if path.suffix.lower() not in {".png", ".pgm"}:
            path = path.with_suffix(".png")
        yaml_path = path.with_suffix(".yaml")
        write_image(stage(staged, path), self.grid)
        stage(staged, yaml_path).write_text(yaml.safe_dump(self.metadata(path.name), sort_keys=False))
        return path, yaml_path

    def metadata(self, image_name: str) -> dict:
        meta = {
            "image": image_name,
            "resolution": float(self.resolution),
            "origin": [float(v) for v in self.origin],
            "negate": 0,
            "occupied_thresh": OCCUPIED_THRESH,
            "free_thresh": FREE_THRESH,
            "mode": "trinary",
        }
        if self.mesh_to_map is not None:
            meta["mesh_to_map"] = [[float(v) for v in row] for row in self.mesh_to_map]
        return {**meta, **self.extra}

    def preview(self) -> np.ndarray:
        """A BGR picture of the map: black walls, white free, grey unknown."""
        return cv2.cvtColor(self.grid, cv2.COLOR_GRAY2BGR)


def classify(image: np.ndarray, negate: bool = False, occupied_thresh: float = OCCUPIED_THRESH,
             free_thresh: float = FREE_THRESH, path: Path | None = None) -> np.ndarray:
    """Apply the ROS trinary rule to a grey or colour image; returns a 0/254/205 grid."""
    grey, alpha = grey_image(image, path)
    occ = grey.astype(np.float32) / 255.0
    occ = occ if negate else 1.0 - occ
    grid = np.full(grey.shape, UNKNOWN, np.uint8)
    grid[occ > occupied_thresh] = OCCUPIED
    grid[occ < free_thresh] = FREE
    if alpha is not None:
        grid[alpha == 0] = UNKNOWN
    return grid


def grey_image(image: np.ndarray, path: Path | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """A grey, colour or float image as 8-bit grey (0..255) and its alpha channel (None without one)."""
    if image.ndim == 3:
        alpha = image[..., 3] if image.shape[2] == 4 else None
        if alpha is not None:  # BGRA -> grey reads the image as it is; a view of its colours is copied first (20 ms)
            grey = cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY)
        else:
            grey = cv2.cvtColor(image[..., :3], cv2.COLOR_BGR2GRAY)
    elif image.ndim == 2:
        alpha, grey = None, image
    else:
        raise MeshmapError(path, f"unsupported image shape {image.shape}")
    return as_uint8(grey), alpha


def as_uint8(values: np.ndarray) -> np.ndarray:
    """An image's values as 8 bit: integers scaled by their type's range, floats as 0..1 (as most tools write
    float images) or, above 1, 0..255; NaN mid grey."""
    if np.issubdtype(values.dtype, np.floating):
        scale = 255.0 if np.nanmax(values, initial=0.0) <= 1.0 else 1.0
        return np.clip(np.nan_to_num(values, nan=0.5) * scale, 0, 255).astype(np.uint8)
    if values.dtype != np.uint8:
        return (values.astype(float) * 255.0 / max(float(np.iinfo(values.dtype).max), 1.0)).astype(np.uint8)
    return values


def read_ros_yaml(path: Path, resolution: float | None = None) -> dict:
    """A ROS map YAML's metadata, checked: ``image`` (its path), ``resolution`` (``resolution`` when given),
    ``origin``, ``negate``, ``occupied_thresh``, ``free_thresh`` and ``mesh_to_map`` (4x4 or None)."""
    import yaml

    try:
        meta = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise MeshmapError(path, f"not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(meta, dict) or "image" not in meta or "resolution" not in meta:
        raise MeshmapError(path, "not a ROS map YAML (needs 'image' and 'resolution')")
    try:
        origin = tuple(float(v) for v in meta.get("origin", (0, 0, 0)))
        if len(origin) != 3:
            raise ValueError("origin must be [x, y, yaw]")
        m2m = meta.get("mesh_to_map")
        out = {"image": (path.parent / str(meta["image"])).resolve(),
               "resolution": float(resolution if resolution is not None else meta["resolution"]), "origin": origin,
               "negate": bool(int(meta.get("negate", 0))),
               "occupied_thresh": float(meta.get("occupied_thresh", OCCUPIED_THRESH)),
               "free_thresh": float(meta.get("free_thresh", FREE_THRESH)),
               "mesh_to_map": None if m2m is None else np.asarray(m2m, float).reshape(4, 4)}
    except (TypeError, ValueError) as exc:
        raise MeshmapError(path, f"bad map metadata ({exc})") from None
    if not 0 < out["resolution"] < np.inf:
        raise MeshmapError(path, f"resolution must be positive, got {out['resolution']}")
    return out


def _load_yaml(path: Path, resolution: float | None) -> OccupancyMap:
    meta = read_ros_yaml(path, resolution)
    grid = classify(read_image(meta["image"]), negate=meta["negate"], occupied_thresh=meta["occupied_thresh"],
                    free_thresh=meta["free_thresh"], path=meta["image"])
    return OccupancyMap(grid, meta["resolution"], meta["origin"], meta["mesh_to_map"], path=path)


def _rotate(xy: np.ndarray, yaw: float) -> np.ndarray:
    if yaw == 0.0:
        return xy
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * xy[..., 0] - s * xy[..., 1], s * xy[..., 0] + c * xy[..., 1]], -1)
