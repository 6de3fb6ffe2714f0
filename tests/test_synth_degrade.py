"""meshmap.synth.degrade against ground truth: a clean map's walls, free space and truth, and what each fault
may change."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from meshmap.align import align
from meshmap.convert import convert
from meshmap.label import mesh_to_pixels
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from meshmap.synth import WALL, ScanConfig, SensorNoise, apartment_plan, degrade, generate_scan

NONE = SensorNoise.at(0.0)


def noise(**amounts) -> SensorNoise:
    """No fault but the ones given."""
    return SensorNoise(**{**vars(NONE), **amounts})


def closed_room() -> OccupancyMap:
    """A 6 m x 4 m room with 1 px walls at 0.05 m, unknown all around: free space can only leak out."""
    grid = np.full((160, 200), UNKNOWN, np.uint8)
    cv2.rectangle(grid, (40, 40), (160, 120), FREE, -1)
    cv2.rectangle(grid, (40, 40), (160, 120), OCCUPIED, 1)
    return OccupancyMap(grid, 0.05)


@pytest.fixture(scope="module")
def flat():
    """A converted scan of a whole small flat, and its truth: wall vertices in sensor px and in layout px."""
    plan = apartment_plan(1, width=9.0, depth=7.0)
    scan = generate_scan(plan, ScanConfig(seed=5, scanned_rooms="all"))
    sensor = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    wall = np.flatnonzero(scan.kind == WALL)[::7]
    return (sensor, plan.layout_map(), mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]),
            plan.layout_map().world_to_pixel(scan.true_xy[wall]))


def test_level_zero_returns_the_map_unchanged(flat):
    sensor = flat[0]
    out = degrade(sensor, NONE, seed=3)
    assert np.array_equal(out.grid, sensor.grid)
    assert (out.resolution, out.origin) == (sensor.resolution, sensor.origin)


def test_same_seed_same_map_another_seed_another(flat):
    sensor = flat[0]
    a, b, c = (degrade(sensor, SensorNoise(), seed=s) for s in (1, 1, 2))
    assert np.array_equal(a.grid, b.grid) and not np.array_equal(a.grid, c.grid)


def test_a_higher_level_changes_more(flat):
    sensor = flat[0]
    changed = [int((degrade(sensor, SensorNoise.at(level), seed=4).grid != sensor.grid).sum())
               for level in (0.25, 0.5, 1.0)]
    assert 0 < changed[0] < changed[1] < changed[2]


def test_dropout_removes_its_share_of_the_wall_length_in_runs(flat):
    sensor = flat[0]
    out = degrade(sensor, noise(dropout=0.3, dropout_run=1.5), seed=1)
    gone = sensor.occupied & ~out.occupied
    assert gone.sum() / sensor.occupied.sum() == pytest.approx(0.3, abs=0.01)
    n, _ = cv2.connectedComponents(gone.astype(np.uint8), connectivity=8)
    assert gone.sum() / (n - 1) * sensor.resolution > 0.5  # m per missing run: runs, not scattered cells
    assert np.all(out.grid[gone] == UNKNOWN)  # an unseen wall: nothing seen through it


def test_free_space_leaks_only_through_see_through_walls_and_within_range():
    room = closed_room()
    inside = cv2.dilate(room.free.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0  # the room and its walls
    unseen = degrade(room, noise(dropout=0.5, leak_range=1.5), seed=2)
    assert not (unseen.free & ~room.free).any()  # walls missing but there stop the rays
    leaky = degrade(room, noise(window=0.2, leak_range=1.5), seed=2)
    out = leaky.free & ~inside
    assert out.sum() > 200  # fans of free space beyond the windows ...
    reach = cv2.distanceTransform((~room.free).astype(np.uint8), cv2.DIST_L2, 5) * room.resolution
    assert reach[out].max() <= 1.5 + room.resolution  # ... no farther than the range from the room
    assert np.array_equal(leaky.occupied, room.occupied)  # the windows' frames stay


def test_clutter_and_holes_land_on_free_cells_only(flat):
    sensor = flat[0]
    out = degrade(sensor, noise(clutter=0.05, holes=0.03, clutter_at_walls=0.7), seed=6)
    changed = out.grid != sensor.grid
    assert np.all(sensor.free[changed])
    assert changed.sum() / sensor.free.sum() == pytest.approx(0.08, abs=0.005)
    to_wall = cv2.distanceTransform((~sensor.occupied).astype(np.uint8), cv2.DIST_L2, 5)
    clutter = out.occupied & ~sensor.occupied
    assert np.median(to_wall[clutter]) < 0.5 * np.median(to_wall[sensor.free])  # furniture stands at the walls


def test_no_global_motion_walls_stay_within_the_jitter(flat):
    """Every wall cell not dropped has an occupied cell within the jitter; the truth stays where it was."""
    sensor, _, src, _ = flat
    strong = SensorNoise.at(1.0)
    out = degrade(sensor, noise(**{**vars(strong), "dropout": 0.0}), seed=7)
    to_occupied = cv2.distanceTransform((~out.occupied).astype(np.uint8), cv2.DIST_L2, 5)
    assert to_occupied[sensor.occupied].max() <= sensor.metres_to_pixels(strong.jitter) + 1.5
    ij = np.rint(src).astype(int)
    near = to_occupied[ij[:, 1], ij[:, 0]] * sensor.resolution
    before = cv2.distanceTransform((~sensor.occupied).astype(np.uint8), cv2.DIST_L2, 5)[ij[:, 1], ij[:, 0]]
    assert np.median(near) <= np.median(before) * sensor.resolution + 1e-9  # thickened, not moved away


def test_degraded_scan_still_aligns_within_0_3_m(flat):
    sensor, layout, src, dst = flat
    a = align(degrade(sensor, SensorNoise(), seed=8), layout)
    rms = np.sqrt(np.mean(np.sum((a.forward(src) - dst) ** 2, axis=1))) * layout.resolution
    assert rms < 0.3
