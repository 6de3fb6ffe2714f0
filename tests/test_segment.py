"""Room segmentation (Bormann et al., ICRA 2016), room names and the ``meshmap segment`` command."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from meshmap import OccupancyMap
from meshmap.cli import main
from meshmap.errors import MeshmapError
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN
from meshmap.layouts.svg import parse_transform
from meshmap.transfer.names import name_rooms, parse_names, read_names, svg_labels
from meshmap.transfer.rooms import load_rooms_image, room_table
from meshmap.transfer.segment import SegmentConfig, segment_rooms

RES = 0.05  # m per cell

# Synthetic floor (metres, x right, y down): rooms as rectangles; the L-shaped room is the union
# of two rectangles. Doors are gaps of 0.9 m in the walls.
ROOMS = {
    "office_a": [(1, 1, 5, 5)],
    "office_b": [(5, 1, 9, 5)],
    "office_c": [(9, 1, 13, 5)],
    "meeting": [(13, 1, 23, 5)],
    "corridor": [(1, 5, 23, 7)],
    "l_room": [(1, 7, 4.5, 14), (4.5, 10.5, 8, 14)],
    "store": [(4.5, 7, 8, 10.5)],
    "lab": [(8, 7, 13, 14)],
    "west": [(13, 7, 18, 14)],
    "east": [(18, 7, 23, 14)],
}
# (x0, y0, x1, y1) door openings, each cutting one wall.
DOORS = [(2, 5, 2.9, 5), (6, 5, 6.9, 5), (10, 5, 10.9, 5), (17, 5, 17.9, 5),
         (2, 7, 2.9, 7), (5.5, 7, 6.4, 7), (10, 7, 10.9, 7), (15, 7, 15.9, 7), (20, 7, 20.9, 7),
         (18, 10, 18, 10.9)]
WALL = 0.15  # m


def px(m: float) -> int:
    return int(round(m / RES))


def synthetic_layout(doors: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """A 25 x 15 m floor: (grid 0/254/205, ground-truth room ids 1..10, 0 on walls and outside)."""
    h, w = px(15), px(24)
    grid = np.full((h, w), UNKNOWN, np.uint8)
    grid[px(1):px(14), px(1):px(23)] = FREE
    t = px(WALL) // 2                                          # walls 2 t + 1 cells thick
    for rects in ROOMS.values():
        for x0, y0, x1, y1 in rects:
            for a, b, c, d in [(x0, y0, x1, y0), (x0, y1, x1, y1), (x0, y0, x0, y1), (x1, y0, x1, y1)]:
                grid[px(b) - t:px(d) + t + 1, px(a) - t:px(c) + t + 1] = OCCUPIED
    # The L-shaped room's two rectangles share the wall x = 4.5, 10.5 < y < 14: reopen it.
    grid[px(10.5) + t + 1:px(14) - t, px(4.5) - t:px(4.5) + t + 1] = FREE
    closed = grid.copy()
    if doors:
        for x0, y0, x1, y1 in DOORS:
            grid[px(y0) - t:px(y1) + t + 1, px(x0) - t:px(x1) + t + 1] = FREE
    # Ground truth: the free components with every door closed, numbered in ROOMS order.
    _, comp = cv2.connectedComponents((closed == FREE).view(np.uint8), connectivity=4)
    truth = np.zeros((h, w), np.uint16)
    for i, rects in enumerate(ROOMS.values(), 1):
        x0, y0, x1, y1 = rects[0]
        truth[comp == comp[px((y0 + y1) / 2), px((x0 + x1) / 2)]] = i
    return grid, truth


def match_scores(truth: np.ndarray, pred: np.ndarray) -> dict[int, tuple[float, float]]:
    """Per true room: (precision, recall) of the predicted label overlapping it most."""
    out = {}
    for room in np.unique(truth[truth > 0]):
        mine = truth == room
        ids, counts = np.unique(pred[mine & (pred > 0)], return_counts=True)
        if len(ids) == 0:
            out[int(room)] = (0.0, 0.0)
            continue
        best = ids[np.argmax(counts)]
        overlap = counts.max()
        scored = pred == best
        out[int(room)] = (overlap / np.count_nonzero(scored & (truth > 0)), overlap / np.count_nonzero(mine))
    return out


@pytest.fixture(scope="module")
def layout():
    return synthetic_layout()


@pytest.mark.parametrize("method", ["morphological", "distance"])
def test_segmentation_recovers_every_room_of_a_synthetic_floor(layout, method):
    grid, truth = layout
    labels = segment_rooms(grid == FREE, RES, SegmentConfig(method))
    assert labels.dtype == np.uint16
    assert not labels[grid != FREE].any()
    scores = match_scores(truth, labels)
    assert len(scores) == len(ROOMS)
    for room, (precision, recall) in scores.items():
        assert precision >= 0.9 and recall >= 0.9, (list(ROOMS)[room - 1], precision, recall)


def test_segmentation_separates_l_shaped_room_from_its_neighbour_store(layout):
    grid, truth = layout
    labels = segment_rooms(grid == FREE, RES)
    l_room, store = list(ROOMS).index("l_room") + 1, list(ROOMS).index("store") + 1
    l_ids = np.unique(labels[truth == l_room])
    assert len(l_ids) == 1                                   # one room, both arms
    assert labels[truth == store].max() != l_ids[0]


def test_area_bounds_are_metres_not_cells(layout):
    grid, _ = layout
    # Stating twice the resolution makes every cell 4x the area: bounds 4x as large give the same rooms.
    fine = segment_rooms(grid == FREE, RES)
    coarse = segment_rooms(grid == FREE, 2 * RES, SegmentConfig(min_area=4 * 0.8, max_area=4 * 30.0))
    other = segment_rooms(grid == FREE, 2 * RES)
    assert np.array_equal(fine, coarse)
    assert not np.array_equal(fine, other)


def test_empty_map_has_no_rooms():
    assert segment_rooms(np.zeros((20, 20), bool), RES).max() == 0


# ------------------------------------------------------------------------------ names
def test_point_in_a_room_names_it_and_point_in_a_wall_warns(layout):
    grid, truth = layout
    labels = segment_rooms(grid == FREE, RES)
    kitchen = (px(3), px(3))                                  # inside office_a
    wall = (px(5), px(3))                                     # on the wall between office_a and office_b
    names, warnings = name_rooms(labels, {"Kitchen": kitchen, "Nowhere": wall})
    assert names == {int(labels[kitchen[1], kitchen[0]]): "Kitchen"}
    assert len(warnings) == 1 and "Nowhere" in warnings[0]


def test_names_in_metres_use_origin_and_resolution():
    m = OccupancyMap(np.full((100, 200), FREE, np.uint8), 0.05, origin=(-2.0, 1.0, 0.0))
    pts = parse_names({"A": [10, 20], "B": {"xy": [-2.0 + 10.5 * 0.05, 1.0 + (100 - 0.5 - 89) * 0.05], "units": "m"}},
                      m.world_to_pixel)
    assert pts["A"] == (10.0, 20.0)
    assert np.allclose(pts["B"], (10.0, 89.0))


def test_bad_names_entry_is_a_one_line_error(tmp_path):
    from meshmap.errors import MeshmapError

    with pytest.raises(MeshmapError, match="Kitchen"):
        parse_names({"Kitchen": "over there"})


def test_svg_text_labels_follow_translate_and_matrix_transforms():
    svg = """<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100" viewBox="0 0 400 200">
      <g transform="translate(10, 20)">
        <text x="30" y="40">Kitchen</text>
        <text transform="matrix(1 0 0 1 100 0)"><tspan x="5" y="6">Living room</tspan></text>
      </g>
      <text x="0" y="0" transform="rotate(90)">Hall</text>
      <text transform="translate(40 60)">Bath</text>
    </svg>"""
    pts = svg_labels(svg, shape=(100, 200))                   # viewBox scale 0.5
    assert np.allclose(pts["Kitchen"], (20 - 0.5, 30 - 0.5))
    assert np.allclose(pts["Living room"], (57.5 - 0.5, 13 - 0.5))
    assert np.allclose(pts["Hall"], (-0.5, -0.5))
    assert np.allclose(pts["Bath"], (20 - 0.5, 30 - 0.5))     # no x, y: SVG's default 0, 0
    assert np.allclose(parse_transform("translate(3) scale(2)") @ [1, 1, 1], [5, 2, 1])
    assert np.allclose(parse_transform("skewX(45)") @ [0, 2, 1], [2, 2, 1])


@pytest.mark.parametrize("flip_y", [False, True])
def test_svg_text_labels_land_on_what_the_rasteriser_drew(tmp_path, flip_y):
    # 2000.02 x 400.02 units at 0.5 px per unit: 1001 x 201 px, rounded up, so the raster's
    # shape over the viewBox is not the rasteriser's scale (a label near the right edge is ~1 px off).
    from meshmap.layouts.svg import rasterise_svg

    svg = tmp_path / "plan.svg"
    svg.write_text("""<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 2000.02 400.02">
      <rect x="1980" y="100" width="16" height="16" fill="black"/>
      <text x="1988" y="108">Pillar</text>
    </svg>""")
    occ = rasterise_svg(svg, 0.04, unit=0.02, flip_y=flip_y)
    assert occ.shape == (201, 1001)
    rows, cols = np.nonzero(occ.occupied)
    drawn = (cols.mean(), rows.mean())                        # the pillar's centre, pixels (x, y)
    label = read_names(svg, occ.shape, resolution=0.04, svg_unit=0.02, svg_flip_y=flip_y)["Pillar"]
    assert np.hypot(label[0] - drawn[0], label[1] - drawn[1]) <= 0.3


# ------------------------------------------------------------------------------ label images
def test_user_palette_image_keeps_its_ids(tmp_path):
    from PIL import Image

    ids = np.zeros((30, 40), np.uint8)
    ids[5:15, 5:20], ids[18:28, 22:38] = 7, 3
    im = Image.fromarray(ids, mode="P")
    im.putpalette([0, 0, 0] + [255, 0, 0] * 3 + [0, 255, 0] * 4 + [0, 0, 255] * 248)
    im.save(tmp_path / "pal.png")
    labels = load_rooms_image(tmp_path / "pal.png", shape=(30, 40))
    assert labels.dtype == np.uint16 and set(np.unique(labels)) == {0, 3, 7}


def test_room_table_reports_area_centroid_and_colour():
    labels = np.zeros((10, 10), np.uint16)
    labels[2:4, 2:6] = 5
    (room,) = room_table(labels, 0.5, {5: "Hall"})
    assert room["id"] == 5 and room["name"] == "Hall" and room["area_m2"] == 2.0
    assert room["centroid"] == [3.5, 2.5] and len(room["colour"]) == 3


# ------------------------------------------------------------------------------ command line
def _write_layout(tmp_path, grid):
    path = tmp_path / "layout.png"
    cv2.imwrite(str(path), grid)
    return path


def test_segment_command_writes_labels_table_and_preview(tmp_path, layout):
    grid, _ = layout
    src = _write_layout(tmp_path, grid)
    (tmp_path / "names.json").write_text(json.dumps({"Office A": [px(3), px(3)],
                                                     "Lab": {"xy": [10.5, 15 - 10.5], "units": "m"}}))
    out = tmp_path / "out" / "rooms.png"
    assert main(["segment", str(src), "--resolution", str(RES), "--names", str(tmp_path / "names.json"),
                 "-o", str(out)]) == 0
    labels = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert labels.dtype == np.uint16 and labels.max() == len(ROOMS)
    table = json.loads((tmp_path / "out" / "rooms.json").read_text())["rooms"]
    assert {r["name"] for r in table} == {"Office A", "Lab", None}
    assert (tmp_path / "out" / "rooms_preview.png").is_file()


def test_segment_command_keeps_a_users_own_room_ids(tmp_path, layout):
    grid, truth = layout
    src = _write_layout(tmp_path, grid)
    cv2.imwrite(str(tmp_path / "mine.png"), (truth * 10).astype(np.uint16))
    out = tmp_path / "rooms.png"
    assert main(["segment", str(src), "--resolution", str(RES), "--labels", str(tmp_path / "mine.png"),
                 "-o", str(out)]) == 0
    assert set(np.unique(cv2.imread(str(out), cv2.IMREAD_UNCHANGED))) == set(np.unique(truth * 10))


@pytest.mark.parametrize("case", ["missing_map", "no_resolution", "bad_names", "wrong_size_labels", "bad_bounds"])
def test_segment_command_bad_input_fails_and_leaves_nothing(tmp_path, layout, capsys, case):
    grid, _ = layout
    src = _write_layout(tmp_path, grid)
    args = ["segment", str(src), "--resolution", str(RES)]
    if case == "missing_map":
        args[1] = str(tmp_path / "nope.png")
    elif case == "no_resolution":
        args = args[:2]
    elif case == "bad_names":
        (tmp_path / "names.json").write_text("{not json")
        args += ["--names", str(tmp_path / "names.json")]
    elif case == "wrong_size_labels":
        cv2.imwrite(str(tmp_path / "mine.png"), np.ones((10, 10), np.uint16))
        args += ["--labels", str(tmp_path / "mine.png")]
    else:
        args += ["--min-area", "5", "--max-area", "2"]
    before = set(tmp_path.rglob("*"))
    out = tmp_path / "out" / "rooms.png"
    assert main(args + ["-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("meshmap segment: error:") and "\n" not in err
    assert set(tmp_path.rglob("*")) - before <= {tmp_path / "out"}
    assert not out.exists()


def test_segment_command_warns_about_a_name_in_a_wall(tmp_path, layout, capsys):
    grid, _ = layout
    src = _write_layout(tmp_path, grid)
    (tmp_path / "names.json").write_text(json.dumps({"Wall": [px(5), px(3)]}))
    assert main(["segment", str(src), "--resolution", str(RES), "--names", str(tmp_path / "names.json"),
                 "-o", str(tmp_path / "rooms.png")]) == 0
    assert "warning" in capsys.readouterr().err and (tmp_path / "rooms.png").is_file()


def test_segment_command_names_rooms_of_an_svg_layout_from_its_text_labels(tmp_path):
    # Two 6 x 5 m rooms side by side (1 unit = 0.02 m), a 0.8 m door between them.
    svg = """<svg xmlns="http://www.w3.org/2000/svg" width="700" height="350" viewBox="0 0 700 350">
      <g fill="none" stroke="#000" stroke-width="6">
        <rect x="25" y="25" width="600" height="250"/>
        <path d="M 325 25 V 130 M 325 170 V 275"/>
      </g>
      <g transform="translate(150 150)"><text x="0" y="0">Kitchen</text></g>
      <text transform="matrix(1 0 0 1 450 150)">Bedroom</text>
    </svg>"""
    (tmp_path / "flat.svg").write_text(svg)
    out = tmp_path / "rooms.png"
    assert main(["segment", str(tmp_path / "flat.svg"), "-o", str(out)]) == 0
    labels = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    table = json.loads((tmp_path / "rooms.json").read_text())["rooms"]
    named = {r["name"]: r["id"] for r in table if r["name"]}
    assert set(named) == {"Kitchen", "Bedroom"} and len(table) == 2
    assert labels[150, 150] == named["Kitchen"] and labels[150, 450] == named["Bedroom"]
    assert labels[5, 5] == 0 and labels[300, 680] == 0                 # the page around the flat


def test_preview_names_an_l_shaped_room_inside_it():
    """An L's centroid lies outside it; its number is written on the room, not on the block it wraps."""
    from meshmap.transfer.rooms import preview, room_table

    labels = np.zeros((100, 100), np.uint16)
    labels[5:95, 5:25] = 1
    labels[75:95, 5:95] = 1
    labels[10:70, 30:95] = 2
    picture = preview(labels, table=room_table(labels, 0.05))
    centroid = room_table(labels, 0.05)[0]["centroid"]
    assert labels[int(centroid[1]), int(centroid[0])] != 1  # the case tested
    dark = (picture.sum(axis=2) < 100) & (labels == 0)
    assert not dark.any()  # no text on the gap between the rooms
    assert ((picture.sum(axis=2) < 100) & (labels == 1)).any()


