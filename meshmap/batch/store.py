"""The resume store: OUT_DIR/SCAN_ID/ holds a scan's results, whole or not at all.

A scan's folder is built as OUT_DIR/.SCAN_ID.XXXX.partial and renamed into
place when complete, its record ``_batch.json`` inside. The record carries the
scan's *input key*: the SHA-256 of its input files' contents (the full files,
the layout YAML's image included) and its options. A later run skips a scan
whose folder holds a final record with the same key; any other scan, and the
``.partial`` leftovers of a run that died, are done again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from meshmap import code_digest
from meshmap.batch.manifest import ScanJob
from meshmap.fileio import atomic_path, chmod_as_created, write_json

RECORD = "_batch.json"  # ids cannot start with "_", so no scan's own file is called this
FINAL = {"labelled", "rejected", "ambiguous", "failed"}  # the same inputs would give the same again
PARTIAL = ".partial"
HASHES = ".hashes.json"  # content hashes by (path, size, mtime): a resumed run re-reads only changed files


def input_files(job: ScanJob) -> list[Path]:
    """Every file the scan's result depends on: mesh, layout (and the image a layout YAML names), rooms, names."""
    from meshmap.layouts.cache import layout_files

    return [job.mesh, *layout_files(job.layout), *(p for p in (job.rooms, job.names) if p is not None)]


class Hasher:
    """SHA-256 of file contents, remembered in OUT_DIR/.hashes.json by path, size and mtime."""

    def __init__(self, out_dir: Path):
        self.path = out_dir / HASHES
        try:
            self.known = json.loads(self.path.read_text())
        except (OSError, ValueError):
            self.known = {}

    def __call__(self, path: Path) -> str | None:
        """The file's SHA-256, or None when it cannot be read (the scan's task reports why)."""
        try:
            stat = path.stat()
        except OSError:
            return None
        stamp = f"{stat.st_size}:{stat.st_mtime_ns}"
        entry = self.known.get(str(path))
        if entry and entry["stamp"] == stamp:
            return entry["sha256"]
        digest = hashlib.sha256()
        try:
            with open(path, "rb") as fh:
                while block := fh.read(1 << 20):
                    digest.update(block)
        except OSError:
            return None
        self.known[str(path)] = {"stamp": stamp, "sha256": digest.hexdigest()}
        return digest.hexdigest()

    def save(self) -> None:
        with atomic_path(self.path) as tmp:
            write_json(tmp, self.known)


def input_key(job: ScanJob, hasher: Hasher) -> str:
    """SHA-256 over the scan's input contents, options and the meshmap code itself: equal key, equal result."""
    from meshmap import __version__

    described = {"files": {str(p): hasher(p) for p in input_files(job)},
                 "layout_options": dataclasses.asdict(job.layout_options), "options": job.options,
                 "meshmap": __version__, "code": code_digest()}
    return hashlib.sha256(json.dumps(described, sort_keys=True).encode()).hexdigest()


def finished(out_dir: Path, job: ScanJob, key: str) -> dict | None:
    """The record of an earlier run that did this scan with these inputs, else None."""
    try:
        record = json.loads((out_dir / job.id / RECORD).read_text())
    except (OSError, ValueError):
        return None
    return record if record.get("key") == key and record.get("status") in FINAL else None


def start(out_dir: Path, scan_id: str) -> Path:
    """A fresh folder to build a scan's results in, with the permissions a plain mkdir would give."""
    folder = Path(tempfile.mkdtemp(prefix=f".{scan_id}.", suffix=PARTIAL, dir=out_dir))
    chmod_as_created(folder, 0o777)
    return folder


def commit(folder: Path, out_dir: Path, scan_id: str) -> Path:
    """Put a complete folder in place of OUT_DIR/SCAN_ID, replacing an older one.

    A folder cannot be renamed onto a full one: the old one is first renamed
    aside. A crash between the two renames leaves no OUT_DIR/SCAN_ID, which a
    resumed run simply does again.
    """
    final = out_dir / scan_id
    old = None
    if final.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{scan_id}.old.", suffix=PARTIAL, dir=out_dir))
        os.rename(final, old / scan_id)
    os.rename(folder, final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return final


def sweep(out_dir: Path) -> int:
    """Remove the half-built folders of runs that died; returns how many."""
    leftovers = [p for p in out_dir.glob(f".*{PARTIAL}") if p.is_dir()]
    for p in leftovers:
        shutil.rmtree(p, ignore_errors=True)
    return len(leftovers)
