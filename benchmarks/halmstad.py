"""Benchmark ``meshmap align`` on the Halmstad maps (E5 office, HIH apartment), paper Table I style.

    python benchmarks/halmstad.py [--data ../shared/data/halmstad] [--cross] [--only E5_0] [--repeat 3]
                                  [--baseline ../main] [--cold]

Every sensor map is aligned to its building's layout by the whole command
(``meshmap align``, timed as a subprocess) and scored with the hand-annotated keypoints
(see the data's CONVENTIONS.md): per-map RMS keypoint error in metres (0.02 m/px
layout), success when under 1 m, and sensor-to-sensor pairs through the layout.
Annotation mistakes are found from the annotations alone and left out of every row
alike: a keypoint pair is dropped when its residual under the similarity fitted to
the map's annotations exceeds the 99th percentile of a Rayleigh distribution scaled to
the residuals' median (2.58 x median), refitting until stable; sensor-to-sensor pairs
use the same rule on their residuals under both maps' annotation-fitted similarities.
``--cross`` also aligns every sensor map to the other building's layout and reports
the ROC AUC of the verdict's fitness and the threshold that separates best. Last, the
median seconds per alignment: the whole command (wall and CPU, each map's median of
``--repeat`` runs) and align() by stage, with the load average (the machine is shared);
``--baseline DIR`` also times another checkout's command, interleaved, and prints the ratio.
Each checkout keeps the plans it reads in a cache of its own, made empty for the run (``meshmap.layouts.cache``,
as a user's commands on one building do): the first command on each plan reads it, and its seconds are printed
apart; ``--cold`` turns the cache off, every command reading its plan.
Each checkout's meshmap is compiled to bytecode before it is timed (``compileall``), as pip installs it: the
commands do not pay for compiling its modules, which a machine setting PYTHONDONTWRITEBYTECODE (this one
does) would otherwise make them do on every run, 0.08-0.1 s.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from meshmap.align import Alignment, VerdictConfig, align  # noqa: E402
from meshmap.align.similarity import Similarity  # noqa: E402
from meshmap.occupancy import OccupancyMap  # noqa: E402

RES = 0.02  # m per px, layouts (and sensor maps, nominally)
RAYLEIGH_99 = np.sqrt(2 * np.log(100)) / np.sqrt(2 * np.log(2))  # 99th percentile / median = 2.58
SUCCESS = 1.0  # m
ENVS = {"E5": 14, "HIH": 4}


@dataclass
class MapResult:
    name: str
    env: str
    alignment: Alignment
    seconds: float  # the whole command, wall
    cpu: float  # the whole command, user + system
    src: np.ndarray  # associated sensor keypoints (px), outliers dropped
    dst: np.ndarray  # their layout keypoints (px)
    reference: Similarity  # the best similarity fitted to the annotations
    errors: dict = field(default_factory=dict)  # row -> per-keypoint errors (m)
    baseline: tuple[float, float] | None = None  # wall, CPU seconds of the baseline's command (--baseline)

    def mapper(self, row: str):
        return {"rigid reference": self.reference, "global stage": Similarity(self.alignment.similarity),
                "nonrigid stage": self.alignment.forward}[row]


ROWS = ("rigid reference", "global stage", "nonrigid stage")


def keypoints(data: Path, name: str, height: int) -> np.ndarray:
    k = np.load(data / "annotations" / f"keypoints_{name}.npy", allow_pickle=True).astype(float)
    return np.c_[k[:, 0], height - 1 - k[:, 1]]  # origin lower-left -> top-left


def associations(data: Path, a: str, b: str) -> np.ndarray:
    rows = np.load(data / "annotations" / f"association_{a}_{b}.npy", allow_pickle=True)
    return np.array([r for r in rows if r[0] is not None and r[1] is not None], int).reshape(-1, 2)


def robust_similarity(src: np.ndarray, dst: np.ndarray) -> tuple[Similarity, np.ndarray]:
    """Similarity fitted to annotated pairs with mistakes trimmed; returns it and the inlier mask."""
    keep = np.ones(len(src), bool)
    for _ in range(10):
        sim = Similarity.fit(src[keep], dst[keep])
        r = np.linalg.norm(sim(src) - dst, axis=1)
        new = inliers(r)
        if np.array_equal(new, keep):
            break
        keep = new
    return sim, keep


def inliers(residuals: np.ndarray) -> np.ndarray:
    """Residuals within the Rayleigh 99th percentile implied by their median (robust 2D error scale)."""
    return residuals <= RAYLEIGH_99 * np.median(residuals)


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(e)))) if len(e) else float("nan")


def run_command(sensor: Path, layout: Path, out: Path, code: Path = REPO, cache: str = "off") -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of one ``meshmap align`` process, of the meshmap in ``code``, keeping
    the plans it reads in ``cache`` (a folder, or off)."""
    t, cpu = time.perf_counter(), _children_cpu()
    proc = subprocess.run([sys.executable, "-m", "meshmap.cli", "align", str(sensor), str(layout), "-o", str(out),
                           "--src-resolution", str(RES), "--dst-resolution", str(RES)],
                          capture_output=True, text=True, cwd=code, env={**_environment(code), "MESHMAP_CACHE": cache})
    if proc.returncode:
        raise SystemExit(f"meshmap align {sensor.name} failed: {proc.stderr.strip()}")
    return time.perf_counter() - t, _children_cpu() - cpu


