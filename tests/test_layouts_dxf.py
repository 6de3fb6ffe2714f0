"""DXF layouts: units, wall layers, doors and windows, room polygons and their labels."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from meshmap.cli import main
from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions, read_layout
from meshmap.layouts.dxf import guess_unit

ezdxf = pytest.importorskip("ezdxf")
RES = 0.05
REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real_plans" / "dxf"


def _rect(msp, x0, y0, x1, y1, layer):
    msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True, dxfattribs={"layer": layer})


def _house(path, units: int | None = None):
    """A 12 x 8 m house in millimetres, no $INSUNITS: 200 mm walls as two lines on layer "Murs", a
    900 mm door block between its two rooms (7 m and 5 m wide) and another as the front door, a
    window on "Fenster", room polygons on "Räume" labelled by MTEXT and TEXT, dimension texts,
    a table on "Möbel"."""
    doc = ezdxf.new()
    if units is None:
        del doc.header["$INSUNITS"]
    else:
        doc.header["$INSUNITS"] = units
    msp = doc.modelspace()
    door = doc.blocks.new("PORTE_90")                     # leaf and swing, on layer 0: the reference's layer
    door.add_line((0, 0), (0, 900))
    door.add_arc((0, 0), 900, 0, 90)
    wall = "Murs"
    # outer walls: outer face 0..12000 x 0..8000, inner face 200 mm in; the front door at x 2000-2900 (bottom),
    # the window at x 9500-10700 (top)
    for a, b in [((0, 0), (2000, 0)), ((2900, 0), (12000, 0)), ((12000, 0), (12000, 8000)), ((12000, 8000), (10700, 8000)),
                 ((9500, 8000), (0, 8000)), ((0, 8000), (0, 0)),
                 ((200, 200), (2000, 200)), ((2900, 200), (11800, 200)), ((11800, 200), (11800, 7800)),
                 ((11800, 7800), (10700, 7800)), ((9500, 7800), (200, 7800)), ((200, 7800), (200, 200)),
                 ((2000, 0), (2000, 200)), ((2900, 0), (2900, 200)), ((9500, 7800), (9500, 8000)), ((10700, 7800), (10700, 8000)),
                 # the partition at x 7000-7200 with a door at y 3000-3900
                 ((7000, 200), (7000, 3000)), ((7200, 200), (7200, 3000)), ((7000, 3000), (7200, 3000)),
                 ((7000, 3900), (7000, 7800)), ((7200, 3900), (7200, 7800)), ((7000, 3900), (7200, 3900))]:
        msp.add_line(a, b, dxfattribs={"layer": wall})
    msp.add_blockref("PORTE_90", (7100, 3000), dxfattribs={"layer": "0"})
    msp.add_blockref("PORTE_90", (2000, 100), dxfattribs={"layer": "0", "rotation": -90})
    msp.add_line((9500, 7900), (10700, 7900), dxfattribs={"layer": "Fenster"})
    _rect(msp, 200, 200, 7000, 7800, "Räume")
    _rect(msp, 7200, 200, 11800, 7800, "Räume")
    msp.add_mtext("A002\\PSalle TD\\P71.25 m²", dxfattribs={"layer": "Texte", "insert": (3500, 4000)})
    msp.add_text("B-204", dxfattribs={"layer": "Texte", "insert": (9000, 4500), "height": 250})
    msp.add_text("Office", dxfattribs={"layer": "Texte", "insert": (9000, 4000), "height": 250})
    msp.add_text("3400 x 2100", dxfattribs={"layer": "Bemaßung", "insert": (9000, 1000), "height": 250})
    msp.add_text("120640", dxfattribs={"layer": "Bemaßung", "insert": (4000, 1000), "height": 250})
    _rect(msp, 2000, 5000, 3600, 5800, "Möbel")
    doc.saveas(path)
    return path


def _px(plan, x, y):
    """Drawing units -> the (row, col) of the layout pixel."""
    p = plan.drawing_to_pixel @ np.array([x, y, 1.0])
    return int(round(p[1])), int(round(p[0]))


def test_house_without_units_is_read_in_millimetres(tmp_path):
    plan = read_layout(_house(tmp_path / "house.dxf"), LayoutOptions(RES))
    assert plan.metres_per_unit == 0.001
    assert any("no $INSUNITS" in n and "mm" in n for n in plan.notes)
    assert plan.shape == (int(round(10.8 / RES)), int(round(14 / RES)))      # 12 x 8 m, the front door's swing, margins
    given = read_layout(tmp_path / "house.dxf", LayoutOptions(RES, dxf_unit=0.0005))
    assert given.shape[1] == int(round(8 / RES)) and any("given" in n for n in given.notes)


def test_house_walls_doors_window_and_furniture(tmp_path):
    plan = read_layout(_house(tmp_path / "house.dxf"), LayoutOptions(RES))
    assert plan.walls[_px(plan, 5000, 100)] and not plan.inside[_px(plan, 5000, 100)]      # the cavity is wall
    assert plan.map.occupied[_px(plan, 5000, 200)]                                       # the inner face
    assert not plan.map.occupied[_px(plan, 5000, 0)]                                     # the outer face faces out
    assert plan.openings[_px(plan, 7100, 3450)] and not plan.walls[_px(plan, 7100, 3450)]  # door leaf, not wall
    assert plan.openings[_px(plan, 10000, 7900)] and not plan.walls[_px(plan, 10000, 7900)]  # window
    assert not plan.walls[_px(plan, 2000, 5400)]                                         # furniture
    # the two rooms are one inside through their door; the page stays out through the front door
    count, _ = cv2.connectedComponents(plan.inside.astype(np.uint8), connectivity=4)
    assert count - 1 == 1
    assert plan.inside.sum() * RES * RES == pytest.approx(6.8 * 7.6 + 4.6 * 7.6, rel=0.03)
    assert plan.outside[_px(plan, 2450, -500)] and not plan.outside[_px(plan, 2450, 500)]


def test_house_room_polygons_are_named_and_numbered_and_dimensions_are_not_labels(tmp_path):
    plan = read_layout(_house(tmp_path / "house.dxf"), LayoutOptions(RES))
    rooms = sorted(plan.rooms, key=lambda r: r.polygon[:, 0].min())
    assert [(r.number, r.name) for r in rooms] == [("A002", "Salle TD"), ("B-204", "Office")]
    assert all(r.kind == "Räume" for r in rooms)
    corner = plan.drawing_to_pixel @ np.array([200, 200, 1.0])
    assert np.abs(rooms[0].polygon - corner[:2]).sum(1).min() < 1e-6                       # polygons in layout px
    area = abs(cv2.contourArea(rooms[0].polygon.astype(np.float32))) * RES * RES
    assert area == pytest.approx(6.8 * 7.6, rel=1e-3)
    assert not any("3400" in t or "120640" in t for t in plan.texts)
    assert "A002 Salle TD" in plan.texts and "B-204 Office" not in plan.texts               # one label a text


def test_segment_reads_a_dxf_house_without_units(tmp_path):
    out = tmp_path / "rooms.png"
    assert main(["segment", str(_house(tmp_path / "house.dxf")), "-o", str(out), "--resolution", str(RES)]) == 0
    rooms = json.loads(out.with_suffix(".json").read_text())["rooms"]
    assert sum(r["area_m2"] for r in rooms) == pytest.approx(6.8 * 7.6 + 4.6 * 7.6, rel=0.05)
    assert main(["segment", str(tmp_path / "house.dxf"), "-o", str(out), "--dxf-unit", "-1"]) == 2


# the house's walls (200 mm) by their centre lines, the doorways left open: the outer walls from the front door
# round, the partition either side of its door
RUNS = [[(2900, 100), (11900, 100), (11900, 7900), (100, 7900), (100, 100), (2000, 100)],
        [(7100, 100), (7100, 3000)], [(7100, 3900), (7100, 7900)]]


def _band(a, b, half=100):
    """The corners of a straight wall's band, ``half`` either side of its centre line from a to b."""
    (x0, y0), (x1, y1) = a, b
    lo, hi = (min(x0, x1) - half, min(y0, y1) - half), (max(x0, x1) + half, max(y0, y1) + half)
    return [lo, (hi[0], lo[1]), hi, (lo[0], hi[1])]


