"""The batch manifest: one row per scan, as CSV or YAML.

CSV: a header row, then one scan per row::

    id,mesh,layout,layout_resolution,rooms,names,floor,options
    s01,scans/s01.ply,plans/floor2.yaml,,plans/floor2_rooms.png,plans/floor2_names.json,floor2,
    s02,scans/s02.obj,plans/floor2.yaml,,,,floor2,force=true resolution=0.04

YAML: a list of such rows, or ``{defaults: {...}, scans: [...]}`` where every
scan takes the defaults it does not set itself (``options`` a mapping).

Only ``mesh`` and ``layout`` are required. Relative paths are relative to the
manifest's folder. ``id`` defaults to the mesh's name (its path below the
manifest's folder when two meshes share a name), ``floor`` to the layout's.
"""

from __future__ import annotations

import csv
import dataclasses
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

from meshmap.align.hints import Hints
from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions

# per-scan options of ``meshmap label`` a row may set, with their types: ``room`` (``--room NAME``, the room
# the scan was made in, quoted in CSV when it has spaces: room="office 3"), ``near`` (``--near X Y [R]``:
# near="12.5 3.2" in CSV, a list in YAML) and ``rotation`` (``--rotation DEG [TOL]``), numbers as one value
OPTIONS = {"force": bool, "per_room": bool, "resolution": float, "up": str, "room": str, "near": tuple,
           "rotation": tuple}
# how the layout is read: every LayoutOptions field (the command line's options), its ``resolution`` as
# ``layout_resolution``
LAYOUT_COLUMNS = {("layout_resolution" if f.name == "resolution" else f.name):
                  next((t for t in (bool, float, int) if t.__name__ in str(f.type)), str)
                  for f in dataclasses.fields(LayoutOptions)}
PATH_COLUMNS = ("mesh", "layout", "rooms", "names")
COLUMNS = ("id", *PATH_COLUMNS, "floor", "options", *LAYOUT_COLUMNS)
ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")  # a folder name on every system, never a hidden file


@dataclass(frozen=True)
class ScanJob:
    """One scan of the manifest: what ``meshmap label`` needs, and where its results go."""

    id: str  # OUT_DIR/<id>/
    mesh: Path
    layout: Path
    floor: str  # OUT_DIR/<floor>/: the fused map of every scan with this layout
    rooms: Path | None = None
    names: Path | None = None
    layout_options: LayoutOptions = field(default_factory=LayoutOptions)
    options: dict = field(default_factory=dict)  # of OPTIONS

    def describe(self) -> dict:
        """The job as JSON: paths as strings, options by name."""
        return {"id": self.id, "mesh": str(self.mesh), "layout": str(self.layout), "floor": self.floor,
                "rooms": None if self.rooms is None else str(self.rooms),
                "names": None if self.names is None else str(self.names),
                "layout_options": dataclasses.asdict(self.layout_options), "options": self.options}


def read_manifest(path: str | Path) -> list[ScanJob]:
    """Read a CSV or YAML manifest into jobs; a bad row is a :class:`MeshmapError` naming it."""
    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    text = path.read_text(errors="replace")
    rows = _yaml_rows(path, text) if path.suffix.lower() in {".yaml", ".yml"} else _csv_rows(path, text)
    if not rows:
        raise MeshmapError(path, "no scans in the manifest")
    base = path.resolve().parent
    wheres = [f"{'line' if path.suffix.lower() == '.csv' else 'scan'} {n}" for n, _ in rows]
    parsed = [_parse_row(path, where, row, base) for where, (_, row) in zip(wheres, rows)]
    ids = _unique([p["id"] for p in parsed], [p["mesh"] for p in parsed], base)
    floors = _unique([p["floor"] for p in parsed], [p["layout"] for p in parsed], base)
    jobs = [ScanJob(id=i, floor=f, **{k: v for k, v in p.items() if k not in ("id", "floor")})
            for i, f, p in zip(ids, floors, parsed)]
    _check(path, jobs, wheres)
    return jobs


def _csv_rows(path: Path, text: str) -> list[tuple[int, dict]]:
    reader = csv.DictReader(text.splitlines())
    header = [h.strip() for h in reader.fieldnames or []]
    unknown = [h for h in header if h not in COLUMNS]
    if unknown:
        raise MeshmapError(path, f"unknown column(s) {', '.join(unknown)} (columns: {', '.join(COLUMNS)})")
    rows = []
    for row in reader:
        if None in row:  # csv's key for cells beyond the header's: a value with commas, unquoted
            raise MeshmapError(path, f"line {reader.line_num}: more cells than the {len(header)} columns "
                               f"({', '.join(header)}); quote a value with commas")
        values = {k.strip(): (v or "").strip() for k, v in row.items()}
        if any(values.values()):
            values["options"] = _options_text(path, reader.line_num, values.get("options", ""))
            rows.append((reader.line_num, {k: v for k, v in values.items() if v not in ("", None)}))
    return rows


def _options_text(path: Path, line: int, text: str) -> dict:
    """``force=true resolution=0.04 room="office 3"`` (spaces or semicolons between, values quoted as in a
    shell) -> {"force": "true", ...}."""
    options = {}
    lexer = shlex.shlex(text, posix=True)
    lexer.whitespace, lexer.whitespace_split = lexer.whitespace + ";", True
    lexer.commenters, lexer.escape = "", ""  # room=#12 is a room, C:\plans a path: no comments, no escapes
    try:
        items = list(lexer)
    except ValueError as exc:  # an unclosed quote
        raise MeshmapError(path, f"line {line}: options {text!r}: {exc}") from None
    for item in items:
        if item:
            key, sep, value = item.partition("=")
            if not sep:
                raise MeshmapError(path, f"line {line}: option {item!r} is not KEY=VALUE")
            options[key.strip()] = value.strip()
    return options


