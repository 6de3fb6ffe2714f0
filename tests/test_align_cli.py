"""``meshmap align`` and ``meshmap map-points`` from the command line, including bad input:
one line naming the problem, exit code != 0, nothing half written."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from meshmap.align import Alignment, SearchConfig
from meshmap.cli import main
from test_align_synthetic import RES, office_layout, scan


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    d = tmp_path_factory.mktemp("maps")
    layout = office_layout()
    s = scan(layout, 130.0, scale=1.2, bend=4.0, keep_x=(0.1, 0.8), clutter=5)
    sensor_png, _ = s.sensor.save(d / "sensor.png")
    layout_png, _ = layout.save(d / "layout.png")
    return d, s, sensor_png, layout_png


def _fails(capsys, argv, out_dir, *needles):
    code = main(argv)
    err = capsys.readouterr().err.strip()
    assert code != 0
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err
    assert [p.name for p in out_dir.iterdir()] == [] if out_dir.exists() else True
    return err


def test_align_writes_alignment_and_overlay_and_prints_summary(maps, tmp_path, capsys):
    d, s, sensor_png, layout_png = maps
    out, overlay = tmp_path / "a.json", tmp_path / "overlay.png"
    assert main(["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out), "--overlay", str(overlay)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["accepted"] is True
    data = json.loads(out.read_text())
    assert data["format"] == "meshmap-alignment" and data["version"] == 1
    assert np.asarray(data["similarity"]).shape == (3, 3)
    assert len(data["control_points"]["source"]) == len(data["control_points"]["destination"]) > 10
    assert np.asarray(data["warp"]["triangles"]).shape[1] == 3
    assert data["inputs"]["sensor"]["resolution"] == RES and data["inputs"]["layout"]["shape"] == list(office_layout().shape)
    assert {"global", "nonrigid_and_verdict"} <= set(data["timings"])
    assert data["parameters"]["optimize"]["sigma_f"] == [1.0, 0.15]
    assert data["parameters"]["search"]["scale_range"] == list(SearchConfig().scale_range)
    import cv2

    picture, (h, w) = cv2.imread(str(overlay)), office_layout().shape
    assert picture.shape[1] == w and picture.shape[0] > h      # the layout, a legend band below


def test_align_on_images_imports_only_what_it_uses(maps, tmp_path):
    """Start-up is most of the command's second: ``meshmap align`` on two images loads neither the mesh,
    report, batch and drawing libraries nor YAML, tqdm or the overlay, nor scipy and scikit-image (a third of
    a second: OpenCV and numpy triangulate, correlate and thin); and every OpenBLAS copy loads with one
    thread (no idle worker spinning beside the imports)."""
    d, s, sensor_png, layout_png = maps
    argv = ["align", str(sensor_png), str(layout_png), "-o", str(tmp_path / "a.json"),
            "--src-resolution", str(RES), "--dst-resolution", str(RES)]
    loaded = {}
    for name, run in (("cli", ""), ("align", f"assert main({argv!r}) == 0")):
        code = (f"import sys\nfrom meshmap.cli import main\n{run}\nprint(' '.join(sys.modules))\n"
                "from threadpoolctl import threadpool_info\n"
                "print({i['num_threads'] for i in threadpool_info() if i['internal_api'] == 'openblas'})")
        env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
        assert proc.returncode == 0, proc.stderr
        *_, modules, threads = proc.stdout.splitlines()  # after what the command prints
        loaded[name] = set(modules.split())
        assert threads in ("{1}", "set()"), threads
    assert not {m.split(".")[0] for m in loaded["cli"]} & {"scipy", "skimage", "threadpoolctl", "yaml"}
    heavy = {"trimesh", "dask", "distributed", "ezdxf", "svgelements", "shapely", "embreex", "yaml", "tqdm", "scipy",
             "skimage"}
    assert not {m.split(".")[0] for m in loaded["align"]} & heavy
    ours = {m for m in loaded["align"] if m.startswith("meshmap.")}
    assert not {m for m in ours if m.startswith(("meshmap.label", "meshmap.report", "meshmap.batch", "meshmap.convert",
                                                 "meshmap.transfer", "meshmap.layouts.svg", "meshmap.layouts.dxf"))}
    assert "meshmap.align.overlay" not in ours and "meshmap.align.pipeline" in ours


def test_map_points_forward_and_inverse(maps, tmp_path, capsys):
    d, s, sensor_png, layout_png = maps
    out = tmp_path / "a.json"
    assert main(["align", str(sensor_png), str(layout_png), "--src-resolution", str(RES), "--dst-resolution", str(RES),
                 "-o", str(out)]) == 0
    capsys.readouterr()
    p = np.argwhere(s.sensor.occupied)[::50, ::-1].astype(float)
    csv_in = tmp_path / "in.csv"
    csv_in.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in p) + "\n")
    assert main(["map-points", str(out), str(csv_in), "-o", str(tmp_path / "fwd.csv")]) == 0
    q = np.loadtxt(tmp_path / "fwd.csv", delimiter=",", skiprows=1)
    assert np.percentile(np.linalg.norm(q - s.truth(p), axis=1), 95) < 3.0  # a bent map: within three cells
    assert np.allclose(q, Alignment.load(out).forward(p), atol=1e-5)
    assert main(["map-points", str(out), str(tmp_path / "fwd.csv"), "--inverse"]) == 0
    back = np.loadtxt(capsys.readouterr().out.splitlines()[1:], delimiter=",")
    assert np.abs(back - p).max() < 1e-3


def test_unreadable_image(maps, tmp_path, capsys):
    d, *_ = maps
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png at all")
    out_dir = tmp_path / "out"
    _fails(capsys, ["align", str(bad), str(d / "layout.yaml"), "--src-resolution", "0.05", "-o", str(out_dir / "a.json")],
           out_dir, "bad.png", "not a readable image")


def test_map_without_occupied_cells(maps, tmp_path, capsys):
    d, s, *_ = maps
    empty = s.sensor.grid.copy()
    empty[empty == 0] = 254
    from meshmap.occupancy import OccupancyMap

    path, _ = OccupancyMap(empty, RES).save(tmp_path / "empty.png")
    out_dir = tmp_path / "out"
    _fails(capsys, ["align", str(path.with_suffix(".yaml")), str(d / "layout.yaml"), "-o", str(out_dir / "a.json"),
                    "--overlay", str(out_dir / "o.png")], out_dir, "no occupied cells")


def test_map_too_small_to_align(maps, tmp_path, capsys):
    d, *_ = maps
    from meshmap.occupancy import OccupancyMap

    grid = np.full((12, 12), 254, np.uint8)
    grid[3:6, 3:6] = 0
    path, _ = OccupancyMap(grid, RES).save(tmp_path / "tiny.png")
    out_dir = tmp_path / "out"
    _fails(capsys, ["align", str(path.with_suffix(".yaml")), str(d / "layout.yaml"), "-o", str(out_dir / "a.json")],
           out_dir, "too small to align")


def test_with_both_inputs_bad_the_first_problem_is_said(maps, tmp_path, capsys):
    """A sensor map too small to align beside a plan that cannot be read: the plan's problem, as ever (the sensor's
    side is prepared while the plan is read); beside a plan too small as well: the sensor map's, named first."""
    from meshmap.occupancy import OccupancyMap

    grid = np.full((12, 12), 254, np.uint8)
    grid[3:6, 3:6] = 0
    tiny, _ = OccupancyMap(grid, RES).save(tmp_path / "tiny.png")
    small, _ = OccupancyMap(grid, RES).save(tmp_path / "small_plan.png")
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png at all")
    out_dir = tmp_path / "out"
    for plan, needles in ((bad, ("bad.png",)), (small.with_suffix(".yaml"), ("tiny.yaml", "too small to align"))):
        err = _fails(capsys, ["align", str(tiny.with_suffix(".yaml")), str(plan), "-o", str(out_dir / "a.json")],
                     out_dir, *needles)
        assert "small_plan" not in err