def _drawn_house(path, walls: str):
    """The house of :func:`_house` (mm, no $INSUNITS, rooms on "Räume", door swings on "Türen") with its walls
    on "Wände" drawn as CAD programs draw them: each straight wall's band filled (``hatch``, ``solid``), the
    runs as polylines as wide as the walls (``wide``) or as multilines (``mline``)."""
    doc = ezdxf.new()
    del doc.header["$INSUNITS"]
    msp = doc.modelspace()
    wall = {"layer": "Wände"}
    for run in RUNS:
        bands = [_band(a, b) for a, b in zip(run[:-1], run[1:])]
        if walls == "wide":
            msp.add_lwpolyline(run, dxfattribs={**wall, "const_width": 200})
        elif walls == "mline":
            msp.add_mline(run, dxfattribs={**wall, "scale_factor": 200, "justification": 1})  # 1: centred
        for band in bands if walls in ("hatch", "solid") else []:
            if walls == "hatch":
                msp.add_hatch(dxfattribs=wall).paths.add_polyline_path(band, is_closed=True)
            else:
                msp.add_solid([band[0], band[1], band[3], band[2]], dxfattribs=wall)  # a SOLID's corners zigzag
    msp.add_arc((7100, 3000), 900, 0, 90, dxfattribs={"layer": "Türen"})
    msp.add_arc((2000, 100), 900, 270, 360, dxfattribs={"layer": "Türen"})
    _rect(msp, 200, 200, 7000, 7800, "Räume")
    _rect(msp, 7200, 200, 11800, 7800, "Räume")
    msp.add_text("Kitchen", dxfattribs={"layer": "Texte", "insert": (3500, 4000), "height": 250})
    msp.add_text("Office", dxfattribs={"layer": "Texte", "insert": (9000, 4000), "height": 250})
    doc.saveas(path)
    return path


