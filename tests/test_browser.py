"""The sample's report page in headless Chromium (Debian's, driven by playwright): what a person sees."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
ARTEFACTS = Path(os.environ.get("MESHMAP_ARTEFACTS", Path(__file__).resolve().parents[1] / "build" / "test-artefacts"))


@pytest.fixture(scope="module")
def browser():
    playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    if not CHROMIUM.is_file():
        pytest.skip(f"{CHROMIUM} is not installed (apt-get install chromium)")
    with playwright.sync_playwright() as p:
        try:
            chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        except playwright.Error as exc:
            pytest.skip(f"{CHROMIUM} does not start: {str(exc).splitlines()[0]}")
        yield chromium
        chromium.close()


def canvas_pixels(page) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(page.locator("#view canvas").screenshot())).convert("RGB"))


def room_pixels(image: np.ndarray, legend: list[dict]) -> dict[str, np.ndarray]:
    """Per room, the mask of pixels in exactly its colour (the page unshaded shows the colours as they are)."""
    return {r["name"]: np.all(image == r["colour"], axis=2) for r in legend}


def test_report_page_shows_every_room_and_hides_one_on_click(browser, labelled_sample):
    legend = json.loads(labelled_sample.with_suffix(".json").read_text())["legend"]
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    problems = []
    page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: problems.append(str(e)))
    page.on("request", lambda r: problems.append(f"fetched {r.url}") if r.url.split(":")[0] in ("http", "https")
            else None)
    page.goto(labelled_sample.with_suffix(".html").as_uri())
    page.wait_for_selector("#view[data-ready=true]", timeout=30_000)
    ARTEFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=ARTEFACTS / "report_page.png")

    page.uncheck("#shading")
    seen = room_pixels(canvas_pixels(page), legend)
    shown = [name for name, mask in seen.items() if mask.sum() >= 10]
    assert len(shown) >= len(legend), {name: int(mask.sum()) for name, mask in seen.items()}

    # pointing at a room names it
    kitchen = ndimage.binary_erosion(seen["kitchen"], iterations=3)
    rows, cols = np.nonzero(kitchen)
    k = len(rows) // 2
    box = page.locator("#view canvas").bounding_box()
    page.mouse.move(box["x"] + float(cols[k]) + 0.5, box["y"] + float(rows[k]) + 0.5)
    page.wait_for_selector("#tip", state="visible", timeout=5_000)
    assert page.inner_text("#tip") == "kitchen"

    # a click on its legend row hides the biggest room, and only it
    biggest = max(legend, key=lambda r: r["vertices"])
    page.click(f"#legend tr.room:has-text('{biggest['name']}')")
    after = room_pixels(canvas_pixels(page), legend)
    assert after[biggest["name"]].sum() == 0 < seen[biggest["name"]].sum()
    assert all(after[name].sum() > 0 for name in shown if name != biggest["name"])
    page.click(f"#legend tr.room:has-text('{biggest['name']}')")  # and a second click shows it again
    assert room_pixels(canvas_pixels(page), legend)[biggest["name"]].sum() > 0
    assert problems == []
    page.close()
