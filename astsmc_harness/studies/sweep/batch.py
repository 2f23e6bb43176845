"""One batch of runs on one closed loop (:class:`BatchRunner`): what a Dask worker, or this
process with ``serial``, does with the runs of a task; the row of each run."""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...core.errors import ScenarioError
from ...core.metrics import PER_JOINT_KEYS, RUN_KEYS
from ...core.paths import canonical_role
from .storage import STATUS_ERROR, STATUS_OK

if TYPE_CHECKING:
    from ...core.closed_loop import ClosedLoop


def one_line(text: str) -> str:
    """An error text on one line (a CSV cell), its lines joined by `` | ``."""
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


class BatchRunner:
    """Runs tasks on one :class:`ClosedLoop`, made once and reused (``fmi2Reset``) between runs.

    After a run that failed in an FMU (or otherwise unexpectedly), the loop is closed and the
    next run makes a fresh one: a failure never leaks into the following runs. ``sessions``
    counts the loops made (extractions of the FMUs)."""

    def __init__(self, fmus: Mapping[str, str | Path], worker: str = "local"):
        self.fmus = {canonical_role(r): Path(p) for r, p in fmus.items()}
        self.worker = worker
        self._loop: ClosedLoop | None = None
        self.sessions = 0
        self.runs = 0

    def _get_loop(self, connect: Mapping | None = None):
        if self._loop is not None and self._loop.renames != (connect or {}):
            self.close()  # another study's [connect]: another view of the FMUs
        if self._loop is None:
            from ...core.closed_loop import ClosedLoop

            self._loop = ClosedLoop(fmus=self.fmus, connect=connect)
            self.sessions += 1
        return self._loop

    def close(self) -> None:
        if self._loop is not None:
            self._loop.close()
            self._loop = None

    def run_one(self, task: Mapping) -> dict:
        t0 = time.perf_counter()
        row: dict[str, Any] = {"run_id": task["run_id"], "status": STATUS_OK, "error": ""}
        sim = float("nan")
        session = ""
        try:
            loop = self._get_loop(task.get("connect"))
            session = f"{os.getpid()}-{self.sessions}"
            res = loop.run(task["experiment"], task["parameters"], progress=False, label=task["run_id"])
            sim = float(res.meta.get("loop_wall_time_s", float("nan")))
            row.update(extract_metrics(res, task["metrics"]))
        except ScenarioError as exc:  # a bad value: nothing reached the FMUs' state machine
            row.update(status=STATUS_ERROR, error=one_line(f"{type(exc).__name__}: {exc}"))
        except Exception as exc:  # noqa: BLE001 - recorded in the row, never dropped
            row.update(status=STATUS_ERROR, error=one_line(f"{type(exc).__name__}: {exc}"))
            self.close()
        self.runs += 1
        row.update(sim_s=sim, run_s=time.perf_counter() - t0, worker=self.worker, session=session)
        return row

    def run(self, tasks: Iterable[Mapping]) -> list[dict]:
        return [self.run_one(t) for t in tasks]


def extract_metrics(res, keys: Sequence[str]) -> dict[str, Any]:
    """The kept metric columns of one :class:`SimulationResult`."""
    m = res.metrics()
    finals = res.meta.get("final_outputs") or {}
    out: dict[str, Any] = {}
    for key in keys:
        if key in PER_JOINT_KEYS:
            for j, jm in enumerate(m["joints"], start=1):
                out[f"{key}[{j}]"] = jm[key]
        elif key in RUN_KEYS:
            out[key] = m[key]
        else:
            value = finals.get(key)
            out[key] = int(value) if isinstance(value, bool) else value
    return out
