"""The shared progress display: one simulation (Progress) and many runs or trials (CountProgress).

A fake clock makes the lines exact; the stream is not a terminal, as in CI logs.
"""

from __future__ import annotations

import io

import pytest

from astsmc_harness.core import progress as progress_mod
from astsmc_harness.core.progress import CountProgress, Progress


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(progress_mod.time, "perf_counter", c)
    return c


def test_count_progress_lines_in_a_log(clock):
    out = io.StringIO()
    p = CountProgress("sweep s", 8, done=2, stream=out, enabled=True, interval=10.0)
    clock.now += 5.0
    p.update(2, failed=1)  # within the interval: no line
    assert out.getvalue() == ""
    clock.now += 5.0
    p.update(2)
    # 4 runs in 10 s of this session; the 2 done before count towards the total only
    assert out.getvalue() == "sweep s [##################......] 6/8 runs, 1 failed, 0.40 runs/s, 10s elapsed, ETA 5s\n"
    clock.now += 65.0
    p.update(2)
    p.finish()
    p.finish()  # once only
    lines = out.getvalue().splitlines()
    assert lines[1:] == [
        "sweep s [########################] 8/8 runs, 1 failed, 0.08 runs/s, 1m15s elapsed, ETA 0s",
        "sweep s [########################] 8/8 runs, 1 failed, 0.08 runs/s, 1m15s elapsed, ETA 0s",
    ]
    assert len(lines) == 3


def test_count_progress_counts_trials(clock):
    out = io.StringIO()
    p = CountProgress("tune runs", 4, stream=out, enabled=True, unit="trials")
    p.finish()
    assert out.getvalue() == "tune runs [........................] 0/4 trials, 0.00 trials/s, 0s elapsed, ETA ?\n"


def test_simulation_progress_line(clock):
    out = io.StringIO()
    p = Progress("5.2 ASTSMC", 0.0, 20.0, stream=out, enabled=True, interval=1.0)
    clock.now += 2.0
    p.update(5.0)
    assert (
        out.getvalue()
        == "5.2 ASTSMC [######..................]  25.0% t=  5.000/20 s    2.0 s wall,    2.50x real time, "
        "ETA   6.0 s\n"
    )
    clock.now += 2.0
    assert p.finish() == pytest.approx(4.0)
    assert out.getvalue().splitlines()[-1] == (
        "5.2 ASTSMC [########################] 100.0% t= 20.000/20 s    4.0 s wall,    5.00x real time"
    )


def test_environment_turns_it_off(clock, monkeypatch):
    monkeypatch.setenv("ASTSMC_PROGRESS", "0")
    out = io.StringIO()
    p = CountProgress("sweep s", 2, stream=out)
    clock.now += 20.0
    p.update(2)
    p.finish()
    assert out.getvalue() == ""
    assert p.done == 2
