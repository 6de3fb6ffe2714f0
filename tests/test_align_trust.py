"""Trust in the alignment on buildings it was not developed on: partial scans, symmetric and repetitive floors,
other buildings, other drawing conventions (generated ground truth)."""

from __future__ import annotations

import dataclasses
import json

import cv2
import numpy as np
import pytest

from meshmap.align import AlignConfig, Alignment, align
from meshmap.align.global_search import orientation_map, rotation_hypotheses
from meshmap.align.hints import Hints
from meshmap.align.similarity import Similarity
from meshmap.cli import main
from meshmap.geometry import specks
from meshmap.occupancy import OccupancyMap
from meshmap.synth import ScanConfig, apartment_plan, generate_scan
from meshmap.synth.plans import pentagon_plan, row_office_plan
from test_align_synthetic import RES, l_flat_layout, office_layout, room_part, scan


def rms_error(alignment_map, s) -> float:
    p = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    return float(np.sqrt(np.mean(np.sum((alignment_map(p) - s.truth(p)) ** 2, axis=1)))) * RES


def true_centre(s, layout: OccupancyMap) -> np.ndarray:
    """Where the middle of the sensor's explored area truly is, layout metres (as alternatives are printed)."""
    return layout.pixel_to_world(s.truth(np.argwhere(~s.sensor.unknown).mean(0)[::-1][None]))[0]


@pytest.fixture(scope="module")
def pentagon():
    layout = pentagon_plan().layout_map()
    return layout, scan(layout, 40.0, 1.0, keep_x=(0.0, 0.45), seed=2)


@pytest.mark.parametrize("angle", [30.0, 250.0])
def test_scan_of_part_of_one_room_lands_in_that_room(angle):
    """58 % of an L-shaped living room, nothing else: its free space must not fit a smaller room beside it."""
    flat = l_flat_layout()
    s = scan(room_part(flat, (50, 50), 0.58), angle, scale=1.0, seed=1)
    a = align(s.sensor, flat, AlignConfig(nonrigid=False))
    assert rms_error(a.forward, s) < 0.1
    assert a.summary()["scale"] == pytest.approx(1.0, abs=0.03)


def test_symmetric_floor_is_ambiguous_until_a_hint_chooses(pentagon):
    """Part of a five-fold symmetric floor fits as well 72 degrees round: not accepted, the five placements listed
    (the right one among them); --near the right one's centre, or its rotation, resolves it."""
    layout, s = pentagon
    a = align(s.sensor, layout)
    assert a.status == "ambiguous" and not a.accepted and len(a.alternatives) == 5  # each of the five rotations
    centres = np.array([[p["x"], p["y"]] for p in a.alternatives])
    assert np.linalg.norm(centres - true_centre(s, layout), axis=1).min() < 0.3
    assert len({round(p["rotation_deg"] / 72) % 5 for p in a.alternatives}) == len(a.alternatives)  # 72 deg apart
    for hints in (Hints.from_user(layout, tuple(true_centre(s, layout))), Hints.from_user(layout, rotation=(40.0,))):
        chosen = align(s.sensor, layout, hints=hints)
        assert chosen.status == "accepted" and rms_error(chosen.forward, s) < 0.15


def test_lines_along_the_axes_on_the_plan_of_a_symmetric_floor_hide_none_of_its_rotations(pentagon):
    """A plan's lines along its page's axes (two rows of dimension chains round the building's box, read as walls
    where they close strips off) outweigh a five-fold floor's slanted walls in the layout's orientation spectrum.
    Each rotation searched is a peak of the spectra's correlation, and peaks under half the highest were not
    searched: the part scan was placed 2 of 5 ways round, and a plan drawn so gave one room alone (a wrong one,
    accepted). Every rotation is searched and listed."""
    layout, s = pentagon
    ys, xs = np.nonzero(layout.occupied)
    grid = layout.grid.copy()
    for off in (int(1 / RES), int(2 / RES)):
        cv2.rectangle(grid, (xs.min() - off, ys.min() - off), (xs.max() + off, ys.max() + off), 0, 1)
    a = align(s.sensor, dataclasses.replace(layout, grid=grid))
    assert a.status == "ambiguous" and len(a.alternatives) == 5
    assert len({round(p["rotation_deg"] / 72) % 5 for p in a.alternatives}) == 5
    centres = np.array([[p["x"], p["y"]] for p in a.alternatives])
    assert np.linalg.norm(centres - true_centre(s, layout), axis=1).min() < 0.3


def test_a_five_fold_floors_rotations_are_searched_on_a_plan_drawn_finer(pentagon):
    """A plan drawn at 0.02 m/px from a 0.05 m drawing (each pixel a block of 2.5) draws a slanted wall as a
    staircase of steps along the axes: blurred 1.5 px for its orientations, 3 of the floor's 5 rotations were
    among those searched. Read at 0.05 m cells and blurred by the same 0.075 m on both maps, each of the 5 is
    (within 5 degrees, the search's 4 either way)."""
    layout, s = pentagon
    cells = np.argwhere(s.sensor.occupied)[:, ::-1].astype(float)
    m = Similarity.fit(cells, s.truth(cells)).matrix
    rotations = np.mod(np.rad2deg(np.arctan2(m[1, 0], m[0, 0])) + 72 * np.arange(5), 180)
    fine = cv2.resize(layout.occupied.astype(np.uint8), None, fx=RES / 0.02, fy=RES / 0.02,
                      interpolation=cv2.INTER_NEAREST) > 0
    cfg = AlignConfig().search
    (sensor, a), (plan, b) = orientation_map(s.sensor.occupied, RES, cfg), orientation_map(fine, 0.02, cfg)
    found = np.rad2deg(rotation_hypotheses(sensor, plan, cfg.max_orientations, (a, b), cfg.orientation_clip))
    off = np.abs((rotations[:, None] - found[None, :] + 90) % 180 - 90).min(1)
    assert (off <= 5).all(), (rotations, found)