def compile_code(code: Path) -> None:
    """The meshmap in ``code`` compiled to bytecode (its ``__pycache__``), as an installed one is."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(code / "meshmap")], check=True,
                   env=_environment(code), stdout=subprocess.DEVNULL)


def _environment(code: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}  # the bytecode is read
    return {**env, "PYTHONPATH": str(code)}


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def align_all(data: Path, only: str, tmp: Path, repeat: int = 1, baseline: Path | None = None,
              cold: bool = False) -> tuple[list[MapResult], dict[str, float]]:
    """Every map aligned (``repeat`` times, the median seconds kept) and scored; and the seconds of the first
    command on each building's plan, which read it (the others read it from the cache unless ``cold``)."""
    results, first = [], {}
    for code in filter(None, (REPO, baseline)):
        compile_code(code)
    caches = ["off"] * 2 if cold else [str(tmp / "cache"), str(tmp / "baseline-cache")]
    for env, n in ENVS.items():
        layout_path = data / "maps" / env / "layout" / f"{env}_layout.png"
        layout_h = OccupancyMap.load(layout_path, RES).shape[0]
        kl = keypoints(data, f"{env}_layout", layout_h)
        for i in range(1, n + 1):
            name = f"{env}_{i:02d}"
            if only not in name:
                continue
            sensor_path = data / "maps" / env / "pseudo_occupancy" / f"{name}.png"
            runs = [[run_command(sensor_path, layout_path, tmp / f"{name}.json", REPO, caches[0])]
                    + ([run_command(sensor_path, layout_path, tmp / "baseline.json", baseline, caches[1])]
                       if baseline else [])
                    for _ in range(repeat)]  # interleaved with the baseline: both see the same load
            first.setdefault(env, runs[0][0][0])
            (seconds, cpu), *before = np.median(runs, axis=0)
            A = Alignment.load(tmp / f"{name}.json")
            ks = keypoints(data, name, A.src_shape[0])
            a = associations(data, name, f"{env}_layout")
            ref, keep = robust_similarity(ks[a[:, 0]], kl[a[:, 1]])
            r = MapResult(name, env, A, seconds, cpu, ks[a[keep, 0]], kl[a[keep, 1]], ref,
                          baseline=tuple(before[0]) if before else None)
            for row in ROWS:
                r.errors[row] = np.linalg.norm(r.mapper(row)(r.src) - r.dst, axis=1) * RES
            results.append(r)
            print(f"  {name}: {rms(r.errors['global stage']):.3f} m -> {rms(r.errors['nonrigid stage']):.3f} m "
                  f"(reference {rms(r.errors['rigid reference']):.3f}), {seconds:.2f} s, "
                  f"{A.status if A.accepted else A.status.upper()}, {A.nonrigid.get('summary', '')[:40]}", flush=True)
    return results, first


