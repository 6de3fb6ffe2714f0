"""Segmentation transfer from a layout to an aligned sensor map (paper, sec. IV-C) and ``meshmap transfer``."""

from __future__ import annotations

import json
import sys
import types

import cv2
import numpy as np
import pytest

from meshmap.align.fitness import distance_map
from meshmap.cli import main
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN
from meshmap.transfer.segment import segment_rooms
from meshmap.transfer.transfer import (Transitions, border_reach, pad, pad_radii, transfer_rooms,
                                       transition_points)
from test_segment import DOORS, RES, ROOMS, px, synthetic_layout

THETA, SCALE, SHIFT, BEND = np.radians(8.0), 0.9, np.array([25.0, -15.0]), 4.0  # sensor px -> layout px


def sim(xy):
    c, s = np.cos(THETA), np.sin(THETA)
    xy = np.asarray(xy, float).reshape(-1, 2) * SCALE
    return np.stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]], 1) + SHIFT


def sim_inv(xy):
    c, s = np.cos(-THETA), np.sin(-THETA)
    xy = np.asarray(xy, float).reshape(-1, 2) - SHIFT
    return np.stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]], 1) / SCALE


def bend(xy, sign=1.0):
    xy = np.array(xy, float).reshape(-1, 2)
    xy[:, 1] += sign * BEND * np.sin(2 * np.pi * xy[:, 0] / 480)
    return xy


def to_layout(xy):
    """Sensor px -> layout px: a similarity, then a gentle bend."""
    return bend(sim(xy))


def to_sensor(xy):
    return sim_inv(bend(xy, -1.0))


