"""Ray casting against a triangle mesh with Embree (through ``embreex``)."""

from __future__ import annotations

import numpy as np

from meshmap.errors import MeshmapError


class RayCaster:
    """First-hit distances along rays, Embree's BVH built once per mesh."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        try:
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh
        except ImportError:
            raise MeshmapError(None, "ray casting needs Embree: pip install embreex") from None
        self._scene = rtcore_scene.EmbreeScene()
        TriangleMesh(self._scene, vertices[faces].astype(np.float32))

    def distances(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Distance to the first surface along each unit direction; ``inf`` where nothing is hit."""
        out = self._scene.run(origins.astype(np.float32), directions.astype(np.float32), output=1)
        dist = out["tfar"].astype(np.float64)
        dist[out["geomID"] < 0] = np.inf
        return dist
