"""The synthetic scan generator: its meshes agree with the plan and with their own ground truth."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import trimesh

from meshmap.occupancy import OccupancyMap
from meshmap.synth import (CEILING, CLUTTER, FLOOR, FURNITURE, TALL_FURNITURE, WALL, ScanConfig, SyntheticScan,
                           apartment_plan, generate_scan, office_plan, plan_from_layout)

E5_LAYOUT = Path(__file__).resolve().parents[2] / "shared/data/halmstad/maps/E5/layout/E5_layout.png"


@pytest.fixture(scope="module")
def apartment():
    return apartment_plan(seed=3)


@pytest.fixture(scope="module")
def scan(apartment):
    return generate_scan(apartment, ScanConfig(seed=5, face_size=0.25))


def cells(plan, xy):
    """(row, col) of the plan cells holding layout-frame points."""
    px = plan.layout_map().world_to_pixel(xy)
    return np.floor(px[:, 1] + 0.5).astype(int), np.floor(px[:, 0] + 0.5).astype(int)


def angle_deg(a, b):
    return np.degrees(np.arccos(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


# ------------------------------------------------------------------ plans
@pytest.mark.parametrize("make", [office_plan, apartment_plan])
def test_plan_rasters_are_disjoint_and_rooms_connect_through_doors(make):
    plan = make(seed=1)
    assert not (plan.walls & plan.doors).any()
    assert not ((plan.rooms > 0) & (plan.walls | plan.doors)).any()
    assert set(np.unique(plan.rooms)) - {0} == set(plan.names)
    assert len(set(plan.names.values())) == len(plan.names)
    graph, seen, todo = plan.adjacency(), set(), [min(plan.names)]
    while todo:
        r = todo.pop()
        if r not in seen:
            seen.add(r)
            todo += list(graph[r])
    assert seen == set(plan.names)


def test_office_and_apartment_have_the_requested_size():
    office, flat = office_plan(seed=0), apartment_plan(seed=0)
    for plan, (w, h) in ((office, (20, 12)), (flat, (12, 9))):
        rows, cols = np.nonzero(plan.walls)
        assert (np.ptp(cols) + 1) * plan.resolution == pytest.approx(w + 0.25, abs=0.06)
        assert (np.ptp(rows) + 1) * plan.resolution == pytest.approx(h + 0.25, abs=0.06)
    assert {"corridor", "office 1"} <= set(office.names.values())
    assert set(flat.names.values()) == {"hall", "living room", "kitchen", "bedroom 1", "bedroom 2", "bathroom"}


def test_door_openings_are_between_08_and_1_m_wide(apartment):
    n, labels, stats, _ = cv2.connectedComponentsWithStats(apartment.doors.astype(np.uint8))
    widths = np.maximum(stats[1:, cv2.CC_STAT_WIDTH], stats[1:, cv2.CC_STAT_HEIGHT]) * apartment.resolution
    assert n - 1 == 6 and np.all((widths >= 0.8 - 1e-9) & (widths <= 1.0 + 1e-9))


def test_plan_save_writes_layout_rooms_and_names_with_points_inside_rooms(apartment, tmp_path):
    apartment.save(tmp_path)
    layout = OccupancyMap.load(tmp_path / "layout.yaml")
    assert np.array_equal(layout.grid, apartment.layout_map().grid)
    faces = cv2.dilate(apartment.inside.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))) > 0
    assert np.array_equal(layout.occupied, apartment.walls & faces) and np.array_equal(layout.free, apartment.inside)
    rooms = cv2.imread(str(tmp_path / "rooms.png"), cv2.IMREAD_UNCHANGED)
    assert rooms.dtype == np.uint16 and np.array_equal(rooms, apartment.rooms)
    names = json.loads((tmp_path / "names.json").read_text())
    by_name = {n: r for r, n in apartment.names.items()}
    for name, (x, y) in names.items():
        assert rooms[int(y), int(x)] == by_name[name]


def test_plan_from_layout_recovers_rooms_and_doors_of_a_procedural_plan():
    plan = office_plan(seed=2)
    back = plan_from_layout(plan.layout_map())
    assert np.array_equal(back.walls, plan.layout_map().occupied)  # the walls' surfaces
    assert len(back.names) == len(plan.names)
    iou = (back.doors & plan.doors).sum() / (back.doors | plan.doors).sum()
    assert iou > 0.9


@pytest.mark.skipif(not E5_LAYOUT.is_file(), reason="shared Halmstad data not present")
def test_plan_from_e5_layout_finds_offices_around_one_corridor():
    plan = plan_from_layout(OccupancyMap.load(E5_LAYOUT, resolution=0.02))
    assert len(plan.names) >= 15 and plan.doors.any()
    assert len(plan.adjacency()[1]) >= 10  # the corridor reaches most offices


# ------------------------------------------------------------------ scans
@pytest.mark.parametrize("up, axis", [("z", [0, 0, 1]), ("y", [0, 1, 0])])
def test_true_up_matches_requested_axis_and_tilt(apartment, up, axis):
    s = generate_scan(apartment, ScanConfig(seed=1, face_size=0.3, up=up, tilt_deg=1.7))
    assert np.linalg.norm(s.up) == pytest.approx(1.0)
    assert angle_deg(s.up, axis) == pytest.approx(1.7, abs=1e-6)
    heights = s.mesh.vertices[s.kind == FLOOR] @ s.up  # the floor is a plane normal to up
    assert heights.std() < 0.02


def test_wall_vertices_lie_on_wall_cell_boundaries(apartment, scan):
    xy = scan.true_xy[scan.kind == WALL] / apartment.resolution
    on_line = np.minimum(np.abs(xy[:, 0] - np.round(xy[:, 0])), np.abs(xy[:, 1] - np.round(xy[:, 1])))
    assert on_line.max() < 1e-6
    solid = cv2.dilate((apartment.walls | apartment.doors).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    r, c = cells(apartment, scan.true_xy[scan.kind == WALL])
    assert solid[r, c].all()


def test_true_xy_is_in_the_layout_frame_even_for_a_rotated_map_origin(apartment):
    layout = apartment.layout_map()
    plan = plan_from_layout(OccupancyMap(layout.grid, layout.resolution, (3.0, -2.0, 0.3)))
    s = generate_scan(plan, ScanConfig(seed=1, face_size=0.3, scanned_rooms="all"))
    px = plan.layout_map().world_to_pixel(s.true_xy[s.kind == WALL]) + 0.5  # cell corners at integers
    assert np.minimum(*np.abs(px - np.round(px)).T).max() < 1e-6
    faces = s.mesh.faces[s.face_kind == FLOOR]
    r, c = cells(plan, s.true_xy[faces].mean(axis=1))
    assert plan.inside[r, c].all()


def test_wall_vertices_face_scanned_rooms_only(scan):
    rooms = set(np.unique(scan.room[scan.kind == WALL])) - {0}
    assert rooms == set(scan.scanned_rooms)


def test_layout_to_mesh_reproduces_vertices_within_the_noise(apartment):
    s = generate_scan(apartment, ScanConfig(seed=2, face_size=0.3, noise=0.015, up="y"))
    residual = s.mesh.vertices - s.layout_to_mesh(s.true_xy, s.true_z)
    assert residual.std(axis=0) == pytest.approx([0.015] * 3, rel=0.1)
    assert np.abs(residual).max() < 0.1
    exact = generate_scan(apartment, ScanConfig(seed=2, face_size=0.3, noise=0.0))
    assert np.allclose(exact.mesh.vertices, exact.layout_to_mesh(exact.true_xy, exact.true_z), atol=1e-9)


def test_bend_is_smooth_and_changes_lengths_by_a_few_percent_only(apartment):
    s = generate_scan(apartment, ScanConfig(seed=4, face_size=0.3, noise=0.0, bend_deg=3.0, scale_drift=0.02))
    grid = np.stack(np.meshgrid(np.linspace(1, 13, 25), np.linspace(1, 10, 19)), -1).reshape(-1, 2)
    a, b = s.layout_to_mesh(grid, 0.0), s.layout_to_mesh(grid + [0.5, 0.0], 0.0)
    stretch = np.linalg.norm(b - a, axis=1) / 0.5
    assert np.all(np.abs(stretch - 1) < 0.04) and np.ptp(stretch) > 0.01  # scale drift + bending of a 9 m width
    heading = np.degrees(np.arctan2(*(b - a)[:, [1, 0]].T))  # rigid parts drop out of the spread
    assert 1.0 < np.ptp(heading) < 4.0


def test_floors_only_in_scanned_rooms(apartment, scan):
    faces = scan.mesh.faces[scan.face_kind == FLOOR]
    r, c = cells(apartment, scan.true_xy[faces].mean(axis=1))
    assert (scan.scanned | apartment.doors)[r, c].all()
    assert set(np.unique(apartment.rooms[r, c])) - {0} == set(scan.scanned_rooms)
    assert np.allclose(scan.true_z[scan.kind == FLOOR], 0.0)


def test_random_scanned_subset_is_connected_and_covers_60_to_80_percent_of_rooms():
    plan = office_plan(seed=0)
    graph = plan.adjacency()
    for seed in range(3):
        s = generate_scan(plan, ScanConfig(seed=seed, face_size=0.5))
        ids = set(s.scanned_rooms)
        assert 0.55 <= len(ids) / len(plan.names) <= 0.85
        seen, todo = set(), [min(ids)]
        while todo:
            r = todo.pop()
            if r not in seen:
                seen.add(r)
                todo += [n for n in graph[r] if n in ids]
        assert seen == ids
        assert np.array_equal(s.scanned, np.isin(plan.rooms, s.scanned_rooms))


def test_scanned_rooms_all_and_by_name(apartment):
    assert set(generate_scan(apartment, ScanConfig(scanned_rooms="all", face_size=0.5)).scanned_rooms) == set(
        apartment.names)
    s = generate_scan(apartment, ScanConfig(scanned_rooms=["hall", "kitchen"], face_size=0.5))
    assert {apartment.names[r] for r in s.scanned_rooms} == {"hall", "kitchen"}


def test_face_count_scales_with_face_size(apartment):
    counts = [len(generate_scan(apartment, ScanConfig(seed=1, face_size=f)).mesh.faces) for f in (0.4, 0.2)]
    assert 3.0 < counts[1] / counts[0] < 4.5


def test_triangles_are_no_larger_than_face_size(scan):
    tri = scan.true_xy[scan.mesh.faces]
    z = scan.true_z[scan.mesh.faces]
    p = np.concatenate([tri, z[..., None]], -1)[scan.face_kind != CLUTTER]
    edges = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
    assert edges.max() <= 0.25 * np.sqrt(2) + 1e-9


def test_same_seed_gives_the_same_scan_and_another_seed_does_not(apartment):
    a, b = (generate_scan(apartment, ScanConfig(seed=9, face_size=0.3)) for _ in range(2))
    assert np.array_equal(a.mesh.vertices, b.mesh.vertices) and np.array_equal(a.mesh.faces, b.mesh.faces)
    c = generate_scan(apartment, ScanConfig(seed=10, face_size=0.3))
    assert not np.array_equal(a.mesh.vertices[:100], c.mesh.vertices[:100])


def test_furniture_heights_lintels_lamps_and_ceiling(apartment):
    s = generate_scan(apartment, ScanConfig(seed=3, face_size=0.25, noise=0.0, ceiling_height=2.7,
                                            scanned_rooms="all"))
    tops = lambda k: s.true_z[s.kind == k].max()  # noqa: E731
    assert 0.4 < tops(FURNITURE) <= 1.0 and 1.8 <= tops(TALL_FURNITURE) <= 2.1
    assert np.allclose(s.true_z[s.kind == CEILING], 2.7)
    r, c = cells(apartment, s.true_xy)
    lintel = (s.kind == WALL) & apartment.doors[r, c] & np.isclose(s.true_z, 2.05)
    assert lintel.any()  # undersides of the lintels over the door openings
    inside = (apartment.rooms > 0)[r, c]
    lamp = (s.kind == CLUTTER) & inside & (s.true_z > 2.7 - 0.7 - 1e-9)
    assert lamp.any()


def test_ceiling_covers_about_the_requested_fraction(apartment):
    s = generate_scan(apartment, ScanConfig(seed=3, face_size=0.25, ceiling_fraction=0.5, hole_fraction=0.0))
    area = lambda k: trimesh.Trimesh(s.mesh.vertices, s.mesh.faces[s.face_kind == k], process=False).area  # noqa
    assert area(CEILING) / s.scanned.sum() / apartment.resolution**2 == pytest.approx(0.5, abs=0.1)


def test_holes_remove_about_five_percent_of_the_area(apartment):
    area = lambda f: generate_scan(apartment, ScanConfig(seed=6, face_size=0.25, noise=0, strays=0,  # noqa
                                                         hole_fraction=f)).mesh.area
    assert area(0.05) / area(0.0) == pytest.approx(0.95, abs=0.015)


def test_some_stray_fragments_float_outside_the_walls(apartment, scan):
    r, c = cells(apartment, scan.true_xy)
    h, w = apartment.shape
    ok = (r >= 0) & (r < h) & (c >= 0) & (c < w)
    outside = ~ok.copy()
    outside[ok] = ~(apartment.inside | apartment.walls)[r[ok], c[ok]]
    assert (scan.kind[outside] == CLUTTER).all() and outside.sum() > 0


def test_save_and_load_round_trip(scan, tmp_path):
    scan.save(tmp_path)
    back = SyntheticScan.load(tmp_path)
    assert back.mesh.visual.vertex_colors.shape == (len(scan.mesh.vertices), 4)
    assert np.allclose(back.mesh.vertices, scan.mesh.vertices, atol=1e-5)
    assert np.array_equal(back.mesh.faces, scan.mesh.faces)
    for name in ("true_xy", "true_z", "kind", "face_kind", "room", "up", "scanned"):
        assert np.array_equal(getattr(back, name), getattr(scan, name))
    pts = np.array([[2.0, 3.0], [10.0, 7.5]])
    assert np.allclose(back.layout_to_mesh(pts, 1.0), scan.layout_to_mesh(pts, 1.0))


def test_no_furniture_side_faces_a_wall():
    """The backs of wardrobes and shelves against walls are never scanned, so never generated."""
    from meshmap.synth import FURNITURE, TALL_FURNITURE

    plan = office_plan(3)
    scan = generate_scan(plan, ScanConfig(seed=3, noise=0.0, bend_deg=0.0, scale_drift=0.0, tilt_deg=0.0,
                                          yaw_deg=0.0, translation=(0.0, 0.0, 0.0), hole_fraction=0.0))
    mesh = scan.mesh
    furniture = np.isin(scan.face_kind, [FURNITURE, TALL_FURNITURE]) & (np.abs(mesh.face_normals[:, 2]) < 0.5)
    layout = plan.layout_map()
    centre = mesh.triangles_center[furniture]
    front = centre[:, :2] + 0.5 * plan.resolution * mesh.face_normals[furniture, :2]
    ij = np.floor(layout.world_to_pixel(front) + 0.5).astype(int)
    assert furniture.any()
    assert not plan.walls[ij[:, 1], ij[:, 0]].any()


def test_real_scan_defects_follow_their_config(apartment):
    base = dict(seed=6, face_size=0.3, noise=0.0, strays=0)
    low = generate_scan(apartment, ScanConfig(**base, scan_top=1.37, ceiling_fraction=0.0))
    assert low.true_z.max() == pytest.approx(1.37) and not (low.kind == CEILING).any()
    upper = generate_scan(apartment, ScanConfig(**base, scan_bottom=1.3))
    assert upper.true_z.min() == pytest.approx(1.3) and not (upper.kind == FLOOR).any()
    two = generate_scan(apartment, ScanConfig(**base, storeys=2))
    assert set(np.unique(two.storey)) == {0, 1} and two.storey_height == pytest.approx(two.ceiling_height + 0.3)
    assert np.allclose(two.mesh.vertices, two.layout_to_mesh(two.true_xy, two.true_z + two.storey * two.storey_height))
    cm = generate_scan(apartment, ScanConfig(**base, unit=100.0))
    metres = generate_scan(apartment, ScanConfig(**base))
    assert np.allclose(cm.mesh.vertices, 100 * metres.mesh.vertices)
    flipped = generate_scan(apartment, ScanConfig(**base, flip_fraction=0.5))
    same = (flipped.mesh.faces == metres.mesh.faces).all(axis=1)
    assert 0.45 < 1 - same.mean() < 0.55
    doubled = generate_scan(apartment, ScanConfig(**base, double_walls=0.03))
    assert (doubled.kind == WALL).sum() > 1.8 * (metres.kind == WALL).sum()