def test_an_occupancy_map_given_as_rooms_is_refused(tmp_path):
    """label/transfer --rooms layout.png made one room '254' of the whole inside and one '205' of the outside."""
    grid = np.full((30, 40), UNKNOWN, np.uint8)
    grid[5:25, 5:35] = FREE
    grid[5, 5:35] = OCCUPIED
    cv2.imwrite(str(tmp_path / "layout.png"), grid)
    with pytest.raises(MeshmapError, match=r"layout\.png.*looks like an occupancy map"):
        load_rooms_image(tmp_path / "layout.png", shape=(30, 40))
    rooms = np.zeros((30, 40), np.uint16)
    rooms[5:25, 5:20], rooms[5:25, 20:35] = 205, 254  # ids a user chose are kept
    rooms[6, 6] = 3
    cv2.imwrite(str(tmp_path / "rooms.png"), rooms)
    assert set(np.unique(load_rooms_image(tmp_path / "rooms.png"))) == {0, 3, 205, 254}


def test_a_segmentation_without_rooms_is_an_error(tmp_path, capsys):
    """--min-area 500 on a flat wrote '0 rooms' and exit 0; an all-zero --rooms image likewise."""
    grid = np.full((60, 80), UNKNOWN, np.uint8)
    grid[10:50, 10:70] = FREE
    grid[[10, 49], 10:70] = OCCUPIED
    grid[10:50, [10, 69]] = OCCUPIED
    cv2.imwrite(str(tmp_path / "plan.png"), grid)
    args = ["segment", str(tmp_path / "plan.png"), "--resolution", "0.05", "--layout-reading", "ros"]
    assert main([*args, "-o", str(tmp_path / "ok.png")]) == 0
    capsys.readouterr()
    assert main([*args, "-o", str(tmp_path / "none.png"), "--min-area", "500", "--max-area", "1000"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "plan.png" in err and "no rooms" in err
    assert not list(tmp_path.glob("none*"))
    cv2.imwrite(str(tmp_path / "zeros.png"), np.zeros((60, 80), np.uint16))
    with pytest.raises(MeshmapError, match=r"zeros\.png.*no room"):
        load_rooms_image(tmp_path / "zeros.png")
