"""SVG floor plans read as a person reads them: arcs, units, walls, openings, rooms and their names."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions, read_layout

REAL_PLANS = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real_plans"
SVG = '<svg xmlns="http://www.w3.org/2000/svg" {attrs}>{body}</svg>'


def _write(tmp_path, body, attrs='viewBox="0 0 1000 600"', name="plan.svg"):
    path = tmp_path / name
    path.write_text(SVG.format(attrs=attrs, body=body))
    return path


def _cubicasa(tmp_path):
    """A CubiCasa5K-style flat in centimetres: a 6 x 4 m kitchen and a 4 x 4 m room ("Undefined", printed
    "Bedroom 2"), 10 cm walls, a 90 cm door between them with its leaf and swing arc drawn, a window, a
    cabinet, a dimension label; user units are cm."""
    wall = lambda pts: (f'<g class="Wall" id="Wall"><polygon points="{pts}" fill="#000" stroke="#000"/>'  # noqa: E731
                        '</g>')
    body = f"""<g id="Model" class="Model v1-1"><g class="Floor"><g id="Floor-1" class="Floorplan Floor-1">
      <g class="Space Kitchen" fill="#fff" stroke="#000" style="stroke-width: 0.2">
        <polygon points="110,110 700,110 700,490 110,490"/>
        <g class="Dimension" transform="matrix(1,0,0,1,400,300)"><g class="SpaceDimensionsLabel">
          <g class="TextLabel NameLabel"><text x="0" y="0em" style="font-size: 33px">KITCHEN</text></g>
          <g class="TextLabel DimensionMeasureLabel"><text x="0" y="1.2em" style="font-size: 33px">19'4" x 12'6"</text></g>
        </g></g>
      </g>
      <g class="Space Undefined" fill="#fff" stroke="#000">
        <polygon points="710,110 1090,110 1090,490 710,490"/>
        <g class="TextLabel NameLabel"><text x="900" y="300">Bedroom 2</text><text x="900" y="340">B-204</text></g>
      </g>
      {wall("100,100 1100,100 1100,110 100,110")}{wall("100,490 1100,490 1100,500 100,500")}
      {wall("100,100 110,100 110,500 100,500")}{wall("1090,100 1100,100 1100,500 1090,500")}
      <g class="Wall" id="Wall"><polygon points="700,110 710,110 710,250 700,250"/>
        <polygon points="700,340 710,340 710,490 700,490"/>
        <g class="Door Swing Beside" id="Door"><polygon points="700,250 710,250 710,340 700,340" fill="#fff"/>
          <g class="Panel"><path d="M 710,250 A 90,90 0 0 1 800,340 L 710,340 Z" fill="#fff" stroke="#000"
             stroke-width="2"/></g></g>
      </g>
      <g class="Wall" id="Wall"><g class="Window Regular" id="Window">
        <polygon points="300,490 500,490 500,500 300,500" fill="#fff" stroke="#000"/></g></g>
      <g class="FixedFurniture BaseCabinet" transform="translate(120,120)"><rect width="60" height="200" fill="#000"/></g>
    </g></g></g>"""
    return _write(tmp_path, body, 'width="1200" height="600" viewBox="0 0 1200 600"', "cubicasa.svg")


def test_cubicasa_classes_give_walls_openings_and_named_rooms(tmp_path):
    plan = read_layout(_cubicasa(tmp_path), LayoutOptions(resolution=0.02))
    assert plan.metres_per_unit == 0.01 and any("CubiCasa" in n and "1 cm" in n for n in plan.notes)
    assert plan.shape == (300, 600)
    px = lambda x, y: tuple(np.round(plan.drawing_to_pixel[:2, :2] @ (x, y) + plan.drawing_to_pixel[:2, 2]).astype(int))  # noqa: E731
    at = lambda img, x, y: bool(img[px(x, y)[1], px(x, y)[0]])  # noqa: E731
    assert at(plan.walls, 705, 150) and at(plan.walls, 105, 300)            # the partition and the outer wall
    assert at(plan.openings, 705, 300) and not at(plan.walls, 705, 300)     # the door is a gap, not a wall
    assert at(plan.openings, 400, 495) and not at(plan.walls, 400, 495)     # so is the window
    assert at(plan.inside, 770, 300) and not at(plan.openings, 770, 300)    # the swing arc is floor, not wall
    assert at(plan.inside, 150, 200)                                       # so is the cabinet (furniture)
    assert not plan.map.occupied[126:169, 357:399].any()                     # no swing arc drawn as wall
    # alignment fits the walls' faces only (a sensor sees no more of a 10 cm wall): the outer wall's one pixel
    # row facing the kitchen, none on its outer face nor in its mass, none where the window is (glass)
    (c, r0), (_, r1) = px(200, 490), px(200, 500)
    face = np.flatnonzero(plan.map.occupied[r0 - 3:r1 + 3, c]) + r0 - 3
    assert len(face) == 1 and plan.walls[face[0], c] and plan.inside[face[0] - 1, c] and at(plan.walls, 200, 495)
    assert not plan.map.occupied[r0 - 3:r1 + 3, px(400, 495)[0]].any() and at(plan.map.free, 400, 495)
    rooms = {r.kind: r for r in plan.rooms}
    assert set(rooms) == {"Space Kitchen", "Space Undefined"}
    assert (rooms["Space Kitchen"].name, rooms["Space Kitchen"].number) == ("KITCHEN", "")  # printed name
    assert (rooms["Space Undefined"].name, rooms["Space Undefined"].number) == ("Bedroom 2", "B-204")
    x, y = (rooms["Space Kitchen"].polygon * 0.02).T                      # px -> m
    assert 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) == pytest.approx(5.9 * 3.8, rel=0.02)
    assert "19'4\" x 12'6\"" in plan.texts                                   # read, but no room's name


def test_a_space_class_names_a_room_that_prints_nothing(tmp_path):
    path = _write(tmp_path, '<g class="Floorplan"><g class="Space LivingRoom"><polygon points="0,0 500,0 500,400 0,400"/>'
                  '</g><g class="Space Undefined"><polygon points="500,0 900,0 900,400 500,400"/><text x="700" y="200">'
                  'UNDEFINED</text></g><g class="Wall"><rect width="900" height="400" fill="none" stroke="#000" '
                  'stroke-width="10"/></g></g>')
    plan = read_layout(path)
    assert sorted(r.name for r in plan.rooms) == ["", "Living Room"]


def test_elliptical_arcs_are_drawn(tmp_path):
    # a round room: two half-circle arcs (absolute and relative), radius 200 units = 4 m at 0.02 m per unit
    path = _write(tmp_path, '<path d="M 300,300 A 200,200 0 0 1 700,300 a 200 200 0 0 1 -400,0 Z" fill="none" '
                  'stroke="#000" stroke-width="6"/>')
    plan = read_layout(path, LayoutOptions(resolution=0.04))
    rows, cols = np.nonzero(plan.walls)
    r = np.hypot(cols - 249.5, rows - 149.5) * 0.04                      # centre (500, 300) units = (250, 150) px
    assert np.all(np.abs(r - 4.0) < 0.12)
    assert plan.inside.sum() * 0.04 ** 2 == pytest.approx(np.pi * 4.0 ** 2, rel=0.05)


@pytest.mark.parametrize("attrs, unit, known", [
    ('width="10m" height="6m" viewBox="0 0 1000 600"', 0.01, True),           # physical size, 1:1
    ('width="10000mm" height="6000mm" viewBox="0 0 1000 600"', 0.01, True),
    ('width="100mm" height="60mm" viewBox="0 0 1000 600"', 0.01, True),       # printed at 1:100 (said on the page)
    ('width="1000" height="600" viewBox="0 0 1000 600"', 0.02, False),        # no physical size: the default
    ('viewBox="0 0 1000 600"', 0.02, False),
])
def test_units_come_from_the_page_size(tmp_path, attrs, unit, known):
    """... and only a unit the drawing gives says how big the building is (align then searches scales near 1)."""
    scale = '<text x="900" y="580">1:100</text>' if "100mm" in attrs else ""
    path = _write(tmp_path, f'<rect x="100" y="100" width="800" height="400" fill="none" stroke="#000" '
                  f'stroke-width="5"/>{scale}', attrs)
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    assert plan.metres_per_unit == pytest.approx(unit)
    assert plan.inside.sum() * 0.05 ** 2 == pytest.approx(800 * 400 * unit ** 2, rel=0.05)
    assert plan.scale_known == known
    given = read_layout(path, LayoutOptions(resolution=0.05, svg_unit=0.03))  # --svg-unit
    assert given.metres_per_unit == 0.03 and given.scale_known


def test_a_small_page_without_a_scale_is_taken_as_1_to_100(tmp_path):
    path = _write(tmp_path, '<rect x="10" y="10" width="80" height="40" stroke="#000" fill="none"/>',
                  'width="100mm" height="60mm" viewBox="0 0 100 60"')
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    assert plan.metres_per_unit == pytest.approx(0.1) and any("1:100 assumed" in n for n in plan.notes)
    assert not plan.scale_known  # a guess: align searches every scale


def test_wall_selector_picks_the_wall_layer_of_a_plain_svg(tmp_path):
    # Inkscape layers: the walls, and a dark box on another layer; by default both are walls
    ns = 'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape"'
    path = _write(tmp_path, '<g inkscape:label="Murs porteurs" inkscape:groupmode="layer">'
                  '<rect x="100" y="100" width="800" height="400" fill="none" stroke="#000" stroke-width="10"/></g>'
                  '<g inkscape:label="Calque 2" id="layer2"><rect x="200" y="200" width="100" height="100" fill="#111"/>'
                  '</g>', f'{ns} viewBox="0 0 1000 600"')
    default = read_layout(path, LayoutOptions(resolution=0.05))
    chosen = read_layout(path, LayoutOptions(resolution=0.05, svg_walls="murs.*"))
    assert default.walls[int(250 * 0.4), int(250 * 0.4)] and any("every dark shape" in n for n in default.notes)
    assert not chosen.walls[100, 100] and chosen.inside[100, 100] and chosen.walls[40, 200]
    assert chosen.inside.sum() * 0.05 ** 2 == pytest.approx(790 * 390 * 0.02 ** 2, rel=0.03)


def test_a_plain_svg_door_is_not_a_wall_and_keeps_the_inside_in(tmp_path):
    # a 16 x 8 m room, its entrance a 1 m gap in the left wall, the door's leaf and swing arc drawn in a "doors"
    # group: not wall, and the doorway does not let the page in
    path = _write(tmp_path, '<g stroke="#000" stroke-width="6" fill="none"><path d="M 100,250 V 100 H 900 V 500 H 100 '
                  'V 350"/></g><g id="doors"><path d="M 100,250 A 100,100 0 0 1 200,350 L 100,350" stroke="#000" '
                  'fill="none"/></g>')
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    to_px = lambda x, y: (int(y * 0.4), int(x * 0.4))  # noqa: E731  (row, col) at 0.4 px per unit
    assert not plan.walls[to_px(140, 300)] and plan.inside[to_px(140, 300)]   # the swing arc is floor
    assert not plan.walls[to_px(100, 300)]                                    # the doorway is no wall
    assert plan.inside[to_px(500, 300)] and plan.outside[to_px(50, 300)]
    assert plan.inside.sum() * 0.05 ** 2 == pytest.approx(15.88 * 7.88, rel=0.03)  # inside the 12 cm walls


def test_an_untagged_swing_drawn_with_the_walls_is_floor(tmp_path):
    # a 16 x 8 m room drawn in millimetres, 120 mm walls, its entrance a 1 m gap in the left wall and the door's
    # arc and leaf stroked thin in the walls' own group, nothing tagged: read as a raster plan's swing, floor
    path = _write(tmp_path, '<g stroke="#000" fill="none"><path stroke-width="120" d="M 1000,4000 V 1000 H 17000 '
                  'V 9000 H 1000 V 5000"/><path stroke-width="10" d="M 1000,4000 A 1000,1000 0 0 1 2000,5000 '
                  'L 1000,5000"/></g>', 'width="18000mm" height="10000mm" viewBox="0 0 18000 10000"')
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    to_px = lambda x, y: (int(y / 50), int(x / 50))  # noqa: E731  (row, col) at 0.05 m/px, 1 unit = 1 mm
    assert any("1 door swings" in n for n in plan.notes)
    assert not plan.walls[to_px(1700, 4300)] and plan.inside[to_px(1700, 4300)]  # on the arc
    assert not plan.walls[to_px(1500, 5000)]                                     # on the leaf
    assert plan.inside.sum() * 0.05 ** 2 == pytest.approx(15.88 * 7.88, rel=0.03)


@pytest.mark.parametrize("hidden", ['style="display:none"', 'visibility="hidden"', 'style="visibility: hidden"'])
def test_what_a_viewer_does_not_show_is_no_wall(tmp_path, hidden):
    # a 16 x 8 m room in mm and a 4 m bar across it that a viewer does not show, nor its label
    room = ('<path stroke="#000" stroke-width="120" fill="none" d="M 1000,1000 H 17000 V 9000 H 1000 Z"/>'
            '<text x="9000" y="5000" font-size="250">Office</text>')
    page = 'width="18000mm" height="10000mm" viewBox="0 0 18000 10000"'
    plain = read_layout(_write(tmp_path, room, page, "plain.svg"), LayoutOptions(resolution=0.05))
    plan = read_layout(_write(tmp_path, room + f'<g {hidden}><rect x="3000" y="3000" width="4000" height="200" '
                              'fill="#000"/><text x="4000" y="4000" font-size="250">Kitchen</text></g>', page),
                       LayoutOptions(resolution=0.05))
    assert np.array_equal(plan.walls, plain.walls) and np.array_equal(plan.inside, plain.inside)
    assert list(plan.texts) == ["Office"]


@pytest.mark.parametrize("text, error", [("<svg", "not a readable SVG"), ("<html/>", "not an SVG")])
def test_a_file_that_is_not_an_svg_is_a_one_line_error(tmp_path, text, error):
    (tmp_path / "bad.svg").write_text(text)
    with pytest.raises(MeshmapError, match=error):
        read_layout(tmp_path / "bad.svg")


@pytest.mark.skipif(not (REAL_PLANS / "cubicasa").is_dir(), reason="real plans (../shared) not available")
@pytest.mark.parametrize("plan", ["colorful_10052", "maclaurin_example"])
def test_real_cubicasa_plans_give_their_rooms_and_walls(plan):
    """Read as the drawing says, checked against truth.json (parsed independently of meshmap)."""
    truth = json.loads((REAL_PLANS / "cubicasa" / plan / "truth.json").read_text())
    layout = read_layout(REAL_PLANS / "cubicasa" / plan / "model.svg")
    assert layout.metres_per_unit == 0.01 and len(layout.rooms) == len(truth["rooms"])
    got = sorted((r.kind.split()[1], r.name) for r in layout.rooms)
    want = sorted((t["room_class"], "" if t["name_label"] == "UNDEFINED" else t["name_label"]) for t in truth["rooms"])
    assert got == want
    x0, y0, x1, y1 = truth["checks"]["wall_bbox"]
    rows, cols = np.nonzero(layout.walls)
    assert np.allclose([cols.min(), rows.min(), cols.max() + 1, rows.max() + 1],
                       np.array([x0, y0, x1, y1]) * 0.01 / 0.02, atol=1.5)


def test_a_drawing_without_walls_or_with_a_selector_matching_nothing_is_refused(tmp_path):
    blank = _write(tmp_path, '<rect x="10" y="10" width="50" height="50" fill="#fff" stroke="none"/>')
    with pytest.raises(MeshmapError, match="nothing in the drawing is a wall"):
        read_layout(blank)
    walls = _write(tmp_path, '<rect x="10" y="10" width="500" height="300" fill="none" stroke="#000"/>', name="w.svg")
    with pytest.raises(MeshmapError, match="matches --svg-walls 'Mauer'"):
        read_layout(walls, LayoutOptions(svg_walls="Mauer"))


def test_furniture_and_dimensions_are_not_walls_even_untagged(tmp_path):
    # a plain drawing (nothing says wall): a dark cabinet in a FixedFurniture group and a dimension line
    path = _write(tmp_path, '<rect x="100" y="100" width="800" height="400" fill="none" stroke="#000" stroke-width="8"/>'
                  '<g class="FixedFurniture BaseCabinet"><rect x="200" y="200" width="100" height="60" fill="#000"/></g>'
                  '<g class="Dimension"><line x1="100" y1="300" x2="900" y2="300" stroke="#000" stroke-width="4"/></g>')
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    assert plan.inside[int(230 * 0.4), int(250 * 0.4)] and plan.inside[int(300 * 0.4), int(500 * 0.4)]
    assert plan.walls[int(100 * 0.4), int(500 * 0.4)]


@pytest.mark.parametrize("cm_per_unit, expected", [(1, 0.01), (2.5, 0.025)])
def test_printed_room_dimensions_check_and_overrule_the_unit(tmp_path, cm_per_unit, expected):
    # a CubiCasa-style flat whose user unit is 1 cm (agrees) or 2.5 cm (the structure's cm would be wrong)
    k = 1 / cm_per_unit
    rooms = [((0, 0, 420, 300), "13'9&quot; x 9'10&quot;"), ((430, 0, 730, 300), "3.00 m x 3.00 m")]
    body = "".join(f'<g class="Space Bedroom"><polygon points="{x0 * k},{y0 * k} {x1 * k},{y0 * k} {x1 * k},{y1 * k} '
                   f'{x0 * k},{y1 * k}"/><text x="{x0 * k + 10}" y="{y0 * k + 50}">{dims}</text></g>'
                   for (x0, y0, x1, y1), dims in rooms)
    wall = (f'<g class="Wall"><rect width="{740 * k}" height="{310 * k}" fill="none" stroke="#000" '
            f'stroke-width="{5 * k}"/></g>')
    path = _write(tmp_path, f'<g class="Floorplan">{body}{wall}</g>', f'viewBox="0 0 {800 * k} {400 * k}"')
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    assert plan.metres_per_unit == pytest.approx(expected, rel=0.02)
    assert any("printed dimensions of 2 rooms" in n for n in plan.notes) and plan.scale_known


def test_use_references_and_css_classes_are_drawn(tmp_path):
    # a CSS-styled outline (no stroke attribute of its own) and a pillar placed twice through <use>
    path = _write(tmp_path, '<defs><g id="pillar"><rect width="20" height="20" fill="#000"/></g>'
                  '<style>.w { stroke: #000; stroke-width: 8; fill: none }</style></defs>'
                  '<rect class="w" x="100" y="100" width="800" height="400"/>'
                  '<use href="#pillar" x="480" y="280"/><use href="#pillar" transform="translate(300 200) rotate(45)"/>')
    plan = read_layout(path, LayoutOptions(resolution=0.05))
    at = lambda x, y: (int(y * 0.4), int(x * 0.4))  # noqa: E731
    assert plan.walls[at(500, 100)] and plan.walls[at(490, 290)] and plan.walls[at(300, 210)]
    assert plan.inside[at(150, 300)] and not plan.walls[at(315, 205)]   # rotated: its corner, not its box


def test_segment_turns_an_svg_upside_down_with_svg_flip_y(tmp_path):
    """--svg-flip-y was align's only; the Halmstad SVGs need it for segment and label too."""
    import cv2

    from meshmap.cli import main

    rects = [(100, 100, 800, 10), (100, 490, 800, 10), (100, 100, 10, 400), (890, 100, 10, 400),
             (100, 200, 800, 10)]  # a 1 m room above a 3 m one (cm)
    svg = _write(tmp_path, '<g class="Wall">' + "".join(f'<rect x="{x}" y="{y}" width="{w}" height="{h}" fill="#000"/>'
                                                      for x, y, w, h in rects) + "</g>")
    for flag, out in (([], "up.png"), (["--svg-flip-y"], "down.png")):
        assert main(["segment", str(svg), "--resolution", "0.05", "--svg-unit", "0.01", "-o", str(tmp_path / out),
                     *flag]) == 0
    up, down = (cv2.imread(str(tmp_path / name), cv2.IMREAD_UNCHANGED) > 0 for name in ("up.png", "down.png"))
    assert up.shape == down.shape and not np.array_equal(up, down)
    assert (up == down[::-1]).mean() > 0.98  # the raster's rounding may shift a row


