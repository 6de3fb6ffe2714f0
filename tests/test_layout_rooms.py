"""Rooms of a layout: the drawing's polygons first, segmentation for the rest, names from the texts, GeoJSON out."""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
import shapely.wkt
from shapely.geometry import shape

from meshmap.cli import main
from meshmap.transfer.geojson import vectorise

FLAT = """<svg xmlns="http://www.w3.org/2000/svg" width="1400" height="600" viewBox="0 0 1400 600">
<g class="Floorplan">
  <g class="Space Kitchen"><polygon points="110,110 700,110 700,490 110,490"/>
    <text x="300" y="300">A002 Cuisine 22,4 m²</text><text x="300" y="350">19'4" x 12'6"</text></g>
  <g class="Space Bedroom"><polygon points="710,110 1090,110 1090,490 710,490"/></g>
  <g class="Wall"><path d="M 100,100 H 1300 V 500 H 100 Z M 110,110 V 490 H 1290 V 110 Z"/>
    <rect x="700" y="110" width="10" height="140"/><rect x="700" y="340" width="10" height="150"/>
    <rect x="1090" y="110" width="10" height="140"/><rect x="1090" y="340" width="10" height="150"/>
    <g class="Door"><rect x="700" y="250" width="10" height="90"/></g>
    <g class="Door"><rect x="1090" y="250" width="10" height="90"/></g></g>
  <text x="1200" y="300">B-204</text><text x="1200" y="330">Office</text><text x="1200" y="360">+0.00</text>
</g></svg>"""  # CubiCasa5K-style (cm): kitchen and bedroom outlined, a 2 x 3.8 m office the drawing leaves to segment


def test_segment_takes_the_drawings_rooms_and_segments_the_rest(tmp_path):
    (tmp_path / "flat.svg").write_text(FLAT)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(tmp_path / "flat.svg"), "-o", str(out)]) == 0
    rooms = {r["name"]: r for r in json.loads(out.with_suffix(".json").read_text())["rooms"]}
    assert set(rooms) == {"Cuisine", "Bedroom", "Office"}                   # printed, class, printed
    assert (rooms["Cuisine"]["number"], rooms["Office"]["number"], rooms["Bedroom"]["number"]) == ("A002", "B-204", None)
    assert rooms["Cuisine"]["area_m2"] == pytest.approx(5.9 * 3.8, rel=0.03)  # a door is no room of its own
    assert rooms["Bedroom"]["area_m2"] == pytest.approx(3.8 * 3.8, rel=0.03)
    assert rooms["Office"]["area_m2"] == pytest.approx(1.9 * 3.8, rel=0.05)


def test_geojson_rooms_are_polygons_in_metres_and_in_drawing_units(tmp_path):
    (tmp_path / "flat.svg").write_text(FLAT)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(tmp_path / "flat.svg"), "-o", str(out)]) == 0
    collection = json.loads(out.with_suffix(".geojson").read_text())
    assert collection["type"] == "FeatureCollection"
    rooms = {f["properties"]["name"]: f for f in collection["features"]}
    kitchen, office = rooms["Cuisine"], rooms["Office"]
    assert kitchen["properties"]["source"] == "drawing" and office["properties"]["source"] == "segmented"
    assert shape(kitchen["geometry"]).area == pytest.approx(5.9 * 3.8, rel=1e-3)    # the drawing's own polygon
    assert kitchen["properties"]["area_m2"] == pytest.approx(5.9 * 3.8, rel=1e-3)
    drawn = shapely.wkt.loads(kitchen["properties"]["drawing_wkt"])                 # drawing units: cm
    assert drawn.normalize().equals_exact(shapely.box(110, 110, 700, 490).normalize(), 1e-6)
    minx, miny, maxx, maxy = shape(office["geometry"]).bounds                        # vectorised, to the pixel
    assert (minx, maxx) == (pytest.approx(11.0, abs=0.03), pytest.approx(12.9, abs=0.03))
    assert maxy - miny == pytest.approx(3.8, abs=0.03)
    assert office["properties"]["area_m2"] == pytest.approx(1.9 * 3.8, rel=0.02)
    y_kitchen, y_office = shape(kitchen["geometry"]).centroid.y, shape(office["geometry"]).centroid.y
    assert y_kitchen == pytest.approx(y_office, abs=0.05)                            # one frame for both kinds