def sensor_from_layout(grid, truth, warp=to_layout):
    """The layout seen by a partial, cluttered scan: (sensor grid, ground-truth ids in the sensor frame)."""
    h, w = 420, 620
    rows, cols = np.mgrid[0:h, 0:w]
    xy = warp(np.stack([cols.ravel(), rows.ravel()], 1)).astype(np.float32)
    mx, my = xy[:, 0].reshape(h, w), xy[:, 1].reshape(h, w)
    sensor = cv2.remap(grid, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=UNKNOWN)
    gt = cv2.remap(truth, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    # Partial coverage: nothing east of x = 19 m, and office_c never visited.
    unseen = (mx > px(19)) | ((mx > px(9)) & (mx < px(13)) & (my < px(5)))
    sensor[unseen] = UNKNOWN
    # Clutter: small furniture blocks in the free space.
    rng = np.random.default_rng(4)
    free = np.argwhere(sensor == FREE)
    for r, c in free[rng.choice(len(free), 25, replace=False)]:
        sensor[r:r + 6, c:c + 6] = OCCUPIED
    gt[sensor != FREE] = 0
    return sensor, gt


@pytest.fixture(scope="module")
def scene():
    grid, truth = synthetic_layout()
    layout_rooms = segment_rooms(grid == FREE, RES)
    sensor, gt = sensor_from_layout(grid, truth)
    return grid, truth, layout_rooms, sensor, gt


def test_one_transition_point_per_door_in_its_middle(scene):
    grid, truth, layout_rooms, _, _ = scene
    T = transition_points(layout_rooms, grid == FREE)
    centres = np.array([((px(x0) + px(x1)) / 2, (px(y0) + px(y1)) / 2) for x0, y0, x1, y1 in DOORS])
    assert len(T.xy) == len(DOORS)
    d = np.linalg.norm(T.xy[:, None] - centres[None], axis=2)
    assert sorted(d.argmin(1)) == list(range(len(DOORS)))   # each door has its own point
    assert d.min(1).max() <= 0.3 / RES                       # within 0.3 m of the door's middle


def test_disks_take_their_radius_from_the_sensor_distance_map():
    occupied = np.zeros((50, 50), bool)
    occupied[:, 10] = occupied[:, 30] = True                 # a 19-cell-wide corridor
    M_d = distance_map(occupied)
    radii = pad_radii(M_d, np.array([[20.0, 25.0], [80.0, 5.0]]), margin=1.0, max_radius=100.0)
    assert radii[0] == pytest.approx(11.0) and radii[1] == 0.0   # 10 to either wall + margin; outside: none
    padded = pad(~occupied, np.array([[20.0, 25.0]]), radii[:1])
    n, _ = cv2.connectedComponents(padded[:, 11:30].astype(np.uint8), connectivity=8)
    assert n - 1 == 2                                         # the disk cuts the corridor in two
    nothing = distance_map(np.zeros((50, 50), bool))         # no wall seen: the cap
    assert pad_radii(nothing, np.array([[20.0, 25.0]]), margin=1.0, max_radius=7.0)[0] == 7.0


def test_disk_reaching_the_border_ends_closes_an_opening_beside_a_wall_end():
    # A 30-cell opening between a wall's end (x = 20, y <= 20) and a wall at y = 50; the doorway
    # point sits 8 cells below the wall's end, so M_d there (8) would leave most of it open.
    occupied = np.zeros((80, 100), bool)
    occupied[:21, 20] = True
    occupied[50, :] = True
    free = ~occupied
    free[:, 90:] = False
    T = Transitions(np.array([[20.0, 28.0]]), np.array([[1, 2]]), np.array([[[20.0, 21.0], [20.0, 49.0]]]))
    identity = lambda xy: np.asarray(xy, float)  # noqa: E731
    M_d = distance_map(occupied)
    paper = pad_radii(M_d, T.xy, margin=1.0, max_radius=100.0)
    reach = pad_radii(M_d, T.xy, margin=1.0, max_radius=100.0, reach=border_reach(T, T.xy, identity))
    assert paper[0] < 10 < 21 < reach[0]

    def connected(radii):  # the room left of the wall's end and the room right of it
        comp = cv2.connectedComponents(pad(free, T.xy, radii).astype(np.uint8))[1]
        return comp[10, 5] == comp[10, 60]

    assert connected(paper) and not connected(reach)


def test_transferred_labels_match_ground_truth_on_partial_bent_sensor_map(scene):
    grid, truth, layout_rooms, sensor, gt = scene
    result = transfer_rooms(layout_rooms, sensor == FREE, sensor == OCCUPIED, RES * SCALE,
                            to_sensor, to_layout)
    # Layout segmentation ids -> ground-truth ids (largest overlap), to compare in the sensor frame.
    truth_of = {int(i): int(np.bincount(truth[layout_rooms == i]).argmax()) for i in np.unique(layout_rooms) if i}
    pred = np.vectorize(lambda i: truth_of.get(int(i), 0))(result.labels)
    covered = [room for room in range(1, len(ROOMS) + 1) if np.count_nonzero(gt == room) * (RES * SCALE) ** 2 > 1.0]
    assert len(covered) == len(ROOMS) - 1                     # office_c is unseen
    for room in covered:
        mine = gt == room
        recall = np.count_nonzero(pred[mine] == room) / np.count_nonzero(mine)
        said = (pred == room) & (gt > 0)
        precision = np.count_nonzero(gt[said] == room) / max(np.count_nonzero(said), 1)
        assert recall >= 0.9 and precision >= 0.9, (list(ROOMS)[room - 1], precision, recall)
    assert not result.labels[sensor != FREE].any()


def test_transfer_keeps_the_layouts_room_ids(scene):
    grid, truth, _, sensor, _ = scene
    user_ids = segment_rooms(grid == FREE, RES).astype(np.uint16) * 100 + 7
    user_ids[grid != FREE] = 0
    result = transfer_rooms(user_ids, sensor == FREE, sensor == OCCUPIED, RES * SCALE,
                            to_sensor, to_layout)
    rows, cols = np.nonzero(result.labels)
    xy = np.round(to_layout(np.stack([cols, rows], 1).astype(float))).astype(int)
    under = user_ids[xy[:, 1], xy[:, 0]]                     # the layout room each labelled cell maps to
    given = result.labels[rows, cols]
    ids = np.unique(given)
    assert len(ids) == len(ROOMS) - 1                         # every seen room, office_c not
    for i in ids:                                             # each id is the layout room under its cells
        assert np.mean(under[given == i] == i) >= 0.98, i


# ------------------------------------------------------------------------------ command line
class FakeAlignment:
    """Stands in for meshmap.align.Alignment: the test's known warp, loaded from a small JSON."""

    def __init__(self, accepted, src_shape, dst_shape):
        self.accepted, self.src_shape, self.dst_shape = accepted, src_shape, dst_shape
        self.fitness_forward = self.fitness_reverse = 0.5 if accepted else 0.1
        self.inputs = {}

    def refusal(self):
        return None if self.accepted else "the alignment to the layout was rejected; use --force to go on anyway"

    @classmethod
    def load(cls, path):
        from meshmap.fileio import read_json

        data = read_json(path)
        return cls(data["accepted"], tuple(data["src_shape"]), tuple(data["dst_shape"]))

    forward = staticmethod(to_layout)
    inverse = staticmethod(to_sensor)


@pytest.fixture
def files(tmp_path, scene, monkeypatch):
    grid, _, layout_rooms, sensor, _ = scene
    monkeypatch.setitem(sys.modules, "meshmap.align", types.SimpleNamespace(Alignment=FakeAlignment))
    cv2.imwrite(str(tmp_path / "layout_rooms.png"), layout_rooms)
    (tmp_path / "layout_rooms.json").write_text(json.dumps({"rooms": [{"id": int(layout_rooms[px(3), px(3)]),
                                                                       "name": "Office A"}]}))
    cv2.imwrite(str(tmp_path / "sensor.png"), sensor)

    def alignment(accepted=True, dst_shape=grid.shape, name="alignment.json"):
        (tmp_path / name).write_text(json.dumps({"accepted": accepted, "src_shape": list(sensor.shape),
                                                 "dst_shape": list(dst_shape)}))
        return str(tmp_path / name)

    return tmp_path, alignment


def _transfer_args(tmp_path, alignment_path, *extra):
    return ["transfer", alignment_path, "--rooms", str(tmp_path / "layout_rooms.png"), str(tmp_path / "sensor.png"),
            "--resolution", str(RES * SCALE), "-o", str(tmp_path / "out" / "sensor_rooms.png"), *extra]


def test_transfer_command_writes_rooms_with_layout_names(files, capsys):
    tmp_path, alignment = files
    assert main(_transfer_args(tmp_path, alignment())) == 0
    labels = cv2.imread(str(tmp_path / "out" / "sensor_rooms.png"), cv2.IMREAD_UNCHANGED)
    assert labels.dtype == np.uint16 and labels.max() > 0
    table = json.loads((tmp_path / "out" / "sensor_rooms.json").read_text())["rooms"]
    assert "Office A" in {r["name"] for r in table}
    assert (tmp_path / "out" / "sensor_rooms_preview.png").is_file()


@pytest.mark.parametrize("case", ["rejected", "wrong_size_rooms", "missing_sensor", "missing_alignment"])
def test_transfer_command_bad_input_fails_and_leaves_nothing(files, capsys, case):
    tmp_path, alignment = files
    if case == "rejected":
        args = _transfer_args(tmp_path, alignment(accepted=False))
    elif case == "wrong_size_rooms":
        args = _transfer_args(tmp_path, alignment(dst_shape=(10, 10)))
    elif case == "missing_sensor":
        args = _transfer_args(tmp_path, alignment())
        args[4] = str(tmp_path / "nope.png")
    else:
        args = _transfer_args(tmp_path, str(tmp_path / "nope.json"))
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("meshmap transfer: error:") and "\n" not in err
    if case == "rejected":
        assert "rejected" in err and "--force" in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_transfer_command_max_area_zero_is_refused_not_replaced_by_the_default(files, capsys):
    tmp_path, alignment = files
    assert main(_transfer_args(tmp_path, alignment(), "--max-area", "0")) == 2
    assert "--max-area" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_transfer_command_force_goes_through_a_rejected_alignment(files, capsys):
    tmp_path, alignment = files
    assert main(_transfer_args(tmp_path, alignment(accepted=False), "--force")) == 0
    assert "rejected" in capsys.readouterr().out
    assert (tmp_path / "out" / "sensor_rooms.png").is_file()


def test_transfer_command_reads_a_saved_meshmap_alignment(tmp_path, scene):
    align = pytest.importorskip("meshmap.align")
    from meshmap.align.warp import PiecewiseAffine

    grid, truth, layout_rooms, _, _ = scene
    c, s = SCALE * np.cos(THETA), SCALE * np.sin(THETA)
    S = np.array([[c, -s, SHIFT[0]], [s, c, SHIFT[1]], [0, 0, 1.0]])
    nodes = np.array([[-500, -500], [1500, -500], [1500, 1500], [-500, 1500], [240, 150]], float)
    warp = PiecewiseAffine(nodes, np.array([[0, 0], [0, 0], [0, 0], [0, 0], [2.0, -3.0]]))
    A = align.Alignment(similarity=S, warp=warp, control_points=np.zeros((0, 2)), fitness_forward=0.8,
                        fitness_reverse=0.8, accepted=True, src_shape=(420, 620), dst_shape=grid.shape)
    A.save(tmp_path / "a.json")
    sensor, gt = sensor_from_layout(*synthetic_layout(), warp=A.forward)
    cv2.imwrite(str(tmp_path / "rooms.png"), layout_rooms)
    cv2.imwrite(str(tmp_path / "sensor.png"), sensor)
    assert main(["transfer", str(tmp_path / "a.json"), "--rooms", str(tmp_path / "rooms.png"),
                 str(tmp_path / "sensor.png"), "--resolution", str(RES * SCALE), "-o", str(tmp_path / "out.png")]) == 0
    labels = cv2.imread(str(tmp_path / "out.png"), cv2.IMREAD_UNCHANGED)
    # Layout ids -> ground truth through the layout (not through the result), so ids must be carried over.
    truth_of = {int(i): int(np.bincount(truth[layout_rooms == i]).argmax()) for i in np.unique(layout_rooms) if i}
    pred = np.vectorize(lambda i: truth_of.get(int(i), 0))(labels)
    scored = gt > 0
    assert np.mean(pred[scored] == gt[scored]) >= 0.95
