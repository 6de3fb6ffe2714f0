"""``--room NAME``: the room a user names as where the scan was made, and the rooms an answer's placements land in
(generated floors with exact truth)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import trimesh
from scipy import ndimage

from meshmap.cli import main
from meshmap.errors import MeshmapError
from meshmap.align import AlignConfig, align
from meshmap.align.hints import Hints
from meshmap.align.similarity import Similarity
from meshmap.occupancy import OccupancyMap
from meshmap.synth import ScanConfig, generate_scan, office_plan
from meshmap.synth.plans import pentagon_plan, row_office_plan
from meshmap.transfer.room_hint import SLACK, RoomIndex
from test_align_synthetic import scan
from test_align_trust import one_office, rms_error, true_centre
from test_label import vertex_accuracy


def index_of(labels: np.ndarray) -> RoomIndex:
    return RoomIndex(labels, {1: "Salle TP", 2: "Salle TP", 3: "Cuisine", 4: "office 10", 5: "office 2"},
                     {1: "C012", 2: "C014", 3: "C001", 6: "101"})


def test_a_room_is_found_by_its_name_its_number_or_both_in_any_case_and_spacing():
    rooms = index_of(np.zeros((4, 4), np.uint16))
    assert rooms.find("cuisine") == rooms.find("C001") == rooms.find("  c001   CUISINE ") == rooms.find("Cuisine C001") == 3
    assert rooms.find("c014") == 2 and rooms.title(2) == "C014 Salle TP" and rooms.title(5) == "office 2"
    assert rooms.find("Room 101") == rooms.find("Nr. 101") == 6  # as a number is printed on a plan
    assert rooms.find("C012 Salle TP 71.25 m²") == 1  # as the school's labels print it
    german = RoomIndex(np.zeros((4, 4), np.uint16), {1: "Küche", 2: "Flur"}, {})
    assert german.find("KU\u0308CHE") == 1  # decomposed, as some CAD tools write it


def test_a_name_of_no_room_or_of_several_is_a_one_line_error_saying_which_rooms_there_are():
    rooms = index_of(np.zeros((4, 4), np.uint16))
    with pytest.raises(MeshmapError, match="names 2 rooms of the layout \\(C012 Salle TP, C014 Salle TP\\): give its number"):
        rooms.find("salle tp", "plan.dxf")
    with pytest.raises(MeshmapError) as no_room:
        rooms.find("Kitchen", "plan.dxf")
    text = str(no_room.value)
    assert text.startswith("plan.dxf: --room 'Kitchen' names no room") and "\n" not in text
    assert text.index("office 2") < text.index("office 10")  # in the order a reader counts
    with pytest.raises(MeshmapError, match="names no rooms .*--names"):
        RoomIndex(np.zeros((4, 4), np.uint16), {}, {}).find("Kitchen")
    with pytest.raises(MeshmapError, match="--room is empty"):  # not the one room without a number
        RoomIndex(np.zeros((4, 4), np.uint16), {1: "Kitchen"}, {}).find("  ")
    with pytest.raises(MeshmapError, match="names 2 rooms .*\\(Bad, Bad\\), which the plan does not tell apart: give --near"):
        RoomIndex(np.zeros((4, 4), np.uint16), {1: "Bad", 2: "Bad"}, {}).find("bad")


def test_the_hint_of_a_named_room_is_its_floor_and_half_a_metre_beyond():
    plan = row_office_plan(offices=4)
    layout = plan.layout_map()
    rooms = RoomIndex(plan.rooms, dict(plan.names), {})
    office = plan.rooms == next(k for k, name in plan.names.items() if name == "office 3")
    region = rooms.region(rooms.find("Office 3"), layout)
    assert region[office].all() and rooms.at(layout, *layout.pixel_to_world(np.argwhere(office).mean(0)[::-1])) == "office 3"
    beyond = ndimage.distance_transform_edt(~office)[region] * layout.resolution  # how far outside the room
    assert beyond.max() == pytest.approx(SLACK, abs=layout.resolution)
    # a point on its wall or in its doorway is in it, as --room of its name takes a scan's middle there
    rows, cols = np.nonzero(region & (plan.rooms == 0))
    names = {rooms.at(layout, *layout.pixel_to_world(np.array([c, r], float))) for r, c in zip(rows, cols)}
    assert "office 3" in names and None not in names
    assert rooms.at(layout, -5.0, -5.0) is None  # off the plan


@pytest.mark.parametrize("plan", [office_plan(8), row_office_plan(offices=8)], ids=["office", "rows"])
@pytest.mark.parametrize("end", [(0.0, 0.35), (0.65, 1.0)])
def test_a_scan_of_one_end_of_a_corridor_is_placed_in_it_when_the_corridor_is_named(plan, end):
    """--room is where the scan's middle lands, not a point it covers: told "corridor", a scan of one end of
    it is placed there (as --near at the corridor's middle, which the scan does not cover, it was placed
    14-16 m off, and accepted there)."""
    layout = plan.layout_map()
    rooms = RoomIndex(plan.rooms, dict(plan.names), {})
    corridor = plan.rooms == rooms.find("corridor")
    cols = np.nonzero(corridor)[1]
    lo, hi = np.quantile(cols, end)
    part = corridor & (np.arange(corridor.shape[1]) >= lo) & (np.arange(corridor.shape[1]) <= hi)
    beside = cv2.dilate(part.astype(np.uint8), np.ones((7, 7), np.uint8)).view(bool)
    s = scan(OccupancyMap.from_masks(layout.occupied & beside, part, layout.resolution), 30.0, 1.0, seed=3)
    a = align(s.sensor, layout, AlignConfig(nonrigid=False),
              Hints.from_user(layout, within=rooms.region(rooms.find("Corridor"), layout)))
    listed = [a.forward] if a.status == "accepted" else [Similarity(np.asarray(p["similarity"])) for p in a.alternatives]
    assert a.status != "rejected" and min(rms_error(m, s) for m in listed) < 0.15
    if a.status == "accepted":
        assert rms_error(a.forward, s) < 0.15


@pytest.mark.parametrize("scanned, told", [("office 1", "meeting room"), ("office 1", "office 9"),
                                           ("office 5", "corridor")])
def test_a_scan_told_the_wrong_room_is_not_accepted_and_lists_only_places_in_the_room_told(scanned, told):
    """--room keeps placements whose middle lands in the room told: a scan of another room fits there at best
    shrunk or stretched, and is refused or listed there, never accepted (a hint's lower bar applies only to
    placements in it: were none kept in it, those outside would be judged without it)."""
    plan = office_plan(8)
    layout = plan.layout_map()
    rooms = RoomIndex(plan.rooms, dict(plan.names), {})
    room = plan.rooms == rooms.find(scanned)
    beside = cv2.dilate(room.astype(np.uint8), np.ones((7, 7), np.uint8)).view(bool)
    s = scan(OccupancyMap.from_masks(layout.occupied & beside, room, layout.resolution), 30.0, 1.0, seed=3)
    region = rooms.region(rooms.find(told), layout)
    a = align(s.sensor, layout, AlignConfig(nonrigid=False), Hints.from_user(layout, within=region))
    assert a.status != "accepted"
    for p in a.alternatives:
        col, row = np.rint(layout.world_to_pixel(np.array([p["x"], p["y"]]))).astype(int)
        assert region[row, col]


def test_room_chooses_among_identical_offices_the_one_named_and_the_list_says_which_room_each_placement_is(
        tmp_path, capsys):
    """One office of a row of identical ones is ambiguous, its placements listed with the offices they land in
    (its own among them); --room with the office's name (as NAMES.json gives it) and the rotation accepts it
    where it was made; a name of no room, or --room with --near, is a one-line error."""
    plan = row_office_plan(offices=4)
    layout, _, s = one_office(4)
    paths = plan.save(tmp_path / "plan")
    s.sensor.save(tmp_path / "sensor.png")
    out = tmp_path / "a.json"
    args = ["align", str(tmp_path / "sensor.yaml"), str(paths["yaml"]), "-o", str(out), "--names", str(paths["names"])]
    assert main(args) == 0
    err = capsys.readouterr().err
    data = json.loads(out.read_text())
    assert data["status"] == "ambiguous"
    listed = {p["room"] for p in data["alternatives"]}
    assert "office 3" in listed and len(listed) >= 4 and all(name.startswith("office") for name in listed)
    right = min(data["alternatives"], key=lambda p: np.hypot(p["x"] - true_centre(s, layout)[0],
                                                              p["y"] - true_centre(s, layout)[1]))
    assert right["room"] == "office 3" and f" m in office 3, rotation {right['rotation_deg']:.1f} deg" in err
    from meshmap.align.alignment import Alignment
    from meshmap.align.overlay import rooms_listed

    said = rooms_listed(Alignment.load(out).alternatives)  # the overlay's legend: which room each number is
    assert said.startswith("; placements 1 in office") and f"{data['alternatives'].index(right) + 1} in office 3" in said
    assert main(args + ["--room", "OFFICE 3", "--rotation", "75"]) == 0
    data = json.loads(out.read_text())
    assert data["status"] == "accepted"
    from meshmap.align import Alignment

    assert rms_error(Alignment.load(out).forward, s) < 0.1
    capsys.readouterr()
    for bad, problem in ((["--room", "office 9"], "names no room of the layout; its rooms: corridor, office 1"),
                         (["--room", "office 3", "--near", "1", "1"], "--near and --room")):
        assert main(args + bad) == 2
        line = capsys.readouterr().err.strip()
        assert problem in line and len(line.splitlines()) == 1
    assert json.loads(out.read_text())["status"] == "accepted"  # the answer before is left as it was


def test_label_names_the_rooms_of_the_places_a_refused_scan_fits_and_takes_room_as_the_hint(tmp_path, capsys):
    """A five-fold floor's outer room and its neighbours fit several places: label refuses, naming the room
    each placement's middle lands in; --room the room the scan's middle truly is in labels the mesh, its
    vertices in their true rooms (the plan's room image given, so that its ids are the truth's)."""
    plan = pentagon_plan()
    scan = generate_scan(plan, ScanConfig(seed=7, scanned_rooms=[1, *sorted(plan.adjacency()[1])]))
    scan.save(tmp_path / "scan")
    paths = plan.save(tmp_path / "plan")
    args = ["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(paths["yaml"]), "--rooms",
            str(paths["rooms"]), "--names", str(paths["names"]), "-o", str(tmp_path / "out" / "l.ply"), "-q"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "placements fit" in err and "--room NAME" in err
    assert sum(f" m in {name} at " in err for name in plan.names.values()) >= 2  # the places it fits, by room
    assert not (tmp_path / "out").exists()
    layout = plan.layout_map()
    col, row = np.rint(layout.world_to_pixel(scan.true_xy[scan.room > 0].mean(0))).astype(int)
    assert main(args + ["--room", plan.names[int(plan.rooms[row, col])]]) == 0
    ply = trimesh.load(tmp_path / "out" / "l.ply", process=False).metadata["_ply_raw"]["vertex"]["data"]
    assert vertex_accuracy(plan, scan, ply["room_id"])[0] >= 0.95


def test_a_dxf_plans_own_room_texts_name_the_placements_and_the_room_hint(tmp_path, capsys):
    """The row of offices exported as CAD draws it with no room outlines (weights-cm: the names as TEXT): the
    answer lists the offices by the names the drawing prints, and --room places the scan in the one named,
    its middle within 0.1 m of the truth's (the truth's metres through the export's map to drawing units)."""
    from meshmap.align import Alignment
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.synth.exports import export_plan

    plan = row_office_plan(offices=4)
    layout, _, s = one_office(4)
    path, to_drawing = export_plan(plan, "weights-cm", tmp_path / "offices")
    s.sensor.save(tmp_path / "sensor.png")
    out = tmp_path / "a.json"
    args = ["align", str(tmp_path / "sensor.yaml"), str(path), "-o", str(out)]
    assert main(args) == 0
    listed = [p.get("room") for p in json.loads(out.read_text())["alternatives"]]
    assert "office 3" in listed and all(name and name.startswith("office") for name in listed)
    assert main(args + ["--room", "Office 3", "--rotation", "75"]) == 0
    capsys.readouterr()
    drawing = read_layout(path, LayoutOptions())
    middle = np.argwhere(~s.sensor.unknown).mean(0)[::-1][None]  # sensor px
    truth = (drawing.drawing_to_pixel @ np.r_[to_drawing(true_centre(s, layout)[None])[0], 1.0])[:2]
    answer = Alignment.load(out)
    assert answer.status == "accepted"
    assert np.hypot(*(answer.forward(middle)[0] - truth)) * drawing.map.resolution < 0.1


@pytest.mark.parametrize("hints, problem", [({"near": (5.0,)}, "--near takes X Y and an optional positive R"),
                                            ({"near": (1.0, 2.0), "room": "hall"}, "--near and --room both say"),
                                            ({"rotation": (90.0, -1.0)}, "--rotation takes DEG and an optional positive"),
                                            ({"room": " "}, "--room is empty"),
                                            ({"room": 12}, "--room is not text \\(12\\)"),
                                            ({"near": ("a", "b")}, "--near takes X Y"),
                                            ({"near": 5.0}, "--near takes X Y .*, got 5.0")])
def test_label_file_checks_its_hints_as_the_command_line_does_before_reading_anything(tmp_path, hints, problem):
    from meshmap.label import label_file

    with pytest.raises(MeshmapError, match=problem):  # (the files do not exist: they are not read first)
        label_file(tmp_path / "scan.ply", tmp_path / "plan.yaml", tmp_path / "out.ply", **hints)
