"""OUT_DIR/index.html: every scan of the batch in a table, linked to its files, and each floor's fused map."""

from __future__ import annotations

from html import escape
from pathlib import Path

from meshmap.align.hints import ON_HINT

# a scan's files worth a link, by the suffix meshmap label gives them (OUT.html: the report page, when written)
LINKS = {".html": "report", ".ply": "PLY", ".json": "legend", "_preview.png": "preview", "_overlay.png": "overlay",
         "_map.yaml": "sensor map", "_alignment.json": "alignment"}
STYLE = """body{font:14px sans-serif;margin:1.5em}table{border-collapse:collapse}td,th{padding:3px 8px;
border-bottom:1px solid #ddd;text-align:left;vertical-align:top}.labelled{color:#176d17}.failed,.error{color:#b00}
.rejected,.ambiguous{color:#b56d00}td.n{text-align:right}figure{display:inline-block;margin:0 1em 1em 0}
img{width:640px;max-width:46vw;image-rendering:pixelated;border:1px solid #ccc}td.n{white-space:nowrap}"""


def index_html(out_dir: Path, records: list[dict], floors: list[dict], title: str) -> str:
    """The page, with links relative to OUT_DIR."""
    rows = "\n".join(_row(out_dir, r) for r in records)
    figures = "\n".join(_floor(f) for f in floors) or "<p>No floor has an accepted scan yet.</p>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{escape(title)}</title><style>{STYLE}</style></head>
<body><h1>{escape(title)}</h1>
<p>{len(records)} scans: {escape(_counts(records))}. Fitness: forward / reverse (paper, sec. IV-A).</p>
<table><tr><th>scan</th><th>floor</th><th>told</th><th>status</th><th>reason</th><th>fitness</th><th>verdict</th>
<th>rooms</th><th>seconds</th><th>files</th></tr>
{rows}
</table>
<h2>Floors</h2>
{figures}
</body></html>
"""


def _counts(records: list[dict]) -> str:
    statuses = dict.fromkeys(r["status"] for r in records)
    return ", ".join(f"{sum(r['status'] == s for r in records)} {s}" for s in statuses)


def _row(out_dir: Path, r: dict) -> str:
    a = r.get("alignment") or {}
    fitness = f"{a['fitness_forward']:.3f} / {a['fitness_reverse']:.3f}" if "fitness_forward" in a else ""
    folder = out_dir / r["id"]
    links = [f'<a href="{escape(r["id"])}/{escape(r["id"] + suffix)}">{label}</a>'
             for suffix, label in LINKS.items() if (folder / (r["id"] + suffix)).is_file()]
    rooms = r.get("rooms") or []
    cells = [escape(r["id"]), escape(r["floor"]), escape(told(r)),
             f'<span class="{escape(r["status"])}">{escape(r["status"])}</span>',
             escape(r.get("reason", "")), fitness,
             escape(r.get("verdict", "")) + (f' <span title="{escape(ON_HINT)}">on the hint</span>'
                                             if a.get("on_hint") else ""),
             f'{len(rooms)}: {escape(", ".join(rooms))}' if rooms else "",
             f'{r["seconds"]:.1f}' if "seconds" in r else "", " ".join(links)]
    return "<tr>" + "".join(f'<td class="n">{c}</td>' if i in (5, 8) else f"<td>{c}</td>"
                            for i, c in enumerate(cells)) + "</tr>"


def told(r: dict) -> str:
    """What the manifest told the alignment of the scan: "room office 3, rotation 90 deg", "near 12.5 3.2 m",
    "force"; "" for nothing (a placement forced or hinted is the user's word, not the maps')."""
    options = (r.get("job") or {}).get("options") or {}
    said = [f"room {options['room']}"] if options.get("room") else []
    said += [f"near {' '.join(f'{v:g}' for v in options['near'])} m"] if options.get("near") else []
    said += [f"rotation {' '.join(f'{v:g}' for v in options['rotation'])} deg"] if options.get("rotation") else []
    return ", ".join(said + (["force"] if options.get("force") else []))


def _floor(f: dict) -> str:
    name = escape(f["floor"])
    return (f'<h3>{name}</h3><p>{len(f["scans"])} scans fused ({escape(", ".join(f["scans"]))}); '
            f'{f["cells_seen"]} cells seen, {f["cells_seen_twice"]} by two or more; '
            f'<a href="{name}/map.yaml">map</a> (ROS), <a href="{name}/seen.png">scans per cell</a>, '
            f'<a href="{name}/pairs.json">scan-to-scan transforms</a></p>'
            f'<figure><img src="{name}/preview.png" alt="fused map of {name}"><figcaption>fused walls black, '
            f'cells darker green the more scans saw them, the layout\'s walls light blue</figcaption></figure>')
