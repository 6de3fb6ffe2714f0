"""Layouts from drawings: SVG and DXF rasterised at a chosen resolution, then aligned to."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from meshmap.align import align
from meshmap.layouts import LayoutOptions, read_layout
from meshmap.layouts.svg import rasterise_svg
from meshmap.cli import main
from meshmap.errors import MeshmapError
from test_align_synthetic import scan

def load_layout(path, resolution=None, **options):
    """The map align sees of a layout read with these options."""
    return read_layout(path, LayoutOptions(resolution, **options)).map


HALMSTAD = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "halmstad"

SVG = """<svg xmlns="http://www.w3.org/2000/svg" width="1800" height="1500" viewBox="0 0 1800 1500">
  <path d="M 0,0 H 1800 V 1500 H 0 Z M 100,100 V 1400 H 1700 V 100 Z" style="fill:#000;fill-opacity:0.5;stroke:none"/>
  <g transform="translate(100,100)" style="fill:none;stroke:#000000;stroke-width:10">
    <rect x="0" y="0" width="1600" height="1300"/>
    <path d="m 600,0 v 200 m 0,110 v 990 M 600,650 h 500 m 120,0 h 380"/>
    <line x1="1100" y1="0" x2="1100" y2="400"/>
    <polyline points="0,900 300,900 300,1300"/>
  </g>