def _two_storeys(tmp_path):
    """A CubiCasa5K house of two storeys, as its editor saves it: a Floorplan group each, on the same page,
    the upper one hidden; downstairs a 10 x 4 m living room, upstairs a 4 x 4 m bedroom (cm, 10 cm walls)."""
    def storey(k, x1, name, hidden):
        walls = "".join(f'<g class="Wall"><polygon points="{p}"/></g>' for p in (
            f"100,100 {x1 + 10},100 {x1 + 10},110 100,110", f"100,490 {x1 + 10},490 {x1 + 10},500 100,500",
            "100,100 110,100 110,500 100,500", f"{x1},100 {x1 + 10},100 {x1 + 10},500 {x1},500"))
        style = ' style="display: none;"' if hidden else ""
        return (f'<g class="Floor"{style}><g id="Floor-{k}" '
                f'class="Floorplan Floor-{k}"><g class="Space Undefined"><polygon points="110,110 {x1},110 {x1},490 '
                f'110,490"/><g class="TextLabel NameLabel"><text x="300" y="300">{name}</text></g></g>{walls}</g></g>')
    body = f'<g id="Model" class="Model v1-1">{storey(1, 1100, "Living", False)}{storey(2, 500, "Bedroom", True)}</g>'
    return _write(tmp_path, body, 'width="1200" height="600" viewBox="0 0 1200 600"', "house.svg")


