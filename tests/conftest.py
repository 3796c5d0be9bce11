"""Fixtures shared by test files: ``browser``, headless Chromium for the report tests,
``hover_run``, the tiny trained run the export tests export, the SIGINT disposition every
test starts from, and one SB3 log folder inside pytest's temp folder for the session."""

from __future__ import annotations

import signal

import pytest
from report_browser import CHROMIUM

from quadgym.report.browser import launch


@pytest.fixture(scope="module")
def browser():
    """Headless Debian Chromium (never a downloaded browser)."""
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (apt-get install chromium; scripts/run.sh does it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    with sync_api.sync_playwright() as pw:
        b = launch(pw, CHROMIUM)
        yield b
        b.close()


@pytest.fixture(scope="session")
def hover_run(tmp_path_factory):
    """The default hover policy (64x64 tanh) trained 2048 steps (export_runs.tiny_run): a run
    directory with model.zip, vecnormalize.pkl, config.yaml and best/. Tests copy it to edit."""
    from export_runs import tiny_run

    return tiny_run(tmp_path_factory.mktemp("export") / "run")


@pytest.fixture(autouse=True)
def default_sigint():
    """Every test starts and ends with Python's own SIGINT handler. A handler or SIG_IGN left
    by one test (an in-process CLI, Ray) would be inherited by the commands later tests start,
    which would then never see the Ctrl-C those tests send, as a user's shell gives them."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session", autouse=True)
def sb3_log_folder(tmp_path_factory):
    """``SB3_LOGDIR`` inside pytest's temp folder for the whole session (module fixtures
    train too): a test that calls SB3's ``learn()`` itself (not through quadgym's training,
    which gives PPO a logger without files) would otherwise leave an empty
    ``$TMPDIR/SB3-<date>`` folder behind on every run. The test that checks training writes
    nothing to the temp dir removes it from its child's environment."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3-log")))
        yield
