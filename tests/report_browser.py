"""Helpers of the report tests: the flight report opened in headless Chromium (Debian's
``chromium``, driven by Playwright; never a downloaded browser; the ``browser`` fixture is in
conftest.py), the page's inlined data."""

from __future__ import annotations

import base64
import gzip
import re
from pathlib import Path

import numpy as np

from quadgym.report.browser import find_chromium

CHROMIUM = find_chromium()


def ned_to_enu(p) -> np.ndarray:
    """World NED -> the viewer's east-north-up."""
    p = np.asarray(p, dtype=float)
    return np.array([p[1], p[0], -p[2]])


def payload(html: str, key: str) -> str:
    """The inflated text of one inlined block of the page."""
    m = re.search(rf'<script type="application/octet-stream" id="{key}">([^<]*)</script>', html)
    assert m is not None, key
    return gzip.decompress(base64.b64decode(m.group(1))).decode("utf-8")


class Page:
    """A report opened from file://, recording console errors and every request."""

    def __init__(self, browser, path: Path) -> None:
        self.page = browser.new_page(viewport={"width": 1280, "height": 900})
        self.errors, self.failed, self.urls = [], [], []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("requestfailed", lambda r: self.failed.append(r.url))
        self.page.on("request", lambda r: self.urls.append(r.url))
        self.page.goto(path.resolve().as_uri())
        self.page.wait_for_function("document.getElementById('status').dataset.ready === '1'")

    def state(self) -> dict:
        return self.page.evaluate("window.quadgymReport.state()")

    def view_pixels(self) -> np.ndarray:
        from io import BytesIO

        from PIL import Image

        png = self.page.locator("#view canvas").screenshot()
        return np.asarray(Image.open(BytesIO(png)).convert("RGB")).astype(int)


def check_clean_load(page: Page) -> None:
    assert page.errors == [] and page.failed == []
    assert all(u.startswith(("file:", "blob:", "data:")) for u in page.urls), page.urls
