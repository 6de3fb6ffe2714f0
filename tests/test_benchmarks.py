"""The benchmarks' own measures against constructed truth, on the aligner's current interfaces (CI runs no
benchmark: ``sensor_noise.py`` stopped at its first map for sessions when the verdict's terms changed)."""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from test_align_synthetic import office_layout, scan

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import heldout  # noqa: E402
import sensor_noise  # noqa: E402


def room_with_a_thick_wall(share: float) -> OccupancyMap:
    """A 6 m x 4 m room at 0.05 m, walls one cell thick, unknown beyond; along the left wall, ``share`` of its rows
    grown 0.3 m solid behind it (6 cells, away from the room)."""
    grid = np.full((120, 200), UNKNOWN, np.uint8)
    cv2.rectangle(grid, (40, 20), (160, 100), FREE, -1)
    cv2.rectangle(grid, (40, 20), (160, 100), OCCUPIED, 1)
    rows = np.arange(21, 100)
    grown = rows[: int(round(share * len(rows)))]
    grid[grown, 34:40] = OCCUPIED
    return OccupancyMap(grid, 0.05)


def test_solidity_is_the_share_of_seen_wall_cells_occupied_a_tenth_of_a_metre_behind():
    """Walls one cell thick: nothing is occupied 0.1 m (2 cells) behind them. Where the left wall is grown solid,
    both of its cells within 0.1 m of the room (the face and the one behind) have an occupied cell 2 cells further
    back; every other wall cell seen has none: the share is those cells over all seen."""
    rim = 2 * 121 + 2 * 79  # the room's wall cells: 121 along the top and bottom, 79 more down either side
    for share in (0.0, 0.25, 1.0):
        grown = int(round(share * 79))  # rows of the left wall grown: their face and the cell behind it are seen
        assert heldout.solidity(room_with_a_thick_wall(share)) == pytest.approx(2 * grown / (rim + grown), abs=1e-9)


def test_sensor_noise_measures_a_scan_at_its_true_pose_as_fitting():
    """``sensor_noise.measure`` with the verdict's current terms: a partial scan of the office at the similarity
    that made it fits (forward and reverse fitness high, no free space contradicting the walls, none outside the
    building); each term and statistic is printed, so each is there."""
    layout = office_layout()
    s = scan(layout, 30.0, scale=1.1, keep_x=(0.0, 0.7))
    m = sensor_noise.measure(s.sensor, sensor_noise.LayoutMaps.of(layout), s.similarity)
    assert set(sensor_noise.TERMS + sensor_noise.STATS) <= set(m)
    assert m["forward"] > 0.8 and m["reverse"] > 0.6 and m["contradiction"] < 0.01 and m["free out"] == 0.0


def test_the_wall_profile_is_the_share_of_face_cells_occupied_at_each_depth_behind():
    """The room's face is its 400 wall cells. Where the left wall is grown 0.3 m (6 cells) behind it, its face
    cells have an occupied cell at every depth up to 0.3 m and none beyond; no other face cell has one. At 1-2
    cells behind that is the grown rows' share of the face exactly; deeper, a grown row next to a corner looks
    across the corner (its way to free space turns towards it) and drops out."""
    depths = tuple(np.arange(1, 9) * 0.05)
    for share in (0.0, 0.25, 1.0):
        grown = int(round(share * 79))
        p = heldout.wall_profile(room_with_a_thick_wall(share), depths)
        assert p[:2] == pytest.approx(grown / 400, abs=1e-9)
        assert np.all((p[2:6] >= max(grown - 2, 0) / 400 - 1e-9) & (p[2:6] <= grown / 400 + 1e-9))
        assert np.all(p[6:] == 0.0)


def test_a_shifted_case_is_the_same_scan_its_cells_and_truth_moved_together():
    """``heldout.py --shift``: the sensor map's cells move right and down by the shift, unknown cells fill what
    they left, and the truth's sensor points move with them, so each still lies on the cell it lay on."""
    m = room_with_a_thick_wall(0.5)
    src = np.argwhere(m.occupied)[::7, ::-1].astype(float)
    case = heldout.Case("room", "room", m, src, src * 2.0)
    moved = heldout.shifted(case, 3)
    assert moved.sensor.shape == (m.shape[0] + 3, m.shape[1] + 3) and moved.sensor.resolution == m.resolution
    assert np.array_equal(moved.sensor.grid[3:, 3:], m.grid) and (moved.sensor.grid[:3] == UNKNOWN).all()
    x, y = moved.src.astype(int).T
    assert moved.sensor.occupied[y, x].all() and np.array_equal(moved.dst, case.dst)