def test_alignment_of_another_format_version(maps, tmp_path, capsys):
    d, *_ = maps
    out = tmp_path / "a.json"
    assert main(["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out), "--no-nonrigid"]) == 0
    capsys.readouterr()
    data = json.loads(out.read_text())
    data["version"] = 2
    out.write_text(json.dumps(data))
    (tmp_path / "in.csv").write_text("1,2\n")
    out_dir = tmp_path / "out"
    _fails(capsys, ["map-points", str(out), str(tmp_path / "in.csv"), "-o", str(out_dir / "p.csv")], out_dir,
           "version 2")


def test_bad_points_csv_and_bad_scale_range(maps, tmp_path, capsys):
    d, *_ = maps
    out = tmp_path / "a.json"
    assert main(["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out), "--no-nonrigid"]) == 0
    capsys.readouterr()
    (tmp_path / "in.csv").write_text("x,y\n1,2\n3,oops\n")
    out_dir = tmp_path / "out"
    _fails(capsys, ["map-points", str(out), str(tmp_path / "in.csv"), "-o", str(out_dir / "p.csv")], out_dir, "line 3")
    (tmp_path / "in.csv").write_text("\n\nx,y\n\n1,2\n , \n3,4\n\n5,oops\n")  # blank lines count
    _fails(capsys, ["map-points", str(out), str(tmp_path / "in.csv"), "-o", str(out_dir / "p.csv")], out_dir,
           "line 9:", "5,oops")
    (tmp_path / "in.csv").write_text("x,y\n1,2\nnan,4\n")  # was mapped to nan,nan without a word
    _fails(capsys, ["map-points", str(out), str(tmp_path / "in.csv"), "-o", str(out_dir / "p.csv")], out_dir,
           "line 3:", "nan,4")
    _fails(capsys, ["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out_dir / "a.json"),
                    "--scale-range", "2", "1"], out_dir, "--scale-range")


def test_the_command_line_parser_does_not_import_the_numerics():
    import subprocess
    import sys

    code = ("import sys, meshmap.align.commands, meshmap.align; "
            "heavy = [m for m in ('threadpoolctl', 'meshmap.align.pipeline', 'meshmap.align.alignment', "
            "'meshmap.align.warp', 'meshmap.align.global_search') if m in sys.modules]; "
            "from meshmap.align import align, Alignment, AlignConfig, SearchConfig; "
            "print(heavy, align.__module__, Alignment.__name__, AlignConfig().search == SearchConfig())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["[]", "meshmap.align.pipeline", "Alignment", "True"]


@pytest.mark.parametrize("breakage, needle", [
    (lambda d: d["warp"].update(nodes=[[0, 0], [5, 5]], displacements=[[0, 0], [0, 0]]), "at least 3 nodes"),
    (lambda d: d["warp"].update(nodes=[[0, 0, 1]] * 40, displacements=[[0, 0, 1]] * 40), "warp nodes"),
    (lambda d: (d["warp"].update(nodes=[[k, k] for k in range(40)], displacements=[[0, 0]] * 40),
                d["control_points"].update(source=[], destination=[])), "triangulation"),
    (lambda d: d["warp"].update(displacements=d["warp"]["displacements"][:-1]), "warp displacements"),
    (lambda d: d.update(similarity=[[1, 0], [0, 1]]), "similarity"),
    (lambda d: d.update(similarity="abc"), "similarity"),
    (lambda d: d["warp"].update(nodes=[[0, 0], [1]]), "warp nodes"),
    (lambda d: d["control_points"].update(source=[[1, 2, 3]]), "control points"),
    (lambda d: d.pop("src_shape"), "src_shape"),
])
def test_broken_alignment_file_is_refused_in_one_line(maps, tmp_path, capsys, breakage, needle):
    d, *_ = maps
    out = tmp_path / "a.json"
    assert main(["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out), "--no-nonrigid"]) == 0
    capsys.readouterr()
    data = json.loads(out.read_text())
    breakage(data)
    out.write_text(json.dumps(data))
    (tmp_path / "in.csv").write_text("1,2\n")
    out_dir = tmp_path / "out"
    _fails(capsys, ["map-points", str(out), str(tmp_path / "in.csv"), "-o", str(out_dir / "p.csv")], out_dir,
           "a.json", "broken meshmap-alignment file", needle)


def test_scale_range_default_comes_from_the_search_config():
    import argparse

    from meshmap.align import SearchConfig, commands

    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    commands.add_commands(sub)
    assert parser.parse_args(["align", "s.yaml", "l.yaml", "-o", "a.json"]).scale_range is None  # filled in by _align
    (lo, hi), (known_lo, known_hi) = SearchConfig().scale_range, SearchConfig().known_scale_range
    assert f"(default {lo:g} {hi:g}; {known_lo:g} {known_hi:g} for a DXF or SVG" in " ".join(
        sub.choices["align"].format_help().split())


def test_saved_triangles_must_be_the_warp_nodes_triangulation(maps, tmp_path, capsys):
    d, *_ = maps
    out = tmp_path / "a.json"
    assert main(["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["ascent_iterations"] and all(n >= 1 for n in summary["ascent_iterations"])
    data = json.loads(out.read_text())
    assert [a["iterations"] for a in data["ascents"]] == summary["ascent_iterations"]
    assert Alignment.load(out).ascents == data["ascents"]
    (tmp_path / "in.csv").write_text("1,2\n")
    out_dir = tmp_path / "out"
    for triangles, needle in ((data["warp"]["triangles"][1:], "not the Delaunay"), ([[0, 1]], "warp triangles"),
                              (None, "triangles")):
        broken = json.loads(out.read_text())
        if triangles is None:
            del broken["warp"]["triangles"]
        else:
            broken["warp"]["triangles"] = triangles
        (tmp_path / "b.json").write_text(json.dumps(broken))
        _fails(capsys, ["map-points", str(tmp_path / "b.json"), str(tmp_path / "in.csv"), "-o", str(out_dir / "p.csv")],
               out_dir, "b.json", needle)


@pytest.mark.parametrize("where", ["output", "overlay", "overlay_jpgx"])
def test_output_that_is_a_directory_or_no_png_is_refused_in_one_line(maps, tmp_path, capsys, where):
    """Was a traceback (OpenCV has no .jpgx writer) or an error naming the temporary file."""
    d = maps[0]
    out_dir = tmp_path / "out"
    (tmp_path / "taken").mkdir()
    out, overlay = str(out_dir / "a.json"), str(out_dir / "o.png")
    if where == "output":
        out = str(tmp_path / "taken")
    elif where == "overlay":
        overlay = str(tmp_path / "taken")
    else:
        overlay = str(out_dir / "o.jpgx")
    err = _fails(capsys, ["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", out, "--overlay", overlay],
                 out_dir)
    assert ("taken" if where != "overlay_jpgx" else "o.jpgx") in err and ".partial" not in err


@pytest.mark.parametrize("hint", [["--near", "nan", "1"], ["--near", "1", "1", "inf"], ["--rotation", "inf"],
                                  ["--rotation", "90", "nan"]])
def test_hints_that_are_not_finite_numbers_are_refused(maps, tmp_path, capsys, hint):
    """--rotation inf was a traceback; --near nan 1 ran the search with a NaN centre."""
    d = maps[0]
    out_dir = tmp_path / "out"
    _fails(capsys, ["align", str(d / "sensor.yaml"), str(d / "layout.yaml"), "-o", str(out_dir / "a.json"), *hint],
           out_dir, hint[0])


def test_align_says_why_it_rejects_and_what_a_user_who_knows_the_place_can_do(maps, tmp_path, capsys):
    """A scan of another building: ALIGNMENT.json says rejected, and stderr says so in one line that names the
    way on for a user who knows where the scan was made (--near X Y --force)."""
    from test_align_synthetic import pavilion_layout

    d, *_ = maps
    s = scan(pavilion_layout(), 10.0, scale=1.0, keep_x=(0.0, 0.7))
    s.sensor.save(tmp_path / "pavilion_scan.png")
    out = tmp_path / "a.json"
    assert main(["align", str(tmp_path / "pavilion_scan.yaml"), str(d / "layout.yaml"), "-o", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert json.loads(out.read_text())["status"] == "rejected"
    said = [line for line in err if "rejected" in line]
    assert len(said) == 1 and "--near X Y --force" in said[0] and "--rotation DEG" in said[0], err
    best = max((h["placement"] for h in json.loads(out.read_text())["hypotheses"] if "placement" in h),
               key=lambda p: p["score"])  # the best judged is listed first
    assert f"judged: ({best['x']:.1f}, {best['y']:.1f}) m at {best['rotation_deg']:.0f} deg" in said[0], err
