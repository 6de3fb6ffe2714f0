"""Room names from a DXF drawing's TEXT and MTEXT, through segment and label."""

from __future__ import annotations

import json

import numpy as np
import pytest

from meshmap.cli import main

ezdxf = pytest.importorskip("ezdxf")


def _plan(path):
    """Two rooms in millimetres, 8 x 5 m and 6 x 5 m, a door between them; names as TEXT and MTEXT."""
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (14000, 0), (14000, 5000), (0, 5000)], close=True, dxfattribs={"layer": "WALLS"})
    msp.add_line((8000, 0), (8000, 2000), dxfattribs={"layer": "WALLS"})
    msp.add_line((8000, 3000), (8000, 5000), dxfattribs={"layer": "WALLS"})
    msp.add_text("Kitchen", dxfattribs={"layer": "TEXT", "insert": (3000, 2500)})
    msp.add_mtext("Office", dxfattribs={"layer": "TEXT", "insert": (11000, 2500)})
    doc.saveas(path)
    return path


def test_segment_names_rooms_from_dxf_text(tmp_path):
    out = tmp_path / "rooms.png"
    assert main(["segment", str(_plan(tmp_path / "plan.dxf")), "-o", str(out), "--resolution", "0.05"]) == 0
    rooms = json.loads(out.with_suffix(".json").read_text())["rooms"]
    named = {r["name"]: r for r in rooms if r["name"]}
    assert set(named) == {"Kitchen", "Office"}
    assert named["Kitchen"]["centroid"][0] < named["Office"]["centroid"][0]  # kitchen on the left (x grows right)
    assert named["Kitchen"]["area_m2"] == pytest.approx(40, rel=0.1)
    assert named["Office"]["area_m2"] == pytest.approx(30, rel=0.1)


def test_dxf_names_land_where_the_walls_are(tmp_path):
    from meshmap.layouts import LayoutOptions, read_layout

    plan = read_layout(_plan(tmp_path / "plan.dxf"), LayoutOptions(0.05))
    layout, points = plan.map, plan.texts
    # the kitchen label is 3 m right of the outer wall and 2.5 m above it
    wall_col = np.flatnonzero(layout.occupied[layout.shape[0] // 2])[0]
    assert points["Kitchen"][0] - wall_col == pytest.approx(3.0 / 0.05, abs=1.5)
    bottom_row = np.flatnonzero(layout.occupied[:, layout.shape[1] // 4])[-1]
    assert bottom_row - points["Kitchen"][1] == pytest.approx(2.5 / 0.05, abs=1.5)
