"""Running a study: :func:`run_study` runs the runs that the results lack, on Dask or here.

**Execution**: the runs are cut into batches; each batch is one Dask task that runs its runs
one after the other in one worker process, on a :class:`~astsmc_harness.core.closed_loop.ClosedLoop`
that the process made once (the FMUs are shipped to each worker by a
:class:`~distributed.WorkerPlugin`, extracted and instantiated once, and reset with
``fmi2Reset`` between runs). A run that fails is a row with ``status = error`` and the error
text; after a failed run the worker makes a fresh loop, so the failure cannot leak into the
next run. Failed runs count as done when resuming (``--retry-failed`` runs them again). A task
lost with its worker (a crash) is split into single runs and resubmitted; a run that still
cannot finish is a row with ``status = lost`` and the error, and resuming runs it again.

Each finished run is appended to the results at once (:mod:`astsmc_harness.studies.sweep.storage`);
Ctrl-C stops the workers and keeps every finished run (:class:`SweepInterrupted`). The Dask
worker side (the FMUs shipped to each worker, the task) is :mod:`astsmc_harness.studies.sweep.workers`,
imported only when a study runs on Dask.
"""

from __future__ import annotations

import hashlib
import math
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from ...core.fmu import ModelInfo
from ...core.paths import fmu_paths
from ...core.progress import CountProgress
from .batch import BatchRunner, one_line
from .storage import (
    RESULTS_FILE,
    STATUS_LOST,
    STATUS_OK,
    ResultsFile,
    SweepSummary,
    done_ids,
    read_results,
    result_row,
    write_manifest,
    write_parquet,
)
from .study import RunPoint, Study, StudyError

_PLUGIN_PREFIX = "astsmc-sweep-fmus-"


def _task(p: RunPoint, metric_keys: Sequence[str], connect: Mapping | None = None) -> dict:
    """What a worker gets for one run (plain data and an Experiment)."""
    return {
        "run_id": p.run_id,
        "parameters": p.parameters,
        "experiment": p.experiment,
        "metrics": list(metric_keys),
        "connect": connect or {},
    }


def _fmu_blobs(paths: Mapping[str, Path]) -> tuple[dict[str, tuple[str, bytes]], dict[str, str]]:
    blobs, digests = {}, {}
    for role, p in paths.items():
        data = Path(p).read_bytes()
        blobs[role] = (Path(p).name, data)
        digests[role] = hashlib.sha256(data).hexdigest()
    return blobs, digests


def _batches(items: Sequence, size: int) -> list[list]:
    return [list(items[i : i + size]) for i in range(0, len(items), size)]


def auto_batch_size(pending: int, workers: int) -> int:
    """About four tasks per worker (balance), at most 16 runs per task (results flow steadily)."""
    return max(1, min(16, math.ceil(pending / max(1, 4 * workers))))


