"""Where a study's results go: ``results.csv`` (appended as runs finish, resumable),
``results.parquet`` (typed copy) and ``study.json`` (the manifest).

**Results**: ``<out>/results.csv``, one row per run (``run_id, digest, run, grid_index, draw,
seed``, the varied parameters, ``status, error``, the metrics, ``sim_s`` (the stepping loop),
``run_s`` (everything of the run on the worker), ``worker``, ``session`` (which extraction of
the FMUs ran it)), appended and flushed as each batch finishes, in completion order. A last
line cut short by a crash is dropped when the file is opened again; resuming skips the runs
that have a row (see :func:`done_ids`). ``<out>/study.json`` records the study, the FMU
digests and the sessions.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...core.paths import OUT_DIR, display_path
from .study import RunPoint, Study, StudyError

RESULTS_FILE = "results.csv"
MANIFEST_FILE = "study.json"
STATUS_OK = "ok"
STATUS_ERROR = "error"
STATUS_LOST = "lost"  # the task died (worker crash, package missing on the worker): retried on resume
#: Columns read back as text (a digest may look like a number).
TEXT_COLUMNS = frozenset({"run_id", "digest", "run", "status", "error", "worker", "session"})


@dataclass
class SweepSummary:
    study: str
    out_dir: Path
    results: Path
    total: int
    skipped: int  # already done before this session
    ran: int
    failed: int  # failed in this session
    wall_s: float
    workers: int
    batches: int
    mode: str  # "serial", "local", or the scheduler address
    saved: int = 0  # runs of the study with a row in the results (every session)
    failed_total: int = 0  # of those, failed (latest row per run)
    parquet: Path | None = None

    @property
    def rate(self) -> float:
        return self.ran / self.wall_s if self.wall_s > 0 else 0.0


def default_out_dir(study: Study) -> Path:
    """``out/sweeps/<study>[-stop<T>]``: a reduced stop time gets a folder of its own."""
    suffix = ""
    if "stop" in study.reductions:
        suffix += f"-stop{study.reductions['stop']['used']:g}"
    return OUT_DIR / "sweeps" / (study.name + suffix)


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    return value  # floats are written with repr(): exact round trip


class ResultsFile:
    """``results.csv``: checked header, rows appended and flushed to disk as they come."""

    def __init__(self, path: Path, columns: Sequence[str]):
        self.path = Path(path)
        self.columns = list(columns)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() and self.path.stat().st_size > 0:
            with open(self.path, newline="", encoding="utf-8") as f:
                header = next(csv.reader(f), [])
            if header != self.columns:
                raise StudyError(
                    f"{self.path}: its columns differ from this study's (the study file changed?); "
                    "use another --out, or move the old results away"
                )
            self._repair_tail()
            fresh = False
        else:
            fresh = True
        self._f = open(self.path, "a", newline="", encoding="utf-8")
        self._w = csv.DictWriter(self._f, fieldnames=self.columns, extrasaction="ignore", lineterminator="\n")
        if fresh:
            self._w.writeheader()
            self._sync()

    def _repair_tail(self) -> None:
        """Drop a last line cut short by a crash (no final newline)."""
        with open(self.path, "rb+") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            if size == 0:
                return
            f.seek(size - 1)
            if f.read(1) == b"\n":
                return
            f.seek(0)
            data = f.read()
            f.truncate(data.rfind(b"\n") + 1)

    def _sync(self) -> None:
        self._f.flush()
        os.fsync(self._f.fileno())

    def append(self, rows: Iterable[Mapping]) -> None:
        for row in rows:
            self._w.writerow({k: _cell(v) for k, v in row.items()})
        self._sync()

    def close(self) -> None:
        if not self._f.closed:
            self._f.close()


def read_results(path: str | Path, latest: bool = True) -> list[dict[str, Any]]:
    """Rows of a ``results.csv`` with numbers parsed; ``latest``: the last row per run id."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="", encoding="utf-8") as f:
        rows = [{k: (v if k in TEXT_COLUMNS and v else _parse(v)) for k, v in r.items()} for r in csv.DictReader(f)]
    if not latest:
        return rows
    by_id: dict[str, dict] = {}
    for r in rows:
        by_id[str(r["run_id"])] = r
    return list(by_id.values())


def _parse(text: str | None) -> Any:
    if text is None or text == "":
        return None
    try:
        if text.lstrip("-").isdigit():
            return int(text)
        return float(text)
    except ValueError:
        pass
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            pass
    return text


