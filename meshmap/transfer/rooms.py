"""Room label images: read a user's own, describe, colour and write them.

A room label image is ``(H, W) uint16``, 0 = no room; the ids are kept as
room ids everywhere downstream (the transferred sensor map uses the layout's
ids). On disk it is a 16-bit PNG (``ROOMS.png``) with ``ROOMS.json`` beside it
(per room: id, name or null, area_m2, centroid [x, y] px, colour [r, g, b])
and a coloured ``ROOMS_preview.png``.
"""

from __future__ import annotations

import colorsys
from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.fileio import atomic_group, read_image, read_json, stage, write_image, write_json

MAP_VALUES = {127, 205, 254, 255}  # unknown and free grey levels of an occupancy map (ROS map_saver, drawings)


def load_rooms_image(path: str | Path, shape: tuple[int, int] | None = None) -> np.ndarray:
    """Read a room label image: 16- or 8-bit grey PNG, or an indexed (palette) PNG.

    A palette image's indices are the room ids (index 0 = no room), not its
    colours. ``shape`` (H, W), when given, must match.
    """
    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    labels = None
    try:
        from PIL import Image

        with Image.open(path) as im:
            if im.mode in {"P", "PA"}:
                labels = np.asarray(im.convert("P") if im.mode == "PA" else im).astype(np.uint16)
    except ImportError:  # Pillow comes with scikit-image; without it palettes read as colour
        pass
    except Exception:  # not an image Pillow knows: let OpenCV report it
        labels = None
    if labels is None:
        image = read_image(path)
        if image.ndim == 3 and image.shape[2] >= 3 and np.array_equal(image[..., 0], image[..., 1]) \
                and np.array_equal(image[..., 1], image[..., 2]):
            image = image[..., 0]
        if image.ndim != 2 or image.dtype not in (np.uint8, np.uint16):
            raise MeshmapError(path, "rooms image must be a 16- or 8-bit grey label PNG or an indexed (palette) "
                               f"PNG with 0 = no room; got {image.dtype} with shape {image.shape}")
        labels = image.astype(np.uint16)
    if shape is not None and labels.shape != tuple(shape):
        raise MeshmapError(path, f"rooms image is {labels.shape[1]}x{labels.shape[0]} px but the map is "
                           f"{shape[1]}x{shape[0]} px")
    ids = set(np.unique(labels).tolist()) - {0}
    if not ids:
        raise MeshmapError(path, "no room in the label image (every pixel is 0)")
    if 254 in ids and ids <= MAP_VALUES:  # the layout given as its own rooms: all inside one "room" 254
        raise MeshmapError(path, "looks like an occupancy map (values 0/205/254), not a room label image "
                                 "(0 = no room, one id per room): give the rooms from 'meshmap segment'")
    return labels



def room_colour(room: int) -> tuple[int, int, int]:
    """A fixed, well-spread RGB colour per room id (the same id is the same colour in every picture)."""
    hue = (room * 0.618033988749895) % 1.0
    sat = 0.45 + 0.35 * ((room * 0.3819660112501051) % 1.0)
    r, g, b = colorsys.hsv_to_rgb(hue, sat, 0.95)
    return int(r * 255), int(g * 255), int(b * 255)


def room_table(labels: np.ndarray, resolution: float, names: dict[int, str] | None = None,
               numbers: dict[int, str] | None = None) -> list[dict]:
    """Per room: id, name (or None), number (or None), area_m2, centroid [x, y] px, colour [r, g, b]."""
    names, numbers = names or {}, numbers or {}
    ids = np.unique(labels)
    ids = ids[ids != 0]
    if len(ids) == 0:
        return []
    rows, cols = np.nonzero(labels)
    lab = labels[rows, cols].astype(np.int64)
    count = np.bincount(lab, minlength=int(ids.max()) + 1)
    cx = np.bincount(lab, cols, minlength=len(count)) / np.maximum(count, 1)
    cy = np.bincount(lab, rows, minlength=len(count)) / np.maximum(count, 1)
    return [{"id": int(i), "name": names.get(int(i)), "number": numbers.get(int(i)), "area_m2": round(float(count[i]) * resolution ** 2, 3),
             "centroid": [round(float(cx[i]), 2), round(float(cy[i]), 2)], "colour": list(room_colour(int(i)))}
            for i in ids]


