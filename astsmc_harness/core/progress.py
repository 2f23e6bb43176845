"""A small progress display for long runs (no dependency).

On a terminal it redraws one line; when the output is not a terminal (CI logs) it prints a
line at most every ``interval`` seconds and once at the end, so logs stay short.
``ASTSMC_PROGRESS=0`` turns it off, ``=1`` forces it on.

Two displays share that behaviour: :class:`Progress`, one simulation (bar, percentage,
simulated time, speed, ETA), and :class:`CountProgress`, many runs or trials (done of the
total, failures, rate, ETA), for the parameter studies and the tuning.
"""

from __future__ import annotations

import math
import os
import sys
import time


def _enabled_default(stream) -> bool:
    env = os.environ.get("ASTSMC_PROGRESS")
    if env is not None:
        return env not in ("0", "", "false", "no")
    return True


def _bar(fraction: float, width: int = 24) -> str:
    filled = int(round(fraction * width))
    return "#" * filled + "." * (width - filled)


def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else (f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s")


class _Line:
    """One progress line on ``stream`` (default stderr): redrawn in place on a terminal (at
    most every 0.2 s), else written at most every ``interval`` s; the final state always."""

    def __init__(self, stream=None, enabled: bool | None = None, interval: float = 10.0):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = _enabled_default(self.stream) if enabled is None else enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = interval if not self.tty else 0.2
        self.t0 = time.perf_counter()
        self._last = -1e9 if self.tty else self.t0  # logs: no 0 % line
        self._done = False

    def _due(self) -> float | None:
        """The time now if a line is due (enabled, not finished, the interval passed), else None."""
        if not self.enabled or self._done:
            return None
        now = time.perf_counter()
        if now - self._last < self.interval:
            return None
        self._last = now
        return now

    def _write(self, text: str, final: bool) -> None:
        if self.tty:
            self.stream.write("\r" + text + ("\n" if final else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


class Progress(_Line):
    """Progress of one simulation: call :meth:`update` with the simulated time."""

    def __init__(self, label: str, start: float, stop: float, stream=None, enabled=None, interval=10.0):
        super().__init__(stream, enabled, interval)
        self.label = label
        self.start = start
        self.stop = stop

    def _fraction(self, t: float) -> float:
        span = self.stop - self.start
        return 1.0 if span <= 0 else min(max((t - self.start) / span, 0.0), 1.0)

    def update(self, t: float) -> None:
        now = self._due()
        if now is not None:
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
        text = (
            f"{self.label} [{_bar(f)}] {100 * f:5.1f}% t={t:7.3f}/{self.stop:g} s "
            f"{wall:6.1f} s wall, {speed:7.2f}x real time"
        )
        if not final:
            text += f", ETA {eta:5.1f} s"
        self._write(text, final)


class CountProgress(_Line):
    """Items done out of ``total`` (``unit``: ``"runs"``, ``"trials"``), failures, the rate of
    this session and the ETA: call :meth:`update` with the items just finished.

    ``done``: items finished before this session (resuming); they count towards the total,
    not towards the rate."""

    def __init__(
        self,
        label: str,
        total: int,
        done: int = 0,
        stream=None,
        enabled: bool | None = None,
        interval: float = 10.0,
        unit: str = "runs",
    ):
        super().__init__(stream, enabled, interval)
        self.label = label
        self.total = total
        self.done = done
        self.start_done = done
        self.failed = 0
        self.unit = unit

    def rate(self) -> float:
        """Items per second finished in this session."""
        dt = time.perf_counter() - self.t0
        return (self.done - self.start_done) / dt if dt > 0 else 0.0

    def text(self) -> str:
        f = self.done / self.total if self.total else 1.0
        rate = self.rate()
        left = self.total - self.done
        eta = _duration(left / rate) if rate > 0 else "?"
        fail = f", {self.failed} failed" if self.failed else ""
        wall = time.perf_counter() - self.t0
        return (
            f"{self.label} [{_bar(f)}] {self.done}/{self.total} {self.unit}{fail}, {rate:.2f} {self.unit}/s, "
            f"{_duration(wall)} elapsed, ETA {eta}"
        )

    def update(self, n: int, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        if self._due() is not None:
            self._write(self.text(), final=False)

    def finish(self) -> None:
        if self.enabled and not self._done:
            self._write(self.text(), final=True)
        self._done = True
