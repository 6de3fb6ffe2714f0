"""The labelled PLY read by other tools: MeshLab's per-vertex quality, Open3D's tensor API."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh


def test_room_id_is_also_the_vertex_quality_meshlab_shows(labelled_sample):
    header = labelled_sample.read_bytes().split(b"end_header")[0].decode("ascii")
    assert "property float quality" in header and "property int room_id" in header
    data = trimesh.load(labelled_sample, process=False).metadata["_ply_raw"]["vertex"]["data"]
    assert np.array_equal(data["quality"], data["room_id"].astype(np.float32))


def test_open3d_tensor_api_reads_room_id(labelled_sample):
    try:
        import open3d as o3d  # optional and large: not in CI; libusb-1.0-0 is needed on Debian
    except (ImportError, OSError) as exc:
        pytest.skip(f"open3d does not import: {exc}")
    cloud = o3d.t.io.read_point_cloud(str(labelled_sample))
    room_id = cloud.point.room_id.numpy().ravel()
    legend = json.loads(labelled_sample.with_suffix(".json").read_text())
    counts = np.bincount(room_id)
    assert counts[0] == legend["unlabelled_vertices"]
    assert all(counts[r["id"]] == r["vertices"] for r in legend["legend"])
    assert np.allclose(cloud.point.positions.numpy(), trimesh.load(labelled_sample, process=False).vertices, atol=1e-6)
