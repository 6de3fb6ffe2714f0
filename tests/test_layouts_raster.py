"""Raster layouts: drawings (bare images) read as people draw plans, ROS maps with their thresholds."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import yaml

from meshmap.align.fitness import distance_map
from meshmap.cli import main
from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions, read_layout

RES = 0.05  # m per px


def _plan(wall: int, outside: int, thick: int = 4, pillar: int | None = None, courtyard: int | None = None,
          free: int = 255, seed: int = 0):
    """A 16 x 10 m building of two rooms (8 x 10 m each, a 1 m doorway between) on a 20 x 14 m image.

    Returns the grey image and the true inside and outside masks. ``pillar``: a filled 1 x 1 m
    pillar in the left room (that grey); ``courtyard``: a 3 x 3 m courtyard walled in the right
    room, filled with that grey. Walls are ``thick`` px, anti-aliased at their edges.
    """
    h, w = int(14 / RES), int(20 / RES)
    img = np.full((h, w), outside, np.uint8)
    x0, y0, x1, y1 = (int(v / RES) for v in (2, 2, 18, 12))
    img[y0:y1, x0:x1] = wall
    img[y0 + thick:y1 - thick, x0 + thick:x1 - thick] = free
    xm = (x0 + x1) // 2
    img[y0:y1, xm - thick // 2:xm + thick // 2] = wall
    door = int(1 / RES)
    img[(y0 + y1) // 2 - door // 2:(y0 + y1) // 2 + door // 2, xm - thick // 2:xm + thick // 2] = free
    if pillar is not None:
        c = int(5 / RES), int(7 / RES)
        img[c[1] - 10:c[1] + 10, c[0] - 10:c[0] + 10] = pillar
    if courtyard is not None:
        cx, cy = int(14 / RES), int(7 / RES)
        img[cy - 30 - thick:cy + 30 + thick, cx - 30 - thick:cx + 30 + thick] = wall
        img[cy - 30:cy + 30, cx - 30:cx + 30] = courtyard
    truth_outside = np.ones((h, w), bool)
    truth_outside[y0:y1, x0:x1] = False
    truth_inside = (img == free) & ~truth_outside
    blurred = cv2.GaussianBlur(img, (3, 3), 0.7)  # anti-aliased edges, as a renderer draws them
    noise = np.random.default_rng(seed).normal(0, 1.5, img.shape)
    return np.clip(blurred + noise, 0, 255).astype(np.uint8), truth_inside, truth_outside


def _same(found, truth):
    """``found`` is ``truth`` up to the one-pixel anti-aliased rim."""
    grow = cv2.dilate(truth.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    shrink = cv2.erode(truth.astype(np.uint8), np.ones((3, 3), np.uint8), borderValue=1).astype(bool)
    return not (found & ~grow).any() and not (shrink & ~found).any()


def _write(tmp_path, img, name="plan.png"):
    path = tmp_path / name
    cv2.imwrite(str(path), img)
    return path


def _check_reading(plan, inside, outside, walls_like_outside=False):
    assert _same(plan.inside, inside)
    if walls_like_outside:  # walls in the outside's own grey: the outer walls go with the outside
        assert _same(plan.outside | plan.walls, ~inside)
        assert not (cv2.erode(outside.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool) & ~plan.outside).any()
    else:
        assert _same(plan.outside, outside)
    near = cv2.dilate(plan.inside.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert plan.map.occupied.any() and not (plan.map.occupied & ~near).any()   # wall surfaces face the inside
    assert (plan.map.free == plan.inside).all()
    assert not (plan.walls & plan.outside).any() and not (plan.walls & plan.inside).any()


@pytest.mark.parametrize("wall, outside", [(130, 190), (100, 178), (170, 205), (0, 0), (60, 0)],
                         ids=["grey-walls", "dark-grey", "light-grey", "black-outside", "grey-on-black"])
def test_drawing_reads_inside_walls_and_outside_whatever_their_greys(tmp_path, wall, outside):
    img, inside, true_outside = _plan(wall, outside)
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    _check_reading(plan, inside, true_outside, walls_like_outside=wall == outside)
    assert any("drawing" in n for n in plan.notes)
    # a sensor wall anywhere out in the outside is far from every layout wall (a black outside is not all wall)
    far_out = cv2.distanceTransform(true_outside.astype(np.uint8), cv2.DIST_L2, 3) > 1.0 / RES
    assert distance_map(plan.map.occupied)[far_out].min() > 0.9 / RES


def test_thick_walls_and_pillars_are_wall_mass_but_only_their_faces_are_surfaces(tmp_path):
    img, inside, outside = _plan(120, 185, thick=16, pillar=90, courtyard=190)
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    _check_reading(plan, inside, outside)
    def block(x, y, half):
        return slice(int(y / RES) - half, int(y / RES) + half), slice(int(x / RES) - half, int(x / RES) + half)

    assert plan.walls[block(5, 7, 10)].all()                           # the 1 m pillar is wall, whole,
    assert not plan.map.occupied[block(5, 7, 8)].any()                 # its surface its outline only
    assert 4 * 18 <= plan.map.occupied[block(5, 7, 12)].sum() <= 4 * 24
    yard = block(14, 7, 25)
    assert plan.walls[yard].all() and not plan.map.occupied[yard].any() and not plan.outside[yard].any()
    mid_wall = plan.map.occupied[int(7 / RES), int(2 / RES) + 8]        # the middle of the 16 px outer wall
    assert plan.walls[int(7 / RES), int(2 / RES) + 8] and not mid_wall


def test_jpeg_drawing_reads_like_its_png(tmp_path):
    img, inside, outside = _plan(140, 190, thick=6)
    path = tmp_path / "plan.jpg"
    cv2.imwrite(str(path), img, [cv2.IMWRITE_JPEG_QUALITY, 60])
    _check_reading(read_layout(path, LayoutOptions(RES)), inside, outside)


def test_white_page_around_the_building_is_outside_even_through_an_open_front_door(tmp_path):
    img, inside, outside = _plan(0, 255)
    y = int(7 / RES)
    img[y - 10:y + 10, int(2 / RES):int(2 / RES) + 4] = 255            # a 1 m front door in the outer wall
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    door = np.zeros_like(inside)
    door[y - 10:y + 10, int(2 / RES):int(2 / RES) + 4] = True
    assert _same(plan.inside & ~door, inside) and _same(plan.outside & ~door, outside)
    assert any("white page" in n for n in plan.notes)


@pytest.mark.parametrize("margin", [0.1, 0.3, 0.5, 0.8])
def test_a_plan_cropped_close_on_a_white_page_has_no_inside_in_its_margin(tmp_path, margin):
    """Exported plans are cropped close: read with the disk rolled in from the image's own pixels only, a white
    margin of 0.3-0.6 m (narrower than the disk, wider than a wall's cavity) was inside, a ring of floor round
    the building (+20 % of a flat's). Beyond the border is page too."""
    img, inside, outside = _plan(0, 255)
    cut = int((2 - margin) / RES)
    img, inside, outside = (m[cut:m.shape[0] - cut, cut:m.shape[1] - cut] for m in (img, inside, outside))
    y = inside.shape[0] // 2
    img[y - 10:y + 10, int(margin / RES):int(margin / RES) + 4] = 255   # and a 1 m front door
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    door = np.zeros_like(inside)
    door[y - 10:y + 10, int(margin / RES):int(margin / RES) + 4] = True
    assert _same(plan.inside & ~door, inside) and _same(plan.outside & ~door, outside)


def test_segment_counts_the_rooms_of_a_grey_wall_drawing(tmp_path):
    img, inside, _ = _plan(150, 0)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(_write(tmp_path, img)), "-o", str(out), "--resolution", str(RES)]) == 0
    rooms = json.loads(out.with_suffix(".json").read_text())["rooms"]
    assert len(rooms) == 2
    for r in rooms:                                                    # two rooms of half the inside each
        assert r["area_m2"] == pytest.approx(inside.sum() * RES * RES / 2, rel=0.05)


