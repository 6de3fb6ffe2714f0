"""SVG floor plans rasterised into occupancy maps.

The drawing is painted as a viewer would (white page, each shape's fill and stroke
composited with its colour and opacity, even-odd fills) at ``unit / resolution`` pixels
per SVG user unit, and the grey picture is classified with the ROS trinary rule: dark
strokes become occupied, white free, translucent grey (a building's outside, as in the
Halmstad layouts) unknown. Shapes are painted at twice the resolution and averaged down,
so thin strokes are covered like an anti-aliasing viewer covers them: fills take the fine
pixels whose centres are inside, strokes are cv2 polylines (about one fine pixel wider
than their stroke-width), each painted in its own bounding box; the page's user corner
(viewBox x, y) is the top-left corner of the top-left pixel, and the fine page may have
at most ``MAX_SIDE`` px per side. ``flip_y`` turns
the picture upside down (the Halmstad SVGs are stored flipped against their PNGs). Supported: path (M L H V C S Q T Z, absolute and relative),
line, polyline, polygon, rect, circle, ellipse; transform on shapes and groups
(matrix, translate, scale, rotate). Elliptical arcs (A) are refused with a one-line error.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import cv2
import numpy as np

from meshmap.errors import MeshmapError
from meshmap.layouts import DEFAULT_RESOLUTION, Layout, LayoutOptions
from meshmap.occupancy import OccupancyMap, classify

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_CURVE_SAMPLES = 16
_SUPERSAMPLE = 2
MAX_SIDE = 16000  # px per side of the supersampled page (a float32 page of 1 GB)


def read_svg(path: Path, options: LayoutOptions) -> Layout:
    """An SVG floor plan as a layout: the painted drawing, its blank page outside, its <text> labels."""
    from meshmap.layouts.raster import layout_from_map
    from meshmap.transfer.names import svg_labels

    res = DEFAULT_RESOLUTION if options.resolution is None else options.resolution
    m = rasterise_svg(path, res, unit=options.svg_unit, flip_y=options.svg_flip_y)
    texts = svg_labels(path.read_text(errors="replace"), res, options.svg_unit, options.svg_flip_y, source=path)
    return layout_from_map(m, "svg", page_is_outside=True, texts=texts, metres_per_unit=options.svg_unit)


def rasterise_svg(path: str | Path, resolution: float, unit: float = 0.02, flip_y: bool = False) -> OccupancyMap:
    """An occupancy map of the drawing at ``resolution`` m/px; ``unit`` is metres per SVG user unit."""
    path = Path(path)
    if not path.is_file():
        raise MeshmapError(path, "no such file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise MeshmapError(path, f"not a readable SVG ({exc})") from None
    if not root.tag.endswith("svg"):
        raise MeshmapError(path, "not an SVG document")
    x0, y0, w, h = _viewbox(root, path)
    k = unit / resolution  # px per user unit
    size = (int(np.ceil(h * k)), int(np.ceil(w * k)))
    if min(size) < 1 or max(size) * _SUPERSAMPLE > MAX_SIDE:
        raise MeshmapError(path, f"rasterising {w:g} x {h:g} units at {k:g} px per unit gives {size[1]}x{size[0]} px, "
                                 f"painted at {_SUPERSAMPLE}x: needs 1 to {MAX_SIDE // _SUPERSAMPLE} px per side "
                                 f"(choose another resolution)")
    fine = k * _SUPERSAMPLE
    page = np.ones((size[0] * _SUPERSAMPLE, size[1] * _SUPERSAMPLE), np.float32)
    # user (x0, y0) is the top-left corner of the top-left pixel, whose centre is (0, 0)
    _paint(root, np.array([[fine, 0, -x0 * fine - 0.5], [0, fine, -y0 * fine - 0.5], [0, 0, 1]]), {}, page, path)
    page = cv2.resize(page, (size[1], size[0]), interpolation=cv2.INTER_AREA)
    grey = np.clip(page * 255.0 + 0.5, 0, 255).astype(np.uint8)
    grey = grey[::-1].copy() if flip_y else grey
    return OccupancyMap(classify(grey, path=path), float(resolution), path=path)


def _viewbox(root: ET.Element, path: Path) -> tuple[float, float, float, float]:
    vb = root.get("viewBox")
    try:
        if vb:
            x, y, w, h = (float(v) for v in re.split(r"[\s,]+", vb.strip()))
        else:
            x, y = 0.0, 0.0
            w, h = (float(re.match(_NUM, root.get(a, "")).group()) for a in ("width", "height"))
    except (AttributeError, ValueError):
        raise MeshmapError(path, "the SVG has neither a viewBox nor a numeric width and height") from None
    return x, y, w, h


def _paint(el: ET.Element, matrix: np.ndarray, style: dict, page: np.ndarray, path: Path) -> None:
    matrix = matrix @ _transform(el.get("transform", ""), path)
    style = {**style, **_style(el)}
    tag = el.tag.rsplit("}", 1)[-1]
    if style.get("display") == "none":
        return
    rings = _shape(tag, el, path)
    if rings:
        _draw(rings, matrix, style, page)
    if tag in ("svg", "g", "a", "switch"):
        for child in el:
            _paint(child, matrix, style, page, path)


def _draw(rings: list[tuple[np.ndarray, bool]], matrix: np.ndarray, style: dict, page: np.ndarray) -> None:
    """Paint one shape: its fill (even-odd, pixels whose centres are inside), then its stroke; both drawn in
    the shape's bounding box only."""
    px = [(pts @ matrix[:2, :2].T + matrix[:2, 2], closed) for pts, closed in rings if len(pts)]
    if not px:
        return
    opacity = _float(style.get("opacity"), 1.0)
    fill = style.get("fill", "#000000")
    if fill != "none" and any(len(p) > 2 for p, _ in px):  # a line has no inside
        box = _box(np.vstack([p for p, _ in px]), 0.0, page.shape)
        if box is not None:
            (r0, r1), (c0, c1) = box
            mask = _fill(px, (r0, c0), (r1 - r0, c1 - c0))
            _composite(page[r0:r1, c0:c1], mask, _grey(fill), opacity * _float(style.get("fill-opacity"), 1.0))
    stroke = style.get("stroke", "none")
    if stroke != "none":
        scale = np.sqrt(abs(np.linalg.det(matrix[:2, :2])))
        width = max(1, int(round(_float(style.get("stroke-width"), 1.0) * scale)))
        box = _box(np.vstack([p for p, _ in px]), width / 2 + 2, page.shape)
        if box is not None:
            (r0, r1), (c0, c1) = box
            mask = np.zeros((r1 - r0, c1 - c0), np.uint8)
            for p, closed in px:
                cv2.polylines(mask, [np.round((p - (c0, r0)) * 16).astype(np.int32)], closed, 1, width, cv2.LINE_8,
                              shift=4)
            _composite(page[r0:r1, c0:c1], mask, _grey(stroke), opacity * _float(style.get("stroke-opacity"), 1.0))