def test_a_house_of_two_storeys_is_read_as_shown_and_the_other_storey_by_choice(tmp_path):
    from meshmap.cli import main

    path = _two_storeys(tmp_path)
    shown = read_layout(path, LayoutOptions(resolution=0.05))
    assert any("storeys: 2 in the drawing, read as shown: 1" in n for n in shown.notes)
    assert [r.name for r in shown.rooms] == ["Living"]
    assert shown.inside.sum() * 0.05 ** 2 == pytest.approx(9.9 * 3.8, rel=0.03)
    upstairs = read_layout(path, LayoutOptions(resolution=0.05, svg_floor=2))
    assert [r.name for r in upstairs.rooms] == ["Bedroom"] and any("2 read" in n for n in upstairs.notes)
    assert upstairs.inside.sum() * 0.05 ** 2 == pytest.approx(3.9 * 3.8, rel=0.03)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(path), "--svg-floor", "2", "-o", str(out)]) == 0
    assert [r["name"] for r in json.loads(out.with_suffix(".json").read_text())["rooms"]] == ["Bedroom"]
    assert main(["segment", str(path), "--svg-floor", "3", "-o", str(tmp_path / "no.png")]) == 2
    assert not (tmp_path / "no.png").exists()
    with pytest.raises(MeshmapError, match="has 1 storey "):  # a drawing that tags no storeys is one
        read_layout(_cubicasa(tmp_path), LayoutOptions(resolution=0.05, svg_floor=2))


