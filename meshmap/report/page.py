"""The report page of a labelled scan: one self-contained HTML file (no network, no server).

The 3D view is three.js (vendored in ``vendor/``, inlined) running
``viewer.js`` on the mesh packed by :mod:`meshmap.report.encode`; the legend,
the pictures (PNG, inlined as data URLs), the verdict and the timings are
plain HTML, readable without WebGL.
"""

from __future__ import annotations

import base64
import html
import json
from importlib.resources import files
from pathlib import Path

import numpy as np

from meshmap.align.hints import ON_HINT
from meshmap.errors import MeshmapError
from meshmap.label import UNLABELLED_COLOUR, UNLABELLED_NAME
from meshmap.report.encode import encode_mesh, room_index

PICTURES = {  # OUT<suffix>.png written by meshmap label -> caption
    "_overlay": "Sensor map (red walls, green free) on the layout as read (legend below), blue: how the control points "
                "moved in the nonrigid stage",
    "_preview": "Top view: every vertex of the mesh in its room's colour, over the layout",
    "_layout_rooms": "The layout's rooms",
}
UNLABELLED = {"name": UNLABELLED_NAME, "colour": list(UNLABELLED_COLOUR)}


def report_html(vertices: np.ndarray, faces: np.ndarray, room_id: np.ndarray, summary: dict,
                pictures: dict[str, bytes], title: str) -> str:
    """The page: 3D view and legend, pictures, verdict, alternatives, timings.

    Parameters
    ----------
    room_id : (V,) int, each vertex's room (0 = none).
    summary : dict
        What ``meshmap label`` writes to OUT.json (legend, alignment, verdict, ...).
    pictures : dict
        PNG bytes by the suffixes of :data:`PICTURES`; missing ones are left out.
    """
    legend = summary["legend"]
    index = room_index(np.asarray(room_id), [r["id"] for r in legend])
    mesh, data = encode_mesh(vertices, faces, index)
    rooms = [dict(UNLABELLED)]
    rooms += [{"name": _room_name(r), "colour": r["colour"]} for r in legend]
    config = {"mesh": mesh, "rooms": rooms, "up": summary.get("convert", {}).get("up"),
              "mesh_to_map": summary.get("convert", {}).get("mesh_to_map"),
              "ceiling": summary.get("convert", {}).get("ceiling")}
    template = (files("meshmap.report") / "page.html").read_text(encoding="utf-8")
    parts = {
        "title": html.escape(title),
        "verdict": _verdict(summary),
        "legend": _legend(legend, summary.get("unlabelled_vertices", 0)),
        "pictures": _pictures(pictures),
        "alignment": _alignment(summary.get("alignment", {})),
        "timings": _timings(summary),
        "config": _script_text(json.dumps(config)),
        "mesh": data,
        "three": _script_text((files("meshmap.report") / "vendor" / "three.min.js").read_text(encoding="utf-8")),
        "viewer": _script_text((files("meshmap.report") / "viewer.js").read_text(encoding="utf-8")),
    }
    for key, value in parts.items():
        template = template.replace(f"<!--meshmap:{key}-->", value)
    return template


def write_report(ply_path: str | Path, out: str | Path | None = None) -> Path:
    """Rebuild the report page of ``meshmap label``'s outputs: OUT.ply, OUT.json and the PNGs beside them.

    Writes ``out`` (default OUT.html) atomically and returns its path.
    """
    import trimesh

    from meshmap.fileio import atomic_path, read_json

    ply_path = Path(ply_path)
    summary_path = ply_path.with_suffix(".json")
    if not ply_path.is_file():
        raise MeshmapError(ply_path, "no such file")
    if not summary_path.is_file():
        raise MeshmapError(summary_path, "missing: the report needs the JSON that meshmap label wrote beside the PLY")
    summary = read_json(summary_path)
    if not isinstance(summary, dict) or not isinstance(summary.get("legend"), list):
        raise MeshmapError(summary_path, "no room legend: not written by meshmap label")
    try:
        mesh = trimesh.load(ply_path, process=False, force="mesh")
        room_id = mesh.metadata["_ply_raw"]["vertex"]["data"]["room_id"]
    except (KeyError, ValueError, IndexError, TypeError) as exc:
        raise MeshmapError(ply_path, f"not a labelled PLY with a per-vertex room_id ({exc})") from None
    pictures = {suffix: path.read_bytes() for suffix in PICTURES
                if (path := ply_path.with_name(ply_path.stem + suffix + ".png")).is_file()}
    page = report_html(np.asarray(mesh.vertices), np.asarray(mesh.faces), np.asarray(room_id, np.int64), summary,
                       pictures, ply_path.name)
    out = Path(out) if out else ply_path.with_suffix(".html")
    with atomic_path(out) as tmp:
        tmp.write_text(page, encoding="utf-8")
    return out


