"""Benchmark of parameter studies on Dask: runs per second with 1 and 2 workers, and the
per-run overhead beyond the simulation itself.

    .venv/bin/python benches/python/bench_sweep.py [--runs 48] [--stop 20] [--batch-size 8] [--json out.json]
    .venv/bin/python benches/python/bench_sweep.py --scenario beyond-panda --runs 64 --stop 8   # issue 26, item 5

A script, not a test (never collected by pytest). The same study (``--scenario``, default 5.2,
ASTSMC, ``--runs`` values of σ for 5.2, of the disturbance scale from 0.5 to 1.5 for a robot
scenario, whose FMUs are those of ``dist/<Robot>/``) is run

* ``fresh``: in this process, a new ClosedLoop per run (extract and instantiate the three
  FMUs for every run, no Dask, no CSV): what a worker would cost without keeping its FMU
  instances between runs;
* ``direct``: in this process on one ClosedLoop reset with ``fmi2Reset`` between runs (no Dask,
  no CSV), the floor and what every worker does;
* ``serial``: through :func:`run_study` with ``serial=True`` (CSV, no Dask);
* ``dask-1``, ``dask-2``: through :func:`run_study` on a LocalCluster of 1 and 2 worker
  processes (1 thread each), started before the clock starts (its start-up is reported apart).

Reported per mode: wall time, runs/s, runs/s per worker, the mean stepping-loop time per run
(``sim_s``: the co-simulation itself), the overhead per run = ``workers × wall / runs − sim_s``,
split into the part on the worker (``run_s − sim_s``: fmi2Reset or the new instances, setup,
parameters, metrics) and the rest (scheduling, transfer, CSV), and the share of the run that is
not the co-simulation, ``1 − sim_s / (workers × wall / runs)``. The machine's load average is
printed: other processes on a shared machine take cores from the workers.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from astsmc_harness.core.paths import fmu_paths  # noqa: E402
from astsmc_harness.studies.sweep import BatchRunner, read_results, run_study, study_from_dict  # noqa: E402


def bench_study(runs: int, stop: float, scenario: str = "5.2") -> dict:
    if scenario == "5.2":
        grid = {"Controller.sigma": [float(x) for x in np.geomspace(0.005, 0.5, runs)]}
        metrics = ["rms_e_ss", "max_abs_e_ss", "tv_tau", "rms_tau", "L_final"]
    else:  # a robot scenario: its plant's disturbance scale
        grid = {"Plant.disturbance_scale": [float(x) for x in np.linspace(0.5, 1.5, runs)]}
        metrics = ["rms_e_ss", "max_abs_e_ss", "tv_tau", "peak_tau"]
    return {
        "study": {"name": "bench", "scenario": scenario, "runs": ["ASTSMC"]},
        "experiment": {"stop": stop, "t_ss": min(10.0, stop / 2)},
        "grid": grid,
        "output": {"metrics": metrics},
    }


def summarize(mode: str, workers: int, wall: float, rows: list[dict]) -> dict:
    ok = [r for r in rows if r["status"] == "ok"]
    n = len(rows)
    sim = float(np.mean([r["sim_s"] for r in ok]))
    run = float(np.mean([r["run_s"] for r in ok]))
    per_run = workers * wall / n
    return {
        "mode": mode, "workers": workers, "runs": n, "failed": n - len(ok), "wall_s": wall, "runs_per_s": n / wall,
        "runs_per_s_per_worker": n / wall / workers, "not_cosim_share": 1.0 - sim / per_run,
        "sim_s_per_run": sim, "worker_s_per_run": run, "overhead_s_per_run": per_run - sim,
        "overhead_on_worker_s": run - sim, "overhead_elsewhere_s": per_run - run,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="5.2", help="5.2 (default) or a robot scenario, e.g. beyond-panda")
    ap.add_argument("--runs", type=int, default=48)
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--json", help="write the numbers to this file")
    ap.add_argument("--no-fresh", dest="fresh", action="store_false", help="skip the fresh-loop-per-run mode")
    args = ap.parse_args()
    os.environ.setdefault("ASTSMC_PROGRESS", "0")
    study = study_from_dict(bench_study(args.runs, args.stop, args.scenario))
    paths = fmu_paths(None, study.scenario.robot)
    out = []
    print(f"{args.runs} runs of {args.scenario} ASTSMC, {args.stop:g} s at 1 ms; cores: {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.1f}", flush=True)

    # fresh: a new loop (extraction + instantiation of the three FMUs) for every run
    pts = study.points()
    tasks = [{"run_id": p.run_id, "parameters": p.parameters, "experiment": p.experiment, "metrics": study.metrics}
             for p in pts]
    if args.fresh:
        rows = []
        t0 = time.perf_counter()
        for t in tasks:
            fresh = BatchRunner(paths)
            try:
                rows.append(fresh.run_one(t))  # its run_s includes extracting and instantiating
            finally:
                fresh.close()  # "elsewhere": freeing the instances, deleting the extraction
        out.append(summarize("fresh", 1, time.perf_counter() - t0, rows))

    # direct: the floor (one loop, no CSV, no Dask)
    runner = BatchRunner(paths)
    try:
        runner.run_one({"run_id": "warm", "parameters": pts[0].parameters, "experiment": pts[0].experiment,
                        "metrics": study.metrics})
        t0 = time.perf_counter()
        rows = runner.run(tasks)
        out.append(summarize("direct", 1, time.perf_counter() - t0, rows))
    finally:
        runner.close()

    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        s = run_study(study, Path(tmp) / "serial", serial=True, batch_size=args.batch_size, progress=False)
        out.append(summarize("serial", 1, s.wall_s, read_results(s.results)))

        from distributed import Client, LocalCluster

        for n in args.workers:
            t0 = time.perf_counter()
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                                   silence_logs=40)
            client = Client(cluster)
            startup = time.perf_counter() - t0
            try:
                s = run_study(study, Path(tmp) / f"dask{n}", client=client, batch_size=args.batch_size, progress=False)
                row = summarize(f"dask-{n}", n, s.wall_s, read_results(s.results))
                row["cluster_startup_s"] = startup
                row["tasks"] = s.batches
                out.append(row)
            finally:
                client.close()
                cluster.close()

    head = (f"{'mode':8} {'wall s':>7} {'runs/s':>7} {'/worker':>8} {'sim s/run':>10} {'overhead s/run':>15} "
            f"{'on worker':>10} {'elsewhere':>10} {'not co-sim':>10}")
    print(head)
    for r in out:
        print(f"{r['mode']:8} {r['wall_s']:7.2f} {r['runs_per_s']:7.2f} {r['runs_per_s_per_worker']:8.2f} "
              f"{r['sim_s_per_run']:10.3f} {r['overhead_s_per_run']:15.3f} {r['overhead_on_worker_s']:10.4f} "
              f"{r['overhead_elsewhere_s']:10.4f} {100 * r['not_cosim_share']:9.1f}%"
              + (f"   (cluster start {r['cluster_startup_s']:.1f} s, {r['tasks']} tasks)" if "tasks" in r else ""))
    d1 = next((r for r in out if r["mode"] == "dask-1"), None)
    d2 = next((r for r in out if r["mode"] == "dask-2"), None)
    if d1 and d2:
        print(f"speed-up 2 workers / 1 worker: {d2['runs_per_s'] / d1['runs_per_s']:.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": args.runs, "stop": args.stop, "batch_size": args.batch_size,
                                               "cpu_count": os.cpu_count(), "results": out}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