def pair_errors(data: Path, results: list[MapResult], row: str) -> list[np.ndarray]:
    """Sensor-to-sensor pairs: both maps' associated keypoints mapped into the layout and compared there."""
    by_name = {r.name: r for r in results}
    out = []
    for a in results:
        for b in results:
            if a is b or a.env != b.env:
                continue
            path = data / "annotations" / f"association_{a.name}_{b.name}.npy"
            if not path.is_file():
                continue
            assoc = associations(data, a.name, b.name)
            ka = keypoints(data, a.name, a.alignment.src_shape[0])[assoc[:, 0]]
            kb = keypoints(data, b.name, b.alignment.src_shape[0])[assoc[:, 1]]
            # annotation mistakes: pairs far apart under both maps' annotation-fitted similarities
            ref = np.linalg.norm(a.reference(ka) - b.reference(kb), axis=1) * RES
            keep = inliers(ref)
            pa, pb = by_name[a.name].mapper(row)(ka[keep]), by_name[b.name].mapper(row)(kb[keep])
            out.append(np.linalg.norm(pa - pb, axis=1) * RES)
    return out


def print_table(data: Path, results: list[MapResult], first: dict[str, float], cold: bool = False) -> None:
    print("\nPer map: RMS keypoint error (m); fitness forward / reverse; verdict; seconds (whole command)")
    print(f"{'map':8s} {'keypts':>6s} {'reference':>9s} {'global':>8s} {'nonrigid':>8s} {'fwd':>6s} {'rev':>6s} "
          f"{'verdict':>9s} {'s':>6s}")
    for r in results:
        print(f"{r.name:8s} {len(r.src):6d} {rms(r.errors['rigid reference']):9.3f} {rms(r.errors['global stage']):8.3f} "
              f"{rms(r.errors['nonrigid stage']):8.3f} {r.alignment.fitness_forward:6.3f} "
              f"{r.alignment.fitness_reverse:6.3f} {r.alignment.status:>9s} {r.seconds:6.2f}")
    print("\nTable I style (sensor-to-layout per map; sensor-to-sensor pairs through the layout)")
    head = (f"{'method':16s} {'home %':>7s} {'office %':>8s} {'total %':>8s} {'RMS all':>8s} {'median':>7s} "
            f"{'pairs %':>8s} {'pair RMS':>8s} {'s median':>8s} {'s mean':>7s}")
    print(head)
    for row in ROWS:
        per = {r.name: rms(r.errors[row]) for r in results}
        ok = {k: v < SUCCESS for k, v in per.items()}
        home = [ok[r.name] for r in results if r.env == "HIH"]
        office = [ok[r.name] for r in results if r.env == "E5"]
        pairs = pair_errors(data, results, row)
        pair_ok = [rms(e) < SUCCESS for e in pairs]
        if row == "rigid reference":
            secs = ["-", "-"]
        else:
            s = [r.alignment.timings["global"] if row == "global stage" else r.seconds for r in results]
            secs = [f"{np.median(s):.2f}", f"{np.mean(s):.2f}"]
        print(f"{row:16s} {_pct(home):>7s} {_pct(office):>8s} {_pct(home + office):>8s} "
              f"{rms(np.concatenate([r.errors[row] for r in results])):8.3f} {np.median(list(per.values())):7.3f} "
              f"{_pct(pair_ok):>8s} {rms(np.concatenate(pairs)) if pairs else float('nan'):8.3f} "
              f"{secs[0]:>8s} {secs[1]:>7s}")
    print("(global-stage seconds: the global search inside the command; nonrigid: the whole command)")
    print_seconds(results, first, cold)