def _room_name(room: dict) -> str:
    return room["name"] or f"room {room['id']}"


def _script_text(text: str) -> str:
    """Text safe inside <script>: nothing in it can close the element."""
    return text.replace("</", "<\\/")


def _verdict(summary: dict) -> str:
    a = summary.get("alignment", {})
    status = a.get("status") or summary.get("verdict", "accepted" if a.get("accepted") else "rejected")
    forced = summary.get("forced") and status != "accepted"  # (--force given to an accepted one changed nothing)
    on_hint = a.get("on_hint")  # (accepted, so never forced)
    note = " (labelled anyway: --force)" if forced else f" {html.escape(ON_HINT)}" if on_hint else ""
    terms = ", ".join(f"{label} {a[key]:.3f}" for key, label in
                      (("fitness_forward", "forward fitness"), ("fitness_reverse", "reverse fitness"))
                      if isinstance(a.get(key), (int, float)))
    return (f'<p class="verdict {html.escape(str(status))}">alignment <b>{html.escape(str(status))}</b>{note}'
            f'{("; " if on_hint else ": ") + terms if terms else ""}</p>')


def _legend(legend: list[dict], unlabelled: int) -> str:
    total = sum(r["vertices"] for r in legend) + unlabelled
    rows = []
    for k, r in enumerate(legend, start=1):
        area = f"{r['area_m2']:.1f}" if isinstance(r.get("area_m2"), (int, float)) else "-"
        rows.append(f'<tr class="room" data-index="{k}" title="click to show or hide">'
                    f'<td><span class="swatch" style="background:rgb{tuple(r["colour"])}"></span></td>'
                    f'<td>{r["id"]}</td><td>{html.escape(_room_name(r))}</td><td>{r["vertices"]}</td>'
                    f'<td>{100 * r["vertices"] / max(total, 1):.1f}</td><td>{area}</td></tr>')
    if unlabelled:
        rows.append(f'<tr class="room" data-index="0" title="click to show or hide">'
                    f'<td><span class="swatch" style="background:rgb{tuple(UNLABELLED["colour"])}"></span></td>'
                    f'<td>0</td><td>{UNLABELLED["name"]}</td><td>{unlabelled}</td>'
                    f'<td>{100 * unlabelled / max(total, 1):.1f}</td><td>-</td></tr>')
    return "\n".join(rows)


def _pictures(pictures: dict[str, bytes]) -> str:
    figures = [f'<figure><img src="data:image/png;base64,{base64.b64encode(png).decode("ascii")}" '
               f'alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}</figcaption></figure>'
               if (png := pictures.get(suffix)) else
               f"<p>{html.escape(caption)}: not beside the PLY (meshmap label --intermediate writes it).</p>"
               for suffix, caption in PICTURES.items()]
    return "\n".join(figures)


def _alignment(a: dict) -> str:
    """Every term of the alignment summary; the alternatives (when it was ambiguous) as their own table."""
    rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(_value(v))}</td></tr>"
                   for k, v in a.items() if k != "alternatives")
    out = f"<table class='terms'>{rows}</table>"
    alternatives = a.get("alternatives") or []
    if alternatives and all(isinstance(alt, dict) for alt in alternatives):
        keys = list(dict.fromkeys(k for alt in alternatives for k in alt))
        head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(_value(alt.get(k, '')))}</td>" for k in keys) + "</tr>"
                       for alt in alternatives)
        out += f"<h3>Alternatives</h3><table class='alternatives'><tr>{head}</tr>{body}</table>"
    return out


def _timings(summary: dict) -> str:
    rows = [("total (meshmap label)", summary.get("seconds"))]
    for stage, laps in summary.get("timings", {}).items():
        rows += [(f"{stage}: {name}", seconds) for name, seconds in laps.items()]
    return "".join(f"<tr><th>{html.escape(name)}</th><td>{seconds:.2f} s</td></tr>"
                   for name, seconds in rows if isinstance(seconds, (int, float)))


def _value(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(_value(x) for x in v)
    return str(v)
