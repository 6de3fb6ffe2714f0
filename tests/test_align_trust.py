"""Trust in the alignment on buildings it was not developed on: partial scans, symmetric floors, other
buildings, other drawing conventions (generated ground truth)."""

from __future__ import annotations

import numpy as np
import pytest

from meshmap.align import AlignConfig, align
from test_align_synthetic import RES, l_flat_layout, room_part, scan


def rms_error(alignment, s) -> float:
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    return float(np.sqrt(np.mean(np.sum((alignment.forward(p) - s.truth(p)) ** 2, axis=1)))) * RES


@pytest.mark.parametrize("angle", [30.0, 250.0])
def test_scan_of_part_of_one_room_lands_in_that_room(angle):
    """58 % of an L-shaped living room, nothing else: its free space must not fit a smaller room beside it."""
    flat = l_flat_layout()
    s = scan(room_part(flat, (50, 50), 0.58), angle, scale=1.0, seed=1)
    a = align(s.sensor, flat, AlignConfig(nonrigid=False))
    assert rms_error(a, s) < 0.1
    assert a.summary()["scale"] == pytest.approx(1.0, abs=0.03)
