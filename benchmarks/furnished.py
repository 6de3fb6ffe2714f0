"""The held-out scans of the ipa plans aligned to the same plans with their furniture drawn in.

    python benchmarks/furnished.py [--cache /tmp/meshmap-heldout2] [--only NAME]

Real plans often draw furniture: ../shared/data/ipa_floorplans has each plan also as
``NAME_furnitures.png``, with table and chair legs, plants, cabinets and shelves drawn in as
obstacles. A user's plan is read as it is (meshmap.layouts, a bare image: a drawing), so this
checks that the furniture drawn does not make alignment wrong or refuse what the plain plan gives.
The scans are ``benchmarks/heldout.py``'s (the same seeds and cache: a furnished, bent part of the
rooms, one room, each also degraded); each is aligned to its building's furnished plan (right-building
cases) and to another building's furnished plan (wrong-building cases, paired as heldout.py pairs
them), and judged by the shipped verdict, which was fitted on the plain plans and never on these.
Columns as heldout.py's; its own table gives the same scans against the plain plans.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

import heldout as H  # noqa: E402


def furnished(b: H.Building) -> H.Building:
    """The building with its plan's furnished drawing as the layout (the same pixels, furniture drawn in)."""
    seen, _, _ = H.drawing(H.SHARED / "ipa_floorplans" / f"{b.name}_furnitures.png")
    assert seen.shape == b.layout.shape, b.name
    return replace(b, layout=seen)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=Path("/tmp/meshmap-heldout2"))
    parser.add_argument("--only", default="", help="only the buildings whose name contains this")
    args = parser.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()[0]:.2f}")
    plans = [b for b in H.buildings(args.cache) if b.name in H.IPA]
    if not plans:
        raise SystemExit(f"no ipa plans in {H.SHARED / 'ipa_floorplans'}")
    furnished_of = {b.name: furnished(b) for b in plans}
    out = Path(tempfile.mkdtemp(prefix="furnished-"))  # the results, to judge again (heldout.Result as JSON)
    print(f"results in {out}")
    results = []
    for k, b in enumerate(plans):
        if args.only not in b.name:
            continue
        others = [o for o in plans if o is not b]
        for j, case in enumerate(b.cases):
            wrong = furnished_of[others[(k + j) % len(others)].name]
            for layout_of in (furnished_of[b.name], wrong):
                r = H.one(case, layout_of, layout_of.name == b.name)
                (out / f"{case.name}__{layout_of.name}.json").write_text(json.dumps(r.__dict__, default=float))
                results.append(r)
                print(f"  {case.name:24s} -> {layout_of.name + ' furnished':26s} "
                      f"{'error %6.2f m' % r.best_error if r.right else '':14s} {len(r.placements)} placements, "
                      f"{r.seconds:.2f} s", flush=True)
    names = [b.name for b in plans if args.only in b.name]
    print("\nThe ipa plans with their furniture drawn in, judged by the shipped verdict (never fitted on them)")
    H.table(results, names, {n: H.VerdictConfig() for n in names})
    print(f"load average after {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
