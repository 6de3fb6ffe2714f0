"""convert against the scan generator's exact ground truth, for +Y and +Z up with a gravity tilt."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy import ndimage

from meshmap.convert import convert, convert_storeys, slice_heights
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


NARROW_ROOMS = {  # one furnished room narrower than it is tall: a long wall is larger than the floor seen
    "hall, +Z up": ("hall", ScanConfig(seed=201, scanned_rooms=["hall"], bend_deg=1.0)),
    "hall, +Y up": ("hall", ScanConfig(seed=201, scanned_rooms=["hall"], bend_deg=1.0, up="y")),
    "bedroom, +Z up": ("bedroom 1", ScanConfig(seed=205, scanned_rooms=["bedroom 1"], bend_deg=1.0)),
}


@pytest.mark.parametrize("room", list(NARROW_ROOMS))
def test_one_narrow_room_is_mapped_from_above_not_from_its_wall(room):
    from meshmap.align.similarity import Similarity
    from meshmap.label import mesh_to_pixels

    plan = apartment_plan(1, width=12.0, depth=9.0)
    scan = generate_scan(plan, NARROW_ROOMS[room][1])
    result = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
    assert np.degrees(np.arccos(np.clip(result.gravity.up @ scan.up, -1, 1))) < 1.0
    wall = scan.kind == WALL  # the map's walls are where the generator put them (a similarity; the scan bends)
    layout = plan.layout_map()
    src, dst = mesh_to_pixels(result.map, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    rms = np.sqrt(np.mean(np.sum((Similarity.fit(src, dst)(src) - dst) ** 2, axis=1))) * layout.resolution
    assert rms < 0.1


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


# ------------------------------------------------------------------ real scans as they come (issue #9)
SCANS = {
    # hand-held RGB-D scan: walls only up to the height the phone was held, no ceiling
    "low walls": (apartment_plan, 21, ScanConfig(seed=21, scan_top=1.37, ceiling_fraction=0.0)),
    # spatial-mapping mesh: 8 cm triangles, normals flipped at random, two layers of every wall, +Y up
    "coarse flipped doubled": (apartment_plan, 22, ScanConfig(seed=22, up="y", face_size=0.08, flip_fraction=0.5,
                                                             double_walls=0.03)),
    # walls scanned to 1.3 m in the bedrooms and the bathroom only: each region gets its own band
    "low walls in some rooms": (apartment_plan, 30, ScanConfig(seed=30, scanned_rooms="all", scan_top=1.3,
                                                              scan_top_rooms=(4, 5, 6))),
    "two storeys": (office_plan, 23, ScanConfig(seed=23, storeys=2)),
    "upper half only": (apartment_plan, 24, ScanConfig(seed=24, scan_bottom=1.3, ceiling_fraction=1.0)),
    "centimetres": (apartment_plan, 25, ScanConfig(seed=25, up="y", unit=100.0)),
}


@pytest.fixture(scope="module", params=list(SCANS), ids=list(SCANS))
def scan_case(request):
    make_plan, plan_seed, cfg = SCANS[request.param]
    scan = generate_scan(make_plan(plan_seed), cfg)
    return request.param, scan, convert_storeys(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))


def _storey_points(scan, kinds, storey, per_m2=2000):
    """Points on the faces of the given kinds of one storey, in mesh coordinates."""
    keep = np.isin(scan.face_kind, kinds) & (scan.storey[scan.mesh.faces[:, 0]] == storey)
    if not keep.any():
        return np.zeros((0, 3))
    sub = trimesh.Trimesh(scan.mesh.vertices, scan.mesh.faces[keep], process=False)
    points, _ = trimesh.sample.sample_surface(sub, int(sub.area / scan.pose.scale ** 2 * per_m2), seed=0)
    return points


def test_every_storey_is_mapped_at_its_floor(scan_case):
    name, scan, results = scan_case
    assert [r.storey for r in results] == list(range(scan.config.storeys))
    for r in results:
        true_floor = scan.layout_to_mesh(scan.true_xy[:100], r.storey * scan.storey_height)
        _, z = _to_map(r, true_floor)
        assert abs(np.median(z)) < (0.1 if name == "upper half only" else 0.03)


def test_scanned_walls_land_on_occupied_cells(scan_case):
    name, scan, results = scan_case
    for r in results:
        px, z = _to_map(r, _storey_points(scan, [WALL], r.storey))
        near_occupied = ndimage.binary_dilation(r.map.occupied, np.ones((3, 3), bool))
        assert _lookup(near_occupied, px[_in_band(r, z)])[0].mean() >= 0.90
        assert _lookup(near_occupied, px)[0].mean() >= 0.80  # every wall the scan saw, at any height


def test_occupied_cells_lie_on_scanned_walls(scan_case):
    _, scan, results = scan_case
    for r in results:
        px, z = _to_map(r, _storey_points(scan, [WALL, TALL_FURNITURE], r.storey))
        truth = np.zeros(r.map.shape, bool)
        ij = np.rint(px).astype(int)
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < truth.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < truth.shape[0])
        truth[ij[ok, 1], ij[ok, 0]] = True
        assert (ndimage.distance_transform_edt(~truth)[r.map.occupied] <= 2.0).mean() >= 0.95


def test_scanned_floor_is_free_whatever_the_normals(scan_case):
    name, scan, results = scan_case
    for r in results:
        points = _storey_points(scan, [FLOOR], r.storey, per_m2=400)
        if len(points):  # the upper half has no floor
            assert _lookup(r.map.free, _to_map(r, points)[0])[0].mean() >= 0.90


def test_band_stays_on_the_scanned_walls_and_says_why(scan_case):
    name, scan, results = scan_case
    top = scan.ceiling_height if scan.config.scan_top is None or scan.config.scan_top_rooms else scan.config.scan_top
    for r in results:
        assert scan.config.scan_bottom < min(r.bands[0].heights) and max(r.heights) < top  # bands[0]: most walls
        assert all(band.reason for band in r.bands) and sum(band.share for band in r.bands) == pytest.approx(1.0)
    if name == "low walls":
        assert "walls scanned up to" in results[0].bands[0].reason
    if name == "low walls in some rooms":  # furniture stays out where walls are tall: the standard band there
        assert results[0].bands[0].heights == slice_heights(results[0].gravity.ceiling)
        assert any(max(band.heights) < scan.config.scan_top for band in results[0].bands)
    if name == "upper half only":
        assert any("no floor" in note for note in results[0].notes)
    if name == "centimetres":
        assert any("centimetres, guessed" in note for note in results[0].notes)


def test_centimetres_give_the_metres_map():
    metres = generate_scan(apartment_plan(25), ScanConfig(seed=25, up="y"))
    cm = generate_scan(apartment_plan(25), ScanConfig(seed=25, up="y", unit=100.0))
    a = convert(np.asarray(metres.mesh.vertices), np.asarray(metres.mesh.faces)).map
    b = convert(np.asarray(cm.mesh.vertices), np.asarray(cm.mesh.faces)).map
    assert a.shape == b.shape and (a.grid != b.grid).mean() < 0.002
    points = np.asarray(metres.mesh.vertices[:100])
    ma, mb = a.mesh_to_map, b.mesh_to_map
    assert np.allclose(points @ ma[:3, :3].T + ma[:3, 3], 100 * points @ mb[:3, :3].T + mb[:3, 3], atol=1e-6)


def _write(tmp_path, scan, name="scan.ply"):
    path = tmp_path / name
    scan.mesh.export(path)
    return path


def test_map_without_walls_is_an_error_that_keeps_the_previous_map(tmp_path, capsys):
    from meshmap.cli import main

    scan = generate_scan(apartment_plan(21), ScanConfig(seed=21, scan_top=1.37, ceiling_fraction=0.0))
    path, out = _write(tmp_path, scan), tmp_path / "map.png"
    assert main(["convert", str(path), "-o", str(out), "-q"]) == 0
    before = out.read_bytes(), out.with_suffix(".yaml").read_bytes()
    capsys.readouterr()
    assert main(["convert", str(path), "-o", str(out), "-q", "--heights", "1.5", "1.7", "1.9"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "walls end at 1.4" in err and "try --heights 0.8 1.0 1.2" in err
    assert (out.read_bytes(), out.with_suffix(".yaml").read_bytes()) == before


def test_one_vertical_rectangle_is_no_map(tmp_path, capsys):
    from meshmap.cli import main

    path = tmp_path / "rectangle.ply"
    trimesh.Trimesh([[0, 0, 0], [5, 0, 0], [5, 0, 3], [0, 0, 3]], [[0, 1, 2], [0, 2, 3]]).export(path)
    assert main(["convert", str(path), "-o", str(tmp_path / "map.png"), "-q"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and ("no walls" in err or "no floor" in err)
    assert not (tmp_path / "map.png").exists()


def test_storeys_are_written_one_map_each_with_their_floor_height(tmp_path, capsys):
    import yaml

    from meshmap.cli import main

    scan = generate_scan(apartment_plan(26), ScanConfig(seed=26, storeys=2, up="y"))
    path = _write(tmp_path, scan)
    assert main(["convert", str(path), "-o", str(tmp_path / "map.png"), "-q"]) == 0
    assert sorted(p.name for p in tmp_path.glob("map*")) == ["map_storey0.png", "map_storey0.yaml",
                                                             "map_storey1.png", "map_storey1.yaml"]
    heights = [yaml.safe_load((tmp_path / f"map_storey{k}.yaml").read_text())["floor_height"] for k in (0, 1)]
    assert heights[0] == 0.0 and heights[1] == pytest.approx(scan.storey_height, abs=0.03)
    assert main(["convert", str(path), "-o", str(tmp_path / "upper.png"), "-q", "--storey", "1"]) == 0
    assert (tmp_path / "upper.png").exists() and not (tmp_path / "upper_storey1.png").exists()
    assert main(["convert", str(path), "-o", str(tmp_path / "x.png"), "-q", "--storey", "2"]) == 2
    assert "no storey 2" in capsys.readouterr().err


@pytest.mark.parametrize("unit, scale", [("mm", 1000.0), ("in", 1 / 0.0254), ("0.01", 100.0)])
def test_unit_option(tmp_path, unit, scale):
    from meshmap.cli import main
    from meshmap.occupancy import OccupancyMap

    scan = generate_scan(apartment_plan(27), ScanConfig(seed=27, unit=scale, face_size=0.3))
    path = _write(tmp_path, scan)
    assert main(["convert", str(path), "-o", str(tmp_path / "map.png"), "-q", "--unit", unit]) == 0
    m = OccupancyMap.load(tmp_path / "map.yaml")
    assert 50 < m.shape[0] * m.resolution * m.shape[1] * m.resolution < 400  # m^2: an apartment, not a city


def test_upper_half_of_a_box_room_is_mapped_and_says_so():
    # the upper half of a room, as tablets that run out of memory leave it: walls and ceiling only
    room = trimesh.creation.box((4.0, 3.0, 1.2))
    room.apply_translation((0, 0, 1.9))
    room.invert()
    room.update_faces(room.triangles_center[:, 2] > 1.4)  # drop the floor
    room = room.subdivide_to_size(0.2)
    # a stray fragment where the floor is taken to be (2.6 m below the ceiling) must not be taken for it
    stray = trimesh.Trimesh([[1.0, 1.0, -0.1], [1.1, 1.0, -0.1], [1.0, 1.1, -0.08]], [[0, 1, 2]])
    room = trimesh.util.concatenate([room, stray])
    result = convert(np.asarray(room.vertices), np.asarray(room.faces))
    assert any("no floor" in note for note in result.notes)
    assert result.map.occupied.sum() * result.map.resolution > 0.8 * 2 * (4.0 + 3.0)


def test_walls_lower_than_furniture_ask_for_heights_that_then_work(tmp_path, capsys):
    from meshmap.cli import main

    scan = generate_scan(apartment_plan(40), ScanConfig(seed=40, scan_top=1.0, ceiling_fraction=0.0))
    path, out = _write(tmp_path, scan), tmp_path / "map.png"
    assert main(["convert", str(path), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert "end at 1.00 m" in err and not out.exists()
    heights = err.split("try --heights ")[1].split()
    assert main(["convert", str(path), "-o", str(out), "-q", "--heights", *heights]) == 0


def test_fast_ply_reader_reads_what_trimesh_reads(tmp_path):
    from meshmap.mesh_io import load_arrays, load_mesh

    scan = generate_scan(apartment_plan(8), ScanConfig(seed=8, face_size=0.4))
    triangles = tmp_path / "triangles.ply"
    scan.mesh.export(triangles, encoding="binary")
    quads = tmp_path / "quads.ply"  # a binary PLY of quads: trimesh splits them, the fast reader gives way
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
              "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n")
    corners = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], "<f4")
    quads.write_bytes(header.encode() + corners.tobytes() + bytes([4]) + np.arange(4, dtype="<i4").tobytes())
    for path in (triangles, quads):
        vertices, faces = load_arrays(path)
        mesh = load_mesh(path)
        assert np.array_equal(vertices, mesh.vertices) and np.array_equal(faces, mesh.faces)
    assert len(load_arrays(quads)[1]) == 2
