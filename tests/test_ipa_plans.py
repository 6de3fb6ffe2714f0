"""The drawing reader on the ipa_room_segmentation floor plans (../shared; skipped without it)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import cv2
import numpy as np
import pytest

from meshmap.layouts import LayoutOptions, read_layout

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "ipa_floorplans"
PLANS = sorted(p.stem for p in DATA.glob("*.png") if not p.stem.endswith(("_gt", "_furnitures"))) if DATA.is_dir() else []
pytestmark = pytest.mark.skipif(not PLANS, reason=f"no ipa floor plans at {DATA}")


def _benchmark():
    spec = importlib.util.spec_from_file_location("ipa_plans", Path(__file__).resolve().parents[1] / "benchmarks" / "ipa_plans.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_all_twelve_plans_are_there():
    assert len(PLANS) == 12


@pytest.mark.parametrize("name", PLANS)
def test_plan_reads_as_its_truth_with_walls_round_every_room(name):
    bench = _benchmark()
    plan = read_layout(DATA / f"{name}.png", LayoutOptions(bench.RES))
    truth = bench.truth_rooms(DATA / f"{name}_gt.png")
    rooms = truth > 0
    assert (plan.inside & rooms).sum() >= 0.99 * rooms.sum()           # the truth's rooms are inside
    assert (plan.inside & ~rooms).sum() <= 0.02 * plan.inside.sum()    # and little else (the truth's door lines)
    assert not (plan.outside & rooms).any()
    # every room is bounded by wall surface, not by unknown: at least half its rim (doorways are not walls)
    near = cv2.dilate(plan.map.occupied.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
    rim = rooms & (cv2.erode(truth.astype(np.float32), np.ones((3, 3))) != cv2.dilate(truth.astype(np.float32), np.ones((3, 3))))
    share = np.bincount(truth[rim & near], minlength=truth.max() + 1)[1:] / np.bincount(truth[rim], minlength=truth.max() + 1)[1:]
    assert share.min() >= 0.5, f"room {share.argmin() + 1} has walls along {share.min():.0%} of its rim"


@pytest.mark.parametrize("name", ["office_f", "lab_a_scan"])
def test_plan_with_its_rooms_painted_reads_as_the_grey_plan(tmp_path, name):
    """Every truth room painted in a colour (benchmarks/colour_plans.py, which reads all twelve), as PNG and as
    JPEG: the inside is the grey plan's. Read as grey, office_f painted had no inside (every white pixel a
    pastel) and its walls' greys were taken for free space once the pastels were left out of the histogram."""
    spec = importlib.util.spec_from_file_location(
        "colour_plans", Path(__file__).resolve().parents[1] / "benchmarks" / "colour_plans.py")
    colour = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(colour)
    bench = _benchmark()
    base = read_layout(DATA / f"{name}.png", LayoutOptions(bench.RES))
    painted = colour.paint(cv2.imread(str(DATA / f"{name}.png"), cv2.IMREAD_GRAYSCALE),
                           bench.truth_rooms(DATA / f"{name}_gt.png"), seed=0)
    for suffix, params in ((".png", []), (".jpg", [cv2.IMWRITE_JPEG_QUALITY, 75])):
        cv2.imwrite(str(tmp_path / f"p{suffix}"), painted, params)
        plan = read_layout(tmp_path / f"p{suffix}", LayoutOptions(bench.RES))
        inside, of, walls = colour.compare(base, plan)
        assert inside >= 0.99 and of >= 0.98 and 0.97 <= walls <= 1.03, (suffix, inside, of, walls)
