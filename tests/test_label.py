"""label: every vertex's room against the scan generator's ground truth; the label command end to end."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy import ndimage

from meshmap.cli import main
from meshmap.label import label_vertices
from meshmap.synth import ScanConfig, apartment_plan, generate_scan, office_plan

CASES = {
    "apartment +Y": (apartment_plan, 21, ScanConfig(seed=21, up="y", tilt_deg=1.5)),
    "office +Z": (office_plan, 22, ScanConfig(seed=22, up="z", tilt_deg=1.0)),
    "office +Y": (office_plan, 23, ScanConfig(seed=23, up="y", tilt_deg=2.0)),
    "apartment +Y, full ceiling": (apartment_plan, 21, ScanConfig(seed=21, up="y", ceiling_fraction=1.0)),
}
BORDER = 0.15  # m: vertices this close to another room are not scored (issue #4)


def assessable(plan, scan):
    """Vertices with a true room and no other room within BORDER of their true position."""
    layout = plan.layout_map()
    ij = np.rint(layout.world_to_pixel(scan.true_xy)).astype(int)
    ij[:, 0] = np.clip(ij[:, 0], 0, plan.shape[1] - 1)
    ij[:, 1] = np.clip(ij[:, 1], 0, plan.shape[0] - 1)
    other = np.full(len(ij), np.inf)
    for room in plan.names:
        distance = ndimage.distance_transform_edt(plan.rooms != room) * plan.resolution
        d = distance[ij[:, 1], ij[:, 0]]
        other = np.where(scan.room != room, np.minimum(other, d), other)
    return (scan.room > 0) & (other > BORDER)


def vertex_accuracy(plan, scan, room_id):
    keep = assessable(plan, scan)
    return float((room_id[keep] == scan.room[keep]).mean()), int(keep.sum())


@pytest.mark.parametrize("name", list(CASES))
def test_vertex_rooms_match_ground_truth(name):
    make_plan, plan_seed, cfg = CASES[name]
    plan = make_plan(plan_seed)
    scan = generate_scan(plan, cfg)
    labelling = label_vertices(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces), plan.layout_map(),
                               plan.rooms)
    assert labelling.alignment.accepted
    accuracy, n = vertex_accuracy(plan, scan, labelling.room_id)
    assert n > 0.5 * len(scan.room)
    assert accuracy >= 0.97


def test_label_command_keeps_vertices_and_faces_in_order(tmp_path):
    import trimesh

    plan = apartment_plan(31)
    scan = generate_scan(plan, ScanConfig(seed=31, up="y"))
    scan.save(tmp_path / "scan")
    plan.save(tmp_path / "plan")
    out = tmp_path / "out" / "labeled.ply"
    code = main(["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(tmp_path / "plan" / "layout.yaml"),
                 "--rooms", str(tmp_path / "plan" / "rooms.png"), "--names", str(tmp_path / "plan" / "names.json"),
                 "-o", str(out), "-q", "--per-room"])
    assert code == 0
    original = trimesh.load(tmp_path / "scan" / "scan.ply", process=False)
    labelled = trimesh.load(out, process=False)
    assert np.allclose(labelled.vertices, original.vertices, atol=1e-5)
    assert np.array_equal(labelled.faces, original.faces)
    ply = labelled.metadata["_ply_raw"]["vertex"]["data"]
    assert ply["room_id"].dtype == np.int32 and ply["layout_x"].dtype == np.float32
    accuracy, _ = vertex_accuracy(plan, scan, ply["room_id"])
    assert accuracy >= 0.97
    legend = json.loads(out.with_suffix(".json").read_text())
    assert legend["verdict"] == "accepted"
    assert {r["name"] for r in legend["legend"]} <= set(plan.names.values())
    assert sum(r["vertices"] for r in legend["legend"]) + legend["unlabelled_vertices"] == len(original.vertices)
    assert len(list((tmp_path / "out" / "labeled_rooms").glob("*.ply"))) == len(legend["legend"])
    rooms = json.loads(out.with_suffix(".geojson").read_text())["features"]   # the layout's rooms, in metres
    assert {f["properties"]["name"] for f in rooms} >= {r["name"] for r in legend["legend"]}


def test_rejected_alignment_is_refused_unless_forced(tmp_path, capsys):
    apartment, office = apartment_plan(41), office_plan(42)
    scan = generate_scan(apartment, ScanConfig(seed=41, up="z"))
    scan.save(tmp_path / "scan")
    office.save(tmp_path / "office")  # the wrong building
    out = tmp_path / "out" / "labeled.ply"
    args = ["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(tmp_path / "office" / "layout.yaml"),
            "-o", str(out), "-q"]
    assert main(args) != 0
    err = capsys.readouterr().err
    assert "rejected" in err and "--force" in err and len(err.strip().splitlines()) == 1
    assert not out.parent.exists() or not any(out.parent.iterdir())
    assert main(args + ["--force"]) == 0
    assert json.loads(out.with_suffix(".json").read_text())["verdict"] == "rejected"


def test_rooms_image_of_wrong_size_is_an_error(tmp_path, capsys):
    import cv2

    plan = apartment_plan(51)
    plan.save(tmp_path / "plan")
    scan = generate_scan(plan, ScanConfig(seed=51))
    scan.save(tmp_path / "scan")
    cv2.imwrite(str(tmp_path / "small.png"), np.ones((10, 10), np.uint16))
    out = tmp_path / "out" / "labeled.ply"
    code = main(["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(tmp_path / "plan" / "layout.yaml"),
                 "--rooms", str(tmp_path / "small.png"), "-o", str(out), "-q"])
    assert code != 0
    assert "small.png" in capsys.readouterr().err
    assert not out.parent.exists()


HALMSTAD = __import__("pathlib").Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "halmstad"


@pytest.mark.skipif(not HALMSTAD.is_dir(), reason="../shared/data/halmstad is not here")
def test_scan_of_a_real_layout_is_labelled():
    """A synthetic scan of the real E5 office layout (0.02 m/px), labelled against that layout."""
    from meshmap.occupancy import OccupancyMap
    from meshmap.synth import plan_from_layout

    layout = OccupancyMap.load(HALMSTAD / "maps" / "E5" / "layout" / "E5_layout.png", 0.02)
    plan = plan_from_layout(layout)
    scan = generate_scan(plan, ScanConfig(seed=2, up="y", face_size=0.25))
    labelling = label_vertices(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces), layout, plan.rooms)
    assert labelling.alignment.accepted
    accuracy, _ = vertex_accuracy(plan, scan, labelling.room_id)
    assert accuracy >= 0.97


@pytest.mark.parametrize("seed", [100, 103])  # 100: morphological segmentation merges hall and bedroom 2
def test_vertex_rooms_match_ground_truth_with_segmented_layout(seed):
    plan = apartment_plan(seed)
    scan = generate_scan(plan, ScanConfig(seed=seed, up="y"))
    labelling = label_vertices(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces), plan.layout_map())
    # name each segmented room after the true room it overlaps most
    match = np.zeros(int(labelling.rooms.max()) + 1, np.int64)
    for room in np.unique(labelling.rooms[labelling.rooms > 0]):
        truth = plan.rooms[(labelling.rooms == room) & (plan.rooms > 0)]
        match[room] = np.bincount(truth).argmax()
    assert len(np.unique(match[1:])) == len(plan.names) == len(match) - 1  # one segment per room
    accuracy, _ = vertex_accuracy(plan, scan, match[labelling.room_id])
    assert accuracy >= 0.97


def test_name_outside_every_room_warns_and_goes_on(tmp_path, capsys):
    plan = apartment_plan(61)
    plan.save(tmp_path / "plan")
    scan = generate_scan(plan, ScanConfig(seed=61))
    scan.save(tmp_path / "scan")
    names = json.loads((tmp_path / "plan" / "names.json").read_text())
    names["Nowhere"] = [0.0, 0.0]  # the corner of the image, outside the building
    (tmp_path / "names.json").write_text(json.dumps(names))
    out = tmp_path / "labeled.ply"
    code = main(["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(tmp_path / "plan" / "layout.yaml"),
                 "--rooms", str(tmp_path / "plan" / "rooms.png"), "--names", str(tmp_path / "names.json"),
                 "-o", str(out), "-q"])
    assert code == 0
    assert "Nowhere" in capsys.readouterr().err
    named = {r["name"] for r in json.loads(out.with_suffix(".json").read_text())["legend"]}
    assert "Nowhere" not in named and named <= set(plan.names.values())


def test_inverted_winding_labels_the_same():
    plan = apartment_plan(24)
    scan = generate_scan(plan, ScanConfig(seed=24, up="z"))
    vertices, faces = np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)
    inverted = label_vertices(vertices, faces[:, ::-1], plan.layout_map(), plan.rooms)
    assert inverted.converted.gravity.winding == -1.0
    accuracy, _ = vertex_accuracy(plan, scan, inverted.room_id)
    assert accuracy >= 0.97


def test_centimetre_scan_is_labelled_like_a_metre_one():
    """The wall probe is metres in front of the wall whatever the mesh unit (1-2 mm in a centimetre mesh before)."""
    make_plan, plan_seed, cfg = CASES["apartment +Y"]
    plan = make_plan(plan_seed)
    scan = generate_scan(plan, dataclasses.replace(cfg, unit=100.0))
    labelling = label_vertices(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces), plan.layout_map(),
                               plan.rooms)
    assert labelling.converted.scale == pytest.approx(0.01)
    accuracy, n = vertex_accuracy(plan, scan, labelling.room_id)
    metre = generate_scan(plan, cfg)
    in_metres = label_vertices(np.asarray(metre.mesh.vertices), np.asarray(metre.mesh.faces), plan.layout_map(),
                               plan.rooms)
    assert n > 0.5 * len(scan.room)
    assert accuracy >= 0.97
    assert accuracy >= vertex_accuracy(plan, metre, in_metres.room_id)[0] - 0.005  # 0.982 against 0.997 before


def test_labels_printed_lines_say_an_alignment_was_accepted_on_the_hint_alone():
    from meshmap.label import LabelOutcome

    alignment = {"status": "accepted", "accepted": True, "fitness_forward": 0.7, "fitness_reverse": 0.6, "scale": 1.0,
                 "rotation_deg": 35.0}
    summary = {"layout_read": "a plan", "layout_rooms": "rooms", "unlabelled_vertices": 0, "alignment": alignment}

    def line(on_hint: bool) -> str:
        return LabelOutcome([], [], {**summary, "alignment": {**alignment, "on_hint": on_hint}}, []).lines()[2]

    assert line(True).startswith("alignment accepted on the hint: the walls the scan saw fit")
    assert "; forward fitness" in line(True)
    assert line(False).startswith("alignment accepted: forward fitness")
