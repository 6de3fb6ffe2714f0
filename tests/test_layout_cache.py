"""Plans read once (``meshmap.layouts.cache``): what the cache gives back is what reading gives, to the bit; an
edited plan, other options or a torn entry are read anew; a cache that cannot be written costs only the reading."""

from __future__ import annotations

import json
import shutil
from importlib.resources import files

import numpy as np
import pytest

import meshmap.layouts as layouts
from meshmap.cli import main
from meshmap.errors import MeshmapError
from meshmap.layouts import LayoutOptions, read_layout
from meshmap.layouts import cache
from test_align_synthetic import RES, office_layout, scan
from test_layouts_dxf import _house
from test_svg_layouts import _cubicasa


@pytest.fixture
def kept(tmp_path, monkeypatch):
    """The cache on, in a folder of its own, and a count of the plans truly read."""
    monkeypatch.setenv(cache.ENV, str(tmp_path / "cache"))
    reads = []
    read = layouts._read
    monkeypatch.setattr(layouts, "_read", lambda *a: reads.append(a[0]) or read(*a))
    return tmp_path / "cache" / "layouts", reads


def _plans(tmp_path):
    """One plan of every format: a ROS map YAML, a drawing's PNG, a CubiCasa5K SVG, a DXF in millimetres."""
    sample = tmp_path / "sample"
    shutil.copytree(files("meshmap") / "samples" / "apartment", sample)
    drawing = tmp_path / "drawing.png"
    office_layout().save(drawing)
    dxf = tmp_path / "house.dxf"
    _house(dxf)
    return [(sample / "layout.yaml", LayoutOptions()), (drawing, LayoutOptions(RES)),
            (_cubicasa(tmp_path), LayoutOptions(0.05)), (dxf, LayoutOptions(0.05))]


def _same(a, b):
    """Every field of two layouts equal, arrays to the bit and of one dtype."""
    def equal(x, y):
        x, y = np.asarray(x), np.asarray(y)
        return x.dtype == y.dtype and x.shape == y.shape and (x == y).all()

    assert equal(a.map.grid, b.map.grid) and a.map.resolution == b.map.resolution
    assert tuple(a.map.origin) == tuple(b.map.origin) and a.map.path == b.map.path and a.map.extra == b.map.extra
    assert (a.map.mesh_to_map is None) == (b.map.mesh_to_map is None)
    for mask in cache.MASKS:
        assert equal(getattr(a, mask), getattr(b, mask)), mask
    assert len(a.rooms) == len(b.rooms)
    for r, s in zip(a.rooms, b.rooms):
        assert equal(r.polygon, s.polygon) and (r.name, r.number, r.kind) == (s.name, s.number, s.kind)
        assert len(r.holes) == len(s.holes) and all(equal(h, g) for h, g in zip(r.holes, s.holes))
    assert list(a.texts.items()) == list(b.texts.items()) and a.text_anchors == b.text_anchors
    assert equal(np.asarray(a.drawing_to_pixel, float), b.drawing_to_pixel)
    assert (a.metres_per_unit, a.format, a.notes, a.scale_known) == (b.metres_per_unit, b.format, b.notes,
                                                                      b.scale_known)
    assert a.summary() == b.summary()


def test_every_format_read_again_from_the_cache_is_what_reading_gives(tmp_path, kept):
    folder, reads = kept
    plans = _plans(tmp_path)
    first = [read_layout(path, options) for path, options in plans]
    assert len(reads) == 4 and len(list(folder.glob("*.npz"))) == 4
    again = [read_layout(path, options) for path, options in plans]
    assert len(reads) == 4  # none read again
    for a, b in zip(first, again):
        _same(a, b)
    assert sum(bool(p.rooms) for p in again) == 2 and sum(bool(p.texts) for p in again) == 2  # (SVG's and DXF's)
    with pytest.MonkeyPatch.context() as m:  # and reading anew, the cache off, gives it too
        m.setenv(cache.ENV, "off")
        for (path, options), b in zip(plans, again):
            _same(read_layout(path, options), b)


