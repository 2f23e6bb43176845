"""A small progress display for long runs (no dependency).

On a terminal it redraws one line (bar, percentage, simulated time, speed, ETA); when the
output is not a terminal (CI logs) it prints a line at most every ``interval`` seconds and
once at the end, so logs stay short. ``ASTSMC_PROGRESS=0`` turns it off, ``=1`` forces it on.
"""

from __future__ import annotations

import os
import sys
import time


def _enabled_default(stream) -> bool:
    env = os.environ.get("ASTSMC_PROGRESS")
    if env is not None:
        return env not in ("0", "", "false", "no")
    return True


class Progress:
    """Progress of one simulation: call :meth:`update` with the simulated time."""

    def __init__(self, label: str, start: float, stop: float, stream=None, enabled=None, interval=10.0):
        self.label = label
        self.start = start
        self.stop = stop
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = _enabled_default(self.stream) if enabled is None else enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = interval if not self.tty else 0.2
        self.t0 = time.perf_counter()
        self._last = -1e9 if self.tty else self.t0  # logs: no 0 % line
        self._done = False

    def _fraction(self, t: float) -> float:
        span = self.stop - self.start
        return 1.0 if span <= 0 else min(max((t - self.start) / span, 0.0), 1.0)

    def update(self, t: float) -> None:
        if not self.enabled or self._done:
            return
        now = time.perf_counter()
        if now - self._last < self.interval:
            return
        self._last = now
        self._draw(t, now, final=False)

    def finish(self, t: float | None = None) -> float:
        """Draw the final state; return the wall time in seconds."""
        now = time.perf_counter()
        wall = now - self.t0
        if self.enabled and not self._done:
            self._draw(self.stop if t is None else t, now, final=True)
        self._done = True
        return wall

    def _draw(self, t: float, now: float, final: bool) -> None:
        f = self._fraction(t)
        wall = now - self.t0
        speed = (t - self.start) / wall if wall > 0 else 0.0
        eta = (self.stop - t) / speed if speed > 0 else float("nan")
        width = 24
        filled = int(round(f * width))
        bar = "#" * filled + "." * (width - filled)
        text = (
            f"{self.label} [{bar}] {100 * f:5.1f}% t={t:7.3f}/{self.stop:g} s "
            f"{wall:6.1f} s wall, {speed:7.2f}x real time"
        )
        if not final:
            text += f", ETA {eta:5.1f} s"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if final else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