def run_study(
    study: Study,
    out_dir: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    serial: bool = False,
    batch_size: int | None = None,
    retry_failed: bool = False,
    fmu_dir: str | Path | None = None,
    progress: bool | None = None,
    limit: int | None = None,
    runner: BatchRunner | None = None,
) -> SweepSummary:
    """Run the runs of ``study`` that ``out_dir/results.csv`` lacks; return what was done.

    ``client``: an existing :class:`distributed.Client` (used as is, not closed); else
    ``scheduler`` (an address) to connect to; else a ``LocalCluster`` of ``workers`` processes
    with one thread each (default: the number of CPUs); ``serial=True`` runs here, without
    Dask. ``limit`` runs at most that many of the pending runs (tests of resuming). ``runner``:
    with ``serial``, a :class:`BatchRunner` kept by the caller across studies (its FMU instances
    are reused, and it is not closed here)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = fmu_paths(fmu_dir, study.scenario.robot)  # a robot scenario: dist/<Robot>/
    connect = study.scenario.connect
    infos = {role: ModelInfo(role, p, connect.get(role)) for role, p in paths.items()}
    study.validate(infos)
    units = study.units(infos)
    n_joints = sum(1 for n in infos["Controller"].names("output") if n.startswith("tau["))
    points = study.points()
    by_id = {p.run_id: p for p in points}
    results_path = out_dir / RESULTS_FILE
    writer = ResultsFile(results_path, study.columns(n_joints))  # checks the header, drops a cut last line
    try:
        done = done_ids(read_results(results_path), by_id, retry_failed, results_path)
    except BaseException:
        writer.close()
        raise
    pending = [p for p in points if p.run_id not in done]
    if limit is not None:
        pending = pending[:limit]
    blobs, digests = _fmu_blobs(paths)
    prog = CountProgress(f"sweep {study.name}", len(points), done=len(done), enabled=progress)
    t0 = time.perf_counter()
    state = {"ran": 0, "failed": 0, "batches": 0}

    def record(batch_points: Sequence[RunPoint], results: Sequence[Mapping], task_done: bool = True) -> None:
        rows = [result_row(p, r) for p, r in zip(batch_points, results, strict=True)]
        with _sigint_deferred():  # Ctrl-C lands after the rows, never inside one
            writer.append(rows)
        nfail = sum(1 for r in rows if r["status"] != STATUS_OK)
        state["ran"] += len(rows)
        state["failed"] += nfail
        state["batches"] += int(task_done)
        prog.update(len(rows), nfail)

    metric_keys = study.metrics
    mode = "serial"
    n_workers = 1
    interrupted = False
    main_thread = threading.current_thread() is threading.main_thread()
    sigint_handler = signal.getsignal(signal.SIGINT) if main_thread else None
    try:
        write_manifest(out_dir, study, digests, None, n_joints, units)
        if pending:
            if serial:
                own_runner = runner is None
                serial_runner = runner if runner is not None else BatchRunner(paths)
                try:
                    size = batch_size or study.batch_size or 8
                    for chunk in _batches(pending, size):
                        for i, p in enumerate(chunk):  # each run recorded as it ends: Ctrl-C loses none
                            record(
                                [p],
                                [serial_runner.run_one(_task(p, metric_keys, connect))],
                                task_done=i == len(chunk) - 1,
                            )
                finally:
                    if own_runner:
                        serial_runner.close()
            else:
                mode, n_workers = _run_dask(
                    pending,
                    metric_keys,
                    blobs,
                    digests,
                    record,
                    client=client,
                    scheduler=scheduler,
                    workers=workers,
                    batch_size=batch_size or study.batch_size,
                    connect=connect,
                )
    except KeyboardInterrupt:
        interrupted = True
    finally:
        writer.close()
        if interrupted:
            prog.enabled = False  # no final progress line over the interruption's message
        prog.finish()
    summary = SweepSummary(
        study.name,
        out_dir,
        results_path,
        len(points),
        len(done),
        state["ran"],
        state["failed"],
        time.perf_counter() - t0,
        n_workers,
        state["batches"],
        mode,
    )
    if interrupted:
        _ignore_sigint()  # finish writing in peace
    try:
        write_manifest(out_dir, study, digests, summary, n_joints, units)
        latest = {str(r["run_id"]): r for r in read_results(results_path) if str(r["run_id"]) in by_id}
        summary.saved = len(latest)
        summary.failed_total = sum(1 for r in latest.values() if r.get("status") != STATUS_OK)
        summary.parquet = write_parquet(results_path)
    finally:
        if interrupted and sigint_handler is not None:
            signal.signal(signal.SIGINT, sigint_handler)
    if interrupted:
        raise SweepInterrupted(summary)
    return summary


def _ignore_sigint() -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


class _sigint_deferred:
    """Hold SIGINT back for the block (main thread, POSIX); it is delivered right after."""

    def __enter__(self):
        self.on = hasattr(signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread()
        if self.on:
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        return self

    def __exit__(self, *exc):
        if self.on:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        return False


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`run_study`: the workers are stopped, every finished run is in the
    results (CSV and Parquet); ``summary`` says how many. Rerunning resumes."""

    def __init__(self, summary: SweepSummary):
        super().__init__(f"{summary.saved} of {summary.total} runs saved; rerun the same command to resume")
        self.summary = summary


def _importable() -> str:
    """Run on the scheduler and the workers: is this package there? (Its own unpickling fails if not.)"""
    return str(Path(__file__).resolve().parent)