def preview(labels: np.ndarray, grid: np.ndarray | None = None, table: list[dict] | None = None,
            openings: np.ndarray | None = None) -> np.ndarray:
    """A BGR picture: rooms in their colours, walls black, openings orange, unknown grey, unlabelled free white,
    names (and numbers) written."""
    out = np.full(labels.shape + (3,), 255, np.uint8)
    if grid is not None:
        out[grid != 254] = (205, 205, 205)
        out[grid == 0] = (0, 0, 0)
    ids = np.unique(labels)
    lut = np.zeros((int(ids.max()) + 1, 3), np.uint8)
    for i in ids[ids != 0]:
        lut[i] = room_colour(int(i))[::-1]
    mask = labels != 0
    out[mask] = lut[labels[mask]]
    if openings is not None:
        out[openings] = (0, 140, 255)
    scale = max(0.35, min(labels.shape) / 1200)
    for room in table or []:
        text = " ".join(t for t in (room.get("number"), room["name"]) if t) or str(room["id"])
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
        cx, cy = _label_point(labels, room)
        x, y = int(cx - tw / 2), int(cy + th / 2)
        cv2.putText(out, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), max(1, int(2 * scale)),
                    cv2.LINE_AA)
    return out


def _label_point(labels: np.ndarray, room: dict) -> tuple[float, float]:
    """Where a room's name goes: its centroid, or, where that falls outside the room (an L-shaped corridor
    round a block of rooms), the room's pixel farthest from its boundary."""
    cx, cy = room["centroid"]
    r, c = int(round(cy)), int(round(cx))
    if 0 <= r < labels.shape[0] and 0 <= c < labels.shape[1] and labels[r, c] == room["id"]:
        return cx, cy
    inside = np.pad(labels == room["id"], 1).astype(np.uint8)
    depth = cv2.distanceTransform(inside, cv2.DIST_L2, 3)
    r, c = np.unravel_index(int(np.argmax(depth)), depth.shape)
    return float(c - 1), float(r - 1)


def rooms_paths(path: str | Path) -> tuple[Path, Path, Path]:
    """ROOMS.png -> (ROOMS.png, ROOMS.json, ROOMS_preview.png)."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        path = path.with_suffix(".png")
    return path, path.with_suffix(".json"), path.with_name(path.stem + "_preview.png")


def save_rooms(path: str | Path, labels: np.ndarray, table: list[dict], picture: np.ndarray,
               meta: dict | None = None, geojson: dict | None = None) -> tuple[Path, ...]:
    """Write the label PNG, its JSON and its preview (and the rooms' GeoJSON) together, or nothing."""
    png, js, pv = rooms_paths(path)
    labels = np.asarray(labels)
    if labels.dtype != np.uint16:
        labels = labels.astype(np.uint16)
    with atomic_group() as staged:
        write_image(stage(staged, png), labels)
        write_json(stage(staged, js), {"image": png.name, **(meta or {}), "rooms": table})
        write_image(stage(staged, pv), picture)
        if geojson is not None:
            write_json(stage(staged, png.with_suffix(".geojson")), geojson)
    return (png, js, pv) + ((png.with_suffix(".geojson"),) if geojson is not None else ())


def read_room_names(rooms_image: str | Path) -> dict[int, str]:
    """Names from the ROOMS.json beside a rooms image, if there is one ({} otherwise)."""
    js = Path(rooms_image).with_suffix(".json")
    if not js.is_file():
        return {}
    data = read_json(js)
    rooms = data.get("rooms", []) if isinstance(data, dict) else []
    try:
        return {int(r["id"]): str(r["name"]) for r in rooms if isinstance(r, dict) and r.get("name")}
    except (KeyError, TypeError, ValueError):
        raise MeshmapError(js, "bad rooms table (each room needs an integer 'id')") from None
