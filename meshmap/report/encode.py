"""The labelled mesh packed for the report page: quantised positions, a room index per vertex, faces.

One zlib stream, base64 in the page; ``viewer.js`` inflates it with the
browser's ``DecompressionStream("deflate")``. A 300k-face scan packs into
about 3 MB of base64.
"""

from __future__ import annotations

import base64
import zlib

import numpy as np

QUANTA = 65535  # positions as uint16 steps of the bounding box: 0.3 mm on a 20 m scan


def room_index(room_id: np.ndarray, legend_ids: list[int]) -> np.ndarray:
    """Each vertex's row in the legend, counted from 1 (0 = no room, or a room the legend lacks)."""
    lut = np.zeros(max([int(room_id.max(initial=0)), *legend_ids]) + 1, np.int64)
    lut[legend_ids] = np.arange(1, len(legend_ids) + 1)
    return lut[room_id]


def encode_mesh(vertices: np.ndarray, faces: np.ndarray, index: np.ndarray) -> tuple[dict, str]:
    """Pack a mesh and its per-vertex room index for the page.

    Parameters
    ----------
    vertices : (V, 3) float, metres.
    faces : (F, 3) int.
    index : (V,) int, the vertex's legend row from 1, 0 = no room.

    Returns
    -------
    layout : dict
        What ``viewer.js`` needs to unpack: counts, dtypes, ``lo`` and ``step``
        (position = lo + step * q).
    data : str
        base64 of zlib(q (V, 3) uint16, index (V,) uint8/uint16, padding to 4
        bytes, faces (F, 3) uint16/uint32).
    """
    vertices = np.asarray(vertices, float)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    step = np.where(hi > lo, (hi - lo) / QUANTA, 1.0)
    q = np.rint((vertices - lo) / step).astype("<u2")
    index_type = "<u1" if index.max(initial=0) < 256 else "<u2"
    face_type = "<u2" if len(vertices) <= 65536 else "<u4"
    parts = [q.tobytes(), np.asarray(index, index_type).tobytes()]
    parts.append(bytes(-sum(map(len, parts)) % 4))
    parts.append(np.asarray(faces, face_type).tobytes())
    layout = {"vertices": len(vertices), "faces": len(faces), "lo": lo.tolist(), "step": step.tolist(),
              "index_bytes": np.dtype(index_type).itemsize, "face_bytes": np.dtype(face_type).itemsize}
    return layout, base64.b64encode(zlib.compress(b"".join(parts), 6)).decode("ascii")


def decode_mesh(layout: dict, data: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The inverse of :func:`encode_mesh` (as ``viewer.js`` does it): vertices, faces, index."""
    raw = zlib.decompress(base64.b64decode(data))
    v, f = layout["vertices"], layout["faces"]
    q = np.frombuffer(raw, "<u2", 3 * v).reshape(v, 3)
    index = np.frombuffer(raw, f"<u{layout['index_bytes']}", v, offset=6 * v)
    start = 6 * v + layout["index_bytes"] * v
    faces = np.frombuffer(raw, f"<u{layout['face_bytes']}", 3 * f, offset=start + (-start % 4)).reshape(f, 3)
    return np.asarray(layout["lo"]) + q * np.asarray(layout["step"]), faces.astype(np.int64), index.astype(np.int64)
