"""Fixtures shared by test files: ``browser``, headless Chromium for the report tests, and
the SIGINT disposition every test starts from."""

from __future__ import annotations

import signal

import pytest
from report_browser import CHROMIUM, FLAGS


@pytest.fixture(scope="module")
def browser():
    """Headless Debian Chromium (never a downloaded browser)."""
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (apt-get install chromium; scripts/run.sh does it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


@pytest.fixture(autouse=True)
def default_sigint():
    """Every test starts and ends with Python's own SIGINT handler. A handler or SIG_IGN left
    by one test (an in-process CLI, Ray) would be inherited by the commands later tests start,
    which would then never see the Ctrl-C those tests send, as a user's shell gives them."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, signal.default_int_handler)
