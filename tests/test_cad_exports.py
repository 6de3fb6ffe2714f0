"""Generated floors exported as CAD programs draw plans (meshmap.synth.exports), read back against their truth."""

from __future__ import annotations

import numpy as np
import pytest

from meshmap.layouts import LayoutOptions, read_layout
from meshmap.layouts.texts import parse_label
from meshmap.synth import apartment_plan
from meshmap.synth.exports import CONVENTIONS, TURN, export_plan, plan_vectors
from meshmap.transfer.layout_rooms import layout_rooms

pytest.importorskip("ezdxf")


@pytest.fixture(scope="module")
def flat():
    return apartment_plan(2, width=9.0, depth=7.0)  # six rooms off a hall, doors in corners: rooms merge easily


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_an_exported_flat_reads_as_its_plan_and_names_every_room(tmp_path, flat, convention):
    """Each export is read with its units, its inside within 2 % of the plan's (a DXF's wall lines are its
    faces: before, their 0.05 m drawn width took half of it off every face, 2-4 %) and its walls' faces within
    10 % of the plan's length, and every room segmented
    and named as the plan names it: with no room outlines
    (weights-cm, block-rotated, plain-svg) the doors drawn close the rooms for segmentation (the hall, living
    room, kitchen and bathroom were one room before), and the plan drawn as one block labels its rooms."""
    path, to_drawing = export_plan(flat, convention, tmp_path / "flat")
    layout = read_layout(path, LayoutOptions())
    assert layout.scale_known
    truth = flat.inside.sum() * flat.resolution ** 2
    assert layout.inside.sum() * layout.map.resolution ** 2 == pytest.approx(truth, rel=0.02)
    # the walls' faces as long as the plan's: a solid hatch read as no walls had none, swings read as walls more
    faces = flat.layout_map().occupied.sum() * flat.resolution
    if convention == "block-rotated":  # a face turned 30 degrees is a run of pixels cos 30 of its length long
        faces *= np.cos(np.radians(TURN))
    assert layout.map.occupied.sum() * layout.map.resolution == pytest.approx(faces, rel=0.1)
    rooms = layout_rooms(layout)
    named = []
    for name, _, middle in plan_vectors(flat)[2]:
        x, y = (layout.drawing_to_pixel @ np.r_[to_drawing(middle[None])[0], 1.0])[:2]
        room = int(rooms.labels[int(round(y)), int(round(x))])
        label = parse_label(name)
        named.append(room > 0 and (rooms.numbers.get(room, ""), rooms.names.get(room, "")) ==
                     (label.number, label.name))
    assert all(named), (convention, named, rooms.warnings)


def test_a_scan_aligns_to_the_rotated_block_export_where_its_truth_says(tmp_path, flat):
    """A scan of part of the flat, aligned to the plan drawn as a block turned 30 degrees: accepted within
    0.1 m of its truth (the truth's layout-frame metres through the export's map to drawing units)."""
    from meshmap.align import AlignConfig, align
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.synth import WALL, ScanConfig, generate_scan

    scan = generate_scan(flat, ScanConfig(seed=3, scanned_fraction=(0.6, 0.8)))
    sensor = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    path, to_drawing = export_plan(flat, "block-rotated", tmp_path / "flat")
    layout = read_layout(path, LayoutOptions())
    a = align(sensor, layout.map, AlignConfig().for_layout(layout.scale_known))
    wall = np.flatnonzero(scan.kind == WALL)[::10]
    src = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall])
    dst = np.c_[to_drawing(scan.true_xy[wall]), np.ones(len(wall))] @ layout.drawing_to_pixel.T
    error = np.sqrt(np.mean(np.sum((a.forward(src) - dst[:, :2]) ** 2, 1))) * layout.map.resolution
    assert a.status == "accepted" and error < 0.1


def test_a_courtyard_walled_in_and_named_by_nothing_is_outside_and_named_it_is_a_room(tmp_path):
    """The five-fold floor's courtyard, white and walled in by its ring of rooms in a DXF, reached by no door:
    outside (read as inside it was 14 % more floor); with a name printed in it, a room."""
    import ezdxf

    from meshmap.synth.plans import pentagon_plan

    plan = pentagon_plan()
    path, to_drawing = export_plan(plan, "aia-m", tmp_path / "pentagon")
    middle = plan.layout_map().pixel_to_world(np.array([[plan.shape[1] / 2, plan.shape[0] / 2]]))  # the court's
    layout = read_layout(path, LayoutOptions())
    x, y = (layout.drawing_to_pixel @ np.r_[to_drawing(middle)[0], 1.0])[:2].round().astype(int)
    truth = plan.inside.sum() * plan.resolution ** 2
    assert layout.inside.sum() * layout.map.resolution ** 2 == pytest.approx(truth, rel=0.02)
    assert not layout.inside[y, x] and layout.outside[y, x]
    assert any("walled in, reached by no door" in n for n in layout.notes)
    doc = ezdxf.readfile(path)
    doc.modelspace().add_text("Courtyard", dxfattribs={"layer": "A-AREA-IDEN", "insert": tuple(to_drawing(middle)[0]),
                                                       "height": 0.25})
    doc.saveas(tmp_path / "named.dxf")
    named = read_layout(tmp_path / "named.dxf", LayoutOptions())
    rooms = layout_rooms(named)
    assert named.inside[y, x] and rooms.names[int(rooms.labels[y, x])] == "Courtyard"