def write_parquet(csv_path: str | Path) -> Path | None:
    """``results.parquet`` beside ``results.csv``: the same rows in the same order (every
    session's, as the CSV), typed columns: text for the text columns, int64 where every value
    is an integer, float64 for other numbers, text otherwise; empty cells are nulls. None (and a
    note) without pyarrow, which the sweeps need only for this file."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        print("note: pyarrow is not installed: no results.parquet (the CSV has every result)", file=sys.stderr)
        return None
    csv_path = Path(csv_path)
    with open(csv_path, newline="", encoding="utf-8") as f:
        header = next(csv.reader(f), [])
    rows = read_results(csv_path, latest=False)
    arrays = []
    for col in header:
        vals = [r.get(col) for r in rows]
        present = [v for v in vals if v is not None]
        if col in TEXT_COLUMNS or any(isinstance(v, (str, list, dict)) for v in present):
            typ = pa.string()
            vals = [None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in vals]
        elif present and all(isinstance(v, int) for v in present):
            typ = pa.int64()
        else:
            typ = pa.float64()
        arrays.append(pa.array(vals, type=typ))
    table = pa.Table.from_arrays(arrays, names=header)
    path = csv_path.with_suffix(".parquet")
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)  # never a half-written file
    return path


def done_ids(rows: list[dict], points: Mapping[str, RunPoint], retry_failed: bool, path: Path) -> set[str]:
    """The ids of the study's runs that ``rows`` (of ``path``) hold and that resuming skips: every
    run with a row, except lost ones (and failed ones with ``retry_failed``). A row whose digest
    differs from its run's is another study's: an error, never mixed in."""
    done = set()
    for r in rows:
        rid = str(r["run_id"])
        p = points.get(rid)
        if p is None:
            continue  # e.g. a draw beyond a reduced --draws: kept, not redone
        if str(r.get("digest")) != p.digest:
            raise StudyError(
                f"{path}: run {rid} was made with other parameters or experiment (digest {r.get('digest')} vs "
                f"{p.digest}): the study, its scenario or --stop changed; use another --out"
            )
        if r.get("status") == STATUS_LOST or (retry_failed and r.get("status") != STATUS_OK):
            continue
        done.add(rid)
    return done


def result_row(p: RunPoint, result: Mapping) -> dict:
    """The results row of run ``p``: its identity, its varied values, then what the run returned."""
    row = {
        "run_id": p.run_id,
        "digest": p.digest,
        "run": p.run,
        "grid_index": p.grid_index,
        "draw": p.draw,
        "seed": p.seed,
    }
    row.update(p.values)
    row.update(result)
    return row


def write_manifest(
    out_dir: Path,
    study: Study,
    fmu_digests: Mapping[str, str],
    summary: SweepSummary | None,
    n_joints: int,
    units: Mapping[str, str] | None = None,
) -> Path:
    from ...core.results import write_json

    data = {
        "study": study.name,
        "title": study.title,
        "file": display_path(study.path) if study.path else None,
        "file_sha256": hashlib.sha256(study.path.read_bytes()).hexdigest() if study.path else None,
        "scenario": study.scenario.id,
        "experiment": asdict(study.experiment),
        "reductions": study.reductions,
        "runs": [r.name for r in study.runs],
        "grid": study.grid,
        "montecarlo": None
        if study.draws is None
        else {
            "draws": study.draws,
            "seed": study.seed,
            "seed_parameter": study.seed_parameter,
            "parameters": {k: d.describe() for k, d in study.distributions.items()},
        },
        "n_runs": study.n_runs,
        "n_joints": n_joints,
        "metrics": study.metrics,
        "fmu_sha256": dict(fmu_digests),
        "units": dict(units or {}),
    }
    path = out_dir / MANIFEST_FILE
    try:
        sessions = list(json.loads(path.read_text(encoding="utf-8")).get("sessions", []))
    except (OSError, ValueError):
        sessions = []
    if summary is not None and summary.ran:  # a session that only read the results is not one
        sessions.append(
            {
                "mode": summary.mode,
                "workers": summary.workers,
                "batches": summary.batches,
                "ran": summary.ran,
                "skipped": summary.skipped,
                "failed": summary.failed,
                "wall_s": summary.wall_s,
                "runs_per_s": summary.rate,
                "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            }
        )
    data["sessions"] = sessions
    return write_json(path, data)
