"""convert against the scan generator's exact ground truth, for +Y and +Z up with a gravity tilt."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy import ndimage

from meshmap.convert import convert
from meshmap.synth import FLOOR, TALL_FURNITURE, WALL, ScanConfig, apartment_plan, generate_scan, office_plan

CASES = {
    "apartment +Y up, 1.5 deg tilt": (apartment_plan, 3, ScanConfig(seed=3, up="y", tilt_deg=1.5)),
    "office +Z up, 2 deg tilt": (office_plan, 4, ScanConfig(seed=4, up="z", tilt_deg=2.0)),
    "apartment +Z up, 1 deg tilt": (apartment_plan, 5, ScanConfig(seed=5, up="z", tilt_deg=1.0)),
}


@pytest.fixture(scope="module", params=list(CASES), ids=list(CASES))
def case(request):
    make_plan, plan_seed, cfg = CASES[request.param]
    plan = make_plan(plan_seed)
    scan = generate_scan(plan, cfg)
    result = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
    return plan, scan, result


def _surface_points(scan, kinds, per_m2=2000, seed=0):
    """Points sampled uniformly on the faces of the given kinds, in mesh coordinates."""
    mesh = scan.mesh
    keep = np.isin(scan.face_kind, kinds)
    sub = trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)
    count = int(sub.area * per_m2)
    points, _ = trimesh.sample.sample_surface(sub, count, seed=seed)
    return points


def _to_map(result, points):
    """Mesh points -> (pixel xy, height above floor) through the map's mesh_to_map."""
    m = result.map.mesh_to_map
    level = points @ m[:3, :3].T + m[:3, 3]
    return result.map.world_to_pixel(level[:, :2]), level[:, 2]


def _lookup(mask, px):
    ij = np.rint(px).astype(int)
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < mask.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < mask.shape[0])
    out = np.zeros(len(px), bool)
    out[inside] = mask[ij[inside, 1], ij[inside, 0]]
    return out, inside


def _in_band(result, z):
    return (z >= min(result.heights)) & (z <= max(result.heights))


def test_up_axis_within_one_degree(case):
    _, scan, result = case
    angle = np.degrees(np.arccos(np.clip(result.gravity.up @ scan.up, -1, 1)))
    assert angle < 1.0


def test_floor_and_ceiling_heights(case):
    _, scan, result = case
    floor_points = _surface_points(scan, [FLOOR], per_m2=50)
    _, z = _to_map(result, floor_points)
    assert abs(np.median(z)) < 0.03
    assert result.gravity.ceiling == pytest.approx(scan.ceiling_height, abs=0.05)


def test_wall_surface_lands_on_occupied_cells(case):
    _, scan, result = case
    px, z = _to_map(result, _surface_points(scan, [WALL]))
    near_occupied = ndimage.binary_dilation(result.map.occupied, np.ones((3, 3), bool))
    hit, _ = _lookup(near_occupied, px[_in_band(result, z)])
    assert hit.mean() >= 0.90


def test_occupied_cells_lie_on_walls_or_tall_objects(case):
    _, scan, result = case
    px, z = _to_map(result, _surface_points(scan, [WALL, TALL_FURNITURE]))
    truth = np.zeros(result.map.shape, bool)
    ij = np.rint(px[_in_band(result, z)]).astype(int)
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < truth.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < truth.shape[0])
    truth[ij[ok, 1], ij[ok, 0]] = True
    distance = ndimage.distance_transform_edt(~truth)
    assert (distance[result.map.occupied] <= 2.0).mean() >= 0.95


def test_scanned_floor_is_free(case):
    _, scan, result = case
    px, _ = _to_map(result, _surface_points(scan, [FLOOR], per_m2=400))
    free, _ = _lookup(result.map.free, px)
    assert free.mean() >= 0.90


def test_no_free_space_outside_scanned_rooms(case):
    plan, scan, result = case
    # cells clear of the scanned rooms and of the door openings next to them, by 3 cells
    scanned = ndimage.binary_dilation(scan.scanned | plan.doors, iterations=3)
    rows, cols = np.nonzero(~scanned)
    layout_xy = plan.layout_map().pixel_to_world(np.stack([cols, rows], 1).astype(float))
    px, _ = _to_map(result, scan.layout_to_mesh(layout_xy, 1.5))
    free, inside = _lookup(result.map.free, px)
    assert inside.sum() > 1000
    assert free[inside].mean() < 0.01


@pytest.mark.parametrize("fmt", ["ply", "obj", "glb", "off", "stl"])
def test_every_mesh_format_gives_the_same_map(tmp_path, fmt):
    from meshmap.cli import main
    from meshmap.occupancy import OccupancyMap

    scan = generate_scan(apartment_plan(8), ScanConfig(seed=8, up="y", tilt_deg=1.0, face_size=0.3))
    reference = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    path = tmp_path / f"scan.{fmt}"
    scan.mesh.export(path)
    assert main(["convert", str(path), "-o", str(tmp_path / "map.png"), "-q"]) == 0
    converted = OccupancyMap.load(tmp_path / "map.yaml")
    assert converted.shape == reference.shape
    assert (converted.grid != reference.grid).mean() < 0.002  # STL stores float32 vertices


def test_no_ceiling_is_reported_as_none_not_as_door_lintels():
    # an office has a dozen lintels whose undersides face down at door height
    scan = generate_scan(office_plan(15), ScanConfig(seed=15, ceiling_fraction=0.0))
    result = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
    assert result.gravity.ceiling is None
    assert max(result.heights) < 2.0


def test_inverted_winding_gives_the_same_map():
    scan = generate_scan(office_plan(9), ScanConfig(seed=9, up="y"))
    vertices, faces = np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)
    straight, inverted = convert(vertices, faces), convert(vertices, faces[:, ::-1])
    assert straight.gravity.winding == 1.0 and inverted.gravity.winding == -1.0
    assert inverted.gravity.ceiling == pytest.approx(straight.gravity.ceiling)
    assert (inverted.map.grid != straight.map.grid).mean() < 0.001
