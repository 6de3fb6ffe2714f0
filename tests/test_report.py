"""The report page: self-contained, its mesh is the labelled PLY's, its legend and pictures are label's."""

from __future__ import annotations

import base64
import json
import re
import shutil

import numpy as np
import pytest
import trimesh

from meshmap.cli import main
from meshmap.report import write_report
from meshmap.report.encode import decode_mesh, encode_mesh, room_index


def embedded(page: str, element: str) -> str:
    return re.search(rf'<script type="[^"]+" id="{element}">(.*?)</script>', page, re.S).group(1)


def test_label_writes_a_self_contained_page_with_the_labelled_mesh(labelled_sample):
    page = labelled_sample.with_suffix(".html").read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", page, re.I)  # nothing fetched
    assert not re.search(r"<(link|iframe)\b|<script[^>]+\bsrc=", page, re.I)
    assert "three.js 0.187.0" in page
    config = json.loads(embedded(page, "meshmap-config"))
    vertices, faces, index = decode_mesh(config["mesh"], embedded(page, "meshmap-mesh"))

    ply = trimesh.load(labelled_sample, process=False)
    room_id = ply.metadata["_ply_raw"]["vertex"]["data"]["room_id"]
    assert np.array_equal(faces, ply.faces)
    assert np.abs(vertices - ply.vertices).max() <= 0.51 * max(config["mesh"]["step"]) + 1e-6
    summary = json.loads(labelled_sample.with_suffix(".json").read_text())
    ids = np.array([0] + [r["id"] for r in summary["legend"]])
    assert np.array_equal(ids[index], room_id)  # every vertex keeps its room
    assert [r["name"] for r in config["rooms"][1:]] == [r["name"] for r in summary["legend"]]


def test_page_shows_the_legend_pictures_verdict_and_timings(labelled_sample):
    page = labelled_sample.with_suffix(".html").read_text()
    summary = json.loads(labelled_sample.with_suffix(".json").read_text())
    for room in summary["legend"]:
        assert f"<td>{room['name']}</td><td>{room['vertices']}</td>" in page
        assert f"<td>{room['area_m2']:.1f}</td>" in page
    pictures = re.findall(r'<img src="data:image/png;base64,([^"]+)"', page)
    on_disk = [labelled_sample.with_name(labelled_sample.stem + s + ".png").read_bytes()
               for s in ("_overlay", "_preview", "_layout_rooms")]
    assert [base64.b64decode(p) for p in pictures] == on_disk
    assert 'class="verdict accepted"' in page and "forward fitness" in page
    assert "convert: rays" in page and "total (meshmap label)" in page


def test_report_command_rebuilds_the_page_from_the_outputs(labelled_sample, tmp_path, capsys):
    rebuilt = tmp_path / "again.html"
    assert main(["report", str(labelled_sample), "-o", str(rebuilt)]) == 0
    assert str(rebuilt) in capsys.readouterr().out
    original, page = labelled_sample.with_suffix(".html").read_text(), rebuilt.read_text()
    drop_mesh = lambda text: re.sub(r'(id="meshmap-(mesh|config)">).*?</script>', r"\1", text, flags=re.S)  # noqa: E731
    assert drop_mesh(page) == drop_mesh(original)  # legend, pictures, verdict, timings, viewer: the same
    a, b = (decode_mesh(json.loads(embedded(p, "meshmap-config"))["mesh"], embedded(p, "meshmap-mesh"))
            for p in (original, page))
    assert np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2]) and np.allclose(a[0], b[0], atol=1e-3)


def test_alternatives_of_an_ambiguous_alignment_are_shown():
    from meshmap.report.page import report_html

    summary = {"legend": [{"id": 3, "name": "hall", "colour": [1, 2, 3], "vertices": 3, "area_m2": 4.0}],
               "unlabelled_vertices": 0, "verdict": "accepted",
               "alignment": {"status": "ambiguous", "fitness_forward": 0.7, "fitness_reverse": 0.6,
                             "alternatives": [{"fitness_forward": 0.69, "rotation_deg": 180.0}]}}
    page = report_html(np.eye(3), np.array([[0, 1, 2]]), np.array([3, 3, 3]), summary, {}, "x.ply")
    assert 'class="verdict ambiguous"' in page and "<h3>Alternatives</h3>" in page and "<td>180</td>" in page


def test_a_300k_face_scan_packs_into_a_few_megabytes():
    from meshmap.synth import ScanConfig, apartment_plan, generate_scan

    scan = generate_scan(apartment_plan(7), ScanConfig(seed=3, face_size=0.045))
    assert len(scan.mesh.faces) > 290_000
    layout, data = encode_mesh(scan.mesh.vertices, scan.mesh.faces, room_index(scan.room, [1, 2, 3, 4, 5, 6]))
    assert len(data) < 3_000_000
    vertices, faces, index = decode_mesh(layout, data)
    assert np.abs(vertices - scan.mesh.vertices).max() < 0.001  # under a millimetre


@pytest.mark.parametrize("problem", ["no json", "no room_id"])
def test_report_of_something_else_is_one_line_error(tmp_path, capsys, problem):
    mesh = tmp_path / "plain.ply"
    trimesh.creation.box().export(mesh)
    if problem == "no room_id":
        mesh.with_suffix(".json").write_text(json.dumps({"legend": []}))
    assert main(["report", str(mesh)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "plain." in err
    assert not mesh.with_suffix(".html").exists()


def test_page_rebuilt_without_the_intermediate_pictures_says_how_to_get_them(labelled_sample, tmp_path):
    for suffix in (".ply", ".json", "_preview.png"):  # what meshmap label writes without --intermediate
        shutil.copy(labelled_sample.with_name(labelled_sample.stem + suffix), tmp_path / f"scan{suffix}")
    page = write_report(tmp_path / "scan.ply")
    assert page == tmp_path / "scan.html"
    text = page.read_text()
    assert len(re.findall(r'<img src="data:image/png', text)) == 1
    assert text.count("meshmap label --intermediate writes it") == 2


def test_an_alignment_accepted_on_the_hint_alone_says_so():
    from meshmap.report.page import report_html

    summary = {"legend": [{"id": 3, "name": "hall", "colour": [1, 2, 3], "vertices": 3, "area_m2": 4.0}],
               "unlabelled_vertices": 0, "verdict": "accepted",
               "alignment": {"status": "accepted", "on_hint": True, "fitness_forward": 0.7, "fitness_reverse": 0.6}}
    page = report_html(np.eye(3), np.array([[0, 1, 2]]), np.array([3, 3, 3]), summary, {}, "x.ply")
    assert 'class="verdict accepted"' in page and "<b>accepted</b> on the hint: the walls the scan saw fit" in page
    page = lambda **changed: report_html(np.eye(3), np.array([[0, 1, 2]]), np.array([3, 3, 3]),  # noqa: E731
                                         {**summary, **changed}, {}, "x.ply")
    assert "on the hint" in page(forced=True) and "--force" not in page(forced=True)  # --force changed nothing
    ambiguous = {**summary["alignment"], "status": "ambiguous", "on_hint": False}
    assert "(labelled anyway: --force)" in page(alignment=ambiguous, forced=True)
    assert "on the hint" not in page(alignment={**summary["alignment"], "on_hint": False})