def _yaml_rows(path: Path, text: str) -> list[tuple[int, dict]]:
    import yaml

    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MeshmapError(path, f"not valid YAML ({' '.join(str(exc).split())})") from None
    defaults = {}
    if isinstance(data, dict):
        defaults, data = data.get("defaults") or {}, data.get("scans")
    if not isinstance(data, list) or not isinstance(defaults, dict) or not all(isinstance(r, dict) for r in data):
        raise MeshmapError(path, "expected a list of scans, or 'scans:' (a list) with optional 'defaults:'")
    rows = []
    for n, row in enumerate(data, 1):
        unknown = [k for k in {**defaults, **row} if k not in COLUMNS]
        if unknown:
            raise MeshmapError(path, f"scan {n}: unknown key(s) {', '.join(map(str, unknown))} "
                               f"(keys: {', '.join(COLUMNS)})")
        options = {**(defaults.get("options") or {}), **(row.get("options") or {})}
        rows.append((n, {**defaults, **row, "options": options}))
    return rows


def _parse_row(path: Path, where: str, row: dict, base: Path) -> dict:
    for column in ("mesh", "layout"):
        if not row.get(column):
            raise MeshmapError(path, f"{where}: no {column}")
    parsed: dict = {k: None if row.get(k) in (None, "") else (base / str(row[k])).resolve() for k in PATH_COLUMNS}
    parsed["id"] = None if row.get("id") in (None, "") else str(row["id"])
    parsed["floor"] = None if row.get("floor") in (None, "") else str(row["floor"])
    layout = {("resolution" if k == "layout_resolution" else k): _value(path, where, k, row[k], t)
              for k, t in LAYOUT_COLUMNS.items() if row.get(k) not in (None, "")}
    parsed["layout_options"] = LayoutOptions(**layout)
    options = row.get("options") or {}
    if not isinstance(options, dict):
        raise MeshmapError(path, f"{where}: options must be a mapping, got {options!r}")
    unknown = [k for k in options if k not in OPTIONS]
    if unknown:
        raise MeshmapError(path, f"{where}: unknown option(s) {', '.join(map(str, unknown))} "
                           f"(options: {', '.join(OPTIONS)})")
    parsed["options"] = {k: _value(path, where, k, v, OPTIONS[k]) for k, v in sorted(options.items())}
    given = parsed["options"]
    problem = Hints.problem(given.get("near"), given.get("rotation"), given.get("room"), flag="")
    if problem:
        raise MeshmapError(path, f"{where}: {problem}")
    return parsed


def _value(path: Path, where: str, key: str, value, kind: type):
    """A cell as ``kind``: numbers from text, booleans from true/false/yes/no/1/0, a tuple of numbers from a list
    or from text ("12.5 3.2", commas allowed)."""
    if kind is tuple:
        items = value if isinstance(value, (list, tuple)) else str(value).replace(",", " ").split()
        try:
            return tuple(float(v) for v in items)
        except (TypeError, ValueError):
            raise MeshmapError(path, f"{where}: {key} must be numbers, got {value!r}") from None
    if kind is bool:
        text = str(value).strip().lower()
        if text in {"true", "yes", "1"}:
            return True
        if text in {"false", "no", "0"}:
            return False
        raise MeshmapError(path, f"{where}: {key} must be true or false, got {value!r}")
    if key == "room" and not isinstance(value, str):  # YAML's own reading: room: 012 is 10, room: 1.10 is 1.1
        raise MeshmapError(path, f"{where}: room must be text, got {value!r} (YAML reads some numbers its own way: "
                                 "quote the room as the plan prints it, room: \"012\")")
    try:
        result = kind(value)
    except (TypeError, ValueError):
        raise MeshmapError(path, f"{where}: {key} must be a {kind.__name__}, got {value!r}") from None
    if kind in (float, int) and not result > 0:
        raise MeshmapError(path, f"{where}: {key} must be positive, got {value!r}")
    return result


def _unique(given: list[str | None], files: list[Path], base: Path) -> list[str]:
    """Names for rows without one: the file's stem, or its path below ``base`` where stems collide."""
    stems = [f.stem for f in files]
    files_of = {s: {f for f, t in zip(files, stems) if t == s} for s in stems}
    names = []
    for name, file, stem in zip(given, files, stems):
        if name is None:
            name = stem
            if len(files_of[stem]) > 1:
                relative = file.with_suffix("").relative_to(base) if file.is_relative_to(base) else file.with_suffix("")
                name = "_".join(p for p in relative.parts if p not in ("/", ".."))
        names.append(name)
    return names


def _check(path: Path, jobs: list[ScanJob], wheres: list[str]) -> None:
    """Ids are folder names, once each; a floor has one layout and no scan's name."""
    seen: dict[str, str] = {}
    layouts: dict[str, ScanJob] = {}
    for job, n in zip(jobs, wheres):
        for what, name in (("id", job.id), ("floor", job.floor)):
            if not ID.fullmatch(name):
                raise MeshmapError(path, f"{n}: {what} {name!r} must be letters, digits, '.', '_' or '-'")
        if job.id in seen:
            raise MeshmapError(path, f"{n}: id {job.id!r} already used in {seen[job.id]}")
        seen[job.id] = n
        first = layouts.setdefault(job.floor, job)
        if (first.layout, first.layout_options) != (job.layout, job.layout_options):
            raise MeshmapError(path, f"{n}: floor {job.floor!r} already has layout {first.layout}; "
                               "one floor, one layout")
    clash = sorted(set(seen) & set(layouts))
    if clash:
        raise MeshmapError(path, f"{clash[0]!r} names both a scan and a floor; set the floor column")