def check_cluster_environment(client) -> None:
    """The scheduler (it unpickles the task graph) and every worker need this package importable."""
    hint = (
        "start the scheduler and each worker with this package importable and the venv's packages, e.g. "
        "`.venv/bin/dask scheduler` and "
        "`.venv/bin/dask worker tcp://HOST:PORT --nthreads 1` (docs/sweeps.md)"
    )
    for where, call in (("scheduler", client.run_on_scheduler), ("workers", client.run)):
        try:
            call(_importable)
        except Exception as exc:  # noqa: BLE001 - turned into one clear message
            raise StudyError(
                f"the Dask {where} cannot import astsmc_harness "
                f"({type(exc).__name__}: {one_line(str(exc))[:200]}); {hint}"
            ) from None


def _run_dask(
    pending: Sequence[RunPoint],
    metric_keys,
    blobs,
    digests,
    record: Callable,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    batch_size: int | None = None,
    connect: Mapping | None = None,
):
    from distributed import Client, as_completed

    from .workers import SweepFmus, run_batch_on_worker

    own_cluster = own_client = None
    futures: dict = {}
    try:
        if client is None:
            if scheduler:
                client = own_client = Client(scheduler)
                mode = scheduler
            else:
                from ..cluster import local_cluster

                own_cluster, n = local_cluster(workers)  # Ctrl-C is left to this process
                client = own_client = Client(own_cluster)
                mode = f"local:{n}"
        else:
            mode = getattr(client.scheduler, "address", "client")
        n_workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
        if n_workers == 0:
            print("note: the scheduler has no workers yet; tasks wait until workers join", file=sys.stderr)
        n_workers = max(1, n_workers)
        if scheduler:
            check_cluster_environment(client)
        plugin_name = _PLUGIN_PREFIX + hashlib.sha256("".join(sorted(digests.values())).encode()).hexdigest()[:12]
        plugin = SweepFmus(plugin_name, blobs)
        try:
            client.register_plugin(plugin, name=plugin_name)
        except Exception as exc:  # typically: the workers cannot import this package
            raise StudyError(
                f"the Dask workers could not load the FMUs ({type(exc).__name__}: {one_line(str(exc))}); "
                "start each worker with this package importable and the venv's packages, e.g. "
                "`.venv/bin/dask worker tcp://HOST:PORT --nthreads 1` (docs/sweeps.md)"
            ) from None
        size = batch_size or auto_batch_size(len(pending), n_workers)
        token = uuid.uuid4().hex[:8]
        for i, chunk in enumerate(_batches(pending, size)):
            fut = client.submit(
                run_batch_on_worker,
                plugin_name,
                [_task(p, metric_keys, connect) for p in chunk],
                key=f"astsmc-sweep-{token}-{i}",
                pure=False,
            )
            futures[fut] = chunk
        ac = as_completed(list(futures))
        retried = 0
        for fut in ac:
            chunk = futures.pop(fut)
            try:
                results = fut.result()
            except Exception as exc:  # the task died with its worker, or the plugin is missing
                if len(chunk) > 1:  # find the culprit: resubmit one run per task
                    for p in chunk:
                        retried += 1
                        f2 = client.submit(
                            run_batch_on_worker,
                            plugin_name,
                            [_task(p, metric_keys, connect)],
                            key=f"astsmc-sweep-{token}-r{retried}",
                            pure=False,
                        )
                        futures[f2] = [p]
                        ac.add(f2)
                    continue
                results = [
                    {
                        "run_id": chunk[0].run_id,
                        "status": STATUS_LOST,
                        "error": one_line(f"task failed: {type(exc).__name__}: {exc}"),
                    }
                ]
            finally:
                fut.release()
            record(chunk, results)
        return mode, n_workers
    except KeyboardInterrupt:
        _ignore_sigint()  # a second Ctrl-C must not cut the shutdown short
        if client is not None and futures:
            try:  # a shared cluster stops working for us too
                client.cancel(list(futures), force=True)
            except Exception:  # noqa: BLE001 - best effort on the way out
                pass
        raise
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
