"""Where the global search loses the right placement, stage by stage, on heldout.py's right-building cases.

    python benchmarks/search_stages.py [--cache /tmp/meshmap-heldout2] [--only NAME[,NAME]]

Every sensor map of heldout.py's buildings (the same cache and scans) is aligned to its own layout as
``meshmap align`` does (``align()``), watching the global search (:mod:`meshmap.align.global_search`)
from outside: the coarse correlation's peaks, the coarse hypotheses kept to be refined, and what each
refinement keeps. Printed per case: its status and error (of an ambiguous answer, its listed placement
nearest the truth), then at each stage the rank of the first hypothesis within 1 m RMS of the truth and how
many there were (``-``: none), and the seconds. Last, how
many cases lost their right placement where: never found by the coarse search, found but not kept for
the refinement, lost in a refinement, or judged and still refused by the verdict (a one-room scan whose
right room fits too little), against those answered right.
"""

from __future__ import annotations

import argparse
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import heldout as H  # noqa: E402
import meshmap.align.global_search as G  # noqa: E402
from meshmap.align import align, pipeline  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402

SUCCESS = 1.0  # m RMS


@contextmanager
def watched(stages: list[list], corners: list[np.ndarray]):
    """The global search's hypotheses, appended to ``stages`` as it makes them: every coarse peak (best first),
    then what each drop keeps (the coarse hypotheses refined, the likeliest scales' own, each refinement's); and
    where align() cuts the sensor map and the layout, appended to ``corners`` (px: the search works in the cut
    maps)."""
    coarse, drop, content = G._coarse_search, G._Duplicates.drop, pipeline._content

    def coarse_watched(*args, **kwargs):
        found = coarse(*args, **kwargs)
        stages.append(sorted(found, key=lambda h: -h.score))
        return found

    def drop_watched(self, hyps, *args, **kwargs):
        kept = drop(self, hyps, *args, **kwargs)
        stages.append(kept)
        return kept

    def content_watched(*args, **kwargs):
        corner, part = content(*args, **kwargs)
        corners.append(corner)
        return corner, part

    G._coarse_search, G._Duplicates.drop, pipeline._content = coarse_watched, drop_watched, content_watched
    try:
        yield
    finally:
        G._coarse_search, G._Duplicates.drop, pipeline._content = coarse, drop, content


def first_right(hyps, case: H.Case, b: H.Building, s0: np.ndarray, l0: np.ndarray) -> int | None:
    """The rank of the first hypothesis (cut maps' px) within ``SUCCESS`` of the case's truth, or None."""
    def shift(c):
        return np.array([[1.0, 0.0, c[0]], [0.0, 1.0, c[1]], [0.0, 0.0, 1.0]])

    for k, h in enumerate(hyps):
        if H.rms(case, b, Similarity(shift(l0) @ h.similarity.matrix @ shift(-s0))) < SUCCESS:
            return k
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-heldout2"))
    parser.add_argument("--only", default="", help="buildings whose names contain any of these (comma-separated)")
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    where = {"answered right": 0, "never found": 0, "found, not kept": 0, "lost in a refinement": 0,
             "judged, refused or not listed": 0}
    print(f"{'case':30s} {'status':9s} {'m':>7s}  rank of the right placement / hypotheses: the coarse peaks, those kept,"
          " the likeliest scales' own, after each refinement")
    for b in H.buildings(args.cache):
        if args.only and not any(part in b.name for part in args.only.split(",")):
            continue
        for case in b.cases:
            stages: list[list] = []
            corners: list[np.ndarray] = []
            t = time.perf_counter()
            with watched(stages, corners):
                a = align(case.sensor, b.layout, H.config(b))
            seconds = time.perf_counter() - t
            s0, l0 = corners  # (the sensor map's cut first, then the layout's)
            ranks = [first_right(s, case, b, s0, l0) for s in stages]
            error = H.rms(case, b, a.forward)
            if a.status == "ambiguous":  # the listed placement nearest the truth, as the user chooses it
                error = min([error] + [H.rms(case, b, Similarity(np.array(p["similarity"]))) for p in a.alternatives])
            if error < SUCCESS and a.status != "rejected":
                where["answered right"] += 1
            elif ranks[0] is None:
                where["never found"] += 1
            elif ranks[1] is None and all(r is None for r in ranks[2:]):
                where["found, not kept"] += 1
            elif ranks[-1] is None:
                where["lost in a refinement"] += 1
            else:
                where["judged, refused or not listed"] += 1
            cells = " ".join(f"{'-' if r is None else r:>5}/{len(s):<5d}" for r, s in zip(ranks, stages))
            print(f"{case.name:30s} {a.status:9s} {error:7.2f}  {cells} {seconds:5.2f} s", flush=True)
    total = sum(where.values())
    print(f"\n{total} right-building cases: " + ", ".join(f"{v} {k}" for k, v in where.items()))


if __name__ == "__main__":
    main()
