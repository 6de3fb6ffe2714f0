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
from meshmap.synth import ScanConfig, apartment_plan, generate_scan, office_plan  # noqa: E402

FLAT = dict(seed=5, width=9.0, depth=7.0)  # a small flat: each scan labels in about a second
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


def test_batch_results_are_those_of_serial_label(building, batch):
    root, _, _ = building
    out, records = batch
    serial = root / "serial" / "east.ply"
    assert main(["label", str(root / "east" / "scan.ply"), "--layout", str(root / "flat" / "layout.yaml"),
                 "--rooms", str(root / "flat" / "rooms.png"), "--names", str(root / "flat" / "names.json"),
                 "-o", str(serial), "--intermediate", "-q"]) == 0
    assert records["east"]["status"] == "labelled" and records["east"]["verdict"] == "accepted"
    assert (out / "east" / "east.ply").read_bytes() == serial.read_bytes()
    assert (out / "east" / "east_map.png").read_bytes() == serial.with_name("east_map.png").read_bytes()
    batch_json, serial_json = (json.loads(p.read_text()) for p in (out / "east" / "east.json", serial.with_suffix(".json")))
    for summary in (batch_json, serial_json):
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

    result = run_batch(path, out, workers=1, progress=False, log=lambda _: None)
    assert sorted(result.skipped) == sorted(done)
    records = {r["id"]: r for r in result.records}
    assert all(r["status"] == "labelled" for r in records.values())
    for i, record in done.items():  # untouched: same run, same worker
        assert records[i] == record == json.loads((out / i / "_batch.json").read_text())
    assert not list(out.glob(".*.partial"))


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


@pytest.mark.parametrize("text, problem", [
    ("id,mesh,layout,colour\na,a.ply,p.yaml,red\n", "unknown column(s) colour"),
    ("id,mesh,layout\na,a.ply,p.yaml\na,b.ply,p.yaml\n", "line 3: id 'a' already used in line 2"),
    ("id,mesh,layout\na,a.ply,\n", "line 2: no layout"),
    ("mesh,layout,options\na.ply,p.yaml,force=maybe\n", "force must be true or false"),
    ("mesh,layout,floor\na.ply,p.yaml,f\nb.ply,q.yaml,f\n", "floor 'f' already has layout"),
])
def test_bad_manifest_is_one_error_naming_the_row(tmp_path, text, problem):
    path = tmp_path / "m.csv"
    path.write_text(text)
    with pytest.raises(MeshmapError, match=None) as err:
        read_manifest(path)
    assert problem in str(err.value) and str(path) in str(err.value)