def test_ros_yaml_keeps_its_thresholds_unless_told_to_read_a_drawing(tmp_path):
    img, inside, outside = _plan(130, 190)
    _write(tmp_path, img)
    (tmp_path / "plan.yaml").write_text(yaml.safe_dump({"image": "plan.png", "resolution": RES, "origin": [1.0, 2.0, 0.0],
                                                        "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}))
    ros = read_layout(tmp_path / "plan.yaml")
    assert ros.format == "ros" and not ros.map.occupied.any()          # grey 130 is unknown to a robot map
    drawing = read_layout(tmp_path / "plan.yaml", LayoutOptions(layout_reading="drawing"))
    _check_reading(drawing, inside, outside)
    assert drawing.map.origin == (1.0, 2.0, 0.0) and drawing.resolution == RES
    bare_ros = read_layout(tmp_path / "plan.png", LayoutOptions(RES, layout_reading="ros"))
    assert not bare_ros.map.occupied.any()


def test_layout_reading_option_on_the_command_line(tmp_path):
    img, _, _ = _plan(130, 190)
    src = _write(tmp_path, img)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(src), "-o", str(out), "--resolution", str(RES), "--layout-reading", "drawing"]) == 0
    with pytest.raises(SystemExit):
        main(["segment", str(src), "-o", str(out), "--resolution", str(RES), "--layout-reading", "robot"])


def test_drawing_without_free_space_is_one_line_error(tmp_path, capsys):
    path = _write(tmp_path, np.full((50, 60), 128, np.uint8))
    with pytest.raises(MeshmapError, match="no free space"):
        read_layout(path, LayoutOptions(RES))
    assert main(["segment", str(path), "-o", str(tmp_path / "r.png"), "--resolution", str(RES)]) == 2
    err = capsys.readouterr().err
    assert "plan.png" in err and "--layout-reading ros" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r.png").exists()


def _office_drawing(outside: int):
    """test_align_synthetic's office floor drawn as a plan: white inside, 3 px walls of grey 130, the outside in
    ``outside``; the floor (its truth), the image and its walls."""
    from test_align_synthetic import office_layout

    truth = office_layout()
    img = np.where(truth.free, 255, outside).astype(np.uint8)
    walls = cv2.dilate(truth.occupied.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)  # thick, grey
    img[walls] = 130
    return truth, img, walls


def _median_error(a, s) -> float:
    """px: the median distance from where the alignment puts the scan's walls to where they are."""
    ys, xs = np.nonzero(s.sensor.occupied)
    pts = np.c_[xs, ys][:: max(1, len(xs) // 300)].astype(float)
    return float(np.median(np.linalg.norm(a.forward(pts) - s.truth(pts), axis=1)))


@pytest.mark.parametrize("outside", [0, 190], ids=["black-outside", "grey-outside"])
def test_scan_aligns_to_a_grey_wall_drawing(tmp_path, outside):
    """Read with ROS thresholds the same image is refused (grey outside: no occupied cells) or placed
    326 px wrong and rejected (black outside: every outside cell a wall)."""
    from meshmap.align import align
    from test_align_synthetic import scan

    truth, img, _ = _office_drawing(outside)
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    s = scan(truth, 25.0, scale=1.1, keep_x=(0.0, 0.7), clutter=5)
    a = align(s.sensor, plan.map)
    assert a.accepted
    assert _median_error(a, s) < 3.0   # px, 0.15 m: this scan's walls
    # are the layout's own 2 px wall mass, free up to it, not a sensor's hits spread about a surface: its walls' middle,
    # which the search's last refinement and the control points fit, lies a px behind the surface the drawing's face
    # (1 px beyond that mass) matches (2.2 px fitting the faces, 2.5 px the middles); a real scan's middle is on it


def test_transparent_outside_of_an_rgba_drawing_is_outside(tmp_path):
    img, inside, outside = _plan(120, 0)
    img[outside] = 255                                                   # white, but transparent
    rgba = np.dstack([img, img, img, np.where(outside, 0, 255).astype(np.uint8)])
    plan = read_layout(_write(tmp_path, rgba), LayoutOptions(RES))
    _check_reading(plan, inside, outside)


def test_white_between_a_walls_two_lines_is_wall_and_room_corners_stay_inside(tmp_path):
    img, inside, outside = _plan(0, 190, thick=6)
    x0, y0, x1, y1 = (int(v / RES) for v in (2, 2, 18, 12))
    img[y0 + 1:y1 - 1, x0 + 1:x0 + 5] = 255                            # the outer walls drawn as two lines,
    img[y0 + 1:y0 + 5, x0 + 1:x1 - 1] = 255                            # white between them
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    _check_reading(plan, inside, outside)
    assert plan.walls[y0 + 50, x0 + 3] and plan.walls[y0 + 3, x0 + 50]
    assert plan.inside[y0 + 7, x0 + 7]                                 # a room's very corner


def _legs(img, free_mask, count, seed=0, grey=60):
    """Furniture drawn in as a plan draws it for a robot: the legs of tables and chairs, 2 x 2 px (0.1 m) dots."""
    ys, xs = np.nonzero(cv2.erode(free_mask.astype(np.uint8), np.ones((9, 9), np.uint8)))
    for k in np.random.default_rng(seed).choice(len(ys), count, replace=False):
        img[ys[k]:ys[k] + 2, xs[k]:xs[k] + 2] = grey
    return img


def test_furniture_legs_drawn_in_are_floor_and_a_pillar_stays_a_wall(tmp_path):
    img, inside, outside = _plan(130, 190, pillar=90)
    legs = _legs(img.copy(), inside, 200) != img
    plan = read_layout(_write(tmp_path, np.where(legs, 60, img).astype(np.uint8)), LayoutOptions(RES))
    assert plan.inside[legs].all() and not plan.walls[legs].any()          # a sensor sees the floor round them
    assert not (plan.map.occupied & cv2.dilate(legs.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)).any()
    c = int(7 / RES), int(5 / RES)
    assert plan.walls[c[0] - 10:c[0] + 10, c[1] - 10:c[1] + 10].all()      # the 1 m pillar is a wall still
    assert any("specks smaller than 0.25 m" in n for n in plan.notes)


def test_scan_aligns_to_a_drawing_with_its_furniture_drawn_in(tmp_path):
    """Read as walls, the legs drawn in the offices are walls the scan never saw on floor it did: the search
    put this scan 12 m off, shrunk, and the verdict refused it."""
    from meshmap.align import align
    from test_align_synthetic import scan

    truth, img, walls = _office_drawing(190)
    img = _legs(img, truth.free & ~walls, 600, seed=3)
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    s = scan(truth, 25.0, scale=1.1, keep_x=(0.0, 0.45), clutter=5)
    a = align(s.sensor, plan.map)
    assert a.accepted
    assert _median_error(a, s) < 3.0   # px, 0.15 m


PASTELS = np.array([(250, 225, 200), (195, 248, 255), (205, 240, 205), (240, 210, 225)], np.uint8)  # BGR: light
# blue, light yellow, mint, lavender


def _painted(img, rooms):
    """The grey drawing in colour (BGR), each room's pixels (``rooms``: ids from 1, 0 elsewhere) in a pastel."""
    out = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    out[rooms > 0] = PASTELS[(rooms[rooms > 0] - 1) % len(PASTELS)]
    return out


@pytest.mark.parametrize("wall, outside, suffix", [(0, 255, ".png"), (120, 190, ".png"), (120, 190, ".jpg")],
                         ids=["black-on-white-page", "grey-walls", "grey-walls-jpeg"])
def test_rooms_painted_in_colours_are_floor(tmp_path, wall, outside, suffix):
    """Read as grey, the pastels were greys between the page's white and the walls': a plan with every room painted
    had no inside at all (one-line error), one with some painted lost those rooms."""
    img, inside, true_outside = _plan(wall, outside)
    rooms = inside * (1 + (np.arange(img.shape[1]) >= img.shape[1] // 2))      # the two rooms, two colours
    path = tmp_path / f"plan{suffix}"
    cv2.imwrite(str(path), _painted(img, rooms), [cv2.IMWRITE_JPEG_QUALITY, 75])
    plan = read_layout(path, LayoutOptions(RES))
    _check_reading(plan, inside, true_outside)
    assert any("painted in light colours" in n for n in plan.notes)


def test_walls_drawn_in_a_strong_colour_stay_walls(tmp_path):
    """Renovation plans draw walls red or blue: strong colours (pure red is L* 53) bound the painted rooms."""
    img, inside, outside = _plan(0, 255, thick=6)
    colour = _painted(img, inside.astype(np.int32))
    walls = img < 128
    colour[walls & (np.arange(img.shape[1]) < img.shape[1] // 2)] = (0, 0, 255)     # red on the left
    colour[walls & (np.arange(img.shape[1]) >= img.shape[1] // 2)] = (160, 60, 0)   # dark blue on the right
    plan = read_layout(_write(tmp_path, colour), LayoutOptions(RES))
    _check_reading(plan, inside, outside)


def test_scan_aligns_to_a_drawing_with_its_rooms_painted(tmp_path):
    """The offices painted in patches (fills change at doors and along corridors, as estate plans colour rooms),
    grey walls, grey outside: the scan aligns as to the grey drawing."""
    from meshmap.align import align
    from test_align_synthetic import scan

    truth, img, walls = _office_drawing(190)
    ys, xs = np.mgrid[:img.shape[0], :img.shape[1]]
    patches = np.where(img == 255, 1 + (xs // 90 + 2 * (ys // 70)) % len(PASTELS), 0)
    path = tmp_path / "plan.jpg"
    cv2.imwrite(str(path), _painted(img, patches), [cv2.IMWRITE_JPEG_QUALITY, 75])
    plan = read_layout(path, LayoutOptions(RES))
    grey = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    rim = cv2.dilate(grey.inside.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    core = cv2.erode(grey.inside.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    assert not (plan.inside & ~rim).any()                              # the grey drawing's inside, up to its rim
    assert (core & ~plan.inside).sum() <= 0.001 * core.sum()           # (JPEG greys a pastel next to a wall)
    s = scan(truth, 25.0, scale=1.1, keep_x=(0.0, 0.7), clutter=5)
    a = align(s.sensor, plan.map)
    assert a.accepted
    assert _median_error(a, s) < 3.0   # px, 0.15 m, as the grey drawing's


@pytest.mark.parametrize("wall, outside, left, right, suffix",
                         [(0, 255, 235, 235, ".png"), (120, 190, 255, 225, ".jpg"), (0, 255, 217, 242, ".jpg")],
                         ids=["all-shaded-on-white-page", "one-shaded-grey-walls-jpeg", "two-tints-jpeg"])
def test_rooms_shaded_light_grey_are_floor(tmp_path, wall, outside, left, right, suffix):
    """The half-way rule read a shading as the next grey below the white, so as wall: every room shaded on a white
    page was a plan without inside (one-line error), a shaded corridor was lost."""
    (a, inside, true_outside), (b, _, _) = _plan(wall, outside, free=left), _plan(wall, outside, free=right)
    img = np.where(np.arange(a.shape[1]) < a.shape[1] // 2, a, b)
    path = tmp_path / f"plan{suffix}"
    cv2.imwrite(str(path), img, [cv2.IMWRITE_JPEG_QUALITY, 75])
    plan = read_layout(path, LayoutOptions(RES))
    _check_reading(plan, _plan(wall, outside)[1], true_outside)
    assert any("shaded light grey" in n for n in plan.notes)


def test_light_grey_that_is_no_room_stays(tmp_path):
    """A light-grey page stays the outside, wall masses (0.5 m) and a pillar (0.6 m) filled light grey inside their
    outlines stay walls, and a robot map's unknown grey (205) inside the building stays unknown: only a shading
    room-wide and away from the image border is floor."""
    img, inside, outside = _plan(0, 240, thick=10)
    walls = ~inside & ~outside
    img[cv2.erode(walls.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)] = 225   # poche in black outlines
    c = int(5 / RES), int(7 / RES)
    pillar = np.zeros(img.shape, bool)
    pillar[c[1] - 6:c[1] + 6, c[0] - 6:c[0] + 6] = True
    img[pillar] = 0
    img[c[1] - 5:c[1] + 5, c[0] - 5:c[0] + 5] = 225
    unknown = np.zeros(img.shape, bool)
    unknown[int(4 / RES):int(6 / RES), int(12 / RES):int(16 / RES)] = True   # 2 x 4 m never explored
    img[unknown] = 205
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    assert _same(plan.inside, inside & ~pillar & ~unknown)
    assert _same(plan.outside, outside)
    assert not any("shaded" in n for n in plan.notes)


def test_scan_aligns_to_a_drawing_with_its_corridor_shaded(tmp_path):
    """The office floor with its rooms in patches of light grey, as a plan shades its zones, grey walls, grey
    outside, as JPEG: the scan aligns as to the plain drawing."""
    from meshmap.align import align
    from test_align_synthetic import scan

    truth, img, walls = _office_drawing(190)
    ys, xs = np.mgrid[:img.shape[0], :img.shape[1]]
    shaded = np.where((img == 255) & ((xs // 90 + ys // 70) % 2 == 1), 228, img).astype(np.uint8)
    path = tmp_path / "plan.jpg"
    cv2.imwrite(str(path), shaded, [cv2.IMWRITE_JPEG_QUALITY, 75])
    plan = read_layout(path, LayoutOptions(RES))
    grey = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    rim = cv2.dilate(grey.inside.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    core = cv2.erode(grey.inside.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    assert not (plan.inside & ~rim).any()
    assert (core & ~plan.inside).sum() <= 0.001 * core.sum()
    s = scan(truth, 25.0, scale=1.1, keep_x=(0.0, 0.7), clutter=5)
    a = align(s.sensor, plan.map)
    assert a.accepted
    assert _median_error(a, s) < 3.0   # px, 0.15 m


def _framed(img, inset: int, thick: int = 2):
    """The drawing with a frame round its sheet ``inset`` px in from the image's edge, ``thick`` px, and a title
    block (a box of two rows, texts in them) joined to the frame's lower right corner."""
    out = img.copy()
    h, w = out.shape
    x0, y0, x1, y1 = inset, inset, w - 1 - inset, h - 1 - inset
    cv2.rectangle(out, (x0, y0), (x1, y1), 0, thick)
    cv2.rectangle(out, (x1 - 90, y1 - 26), (x1, y1), 0, thick)      # (in the page's margin, below the building)
    cv2.line(out, (x1 - 90, y1 - 13), (x1, y1 - 13), 0, 1)
    for row, text in enumerate(("FLAT 1", "1:100")):
        cv2.putText(out, text, (x1 - 84, y1 - 16 + 12 * row), cv2.FONT_HERSHEY_SIMPLEX, 0.3, 0, 1, cv2.LINE_AA)
    return out


@pytest.mark.parametrize("inset, suffix", [(8, ".png"), (0, ".png"), (5, ".jpg")],
                         ids=["inset", "at-the-image-edge", "jpeg"])
def test_a_frame_round_the_sheet_is_no_wall(tmp_path, inset, suffix):
    """CAD sheets frame their page and join a title block to the frame: read as a wall, the frame closed the page
    off from the image border and the whole page inside it was inside (twice the building's floor). Now the
    sheet reads as the drawing without its frame (the title block's words are ink on the page, no surface)."""
    img, inside, outside = _plan(0, 255)
    path = tmp_path / f"plan{suffix}"
    cv2.imwrite(str(path), _framed(img, inset), [cv2.IMWRITE_JPEG_QUALITY, 75])
    plan = read_layout(path, LayoutOptions(RES))
    assert any("frame round the sheet" in n for n in plan.notes), plan.notes
    assert _same(plan.inside, inside)
    unframed = read_layout(_write(tmp_path, img, f"unframed{suffix}"), LayoutOptions(RES))
    assert (plan.inside != unframed.inside).sum() <= 10 and (plan.map.occupied != unframed.map.occupied).sum() <= 10


def test_a_building_walled_round_like_a_frame_is_no_frame(tmp_path):
    """An office floor filling most of its image, its outer walls unbroken (its doors are in the core) round a
    core standing free: its walls are thicker than a frame's line, so the floor is read as inside, not as a
    sheet's page."""
    h, w = int(16 / RES), int(20 / RES)
    img = np.full((h, w), 255, np.uint8)
    m, t, c = (int(v / RES) for v in (1.5, 0.3, 0.2))
    img[m:h - m, m:w - m] = 0
    img[m + t:h - m - t, m + t:w - m - t] = 255
    core = slice(int(6 / RES), int(10 / RES)), slice(int(7 / RES), int(13 / RES))     # 6 x 4 m
    img[core] = 0
    img[core[0].start + c:core[0].stop - c, core[1].start + c:core[1].stop - c] = 255
    plan = read_layout(_write(tmp_path, img), LayoutOptions(RES))
    assert not any("frame" in n for n in plan.notes), plan.notes
    floor = (17 - 0.6) * (13 - 0.6) - 6 * 4 + (6 - 0.4) * (4 - 0.4)
    assert abs(plan.inside.sum() * RES ** 2 - floor) < 0.02 * floor


FINE = 0.02  # m per px: a plan drawn for print, its walls 0.1-0.2 m several pixels, its door swings hairlines


def _swing(img, hinge, radius, start_deg, leaf="end", grey=0):
    """A door's swing drawn as plans draw it: the arc its leaf's edge sweeps from ``start_deg`` through 90
    degrees about the hinge (px), and the leaf open at its ``"end"`` (or ``"start"``, or None: not drawn);
    1 px anti-aliased hairlines."""
    px = lambda v: tuple(int(t) for t in np.rint(np.asarray(v) * 16))  # noqa: E731 (4 fractional bits)
    cv2.ellipse(img, px(hinge), (int(round(radius * 16)),) * 2, 0, start_deg, start_deg + 90, grey, 1, cv2.LINE_AA,
                shift=4)
    if leaf:
        at = np.deg2rad(start_deg + (90 if leaf == "end" else 0))
        cv2.line(img, px(hinge), px(np.asarray(hinge) + radius * np.array([np.cos(at), np.sin(at)])), grey, 1,
                 cv2.LINE_AA, shift=4)


def _two_rooms_fine():
    """Two 5 x 4 m rooms side by side at ``FINE``, walls 0.15 m black, a 0.9 m doorway in the wall between them
    (its hinge at the doorway's top end, on the right room's side), grey outside."""
    h, w = int(6 / FINE), int(13 / FINE)
    img = np.full((h, w), 190, np.uint8)
    t = int(0.15 / FINE)
    x0, y0, x1, y1 = (int(v / FINE) for v in (1, 1, 11.3, 5.15))
    img[y0:y1, x0:x1] = 0
    img[y0 + t:y1 - t, x0 + t:x1 - t] = 255
    xm = (x0 + x1) // 2
    img[y0:y1, xm - t // 2:xm + t - t // 2] = 0
    door = (int(2.5 / FINE), int(3.4 / FINE))
    img[door[0]:door[1], xm - t // 2:xm + t - t // 2] = 255
    return img, (xm + t - t // 2 - 0.5, door[0] - 0.5), (door[1] - door[0]) * 1.0


def test_door_swings_drawn_in_hairlines_are_floor_and_no_wall(tmp_path):
    """Read as ink, leaf and arc closed the doorway and were 2.3 m of wall surface no sensor sees; a leafless arc
    and a swing at 30 degrees (a door in a slanted wall) are swings too."""
    img, hinge, width = _two_rooms_fine()
    plain = read_layout(_write(tmp_path, img, "plain.png"), LayoutOptions(FINE))
    _swing(img, hinge, width, 0)                                      # into the right room, down from the hinge
    _swing(img, (int(3 / FINE), int(3 / FINE)), 0.8 / FINE, 30, leaf=None)  # leafless, in the left room
    _swing(img, (int(8 / FINE), int(2 / FINE)), 0.8 / FINE, 30)       # turned 30 degrees, in the right room
    plan = read_layout(_write(tmp_path, img), LayoutOptions(FINE))
    assert any(n.startswith("3 door swings") for n in plan.notes), plan.notes
    # the plain plan's inside and wall surface, but for the pixels where the hairlines touch the walls
    assert (plan.inside != plain.inside).sum() <= 10 and (plan.map.occupied != plain.map.occupied).sum() <= 10
    # each swing's two radii are the plan's openings (the door in its doorway, which room segmentation closes it
    # with, and its leaf open), not its arc: the floor the door sweeps is the room's it opens into
    def near(deg, k):  # the openings within 2 px of the point k radii from the hinge at deg
        x, y = np.rint(np.asarray(hinge) + k * width * np.array([np.cos(np.deg2rad(deg)), np.sin(np.deg2rad(deg))]))
        return plan.openings[int(y) - 2:int(y) + 3, int(x) - 2:int(x) + 3].any()

    assert not plain.openings.any() and not (plan.openings & ~plan.inside).any()
    assert near(90, 0.5) and near(0, 0.5) and not near(45, 1.0) and not near(30, 1.0)
    count, parts = cv2.connectedComponents((plan.inside & ~plan.openings).astype(np.uint8), connectivity=8)
    left, right = (parts[int(1.5 / FINE), int(x / FINE)] for x in (1.5, 10.5))
    assert left and right and left != right  # the doorway closed


def test_a_double_doors_two_swings_are_floor(tmp_path):
    """Two leaves of 0.8 m hinged at a 1.6 m doorway's ends in the front wall, their arcs meeting in its middle:
    one piece of hairlines, two swings."""
    img, _, _ = _two_rooms_fine()
    t, y = int(0.15 / FINE), int(5.15 / FINE)
    x0, x1 = int(2 / FINE), int(3.6 / FINE)
    img[y - t:y, x0:x1] = 190                                          # the doorway, to the outside's grey
    plain = read_layout(_write(tmp_path, img, "plain.png"), LayoutOptions(FINE))
    r = (x1 - x0) / 2
    _swing(img, (x0 - 0.5, y - t - 0.5), r, 270, leaf="start")        # up from the left hinge, round to the middle
    _swing(img, (x1 - 0.5, y - t - 0.5), r, 180, leaf="end")          # from the middle round to up from the right
    plan = read_layout(_write(tmp_path, img), LayoutOptions(FINE))
    assert any(n.startswith("1 door swings") for n in plan.notes), plan.notes
    # the plain plan's, but for a few pixels at each of the three places the hairlines touch the walls
    assert (plan.inside != plain.inside).sum() <= 24 and (plan.map.occupied != plain.map.occupied).sum() <= 24


@pytest.mark.parametrize("shape", ["large-arc", "corner", "table", "half-circle"])
def test_hairlines_that_are_no_swing_stay(tmp_path, shape):
    """An arc of 2 m radius (a bay's outline), two hairlines meeting at a right angle (a counter's), a round
    table's hairline circle and a half circle of door radius are not a door's swing: they stay ink."""
    img, _, _ = _two_rooms_fine()
    c = (int(8 / FINE), int(3 / FINE))
    if shape == "large-arc":
        _swing(img, (int(6 / FINE), int(1.3 / FINE)), 2.0 / FINE, 0, leaf=None)
    elif shape == "corner":
        cv2.polylines(img, [np.array([[c[0] - 45, c[1] - 45], [c[0] - 45, c[1] + 0], [c[0] + 0, c[1] + 0]])], False, 0, 1,
                      cv2.LINE_AA)
    elif shape == "table":
        cv2.circle(img, c, int(0.45 / FINE), 0, 1, cv2.LINE_AA)
    else:
        cv2.ellipse(img, c, (int(0.8 / FINE),) * 2, 0, 0, 180, 0, 1, cv2.LINE_AA)
    plan = read_layout(_write(tmp_path, img), LayoutOptions(FINE))
    assert not any("door swings" in n for n in plan.notes), plan.notes


@pytest.mark.parametrize("draw", ["swings", "furniture", "text"])
def test_a_scan_aligns_to_a_plan_drawing_its_doors_or_furniture_as_to_the_plan_without(tmp_path, draw):
    """A generated flat drawn at 0.02 m/px with a swing at each of its doors, two hairline furniture outlines
    in every room, or every room's name and size printed in it (benchmarks/plan_drawings.py, which aligns
    heldout.py's 36 scans of nine floors so): the reader says it took them as floor, and the scan is placed
    within 1 cm of where the plain plan puts it."""
    import importlib.util
    from pathlib import Path

    from meshmap.align import align
    from meshmap.convert import convert
    from meshmap.synth import ScanConfig, apartment_plan, generate_scan

    spec = importlib.util.spec_from_file_location(
        "plan_drawings", Path(__file__).resolve().parents[1] / "benchmarks" / "plan_drawings.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    plan = apartment_plan(1, width=12.0, depth=9.0)
    k = plan.resolution / FINE
    image = bench.finer(np.where(plan.layout_map().free, 255, np.where(plan.walls, 0, 205)).astype(np.uint8), k)
    drawn = image.copy()
    if draw == "swings":
        said = f"{bench.draw_swings(drawn, plan.doors, plan.layout_map().free, k, 0)} door swings"
    elif draw == "text":
        bench.print_names(drawn, plan, k, 0, np.random.default_rng(200))
        said = "pieces of text and symbols"
    else:
        bench.furnish(drawn, plan, k, 0, np.random.default_rng(200))
        said = "outlines standing free"
    plain, drawing = (read_layout(_write(tmp_path, im, f"{n}.png"), LayoutOptions(FINE)) for n, im in
                      (("plain", image), (draw, drawn)))
    assert any(said in n for n in drawing.notes), drawing.notes
    scan = generate_scan(plan, ScanConfig(seed=7, scanned_fraction=(0.5, 0.7)))
    sensor = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    a, b = align(sensor, plain.map), align(sensor, drawing.map)
    assert a.accepted and b.accepted
    ys, xs = np.nonzero(sensor.occupied)
    pts = np.c_[xs, ys][::20].astype(float)
    assert np.median(np.linalg.norm(a.forward(pts) - b.forward(pts), axis=1)) * FINE < 0.01


def test_furniture_outlines_drawn_in_hairlines_are_floor_but_thin_walls_standing_free_stay(tmp_path):
    """A bed, a table over a chair (their lines crossing) and a bathtub drawn in hairlines standing free are
    floor: read as ink they were 14 m of wall no sensor sees. A free-standing partition and an L of them, drawn
    as 3 px lines (as Halmstad E5 draws its walls at 0.02 m/px), enclose nothing and stay walls."""
    img, _, _ = _two_rooms_fine()
    walls = img.copy()
    cv2.line(walls, (int(7 / FINE), int(2 / FINE)), (int(10 / FINE), int(2 / FINE)), 0, 3)   # a partition
    cv2.polylines(walls, [np.array([[int(2 / FINE), int(2 / FINE)], [int(2 / FINE), int(4 / FINE)],
                                    [int(4 / FINE), int(4 / FINE)]])], False, 0, 3)           # an L of them
    plain = read_layout(_write(tmp_path, walls, "plain.png"), LayoutOptions(FINE))
    furnished = walls.copy()
    for (x0, y0), (x1, y1) in (((7.5, 2.6), (9.5, 4.2)), ((2.6, 1.5), (3.8, 2.3)), ((3.5, 2.1), (4.0, 2.6)),
                               ((8.0, 1.4), (9.7, 1.8))):
        cv2.rectangle(furnished, (int(x0 / FINE), int(y0 / FINE)), (int(x1 / FINE), int(y1 / FINE)), 0, 1, cv2.LINE_AA)
    plan = read_layout(_write(tmp_path, furnished), LayoutOptions(FINE))
    assert any(n.startswith("3 outlines standing free") for n in plan.notes), plan.notes
    assert (plan.inside != plain.inside).sum() <= 10 and (plan.map.occupied != plain.map.occupied).sum() <= 10
    assert plain.map.occupied[int(2 / FINE) - 2:int(2 / FINE) + 3, int(8 / FINE)].any()       # the partition stays
    coarse = read_layout(_write(tmp_path, cv2.resize(furnished, None, fx=0.4, fy=0.4, interpolation=cv2.INTER_AREA),
                                "coarse.png"), LayoutOptions(FINE / 0.4))
    assert not any("outlines" in n for n in coarse.notes)             # at 0.05 m/px a wall may be a hairline too


def _printed(img: np.ndarray, texts, height: float, stroke: int) -> np.ndarray:
    """A copy of ``img`` with each text's lines (words, (x, y) m, font) printed ``height`` m high, one below the
    other 1.7 heights apart, in anti-aliased strokes ``stroke`` px wide."""
    out = img.copy()
    for words, (x, y), font in texts:
        for row, line in enumerate(words):
            scale = height / FINE / cv2.getTextSize(line, font, 1.0, 1)[0][1]
            cv2.putText(out, line, (int(x / FINE), int((y + 1.7 * height * row) / FINE)), font, scale, 0, stroke,
                        cv2.LINE_AA)
    return out

def test_text_printed_in_the_rooms_is_floor_but_walls_and_lines_standing_free_stay(tmp_path):
    """Room names and sizes printed in hairlines (anti-aliased, 0.26 m high) are floor: read as ink, their letters
    were walls, and the white between them and their lines narrower than a room, wall too. A partition and an L
    drawn as 3 px lines (Halmstad E5's walls) have a solid core along them, and a straight hairline standing free
    (a glass partition) is no text: they stay walls."""
    img, _, _ = _two_rooms_fine()
    cv2.line(img, (int(7 / FINE), int(2 / FINE)), (int(10 / FINE), int(2 / FINE)), 0, 3)    # a partition
    cv2.polylines(img, [np.array([[int(2 / FINE), int(3.8 / FINE)], [int(2 / FINE), int(4.6 / FINE)],
                                  [int(4 / FINE), int(4.6 / FINE)]])], False, 0, 3)          # an L of them
    cv2.line(img, (int(7 / FINE), int(4.4 / FINE)), (int(9 / FINE), int(4.4 / FINE)), 0, 1, cv2.LINE_AA)  # glass
    plain = read_layout(_write(tmp_path, img, "plain.png"), LayoutOptions(FINE))
    text = _printed(img, ((("LIVING ROOM", "5.00 x 4.00"), (1.6, 2.4), cv2.FONT_HERSHEY_SIMPLEX),
                          (("Bedroom 2", "12.5 m2"), (7.0, 3.0), cv2.FONT_HERSHEY_PLAIN)), height=0.26, stroke=1)
    plan = read_layout(_write(tmp_path, text), LayoutOptions(FINE))
    assert any("pieces of text and symbols" in n for n in plan.notes), plan.notes
    assert (plan.inside != plain.inside).sum() <= 10 and (plan.map.occupied != plain.map.occupied).sum() <= 10
    surface = plain.map.occupied
    assert surface[int(2 / FINE) - 3:int(2 / FINE) + 4, int(8.5 / FINE)].any()          # the partition
    assert surface[int(4.2 / FINE), int(2 / FINE) - 3:int(2 / FINE) + 4].any()          # the L
    assert surface[int(4.4 / FINE) - 2:int(4.4 / FINE) + 3, int(8 / FINE)].any()        # the glass


@pytest.mark.parametrize("gap", [0.2, 0.0], ids=["drafting-gap", "touching-the-facade"])
def test_dimension_chains_round_the_building_are_no_walls(tmp_path, gap):
    """Construction plans dimension each facade with a hairline 1 m off it, extension lines from just off the
    facade (or from the facade itself) and the lengths printed: read as walls, the chains closed off 1 m strips,
    and each strip was inside (here 75 % more floor). Now the plan reads as without them: a closet on the facade
    walled solid, and the windows drawn in hairlines across the facade (one under a strip), stay as they were;
    a building drawn in hairlines encloses its rooms and stays (test_walls_drawn_in_hairlines_...)."""
    room, _, _ = _two_rooms_fine()
    x0, y0, x1, y1 = (int(v / FINE) for v in (1, 1, 11.3, 5.15))
    t = int(0.15 / FINE)
    room[y0:int(2.5 / FINE), int(2.2 / FINE):int(2.2 / FINE) + t // 2] = 0             # a closet 1.2 x 1.5 m, solid
    room[int(2.5 / FINE):int(2.5 / FINE) + t // 2, x0:int(2.2 / FINE)] = 0
    room[int(2.5 / FINE) - int(0.7 / FINE):int(2.5 / FINE), int(2.2 / FINE):int(2.2 / FINE) + t // 2] = 255
    for a, b in ((1.3, 1.9), (3.0, 4.5), (7.0, 9.5)):                                    # windows: three hairlines
        room[y0:y0 + t, int(a / FINE):int(b / FINE)] = 255
        for k in (0, t // 2, t - 1):
            cv2.line(room, (int(a / FINE), y0 + k), (int(b / FINE), y0 + k), 0, 1, cv2.LINE_AA)
    pad = int(2 / FINE)
    img = cv2.copyMakeBorder(np.where(room == 190, 255, room).astype(np.uint8), pad, pad, pad, pad,
                             cv2.BORDER_CONSTANT, value=255)                  # on a white page
    dims = img.copy()
    x0, y0, x1, y1 = (v + pad for v in (x0, y0, x1, y1))
    off, gap, tick = int(1.0 / FINE), int(gap / FINE), int(0.2 / FINE)
    for y, face, out in ((y0 - off, y0, -1), (y1 + off, y1, 1)):
        cv2.line(dims, (x0, y), (x1, y), 0, 1, cv2.LINE_AA)
        for x in (x0, (x0 + x1) // 2, x1):
            cv2.line(dims, (x, face + out * gap), (x, y + out * tick), 0, 1, cv2.LINE_AA)
        cv2.putText(dims, "5.15", ((3 * x0 + x1) // 4, y - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, 0, 1, cv2.LINE_AA)
    for x, face, out in ((x0 - off, x0, -1), (x1 + off, x1, 1)):
        cv2.line(dims, (x, y0), (x, y1), 0, 1, cv2.LINE_AA)
        for y in (y0, y1):
            cv2.line(dims, (face + out * gap, y), (x + out * tick, y), 0, 1, cv2.LINE_AA)
    plain = read_layout(_write(tmp_path, img, "plain.png"), LayoutOptions(FINE))
    plan = read_layout(_write(tmp_path, dims), LayoutOptions(FINE))
    said = "hairlines on the page" if gap else "closed off between the facade"
    assert any(said in n for n in plan.notes), plan.notes
    closet = int(1.8 / FINE) + pad, int(1.6 / FINE) + pad
    assert plain.inside[closet] and abs(plain.inside.sum() * FINE ** 2 - 9.85 * 3.85) < 0.5   # the rooms, as drawn
    lines = np.zeros_like(plan.inside)  # (the windows' hairlines: the chains' own make the threshold lighter)
    lines[y0:y0 + t + 1, x0:x1] = True
    assert ((plan.inside != plain.inside) & ~lines).sum() <= 10
    assert ((plan.map.occupied != plain.map.occupied) & ~lines).sum() <= 10


def test_dashed_lines_standing_free_are_floor_but_a_hairline_wall_with_a_doorway_stays(tmp_path):
    """Plans draw what lies above the cut dashed (upper cabinets, a beam): read as ink, each dash was a wall.
    A partition drawn as one hairline, standing free, broken by a 0.8 m doorway, is two strokes in line too far
    apart for a dashed line's gap: it stays."""
    img, _, _ = _two_rooms_fine()
    partition = img.copy()
    y = int(4.2 / FINE)
    for x0, x1 in ((6.4, 7.4), (8.2, 9.6)):                          # a doorway of 0.8 m between them
        cv2.line(partition, (int(x0 / FINE), y), (int(x1 / FINE), y), 0, 1, cv2.LINE_AA)
    plain = read_layout(_write(tmp_path, partition, "plain.png"), LayoutOptions(FINE))
    dashed = partition.copy()

    def dashes(p0, p1, dash=0.45, gap=0.15):
        p0, p1 = np.asarray(p0, float) / FINE, np.asarray(p1, float) / FINE
        length = np.linalg.norm(p1 - p0)
        u = (p1 - p0) / length
        for t in np.arange(0.0, length, (dash + gap) / FINE):
            a, b = p0 + u * t, p0 + u * min(t + dash / FINE, length)
            cv2.line(dashed, tuple(np.rint(a * 16).astype(int)), tuple(np.rint(b * 16).astype(int)), 0, 1, cv2.LINE_AA,
                     shift=4)
    for a, b in (((2.0, 2.0), (4.5, 2.0)), ((4.5, 2.0), (4.5, 2.7)), ((4.5, 2.7), (2.0, 2.7)), ((2.0, 2.7), (2.0, 2.0))):
        dashes(a, b)                                                  # upper cabinets, 2.5 x 0.7 m
    dashes((6.5, 1.8), (10.5, 2.6))                                  # a beam overhead, at a slant
    plan = read_layout(_write(tmp_path, dashed), LayoutOptions(FINE))
    assert any("dashes of dashed lines" in n for n in plan.notes), plan.notes
    assert (plan.inside != plain.inside).sum() <= 10 and (plan.map.occupied != plain.map.occupied).sum() <= 10
    assert plain.map.occupied[y - 2:y + 3, int(7 / FINE)].any() and plain.map.occupied[y - 2:y + 3, int(9 / FINE)].any()


def test_bold_text_is_floor_but_solid_pillars_and_stubs_standing_free_stay(tmp_path):
    """Room names and sizes printed bold (3 px strokes, 0.3 m high, letters touching) are floor: each word is a
    solid piece holding its letters' counters, and the letters beside it too small to hold two (R, 1, 9) go with
    it. Read as ink they were walls, and a one-room scan of a symmetric floor was accepted 17.7 m off
    (plan_drawings.py --draw bold-text). So is a number on a line of its own whose pieces hold a counter each
    (3.30 x 4.50, the 4 filled): the line holds two. A square pillar, a wall stub and an L drawn solid, standing
    free, hold no holes and stay walls; so does a column drawn as a box with its diagonals, whose four holes are
    as small as counters, because it is square."""
    img, _, _ = _two_rooms_fine()
    cv2.rectangle(img, (int(7 / FINE), int(2 / FINE)), (int(7.3 / FINE), int(2.3 / FINE)), 0, -1)          # a pillar
    x0, y0, x1, y1 = (int(v / FINE) for v in (4.4, 2.0, 4.7, 2.3))                                      # a column
    cv2.rectangle(img, (x0, y0), (x1, y1), 0, 3)
    cv2.line(img, (x0, y0), (x1, y1), 0, 3, cv2.LINE_AA)
    cv2.line(img, (x0, y1), (x1, y0), 0, 3, cv2.LINE_AA)
    cv2.line(img, (int(8.5 / FINE), int(2 / FINE)), (int(9.3 / FINE), int(2 / FINE)), 0, 6)               # a stub
    cv2.polylines(img, [np.array([[int(2 / FINE), int(3.8 / FINE)], [int(2 / FINE), int(4.6 / FINE)],
                                  [int(2.6 / FINE), int(4.6 / FINE)]])], False, 0, 5)                     # an L
    plain = read_layout(_write(tmp_path, img, "plain.png"), LayoutOptions(FINE))
    text = _printed(img, ((("ROOM 8", "7.45 x 6.40"), (1.6, 2.4), cv2.FONT_HERSHEY_DUPLEX),
                          (("BEDROOM", "11.00 x 9.00"), (6.6, 3.4), cv2.FONT_HERSHEY_SIMPLEX),
                          (("3.30 x 4.50",), (3.3, 4.3), cv2.FONT_HERSHEY_DUPLEX)), height=0.3, stroke=3)
    plan = read_layout(_write(tmp_path, text), LayoutOptions(FINE))
    assert any("pieces of text and symbols" in n for n in plan.notes), plan.notes
    assert (plan.inside != plain.inside).sum() <= 10 and (plan.map.occupied != plain.map.occupied).sum() <= 10
    surface = plain.map.occupied
    assert surface[int(2.15 / FINE), int(7 / FINE) - 2:int(7 / FINE) + 3].any()          # the pillar
    assert surface[int(2 / FINE) - 5:int(2 / FINE) + 6, int(9 / FINE)].any()             # the stub
    assert surface[int(4.2 / FINE), int(2 / FINE) - 4:int(2 / FINE) + 5].any()           # the L
    assert surface[int(2.15 / FINE), int(4.4 / FINE) - 2:int(4.4 / FINE) + 3].any()      # the column

def test_bold_text_is_floor_in_plans_too_coarse_to_tell_a_hairline(tmp_path):
    """At 0.03 m/px a table's outline and a wall are drawn alike, and no hairline rule applies; bold text still holds
    its letters' counters, and most of it is floor (read as ink it was 2300 px of inside lost, a one-room scan of
    a symmetric floor accepted 17.7 m off); a pillar drawn solid stays."""
    img, _, _ = _two_rooms_fine()
    cv2.rectangle(img, (int(7 / FINE), int(2 / FINE)), (int(7.3 / FINE), int(2.3 / FINE)), 0, -1)          # a pillar
    text = _printed(img, ((("ROOM 8", "7.45 x 6.40"), (1.6, 2.4), cv2.FONT_HERSHEY_DUPLEX),
                          (("BEDROOM", "11.00 x 9.00"), (6.6, 3.4), cv2.FONT_HERSHEY_SIMPLEX)), height=0.3, stroke=3)
    coarse, k = 0.03, FINE / 0.03
    plain, plan = (read_layout(_write(tmp_path, cv2.resize(im, None, fx=k, fy=k, interpolation=cv2.INTER_AREA), name),
                               LayoutOptions(coarse)) for im, name in ((img, "plain.png"), (text, "text.png")))
    assert any("pieces of text and symbols standing free (bold)" in n for n in plan.notes), plan.notes
    lost = (plain.inside & ~plan.inside).sum()
    assert lost < 0.25 * 2300, lost
    assert plan.map.occupied[int(2.15 / coarse), int(7 / coarse) - 2:int(7 / coarse) + 3].any()  # the pillar

def test_floors_hatched_in_hairlines_are_floor(tmp_path):
    """A bathroom's tiles (0.4 m) and a room's boards (0.2 m) drawn wall to wall: read as ink, each room was wall
    mass and slivers of cavity, all of it lost. Now they are floor, but for a pixel or two where a line runs
    along a wall. (Walls drawn as two hairlines close into bands as narrow as they are, and stay:
    test_walls_drawn_in_hairlines_are_no_furniture.)"""
    img, _, _ = _two_rooms_fine()
    plain = read_layout(_write(tmp_path, img, "plain.png"), LayoutOptions(FINE))
    hatched = img.copy()
    t = int(0.15 / FINE)
    x0, y0, x1, y1 = (int(v / FINE) for v in (1, 1, 11.3, 5.15))
    xm = (x0 + x1) // 2
    for x in range(x0 + t + 10, xm - t // 2, int(0.4 / FINE)):                                      # tiles, left
        cv2.line(hatched, (x, y0 + t), (x, y1 - t - 1), 0, 1, cv2.LINE_AA)
    for y in range(y0 + t + 10, y1 - t, int(0.4 / FINE)):
        cv2.line(hatched, (x0 + t, y), (xm - t // 2 - 1, y), 0, 1, cv2.LINE_AA)
    for y in range(y0 + t + 5, y1 - t, int(0.2 / FINE)):                                           # boards, right
        cv2.line(hatched, (xm + t - t // 2, y), (x1 - t - 1, y), 0, 1, cv2.LINE_AA)
    plan = read_layout(_write(tmp_path, hatched), LayoutOptions(FINE))
    assert any("hatched in hairlines" in n for n in plan.notes), plan.notes
    assert (plain.inside & ~plan.inside).sum() <= 0.03 * plain.inside.sum()
    assert not (plan.inside & ~plain.inside).any()


def test_furniture_outlines_against_the_walls_are_floor_but_partitions_stay(tmp_path):
    """A bed's outline with its head on a wall and a sofa's along another: what they close off is their
    footprint (under 4 m^2, wider than a wall's cavity) and they are floor. A hairline across a room closes off
    more than a footprint either side, and a closet's partition drawn as a solid 3 px line (a wall drawn thin, as
    Halmstad E5 draws them) has a solid core: both stay walls."""
    img, _, _ = _two_rooms_fine()
    t = int(0.15 / FINE)
    x_in, y_in = int(1 / FINE) + t, int(1 / FINE) + t                  # the left room's inner corner
    cv2.rectangle(img, (x_in - 1, int(2.0 / FINE)), (x_in + int(2.0 / FINE), int(3.6 / FINE)), 0, 1, cv2.LINE_AA)
    xr = int(6.3 / FINE)                                               # the right room: a sofa on its top wall
    cv2.rectangle(img, (xr, y_in - 1), (xr + int(2.2 / FINE), y_in + int(0.9 / FINE)), 0, 1, cv2.LINE_AA)
    cv2.line(img, (int(9.0 / FINE), y_in), (int(9.0 / FINE), int(5.15 / FINE) - t), 0, 1, cv2.LINE_AA)  # across
    x_c = int(5.0 / FINE)                                              # a closet in the left room's corner
    cv2.line(img, (x_c, int(5.15 / FINE) - t), (x_c, int(4.1 / FINE)), 0, 3)
    cv2.line(img, (x_c, int(4.1 / FINE)), (int(6.15 / FINE) - t // 2, int(4.1 / FINE)), 0, 3)
    plan = read_layout(_write(tmp_path, img), LayoutOptions(FINE))
    assert any("hairline pieces against the walls" in n for n in plan.notes), plan.notes
    surface = plan.map.occupied
    assert not surface[int(2.8 / FINE), x_in + int(2.0 / FINE) - 2:x_in + int(2.0 / FINE) + 3].any()  # the bed's foot
    assert not surface[y_in + int(0.9 / FINE) - 2:y_in + int(0.9 / FINE) + 3, xr + int(1.1 / FINE)].any()  # sofa
    assert surface[int(3 / FINE), int(9.0 / FINE) - 2:int(9.0 / FINE) + 3].any()                    # the hairline across
    assert surface[int(4.6 / FINE), x_c - 3:x_c + 4].any()                                          # the closet


@pytest.mark.parametrize("drawn", ["pairs", "single"])
def test_walls_drawn_in_hairlines_are_no_furniture(tmp_path, drawn):
    """A plan whose walls are drawn in hairlines, as pairs of them with white between (an unfilled CAD export)
    or one each (a sketch), at 0.02 m/px: the whole building is one piece of hairlines enclosing its rooms, and
    was taken for a furniture outline (the plan then had no inside); it reads as the walls' plan does."""
    from meshmap.synth import apartment_plan

    plan = apartment_plan(1, width=12.0, depth=9.0)
    k = plan.resolution / FINE
    walls = cv2.resize(plan.walls.view(np.uint8), None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST).view(bool)
    lines = walls & ~(cv2.erode(walls.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool) if drawn == "pairs" else
                      cv2.dilate((~walls).view(np.uint8), np.ones((5, 5), np.uint8)).view(bool))
    if drawn == "single":
        lines = walls & ~lines
    img = cv2.GaussianBlur(np.where(lines, 0, 255).astype(np.uint8), (3, 3), 0.6)
    layout = read_layout(_write(tmp_path, img), LayoutOptions(FINE))
    floor = plan.layout_map().free.sum() * plan.resolution ** 2
    assert abs(layout.inside.sum() * FINE ** 2 - floor) < 0.1 * floor
    assert not any("hairline" in n or "swings" in n for n in layout.notes), layout.notes