@pytest.mark.parametrize("walls", ["hatch", "solid", "wide", "mline"])
def test_walls_drawn_filled_wide_or_as_multilines_are_their_outlines(tmp_path, walls):
    plan = read_layout(_drawn_house(tmp_path / f"{walls}.dxf", walls), LayoutOptions(RES))
    assert any("7 wall" in n or "3 wall" in n or "14 wall" in n for n in plan.notes)
    assert plan.map.occupied[_px(plan, 5000, 200)] and plan.map.occupied[_px(plan, 7000, 5000)]  # the inner faces
    assert plan.walls[_px(plan, 5000, 100)] and not plan.map.occupied[_px(plan, 5000, 100)]  # the mass
    count, _ = cv2.connectedComponents(plan.inside.astype(np.uint8), connectivity=4)
    assert count - 1 == 1
    # as the house drawn in lines: its rooms' floor, not half the walls' (a line along their middle) nor the rooms
    # alone without walls (what was read of fills and multilines before)
    assert plan.inside.sum() * RES * RES == pytest.approx(6.8 * 7.6 + 4.6 * 7.6, rel=0.02)
    assert plan.map.occupied.sum() * RES == pytest.approx(2 * (6.8 + 7.6 + 4.6 + 7.6), rel=0.1)
    assert sorted(r.name for r in plan.rooms) == ["Kitchen", "Office"]


def test_a_hatch_with_a_hole_is_two_outlines(tmp_path):
    """The outer walls of a closed 12 x 8 m room (m) as one hatch, its outer and inner boundaries starting at
    opposite corners: each is drawn alone, no line joins them across the room."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    hatch = doc.modelspace().add_hatch(dxfattribs={"layer": "A-WALL"})
    hatch.paths.add_polyline_path([(0, 0), (12, 0), (12, 8), (0, 8)], is_closed=True)
    hatch.paths.add_polyline_path([(11.8, 7.8), (0.2, 7.8), (0.2, 0.2), (11.8, 0.2)], is_closed=True)
    doc.saveas(tmp_path / "ring.dxf")
    plan = read_layout(tmp_path / "ring.dxf", LayoutOptions(RES))
    count, _ = cv2.connectedComponents(plan.inside.astype(np.uint8), connectivity=4)
    assert count - 1 == 1
    assert plan.inside.sum() * RES * RES == pytest.approx(11.6 * 7.6, rel=0.02)


@pytest.mark.parametrize("partition", [((4, 0), (4, 2.97)), ((3, 0), (5, 3)), ((3, 0), (4.98, 2.97))])
def test_a_wall_line_is_the_walls_face_and_a_gap_its_drawn_width_closes_stays_closed(tmp_path, partition):
    """The inside reaches the wall lines themselves (a line is a face: its drawn width took a pixel off every
    face, a 4 x 3 m room read 2-3 % small), but not through the 0.03 m where a partition stops short of the
    outer wall, which that width closes, nor diagonally across a slanted one: the two rooms stay two, also
    to 8-connected segmentation; nor through the 0.03 m between two lines of the outer wall, to the page."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    for a, b in (((0, 0), (8, 0)), ((8, 0), (8, 3)), ((8, 3), (6.015, 3)), ((5.985, 3), (0, 3)), ((0, 3), (0, 0))):
        msp.add_line(a, b, dxfattribs={"layer": "A-WALL"})
    msp.add_line(*partition, dxfattribs={"layer": "A-WALL"})
    doc.saveas(tmp_path / "two.dxf")
    for res in (0.01, 0.02):  # the line drawn 5 and 2 px wide (thickness in OpenCV's sense: 7 and 3 px)
        plan = read_layout(tmp_path / "two.dxf", LayoutOptions(res))
        count, pieces = cv2.connectedComponents(plan.inside.astype(np.uint8), connectivity=8)
        assert count - 1 == 2
        assert not (cv2.dilate(plan.outside.astype(np.uint8), np.ones((3, 3), np.uint8)).view(bool) & plan.inside).any()
        areas = np.bincount(pieces[pieces > 0])[1:] * res * res
        if partition[0][0] == 4:
            truth = (4 - res) * (3 - res)  # half a pixel a face: the line's own pixel is wall
            assert areas == pytest.approx([truth, truth], rel=0.002)
            # the outer walls and the partition, single lines: the same pixels are its face from either side
            assert plan.map.occupied.sum() * res == pytest.approx(2 * (8 + 3) + 2.97, rel=0.02)
        else:  # a slanted line between two rooms takes its corners from them too (|dx| + |dy| pixels in all):
            # 8-connected pieces either side of it do not touch there
            (x0, y0), (x1, y1) = partition
            assert areas.sum() == pytest.approx(24 - 11 * res - (abs(x1 - x0) + abs(y1 - y0)) * res, rel=0.002)
            assert areas[0] == pytest.approx(areas[1], rel=0.01)