def _box(pts: np.ndarray, margin: float, shape: tuple[int, int]) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """((row0, row1), (col0, col1)) of the pixels within ``margin`` of the points' bounds, on the page; None if off it."""
    lo = np.floor(pts.min(0) - margin).astype(int)
    hi = np.ceil(pts.max(0) + margin).astype(int) + 1
    c0, r0 = np.maximum(lo, 0)
    c1, r1 = np.minimum(hi, (shape[1], shape[0]))
    return None if r0 >= r1 or c0 >= c1 else ((int(r0), int(r1)), (int(c0), int(c1)))


def _fill(rings: list[tuple[np.ndarray, bool]], origin: tuple[int, int], shape: tuple[int, int]) -> np.ndarray:
    """Even-odd fill of the rings (each closed implicitly) in a (rows, cols) box whose top-left pixel is page
    pixel ``origin`` = (row, col): a pixel is in when its centre is (scanlines through pixel centres; cv2.fillPoly
    also takes every pixel the outline touches, half a pixel more on every side)."""
    h, w = shape
    starts = [p - (origin[1], origin[0]) for p, _ in rings]
    a = np.vstack(starts)
    b = np.vstack([np.roll(p, -1, axis=0) for p in starts])
    first = np.ceil(np.minimum(a[:, 1], b[:, 1])).astype(int)  # rows y with ymin <= y < ymax cross the edge
    last = np.ceil(np.maximum(a[:, 1], b[:, 1])).astype(int)
    first, last = np.clip(first, 0, h), np.clip(last, 0, h)
    n = last - first
    keep = n > 0
    a, b, first, n = a[keep], b[keep], first[keep], n[keep]
    edge = np.repeat(np.arange(len(n)), n)
    row = first[edge] + np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    t = (row - a[edge, 1]) / (b[edge, 1] - a[edge, 1])
    x = a[edge, 0] + t * (b[edge, 0] - a[edge, 0])
    col = np.clip(np.ceil(x), 0, w).astype(int)  # the crossing counts for pixel centres at or right of it
    crossings = np.zeros((h, w + 1), np.uint8)
    np.add.at(crossings, (row, col), 1)
    return (np.cumsum(crossings[:, :w], axis=1, dtype=np.uint8) & 1).astype(bool)  # parity survives the wrap


