"""Dask clusters for studies: a LocalCluster, or workers started as batch jobs (Slurm, PBS).

``--cluster local`` (the default) starts ``distributed.LocalCluster`` with single-threaded
worker processes, as the sweeps always did. ``--cluster slurm`` and ``--cluster pbs`` start a
scheduler in this process and submit batch jobs through ``dask-jobqueue``; each job runs
``processes`` single-threaded Dask worker processes that connect back. The job settings come
from the study file's ``[cluster]`` table (every key optional)::

    [cluster]
    jobs = 2                 # batch jobs submitted (workers = jobs x processes)
    cores = 8                # cores per job
    processes = 8            # worker processes per job (default: cores; 1 thread each)
    memory = "16GB"          # per job
    walltime = "01:00:00"
    queue = "compute"        # Slurm partition / PBS queue
    account = "proj123"      # optional
    interface = "ib0"        # optional: network interface of the workers
    scheduler_host = "..."   # optional: the address the scheduler (here) listens on
    job_extra_directives = ["--exclusive"]
    job_script_prologue = ["module load python/3.12"]

A local run ignores ``[cluster]``: the same study file runs unchanged on a LocalCluster. The
job script starts the workers with this interpreter (its venv, where the harness is installed):
the workers import :mod:`astsmc_harness` from it and receive the FMUs from the client, so the
venv must be on a file system the compute nodes see (or installed there at the same path).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Mapping
from typing import Any

from ..core.errors import HarnessError

KINDS = ("local", "slurm", "pbs")
CLUSTER_KEYS = (
    "jobs",
    "cores",
    "processes",
    "memory",
    "walltime",
    "queue",
    "account",
    "interface",
    "job_extra_directives",
    "job_script_prologue",
    "local_directory",
    "log_directory",
    "scheduler_host",
)


class ClusterError(HarnessError):
    """An invalid ``[cluster]`` table or back-end."""


def check_spec(spec: Mapping[str, Any] | None, where: str = "[cluster]") -> dict[str, Any]:
    spec = dict(spec or {})
    unknown = sorted(set(spec) - set(CLUSTER_KEYS))
    if unknown:
        raise ClusterError(f"{where}: unknown keys {unknown} (known: {', '.join(CLUSTER_KEYS)})")
    for key in ("jobs", "cores", "processes"):
        if key in spec and (not isinstance(spec[key], int) or isinstance(spec[key], bool) or spec[key] < 1):
            raise ClusterError(f"{where}: {key} must be a positive integer")
    for key in ("job_extra_directives", "job_script_prologue"):
        if key in spec and not (isinstance(spec[key], list) and all(isinstance(x, str) for x in spec[key])):
            raise ClusterError(f"{where}: {key} must be a list of strings")
    return spec


def jobqueue_kwargs(spec: Mapping[str, Any]) -> dict[str, Any]:
    """The ``dask_jobqueue`` cluster arguments of a ``[cluster]`` table."""
    spec = check_spec(spec)
    cores = spec.get("cores", 1)
    kw: dict[str, Any] = {
        "cores": cores,
        "processes": spec.get("processes", cores),  # one thread per worker process (ctypes loop holds the GIL)
        "memory": spec.get("memory", f"{2 * cores}GB"),
        "walltime": spec.get("walltime", "01:00:00"),
        "python": sys.executable,
        "job_script_prologue": list(spec.get("job_script_prologue", [])),
        "job_extra_directives": list(spec.get("job_extra_directives", [])),
        "scheduler_options": {
            "dashboard_address": ":0",
            **({"host": spec["scheduler_host"]} if "scheduler_host" in spec else {}),
        },
    }
    for key in ("queue", "account", "interface", "local_directory", "log_directory"):
        if key in spec:
            kw[key] = spec[key]
    return kw


def jobqueue_cluster(kind: str, spec: Mapping[str, Any]):
    """A ``SLURMCluster`` / ``PBSCluster`` (no job submitted yet: see :func:`start`)."""
    try:
        import dask_jobqueue
    except ImportError as exc:
        raise ClusterError(f"--cluster {kind} needs the package dask-jobqueue (requirements.txt): {exc}") from None
    cls = {"slurm": dask_jobqueue.SLURMCluster, "pbs": dask_jobqueue.PBSCluster}[kind]
    return cls(**jobqueue_kwargs(spec))


def job_script(kind: str, spec: Mapping[str, Any]) -> str:
    """The batch script that ``--cluster kind`` would submit for this ``[cluster]`` table."""
    cluster = jobqueue_cluster(kind, spec)
    try:
        return cluster.job_script()
    finally:
        cluster.close()


def local_cluster(workers: int | None = None):
    """``(cluster, n)``: a LocalCluster of ``n = workers`` single-threaded processes (default:
    CPU count). The worker processes share the terminal's process group, so Ctrl-C reaches them
    too; started with SIGINT ignored (inherited), they leave stopping to this process, which
    closes the cluster, instead of each printing a traceback."""
    from distributed import LocalCluster

    n = workers or os.cpu_count() or 1
    main = threading.current_thread() is threading.main_thread()
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        cluster = LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=40
        )
    finally:
        if main:
            signal.signal(signal.SIGINT, handler)
    return cluster, n


def start(kind: str | None, spec: Mapping[str, Any] | None = None, workers: int | None = None):
    """Start a cluster and a client: ``(client, cluster, description)``; close both when done.

    ``local``: a LocalCluster of ``workers`` single-threaded processes (default: CPU count),
    started with SIGINT ignored so that Ctrl-C is handled by the command, not by each worker.
    ``slurm``/``pbs``: submits ``[cluster] jobs`` batch jobs (default 1)."""
    from distributed import Client

    kind = (kind or "local").lower()
    if kind not in KINDS:
        raise ClusterError(f"--cluster {kind!r}: one of {', '.join(KINDS)}")
    if kind == "local":
        cluster, n = local_cluster(workers)
        return Client(cluster), cluster, f"local:{n}"
    spec = check_spec(spec)
    cluster = jobqueue_cluster(kind, spec)
    cluster.scale(jobs=spec.get("jobs", 1))
    return Client(cluster), cluster, f"{kind}:{spec.get('jobs', 1)} jobs"
