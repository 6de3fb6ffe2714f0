"""meshmap batch: scans of generated floors on a 2-worker LocalCluster, against serial ``meshmap label``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from meshmap.batch import read_manifest, run_batch  # noqa: E402
from meshmap.cli import main  # noqa: E402
from meshmap.errors import MeshmapError  # noqa: E402
from meshmap.synth import TALL_FURNITURE, ScanConfig, apartment_plan, generate_scan, office_plan  # noqa: E402

FLAT = dict(seed=5, width=12.0, depth=9.0)  # half of it is enough for the verdict to single its place out
SCANS = {"east": ("hall", "living room", "kitchen"), "west": ("hall", "bedroom 1", "bedroom 2", "bathroom"),
         "all": "all"}


@pytest.fixture(scope="module")
def building(tmp_path_factory):
    """A flat's layout, three scans of it, and a scan of another building (an office)."""
    root = tmp_path_factory.mktemp("building")
    plan = apartment_plan(**FLAT)
    plan.save(root / "flat")
    scans = {}
    for n, (name, rooms) in enumerate(SCANS.items()):
        scans[name] = generate_scan(plan, ScanConfig(seed=60 + n, up="y", face_size=0.25, scanned_rooms=rooms))
        scans[name].save(root / name)
    generate_scan(office_plan(8), ScanConfig(seed=68, face_size=0.25)).save(root / "office")
    data = (root / "east" / "scan.ply").read_bytes()
    (root / "truncated.ply").write_bytes(data[: len(data) // 2])
    return root, plan, scans


def manifest(root: Path, rows: list[tuple[str, str]], name: str) -> Path:
    path = root / name
    path.write_text("id,mesh,layout,rooms,names,floor\n" + "".join(
        f"{i},{mesh},flat/layout.yaml,flat/rooms.png,flat/names.json,flat\n" for i, mesh in rows))
    return path


@pytest.fixture(scope="module")
def batch(building):
    root, _, _ = building
    rows = [("east", "east/scan.ply"), ("west", "west/scan.ply"), ("truncated", "truncated.ply"),
            ("missing", "nowhere/scan.ply"), ("office", "office/scan.ply")]
    result = run_batch(manifest(root, rows, "survey.csv"), root / "out", workers=2, progress=False, log=lambda _: None)
    return root / "out", {r["id"]: r for r in result.records}


@pytest.mark.parametrize("name", ["east", "west"])
def test_batch_results_are_those_of_serial_label(building, batch, name):
    root, _, _ = building
    out, records = batch
    serial = root / "serial" / f"{name}.ply"
    assert main(["label", str(root / name / "scan.ply"), "--layout", str(root / "flat" / "layout.yaml"),
                 "--rooms", str(root / "flat" / "rooms.png"), "--names", str(root / "flat" / "names.json"),
                 "-o", str(serial), "--intermediate", "-q"]) == 0
    assert records[name]["status"] == "labelled" and records[name]["verdict"] == "accepted"
    for suffix in (".ply", "_map.png", "_map.yaml", "_preview.png"):
        assert (out / name / f"{name}{suffix}").read_bytes() == serial.with_name(f"{name}{suffix}").read_bytes()
    batch_json, serial_json = (json.loads(p.read_text()) for p in (out / name / f"{name}.json", serial.with_suffix(".json")))
    for summary in (batch_json, serial_json):  # all but the clock
        for timed in (summary, summary["alignment"]):
            timed.pop("seconds")
        summary.pop("timings", None)
    assert batch_json == serial_json


def test_bad_scans_are_recorded_and_the_others_finish(batch):
    out, records = batch
    assert records["west"]["status"] == "labelled"
    assert set(records["west"]["rooms"]) >= {"hall", "bedroom 1", "bedroom 2", "bathroom"}
    truncated, missing, office = records["truncated"], records["missing"], records["office"]
    assert truncated["status"] == "failed" and "truncated.ply" in truncated["reason"]
    assert missing["status"] == "failed" and "no such file" in missing["reason"]
    assert office["status"] == "rejected" and "rejected" in office["reason"] and office["alignment"]["fitness_forward"] < 0.5
    for record in (truncated, missing, office):
        assert "\n" not in record["reason"]
        assert json.loads((out / record["id"] / "_batch.json").read_text())["reason"] == record["reason"]
        assert not list((out / record["id"]).glob("*.ply"))
    listed = json.loads((out / "batch.json").read_text())
    assert [r["id"] for r in listed["scans"]] == ["east", "west", "truncated", "missing", "office"]


def test_killed_run_resumes_with_the_unfinished_scans_only(building):
    root, _, _ = building
    path = manifest(root, [("one", "east/scan.ply"), ("two", "west/scan.ply"), ("three", "all/scan.ply")], "kill.csv")
    out = root / "killed"
    run = subprocess.Popen([sys.executable, "-m", "meshmap.cli", "batch", str(path), "-o", str(out), "--workers", "1",
                            "-q"], start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while not any((out / i / "_batch.json").exists() for i in ("one", "two", "three")):
            assert run.poll() is None and time.monotonic() < deadline, "the batch ended before any scan finished"
            time.sleep(0.02)
    finally:
        os.killpg(run.pid, signal.SIGKILL)  # the client, its cluster and its workers
        run.wait()
    done = {i: json.loads((out / i / "_batch.json").read_text()) for i in ("one", "two", "three")
            if (out / i / "_batch.json").exists()}
    assert 1 <= len(done) < 3

    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster:  # --scheduler
        result = run_batch(path, out, scheduler=cluster.scheduler_address, progress=False, log=lambda _: None)
    assert sorted(result.skipped) == sorted(done)
    records = {r["id"]: r for r in result.records}
    assert all(r["status"] == "labelled" for r in records.values())
    for i, record in done.items():  # untouched: same run, same worker
        assert records[i] == record == json.loads((out / i / "_batch.json").read_text())
    assert not list(out.glob(".*.partial"))


def test_a_result_of_other_code_is_made_again_not_resumed(building, monkeypatch, tmp_path):
    """The resume key covers meshmap's own sources: a fix between releases changes the key (the version alone
    stayed 0.1.0 while --room changed what it means), the same code keeps it."""
    from meshmap.batch import store

    root, _, _ = building
    job = read_manifest(manifest(root, [("one", "east/scan.ply")], "code.csv"))[0]
    hasher = store.Hasher(tmp_path)
    key = store.input_key(job, hasher)
    assert store.input_key(job, hasher) == key
    monkeypatch.setattr(store, "code_digest", lambda: "another checkout")
    assert store.input_key(job, hasher) != key


def test_manifest_yaml_defaults_and_ids(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    path = tmp_path / "m.yaml"
    path.write_text("defaults: {layout: plan.yaml, layout_resolution: 0.05, options: {force: true}}\n"
                    "scans:\n  - mesh: a/scan.ply\n  - mesh: b/scan.ply\n    floor: f2\n"
                    "    options: {resolution: 0.04}\n")
    jobs = read_manifest(path)
    assert [j.id for j in jobs] == ["a_scan", "b_scan"]  # same names: their paths tell them apart
    assert [j.floor for j in jobs] == ["plan", "f2"]
    assert jobs[0].layout == (tmp_path / "plan.yaml").resolve() and jobs[1].layout_options.resolution == 0.05
    assert jobs[0].options == {"force": True} and jobs[1].options == {"force": True, "resolution": 0.04}


def test_a_room_is_read_as_written_and_yaml_numbers_for_it_are_refused(tmp_path):
    """``#`` starts no comment and a backslash escapes nothing in a CSV's options; YAML reads room: 012 as 10,
    so a room that is not text is an error saying to quote it."""
    (tmp_path / "m.csv").write_text('mesh,layout,options\na.ply,p.yaml,room=#12 force=true\nb.ply,p.yaml,room=B\\2\n')
    assert [j.options for j in read_manifest(tmp_path / "m.csv")] == [{"force": True, "room": "#12"}, {"room": "B\\2"}]
    (tmp_path / "l.yaml").write_text("- {mesh: a.ply, layout: p.dxf, dxf_layers: 0}\n")  # DXF's layer 0: text
    assert read_manifest(tmp_path / "l.yaml")[0].layout_options.dxf_layers == "0"
    (tmp_path / "m.yaml").write_text("- {mesh: a.ply, layout: p.yaml, options: {room: 012}}\n")
    with pytest.raises(MeshmapError, match="scan 1: room must be text, got 10 \\(YAML reads .*: quote the room as"):
        read_manifest(tmp_path / "m.yaml")


def test_a_row_says_the_room_its_scan_was_made_in_and_a_name_of_no_room_fails_that_scan_alone(building, batch,
                                                                                             tmp_path):
    """``room`` (``--room NAME``; quoted in CSV options when it has spaces) narrows that scan's alignment; a
    name of no room of the floor is the scan's one-line reason, naming the rooms there are."""
    from meshmap.batch.tasks import label_scan

    root, _, _ = building
    path = root / "rooms.csv"
    path.write_text("id,mesh,layout,names,floor,options\n"
                    'east,east/scan.ply,flat/layout.yaml,flat/names.json,flat,room="Living  Room" force=false\n'
                    "lost,east/scan.ply,flat/layout.yaml,flat/names.json,flat,room=attic\n")
    east, lost = read_manifest(path)
    (tmp_path / "out").mkdir()
    assert east.options == {"force": False, "room": "Living  Room"} and lost.options == {"room": "attic"}
    record = label_scan(lost, str(tmp_path / "out"), "k")
    assert record["status"] == "failed" and "--room 'attic' names no room of the layout; its rooms: " in record["reason"]
    assert "living room" in record["reason"] and "\n" not in record["reason"]
    record = label_scan(east, str(tmp_path / "out"), "k")
    assert record["status"] == "labelled" and record["verdict"] == "accepted"  # where it is without the hint
    assert np.allclose(record["alignment"]["translation_px"], batch[1]["east"]["alignment"]["translation_px"], atol=1)


def test_a_row_says_where_its_scan_was_made_and_which_way_round(building, batch, tmp_path):
    """``near`` and ``rotation`` (``--near X Y [R]``, ``--rotation DEG [TOL]``) narrow that scan's alignment: told
    the right place it is found there, told another place it is refused, with --force placed there."""
    from meshmap.batch.tasks import label_scan

    root, plan, scans = building
    _, records = batch
    layout = plan.layout_map()
    middle = {k: layout.pixel_to_world(np.argwhere(s.scanned).mean(0)[::-1][None])[0] for k, s in scans.items()}
    turn = records["east"]["alignment"]["rotation_deg"]
    path = root / "hints.csv"
    path.write_text("id,mesh,layout,names,floor,options\n" + "".join(
        f'{i},east/scan.ply,flat/layout.yaml,flat/names.json,flat,{o}\n' for i, o in (
            ("here", f'near="{middle["east"][0]:.2f} {middle["east"][1]:.2f}" rotation={turn + 360:.1f}'),
            ("there", f'near="{middle["west"][0]:.2f} {middle["west"][1]:.2f} 1.5"'),
            ("turned", f'rotation="{turn + 180:.1f} 5" force=true'))))
    jobs = {j.id: j for j in read_manifest(path)}
    assert jobs["there"].options == {"near": (round(middle["west"][0], 2), round(middle["west"][1], 2), 1.5)}
    (tmp_path / "out").mkdir()
    got = {i: label_scan(j, str(tmp_path / "out"), "k") for i, j in jobs.items()}
    assert got["here"]["verdict"] == "accepted"
    assert np.allclose(got["here"]["alignment"]["translation_px"], records["east"]["alignment"]["translation_px"], atol=1)
    assert got["there"]["status"] != "labelled" and "\n" not in got["there"]["reason"]
    assert got["turned"]["status"] == "labelled"
    assert abs((got["turned"]["alignment"]["rotation_deg"] - turn - 180 + 180) % 360 - 180) <= 5


@pytest.mark.parametrize("text, problem", [
    ("id,mesh,layout,colour\na,a.ply,p.yaml,red\n", "unknown column(s) colour"),
    ("id,mesh,layout\na,a.ply,p.yaml\na,b.ply,p.yaml\n", "line 3: id 'a' already used in line 2"),
    ("id,mesh,layout\na,a.ply,\n", "line 2: no layout"),
    ("mesh,layout,options\na.ply,p.yaml,force=maybe\n", "force must be true or false"),
    ('mesh,layout,options\na.ply,p.yaml,room="office 3\n', "line 2: options 'room=\"office 3': No closing quotation"),
    ("mesh,layout,floor\na.ply,p.yaml,f\nb.ply,q.yaml,f\n", "floor 'f' already has layout"),
    ("mesh,layout,options\na.ply,p.yaml,near=3\n", "line 2: near takes X Y and an optional positive R, got 3"),
    ('mesh,layout,options\na.ply,p.yaml,near="3 4" room=hall\n', "line 2: near and room both say where"),
    ("mesh,layout,options\na.ply,p.yaml,rotation=ninety\n", "line 2: rotation must be numbers, got 'ninety'"),
    ("mesh,layout,options\na.ply,p.yaml,near=3,4\n", "line 2: more cells than the 3 columns"),
    ("mesh,layout,options\na.ply,p.yaml,room= force=true\n", "line 2: room is empty"),
])
def test_bad_manifest_is_one_error_naming_the_row(tmp_path, text, problem):
    path = tmp_path / "m.csv"
    path.write_text(text)
    with pytest.raises(MeshmapError, match=None) as err:
        read_manifest(path)
    assert problem in str(err.value) and str(path) in str(err.value)


def test_fused_floor_covers_both_scans_and_its_walls_lie_on_the_layouts(building, batch):
    from scipy import ndimage

    from meshmap.align.fitness import face_distance
    from meshmap.occupancy import OccupancyMap

    _, plan, scans = building
    out, _ = batch
    fused = OccupancyMap.load(out / "flat" / "map.yaml")
    seen = __import__("cv2").imread(str(out / "flat" / "seen.png"), -1)
    layout = plan.layout_map()
    assert fused.shape == layout.shape and fused.resolution == layout.resolution and fused.origin == layout.origin
    known = ~fused.unknown
    for name in ("east", "west"):  # each scan's rooms are in the fused map
        assert known[scans[name].scanned].mean() > 0.9, name
    both = scans["east"].scanned & scans["west"].scanned  # the hall: seen by both
    assert (seen[both] == 2).mean() > 0.8
    assert set(json.loads((out / "flat" / "floor.json").read_text())["scans"]) == {"east", "west"}
    off_wall = face_distance(layout.occupied, layout.free) * layout.resolution  # from the walls' faces
    furniture = np.zeros(layout.shape, bool)  # wardrobes and shelves are walls to a sensor, not to a plan
    for scan in scans.values():
        ij = np.rint(layout.world_to_pixel(scan.true_xy[scan.kind == TALL_FURNITURE])).astype(int)
        furniture[ij[:, 1], ij[:, 0]] = True
    walls = fused.occupied & ~ndimage.binary_dilation(furniture, iterations=3)
    # most on the cells either side of a face (half a cell from it), the alignment good to ~0.1 m
    assert np.median(off_wall[walls]) <= layout.resolution / 2 and np.mean(off_wall[walls] <= 0.2) > 0.95


def test_scan_to_scan_through_the_layout_matches_the_truth(building, batch, tmp_path):
    """The paper's sensor-to-sensor evaluation: points of the floor in scan A's map -> scan B's, against the truth."""
    from meshmap.label import mesh_to_pixels

    from meshmap.occupancy import OccupancyMap

    _, plan, scans = building
    out, _ = batch
    layout = plan.layout_map()
    rows, cols = np.nonzero(scans["east"].scanned & scans["west"].scanned)
    truth_m = layout.pixel_to_world(np.c_[cols, rows][:: max(1, len(rows) // 200)].astype(float))
    pixels = {n: mesh_to_pixels(OccupancyMap.load(out / n / f"{n}_map.yaml"), scans[n].layout_to_mesh(truth_m, 1.0))
              for n in ("east", "west")}
    points = tmp_path / "east.csv"
    np.savetxt(points, pixels["east"], delimiter=",", header="x,y", comments="")
    assert main(["map-points", str(out), str(points), "--from", "east", "--to", "west", "-o", str(tmp_path / "w.csv")]) == 0
    mapped = np.loadtxt(tmp_path / "w.csv", delimiter=",", skiprows=1)
    error_m = np.linalg.norm(mapped - pixels["west"], axis=1) * 0.05
    assert np.median(error_m) < 0.25 and error_m.max() < 0.5  # each scan alone is off by ~0.15 m (median)
    pair = json.loads((out / "flat" / "pairs.json").read_text())["pairs"][0]
    assert (pair["from"], pair["to"]) == ("east", "west")
    fitted = pixels["east"] @ np.array(pair["similarity"])[:2, :2].T + np.array(pair["similarity"])[:2, 2]
    assert np.median(np.linalg.norm(fitted - pixels["west"], axis=1)) * 0.05 < 0.25


def test_index_page_lists_every_scan_with_its_reason_and_shows_the_floor(batch):
    from html import escape

    out, records = batch
    page = (out / "index.html").read_text()
    for record in records.values():
        assert f"<td>{record['id']}</td>" in page and escape(record["reason"]) in page
        assert f'<span class="{record["status"]}">' in page
    for link in ('east/east.html', 'east/east.ply', 'east/east_overlay.png', 'flat/preview.png', 'flat/pairs.json'):
        assert f'"{link}"' in page and (out / link).is_file()


def test_the_index_says_what_a_row_told_the_alignment():
    from meshmap.batch.index import told

    options = {"room": "office 3", "rotation": (90.0, 5.0), "force": True, "resolution": 0.04}
    assert told({"job": {"options": options}}) == "room office 3, rotation 90 5 deg, force"
    assert told({"job": {"options": {"near": [12.5, 3.25]}}}) == "near 12.5 3.25 m" and told({}) == ""


def test_the_index_says_which_rows_were_accepted_on_the_hint_alone(tmp_path):
    """A row accepted only because its manifest said where (``Alignment.on_hint``) says so beside its verdict."""
    from meshmap.batch.index import _row

    record = {"id": "east", "floor": "flat", "status": "labelled", "verdict": "accepted",
              "job": {"options": {"room": "kitchen"}}}
    hinted = _row(tmp_path, {**record, "alignment": {"on_hint": True}})
    plain = _row(tmp_path, {**record, "alignment": {"on_hint": False}})
    assert "accepted <span title=" in hinted and "maps alone do not single" in hinted and "on the hint" not in plain


def test_a_worker_reads_a_layout_once_while_its_files_stay_the_same(building):
    from meshmap.batch.tasks import _layout

    root, _, _ = building
    job = read_manifest(manifest(root, [("one", "east/scan.ply"), ("two", "west/scan.ply")], "cache.csv"))
    first = _layout(job[0])
    assert _layout(job[1]) is first
    image = root / "flat" / "layout.png"  # the image the layout's YAML names
    os.utime(image, ns=(image.stat().st_atime_ns, image.stat().st_mtime_ns + 1_000_000))
    second = _layout(job[0])
    assert second is not first and _layout(job[1]) is second