def one_office(offices: int):
    """A floor of 2 x ``offices`` identical offices in rows, its "office 3" (the row's second) and a scan of it."""
    plan = row_office_plan(offices=offices)
    layout = plan.layout_map()
    office = plan.rooms == next(k for k, name in plan.names.items() if name == "office 3")
    near = cv2.dilate(office.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    return layout, office, scan(OccupancyMap.from_masks(layout.occupied & near, office, RES), 75.0, 1.0, seed=4)


def test_one_office_of_identical_offices_is_ambiguous_listing_its_own():
    """One office of a row of identical ones fits each of them: the answer lists them all, its own among them,
    each once; --near its centre (within 1 m) and its rotation accept it."""
    layout, _, s = one_office(4)
    a = align(s.sensor, layout)
    assert a.status == "ambiguous" and len(a.alternatives) >= 4  # the row's four offices, its door at the same place
    centres = np.array([[p["x"], p["y"]] for p in a.alternatives])
    assert np.linalg.norm(centres - true_centre(s, layout), axis=1).min() < 0.3
    apart = np.linalg.norm(centres[:, None] - centres[None], axis=2) + np.eye(len(centres)) * 1e9
    turned = np.array([p["rotation_deg"] for p in a.alternatives])
    assert np.all((apart > 1.0) | (abs((turned[:, None] - turned[None] + 180) % 360 - 180) > 10))  # each once
    near = align(s.sensor, layout, hints=Hints.from_user(layout, (*true_centre(s, layout), 1.0), rotation=(75.0,)))
    assert near.status == "accepted" and rms_error(near.forward, s) < 0.1  # within 1 m: the others are 3 m off


def test_near_takes_the_room_whose_scan_covers_the_point_not_a_look_alike_whose_middle_is_as_close():
    """--near X Y R: a point in the office scanned, 0.6-1 m off its middle, with R 5 m, so that the next offices'
    middles (3 m away) are within R too: only a placement whose scan covers the point answers, so the office
    scanned is accepted, not listed with its neighbours."""
    layout, office, s = one_office(4)
    cells = layout.pixel_to_world(np.argwhere(office)[:, ::-1].astype(float))
    off = np.linalg.norm(cells - true_centre(s, layout), axis=1)
    point = cells[np.flatnonzero((off > 0.6) & (off < 1.0))[0]]
    wide = Hints.from_user(layout, (*point, 5.0), rotation=(75.0,))
    a = align(s.sensor, layout, hints=wide)
    assert a.status == "accepted" and rms_error(a.forward, s) < 0.1


def test_a_smaller_flat_is_not_accepted_inside_a_larger_one():
    """The failure the old verdict accepted: a whole small flat fits a larger flat's walls at scale 0.6-0.7."""
    small, large = apartment_plan(1, width=9.0, depth=7.0).layout_map(), apartment_plan(2, width=15.0, depth=11.0).layout_map()
    s = scan(small, 20.0, 1.0, seed=3)
    assert align(s.sensor, large).status in ("rejected", "ambiguous")  # never accepted: label refuses both
    right = align(s.sensor, small)
    assert right.status == "accepted" and rms_error(right.forward, s) < 0.1


def test_thick_solid_walls_and_black_outside():
    """A drawing with 0.4 m solid walls and a black outside, read with ROS thresholds (all of it occupied): the
    sensor sees only the walls' inner faces, and its free space keeps it off the wall mass."""
    thin = office_layout()
    inside = cv2.erode(thin.free.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0  # walls 0.1 m thicker each side
    drawing = OccupancyMap.from_masks(~inside, inside, RES)  # outside and walls: one black mass
    faces = (cv2.dilate(inside.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0) & ~inside
    s = scan(OccupancyMap.from_masks(faces, inside, RES), 150.0, 1.1, keep_x=(0.2, 0.9), seed=5)
    a = align(s.sensor, drawing)
    assert a.status == "accepted" and rms_error(a.forward, s) < 0.15


def test_align_prints_the_placements_of_an_ambiguous_answer_and_near_chooses(pentagon, tmp_path, capsys):
    layout, s = pentagon
    sensor, _ = s.sensor.save(tmp_path / "sensor.png")
    plan, _ = layout.save(tmp_path / "layout.png")
    out = tmp_path / "a.json"
    args = ["align", str(tmp_path / "sensor.yaml"), str(tmp_path / "layout.yaml"), "-o", str(out), "--no-nonrigid"]
    assert main(args) == 0
    cap = capsys.readouterr()
    data = json.loads(out.read_text())
    assert data["status"] == "ambiguous" and data["accepted"] is False and json.loads(cap.out)["status"] == "ambiguous"
    assert "placements fit" in cap.err and len(data["alternatives"]) == len(cap.err.strip().splitlines()) - 2
    x, y = true_centre(s, layout)
    assert main(args + ["--near", f"{x:.2f}", f"{y:.2f}"]) == 0
    data = json.loads(out.read_text())
    # accepted on its own score once the hint rules out its four twins, and so on the hint: the maps alone list five
    assert data["status"] == "accepted" and data["unhinted"] == {"status": "ambiguous", "placements": 5, "same": False}
    assert "accepted on the hint" in capsys.readouterr().err and Alignment.load(out).on_hint()
    turned = align(s.sensor, layout, AlignConfig(nonrigid=False), Hints.from_user(layout, rotation=(np.degrees(s.similarity.angle),)))
    assert turned.status == "accepted" and not turned.hinted and turned.on_hint()  # which way round: on the hint too
    assert main(args + ["--near", "1"]) == 2 and "--near" in capsys.readouterr().err
    assert main(args + ["--near", "1e9", "1e9"]) == 2                  # no placement could be near it
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "outside the layout" in err


def test_label_refuses_an_ambiguous_alignment_in_one_line(tmp_path, capsys):
    plan = pentagon_plan()
    rooms = [1, *sorted(plan.adjacency()[1])]  # an outer room and the rooms its doors open to
    generate_scan(plan, ScanConfig(seed=7, scanned_rooms=rooms)).save(tmp_path / "scan")
    plan.save(tmp_path / "plan")
    args = ["label", str(tmp_path / "scan" / "scan.ply"), "--layout", str(tmp_path / "plan" / "layout.yaml"),
            "-o", str(tmp_path / "out" / "l.ply"), "-q"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "placements fit" in err and "--near" in err and "--force" in err
    assert not (tmp_path / "out").exists()
    assert main(args + ["--force"]) == 0
    assert json.loads((tmp_path / "out" / "l.json").read_text())["verdict"] == "ambiguous"


def test_alignment_files_without_status_load_and_contradictions_are_refused(pentagon, tmp_path):
    layout, s = pentagon
    a = align(s.sensor, layout, AlignConfig(nonrigid=False))
    data = a.to_json()
    old = {k: v for k, v in data.items() if k not in ("status", "verdict", "alternatives")}
    (tmp_path / "old.json").write_text(json.dumps(old))
    assert Alignment.load(tmp_path / "old.json").status == "rejected"  # not accepted: rejected, as it was read
    (tmp_path / "bad.json").write_text(json.dumps({**data, "status": "accepted"}))
    with pytest.raises(Exception, match="status 'accepted' with accepted False"):
        Alignment.load(tmp_path / "bad.json")
    assert Alignment.load(_saved(a, tmp_path)).alternatives == a.alternatives


def test_a_refusal_lists_the_placements_judged_so_a_user_can_choose_the_place_and_the_way_round(pentagon):
    """Told where a refused scan was made, a user still gets it turned in place when a room's shape fits as well
    turned (heldout.py: each of the scans --near left more than 1 m off): a refusal lists the distinct placements
    judged, best first, at most four, the right one among them here, with what each hint takes."""
    import dataclasses

    layout, s = pentagon
    a = align(s.sensor, layout, AlignConfig(nonrigid=False))
    best = max((h["placement"] for h in a.hypotheses if "placement" in h), key=lambda p: p["score"])
    echo = {**best, "x": best["x"] + 0.3, "rotation_deg": best["rotation_deg"] + 3.0, "score": best["score"] - 1e-3}
    refused = dataclasses.replace(a, status="rejected", accepted=False,  # as a noisy scan's fit below the bar is
                                  hypotheses=a.hypotheses + [{"similarity": best["similarity"], "placement": echo}])
    listed = refused.placements_judged()
    assert listed[0] is best and echo not in listed and len(listed) == 4  # five fit; the same place once
    assert [p["score"] for p in listed] == sorted((p["score"] for p in listed), reverse=True)
    right = [p for p in listed if rms_error(Similarity(np.asarray(p["similarity"])), s) < 0.3]
    text = refused.refusal()
    assert "--near X Y --force" in text and "--rotation DEG" in text and "\n" not in text
    assert all(f"({p['x']:.1f}, {p['y']:.1f}) m at {p['rotation_deg']:.0f} deg" in text for p in listed)
    assert len(right) == 1  # one of the five rotations is the truth's


def test_the_overlay_of_an_ambiguous_answer_outlines_each_placement_listed_and_numbers_them(pentagon):
    """Which to choose is easier seen than read: under each listed placement but the one drawn in full, the rim
    of what the scan explored, in its own colour; an accepted answer's picture has none."""
    import cv2

    from meshmap.align.overlay import LISTED_BGR, render_overlay

    layout, s = pentagon
    a = align(s.sensor, layout, AlignConfig(nonrigid=False))
    assert a.status == "ambiguous" and len(a.alternatives) == 5
    picture = render_overlay(s.sensor, layout, a)
    painted = np.all(picture == LISTED_BGR, axis=2)
    contours, _ = cv2.findContours((~s.sensor.unknown).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    rim = max((c[:, 0].astype(float) for c in contours), key=len)
    for p in a.alternatives[1:]:  # each rim where that placement puts it (within the line's rasterisation)
        xy = np.rint(Similarity(np.asarray(p["similarity"]))(rim)).astype(int)
        near = cv2.dilate(painted.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        assert near[xy[:, 1], xy[:, 0]].mean() > 0.95
    assert painted[s.truth(rim).astype(int)[:, 1], s.truth(rim).astype(int)[:, 0]].mean() < 0.5  # not the best's
    near = Hints.from_user(layout, tuple(true_centre(s, layout)))
    hinted = align(s.sensor, layout, AlignConfig(nonrigid=False), near)
    assert hinted.status == "accepted" and not np.all(render_overlay(s.sensor, layout, hinted) == LISTED_BGR, 2).any()


def _saved(a: Alignment, tmp_path) -> str:
    return str(a.save(tmp_path / "a.json"))


def test_one_room_of_a_flat_with_look_alike_rooms_is_ambiguous_until_near_confirms_it():
    """A bedroom scanned alone fits its room and, about as well, the flat's other rooms of its size: the answer
    is ambiguous, its own placement listed, with far less evidence than the whole flat has. --near the room
    leaves its two placements (a rectangle fits itself turned round); with the rotation too it is accepted."""
    plan = apartment_plan(1, width=12.0, depth=9.0)
    flat = plan.layout_map()
    whole = align(scan(flat, 35.0, 1.0, seed=8).sensor, flat)
    bedroom = plan.rooms == next(r for r, name in plan.names.items() if name == "bedroom 1")
    near = cv2.dilate(bedroom.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    s = scan(OccupancyMap.from_masks(flat.occupied & near, bedroom, RES), 35.0, 1.0, seed=8)
    alone = align(s.sensor, flat)
    assert whole.status == "accepted" and alone.status == "ambiguous" and not alone.accepted
    centres = np.array([[p["x"], p["y"]] for p in alone.alternatives])
    assert np.linalg.norm(centres - true_centre(s, flat), axis=1).min() < 0.3
    assert alone.terms["evidence"] < whole.terms["evidence"] - 0.3                     # half as many features fit
    near = align(s.sensor, flat, hints=Hints.from_user(flat, tuple(true_centre(s, flat))))
    assert near.status == "ambiguous" and sorted(round(p["rotation_deg"] % 360) for p in near.alternatives) == [35, 215]
    confirmed = align(s.sensor, flat, hints=Hints.from_user(flat, tuple(true_centre(s, flat)), rotation=(35.0,)))
    assert confirmed.status == "accepted" and rms_error(confirmed.forward, s) < 0.1


def test_a_room_alone_climbs_on_all_its_points_and_a_floor_on_fewer_as_surely():
    """The coarser refinements climb on a share of the scan's points (the finest sigma over theirs) but never on
    fewer than ``coarse_points``: a room scanned alone, a few hundred wall cells, is refined on all of them (cut to
    a fifth, rooms.py's rooms lost hinted answers), and a whole flat, cut, lands where all its points take it."""
    plan = apartment_plan(1, width=12.0, depth=9.0)
    flat = plan.layout_map()
    bedroom = plan.rooms == next(r for r, name in plan.names.items() if name == "bedroom 1")
    near = cv2.dilate(bedroom.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    room = scan(OccupancyMap.from_masks(flat.occupied & near, bedroom, RES), 35.0, 1.0, seed=8)
    whole = scan(flat, 35.0, 1.0, seed=8)
    cfg = AlignConfig()
    uncut = dataclasses.replace(cfg, search=dataclasses.replace(cfg.search, coarse_points=10 ** 9))
    assert np.count_nonzero(room.sensor.occupied) < cfg.search.coarse_points < np.count_nonzero(whole.sensor.occupied)
    a, b = align(room.sensor, flat, cfg), align(room.sensor, flat, uncut)
    assert a.status == b.status and np.array_equal(a.similarity, b.similarity)
    a, b = align(whole.sensor, flat, cfg), align(whole.sensor, flat, uncut)
    assert a.status == b.status == "accepted"
    assert abs(rms_error(a.forward, whole) - rms_error(b.forward, whole)) < 0.005 and rms_error(a.forward, whole) < 0.1


def test_an_answer_accepted_only_on_the_hint_says_so(tmp_path, capsys):
    """Part of a kitchen scanned alone (60 % of it along x), told where and which way round: the walls it saw fit
    there and it is accepted, right, but its score is under the bar an unhinted placement must pass, and the answer
    says that it rests on the hint (the summary, ALIGNMENT.json read back, the command's line); the whole flat told
    where it is, which the maps alone accept there too, does not. The scan sees its walls' faces, as a sensor does:
    made of their whole masses, free on one side only, its bands' middles would be refined onto the kitchen's faces,
    half a partition small (0.050 m off against 0.021 m unrefined; README, *Every room alone*)."""
    plan = apartment_plan(1, width=12.0, depth=9.0)
    flat = plan.layout_map()
    kitchen = plan.rooms == next(r for r, name in plan.names.items() if name == "kitchen")
    faces = cv2.dilate(kitchen.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0  # a sensor sees its walls' faces
    s = scan(OccupancyMap.from_masks(flat.occupied & faces, kitchen, RES), 35.0, 1.0, keep_x=(0, 0.6), seed=8)
    x, y = true_centre(s, flat)
    told = align(s.sensor, flat, hints=Hints.from_user(flat, (x, y), rotation=(35.0,)))
    assert told.status == "accepted" and rms_error(told.forward, s) < 0.05
    assert told.score <= AlignConfig().verdict.threshold and told.on_hint() and told.summary()["on_hint"]
    assert Alignment.load(_saved(told, tmp_path)).on_hint() and told.timings["unhinted"] > 0  # its seconds counted
    whole = scan(flat, 35.0, 1.0, seed=8)
    evidence = align(whole.sensor, flat, hints=Hints.from_user(flat, tuple(true_centre(whole, flat))))
    assert evidence.status == "accepted" and not evidence.on_hint() and not evidence.summary()["on_hint"]
    assert {k: evidence.unhinted[k] for k in ("status", "placements", "same")} == {"status": "accepted",
                                                                                    "placements": 1, "same": True}
    s.sensor.save(tmp_path / "sensor.png")
    flat.save(tmp_path / "layout.png")
    args = ["align", str(tmp_path / "sensor.yaml"), str(tmp_path / "layout.yaml"), "-o", str(tmp_path / "b.json")]
    assert main(args + ["--near", f"{x:.3f}", f"{y:.3f}", "--rotation", "35"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["on_hint"] and "accepted on the hint" in err and "single that place out" in err
    assert f"({told.why_on_hint()})" in err and told.why_on_hint().startswith("unhinted, ")
    # what the maps alone said comes first; a file from before it was kept falls back to the score against the bar
    elsewhere = {"status": "accepted", "placements": 1, "same": False, "x": 3.25, "y": 1.5, "rotation_deg": 90.0}
    assert dataclasses.replace(told, unhinted=elsewhere).why_on_hint() == \
        "unhinted, it is accepted at (3.2, 1.5) m, rotation 90 deg"
    assert dataclasses.replace(told, unhinted={"status": "rejected", "placements": 0, "same": False}).on_hint()
    old = dataclasses.replace(told, unhinted={})
    assert old.on_hint() and old.why_on_hint().startswith("score 0.9") and "at or under the 1.0255" in old.why_on_hint()
    assert not dataclasses.replace(evidence, unhinted={}).on_hint()  # above the bar: its own evidence


def test_a_placement_that_only_fits_is_ambiguous_and_a_near_hint_accepts_it():
    """The verdict's two bars: a placement whose fit (the score without its evidence) does not pass the fit
    threshold, nor its score the threshold, fits nowhere (rejected); one that fits but has too little evidence
    to pass the threshold is ambiguous, listed with every other distinct placement that fits (a room alone
    fits every room of its size); with the user's --near a fit is accepted; above the threshold and
    unrivalled, accepted; a rival scoring as well makes it ambiguous. The fit forgives the layout's walls the
    sensor did not see (the bounds term in place of the reverse fitness), not those across the floor it saw; a
    hint accepts a placement whose walls seen fit, not one that fits because the walls that would refute it were
    not seen."""
    from meshmap.align import VerdictConfig
    from meshmap.align.verdict import Terms, judge

    # how well (the reverse fitness, or for the fit the bounds, and the walls explained) and how much of a scan
    cfg = VerdictConfig(weights=(0.0, 0.5, 0.0, 0.5, 0.0, 0.0, 0.5, 0.0), threshold=0.8, fit_threshold=0.6,
                        hint_threshold=0.6)

    def place(fit, evidence, x=0.0, reverse=None):
        terms = Terms(0.0, fit if reverse is None else reverse, 0.0, fit, 0.0, 0.0, evidence, fit)
        return {"terms": dataclasses.asdict(terms), "x": x, "y": 0.0, "rotation_deg": 0.0}

    assert judge([place(0.5, 0.2)], cfg)[1] == "rejected" and judge([place(0.5, 0.2)], cfg, hinted=True)[1] == "rejected"
    assert judge([place(0.3, 1.2)], cfg)[1] == "accepted"  # a poor fit of much: the score decides
    room = [place(0.7, 0.1), place(0.65, 0.1, x=5.0), place(0.55, 0.1, x=9.0), place(0.69, 0.1, x=0.5)]
    assert judge(room, cfg) == (0, "ambiguous", [1])  # every other distinct place that fits; 0.5 m is the same one
    assert judge([place(0.7, 0.1), place(0.3, 0.1, x=5.0)], cfg) == (0, "ambiguous", [])
    assert judge([place(0.7, 0.1), place(0.3, 0.1, x=5.0)], cfg, hinted=True)[1] == "accepted"
    assert judge([place(0.7, 0.1), place(0.69, 0.1, x=5.0)], cfg, hinted=True)[1] == "ambiguous"  # both fit as well
    assert judge([place(0.7, 0.4), place(0.3, 0.1, x=5.0)], cfg)[1] == "accepted"
    assert judge([place(0.7, 0.4), place(0.68, 0.4, x=5.0)], cfg) == (0, "ambiguous", [1])  # a rival as good
    missed = place(0.9, 0.1, reverse=0.2)  # its layout walls where the sensor saw no wall, none across its floor
    assert cfg.score(list(missed["terms"].values())) < 0.8 and judge([missed], cfg)[1] == "ambiguous"
    assert judge([missed], cfg, hinted=True)[1] == "ambiguous"  # a hint accepts walls seen to fit, not walls missed
    crossed = place(0.9, 0.1, reverse=0.2)
    crossed["terms"]["bounds"] = 0.2  # ... and where they cross the floor it saw
    assert judge([crossed], cfg)[1] == "rejected"


def test_specks_are_not_walls_the_layout_must_explain():
    """A sensor's depth outliers (single occupied cells all over its free space, a fifth of its occupied cells)
    are no walls: aligned as unknown, the scan is accepted with the share of its walls explained of the clean
    scan (counted as walls, 5 % of them dragged the warp metres and had the scan refused). A 1 m wall and an L
    of two 0.4 m walls stay walls; a cell, a diagonal string 0.24 m across and a 0.2 m block are specks at 0.3 m."""
    layout = office_layout()
    s = scan(layout, 30.0, 1.0, keep_x=(0.0, 0.6), seed=4)
    rng = np.random.default_rng(0)
    ys, xs = np.nonzero(s.sensor.free)
    pick = rng.choice(len(ys), int(0.25 * s.sensor.occupied.sum()), replace=False)
    occupied = s.sensor.occupied.copy()
    occupied[ys[pick], xs[pick]] = True
    specked = OccupancyMap.from_masks(occupied, s.sensor.free & ~occupied, RES)
    clean, noisy = align(s.sensor, layout), align(specked, layout)
    assert clean.status == noisy.status == "accepted" and rms_error(noisy.forward, s) < 0.1
    assert abs(noisy.terms["explained"] - clean.terms["explained"]) < 0.02
    added = int(specked.occupied.sum() - s.sensor.occupied.sum())  # some touch a wall or each other: kept
    assert clean.summary()["specks"] == 0 and 0.9 * added <= noisy.summary()["specks"] <= added

    grid, cell = np.zeros((60, 60), bool), 0.02  # m per px
    grid[5, 5:55] = True  # a wall 1 m long
    grid[20:40, 10] = grid[39, 10:30] = True  # an L of two 0.4 m walls
    grid[50:60, 50:60] = True  # a pillar 0.2 m wide: kept at 0.2 m, a speck at 0.3
    grid[30, 40] = True
    grid[45:57, 20:32] = np.eye(12, dtype=bool)  # a diagonal string of cells 0.24 m across, one 8-connected piece
    flagged = specks(grid, extent=round(0.3 / cell))
    assert flagged[30, 40] and flagged[45, 20] and flagged[56, 31] and flagged[55, 55]
    assert not flagged[5].any() and not flagged[20:40, 10].any() and not flagged[39, 10:30].any()
    assert not specks(grid, extent=round(0.2 / cell))[55, 55] and flagged.sum() == 1 + 12 + 100


def test_an_answer_listing_as_many_placements_as_it_may_says_more_may_fit():
    """In a corridor of 24 identical offices one office fits more places than an answer lists (12): the answer
    is ambiguous and says so, in align's message and in label's refusal, so that a user whose office is not
    listed knows to say where with --near, which then accepts it. Four offices fit 8 places (each turned round
    too): all are listed, and nothing more is said."""
    layout, _, s = one_office(12)
    a = align(s.sensor, layout)
    assert a.status == "ambiguous" and len(a.alternatives) == AlignConfig().search.max_keep and a.list_is_full()
    assert "more places may fit as well" in a.refusal()
    near = align(s.sensor, layout, hints=Hints.from_user(layout, (*true_centre(s, layout), 1.0), rotation=(75.0,)))
    assert near.status == "accepted" and rms_error(near.forward, s) < 0.1
    layout, _, s = one_office(2)
    few = align(s.sensor, layout)
    assert few.status == "ambiguous" and len(few.alternatives) == 8 and not few.list_is_full()
    assert "more places" not in few.refusal()



def test_a_search_list_full_of_shrunk_places_still_refines_the_likeliest_scale(tmp_path):
    """The offices in rows drawn at 0.02 m/px with their floors hatched (plan_drawings.py --draw hatches) and a
    degraded scan of a third of the floor (heldout.py's rows_part_noisy): the hatched plan reads within a few
    hundred pixels of the plain one, but enough to fill the coarse search's list with placements shrunk to half,
    and the right one (184th) was never judged: the floor turned round was accepted 14.4 m off. The best coarse
    placements at the likeliest scales (``SearchConfig.likely``) are refined besides, and the right one is
    accepted. Scoring only the free space within the scan's own walls (``SearchConfig.free_core``: the leaks
    through windows land outside the building at the truth) ranks the right one first without them."""
    import importlib.util
    from pathlib import Path

    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.synth import WALL
    from meshmap.synth.degrade import SensorNoise, degrade

    spec = importlib.util.spec_from_file_location(
        "plan_drawings", Path(__file__).resolve().parents[1] / "benchmarks" / "plan_drawings.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    plan = row_office_plan()
    drawn, fine = plan.layout_map(), 0.02
    k = plan.resolution / fine
    image = bench.finer(np.where(drawn.occupied, 0, np.where(drawn.free, 254, 205)).astype(np.uint8), k)
    bench.hatch(image, plan, k, 0, np.random.default_rng(301))
    cv2.imwrite(str(tmp_path / "rows.png"), image)
    layout = read_layout(tmp_path / "rows.png", LayoutOptions(fine)).map
    scan = generate_scan(plan, ScanConfig(seed=301, scanned_fraction=(0.25, 0.45)))
    clean = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    sensor = degrade(clean, SensorNoise.random(np.random.default_rng(308)), seed=308)
    wall = np.flatnonzero(scan.kind == WALL)[::10]
    src, dst = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])

    def error(a: Alignment) -> float:
        return float(np.sqrt(np.mean(np.sum((a.forward(src) - dst) ** 2, 1)))) * fine

    search = AlignConfig().search
    before = align(sensor, layout, AlignConfig(search=dataclasses.replace(search, likely=0, free_core=None)))
    assert before.status == "accepted" and error(before) > 10  # what the search without either gave
    for remedy in (dict(free_core=None), dict(likely=0), {}):
        a = align(sensor, layout, AlignConfig(search=dataclasses.replace(search, **remedy)))
        assert a.status == "accepted" and error(a) < 0.1


def test_the_verdict_weighs_its_terms_in_the_order_of_the_weights():
    from meshmap.align.config import TERMS
    from meshmap.align.verdict import Terms

    assert tuple(Terms.__dataclass_fields__) == TERMS and len(AlignConfig().verdict.weights) == len(TERMS)


def test_a_noisy_room_whose_walls_dropped_out_fits_its_own_room(tmp_path):
    """A bedroom of a small flat scanned alone and degraded as a phone maps it (heldout.py's flat_2_room_noisy):
    most of its walls dropped out, so the flat's walls land where the scan saw floor up to them and no wall
    (reverse fitness 0.36), and it was refused, the user getting nothing. None of the flat's walls crosses the
    floor it saw (bounds near 1): it fits, and the answer is ambiguous, its own room listed."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.synth import WALL
    from meshmap.synth.degrade import SensorNoise, degrade

    plan = apartment_plan(2, width=9.0, depth=7.0)
    saved = plan.save(tmp_path / "flat")
    layout = read_layout(saved["yaml"], LayoutOptions(layout_reading="drawing")).map
    room = next(r for r, name in plan.names.items() if name == "hall")
    scan = generate_scan(plan, ScanConfig(seed=202, scanned_rooms=[room], bend_deg=1.0))
    clean = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    sensor = degrade(clean, SensorNoise.random(np.random.default_rng(218)), seed=218)
    a = align(sensor, layout)
    wall = np.flatnonzero(scan.kind == WALL)[::10]
    src, dst = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    errors = [np.sqrt(np.mean(np.sum((Similarity(np.array(p["similarity"]))(src) - dst) ** 2, 1))) * layout.resolution
              for p in a.alternatives]
    assert a.status == "ambiguous" and min(errors) < 0.1
    assert a.terms["reverse"] < 0.5 and a.terms["bounds"] > 0.7
    cfg = AlignConfig().verdict
    assert cfg.fit(list(a.terms.values())) > cfg.fit_threshold > cfg.fit(list({**a.terms, "bounds": a.terms["reverse"]}.values()))
    other = apartment_plan(1, width=12.0, depth=9.0).layout_map()  # another flat's: not accepted
    assert align(sensor, other).status != "accepted"
    # told where it is, its seen walls still fit too little to accept it there: said so, not "choose with --near"
    middle = layout.pixel_to_world(Similarity.fit(src, dst)(np.argwhere(~sensor.unknown).mean(0)[::-1][None]))[0]
    near = align(sensor, layout, hints=Hints.from_user(layout, tuple(middle)))
    assert near.status == "ambiguous" and near.hinted and "--force takes the best placement there" in near.refusal()
    assert "choose with --near" not in near.refusal() and Alignment.load(_saved(near, tmp_path)).hinted


def test_a_noisy_rooms_floor_seen_through_its_windows_no_longer_pulls_it_into_another_room(tmp_path):
    """A bedroom of a flat scanned alone and degraded as a phone maps it (heldout.py's flat_5_room_noisy): the
    floor it saw through its windows fans out beyond its walls and, placed right, lands outside the flat. Scoring
    all of its free space, the search put it 5 m off in the living room, and told its middle (--near) 3.9 m off:
    what --force would label with. Scoring the free space within its own walls, both are right (within 0.3 m). It
    is still refused: its walls fit too little for the verdict (furniture and clutter unexplained)."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.synth import WALL
    from meshmap.synth.degrade import SensorNoise, degrade

    plan = apartment_plan(5, width=10.5, depth=8.0)
    layout = read_layout(plan.save(tmp_path / "flat")["yaml"], LayoutOptions(layout_reading="drawing")).map
    room = next(r for r, name in plan.names.items() if name == "bedroom 1")
    scan = generate_scan(plan, ScanConfig(seed=205, scanned_rooms=[room], bend_deg=1.0))
    clean = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    sensor = degrade(clean, SensorNoise.random(np.random.default_rng(221)), seed=221)
    wall = np.flatnonzero(scan.kind == WALL)[::10]
    src, dst = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    middle = layout.pixel_to_world(Similarity.fit(src, dst)(np.argwhere(~sensor.unknown).mean(0)[::-1][None]))[0]
    hints = Hints.from_user(layout, tuple(middle))

    def error(a: Alignment) -> float:
        return float(np.sqrt(np.mean(np.sum((a.forward(src) - dst) ** 2, 1)))) * layout.resolution

    every = AlignConfig(search=dataclasses.replace(AlignConfig().search, free_core=None))
    assert error(align(sensor, layout, every)) > 3 and error(align(sensor, layout, every, hints=hints)) > 3
    a, near = align(sensor, layout), align(sensor, layout, hints=hints)
    assert error(a) < 0.3 and error(near) < 0.3
    assert a.status == near.status == "rejected"


def test_a_hint_accepts_walls_seen_to_fit_not_a_room_turned_where_they_were_not_seen(tmp_path):
    """An office of a row of 24 (benchmarks/rooms.py's rows_12, office 22) scanned alone, told --near its middle:
    none of the placements judged is right (turned a quarter round and stretched into the office, 1.6 m off),
    but nothing the scan saw contradicts the first, and the forgiving fit passed it: chosen from the list with
    --rotation, it was accepted 6.6 m off. Its walls seen fit too little for a hint to accept it: ambiguous."""
    from meshmap.convert import convert
    from meshmap.label import mesh_to_pixels
    from meshmap.layouts import LayoutOptions, read_layout
    from meshmap.synth import WALL

    plan = row_office_plan(offices=12, office_width=3.2, office_depth=3.8)
    layout = read_layout(plan.save(tmp_path / "rows")["yaml"], LayoutOptions(layout_reading="drawing")).map
    k, room = next((k, r) for k, (r, name) in enumerate(sorted(plan.names.items())) if name == "office 22")
    scan = generate_scan(plan, ScanConfig(seed=950 + k, scanned_rooms=[room], bend_deg=1.0))
    sensor = convert(np.asarray(scan.mesh.vertices), np.asarray(scan.mesh.faces)).map
    wall = np.flatnonzero(scan.kind == WALL)[::10]
    src, dst = mesh_to_pixels(sensor, np.asarray(scan.mesh.vertices)[wall]), layout.world_to_pixel(scan.true_xy[wall])
    middle = layout.pixel_to_world(Similarity.fit(src, dst)(np.argwhere(~sensor.unknown).mean(0)[::-1][None]))[0]

    def error(p) -> float:
        return float(np.sqrt(np.mean(np.sum((Similarity(np.array(p["similarity"]))(src) - dst) ** 2, 1)))) * layout.resolution

    near = align(sensor, layout, hints=Hints.from_user(layout, tuple(middle)))
    assert near.status == "ambiguous" and min(error(p) for p in near.alternatives) > 1.0
    pick = min(near.alternatives, key=error)
    hints = Hints.from_user(layout, tuple(middle), rotation=(pick["rotation_deg"],))
    assert align(sensor, layout, hints=hints).status == "ambiguous"
    forgiving = AlignConfig(verdict=dataclasses.replace(AlignConfig().verdict, hint_threshold=-np.inf))
    assert align(sensor, layout, forgiving, hints=hints).status == "accepted"  # what the forgiving fit alone gave


def test_bounds_forgive_a_wall_the_sensor_missed_not_one_across_its_floor():
    """The verdict's terms of a room 4 x 3 m whose east wall the sensor missed (its floor seen up to it, nothing
    beyond), the layout mapped onto it exactly: its reverse fitness counts the east wall as unseen, its bounds do
    not (the floor ends there). A layout with a partition across the room's floor lowers both."""
    from meshmap.align.config import VerdictConfig
    from meshmap.align.fitness import distance_map, face_distance
    from meshmap.align.verdict import Cells, verdict_terms

    res, cfg = 0.05, VerdictConfig()
    walls = np.zeros((80, 100), bool)
    walls[10:72, 10] = walls[10:72, 91] = walls[10, 10:92] = walls[71, 10:92] = True  # 4 x 3 m inside
    floor = np.zeros_like(walls)
    floor[11:71, 11:91] = True
    seen = walls & ~(np.arange(100) == 91)[None]  # the east wall missed: unknown

    def terms(layout_walls: np.ndarray):
        cells = Cells.sample(seen, floor, seen | floor, layout_walls, 0.1 / res, cfg)
        same = lambda xy: np.asarray(xy, float)  # noqa: E731  (the placement: the identity)
        return verdict_terms(cells, distance_map(seen), distance_map(~floor), face_distance(layout_walls, floor),
                             distance_map(floor & ~layout_walls), same, same, 0.1 / res, 0.1 / res, 0.3 / res,
                             -1.3, 1.1, np.zeros((0, 2)), same, cfg)

    missed = terms(walls)
    assert missed.reverse < 0.85 and missed.bounds > 0.99  # a quarter of its walls unseen, none across its floor
    partition = walls.copy()
    partition[10:72, 50] = True
    crossed = terms(partition)
    assert crossed.bounds < missed.bounds - 0.1 and crossed.reverse < missed.reverse