</svg>
"""


def test_svg_is_rasterised_at_the_chosen_resolution(tmp_path):
    (tmp_path / "plan.svg").write_text(SVG)
    plan = read_layout(tmp_path / "plan.svg", LayoutOptions(0.05, svg_unit=0.01))  # 1 unit = 1 cm: 18 m x 15 m
    m = plan.map
    assert m.shape == (300, 360) and m.resolution == 0.05
    assert plan.walls[20, 20:340].mean() > 0.95  # the top wall, at y = 100 units = row 20
    assert plan.walls[20:60, 140].mean() > 0.9 and not plan.walls[70, 140]  # the wall at x = 700 with a door
    assert m.unknown[5, 5] and m.free[150, 100]  # translucent grey outside, white inside
    # the wall surface alignment fits, one pixel (the mass's edge, or its anti-aliased grey) on the face towards
    # the inside: below the top wall, on both sides of the partition
    top, face = np.flatnonzero(plan.walls[:40, 100]), np.flatnonzero(m.occupied[:40, 100])
    assert len(face) == 1 and top.max() <= face[0] <= top.max() + 1
    mass, faces = np.flatnonzero(plan.walls[40, 120:160]) + 120, np.flatnonzero(m.occupied[40, 120:160]) + 120
    assert len(faces) == 2 and mass.min() - 1 <= faces[0] <= mass.min() and mass.max() <= faces[1] <= mass.max() + 1


@pytest.mark.parametrize("x0, y0", [(0, 0), (-7.0, 3.0)])
def test_svg_rect_edges_land_on_pixel_boundaries(tmp_path, x0, y0):
    """viewBox (x0, y0) is the top-left corner of the top-left pixel: a rect on whole units covers whole pixels,
    also one that leaves the page; nothing half-covered, nothing shifted."""
    (tmp_path / "r.svg").write_text(
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{x0} {y0} 100 80">'
        f'<rect x="{x0 + 10}" y="{y0 + 20}" width="30" height="40" fill="#000"/>'
        f'<rect x="{x0 + 70}" y="{y0 - 5}" width="50" height="15" style="fill:#000000"/></svg>')
    m = rasterise_svg(tmp_path / "r.svg", 0.05, unit=0.05)  # one pixel per unit; the page as drawn
    expected = np.zeros((80, 100), bool)
    expected[20:60, 10:40] = True
    expected[0:10, 70:100] = True
    assert np.array_equal(m.occupied, expected) and np.array_equal(m.free, ~expected)


def test_svg_too_large_to_paint_is_refused(tmp_path):
    (tmp_path / "big.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 9000 100">'
                                      '<rect x="0" y="0" width="10" height="10"/></svg>')
    with pytest.raises(MeshmapError, match="needs 1 to 8000 px per side"):
        load_layout(tmp_path / "big.svg", 0.02, svg_unit=0.02)  # 9000 px, painted at 18000


def test_sensor_map_aligns_to_an_svg_layout(tmp_path):
    (tmp_path / "plan.svg").write_text(SVG)
    layout = load_layout(tmp_path / "plan.svg", 0.05, svg_unit=0.01)
    s = scan(layout, 63.0, scale=1.1, keep_x=(0.0, 0.8), clutter=5)
    a = align(s.sensor, layout)
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    assert a.accepted and np.percentile(np.linalg.norm(a.forward(p) - s.truth(p), axis=1), 95) < 2.0


@pytest.mark.parametrize("resolution", [0.0, -0.05, float("nan")])
def test_a_resolution_that_is_not_positive_is_refused_not_replaced(tmp_path, resolution):
    (tmp_path / "plan.svg").write_text(SVG)
    for path in (tmp_path / "plan.svg", _dxf(tmp_path / "plan.dxf")):
        with pytest.raises(MeshmapError, match="resolution must be a positive"):
            load_layout(path, resolution, svg_unit=0.01)


def _dxf(path, units=4, layer="A-WALL"):
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = units  # 4 = millimetres
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (16000, 0), (16000, 13000), (0, 13000)], close=True, dxfattribs={"layer": layer})
    msp.add_line((6000, 13000), (6000, 11000), dxfattribs={"layer": layer})
    msp.add_line((6000, 9900), (6000, 0), dxfattribs={"layer": layer})
    msp.add_line((6000, 6500), (11000, 6500), dxfattribs={"layer": layer})
    msp.add_arc((13000, 3000), 2000, 90, 180, dxfattribs={"layer": layer})
    block = doc.blocks.new("PILLAR")
    block.add_lwpolyline([(0, 0), (400, 0), (400, 400), (0, 400)], close=True, dxfattribs={"layer": layer})
    msp.add_blockref("PILLAR", (9000, 3000), dxfattribs={"layer": layer})
    msp.add_line((1000, 1000), (5000, 5000), dxfattribs={"layer": "FURNITURE"})
    doc.saveas(path)
    return path


def test_dxf_walls_are_rasterised_in_metres_from_the_header(tmp_path):
    m = load_layout(_dxf(tmp_path / "plan.dxf"), 0.05)
    assert m.shape == (300, 360)  # 16 m x 13 m plus 1 m margins
    corner = m.world_to_pixel(np.array([[0.0, 0.0], [16.0, 13.0]]))
    assert np.allclose(corner, [[19.5, 279.5], [339.5, 19.5]])
    on_wall = np.round(m.world_to_pixel(np.array([[6.0, 3.0], [8.0, 6.5], [11.0, 3.0], [9.2, 3.0]]))).astype(int)
    assert m.occupied[on_wall[:, 1], on_wall[:, 0]].all()  # line, line, arc's end, pillar from a block
    furniture = np.round(m.world_to_pixel(np.array([[3.0, 3.0]]))).astype(int)[0]
    assert not m.occupied[furniture[1], furniture[0]]  # not a wall layer


def test_sensor_map_aligns_to_a_dxf_layout_from_the_command_line(tmp_path, capsys):
    layout = load_layout(_dxf(tmp_path / "plan.dxf"), 0.05)
    s = scan(layout, 250.0, scale=0.9, keep_x=(0.2, 1.0), clutter=5)
    s.sensor.save(tmp_path / "sensor.png")
    assert main(["align", str(tmp_path / "sensor.yaml"), str(tmp_path / "plan.dxf"), "--dst-resolution", "0.05",
                 "-o", str(tmp_path / "a.json")]) == 0
    assert '"accepted": true' in capsys.readouterr().out


def test_dxf_without_units_is_read_in_the_unit_its_size_says_and_without_walls_is_refused(tmp_path):
    from meshmap.layouts import LayoutOptions, read_layout

    plan = read_layout(_dxf(tmp_path / "a.dxf", units=0), LayoutOptions(0.05))
    assert plan.metres_per_unit == 0.001 and plan.shape == (300, 360)       # 16 000 units: a 16 m plan in mm
    assert any("taken as mm" in n for n in plan.notes)
    with pytest.raises(MeshmapError, match="no wall lines"):
        load_layout(_dxf(tmp_path / "b.dxf"), 0.05, dxf_layers="^NOPE$")
    (tmp_path / "c.dxf").write_text("garbage")
    with pytest.raises(MeshmapError, match="not a readable DXF"):
        load_layout(tmp_path / "c.dxf", 0.05)


def _two_rooms_dxf(path):
    """An L-shaped hall 8 m x 5 m and, 4 m beside it, a room of its shape at half its size, in metres (an L: no
    turn of it fits itself)."""
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    hall = np.array([(0, 0), (8, 0), (8, 5), (5, 5), (5, 2), (0, 2)], float)
    for corner, size in ((0.0, 1.0), (12.0, 0.5)):
        msp.add_lwpolyline(hall * size + (corner, 0), close=True, dxfattribs={"layer": "WALLS"})
    doc.saveas(path)
    return path


def test_a_plan_whose_units_give_its_size_is_searched_at_about_the_scans_scale(tmp_path, capsys):
    """A room scanned alone fits any room of its shape, whatever its size: under a plan whose scale is a guess (a
    raster with a resolution) the small room's scan fits the hall at twice its scale as well as the small room,
    and the answer is ambiguous; the DXF's units say the hall is 8 m, the scan's metres say the room is 4 m."""
    plan = read_layout(_two_rooms_dxf(tmp_path / "plan.dxf"), LayoutOptions(0.05))
    assert plan.scale_known and plan.format == "dxf"
    layout = plan.map
    layout.save(tmp_path / "plan.png")  # the same plan as a raster: its scale unknown
    assert not read_layout(tmp_path / "plan.yaml", LayoutOptions()).scale_known
    s = scan(layout, 20.0, scale=1.0, keep_x=(0.7, 1.0), clutter=5)  # the small room only, at the plan's scale
    s.sensor.save(tmp_path / "sensor.png")
    runs = {}
    for name in ("plan.yaml", "plan.dxf"):
        out = tmp_path / f"{name}.json"
        assert main(["align", str(tmp_path / "sensor.yaml"), str(tmp_path / name), "--dst-resolution", "0.05",
                     "-o", str(out)]) == 0
        runs[name] = (json.loads(out.read_text()), capsys.readouterr().err)
    raster, err = runs["plan.yaml"]
    assert raster["status"] == "ambiguous" and "scale searched" not in err
    assert sorted(round(a["scale"], 1) for a in raster["alternatives"]) == [1.0, 2.0]  # the small room, the hall
    drawn, err = runs["plan.dxf"]
    assert drawn["status"] == "accepted" and "scale searched 0.87 to 1.15" in err
    assert drawn["parameters"]["search"]["scale_range"] == [0.87, 1.15]
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    a = np.array(drawn["similarity"]) @ np.c_[p, np.ones(len(p))].T
    assert np.percentile(np.linalg.norm(a[:2].T - s.truth(p), axis=1), 95) * 0.05 < 0.1  # m


@pytest.mark.skipif(not (HALMSTAD / "maps").is_dir(), reason="Halmstad data (../shared) not available")
@pytest.mark.parametrize("env", ["E5", "HIH"])
def test_halmstad_svg_rasterises_like_its_png(env):
    from meshmap.occupancy import OccupancyMap

    base = HALMSTAD / "maps" / env / "layout" / f"{env}_layout"
    svg = read_layout(base.with_suffix(".svg"), LayoutOptions(0.02, svg_unit=0.02, svg_flip_y=True))
    png = OccupancyMap.load(base.with_suffix(".png"), 0.02)  # its pixels as a robot map (ROS thresholds)
    assert svg.shape == png.shape
    assert (svg.map.free == png.free).mean() > 0.99
    assert (svg.walls & png.occupied).sum() > 0.98 * png.occupied.sum()
    # what alignment fits: the same wall surfaces as the PNG read as a drawing, as a user's bare image is
    # (within a pixel: the SVG's anti-aliased grey edge is its face)
    drawn = read_layout(base.with_suffix(".png"), LayoutOptions(0.02)).map.occupied
    near = [cv2.dilate(m.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0 for m in (drawn, svg.map.occupied)]
    assert (svg.map.occupied & near[0]).sum() > 0.98 * svg.map.occupied.sum()
    assert (drawn & near[1]).sum() > 0.98 * drawn.sum()


def test_a_scan_of_a_cad_plan_is_labelled_searching_near_its_scale(tmp_path):
    """label reads the DXF, whose millimetres give its size, and searches the mesh's (metres) scale near 1: the
    alignment it writes says so, and every vertex lands where the scan's truth puts it."""
    path = _dxf(tmp_path / "plan.dxf")
    alignment, error = _label_a_scan_of(path, tmp_path, seed=5)
    assert alignment["status"] == "accepted" and alignment["parameters"]["search"]["scale_range"] == [0.87, 1.15]
    assert error < 0.1  # m (0.03)


