"""Reading triangle meshes as phone and tablet scanners export them.

PLY (binary or ASCII, with or without vertex colours), OBJ, GLB/glTF, OFF and
STL, in metres. Vertices and faces are kept in file order (no merging), so
per-vertex results line up with the input.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from meshmap.errors import MeshmapError

MESH_SUFFIXES = {".ply", ".obj", ".glb", ".gltf", ".off", ".stl"}


def load_arrays(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float and triangles (F, 3) int of a mesh file, checked as :func:`load_mesh` checks them.

    A binary PLY of triangles, as scanners write them, is read by plyfile
    straight into arrays (a 1.7 M-face scan in a tenth of a second, without
    importing trimesh); anything else goes through :func:`load_mesh`.
    """
    path = Path(path)
    arrays = _binary_triangle_ply(path) if path.suffix.lower() == ".ply" and path.is_file() else None
    if arrays is None:
        mesh = load_mesh(path)
        return np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
    _check_arrays(path, *arrays)
    return arrays


def _binary_triangle_ply(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices, faces) of a binary PLY whose faces are all triangles; None for any other PLY or a bad one."""
    from plyfile import PlyData

    with open(path, "rb") as f:
        head = f.read(2048)
    if b"format binary" not in head.split(b"end_header")[0]:
        return None
    try:
        ply = PlyData.read(str(path), known_list_len={"face": {"vertex_indices": 3, "vertex_index": 3}})
        vertex, face = ply["vertex"], ply["face"]
        names = face.data.dtype.names
        name = "vertex_indices" if "vertex_indices" in names else "vertex_index"
        vertices = np.stack([np.asarray(vertex[k], float) for k in "xyz"], axis=1)
        faces = np.array(face[name], np.int64)
    except Exception:  # not all triangles, truncated, odd properties: load_mesh reads or refuses it
        return None
    return vertices, faces


def load_mesh(path: str | Path):
    """Load a triangle mesh, or raise :class:`MeshmapError` saying what is wrong.

    Returns
    -------
    trimesh.Trimesh
        Vertices and faces in file order; scenes (GLB/glTF) are flattened with
        their node transforms applied.
    """
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshmapError(path, f"unsupported mesh format '{suffix}' (use one of {', '.join(sorted(MESH_SUFFIXES))})")
    if path.stat().st_size == 0:
        raise MeshmapError(path, "file is empty")
    kind = suffix[1:].upper()
    try:
        loaded = trimesh.load(str(path), file_type=suffix[1:], process=False, maintain_order=True)
    except Exception as exc:  # parsers raise anything from ValueError to struct.error on corrupt files
        detail = str(exc).strip().splitlines()[0][:120] if str(exc).strip() else type(exc).__name__
        raise MeshmapError(path, f"not a readable {kind} file ({detail})") from None
    mesh = _as_trimesh(loaded, path)
    if suffix == ".ply":
        _check_ply_counts(path, mesh)
    _check_arrays(path, mesh.vertices, mesh.faces)
    return mesh


def _check_arrays(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    if len(faces) == 0:
        raise MeshmapError(path, "mesh has no faces")
    if not np.isfinite(vertices).all():
        bad = int((~np.isfinite(vertices)).any(axis=1).sum())
        raise MeshmapError(path, f"{bad} vertices have NaN or infinite coordinates")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshmapError(path, "faces refer to vertices that do not exist (truncated file?)")


def _as_trimesh(loaded, path: Path):
    import trimesh

    if isinstance(loaded, trimesh.Scene):
        geoms = [g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
        if not geoms:
            if any(isinstance(g, trimesh.PointCloud) for g in loaded.geometry.values()):
                raise MeshmapError(path, "a point cloud without faces; meshmap needs a triangle mesh")
            raise MeshmapError(path, "mesh has no faces")
        loaded = geoms[0] if len(geoms) == 1 else trimesh.util.concatenate(geoms)
    if isinstance(loaded, trimesh.PointCloud):
        raise MeshmapError(path, "a point cloud without faces; meshmap needs a triangle mesh")
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshmapError(path, f"not a triangle mesh ({type(loaded).__name__})")
    return loaded


def _check_ply_counts(path: Path, mesh) -> None:
    """Catch truncated PLY files, which some parsers read as a shorter mesh."""
    counts = {}
    with open(path, "rb") as f:
        for _ in range(200):
            words = f.readline().decode("ascii", "replace").split()
            if words[:1] == ["end_header"] or not words:
                break
            if words[0] == "element" and len(words) == 3 and words[2].isdigit():
                counts[words[1]] = int(words[2])
    n_vertices, n_faces = counts.get("vertex", 0), counts.get("face", 0)
    # polygons are split into triangles, so a face count may only grow
    if len(mesh.vertices) != n_vertices or len(mesh.faces) < n_faces:
        raise MeshmapError(path, f"truncated PLY file (header declares {n_vertices} vertices and {n_faces} faces, "
                                 f"read {len(mesh.vertices)} and {len(mesh.faces)})")
