"""The alignment stage against synthetic ground truth: known similarity, known bend, partial scans."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from meshmap.align import AlignConfig, Alignment, align, prepare_sensor
from meshmap.align.hints import Hints
from meshmap.align.similarity import Similarity
from meshmap.errors import MeshmapError
from test_align_synthetic import office_layout, pavilion_layout, scan


def wall_points(s) -> np.ndarray:
    return np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)


def errors(alignment_map, s) -> np.ndarray:
    p = wall_points(s)
    return np.linalg.norm(alignment_map(p) - s.truth(p), axis=1)


@pytest.fixture(scope="module")
def office():
    return office_layout()


@pytest.mark.parametrize("angle", [23.0, 112.0, 201.0, 290.0])  # one per rotation quadrant
def test_partial_scan_is_recovered_within_two_cells_in_every_quadrant(office, angle):
    s = scan(office, angle, scale=1.25, keep_x=(0.0, 0.75), clutter=15, seed=int(angle))
    a = align(s.sensor, office)
    e = errors(a.forward, s)
    assert np.percentile(e, 95) < 2.0, np.percentile(e, [50, 95])
    assert a.accepted


def test_nonrigid_stage_beats_best_similarity_on_bent_map(office):
    s = scan(office, 40.0, scale=0.9, bend=15.0, clutter=10)  # 0.75 m at the far ends
    a = align(s.sensor, office)
    p = wall_points(s)
    best = Similarity.fit(p, s.truth(p))  # the best any similarity can do, fitted to the truth
    e_warp, e_best = errors(a.forward, s), errors(best, s)
    assert np.sqrt(np.mean(e_warp ** 2)) < 0.5 * np.sqrt(np.mean(e_best ** 2))


def test_scale_is_searched_over_the_configured_range(office):
    s = scan(office, 300.0, scale=1.8, keep_x=(0.3, 1.0))
    a = align(s.sensor, office)
    assert abs(Similarity(a.similarity).scale / 1.8 - 1) < 0.02
    assert np.percentile(errors(a.forward, s), 95) < 2.0


def test_scale_is_relative_to_the_resolutions_ratio(office):
    s = scan(office, 140.0, scale=2.2, keep_x=(0.0, 0.8))  # sensor cells 2.2 layout cells wide
    s.sensor.resolution = 0.1  # nominal ratio 2, so the true scale is 1.1 of it
    a = align(s.sensor, office)
    assert abs(Similarity(a.similarity).scale / 2.2 - 1) < 0.02
    assert np.percentile(errors(a.forward, s), 95) < 2.0


def test_map_of_another_building_is_rejected(office):
    pavilion = pavilion_layout()
    s = scan(pavilion, 10.0, scale=1.0, keep_x=(0.0, 0.7))
    assert not align(s.sensor, office).accepted
    a = align(s.sensor, pavilion)  # the pavilion is three-fold symmetric: the right placement is one of those listed
    assert a.status == "ambiguous" and not a.accepted
    truth = s.truth(np.argwhere(~s.sensor.unknown).mean(0)[::-1][None])[0]
    assert min(np.hypot(*(pavilion.pixel_to_world(truth[None])[0] - [p["x"], p["y"]])) for p in a.alternatives) < 0.3


def test_mapping_is_defined_everywhere_and_inverse_is_consistent(office):
    s = scan(office, 75.0, scale=1.1, bend=5.0, keep_x=(0.0, 0.6))
    a = align(s.sensor, office)
    rng = np.random.default_rng(1)
    near = rng.uniform(0, s.sensor.shape[0], (2000, 2))
    far = rng.uniform(-5000, 5000, (500, 2))
    for p in (near, far, a.control_points):
        q = a.forward(p)
        assert np.isfinite(q).all()
        assert np.abs(a.inverse(q) - p).max() < 1e-3
    # continuity: nearby points stay nearby, also across the hull and beyond the anchor box
    line = np.c_[np.linspace(-3000, 3000, 20001), np.full(20001, 100.0)]
    step = np.linalg.norm(np.diff(a.forward(line), axis=0), axis=1)
    assert step.max() < 3 * Similarity(a.similarity).scale * 0.3


def test_global_only_config_keeps_the_similarity(office):
    s = scan(office, 150.0, scale=1.0, keep_x=(0.2, 1.0))
    a = align(s.sensor, office, AlignConfig(nonrigid=False))
    p = wall_points(s)
    assert np.allclose(a.forward(p), Similarity(a.similarity)(p))


def test_alignment_round_trips_through_json(office, tmp_path):
    s = scan(office, 200.0, scale=1.1, bend=4.0)
    a = align(s.sensor, office)
    path = a.save(tmp_path / "a.json")
    b = Alignment.load(path)
    p = wall_points(s)
    assert np.allclose(a.forward(p), b.forward(p)) and np.allclose(a.inverse(p), b.inverse(p))
    assert (b.fitness_forward, b.fitness_reverse, b.accepted) == (a.fitness_forward, a.fitness_reverse, a.accepted)
    assert b.src_shape == s.sensor.shape and b.dst_shape == office.shape
    assert np.allclose(b.destinations, a.destinations)


def test_alignment_of_another_format_version_is_refused(office, tmp_path):
    import json

    a = align(scan(office, 10.0, scale=1.0).sensor, office, AlignConfig(nonrigid=False))
    data = a.to_json()
    data["version"] = 99
    (tmp_path / "v.json").write_text(json.dumps(data))
    with pytest.raises(MeshmapError, match="version 99"):
        Alignment.load(tmp_path / "v.json")


def test_unalignable_maps_raise_one_line_errors(office):
    empty = scan(office, 0.0, scale=1.0).sensor
    empty.grid[empty.grid == 0] = 254
    with pytest.raises(MeshmapError, match="no occupied cells"):
        align(empty, office)
    tiny = scan(office, 0.0, scale=1.0).sensor
    tiny.grid[:] = 205
    tiny.grid[5:8, 5:8] = 0
    with pytest.raises(MeshmapError, match="too small"):
        align(tiny, office)
    specks = scan(office, 0.0, scale=1.0).sensor  # the free space strewn with single occupied cells, no walls
    specks.grid[specks.grid == 0] = 254
    specks.grid[::7, ::7][specks.grid[::7, ::7] == 254] = 0
    with pytest.raises(MeshmapError, match=r"sensor map without its specks \(occupied pieces under 0.3 m\) has no "):
        align(specks, office)


def _rigid(matrix: np.ndarray, shape: tuple[int, int]) -> Alignment:
    from meshmap.align.warp import PiecewiseAffine

    none = np.zeros((0, 2))
    box = (np.array([-2.0 * max(shape)] * 2), np.array([3.0 * max(shape)] * 2))
    warp = PiecewiseAffine.from_control_points(none, none, box, sigma=10.0)
    return Alignment(np.asarray(matrix, float), warp, none, 1.0, 1.0, True, shape, shape)


@pytest.mark.parametrize("step", [1, 4, 7])
def test_overlay_of_a_map_aligned_onto_itself_puts_its_walls_on_the_layout_walls(office, step):
    from meshmap.align.overlay import OCCUPIED_BGR, render_overlay

    picture = render_overlay(office, office, _rigid(np.eye(3), office.shape), step=step)
    drawn = (picture == OCCUPIED_BGR).all(-1)
    assert picture.shape[:2] == office.shape
    assert np.array_equal(drawn, office.occupied)  # to the pixel, borders included


def test_overlay_follows_the_alignment_between_the_sampled_pixels(office):
    from meshmap.align.overlay import _inverse_map

    a = _rigid(Similarity.from_params(1.3, 0.4, 12.3, -7.7).matrix, office.shape)
    gy, gx = np.mgrid[0:office.shape[0], 0:office.shape[1]]
    exact = a.inverse(np.c_[gx.ravel(), gy.ravel()]).reshape(*gx.shape, 2)
    assert np.abs(_inverse_map(a, *office.shape, step=4) - exact).max() < 1e-3


def test_fitness_sampling_takes_any_number_of_points_and_fields_of_any_size():
    from meshmap.align.fitness import sample

    rng = np.random.default_rng(1)
    ramp = lambda h, w: np.add.outer(2.0 * np.arange(h), np.arange(w)).astype(np.float32)  # noqa: E731  x + 2y
    p = rng.uniform(0, 99, (40_000, 2))
    assert np.allclose(sample(ramp(100, 100), p), p[:, 0] + 2 * p[:, 1], atol=1e-3)
    g = sample(np.dstack([ramp(100, 100), -ramp(100, 100)]), p)
    assert g.shape == (40_000, 2) and np.allclose(g[:, 1], -g[:, 0])
    wide = ramp(3, 40_000)
    q = np.c_[rng.uniform(0, 39_999, 40_000), rng.uniform(0, 2, 40_000)]
    assert np.allclose(sample(wide, q), q[:, 0] + 2 * q[:, 1], rtol=1e-5)
    assert np.allclose(sample(wide, [[-1.0, 1.0], [39_999.5, 1.0]], outside=0.0), [0.0, 0.5 * (39_999 + 2)])
    assert np.allclose(sample(wide[..., None].repeat(2, -1), q[:3]), np.c_[sample(wide, q[:3])].repeat(2, 1))


def test_coarse_search_uses_the_coarse_maps_true_cell_size(monkeypatch):
    """238 px at a nominal 6.9 px per coarse cell gives 34 cells of exactly 7 px: the translation found must be
    that of 7 px cells (a sensor far from the origin was placed 2 px off with 6.9)."""
    from meshmap.align import global_search
    from meshmap.align.config import SearchConfig

    rng = np.random.default_rng(3)
    cells = rng.random((34, 34)) < 0.3  # a pattern without repeats
    layout = np.kron(cells, np.ones((7, 7), bool))  # occupied 7 x 7 blocks, the coarse cells
    m = np.argwhere(cells[20:, 20:])[:, ::-1] + 20  # sensor: the blocks in the far corner ...
    sensor_xy = (m + 0.5) * 6.9  # ... as sensor-cell centres, seen at scale 7 / 6.9, shifted by -0.5 px
    monkeypatch.setattr(global_search, "rotation_hypotheses", lambda *a: np.array([0.0]))
    cfg = SearchConfig(coarse_cell=6.9 * 0.05, scale_range=(7 / 6.9, 7 / 6.9 * 1.001), angle_span=0.0)
    best = max(global_search._coarse_search(sensor_xy, np.zeros((0, 2)), layout, ~layout, 1.0, 0.05, cfg), key=lambda h: h.score)
    assert np.allclose(best.similarity(sensor_xy), m * 7 + 3, atol=0.05)


def test_the_free_space_scored_is_what_lies_within_the_scans_own_walls():
    """A 4 x 3 m room at 0.05 m/px, a 1 m window in its east wall through which the sensor saw 2 m of floor
    outside, the rest of the map unexplored: the room's floor is scored up to its walls, the floor seen
    through the window beyond 0.65 m of it is not, found cell by cell or on blocks of 2 x 2. A room without a
    window keeps all of its floor, and a scan with no inside (an open strip) all of its own."""
    from meshmap.align.global_search import walled_in

    occupied, free = np.zeros((120, 200), bool), np.zeros((120, 200), bool)
    occupied[20:82, 20:22] = occupied[20:82, 100:102] = True  # west and east walls, 3 m apart ...
    occupied[20:22, 20:102] = occupied[80:82, 20:102] = True  # ... and north and south, 4 m
    free[22:80, 22:100] = True
    closed = walled_in(occupied, free, core=6.4)
    assert np.array_equal(closed, free)
    occupied[40:60, 100:102] = False  # the window, and the floor seen through it fanning out 2 m
    free[40:60, 100:102] = True
    rows, cols = np.mgrid[:120, :200]
    fan = (cols >= 102) & (cols < 142) & (np.abs(rows - 50) <= 10 + (cols - 102) // 2)
    free |= fan
    for step in (1, 2):  # (on blocks of 2 x 2 cells, as a map finer than 0.04 m/px is searched)
        kept = walled_in(occupied, free, core=6.4, step=step)
        assert kept[22:80, 22:100].all()  # the room up to its walls
        assert not kept[fan & (cols >= 102 + 13)].any() and kept[fan].sum() < 0.25 * fan.sum()
    strip = np.zeros((120, 200), bool)
    strip[50:60, :] = True
    assert np.array_equal(walled_in(np.zeros_like(strip), strip, core=6.4), strip)


def test_coarse_search_on_two_threads_finds_what_one_does(office, monkeypatch):
    """The angles' correlations run side by side with OpenCV's own threads off: the same hypotheses, in the
    same order, as one thread with OpenCV's threads on; and OpenCV's thread count is restored after."""
    from contextlib import nullcontext

    import cv2

    from meshmap.align import global_search
    from meshmap.align.config import SearchConfig

    s = scan(office, 112.0, scale=1.25, keep_x=(0.0, 0.75), clutter=15, seed=112)
    cells, free = (np.argwhere(m)[:, ::-1].astype(float) for m in (s.sensor.occupied, s.sensor.free))

    def search():
        return global_search._coarse_search(cells, free, office.occupied, office.free, 1.0, office.resolution,
                                            SearchConfig())

    before = cv2.getNumThreads()
    two = search()
    assert cv2.getNumThreads() == before
    monkeypatch.setattr(global_search, "WORKERS", 1)
    monkeypatch.setattr(global_search, "_opencv_threads", lambda n: nullcontext())
    one = search()
    assert len(two) == len(one) > 10
    assert np.allclose([h.score for h in two], [h.score for h in one], atol=1e-6)
    assert np.allclose([h.similarity.matrix for h in two], [h.similarity.matrix for h in one])


def test_overlay_shows_what_was_read_from_the_layout(tmp_path):
    """On a drawn house (200 mm walls as two lines, doors, a window): outside hatched, wall surfaces dark,
    wall mass mid grey, openings orange, inside light, every pixel where the drawing says; legend below."""
    from meshmap.align import overlay as ov
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.occupancy import OccupancyMap
    from test_layouts_dxf import _house

    plan = read_layout(_house(tmp_path / "house.dxf"), LayoutOptions(0.05))
    blank = OccupancyMap(np.full((20, 20), 205, np.uint8), 0.05)      # a sensor map that draws nothing
    picture = ov.render_overlay(blank, plan, _rigid(np.eye(3), plan.shape))
    h, w = plan.shape
    layout, band = picture[:h], picture[h:]

    def is_(colour):
        return (layout == colour).all(-1)

    hatch = (np.add.outer(np.arange(h), np.arange(w)) % ov.HATCH) == 0
    surface, mass = plan.map.occupied, plan.walls & ~plan.map.occupied & ~plan.openings
    assert surface.any() and mass.any() and plan.openings.any() and plan.outside.any()
    assert is_(ov.WALL_SURFACE_BGR)[surface].all() and is_(ov.WALL_SURFACE_BGR).sum() == surface.sum()
    assert is_(ov.WALL_MASS_BGR)[mass].all()
    assert is_(ov.OPENING_BGR)[plan.openings & ~surface].all()
    assert is_(ov.INSIDE_BGR)[plan.inside & ~surface & ~plan.openings].all()
    out = plan.outside & ~plan.walls & ~plan.openings & ~surface
    assert is_(ov.OUTSIDE_BGR)[out & ~hatch].all() and is_(ov.HATCH_BGR)[out & hatch].all()
    assert band.shape[1] == w and len(band) >= 2 * ov.LINE and (band < 128).any()   # legend and summary text


def test_layout_distance_is_from_the_walls_faces_however_thick_the_walls_are_drawn():
    """A room 40 px wide, its walls drawn 1 px (a drawing's surface) or 6 px (a plan's mass) thick: the same
    distance inside, half a cell on both cells of the face, the mass no flat plateau."""
    from meshmap.align.fitness import face_distance

    inside = np.zeros((60, 60), bool)
    inside[10:50, 10:50] = True
    for thickness in (1, 6):
        walls = np.zeros_like(inside)
        walls[10 - thickness:50 + thickness, 10 - thickness:50 + thickness] = True
        d = face_distance(walls & ~inside, inside)
        assert np.allclose(d[30, 10:30], np.arange(20) + 0.5, atol=0.01)  # k cells into the room: k + 0.5
        assert d[30, 9] == pytest.approx(0.5) and (thickness == 1 or d[30, 5] == pytest.approx(4.5))


def test_sided_distances_keep_a_partitions_two_faces_apart():
    """A partition two cells thick between two rooms: to either face the distance is half a cell on its two
    cells, one plateau four cells wide; to the faces looking +x (the right room's side) it grows into the left
    room through the partition, and to those looking -x the other way."""
    from meshmap.align.fitness import SIDES, face_distance, sided_face_distance

    free = np.zeros((20, 30), bool)
    free[2:18, 2:28] = True
    free[:, 14:16] = False
    walls = ~free
    d, sided = face_distance(walls, free), sided_face_distance(walls, free)
    assert np.allclose(d[10, 13:17], 0.5)  # the plateau: a wall's band of cells fits as well straddling it
    plus_x, minus_x = (sided[[tuple(v) for v in SIDES.tolist()].index(k)] for k in ((1, 0), (-1, 0)))
    assert np.allclose(plus_x[10, 12:18], [3.5, 2.5, 1.5, 0.5, 0.5, 1.5])
    assert np.allclose(minus_x[10, 12:19], [1.5, 0.5, 0.5, 1.5, 2.5, 3.5, 4.5])
    # a wall at most ``thin`` cells thick is one surface, a line drawn for the whole wall: both faces for either side
    lines = sided_face_distance(walls, free, thin=2)
    assert all(np.allclose(side[10, 9:21], d[10, 9:21]) for side in lines)  # (the outer walls' are sided)
    assert np.array_equal(sided_face_distance(walls, free, thin=1), sided)  # two cells are a partition's two faces


@pytest.fixture(scope="module")
def living_room_alone():
    """A flat's living room scanned alone (furnished, 1 degree of drift, converted), most of its walls partitions
    0.1 m thick; its layout, the truth (wall vertices in both maps) and where the truth puts the scan's middle."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.synth import WALL, ScanConfig, apartment_plan, generate_scan

    plan = apartment_plan(7, width=13.0, depth=9.5)
    room = next(k for k, name in plan.names.items() if name == "living room")
    scan = generate_scan(plan, ScanConfig(seed=753, scanned_rooms=[room], bend_deg=1.0))
    c = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
    layout = plan.layout_map()
    wall = np.flatnonzero(scan.kind == WALL)[::4]
    src, dst = mesh_to_pixels(c.map, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    truth = Similarity.fit(src, dst)
    centre = layout.pixel_to_world(truth(np.argwhere(~c.map.unknown).mean(0)[::-1][None]))[0]
    return c.map, layout, src, dst, truth, centre


@pytest.mark.parametrize("search", [{}, {"sided": True}])
def test_a_room_scanned_alone_between_partitions_is_placed_at_its_size(living_room_alone, search):
    """The living room, placed near where the user says it is: within 1 cm of the truth's best similarity, its
    scale within 0.5 %, whether only the answer (the default, ``SearchConfig.sided_answer``) or every placement
    (``sided``) is refined on the faces looking each wall's way. Matched to either face of a partition, its walls'
    bands of cells settle on the partitions' middles or far faces: 0.19 m off, 3.5 % large. The verdict judges the
    placement before that last refinement, as its bars were fitted: the same status, score and terms."""
    sensor, layout, src, dst, truth, centre = living_room_alone
    hints = Hints.from_user(layout, (*centre, 1.0))
    cfg = AlignConfig(search=dataclasses.replace(AlignConfig().search, **search), nonrigid=False)
    a = align(sensor, layout, cfg, hints)
    S = Similarity(a.similarity)
    rms = lambda f: float(np.sqrt(np.mean(np.sum((f(src) - dst) ** 2, 1)))) * layout.resolution  # noqa: E731
    assert rms(S) < rms(truth) + 0.01 and S.scale / truth.scale == pytest.approx(1.0, abs=0.005)
    if not search:
        either = dataclasses.replace(AlignConfig().search, sided_answer=False)
        large = align(sensor, layout, AlignConfig(search=either, nonrigid=False), hints)
        L = Similarity(large.similarity)
        assert rms(L) > rms(truth) + 0.1 and L.scale / truth.scale > 1.02
        assert a.status == large.status and a.score == pytest.approx(large.score, abs=1e-6)  # (threads may sum
        assert a.terms == pytest.approx(large.terms, abs=1e-6)  # in another order)
        assert a.own_placement()["scale"] == pytest.approx(S.scale, abs=1e-4)


def test_the_answer_is_refined_on_sided_faces_cut_around_it_as_on_the_whole_layout(living_room_alone):
    """The sided faces of the answer's refinement are made only around where the contenders put the walls
    (``pipeline._window``, 6 sigma beyond): the refined similarity is that of the whole layout's, to 1e-3 px."""
    from meshmap.align.fitness import face_distance
    from meshmap.align.pipeline import _on_own_faces, _shift, _sided_gradients, _window

    sensor, layout, src, dst, truth, centre = living_room_alone
    cfg = AlignConfig(search=dataclasses.replace(AlignConfig().search, sided_answer=False), nonrigid=False)
    a, scan = align(sensor, layout, cfg, Hints.from_user(layout, (*centre, 1.0))), prepare_sensor(sensor, cfg)
    # the answer in the cut sensor map's pixels, as the pipeline refines it
    judged = dataclasses.replace(a, similarity=a.similarity @ _shift(scan.corner))
    sigma, M_d = layout.metres_to_pixels(0.1), face_distance(layout.occupied, layout.free)
    cut = _window([Similarity(judged.similarity)(scan.walls)], layout.shape, 6 * sigma)
    assert (cut[0].stop - cut[0].start) * (cut[1].stop - cut[1].start) < 0.5 * layout.occupied.size  # a room's
    refined = [_on_own_faces(judged, scan.walls, scan.sides, *_sided_gradients(layout, M_d, 1, sigma, window), sigma,
                             scan.map, layout, cfg) for window in (cut, tuple(slice(0, n) for n in layout.shape))]
    assert refined[0] is not None and np.abs(refined[0](scan.walls) - refined[1](scan.walls)).max() < 1e-3


def test_a_sensor_map_prepared_before_aligns_as_align_prepares_it(living_room_alone):
    """``meshmap align`` prepares the sensor's side while the plan is read (:func:`prepare_sensor`): the same
    answer as align() preparing it, its seconds among the timings; a map that cannot be aligned is refused there."""
    sensor, layout, *_ = living_room_alone
    cfg = AlignConfig(nonrigid=False)
    prepared = prepare_sensor(sensor, cfg)
    a, b = align(sensor, layout, cfg), align(sensor, layout, cfg, prepared=prepared)
    assert a.status == b.status and np.allclose(a.similarity, b.similarity, rtol=0, atol=1e-6)  # (threads: any order)
    assert a.terms == pytest.approx(b.terms, abs=1e-6) and b.timings["sensor"] == round(prepared.seconds, 4) > 0
    assert b.inputs["sensor"] == a.inputs["sensor"]  # its specks counted
    with pytest.raises(ValueError, match="another sensor map or search"):  # prepared with other walls' band
        align(sensor, layout, cfg, prepared=prepare_sensor(sensor, dataclasses.replace(
            cfg, search=dataclasses.replace(cfg.search, wall_band=0.2))))
    with pytest.raises(MeshmapError, match="sensor map"):
        prepare_sensor(dataclasses.replace(sensor, grid=np.full_like(sensor.grid, 205)), cfg)


@pytest.mark.parametrize("kind", ["office", "apartment"])
def test_similarity_of_an_unbent_generated_scan_is_as_good_as_its_truth_allows(kind):
    """A scan without drift of a generated floor (thick outer walls seen from inside only), converted: its
    similarity within 1 cm of the best one fitted to the truth (2 cm: the map's cells). Walls anywhere inside their
    drawn thickness put it 4-11 cm off, the scale 1-3 % large."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.synth import WALL, ScanConfig, apartment_plan, generate_scan, office_plan

    plan = (office_plan if kind == "office" else apartment_plan)(200)
    scan = generate_scan(plan, ScanConfig(seed=10, bend_deg=0.0, scale_drift=0.0))
    c = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces))
    layout = plan.layout_map()
    wall = np.flatnonzero(scan.kind == WALL)[::4]
    src, dst = mesh_to_pixels(c.map, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    rms = lambda f: float(np.sqrt(np.mean(np.sum((f(src) - dst) ** 2, 1)))) * layout.resolution  # noqa: E731
    a = align(c.map, layout, AlignConfig(nonrigid=False))
    assert a.accepted and rms(Similarity(a.similarity)) < rms(Similarity.fit(src, dst)) + 0.01


def test_a_saved_warp_splitting_cocircular_nodes_the_other_way_loads_and_maps_as_saved(tmp_path):
    """Four cocircular nodes have two Delaunay triangulations, and files from before meshmap triangulated with
    OpenCV hold Qhull's: a file with either split loads and maps as it was saved; a split that is not
    Delaunay (the nodes not cocircular) is refused."""
    from meshmap.align.warp import PiecewiseAffine

    def other_split(nodes: np.ndarray) -> list[list[int]]:
        ours = PiecewiseAffine(nodes, np.zeros_like(nodes)).tri.simplices
        on_02 = any({0, 2} <= set(t) for t in ours.tolist())
        return [[0, 1, 3], [1, 2, 3]] if on_02 else [[0, 1, 2], [0, 2, 3]]

    square = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    moved = np.array([[2.0, 0.0], [0, 0], [0, 0], [0, 0]])  # node 0 only
    split = other_split(square)
    saved = Alignment(np.eye(3), PiecewiseAffine(square, moved, np.array(split)), np.zeros((0, 2)), 1.0, 1.0, True,
                      (10, 10), (10, 10))
    saved.save(tmp_path / "a.json")
    loaded = Alignment.load(tmp_path / "a.json")
    assert sorted(map(sorted, loaded.warp.tri.simplices.tolist())) == sorted(map(sorted, split))
    # the centre lies on the diagonal the split uses: half node 0's motion on 0-2, none on 1-3
    expected = [6.0, 5.0] if any({0, 2} <= set(t) for t in split) else [5.0, 5.0]
    assert np.allclose(loaded.forward(np.array([[5.0, 5.0]])), [expected])
    kite = np.array([[0, 0], [10, 0], [10, 10], [0, 3]], float)  # not cocircular: one Delaunay split only
    flipped = Alignment(np.eye(3), PiecewiseAffine(kite, moved, np.array(other_split(kite))), np.zeros((0, 2)),
                        1.0, 1.0, True, (10, 10), (10, 10))
    flipped.save(tmp_path / "b.json")
    with pytest.raises(MeshmapError, match="not the Delaunay triangulation"):
        Alignment.load(tmp_path / "b.json")


def test_squared_distances_are_the_summed_squares_to_the_bit():
    """The coherency weights, the warp's anchors and the held-out check take point-to-point squared distances
    by adding the two axes' squares (numpy's sum over an axis of two is 20 times slower): the same values."""
    from meshmap.geometry import squared_distances

    rng = np.random.default_rng(5)
    for dtype in (np.float64, np.float32):
        a, b = (rng.normal(0, 300, (n, 2)).astype(dtype) for n in (57, 31))
        assert np.array_equal(squared_distances(a, b), ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1))


def test_a_masks_centroid_and_specks_are_those_of_the_whole_image():
    """The scan's middle by image moments, its specks found within the box round its occupied cells: the
    values the whole image's cells give."""
    from meshmap.geometry import centroid, pieces_of, specks

    rng = np.random.default_rng(11)
    mask = np.zeros((300, 420), bool)
    mask[40:190, 210:400] = rng.random((150, 190)) < 0.2
    assert np.array_equal(centroid(mask), np.argwhere(mask).mean(0)[::-1])
    comp, size, _ = pieces_of(mask)
    assert np.array_equal(specks(mask, 3), size[comp] < 3) and specks(mask, 3).any()
    assert not specks(np.zeros((5, 5), bool), 3).any()