def print_seconds(results: list[MapResult], first: dict[str, float], cold: bool = False) -> None:
    """Median seconds per alignment: the whole command (wall, CPU) and align() by stage (wall, in the command);
    the first command on each plan (``first``, wall), which read it."""
    stages = list(results[0].alignment.timings)
    rows = {"command, wall": [r.seconds for r in results], "command, CPU": [r.cpu for r in results],
            "align(), wall": [sum(r.alignment.timings.values()) for r in results]}
    rows.update({f"  {k}": [r.alignment.timings.get(k, 0.0) for r in results] for k in stages})
    print(f"\nSeconds per alignment ({len(results)} maps, serial; load average {os.getloadavg()[0]:.2f} now)")
    print(f"{'':22s} {'median':>7s} {'min':>6s} {'max':>6s}")
    for name, v in rows.items():
        print(f"{name:22s} {np.median(v):7.2f} {min(v):6.2f} {max(v):6.2f}")
    if results[0].baseline is not None:
        for k, what in enumerate(("wall", "CPU")):
            base = [r.baseline[k] for r in results]
            ratio = np.median([(r.seconds, r.cpu)[k] / b for r, b in zip(results, base)])
            print(f"{'baseline, ' + what:22s} {np.median(base):7.2f} {min(base):6.2f} {max(base):6.2f}   "
                  f"(this / baseline, median per map: {ratio:.2f})")
    print("every command read its plan (--cold)" if cold else "the plan read from the cache but by the first "
          "command on it: " + ", ".join(f"{env}'s first {s:.2f} s" for env, s in first.items()))


def cross_check(data: Path, results: list[MapResult]) -> None:
    """Fig. 7b: every sensor map also against the other building's layout; ROC AUC of the verdict's score."""
    layouts = {env: OccupancyMap.load(data / "maps" / env / "layout" / f"{env}_layout.png", RES) for env in ENVS}
    rule = VerdictConfig()
    right = [r.alignment.score for r in results if rms(r.errors["nonrigid stage"]) < SUCCESS]
    wrong = [r.alignment.score for r in results if rms(r.errors["nonrigid stage"]) >= SUCCESS]
    print("\nCross-building alignments (sensor map -> the other building's layout)")
    for r in results:
        other = next(e for e in ENVS if e != r.env)
        sensor = OccupancyMap.load(data / "maps" / r.env / "pseudo_occupancy" / f"{r.name}.png", RES)
        A = align(sensor, layouts[other])
        wrong.append(A.score)
        print(f"  {r.name} -> {other}: forward {A.fitness_forward:.3f} reverse {A.fitness_reverse:.3f} "
              f"score {A.score:.3f} {A.status}", flush=True)
    pos, neg = np.array(right), np.array(wrong)
    print(f"verdict score: right {len(pos)} (min {pos.min():.3f}), wrong {len(neg)} (max {neg.max():.3f}); "
          f"ROC AUC {_auc(pos, neg):.3f}; configured threshold {rule.threshold}")


def _auc(pos: np.ndarray, neg: np.ndarray) -> float:
    if not (len(pos) and len(neg)):
        return float("nan")
    return float(np.mean(pos[:, None] > neg[None, :]) + 0.5 * np.mean(pos[:, None] == neg[None, :]))


def _pct(flags: list[bool]) -> str:
    return f"{100 * np.mean(flags):.1f}" if flags else "-"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO / ".." / "shared" / "data" / "halmstad")
    parser.add_argument("--only", default="", help="only maps whose name contains this")
    parser.add_argument("--repeat", type=int, default=1, help="run each command this often, keep the median seconds")
    parser.add_argument("--baseline", type=Path, help="another meshmap checkout (e.g. main) timed in the same run")
    parser.add_argument("--cross", action="store_true", help="also align to the other building (ROC AUC of the verdict)")
    parser.add_argument("--cold", action="store_true", help="keep no plan read (MESHMAP_CACHE=off): every command "
                        "reads its plan")
    args = parser.parse_args()
    if not (args.data / "maps").is_dir():
        raise SystemExit(f"no Halmstad data at {args.data}")
    print(f"cores {os.cpu_count()}, load average before {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        results, first = align_all(args.data, args.only, Path(tmp), args.repeat, args.baseline, args.cold)
    print_table(args.data, results, first, args.cold)
    if args.cross:
        cross_check(args.data, results)
    print(f"load average after {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
