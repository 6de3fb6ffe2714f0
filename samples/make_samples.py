"""Regenerate the bundled samples deterministically: ``python samples/make_samples.py``.

Writes ``meshmap/samples/apartment/`` (package data, so ``meshmap demo`` runs
from any folder once installed): a synthetic +Y-up scan of a procedural flat
(``scan.ply``, ``ground_truth.npz``) and the flat's layout (``layout.png`` +
``layout.yaml``, ``rooms.png``, ``names.json``). See ``samples/README.md``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from meshmap.synth import ScanConfig, apartment_plan, generate_scan

BUNDLED = Path(__file__).resolve().parents[1] / "meshmap" / "samples"
PLAN_SEED, SCAN_SEED = 7, 11
APARTMENT = ScanConfig(seed=SCAN_SEED, scanned_rooms=("hall", "living room", "kitchen", "bedroom 1"), face_size=0.09,
                       up="y", tilt_deg=1.5, bend_deg=3.0, scale_drift=0.02)


def main(out: Path = BUNDLED / "apartment") -> int:
    plan = apartment_plan(seed=PLAN_SEED, resolution=0.05)
    plan.save(out)
    scan = generate_scan(plan, APARTMENT)
    scan.save(out)
    names = ", ".join(plan.names[r] for r in scan.scanned_rooms)
    print(f"{out}: {len(scan.mesh.faces)} faces, {len(scan.mesh.vertices)} vertices; scanned: {names}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
