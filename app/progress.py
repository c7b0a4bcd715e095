"""A progress line on stderr for long runs, at most once a second."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    """Reports ``done/total`` with a rate, rewriting one line on a terminal.

    Where the stream is not a terminal (a log, a pipe, a test) it stays quiet,
    so that stderr holds nothing but what went wrong. Used as a context
    manager it ends its line on success and erases it on an error, so an
    error message stands alone.

    Args:
        label: what is being done (``"process"``).
        total: the amount of work, or None when unknown.
        unit: what is counted (``"frames"``).
        stream: where to write (stderr).
        interval: seconds between reports (more where the stream is not a terminal).
    """

    def __init__(self, label: str, total: int | None, unit: str = "frames",
                 stream: TextIO | None = None, interval: float = 1.0) -> None:
        self.label, self.total, self.unit = label, total, unit
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = interval
        self.start = time.perf_counter()
        self._last = self.start
        self.done = 0

    def line(self) -> str:
        elapsed = max(time.perf_counter() - self.start, 1e-9)
        rate = self.done / elapsed
        if self.total:
            return f"{self.label}: {self.done}/{self.total} {self.unit} ({100.0 * self.done / self.total:.0f}%), {rate:.0f} {self.unit}/s"
        return f"{self.label}: {self.done} {self.unit}, {rate:.0f} {self.unit}/s"

    def __call__(self, done: int, total: int | None = None) -> None:
        self.done = done
        if total is not None:
            self.total = total
        now = time.perf_counter()
        if self.tty and now - self._last >= self.interval:
            self._last = now
            self._emit()

    def _emit(self) -> None:
        self.stream.write("\r" + self.line() + "\x1b[K")
        self.stream.flush()

    def finish(self) -> None:
        """Write the final report and end the line (on a terminal)."""
        if self.tty:
            self._emit()
            self.stream.write("\n")
            self.stream.flush()

    def abort(self) -> None:
        """Erase the progress line (on a terminal)."""
        if self.tty:
            self.stream.write("\r\x1b[K")
            self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, exc_type: object, *rest: object) -> None:
        if exc_type is None:
            self.finish()
        else:
            self.abort()