def _composite(page: np.ndarray, mask: np.ndarray, grey: float, alpha: float) -> None:
    """Composite ``grey`` at ``alpha`` where ``mask`` is set, in place (``page`` may be a view)."""
    np.copyto(page, page * np.float32(1.0 - alpha) + np.float32(grey * alpha), where=mask > 0)


def _shape(tag: str, el: ET.Element, path: Path) -> list[tuple[np.ndarray, bool]]:
    f = lambda name, default=0.0: _float(el.get(name), default)  # noqa: E731
    if tag == "path":
        return _path_rings(el.get("d", ""), path)
    if tag == "line":
        return [(np.array([[f("x1"), f("y1")], [f("x2"), f("y2")]]), False)]
    if tag in ("polyline", "polygon"):
        v = np.array([float(n) for n in re.findall(_NUM, el.get("points", ""))])
        return [(v[: len(v) // 2 * 2].reshape(-1, 2), tag == "polygon")]
    if tag == "rect":
        x, y, w, h = f("x"), f("y"), f("width"), f("height")
        return [(np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]]), True)]
    if tag in ("circle", "ellipse"):
        rx = f("r") if tag == "circle" else f("rx")
        ry = f("r") if tag == "circle" else f("ry")
        t = np.linspace(0, 2 * np.pi, 73)[:-1]
        return [(np.c_[f("cx") + rx * np.cos(t), f("cy") + ry * np.sin(t)], True)]
    return []