def _label_a_scan_of(path, tmp_path, seed):
    """``meshmap label`` of a mesh scan generated from the DXF's walls (seed ``seed``), at 0.05 m/px: the alignment
    it writes and the median distance (m) from where its vertices land to where the scan's truth puts them."""
    import trimesh

    from meshmap.occupancy import OccupancyMap
    from meshmap.synth import ScanConfig, generate_scan, plan_from_layout

    plan = read_layout(path, LayoutOptions(0.05))
    floor = plan_from_layout(OccupancyMap.from_masks(plan.walls, plan.inside, 0.05, origin=plan.map.origin))
    scan = generate_scan(floor, ScanConfig(seed=seed, up="z"))
    scan.save(tmp_path / "scan")
    out = tmp_path / "out" / "labelled.ply"
    assert main(["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(path), "--layout-resolution", "0.05",
                 "-o", str(out), "-q", "--intermediate"]) == 0
    alignment = json.loads((tmp_path / "out" / "labelled_alignment.json").read_text())
    v = trimesh.load(out, process=False).metadata["_ply_raw"]["vertex"]["data"]
    placed = np.c_[v["layout_x"], v["layout_y"]]  # layout px
    return alignment, float(np.median(np.linalg.norm(placed - plan.map.world_to_pixel(scan.true_xy), axis=1))) * 0.05


