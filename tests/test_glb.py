"""GLB export: one node per room named after it, the Khronos validator's approval, trimesh reads it back."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import trimesh

VALIDATE = """
const validator = require("gltf-validator");
validator.validateBytes(new Uint8Array(require("fs").readFileSync(process.argv[1])))
  .then((report) => console.log(JSON.stringify(report.issues)))
  .catch((error) => { console.error(String(error)); process.exit(1); });
"""
# where .ci/run installs the validator (npm install --prefix)
NODE_MODULES = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "meshmap-ci" / "node_modules"


def expected_rooms(labelled):
    ply = trimesh.load(labelled, process=False)
    room_id = np.asarray(ply.metadata["_ply_raw"]["vertex"]["data"]["room_id"])
    r = room_id[ply.faces]
    two_agree = (r[:, 0] == r[:, 1]) | (r[:, 0] == r[:, 2]) | (r[:, 1] == r[:, 2])
    face_room = np.where(two_agree, np.median(r, axis=1).astype(int), r[:, 0])  # the room two vertices share
    return ply, room_id, face_room


def test_glb_has_one_node_per_room_with_its_vertices(labelled_sample):
    ply, room_id, face_room = expected_rooms(labelled_sample)
    legend = json.loads(labelled_sample.with_suffix(".json").read_text())["legend"]
    names = {0: "no room"} | {r["id"]: r["name"] for r in legend}
    scene = trimesh.load(labelled_sample.with_suffix(".glb"))
    nodes = {node: scene.geometry[geometry] for node, geometry in
             ((n, scene.graph[n][1]) for n in scene.graph.nodes_geometry)}
    assert sorted(nodes) == sorted(names[r] for r in np.unique(face_room))
    assert sum(len(mesh.faces) for mesh in nodes.values()) == len(ply.faces)
    for room, name in names.items():
        if name not in nodes:
            continue
        used = np.unique(ply.faces[face_room == room])
        mesh = nodes[name]
        assert len(mesh.vertices) == len(used), name
        assert np.array_equal(np.asarray(mesh.vertex_attributes["_ROOM_ID"]).ravel(), room_id[used]), name
        assert np.array_equal(mesh.visual.vertex_colors[:, :3], ply.visual.vertex_colors[used, :3]), name
        # the root node levels the floor: vertices in the scene frame keep their place relative to each other
        world = trimesh.transform_points(mesh.vertices, scene.graph[name][0])
        assert np.allclose(np.linalg.norm(world - world[0], axis=1),
                           np.linalg.norm(ply.vertices[used] - ply.vertices[used[0]], axis=1), atol=1e-4)


def test_glb_up_axis_is_gltf_plus_y(labelled_sample):
    summary = json.loads(labelled_sample.with_suffix(".json").read_text())
    scene = trimesh.load(labelled_sample.with_suffix(".glb"))
    turn = scene.graph["hall"][0][:3, :3]
    assert np.allclose(turn @ summary["convert"]["up"], [0, 1, 0], atol=1e-4)


def test_glb_passes_the_khronos_validator(labelled_sample):
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed")
    env = dict(os.environ)
    env["NODE_PATH"] = os.pathsep.join(p for p in (env.get("NODE_PATH"), str(NODE_MODULES)) if p)
    found = subprocess.run([node, "-e", "require.resolve('gltf-validator')"], env=env, capture_output=True)
    if found.returncode != 0:
        pytest.skip(f"npm gltf-validator is not installed (npm install --prefix {NODE_MODULES.parent} gltf-validator)")
    run = subprocess.run([node, "-e", VALIDATE, str(labelled_sample.with_suffix(".glb"))], env=env,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    issues = json.loads(run.stdout)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"][:5]
