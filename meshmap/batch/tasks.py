"""What a Dask worker runs for one scan: ``meshmap label`` into a private folder, then commit it."""

from __future__ import annotations

import dataclasses
import functools
import os
import shutil
import socket
import time
from datetime import datetime, timezone
from pathlib import Path

from meshmap.batch import store
from meshmap.batch.manifest import ScanJob
from meshmap.errors import MeshmapError
from meshmap.fileio import write_json

LAYOUT_CACHE = 4  # layouts a worker keeps read (one floor's scans mostly follow each other)


def label_scan(job: ScanJob, out_dir: str, key: str) -> dict:
    """Label one scan into OUT_DIR/ID/ and return its record (also OUT_DIR/ID/_batch.json).

    Bad input and refused alignments are recorded with their one-line reason
    (the :class:`MeshmapError` message) and committed, so a resumed run does not
    try them again while their inputs stay the same. Anything else (a bug, a
    full disk) is returned as status ``error`` and not committed: it is redone.
    """
    from threadpoolctl import threadpool_limits

    from meshmap.label import RefusedAlignment, label_file

    out = Path(out_dir)
    t0, cpu0 = time.perf_counter(), time.process_time()
    record = {"id": job.id, "floor": job.floor, "key": key, "status": "labelled", "reason": "",
              "worker": f"{socket.gethostname()}:{os.getpid()}", "job": job.describe()}
    folder = store.start(out, job.id)
    try:
        with threadpool_limits(1):  # one worker, one core: BLAS threads would fight the other workers
            outcome = label_file(job.mesh, job.layout, folder / f"{job.id}.ply", job.layout_options.resolution,
                                 job.rooms, job.names, per_room=job.options.get("per_room", False),
                                 intermediate=True, force=job.options.get("force", False), cfg=_config(job),
                                 progress=False, plan=_layout(job), room=job.options.get("room"),
                                 near=job.options.get("near"), rotation=job.options.get("rotation"))
        summary = outcome.summary
        record.update(verdict=summary["alignment"]["status"], alignment=summary["alignment"], warnings=outcome.warnings,
                      rooms=[r["name"] or str(r["id"]) for r in summary["legend"]],
                      files=sorted(p.name for p in folder.iterdir()))
    except RefusedAlignment as exc:
        summary = exc.alignment.summary()
        record.update(status=summary["status"], verdict=summary["status"], reason=one_line(exc), alignment=summary)
    except (MeshmapError, OSError) as exc:
        record.update(status="failed", reason=one_line(exc))
    except Exception as exc:  # noqa: BLE001 - a bug must not stop the batch; it is reported, not committed
        shutil.rmtree(folder, ignore_errors=True)
        return {**record, "status": "error", "reason": one_line(exc, type(exc).__name__),
                "seconds": round(time.perf_counter() - t0, 2)}
    record["seconds"] = round(time.perf_counter() - t0, 2)
    record["cpu_seconds"] = round(time.process_time() - cpu0, 2)  # all the worker's threads: wall / cpu = contention
    record["finished"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    write_json(folder / store.RECORD, record)
    store.commit(folder, out, job.id)
    return record


def one_line(exc: BaseException, prefix: str = "") -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return f"{prefix}: {text}" if prefix else text


def _config(job: ScanJob):
    from meshmap.label import LabelConfig

    cfg = LabelConfig()
    convert = {k: job.options[k] for k in ("resolution", "up") if k in job.options}
    return dataclasses.replace(cfg, convert=dataclasses.replace(cfg.convert, **convert)) if convert else cfg


def _layout(job: ScanJob):
    """The scan's layout, read once per worker process while its files stay the same."""
    from meshmap.layouts.cache import layout_files

    stamp = tuple((s.st_size, s.st_mtime_ns) for s in (p.stat() for p in layout_files(job.layout) if p.is_file()))
    return _read_layout(job.layout, job.layout_options, stamp)


@functools.lru_cache(maxsize=LAYOUT_CACHE)
def _read_layout(path: Path, options, stamp):
    from meshmap.layouts import read_layout

    return read_layout(path, options)