def test_an_edited_plan_its_yamls_image_or_other_options_are_read_anew(tmp_path, kept):
    import cv2

    folder, reads = kept
    (yaml, _), (drawing, options) = _plans(tmp_path)[:2]
    before, _ = read_layout(yaml), read_layout(drawing, options)
    image = yaml.parent / "layout.png"  # the image the YAML names
    picture = cv2.imread(str(image), cv2.IMREAD_UNCHANGED)
    picture[: picture.shape[0] // 2] = 205  # half the plan unknown
    cv2.imwrite(str(image), picture)
    edited = read_layout(yaml)
    assert reads.count(yaml) == 2 and edited.map.unknown.sum() > before.map.unknown.sum()
    read_layout(drawing, LayoutOptions(2 * RES))
    assert reads.count(drawing) == 2 and len(list(folder.glob("*.npz"))) == 4


def test_a_torn_entry_is_read_anew_and_replaced(tmp_path, kept):
    folder, reads = kept
    yaml, options = _plans(tmp_path)[0]
    first = read_layout(yaml, options)
    (entry,) = folder.glob("*.npz")
    entry.write_bytes(entry.read_bytes()[:1000])
    _same(read_layout(yaml, options), first)
    assert len(reads) == 2
    _same(read_layout(yaml, options), first)
    assert len(reads) == 2  # the entry written again


def test_a_cache_that_cannot_be_written_costs_only_the_reading(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(cache.ENV, str(blocker))
    yaml, options = _plans(tmp_path)[0]
    assert read_layout(yaml, options).map.free.any()
    assert blocker.read_text() == "not a folder"


def test_what_cannot_be_read_is_said_every_time_and_not_kept(tmp_path, kept):
    folder, reads = kept
    drawing, _ = _plans(tmp_path)[1]
    for _ in range(2):  # 0.02 m/px as 2 m/px: a building hundreds of metres wide
        with pytest.raises(MeshmapError, match="not a building"):
            read_layout(drawing, LayoutOptions(2.0))
    assert len(reads) == 2 and not folder.exists()


def test_the_least_recently_used_entries_go_beyond_the_limit(tmp_path, kept, monkeypatch):
    folder, reads = kept
    plans = _plans(tmp_path)

    def entry(k):
        return cache.Entry.of(*plans[k]).file

    for k in (0, 1, 2, 0):  # the drawing's (1) is now the least recently used
        read_layout(*plans[k])
    assert len(reads) == 3
    read_layout(*plans[3])
    monkeypatch.setattr(cache, "MAX_BYTES", sum(entry(k).stat().st_size for k in (0, 2, 3)))
    entry(3).unlink()
    read_layout(*plans[3])  # written again, beyond the limit: the drawing's goes, and only it
    assert [entry(k).exists() for k in range(4)] == [True, False, True, True]
    read_layout(*plans[0]), read_layout(*plans[2])
    assert len(reads) == 5


def test_align_twice_on_the_cached_plan_answers_the_same_to_the_bit(tmp_path, kept):
    folder, reads = kept
    layout = office_layout()
    s = scan(layout, 130.0, scale=1.2, bend=4.0, keep_x=(0.1, 0.8), clutter=5)
    s.sensor.save(tmp_path / "sensor.png")
    layout.save(tmp_path / "layout.png")
    out = []
    for k in range(2):
        out.append(tmp_path / f"a{k}.json")
        assert main(["align", str(tmp_path / "sensor.yaml"), str(tmp_path / "layout.yaml"), "-o", str(out[-1])]) == 0
    assert len(reads) == 1 and len(list(folder.glob("*.npz"))) == 1
    a, b = (json.loads(p.read_text()) for p in out)
    for d in (a, b):
        d.pop("timings")
    assert a == b and a["status"] == "accepted"