def test_dimensions_and_levels_name_no_room_but_numbers_are_kept(tmp_path):
    # a plain SVG (no classes): two rooms segmented, each with a dimension label, one with a name and number
    svg = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 700 350"><g fill="none" stroke="#000" stroke-width="6">
      <rect x="25" y="25" width="600" height="250"/><path d="M 325 25 V 130 M 325 170 V 275"/></g>
      <text x="150" y="150">4'8" x 2'9"</text><text x="150" y="180">G01-02</text><text x="150" y="210">Kitchen</text>
      <text x="450" y="150">3400 x 2100</text><text x="450" y="200">12,5 m2</text><text x="500" y="250">1:100</text>
    </svg>"""
    (tmp_path / "flat.svg").write_text(svg)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(tmp_path / "flat.svg"), "-o", str(out), "--svg-unit", "0.02"]) == 0
    table = json.loads(out.with_suffix(".json").read_text())["rooms"]
    assert len(table) == 2
    assert sorted((r["name"] or "", r["number"] or "") for r in table) == [("", ""), ("Kitchen", "G01-02")]


def test_vectorised_cells_keep_their_area_and_holes():
    mask = np.zeros((40, 50), bool)
    mask[5:30, 5:45] = True
    mask[10:20, 10:20] = False                                       # a pillar
    mask[35, 5:15] = True                                            # a one-cell strip
    polygon = vectorise(mask)
    assert polygon.area == pytest.approx(mask.sum(), rel=0.01)
    assert not polygon.contains(shapely.Point(14.5, 14.5)) and polygon.contains(shapely.Point(25, 25))
    assert polygon.bounds == pytest.approx((4.5, 4.5, 44.5, 35.5))   # cell edges, centres at integers


def test_segment_takes_svg_unit_and_wall_selector_from_the_command_line(tmp_path, capsys):
    # walls on the "structure" layer, a dark box on "sketch"; 1 unit = 1 cm by the command line
    svg = """<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 600">
      <g id="structure"><rect x="100" y="100" width="800" height="400" fill="none" stroke="#000" stroke-width="10"/></g>
      <g id="sketch"><rect x="300" y="200" width="100" height="200" fill="#000"/></g></svg>"""
    (tmp_path / "plan.svg").write_text(svg)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(tmp_path / "plan.svg"), "-o", str(out), "--svg-unit", "0.01", "--svg-walls",
                 "structure", "--max-area", "50"]) == 0
    assert "0.01 m per SVG unit (given)" in capsys.readouterr().out
    rooms = json.loads(out.with_suffix(".json").read_text())["rooms"]
    assert len(rooms) == 1 and rooms[0]["area_m2"] == pytest.approx(7.9 * 3.9, rel=0.03)  # the box is no wall
    assert main(["segment", str(tmp_path / "plan.svg"), "-o", str(out), "--svg-walls", "nothing"]) == 2
    assert "matches --svg-walls 'nothing'" in capsys.readouterr().err


def _cubicasa_svg(plan, path):
    """A generated plan drawn as CubiCasa5K draws plans (cm, y down): Wall polygons, Door polygons in their gaps
    with swing arcs, Space polygons named by a NameLabel text, a dimension label in each room."""
    cm = plan.resolution * 100
    poly = lambda g: " ".join(  # noqa: E731  pixel-edge polygon -> cm
        f"M {' '.join(f'{(x + 0.5) * cm:.1f},{(y + 0.5) * cm:.1f}' for x, y in ring.coords)} Z"
        for p in getattr(g, "geoms", [g]) for ring in (p.exterior, *p.interiors))
    body = [f'<g class="Wall"><path fill-rule="evenodd" d="{poly(vectorise(plan.walls))}"/></g>']
    for door in getattr(vectorise(plan.doors), "geoms", [vectorise(plan.doors)]):
        x0, y0, x1, y1 = ((np.array(door.bounds) + 0.5) * cm).round(1)
        body.append(f'<g class="Door Swing"><path d="{poly(door)}"/><g class="Panel"><path fill="none" stroke="#000" '
                    f'd="M {x0},{y0} A {x1 - x0 + y1 - y0},{x1 - x0 + y1 - y0} 0 0 1 {x1},{y1}"/></g></g>')
    for rid, name in plan.names.items():
        x, y = plan.room_points()[rid]
        body.append(f'<g class="Space Undefined"><path d="{poly(vectorise(plan.rooms == rid))}"/>'
                    f'<g class="Dimension"><text x="{(x + 0.5) * cm}" y="{(y + 0.5) * cm}">{name}</text>'
                    f'<text x="{(x + 0.5) * cm}" y="{(y + 0.5) * cm + 40}">3.20 x 4.10</text></g></g>')
    h, w = plan.shape
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="{w * cm}" height="{h * cm}" '
                    f'viewBox="0 0 {w * cm} {h * cm}"><g class="Model"><g class="Floorplan">{"".join(body)}</g></g></svg>')
    return path


def test_label_a_scan_with_a_cubicasa_svg_plan(tmp_path):
    from meshmap.synth import ScanConfig, apartment_plan, generate_scan
    from test_label import vertex_accuracy

    plan = apartment_plan(31)
    scan = generate_scan(plan, ScanConfig(seed=31, up="y"))
    scan.save(tmp_path / "scan")
    svg = _cubicasa_svg(plan, tmp_path / "plan.svg")
    out = tmp_path / "labeled.ply"
    assert main(["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(svg), "-o", str(out), "-q"]) == 0
    summary = json.loads(out.with_suffix(".json").read_text())
    assert "CubiCasa5K" in summary["layout_read"] and f"rooms: {len(plan.names)} from the drawing" in summary["layout_rooms"]
    ours = {r["id"]: r["name"] for r in summary["legend"]}
    truth = {name: rid for rid, name in plan.names.items()}
    import trimesh

    room_id = trimesh.load(out, process=False).metadata["_ply_raw"]["vertex"]["data"]["room_id"]
    as_truth = np.array([truth.get(ours.get(int(i)), -1) for i in range(int(room_id.max()) + 1)])[room_id]
    accuracy, _ = vertex_accuracy(plan, scan, as_truth)
    assert accuracy >= 0.97
    rooms = json.loads(out.with_suffix(".geojson").read_text())["features"]
    areas = {f["properties"]["name"]: f["properties"]["area_m2"] for f in rooms}
    for rid, name in plan.names.items():                                     # the drawing's polygons, in m^2
        assert areas[name] == pytest.approx((plan.rooms == rid).sum() * plan.resolution ** 2, rel=0.01)


def test_rooms_mask_keeps_a_room_drawn_inside_another():
    from meshmap.layouts import Room, rooms_mask

    pillar = np.array([[25.0, 5], [30, 5], [30, 10], [25, 10]])
    hall = Room(np.array([[2.0, 2], [37, 2], [37, 27], [2, 27]]), holes=(pillar,))
    closet = Room(np.array([[10.0, 10], [20, 10], [20, 20], [10, 20]]))   # a zone within the hall's
    union = rooms_mask([hall, closet], (30, 40))
    assert union[15, 15] and union[5, 5] and union[7, 27] and not union[0, 0]  # holes stay in without holes=True
    cut = rooms_mask([hall], (30, 40), holes=True)
    assert cut[5, 5] and not cut[7, 27]