def _weighted(path, layer_names=("L1", "L2")):
    """A 10 x 6 m room (m) drawn on two anonymous layers: heavy outer walls, a light hatch-like grid."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    doc.layers.add(layer_names[0], lineweight=50)
    doc.layers.add(layer_names[1], lineweight=13)
    msp = doc.modelspace()
    _rect(msp, 0, 0, 10, 6, layer_names[0])
    for x in range(1, 10):
        msp.add_line((x, 0.5), (x, 5.5), dxfattribs={"layer": layer_names[1]})
    doc.saveas(path)
    return path


def test_walls_by_line_weight_when_no_layer_says_wall_and_by_choice(tmp_path):
    plan = read_layout(_weighted(tmp_path / "w.dxf"), LayoutOptions(RES))
    assert any("line weight" in n and "L1" in n for n in plan.notes)
    assert not plan.walls[_px(plan, 3, 3)] and plan.walls[_px(plan, 0, 3)]
    chosen = read_layout(tmp_path / "w.dxf", LayoutOptions(RES, dxf_layers="^L2$"))
    assert chosen.walls[_px(chosen, 3, 3)]


def test_aia_wall_layer_and_a_door_swing_drawn_on_it(tmp_path):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    _rect(msp, 0, 0, 8, 5, "A-WALL-FULL")
    msp.add_arc((4, 0), 0.9, 0, 90, dxfattribs={"layer": "A-WALL-FULL"})        # a 0.9 m door swing
    msp.add_circle((2, 2), 0.3, dxfattribs={"layer": "A-FURN"})
    doc.saveas(tmp_path / "a.dxf")
    plan = read_layout(tmp_path / "a.dxf", LayoutOptions(RES))
    swing = (4 + 0.9 * np.cos(np.radians(45)), 0.9 * np.sin(np.radians(45)))
    assert not plan.walls[_px(plan, *swing)]  # the arc is no wall, nor an opening: its leaf open is (its radius)
    assert not plan.openings[_px(plan, *swing)] and plan.openings[_px(plan, 4, 0.45)]
    assert plan.walls[_px(plan, 0, 2)] and not plan.walls[_px(plan, 2, 2.3)]


@pytest.mark.parametrize("extent, doors, heights, unit", [
    (12000, [900], [], "mm"), (12000, [], [], "mm"), (1200, [90], [], "cm"), (13000, [], [25], "cm"),
    (12, [0.9], [0.25], "m"), (40, [3], [], "ft"), (470, [36], [], "in")])
def test_guess_unit_makes_the_building_plausible(extent, doors, heights, unit):
    assert guess_unit(extent, doors, heights)[0] == unit


def test_empty_dxf_is_refused(tmp_path):
    doc = ezdxf.new()
    del doc.header["$INSUNITS"]
    doc.saveas(tmp_path / "e.dxf")
    with pytest.raises(MeshmapError, match="empty"):
        read_layout(tmp_path / "e.dxf", LayoutOptions(RES))


def test_dxf_layers_that_are_no_regular_expression_are_refused(tmp_path):
    _house(tmp_path / "h.dxf")
    with pytest.raises(MeshmapError, match=r"h\.dxf.*--dxf-layers '\(\(' is not a regular expression"):
        read_layout(tmp_path / "h.dxf", LayoutOptions(RES, dxf_layers="(("))


@pytest.mark.skipif(not (REAL / "openindoor6_school_zones.dxf").is_file(), reason="real plans (../shared) not available")
def test_school_zones_are_rooms_named_and_numbered():
    plan = read_layout(REAL / "openindoor6_school_zones.dxf", LayoutOptions(RES))
    assert plan.metres_per_unit == 0.01 and len(plan.rooms) == 60
    named, numbered = sum(1 for r in plan.rooms if r.name), sum(1 for r in plan.rooms if r.number)
    assert named >= 50 and numbered >= 45                      # measured 55 and 52; 106 labels for 60 zones
    assert {r.number: r.name for r in plan.rooms}["A007"] == "Accueil"
    assert not any(t.replace(" ", "").isdigit() for t in plan.texts)
    assert plan.map.occupied.any() and plan.inside.sum() * RES * RES > 3000


@pytest.mark.skipif(not (REAL / "barcelona_pavilion_plan.dxf").is_file(), reason="real plans (../shared) not available")
def test_barcelona_pavilion_reads_walls_columns_and_glass_as_openings():
    doc = ezdxf.readfile(str(REAL / "barcelona_pavilion_plan.dxf"))
    plan = read_layout(REAL / "barcelona_pavilion_plan.dxf", LayoutOptions(RES))
    assert plan.metres_per_unit == 1.0
    def on(layer):  # the layout pixels at the midpoints of a layer's lines
        lines = [e for e in doc.modelspace().query("LINE") if e.dxf.layer == layer]
        mid = np.array([[(e.dxf.start.x + e.dxf.end.x) / 2, (e.dxf.start.y + e.dxf.end.y) / 2, 1] for e in lines])
        p = np.round(mid @ plan.drawing_to_pixel.T).astype(int)
        return p[:, 1], p[:, 0]
    assert plan.walls[on("Walls")].mean() > 0.9 and plan.walls[on("Columns")].mean() > 0.9
    assert plan.openings[on("Crystal")].mean() > 0.9 and not plan.walls[on("Crystal")].any()
    assert not plan.walls[on("Furniture")].mean() > 0.1
    assert plan.inside.sum() * RES * RES > 150


def test_room_stamp_attributes_name_a_room_and_a_blocks_own_lettering_does_not(tmp_path):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    _rect(msp, 0, 0, 9, 6, "A-WALL")
    _rect(msp, 0.1, 0.1, 5, 5.9, "A-AREA")
    _rect(msp, 5.2, 0.1, 8.9, 5.9, "A-AREA")
    msp.add_line((5.1, 0), (5.1, 6), dxfattribs={"layer": "A-WALL"})
    stamp = doc.blocks.new("ROOMSTAMP")
    stamp.add_text("ROOM", dxfattribs={"insert": (0, 0.4), "height": 0.2})          # the same in every stamp
    stamp.add_attdef("NAME", (0, 0), dxfattribs={"height": 0.25})
    for x, name in [(2.5, "Küche"), (7, "Bad")]:
        msp.add_blockref("ROOMSTAMP", (x, 3)).add_attrib("NAME", name, (x, 3))
    doc.saveas(tmp_path / "s.dxf")
    plan = read_layout(tmp_path / "s.dxf", LayoutOptions(RES))
    assert sorted(r.name for r in plan.rooms) == ["Bad", "Küche"]
    assert "ROOM" not in plan.texts and set(plan.texts) == {"Bad", "Küche"}
    assert [t for t, _ in plan.text_anchors] == ["Küche", "Bad"]


def test_dxf_whose_walls_enclose_nothing_is_refused(tmp_path):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    for x in range(0, 15, 3):
        doc.modelspace().add_line((x, 0), (x, 8), dxfattribs={"layer": "Walls"})   # parallel lines, 3 m apart
    doc.saveas(tmp_path / "open.dxf")
    with pytest.raises(MeshmapError, match="enclose no space"):
        read_layout(tmp_path / "open.dxf", LayoutOptions(RES))


def test_large_drawing_is_rasterised_coarser_unless_a_resolution_is_given(tmp_path):
    """A 90 x 70 m floor at 0.02 m/px would be 16 Mpx (minutes of segmentation): without a resolution the
    raster stays near the pixel budget and says so; a flat keeps 0.02; a given resolution is kept."""
    from meshmap.layouts import COARSEST_RESOLUTION, DEFAULT_RESOLUTION, PIXEL_BUDGET

    def plan(size, path):
        doc = ezdxf.new()
        doc.header["$INSUNITS"] = 6
        _rect(doc.modelspace(), 0, 0, *size, "A-WALL")
        doc.saveas(path)
        return path

    big, flat = plan((90, 70), tmp_path / "big.dxf"), plan((10, 8), tmp_path / "flat.dxf")
    auto = read_layout(big)
    h, w = auto.shape
    assert DEFAULT_RESOLUTION < auto.resolution <= COARSEST_RESOLUTION and h * w <= 1.05 * PIXEL_BUDGET
    assert any(f"{auto.resolution:g} m/px" in n for n in auto.notes)
    assert abs(auto.inside.sum() * auto.resolution ** 2 - 90 * 70) < 0.02 * 90 * 70   # the same building
    assert read_layout(flat).resolution == DEFAULT_RESOLUTION
    assert read_layout(big, LayoutOptions(0.07)).resolution == 0.07


def test_walls_by_colour_when_no_layer_says_walls_and_weights_are_equal(tmp_path):
    """Everything on unnamed layers at one line weight: walls (two lines each, colour 7) are the colour that
    draws the most line; the furniture (green) and the stair (red) are not walls."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    for layer, c in (("L1", 7), ("L2", 3)):
        doc.layers.add(layer, color=c)
    _rect(msp, 0, 0, 10, 8, "L1")
    _rect(msp, 0.2, 0.2, 9.8, 7.8, "L1")
    _rect(msp, 2, 2, 4, 3, "L2")                              # a table, the layer's green
    for k in range(6):                                        # stair treads, red on the wall layer
        msp.add_line((6, 2 + 0.3 * k), (8, 2 + 0.3 * k), dxfattribs={"layer": "L1", "color": 1})
    doc.saveas(tmp_path / "plain.dxf")
    plan = read_layout(tmp_path / "plain.dxf", LayoutOptions(RES))
    at = lambda x, y: tuple(np.round(plan.drawing_to_pixel @ [x, y, 1]).astype(int)[1::-1])
    assert plan.walls[at(5, 0)] and plan.walls[at(5, 7.8)] and plan.walls[at(0.2, 4)]
    assert not plan.walls[at(3, 2)] and not plan.walls[at(7, 2.6)]
    assert plan.inside[at(5, 5)] and plan.inside[at(3, 2.5)]
    assert any("white/black (ACI 7)" in n for n in plan.notes)


