"""Binary PLY output of a labelled mesh: the input's vertices and faces, in order, plus labels.

``room_id`` is written twice: as an int32 property of its own and as the
float ``quality``, the per-vertex scalar MeshLab reads (Filters > Selection >
Select by Vertex Quality picks a room; Colorize by vertex Quality) and
CloudCompare imports as a scalar field.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

VERTEX_DTYPE = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                         ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("alpha", "u1"),
                         ("room_id", "<i4"), ("layout_x", "<f4"), ("layout_y", "<f4"), ("quality", "<f4")])
FACE_DTYPE = np.dtype([("n", "u1"), ("v", "<i4", (3,))])


def write_labelled_ply(path: Path, vertices: np.ndarray, faces: np.ndarray, colours: np.ndarray,
                       room_id: np.ndarray, layout_xy: np.ndarray, comment: str = "") -> None:
    """Write a binary little-endian PLY with per-vertex colour, ``room_id``, ``layout_x``, ``layout_y``, ``quality``.

    Parameters
    ----------
    colours : (V, 3) or (V, 4) uint8, RGB(A).
    room_id : (V,) int, 0 = no room.
    layout_xy : (V, 2) float, layout pixels (x = col, y = row).
    """
    v = np.empty(len(vertices), VERTEX_DTYPE)
    v["x"], v["y"], v["z"] = vertices.T
    rgba = np.asarray(colours, np.uint8)
    v["red"], v["green"], v["blue"] = rgba[:, 0], rgba[:, 1], rgba[:, 2]
    v["alpha"] = rgba[:, 3] if rgba.shape[1] == 4 else 255
    v["room_id"] = room_id
    v["layout_x"], v["layout_y"] = layout_xy.T
    v["quality"] = room_id  # for MeshLab, which reads no other per-vertex scalar
    f = np.empty(len(faces), FACE_DTYPE)
    f["n"] = 3
    f["v"] = faces
    header = ["ply", "format binary_little_endian 1.0"]
    header += [f"comment {line}" for line in comment.splitlines() if line]
    header += [f"element vertex {len(v)}"]
    header += [f"property {_ply_type(VERTEX_DTYPE[name])} {name}" for name in VERTEX_DTYPE.names]
    header += [f"element face {len(f)}", "property list uchar int vertex_indices", "end_header"]
    with open(path, "wb") as out:
        out.write(("\n".join(header) + "\n").encode("ascii"))
        out.write(v.tobytes())
        out.write(f.tobytes())


def _ply_type(dtype: np.dtype) -> str:
    return {"f4": "float", "u1": "uchar", "i4": "int"}[dtype.str[1:]]
