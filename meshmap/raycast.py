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
        # embreex copies every vertex it is given, at a cost far above the BVH's: give it only the faces' own
        used = np.zeros(len(vertices), bool)
        used[faces] = True
        renumber = (np.cumsum(used) - 1).astype(np.int32)
        TriangleMesh(self._scene, vertices[used].astype(np.float32), renumber[faces])  # indexed: faster to build

    def first_hits(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance to, and index of, the first face along each unit direction.

        Returns ``(distance, face)``; ``inf`` and -1 where nothing is hit.
        """
        out = self._scene.run(np.ascontiguousarray(origins, np.float32), np.ascontiguousarray(directions, np.float32),
                              output=1)
        missed = out["geomID"] < 0
        dist = out["tfar"].astype(np.float64)
        face = out["primID"].astype(np.int64)
        dist[missed], face[missed] = np.inf, -1
        return dist, face
