"""Headless Chromium that opens a ``report.html`` offline (the report tests, the benchmark).

Debian's ``chromium`` (never a downloaded browser), driven by Playwright's sync API. The flags
keep it off the GPU and the network (no sync, updates or QUIC), so a ``file://`` report loads as
it would for a user without a connection; ``--no-sandbox`` lets it run as root in a container.
"""

from __future__ import annotations

import shutil

CHROMIUM_FLAGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def find_chromium() -> str | None:
    """Path of the system Chromium (``chromium`` or ``chromium-browser``), or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def launch(playwright, executable: str | None = None):
    """A headless Chromium browser of ``playwright`` (``sync_playwright()``) with the flags
    above; ``executable`` defaults to :func:`find_chromium`."""
    path = executable or find_chromium()
    return playwright.chromium.launch(executable_path=path, args=list(CHROMIUM_FLAGS))