def test_a_balconys_open_sides_are_no_wall_surface(tmp_path):
    """A room drawn beyond the walls (CubiCasa's Space Outdoor Balcony, 2 m deep below the flat's 10 cm outer
    wall, railed by nothing drawn) is inside, but its open sides are no surface for alignment: a sensor sees
    nothing there. The wall it shares with the flat has a face towards it."""
    walls = "".join(f'<g class="Wall"><polygon points="{p}"/></g>' for p in (
        "100,100 710,100 710,110 100,110", "100,490 710,490 710,500 100,500",
        "100,100 110,100 110,500 100,500", "700,100 710,100 710,500 700,500"))
    body = (f'<g class="Floorplan Floor-1"><g class="Space Kitchen"><polygon points="110,110 700,110 700,490 '
            f'110,490"/></g><g class="Space Outdoor Balcony"><polygon points="110,500 700,500 700,700 110,700"/>'
            f'</g>{walls}</g>')
    plan = read_layout(_write(tmp_path, body, 'width="800" height="800" viewBox="0 0 800 800"'),
                       LayoutOptions(resolution=0.05))
    px = lambda x, y: tuple(np.round(plan.drawing_to_pixel[:2, :2] @ (x, y) + plan.drawing_to_pixel[:2, 2]).astype(int))  # noqa: E731
    (c, r) = px(400, 600)
    assert plan.inside[r, c]                                               # the balcony is floor
    column = np.flatnonzero(plan.map.occupied[:, c])
    assert len(column) == 3                                                # the flat's faces, and the shared wall's
    _, bottom = px(400, 700)                                               # towards the balcony; not its open edge
    assert column.max() < bottom - 10
    _, left = px(105, 600)
    assert not plan.map.occupied[px(400, 520)[1]:bottom + 3, left - 3:left + 3].any()