def _path_rings(d: str, path: Path) -> list[tuple[np.ndarray, bool]]:
    tokens = re.findall(rf"[A-Za-z]|{_NUM}", d)
    rings, ring = [], []
    cur = start = np.zeros(2)
    last_ctrl, cmd, i = None, None, 0

    def nums(n):
        nonlocal i
        try:
            v = np.array([float(t) for t in tokens[i:i + n]])
        except ValueError:
            raise MeshmapError(path, f"bad path data near {' '.join(tokens[i:i + n])!r}") from None
        if len(v) < n:
            raise MeshmapError(path, "truncated path data")
        i += n
        return v

    def close(closed):
        nonlocal ring
        if len(ring) > 1:
            rings.append((np.array(ring), closed))
        ring = []

    while i < len(tokens):
        if tokens[i].isalpha():
            cmd = tokens[i]
            i += 1
            if cmd in "Zz":
                close(True)
                cur = start
                ring, last_ctrl = [cur], None
                continue
        elif cmd is None:
            raise MeshmapError(path, "path data must start with a command")
        rel = cmd.islower()
        c = cmd.upper()
        off = cur if rel else np.zeros(2)
        if c == "M":
            close(False)
            cur = start = nums(2) + off
            ring = [cur]
            cmd = "l" if rel else "L"  # further pairs are line-tos
        elif c == "L":
            cur = nums(2) + off
            ring.append(cur)
        elif c == "H":
            cur = np.array([nums(1)[0] + (cur[0] if rel else 0.0), cur[1]])
            ring.append(cur)
        elif c == "V":
            cur = np.array([cur[0], nums(1)[0] + (cur[1] if rel else 0.0)])
            ring.append(cur)
        elif c in "CS":
            if c == "C":
                p1, p2, p3 = nums(2) + off, nums(2) + off, nums(2) + off
            else:
                p1 = 2 * cur - last_ctrl if last_ctrl is not None else cur
                p2, p3 = nums(2) + off, nums(2) + off
            t = np.linspace(0, 1, _CURVE_SAMPLES + 1)[1:, None]
            ring.extend((1 - t) ** 3 * cur + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t ** 2 * p2 + t ** 3 * p3)
            cur, last_ctrl = p3, p2
            continue
        elif c in "QT":
            p1 = nums(2) + off if c == "Q" else (2 * cur - last_ctrl if last_ctrl is not None else cur)
            p2 = nums(2) + off
            t = np.linspace(0, 1, _CURVE_SAMPLES + 1)[1:, None]
            ring.extend((1 - t) ** 2 * cur + 2 * (1 - t) * t * p1 + t ** 2 * p2)
            cur, last_ctrl = p2, p1
            continue
        else:
            raise MeshmapError(path, f"unsupported SVG path command {cmd!r}")
        last_ctrl = None
    close(False)
    return rings


def _transform(text: str, path: Path) -> np.ndarray:
    m = np.eye(3)
    for name, args in re.findall(r"(\w+)\s*\(([^)]*)\)", text):
        v = [float(a) for a in re.findall(_NUM, args)]
        if name == "matrix" and len(v) == 6:
            t = np.array([[v[0], v[2], v[4]], [v[1], v[3], v[5]], [0, 0, 1]])
        elif name == "translate" and v:
            t = np.array([[1, 0, v[0]], [0, 1, v[1] if len(v) > 1 else 0.0], [0, 0, 1]])
        elif name == "scale" and v:
            t = np.diag([v[0], v[1] if len(v) > 1 else v[0], 1.0])
        elif name == "rotate" and v:
            a = np.deg2rad(v[0])
            cx, cy = (v[1], v[2]) if len(v) == 3 else (0.0, 0.0)
            r = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            t = np.array([[1, 0, cx], [0, 1, cy], [0, 0, 1]]) @ r @ np.array([[1, 0, -cx], [0, 1, -cy], [0, 0, 1]])
        else:
            raise MeshmapError(path, f"unsupported SVG transform {name}({args})")
        m = m @ t
    return m


def _style(el: ET.Element) -> dict:
    out = {k: el.get(k) for k in ("fill", "stroke", "stroke-width", "opacity", "fill-opacity", "stroke-opacity",
                                  "display") if el.get(k) is not None}
    for item in (el.get("style") or "").split(";"):
        if ":" in item:
            k, v = item.split(":", 1)
            out[k.strip()] = v.strip()
    return out


def _grey(colour: str) -> float:
    """Luma of an SVG colour in [0, 1]; unknown colour names count as black."""
    colour = colour.strip().lower()
    named = {"black": "#000000", "white": "#ffffff", "gray": "#808080", "grey": "#808080"}
    colour = named.get(colour, colour)
    m = re.fullmatch(r"#([0-9a-f]{3}|[0-9a-f]{6})", colour)
    if not m:
        return 0.0
    h = m.group(1)
    r, g, b = (int(h[k] * 2, 16) for k in range(3)) if len(h) == 3 else (int(h[k:k + 2], 16) for k in (0, 2, 4))
    return (0.299 * r + 0.587 * g + 0.114 * b) / 255.0


def _float(text: str | None, default: float) -> float:
    if text is None:
        return default
    m = re.match(_NUM, text.strip())
    return float(m.group()) if m else default
