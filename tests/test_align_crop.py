"""align() works on both maps cut to what they hold: the result is that of the whole maps."""

from __future__ import annotations

import numpy as np

from meshmap.align import align
from meshmap.occupancy import UNKNOWN, OccupancyMap
from test_align_synthetic import office_layout, scan


def padded(m: OccupancyMap, top: int, left: int, bottom: int, right: int) -> OccupancyMap:
    grid = np.pad(m.grid, ((top, bottom), (left, right)), constant_values=UNKNOWN)
    return OccupancyMap(grid, m.resolution)


def test_empty_margins_around_either_map_change_nothing_but_the_pixel_offsets():
    office = office_layout()
    s = scan(office, 60.0, scale=1.1, bend=6.0, keep_x=(0.0, 0.8), clutter=10)
    a = align(s.sensor, office)
    b = align(padded(s.sensor, 96, 32, 400, 0), padded(office, 64, 128, 0, 500))
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    assert b.src_shape == (s.sensor.shape[0] + 496, s.sensor.shape[1] + 32)
    assert b.dst_shape == (office.shape[0] + 64, office.shape[1] + 628)
    assert np.abs(b.forward(p + [32, 96]) - [128, 64] - a.forward(p)).max() < 0.25  # px: the coarse grid moves
    q = np.argwhere(office.occupied)[:, ::-1].astype(float)
    assert np.abs(b.inverse(q + [128, 64]) - [32, 96] - a.inverse(q)).max() < 0.25
    assert a.accepted == b.accepted and abs(a.nonrigid["kept"] - b.nonrigid["kept"]) < 0.05