def test_rooms_painted_in_colours_are_floor_in_an_untagged_drawing(tmp_path):
    """Nothing says wall, so the drawing is read as a viewer shows it: a mid blue room (luma 0.69) was a grey the
    ROS rule reads as unknown, and the room was not inside; a light yellow one and the black walls read as before."""
    body = ('<rect x="100" y="100" width="400" height="400" fill="#8cb4e6"/>'     # mid blue
            '<rect x="500" y="100" width="400" height="400" fill="#fff8c3"/>'     # light yellow
            '<rect x="100" y="100" width="800" height="400" fill="none" stroke="#000" stroke-width="8"/>'
            '<line x1="500" y1="100" x2="500" y2="250" stroke="#c00000" stroke-width="8"/>'  # a dark red partition
            '<line x1="500" y1="350" x2="500" y2="500" stroke="#c00000" stroke-width="8"/>')
    plan = read_layout(_write(tmp_path, body), LayoutOptions(resolution=0.05))
    px = 0.02 / 0.05  # user units at 0.02 m to pixels at 0.05 m
    rooms = np.zeros(plan.inside.shape, bool)
    rooms[int(110 * px):int(490 * px), int(110 * px):int(890 * px)] = True
    import cv2

    near = cv2.dilate(rooms.view(np.uint8), np.ones((9, 9), np.uint8)).view(bool)
    assert plan.inside[rooms].mean() > 0.97 and not (plan.inside & ~near).any()
    assert plan.walls[int(200 * px), int(500 * px)] and not plan.inside[int(200 * px), int(500 * px)]
