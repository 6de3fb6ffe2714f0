"""Bad input to convert: one line naming the file and the problem, non-zero exit, nothing written."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshmap.cli import main


def _run(tmp_path, capsys, mesh_path):
    out = tmp_path / "out" / "map.png"
    code = main(["convert", str(mesh_path), "-o", str(out), "-q"])
    err = capsys.readouterr().err.strip()
    assert code != 0
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert str(mesh_path) in err
    leftovers = list(out.parent.iterdir()) if out.parent.exists() else []
    assert leftovers == []
    return err


def _box_room(path):
    room = trimesh.creation.box((4.0, 3.0, 2.5))
    room.apply_translation((0, 0, 1.25))
    room.invert()  # normals inward, as a scan from inside
    room = room.subdivide_to_size(0.5)
    room.export(path)
    return path


def test_missing_file(tmp_path, capsys):
    assert "no such file" in _run(tmp_path, capsys, tmp_path / "nope.ply")


def test_png_named_ply(tmp_path, capsys):
    import cv2

    path = tmp_path / "scan.ply"
    cv2.imwrite(str(tmp_path / "x.png"), np.zeros((8, 8), np.uint8))
    (tmp_path / "x.png").rename(path)
    assert "not a readable PLY" in _run(tmp_path, capsys, path)


@pytest.mark.parametrize("encoding", ["binary", "ascii"])
def test_truncated_ply(tmp_path, capsys, encoding):
    full = _box_room(tmp_path / "full.ply")
    if encoding == "ascii":
        trimesh.load(full, process=False).export(full, encoding="ascii")
    data = full.read_bytes()
    path = tmp_path / "cut.ply"
    path.write_bytes(data[: int(len(data) * 0.7)])
    _run(tmp_path, capsys, path)


def test_empty_mesh(tmp_path, capsys):
    path = tmp_path / "empty.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n")
    assert "no faces" in _run(tmp_path, capsys, path)


def test_nan_vertices(tmp_path, capsys):
    mesh = trimesh.load(_box_room(tmp_path / "room.ply"), process=False)
    mesh.vertices[3] = np.nan
    path = tmp_path / "nan.ply"
    mesh.export(path)
    assert "NaN" in _run(tmp_path, capsys, path)


def test_point_cloud(tmp_path, capsys):
    path = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(0).random((100, 3))).export(path)
    assert "point cloud" in _run(tmp_path, capsys, path)


def test_unsupported_extension(tmp_path, capsys):
    path = tmp_path / "scan.xyz"
    path.write_text("1 2 3\n")
    assert "unsupported" in _run(tmp_path, capsys, path)


def test_good_mesh_writes_map_and_yaml(tmp_path):
    import yaml

    path = _box_room(tmp_path / "room.ply")
    out = tmp_path / "out" / "map.pgm"
    assert main(["convert", str(path), "-o", str(out), "-q", "--preview"]) == 0
    meta = yaml.safe_load(out.with_suffix(".yaml").read_text())
    assert meta["image"] == "map.pgm" and meta["resolution"] == 0.05 and meta["mode"] == "trinary"
    assert np.asarray(meta["mesh_to_map"]).shape == (4, 4)
    assert sorted(p.name for p in out.parent.iterdir()) == ["map.pgm", "map.yaml", "map_preview.png"]


@pytest.mark.parametrize("option", [["--resolution", "0"], ["--resolution", "nan"], ["--resolution", "inf"],
                                    ["--heights", "1.2", "-0.5"], ["--heights", "nan"]])
def test_impossible_options(tmp_path, capsys, option):
    path = _box_room(tmp_path / "room.ply")
    out = tmp_path / "out" / "map.png"
    assert main(["convert", str(path), "-o", str(out), "-q", *option]) != 0
    assert "must be positive" in capsys.readouterr().err
    assert not out.parent.exists()


def test_mesh_in_no_plausible_unit_is_refused(tmp_path, capsys):
    mesh = trimesh.load(_box_room(tmp_path / "room.ply"), process=False)
    mesh.apply_scale(1e6)  # a 4 km room in millimetres
    path = tmp_path / "room_um.ply"
    mesh.export(path)
    assert "--unit" in _run(tmp_path, capsys, path)


def test_output_where_a_file_stands_is_one_line_error(tmp_path, capsys):
    path = _box_room(tmp_path / "room.ply")
    (tmp_path / "afile").write_text("")
    assert main(["convert", str(path), "-o", str(tmp_path / "afile" / "map.png"), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "afile" in err and "Traceback" not in err


def _plan(tmp_path):
    import cv2

    plan = np.full((60, 80), 254, np.uint8)
    plan[[5, 54], 5:75] = 0
    plan[5:55, [5, 74]] = 0
    cv2.imwrite(str(tmp_path / "plan.png"), plan)
    return tmp_path / "plan.png"


@pytest.mark.parametrize("out", ["outdir", "rooms.jpg"])
def test_segment_output_not_a_png_is_refused(tmp_path, capsys, out):
    """Not rooms.png silently written beside the directory or the .jpg asked for."""
    plan = _plan(tmp_path)
    (tmp_path / "outdir").mkdir()
    assert main(["segment", str(plan), "--resolution", "0.05", "-o", str(tmp_path / out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and out in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["outdir", "plan.png"]


def test_map_resolution_nan_is_refused(tmp_path, capsys):
    _plan(tmp_path)
    (tmp_path / "plan.yaml").write_text("image: plan.png\nresolution: .nan\norigin: [0, 0, 0]\n")
    assert main(["segment", str(tmp_path / "plan.yaml"), "-o", str(tmp_path / "rooms.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "plan.yaml" in err and "resolution" in err


@pytest.mark.parametrize("option", [["--unit", "100"], ["--unit", "100", "--resolution", "0.5"],
                                    ["--resolution", "0.0001"]])
def test_a_kilometre_room_or_a_billion_cells_is_refused_before_memory_runs_out(tmp_path, capsys, option):
    """A wrong --unit made the 4 m room 400 m wide: the wall histogram asked for gigabytes."""
    path = _box_room(tmp_path / "room.ply")
    out = tmp_path / "out" / "map.png"
    assert main(["convert", str(path), "-o", str(out), "-q", *option]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "room.ply" in err and ("--unit" in err or "resolution" in err)
    assert not out.parent.exists()


def test_a_layout_read_at_a_wrong_resolution_is_refused(tmp_path, capsys):
    """At 1 m per pixel instead of 0.05 the 3.5 m room of the plan is a 70 m one; at 10 m, a 700 m one."""
    plan = _plan(tmp_path)
    assert main(["segment", str(plan), "--resolution", "1", "-o", str(tmp_path / "rooms.png")]) == 0
    capsys.readouterr()
    assert main(["segment", str(plan), "--resolution", "10", "-o", str(tmp_path / "big.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "plan.png" in err and "resolution" in err
    assert not (tmp_path / "big.png").exists()


@pytest.mark.parametrize("name, content, says", [("plan.dwg", b"AC1032\x00\x00", "save it as DXF"),
                                                  ("plan.pdf", b"%PDF-1.4\n", "export it as SVG")])
def test_a_plan_in_a_format_not_read_says_what_to_give_instead(tmp_path, capsys, name, content, says):
    """A DWG or a PDF was taken for a bare image and asked for its resolution; it is named for what it is."""
    plan = tmp_path / name
    plan.write_bytes(content)
    assert main(["segment", str(plan), "--resolution", "0.05", "-o", str(tmp_path / "rooms.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and name in err and says in err and "Traceback" not in err
    assert not (tmp_path / "rooms.png").exists()


def test_the_console_script_exits_with_the_commands_code(tmp_path):
    """``meshmap`` as a process (``meshmap.cli.run``, which skips the exit's search for cycles): an error is one
    line and exit code 2, as :func:`main` returns in-process."""
    import subprocess
    import sys

    missing = tmp_path / "nope.png"
    proc = subprocess.run([sys.executable, "-m", "meshmap.cli", "align", str(missing), str(missing), "-o",
                           str(tmp_path / "a.json")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and str(missing) in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "a.json").exists()