def _workshop(path):
    """A 12 x 6 m workshop (cm) drawn as people draw without layers: everything on layer 0, the outer walls
    heavy (0.7 mm), the two partitions (x 400 and 800, a 90 cm doorway in each at y 100-190) at the default
    weight, each door drawn ajar (its leaf 30 degrees open, a 30 degree arc), a label in each room."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 5
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (1200, 0), (1200, 600), (0, 600)], close=True, dxfattribs={"lineweight": 70})
    for x in (400, 800):
        msp.add_line((x, 0), (x, 100))
        msp.add_line((x, 190), (x, 600))
        msp.add_arc((x, 100), 90, 60, 90)                             # the leaf from the hinge at y 100, ajar
        msp.add_line((x, 100), (x + 90 * np.cos(np.radians(60)), 100 + 90 * np.sin(np.radians(60))))
    for x, name in ((200, "Kitchen"), (600, "Office"), (1000, "Workshop")):
        msp.add_text(name, dxfattribs={"insert": (x, 400), "height": 20})
    doc.saveas(path)
    return path


def test_light_partitions_are_walls_when_the_heavy_lines_alone_leave_the_labels_in_one_room(tmp_path):
    """The heaviest line weight alone would be the outer walls: one room round three labels. Every layer not
    named as something else parts them, so it is the reading; the doors drawn ajar stand in their doorways
    (the openings) and their arcs are floor."""
    plan = read_layout(_workshop(tmp_path / "workshop.dxf"), LayoutOptions(RES))
    assert plan.walls[_px(plan, 400, 400)] and plan.walls[_px(plan, 800, 300)] and plan.walls[_px(plan, 0, 300)]
    assert any("leave the 3 room labels in 1 room, not 3" in n for n in plan.notes)
    arc = (400 + 90 * np.cos(np.radians(75)), 100 + 90 * np.sin(np.radians(75)))
    assert not plan.walls[_px(plan, *arc)] and not plan.openings[_px(plan, *arc)]
    assert plan.openings[_px(plan, 400, 145)]  # the door in its doorway: the arc's radius along it
    out = tmp_path / "rooms.png"
    assert main(["segment", str(tmp_path / "workshop.dxf"), "-o", str(out), "--resolution", str(RES)]) == 0
    rooms = {r["name"]: r["area_m2"] for r in json.loads(out.with_suffix(".json").read_text())["rooms"]}
    assert set(rooms) >= {"Kitchen", "Office", "Workshop"}
    assert all(rooms[n] == pytest.approx(24, rel=0.1) for n in ("Kitchen", "Office", "Workshop"))


def test_wall_layer_that_encloses_nothing_gives_way_to_the_outline_on_another(tmp_path):
    """A layer of new partitions ("Wand (neu)") is the only one named as walls, the building's outline is
    on "Base", a table on "Table", a cupboard on "Furniture 4", a virtual partition across the room: the
    partitions alone enclose nothing, so every layer not named as something else is read; the furniture and
    the virtual partition (named a wall and virtual) are still not walls."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    _rect(msp, 0, 0, 8, 5, "Base")
    msp.add_line((5, 0), (5, 3.5), dxfattribs={"layer": "Wand (neu)"})
    msp.add_line((5.2, 0), (5.2, 3.5), dxfattribs={"layer": "Wand (neu)"})
    _rect(msp, 1, 1, 2.6, 1.8, "Table")
    _rect(msp, 6, 1, 7, 3, "Furniture 4")
    msp.add_line((0, 4), (8, 4), dxfattribs={"layer": "I-321G - Virtual Partition"})  # a line on the floor plan only
    doc.saveas(tmp_path / "olymp.dxf")
    plan = read_layout(tmp_path / "olymp.dxf", LayoutOptions(RES))
    assert any("layers Wand (neu) alone (by name) enclose" in n for n in plan.notes)
    assert plan.walls[_px(plan, 0, 2.5)] and plan.walls[_px(plan, 5, 2)] and not plan.walls[_px(plan, 1.8, 1)]
    assert not plan.walls[_px(plan, 6, 2)] and not plan.walls[_px(plan, 3, 4)]
    assert plan.inside.sum() * RES * RES == pytest.approx(8 * 5 - 0.2 * 3.5, rel=0.05)


