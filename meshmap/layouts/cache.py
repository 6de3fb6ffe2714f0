"""Plans read once: every command that takes a layout (align, segment, label, batch) reads it through
:func:`~meshmap.layouts.read_layout`, which keeps what it read on disk and reads it again from there.

Reading a plan is the slow part of a command on it for many plans: a school's DXF takes 6.4 s at 0.02 m/px, a
pavilion's 1.4 s, an office drawing's PNG 0.2-0.35 s of every alignment to it, and a user aligns and labels
many scans of one building. An entry is found by the plan's files' contents (a ROS YAML's image too),
where they lie, the reading options and the reader itself (meshmap's own source, the versions of the
libraries that draw and read), so a plan edited, read otherwise or by other code is read again. What
the cache gives back is what reading gives, to the bit.

``MESHMAP_CACHE``: the directory (default ``$XDG_CACHE_HOME/meshmap``, else ``~/.cache/meshmap``), or
``off`` to read every plan anew. The least recently used entries go beyond ``MAX_BYTES``. A cache that
cannot be written, or an entry that cannot be read, only costs the reading.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

ENV = "MESHMAP_CACHE"
OFF = {"", "0", "off", "no", "false"}
MAX_BYTES = 1 << 30  # all entries together; E5's PNG plan takes 3.8 MB, a school's DXF 7.6 MB
FORMAT = 1  # of the entries: a change of what they hold makes every older one a miss
MASKS = ("walls", "inside", "outside", "openings")


def directory() -> Path | None:
    """Where the entries are kept, or None when ``MESHMAP_CACHE`` turns the cache off."""
    value = os.environ.get(ENV)
    if value is not None and value.strip().lower() in OFF:
        return None
    if value:
        return Path(value).expanduser() / "layouts"
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "meshmap" / "layouts"


def layout_files(path: Path) -> list[Path]:
    """The files a layout is read from: the plan and, for a ROS map YAML, the image it names."""
    files = [path]
    if path.suffix.lower() in {".yaml", ".yml"} and path.is_file():
        import yaml

        try:
            image = yaml.safe_load(path.read_text()).get("image")
        except (yaml.YAMLError, AttributeError, UnicodeDecodeError, OSError):
            image = None  # the layout reader says what is wrong
        if isinstance(image, str):
            files.append(path.parent / image)
    return files


class Entry:
    """The cache's entry for reading ``path`` with ``options``: :meth:`load` it, or :meth:`save` what was read."""

    def __init__(self, folder: Path, key: str, path: Path):
        self.file, self.path = folder / f"{key}.npz", path

    @classmethod
    def of(cls, path: Path, options) -> "Entry | None":
        """The entry of the plan at ``path`` read with ``options`` (a ``LayoutOptions``); None when the cache is
        off or a file of the plan cannot be read (the reader then says why)."""
        folder = directory()
        if folder is None:
            return None
        h = hashlib.sha256(f"{FORMAT}\n{_reader()}\n{path.resolve()}\n{options!r}\n".encode())
        try:
            for f in layout_files(path):
                h.update(f.read_bytes())
        except OSError:
            return None
        return cls(folder, h.hexdigest()[:32], path)

    def load(self):
        """The layout kept, or None when there is none or it cannot be read (torn by a command killed while
        writing it, or written by other code): then it is read anew and :meth:`save` replaces it."""
        from meshmap.layouts import Layout, Room
        from meshmap.occupancy import OccupancyMap

        try:
            with np.load(self.file, allow_pickle=False) as z:
                meta, shape = json.loads(str(z["meta"])), z["grid"].shape
                masks = {m: np.unpackbits(z[m], count=int(np.prod(shape))).reshape(shape).view(bool) for m in MASKS}
                rooms = [Room(z[f"room{i}"], tuple(z[f"room{i}_hole{j}"] for j in range(holes)), name, number, kind)
                         for i, (name, number, kind, holes) in enumerate(meta["rooms"])]
                grid = OccupancyMap(z["grid"], meta["resolution"], tuple(meta["origin"]),
                                    z["mesh_to_map"] if "mesh_to_map" in z else None, self.path, meta["extra"])
                layout = Layout(grid, **masks, rooms=rooms, texts={k: tuple(v) for k, v in meta["texts"]},
                                text_anchors=[(t, tuple(xy)) for t, xy in meta["text_anchors"]],
                                drawing_to_pixel=z["drawing_to_pixel"], metres_per_unit=meta["metres_per_unit"],
                                format=meta["format"], notes=meta["notes"], scale_known=meta["scale_known"])
        except Exception:  # noqa: BLE001 (whatever a missing, torn or foreign file raises, the plan is read)
            return None
        try:
            os.utime(self.file)  # recently used: the last to go
        except OSError:
            pass
        return layout

    def save(self, layout) -> None:
        """Keep ``layout`` (written whole or not at all), then drop the least recently used entries beyond
        ``MAX_BYTES``."""
        m = layout.map
        arrays = {"grid": m.grid, "drawing_to_pixel": np.asarray(layout.drawing_to_pixel, float),
                  **{k: np.packbits(getattr(layout, k)) for k in MASKS}}
        if m.mesh_to_map is not None:
            arrays["mesh_to_map"] = np.asarray(m.mesh_to_map)
        for i, room in enumerate(layout.rooms):
            arrays[f"room{i}"] = room.polygon
            arrays.update({f"room{i}_hole{j}": hole for j, hole in enumerate(room.holes)})
        try:
            arrays["meta"] = np.array(json.dumps({
                "resolution": m.resolution, "origin": list(m.origin), "extra": m.extra,
                "rooms": [(r.name, r.number, r.kind, len(r.holes)) for r in layout.rooms],
                "texts": [(k, list(v)) for k, v in layout.texts.items()],
                "text_anchors": [(t, list(xy)) for t, xy in layout.text_anchors],
                "metres_per_unit": layout.metres_per_unit, "format": layout.format, "notes": layout.notes,
                "scale_known": layout.scale_known}))
        except TypeError:  # a YAML's extra keys that JSON does not hold: such a plan is read every time
            return
        folder, part = self.file.parent, None
        try:
            folder.mkdir(parents=True, exist_ok=True)
            handle, part = tempfile.mkstemp(dir=folder, suffix=".part")
            with os.fdopen(handle, "wb") as f:
                np.savez(f, **arrays)
            os.replace(part, self.file)
        except OSError:
            if part is not None:
                Path(part).unlink(missing_ok=True)
            return
        _evict(folder, MAX_BYTES)


def _evict(folder: Path, limit: int) -> None:
    """Drop the least recently used entries until the rest take at most ``limit`` bytes (a part written by a
    command killed meanwhile is one too: old, it goes first)."""
    entries = []
    for p in folder.iterdir():
        try:
            s = p.stat()
        except OSError:
            continue
        entries.append((s.st_mtime_ns, s.st_size, p))
    total = sum(size for _, size, _ in entries)
    for _, size, p in sorted(entries):
        if total <= limit:
            break
        p.unlink(missing_ok=True)
        total -= size


@functools.lru_cache(maxsize=1)
def _reader() -> str:
    """What reading depends on besides the plan: meshmap's source and the versions of the libraries that read
    and draw it."""
    import cv2
    from importlib.metadata import PackageNotFoundError, version

    from meshmap import code_digest

    libraries = []
    for name in ("ezdxf", "svgelements", "scipy", "pyyaml"):
        try:
            libraries.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            libraries.append(f"{name} -")
    return f"{code_digest()} numpy {np.__version__} opencv {cv2.__version__} {' '.join(libraries)}"
