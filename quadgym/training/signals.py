"""SIGINT/SIGTERM during a training run (``docs/runs.md`` "Interruptions and resuming").

Before training starts either signal raises :class:`Interrupted` (a ``KeyboardInterrupt``);
while learning the first one requests a stop after the current step, a second SIGINT stops at
once; while the final files are written signals are only recorded. Handlers are installed only
in the main thread.
"""

from __future__ import annotations

import signal
import threading
from typing import Any


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM before training started; ``signum`` says which."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopSignals:
    """SIGINT/SIGTERM while a run is open: raise during set-up, request a stop while learning,
    only record while the final files are written. A no-op outside the main thread."""

    def __init__(self, log) -> None:
        self.log, self.phase, self.received = log, "setup", None
        self._old: dict[int, Any] = {}

    def _handle(self, signum, _frame) -> None:
        if self.phase == "setup":
            raise Interrupted(signum)
        if self.received is None:
            self.received = signum
            if self.phase == "learn":
                self.log(f"\n{signal.Signals(signum).name}: stopping after this step and saving")
        elif self.phase == "learn" and signum == signal.SIGINT:
            raise Interrupted(signum)  # a second Ctrl-C: stop now (the model is still saved)

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


__all__ = ["Interrupted", "StopSignals"]