def test_named_walls_of_two_buildings_on_one_sheet_stay_the_walls_despite_a_circle_round_the_site(tmp_path):
    """Two 4 x 3 m sheds 40 m apart on "Walls" (they enclose a fifth of their lines' extent), a 25 m circle round
    the site on layer 0: the named walls enclose rooms, so they are the walls (every layer would make the site
    inside)."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    for x in (0, 40):
        _rect(msp, x, 0, x + 4, 3, "Walls")
    msp.add_circle((22, 1.5), 25)
    doc.saveas(tmp_path / "site.dxf")
    plan = read_layout(tmp_path / "site.dxf", LayoutOptions(RES))
    assert any("Walls (by name)" in n for n in plan.notes)
    assert plan.inside.sum() * RES * RES == pytest.approx(2 * 4 * 3, rel=0.1)


def test_a_floor_drawn_as_a_block_names_its_rooms_its_leaves_are_no_walls_a_symbols_lettering_names_nothing(
        tmp_path):
    """A 10 x 6 m floor (m) drawn in a block on layer 0, walls, a partition with a door and its rooms' names,
    inserted once turned 30 degrees on a wall layer: the block is a drawing of its own, its texts label its rooms,
    the door's leaf is an opening; a symbol's own lettering (a 0.6 m "WC" block in the kitchen, twice) names
    nothing."""
    from meshmap.transfer.layout_rooms import layout_rooms

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    floor = doc.blocks.new("FLOOR")
    _rect(floor, 0, 0, 10, 6, "0")
    floor.add_line((6, 0), (6, 2.5))
    floor.add_line((6, 3.5), (6, 6))
    floor.add_arc((6, 2.5), 1.0, 0, 90)  # the partition's door, hinged at (6, 2.5), open into the office ...
    floor.add_line((6, 2.5), (7, 2.5))  # ... its leaf, on the wall layer with everything else
    floor.add_text("Kitchen", dxfattribs={"insert": (2, 3), "height": 0.25})
    floor.add_text("Office", dxfattribs={"insert": (7.5, 3), "height": 0.25})
    symbol = doc.blocks.new("WC")
    _rect(symbol, 0, 0, 0.6, 0.6, "0")
    symbol.add_text("WC", dxfattribs={"insert": (0.1, 0.2), "height": 0.2})
    msp = doc.modelspace()
    msp.add_blockref("FLOOR", (0, 0), dxfattribs={"layer": "A-WALL", "rotation": 30})
    turn = np.radians(30)
    for x, y in ((1, 1), (4, 4)):
        msp.add_blockref("WC", (x * np.cos(turn) - y * np.sin(turn), x * np.sin(turn) + y * np.cos(turn)),
                         dxfattribs={"layer": "Sanitary", "rotation": 30})
    doc.saveas(tmp_path / "block.dxf")
    plan = read_layout(tmp_path / "block.dxf", LayoutOptions(RES))
    rooms = layout_rooms(plan)
    assert sorted(rooms.names.values()) == ["Kitchen", "Office"]
    assert "WC" not in plan.texts
    leaf = 6.5 * np.cos(turn) - 2.5 * np.sin(turn), 6.5 * np.sin(turn) + 2.5 * np.cos(turn)
    assert not plan.walls[_px(plan, *leaf)] and plan.inside[_px(plan, *leaf)]  # the leaf is no wall
    assert any("2 opening entities" in n for n in plan.notes)


def test_what_a_viewer_does_not_show_and_demolished_walls_are_no_walls(tmp_path):
    """The house with a partition to be demolished across its office (A-WALL-DEMO), another storey's walls on a
    frozen layer, a wall on a layer turned off and an invisible line: read as the house alone."""
    doc = ezdxf.readfile(_house(tmp_path / "house.dxf"))
    msp = doc.modelspace()
    msp.add_line((9500, 200), (9500, 7800), dxfattribs={"layer": "A-WALL-DEMO"})
    doc.layers.add("Murs OG").freeze()
    msp.add_line((200, 4000), (7000, 4000), dxfattribs={"layer": "Murs OG"})
    doc.layers.add("Murs alt").off()
    msp.add_line((200, 2000), (7000, 2000), dxfattribs={"layer": "Murs alt"})
    msp.add_line((200, 6000), (7000, 6000), dxfattribs={"layer": "Murs", "invisible": 1})
    doc.saveas(tmp_path / "shown.dxf")
    house = read_layout(tmp_path / "house.dxf", LayoutOptions(RES))
    shown = read_layout(tmp_path / "shown.dxf", LayoutOptions(RES))
    assert np.array_equal(shown.walls, house.walls) and np.array_equal(shown.inside, house.inside)


def test_us_national_cad_standard_layers_columns_are_walls_patterns_and_casework_are_not(tmp_path):
    """A 10 x 6 m room (m) on A-WALL, a 0.4 m column on A-COLS in its middle, a floor pattern on A-FLOR-PATT, a
    counter on Q-CASE and a fixture on P-FIXT: the column is a wall (it was not read), the rest is floor."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    _rect(msp, 0, 0, 10, 6, "A-WALL")
    _rect(msp, 4.8, 2.8, 5.2, 3.2, "A-COLS")
    for x in np.arange(0.5, 10, 0.5):
        msp.add_line((x, 0), (x, 6), dxfattribs={"layer": "A-FLOR-PATT"})
    _rect(msp, 7, 0, 10, 0.6, "Q-CASE")
    _rect(msp, 1, 5, 1.6, 6, "P-FIXT")
    doc.saveas(tmp_path / "ncs.dxf")
    plan = read_layout(tmp_path / "ncs.dxf", LayoutOptions(RES))
    assert plan.walls[_px(plan, 5, 3)] and plan.map.occupied[_px(plan, 4.8, 3)]   # the column, and its face
    assert not plan.walls[_px(plan, 2.5, 3)] and not plan.walls[_px(plan, 8.5, 0.6)] and not plan.walls[_px(plan, 1.3, 5)]
    assert any("A-COLS, A-WALL (by name)" in n for n in plan.notes), plan.notes


