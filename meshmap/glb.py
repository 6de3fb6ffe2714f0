"""glTF binary (GLB) of a labelled mesh: one node per room, named after it, for Blender and 3D viewers.

Each room's node holds the faces most of whose vertices are in that room
(the first vertex's room when all three differ, as on the report page), with
the vertices they use, their colours (``COLOR_0``) and their room ids as the
custom attribute ``_ROOM_ID`` (0 = no room; float, as glTF allows no 32-bit
integers in vertex attributes and wants each element 4-byte aligned: ids
below 2^24 stay exact). A root node
``scan`` turns the detected up axis onto glTF's +Y, so the floor is level in
any viewer; the vertices themselves stay in the mesh's coordinates.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = "scan"


def face_rooms(faces: np.ndarray, room_id: np.ndarray) -> np.ndarray:
    """(F,) room of each face: the one at least two of its vertices share, else its first vertex's."""
    a, b, c = room_id[faces].T
    return np.where(b == c, b, a)


def labelled_scene(vertices: np.ndarray, faces: np.ndarray, colours: np.ndarray, room_id: np.ndarray,
                   names: dict[int, str], up: np.ndarray | None = None):
    """A :class:`trimesh.Scene` with a node per room (``names``: room id -> node name; 0 = "no room")."""
    import trimesh

    scene = trimesh.Scene()
    turn = np.eye(4) if up is None else trimesh.geometry.align_vectors(np.asarray(up, float), [0.0, 1.0, 0.0])
    scene.graph.update(frame_from=scene.graph.base_frame, frame_to=ROOT, matrix=turn)
    rooms = face_rooms(faces, room_id)
    taken: set[str] = set()
    for room in np.unique(rooms):
        keep, local = np.unique(faces[rooms == room], return_inverse=True)
        mesh = trimesh.Trimesh(vertices[keep], local.reshape(-1, 3), vertex_colors=colours[keep], process=False)
        mesh.vertex_attributes["_ROOM_ID"] = room_id[keep].astype(np.float32)
        name = names.get(int(room)) or f"room {room}"
        name = name if name not in taken else f"{name} ({room})"  # node names must be unique
        taken.add(name)
        scene.add_geometry(mesh, node_name=name, geom_name=name, parent_node_name=ROOT)
    return scene


def write_labelled_glb(path: Path, vertices: np.ndarray, faces: np.ndarray, colours: np.ndarray,
                       room_id: np.ndarray, names: dict[int, str], up: np.ndarray | None = None) -> None:
    """Write :func:`labelled_scene` as GLB to ``path``."""
    Path(path).write_bytes(labelled_scene(vertices, faces, colours, room_id, names, up).export(file_type="glb"))
