"""Ctrl-C and SIGTERM as requests: the first asks a loop to stop at its next safe point, the second stops at once.

A training loop checks :attr:`StopRequests.requested` where its state is consistent (after an iteration), saves
a checkpoint and leaves; a user who does not want to wait presses Ctrl-C again and gets a plain
``KeyboardInterrupt`` where the process is.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType
from typing import Self

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequests:
    """A context manager that turns the first SIGINT/SIGTERM into ``requested`` (the signal number).

    Outside the main thread signals cannot be caught; there it does nothing and ``requested`` stays None.
    """

    def __init__(self, what: str = "the current iteration", quiet: bool = False) -> None:
        self.what, self.quiet = what, quiet
        self.requested: int | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> Self:
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                self._previous[sig] = signal.getsignal(sig)
                signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc_info: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
        self._previous.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.requested is not None:
            raise KeyboardInterrupt(f"signal {signum} a second time")
        self.requested = signum
        if not self.quiet:
            name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
            print(f"\n{name}: stopping after {self.what} and saving a checkpoint (Ctrl-C again to quit at once)",
                  file=sys.stderr, flush=True)