def test_a_curved_window_is_no_door_and_parts_no_room(tmp_path):
    """A 10 x 6 m room (m) whose facade bows out in a 3 m window arc turning 60 degrees on A-GLAZ: an opening,
    but no door's swing (its radius is no door's), so its radii across the room close nothing for segmentation."""
    from meshmap.transfer.layout_rooms import layout_rooms

    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 6
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (10, 0), (10, 6), (6.5, 6)], dxfattribs={"layer": "A-WALL"})
    msp.add_lwpolyline([(3.5, 6), (0, 6), (0, 0)], dxfattribs={"layer": "A-WALL"})
    msp.add_arc((5, 6 - 3 * np.cos(np.radians(30))), 3, 60, 120, dxfattribs={"layer": "A-GLAZ"})
    msp.add_text("Office", dxfattribs={"layer": "A-AREA-IDEN", "insert": (5, 3), "height": 0.25})
    doc.saveas(tmp_path / "bow.dxf")
    plan = read_layout(tmp_path / "bow.dxf", LayoutOptions(RES))
    rooms = layout_rooms(plan)
    assert len(set(np.unique(rooms.labels)) - {0}) == 1 and list(rooms.names.values()) == ["Office"]
    assert not plan.openings[_px(plan, 5, 4.5)]  # the arc's centre side: no radius drawn across the room
