"""The nonrigid stage keeps its warp only where a measure the ascent did not use says it improved."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np
import pytest

from meshmap.align import AlignConfig, Alignment, align
from meshmap.align.fitness import gradient_map
from meshmap.align.optimize import coherency_weights, coherent_ascent, cross_validation_folds, held_out_gain, warp_share
from meshmap.align.similarity import Similarity
from meshmap.occupancy import OccupancyMap
from test_align_synthetic import Scan, office_layout, scan

PAVILION = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "real_plans" / "dxf" / \
    "barcelona_pavilion_plan.dxf"
ALWAYS = AlignConfig(optimize=dataclasses.replace(AlignConfig().optimize, folds=0))  # the warp, unchecked


@pytest.fixture(scope="module")
def office():
    return office_layout()


def rms_error(mapping, s: Scan) -> float:
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    return float(np.sqrt(np.mean(np.sum((mapping(p) - s.truth(p)) ** 2, 1))))


def with_shelves(s: Scan, layout: OccupancyMap, seed: int) -> OccupancyMap:
    """The scan with furniture along half of its walls' length, 0.2-0.35 m in front of them, in pieces up to
    1 m long (the layout's 20 px blocks, half of them kept): walls the ascent is drawn to."""
    M_d = cv2.distanceTransform((~layout.occupied).astype(np.uint8), cv2.DIST_L2, 5)
    ly, lx = np.nonzero((M_d > 4) & (M_d < 7) & layout.free)
    blocks = np.random.default_rng(seed).random((layout.shape[0] // 20 + 1, layout.shape[1] // 20 + 1)) < 0.5
    kept = blocks[ly // 20, lx // 20]
    ij = np.rint(s.similarity.inverse()(np.c_[lx[kept], ly[kept]].astype(float))).astype(int)
    h, w = s.sensor.shape
    ij = ij[(ij >= 0).all(1) & (ij[:, 0] < w) & (ij[:, 1] < h)]
    occupied, free = s.sensor.occupied.copy(), s.sensor.free.copy()
    ij = ij[free[ij[:, 1], ij[:, 0]]]
    occupied[ij[:, 1], ij[:, 0]] = True
    return OccupancyMap.from_masks(occupied, free & ~occupied, s.sensor.resolution)


def generated_office_scan(seed: int, level: float, noise_seed: int):
    """A generated office (meshmap.synth) scanned with drift (a part of its rooms), converted, given a phone
    sensor's faults at ``level``: the sensor map, the layout, the truth (wall vertices in both, px) and the
    RMS error (m) of a mapping against it."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.synth import WALL, ScanConfig, SensorNoise, degrade, generate_scan, office_plan

    plan = office_plan(seed)
    scan = generate_scan(plan, ScanConfig(seed=seed, scanned_fraction=(0.5, 0.7)))
    sensor = degrade(convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map, SensorNoise.at(level),
                     seed=noise_seed)
    layout = plan.layout_map()
    wall = np.flatnonzero(scan.kind == WALL)[::4]
    src, dst = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    rms = lambda f: float(np.sqrt(np.mean(np.sum((f(src) - dst) ** 2, 1)))) * layout.resolution  # noqa: E731
    return sensor, layout, src, dst, rms


def test_nonrigid_stage_never_worse_than_similarity_on_unbent_map_with_shelves_along_the_walls(office):
    s = scan(office, 30.0, scale=1.0, clutter=10)  # no bend: the similarity is the truth
    sensor = with_shelves(s, office, seed=0)
    unchecked = align(sensor, office, ALWAYS)
    assert rms_error(unchecked.forward, s) > 3 * rms_error(Similarity(unchecked.similarity), s)  # the warp hurts
    a = align(sensor, office)
    assert rms_error(a.forward, s) <= rms_error(Similarity(a.similarity), s) + 0.05
    assert a.nonrigid["kept"] == 0.0
    assert a.summary()["nonrigid"].startswith("similarity kept, because")


def test_nonrigid_stage_is_kept_on_a_bent_map(office, tmp_path):
    s = scan(office, 250.0, scale=0.9, bend=20.0, clutter=10)  # 1 m at the far ends
    a = align(s.sensor, office)
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    best = Similarity.fit(p, s.truth(p))  # the best any similarity can do
    assert a.nonrigid["kept"] == 1.0 and a.summary()["nonrigid"].startswith("nonrigid kept")
    assert rms_error(a.forward, s) < 0.5 * rms_error(best, s)
    assert Alignment.load(a.save(tmp_path / "a.json")).nonrigid == a.nonrigid


def test_held_out_points_follow_their_neighbours_but_never_pull_them():
    rng = np.random.default_rng(0)
    X = rng.uniform(20, 80, (30, 2))
    yy, xx = np.mgrid[0:100, 0:100].astype(np.float32)
    M_g = gradient_map(0.01 * xx - 0.001 * (yy - 50) ** 2)  # a drift right, a pull to row 50
    fold, columns = cross_validation_folds(len(X), 3)
    batch = coherent_ascent(X, M_g, coherency_weights(X, 20.0), step=1.0, min_motion=1e-4, max_iteration=500,
                            columns=columns)
    for f in range(3):
        rest = fold != f
        alone = coherent_ascent(X[rest], M_g, coherency_weights(X[rest], 20.0), 1.0, 1e-4, 500)[0]
        assert np.allclose(batch[1 + f].X[rest], alone.X, atol=1e-3)
    assert np.allclose(batch[0].X, coherent_ascent(X, M_g, coherency_weights(X, 20.0), 1.0, 1e-4, 500)[0].X)


@pytest.mark.parametrize("level", [0.0, 0.5], ids=["clean", "degraded"])
def test_warp_of_a_bent_generated_scan_beats_the_best_similarity(level):
    """A generated office scanned with drift (3 degrees of heading, 2 % of scale end to end), converted, then
    given a phone sensor's faults: the nonrigid result is a quarter nearer its truth (the scan's wall vertices)
    than the best similarity fitted to that truth (4 cm against 7). From the cells next to free space (a cell in
    front of the surface) and with only the paper's 1 m neighbourhood, which furniture in front of the walls
    pulls, it was 6-7 cm."""
    sensor, layout, src, dst, rms = generated_office_scan(5000, level, noise_seed=1)
    a = align(sensor, layout)
    assert a.accepted and rms(a.forward) < 0.75 * rms(Similarity.fit(src, dst))


def test_warp_drifting_where_the_held_out_ascents_did_not_is_dropped():
    """A generated office scanned with drift and given a very noisy sensor's faults (clutter, leaks): the ascent
    with every point drifts along the walls where the folds' ascents, each without a quarter of the points, do
    not, and the held-out points, checked where their fold put them, spoke for a warp that put them elsewhere
    (25 cm worse than its similarity; refused, as it should be). Counted as having lost their walls there, they
    keep the similarity where the warp went unchecked, and the result is no worse than the similarity. (With
    specks taken as walls, the scan of office 5003 showed this; without, its ascents agree.) The search is the one
    without hypotheses of the likeliest scales' own (``SearchConfig.likely``), which left this scan 2.7 m off:
    with them it is placed right (0.08 m), and its warp does not drift."""
    sensor, layout, _, _, rms = generated_office_scan(5001, 1.0, noise_seed=1)
    cfg = AlignConfig(search=dataclasses.replace(AlignConfig().search, likely=0, free_core=None))
    unchecked = align(sensor, layout, dataclasses.replace(cfg, optimize=dataclasses.replace(cfg.optimize,
                                                                                           agreement=np.inf)))
    assert rms(unchecked.forward) > rms(Similarity(unchecked.similarity)) + 0.02  # the check was fooled
    a = align(sensor, layout, cfg)
    assert rms(a.forward) <= rms(Similarity(a.similarity)) + 0.005
    assert a.nonrigid["held_out_unchecked"] > 0 and "from where they were checked" in a.nonrigid["summary"]


def test_held_out_point_the_warp_puts_elsewhere_counts_as_having_lost_its_wall():
    M_d = np.tile(np.abs(np.arange(40.0) - 20), (40, 1)).astype(np.float32)  # a wall along column 20
    Y = np.array([[23.0, 10.0], [23.0, 30.0]])  # both 3 px off it under the similarity ...
    held_out = np.array([[20.0, 10.0], [20.0, 30.0]])  # ... on it where their folds' ascents put them
    assert np.allclose(held_out_gain(M_d, Y, held_out, cap=5.0), [3.0, 3.0])
    # the warp kept agrees with the first's check, slid the second along the wall, far from where it was checked
    assert np.allclose(held_out_gain(M_d, Y, held_out, cap=5.0, unchecked=np.array([False, True])), [3.0, -5.0])


def test_the_free_space_can_veto_a_warp_but_never_speak_for_it_alone():
    """Two groups of held-out points 100 px apart (the region 10 px): the first came 2 px closer to the walls,
    the second 1 px farther; each group's free cells landed ``free_first`` and ``free_second`` px less deep in
    the layout's walls."""
    Y = np.r_[np.zeros((5, 2)), np.full((5, 2), 100.0)]
    gain, off = np.r_[np.full(5, 2.0), np.full(5, -1.0)], np.ones(10)

    def share(free_first: float, free_second: float, region: float | None = 10.0) -> np.ndarray:
        free = np.r_[np.full(5, free_first), np.full(5, free_second)]
        return np.round(warp_share(Y, gain, free, off, Y[[0, 5]], region), 3)

    assert share(0.0, 0.0).tolist() == [1.0, 0.0]  # kept where the points came closer, not elsewhere
    assert share(0.0, 3.0).tolist() == [1.0, 0.0]  # the free cells' 3 px do not outweigh points 1 px farther
    assert share(-3.0, 0.0).tolist() == [0.0, 0.0]  # but 3 px deeper in the walls outweigh points 2 px closer
    assert share(0.0, 0.0, None).tolist() == [1.0, 1.0]  # the whole map at once: the mean gain 0.5 px
    assert share(0.0, 5.0, None).tolist() == [1.0, 1.0]
    assert share(-2.0, 0.0, None).tolist() == [0.0, 0.0]


@pytest.mark.skipif(not PAVILION.is_file(), reason="../shared/data/real_plans is not here")
def test_the_warp_that_slides_free_standing_walls_along_themselves_is_not_kept():
    """A part scan of the Barcelona Pavilion's real DXF (free-standing walls, no rooms), generated as
    benchmarks/heldout.py makes it: the warp slides the walls along themselves, its held-out points come
    2 mm farther from the walls and its free cells 3 mm less deep in them. Adding the two gains kept 66 %
    of that warp, 0.048 m RMS against the similarity's 0.024; the free space alone no longer keeps it."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.synth import WALL, ScanConfig, generate_scan, plan_from_layout

    plan = read_layout(PAVILION, LayoutOptions(resolution=0.05))
    mass = OccupancyMap.from_masks(plan.walls, plan.inside | plan.openings, 0.05, origin=plan.map.origin)
    scan = generate_scan(plan_from_layout(mass), ScanConfig(seed=1402, scanned_fraction=(0.5, 0.7)))
    sensor = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    wall = np.flatnonzero(scan.kind == WALL)[::4]
    src, dst = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), plan.map.world_to_pixel(scan.true_xy[wall])
    a = align(sensor, plan.map, AlignConfig().for_layout(plan.scale_known))
    rms = [float(np.sqrt(np.mean(np.sum((f(src) - dst) ** 2, 1)))) * 0.05 for f in (a.forward, Similarity(a.similarity))]
    assert a.accepted and rms[1] < 0.03
    assert rms[0] <= rms[1] + 0.005 and a.nonrigid["kept"] < 0.5
