"""``meshmap batch``: every scan of a manifest labelled on a Dask cluster, resumable."""

from __future__ import annotations

import contextlib
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

from meshmap.batch import store
from meshmap.batch.floors import fuse_floors
from meshmap.batch.index import index_html
from meshmap.batch.manifest import ScanJob, read_manifest
from meshmap.batch.tasks import label_scan
from meshmap.errors import MeshmapError
from meshmap.fileio import atomic_group, stage, write_json

SUMMARY = "batch.json"  # OUT_DIR/batch.json: every scan's record of the last run
INDEX = "index.html"  # OUT_DIR/index.html: the same as a page, with the floors' pictures


@dataclass
class BatchResult:
    """What a batch run did: every scan's record, in manifest order, and which were done earlier."""

    records: list[dict]
    skipped: list[str]  # ids finished by an earlier run with the same inputs
    dashboard: str | None
    seconds: float
    floors: list[dict] = field(default_factory=list)

    def lines(self) -> list[str]:
        counts = {s: sum(r["status"] == s for r in self.records) for s in dict.fromkeys(r["status"] for r in self.records)}
        lines = [f"{len(self.records)} scans: " + ", ".join(f"{n} {s}" for s, n in counts.items())
                 + f" ({len(self.skipped)} done by an earlier run), {self.seconds:.1f} s"]
        lines += [f"  {r['id']}: {r['status']}: {r['reason']}" for r in self.records if r["status"] != "labelled"]
        lines += [f"floor {f['floor']}: {len(f['scans'])} scans fused, {f['cells_seen']} cells seen "
                  f"({f['cells_seen_twice']} by two or more)" for f in self.floors]
        return lines


def run_batch(manifest: str | Path, out_dir: str | Path, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True, log: Callable[[str], None] = print) -> BatchResult:
    """Label every scan of ``manifest`` into OUT_DIR/SCAN_ID/ on Dask, skipping those already done.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (one thread each); default one per core.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``) to use instead;
        its workers must see the manifest's files and OUT_DIR at the same paths.
    """
    t0 = time.perf_counter()
    jobs = read_manifest(manifest)
    out = Path(out_dir).resolve()
    if out.exists() and not out.is_dir():
        raise MeshmapError(out, "not a folder")
    out.mkdir(parents=True, exist_ok=True)
    store.sweep(out)
    hasher = store.Hasher(out)
    keys = {job.id: store.input_key(job, hasher) for job in jobs}
    hasher.save()
    records = {job.id: store.finished(out, job, keys[job.id]) for job in jobs}
    skipped = [i for i, r in records.items() if r is not None]
    todo = [job for job in jobs if records[job.id] is None]
    log(f"meshmap batch: {len(jobs)} scans, {len(skipped)} done by an earlier run, {len(todo)} to do")
    dashboard = None
    if todo:  # else no cluster to start: the floors and the page are made again from the records
        with _client(workers, scheduler) as client:
            dashboard = client.dashboard_link
            log(f"meshmap batch: Dask dashboard at {dashboard}")
            for record in _run(client, todo, out, keys, progress):
                records[record["id"]] = record
    floors = fuse_floors(out, jobs, records)
    result = BatchResult([records[job.id] for job in jobs], skipped, dashboard, 0.0, floors)
    result.seconds = round(time.perf_counter() - t0, 2)
    with atomic_group() as staged:
        write_json(stage(staged, out / SUMMARY), {"manifest": str(Path(manifest).resolve()), "seconds": result.seconds,
                                                  "skipped": skipped, "scans": result.records, "floors": floors})
        stage(staged, out / INDEX).write_text(index_html(out, result.records, floors, f"meshmap batch: {manifest}"),
                                              encoding="utf-8")
    log(f"meshmap batch: wrote {out / INDEX}")
    return result


def _run(client, jobs: list[ScanJob], out: Path, keys: dict[str, str], progress: bool) -> Iterator[dict]:
    """Submit one task per scan; yield each record as its task ends, with a progress bar over scans."""
    from distributed import as_completed
    from tqdm import tqdm

    futures = {client.submit(label_scan, job, str(out), keys[job.id], key=f"label-{job.id}-{keys[job.id][:12]}",
                             pure=False): job for job in jobs}
    with tqdm(total=len(jobs), unit="scan", disable=None if progress else True, desc="scans") as bar:
        for future in as_completed(futures):
            job = futures[future]
            try:
                record = future.result()
            except Exception as exc:  # noqa: BLE001 - a worker died under the task (memory, a signal): redo later
                record = {"id": job.id, "floor": job.floor, "key": keys[job.id], "status": "error",
                          "reason": f"{type(exc).__name__}: {' '.join(str(exc).split())}", "job": job.describe()}
            bar.update()
            if record["status"] != "labelled":
                bar.write(f"{job.id}: {record['status']}: {record['reason']}", file=sys.stderr)
            yield record


@contextlib.contextmanager
def _client(workers: int | None, scheduler: str | None):
    """A Dask client: of the cluster at ``scheduler``, else of a LocalCluster of ``workers`` processes."""
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError:
        raise MeshmapError(None, "meshmap batch needs Dask: pip install 'meshmap[batch]'") from None
    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise MeshmapError(None, f"no Dask scheduler at {scheduler} ({' '.join(str(exc).split())})") from None
        with client:
            yield client
        return
    n = len(os.sched_getaffinity(0)) if workers is None else workers
    if n < 1:
        raise MeshmapError(None, f"--workers must be at least 1, got {n}")
    # One thread per worker process; Dask's nanny also sets OMP/MKL/OPENBLAS_NUM_THREADS=1 in each. Not its
    # MALLOC_TRIM_THRESHOLD_=65536: glibc then hands every freed map-sized array back to the kernel and takes it
    # again, which cost 80 % more CPU per scan (benchmarks/batch.py); glibc's own thresholds bound memory well.
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}), \
            LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":8787") as cluster, \
            Client(cluster) as client:
        yield client