def _pavilion_dxf(path):
    """A 12 x 7 m pavilion in metres: walls on three sides, its south side a glass facade (layer "Glass", an
    opening), a partition with a 1 m door and a short wall."""
    ezdxf = pytest.importorskip("ezdxf")
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    for a, b in [((0, 0), (0, 7)), ((0, 7), (12, 7)), ((12, 7), (12, 0)), ((7, 7), (7, 3)), ((7, 2), (7, 0)),
                 ((0, 4.5), (3, 4.5))]:
        msp.add_line(a, b, dxfattribs={"layer": "A-WALL"})
    msp.add_line((0, 0), (12, 0), dxfattribs={"layer": "Glass"})
    doc.saveas(path)
    return path


@pytest.mark.parametrize("seed", [2, 3])
def test_a_glass_facade_closes_the_plan_but_is_no_wall_to_fit(tmp_path, seed):
    """The glass closes the inside off from the page, yet a sensor sees through it: the wall surfaces are the
    walls' alone. Scored against a surface along the glass, these scans fit too little of the layout to be
    accepted (reverse fitness 0.73); without it they are accepted and land where their truth puts them."""
    path = _pavilion_dxf(tmp_path / "pavilion.dxf")
    plan = read_layout(path, LayoutOptions(0.05))
    assert plan.inside.sum() * 0.05 ** 2 == pytest.approx(12 * 7, rel=0.03)  # closed by the glass
    (gx, gy), (wx, wy) = np.round(plan.map.world_to_pixel(np.array([[5.0, 0.0], [12.0, 3.5]]))).astype(int)
    assert plan.openings[gy, gx] and not plan.map.occupied[gy - 2:gy + 3, gx].any()  # the glass: no surface
    assert plan.map.occupied[wy, wx - 2:wx + 3].any()  # the east wall's inner face
    alignment, error = _label_a_scan_of(path, tmp_path, seed)
    assert alignment["status"] == "accepted"
    assert error < 0.1  # m
