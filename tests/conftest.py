"""Shared fixtures: the bundled sample labelled once per session (report page, GLB, PLY readers, browser).

The plans read are not kept (``MESHMAP_CACHE=off``, also for the commands tests run): a test reads what the reader
makes of its plan now, and leaves nothing in the user's cache; ``tests/test_layout_cache.py`` turns it on.
"""

from __future__ import annotations

import os
from importlib.resources import files

import pytest

from meshmap.cli import main

os.environ["MESHMAP_CACHE"] = "off"


@pytest.fixture(scope="session")
def labelled_sample(tmp_path_factory):
    """``meshmap label`` of the bundled sample apartment with --intermediate --glb; returns the PLY's path."""
    sample = files("meshmap") / "samples" / "apartment"
    out = tmp_path_factory.mktemp("labelled") / "apartment_labeled.ply"
    assert main(["label", str(sample / "scan.ply"), "--layout", str(sample / "layout.yaml"),
                 "--names", str(sample / "names.json"), "-o", str(out), "--intermediate", "--glb", "-q"]) == 0
    return out
