"""The alignment stage on real Halmstad maps (skipped when ../shared is absent)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "halmstad"
pytestmark = pytest.mark.skipif(not (DATA / "maps").is_dir(), reason="Halmstad data (../shared) not available")

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

RES = 0.02


def _load(env: str, name: str):
    from meshmap.occupancy import OccupancyMap

    return (OccupancyMap.load(DATA / "maps" / env / "pseudo_occupancy" / f"{name}.png", RES),
            OccupancyMap.load(DATA / "maps" / env / "layout" / f"{env}_layout.png", RES))


def _keypoint_errors(alignment, env: str, name: str, mapping) -> np.ndarray:
    import halmstad

    ks = halmstad.keypoints(DATA, name, alignment.src_shape[0])
    kl = halmstad.keypoints(DATA, f"{env}_layout", alignment.dst_shape[0])
    a = halmstad.associations(DATA, name, f"{env}_layout")
    _, keep = halmstad.robust_similarity(ks[a[:, 0]], kl[a[:, 1]])
    return np.linalg.norm(mapping(ks[a[keep, 0]]) - kl[a[keep, 1]], axis=1) * RES


@pytest.mark.parametrize("env,name", [("E5", "E5_12"), ("HIH", "HIH_02")])
def test_real_sensor_map_aligns_and_nonrigid_stage_improves_on_the_global_one(env, name):
    from meshmap.align import align
    from meshmap.align.similarity import Similarity

    sensor, layout = _load(env, name)
    a = align(sensor, layout)
    nonrigid = np.sqrt(np.mean(_keypoint_errors(a, env, name, a.forward) ** 2))
    rigid = np.sqrt(np.mean(_keypoint_errors(a, env, name, Similarity(a.similarity)) ** 2))
    # the verdict may find too little of a small real map to single its place out (benchmarks/heldout.py), but no
    # other placement rivals it
    assert len(a.alternatives) <= 1 and a.status != "rejected"
    assert nonrigid < 0.3 and nonrigid < rigid


def test_sensor_map_against_another_buildings_layout_is_rejected():
    from meshmap.align import align

    sensor, _ = _load("HIH", "HIH_01")
    _, other = _load("E5", "E5_01")
    assert align(sensor, other).status == "rejected"
