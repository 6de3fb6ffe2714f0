"""Embree through embreex vs Open3D's RaycastingScene on the converter's ray set.

Builds a synthetic office scan (~0.9M faces at the default face size), runs ``meshmap.convert.convert`` once
to get its viewpoints, slice heights and gravity, levels the mesh as convert
does and casts the same horizontal rays (viewpoints x heights x azimuths).
For each backend: scene build time (incl. the BVH commit), cast time of all rays (best of --repeat,
with CPU time to show how many cores it used), rays/s, and how well the two
agree (same hit/miss, hit distances within 1 mm, same face). embreex is timed
twice: as ``meshmap.raycast.RayCaster`` hands it the mesh (the faces' own vertices) and
with every vertex of the mesh, which embreex copies at a cost above the BVH's.

    python benchmarks/raycast.py [--face-size 0.065] [--repeat 3] [--threads 0]

Open3D is imported lazily; without it only embreex is timed. Open3D's wheel
needs libusb-1.0 at import time (apt-get install libusb-1.0-0).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from meshmap.convert import ConvertConfig, convert
from meshmap.raycast import RayCaster
from meshmap.synth import ScanConfig, generate_scan, office_plan


class IndexedEmbreeCaster(RayCaster):
    """``RayCaster`` handing embreex every vertex of the mesh, not only the faces' own: dearer to build."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh

        self._scene = rtcore_scene.EmbreeScene()
        TriangleMesh(self._scene, np.ascontiguousarray(vertices, np.float32), np.ascontiguousarray(faces, np.int32))


class Open3DCaster:
    """Same interface as ``meshmap.raycast.RayCaster``, on ``open3d.t.geometry.RaycastingScene``."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, threads: int = 0):
        import open3d as o3d

        self._o3d = o3d
        self._threads = threads
        self._scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
        self._scene.add_triangles(o3d.core.Tensor(np.ascontiguousarray(vertices, np.float32)),
                                  o3d.core.Tensor(np.ascontiguousarray(faces, np.uint32)))

    def first_hits(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rays = np.concatenate([origins, directions], axis=1).astype(np.float32)
        out = self._scene.cast_rays(self._o3d.core.Tensor(rays), nthreads=self._threads)
        dist = out["t_hit"].numpy().astype(np.float64)
        face = out["primitive_ids"].numpy().astype(np.int64)
        missed = ~np.isfinite(dist)
        dist[missed], face[missed] = np.inf, -1
        return dist, face


def converter_rays(level: np.ndarray, viewpoints_xy: np.ndarray, heights, n_rays: int):
    """Origins and unit directions laid out exactly as ``convert.free_space`` does."""
    azimuth = np.linspace(0.0, 2.0 * np.pi, n_rays, endpoint=False)
    directions = np.stack([np.cos(azimuth), np.sin(azimuth), np.zeros_like(azimuth)], axis=1)
    n_vp, n_h = len(viewpoints_xy), len(heights)
    origins = np.concatenate([np.repeat(viewpoints_xy, n_rays, axis=0), np.zeros((n_vp * n_rays, 1))], axis=1)
    origins = np.tile(origins, (n_h, 1))
    origins[:, 2] = np.repeat(np.asarray(heights, float), n_vp * n_rays)
    return origins, np.tile(directions, (n_vp * n_h, 1))


def time_backend(name: str, make, origins, directions, repeat: int):
    t0 = time.perf_counter()
    caster = make()
    # Both libraries commit (build) the BVH lazily on the first query: one ray forces it into the build time.
    caster.first_hits(origins[:1], directions[:1])
    build = time.perf_counter() - t0
    casts, cpus, result = [], [], None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        result = caster.first_hits(origins, directions)
        casts.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    best = int(np.argmin(casts))
    n = len(origins)
    print(f"{name:<22} build {build:6.3f} s | cast best {casts[best]:6.3f} s "
          f"(all: {', '.join(f'{c:.3f}' for c in casts)}) | {n / casts[best] / 1e6:6.2f} M rays/s | "
          f"CPU/wall {cpus[best] / casts[best]:.2f} | hits {np.isfinite(result[0]).mean():.1%}")
    return result


def agreement(a, b, label: str) -> None:
    (da, fa), (db, fb) = a, b
    hit_a, hit_b = np.isfinite(da), np.isfinite(db)
    both = hit_a & hit_b
    close = np.zeros(len(da), bool)
    close[both] = np.abs(da[both] - db[both]) <= 1e-3
    agree = close | (~hit_a & ~hit_b)
    diff = np.abs(da[both] - db[both])
    print(f"agreement {label}: same hit/miss {np.mean(hit_a == hit_b):.5%} "
          f"({np.sum(hit_a != hit_b)} rays differ) | agree (both miss, or both hit within 1 mm) "
          f"{agree.mean():.5%} | same face {np.mean(fa[both] == fb[both]):.5%} of common hits | "
          f"max |d diff| on common hits {diff.max() if len(diff) else 0:.2e} m, "
          f">1 mm: {np.sum(diff > 1e-3)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--face-size", type=float, default=0.065, help="m, generator face size (0.065: ~0.5-0.9M faces)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=0, help="Open3D threads, 0: automatic")
    args = parser.parse_args()

    print(f"cores {os.cpu_count()}, load average at start {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    scan = generate_scan(office_plan(1, width=30.0, depth=16.0),
                         ScanConfig(seed=1, face_size=args.face_size, scanned_rooms="all"))
    vertices = np.asarray(scan.mesh.vertices, float)
    faces = np.asarray(scan.mesh.faces, np.int64)
    cfg = ConvertConfig()
    t0 = time.perf_counter()
    result = convert(vertices, faces, cfg)
    print(f"scan: {len(faces)} faces, {len(vertices)} vertices; convert once {time.perf_counter() - t0:.2f} s "
          f"(stages: {', '.join(f'{k} {v:.2f} s' for k, v in result.seconds.items())})")
    gravity = result.gravity
    level = vertices @ gravity.rotation.T  # levelled as convert does: z up, floor at 0
    level[:, 2] -= gravity.floor
    centres = result.map.pixel_to_world(result.viewpoints)
    origins, directions = converter_rays(level, centres, result.heights, cfg.n_rays)
    print(f"rays: {len(result.viewpoints)} viewpoints x {len(result.heights)} heights "
          f"({', '.join(f'{h:.2f}' for h in result.heights)} m) x {cfg.n_rays} azimuths = {len(origins)}")

    print(f"load average before timing {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    embree = time_backend("embreex (RayCaster)", lambda: RayCaster(level, faces), origins, directions, args.repeat)
    indexed = time_backend("embreex (every vertex)", lambda: IndexedEmbreeCaster(level, faces), origins, directions,
                           args.repeat)
    agreement(embree, indexed, "embreex soup vs indexed")
    try:
        import open3d as o3d
    except ImportError as exc:
        print(f"open3d unavailable ({exc}); pip install open3d (and apt-get install libusb-1.0-0) to compare")
        return
    print(f"open3d {o3d.__version__}")
    o3d_auto = time_backend(f"open3d (threads={args.threads or 'auto'})",
                            lambda: Open3DCaster(level, faces, args.threads), origins, directions, args.repeat)
    o3d_one = time_backend("open3d (threads=1)", lambda: Open3DCaster(level, faces, 1), origins, directions,
                           args.repeat)
    print(f"load average after timing {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    agreement(embree, o3d_auto, "embreex vs open3d")
    agreement(o3d_auto, o3d_one, "open3d auto vs 1 thread")


if __name__ == "__main__":
    main()
