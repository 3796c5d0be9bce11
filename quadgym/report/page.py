"""The self-contained ``report.html``: the viewer, three.js and the data in one file.

Everything the page needs is inlined so it opens from ``file://`` with no network: the
vendored three.js module build (``vendor/``, from the ``three`` npm package, MIT licence in
``vendor/LICENSE-three.txt``), three.js' OrbitControls add-on, the viewer (``viewer.js`` with
its modules ``world.js``, ``plots.js``, ``tables.js``; ``viewer.css``) and the report data.
The JavaScript modules and the data are gzip-compressed and base64-encoded (inflated in the
page by the browser's ``DecompressionStream``); the modules are then imported from blob URLs,
which is how an ES module can be inlined.
"""

from __future__ import annotations

import base64
import gzip
import json
import math
from pathlib import Path
from typing import Any

from quadgym.files import atomic_write_text

ASSETS = Path(__file__).resolve().parent
VENDOR = ASSETS / "vendor"
THREE_VERSION = "0.182.0"
MODULES = (  # (element id, file): the ES modules viewer.js imports
    ("three-core", VENDOR / "three.core.min.js"),
    ("three-module", VENDOR / "three.module.min.js"),
    ("three-orbit", VENDOR / "OrbitControls.js"),
    ("viewer-world", ASSETS / "world.js"),
    ("viewer-plots", ASSETS / "plots.js"),
    ("viewer-tables", ASSETS / "tables.js"),
)


def _packed(text: str) -> str:
    """``text`` gzip-compressed (mtime 0: the same input gives the same file) in base64."""
    return base64.b64encode(gzip.compress(text.encode("utf-8"), 9, mtime=0)).decode("ascii")


def _finite(obj: Any) -> Any:
    """``obj`` with non-finite floats as None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def render_page(data: dict[str, Any]) -> str:
    """The report HTML for ``data`` (the viewer's document: see docs/report.md)."""
    text = json.dumps(_finite(data), separators=(",", ":"), allow_nan=False)
    blocks = [
        f'<script type="application/octet-stream" id="{key}">{_packed(_read(path))}</script>'
        for key, path in MODULES
    ]
    blocks.append(
        f'<script type="application/octet-stream" id="report-data">{_packed(text)}</script>'
    )
    page = _read(ASSETS / "template.html", inlined=False)
    replacements = {
        "__TITLE__": _escape(str(data.get("title", "quadgym report"))),
        "__STYLE__": _read(ASSETS / "viewer.css"),
        "__PAYLOAD__": "\n".join(blocks),
        "__VIEWER__": _read(ASSETS / "viewer.js"),
        "__THREE_VERSION__": THREE_VERSION,
    }
    for key, value in replacements.items():
        page = page.replace(key, value)
    return page


def write_page(path: str | Path, data: dict[str, Any]) -> Path:
    """Write :func:`render_page` of ``data`` to ``path`` atomically; returns the path."""
    atomic_write_text(path, render_page(data))
    return Path(path)


def _read(path: Path, inlined: bool = True) -> str:
    text = path.read_text(encoding="utf-8")
    if inlined and "</script" in text.lower():  # would end the inlining <script> element early
        raise ValueError(f"{path.name} contains '</script' and cannot be inlined")
    return text


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
