"""The command lines of the studies run on the sweep runner: ``astsmc sweep``, ``astsmc tune``
and ``astsmc sensitivity`` (the same as ``python -m astsmc_harness <command>``).

Registering the subcommands imports nothing heavy: Dask, Optuna, SALib and matplotlib are
imported when a command runs.
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import sys
import time
from pathlib import Path
from typing import Any


def add_sweep_parser(sub) -> argparse.ArgumentParser:
    """run a parameter study (grid / Monte Carlo) on Dask: one CSV row per run

    Run a study file (astsmc_harness/studies/builtin/*.toml) on a LocalCluster or an existing Dask cluster;
    rerunning resumes. Exit status: 0 all runs ok, 1 some failed, 2 invalid study, 130 interrupted
    (Ctrl-C keeps every finished run). See docs/sweeps.md and astsmc_harness/studies/sweep/.
    """
    p = _study_parser(sub, "sweep", cmd_sweep, add_sweep_parser)
    p.add_argument("--batch-size", type=int, help="runs per Dask task (default: the study's, else automatic)")
    _run_args(p, "sweeps/<study>[-stop<T>]", "summary.md and its PNG figures", draws="Monte Carlo")
    p.add_argument("--retry-failed", action="store_true", help="run again the runs recorded as failed")
    p.add_argument("--no-figures", action="store_true", help="do not write the summary and its figures")
    return p


def _study_parser(sub, name: str, func, register, table: str | None = None) -> argparse.ArgumentParser:
    """The subcommand ``name``, ``func`` run on a study file (with a ``[table]`` when given), with the
    options of the cluster it runs on. The docstring of ``register``, the function that registers
    it, is its help (first paragraph) and its description (the rest)."""
    summary, _, description = (inspect.getdoc(register) or "").partition("\n\n")
    p = sub.add_parser(name, help=" ".join(summary.split()), description=description)
    with_table = f" with a [{table}] table" if table else ""
    p.add_argument(
        "study", help=f"study file (.toml){with_table}, or the name of one in astsmc_harness/studies/builtin/"
    )
    _cluster_args(p)
    p.set_defaults(func=func)
    return p


def _run_args(p, out: str, figures: str, draws: str | None = None) -> None:
    """The options every study command has: the output folder (default ``out/<out>``), the folder
    of ``figures``, a reduced stop time (and, with ``draws``, fewer such draws), serial running
    and the FMUs' folder."""
    p.add_argument("--stop", type=float, help="REDUCED: this stop time instead of the study's (recorded as such)")
    if draws is not None:
        p.add_argument("--draws", type=int, help=f"REDUCED: only the first N {draws} draws (recorded as such)")
    p.add_argument("--out", help=f"output folder (default: out/{out})")
    p.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    p.add_argument(
        "--fmus",
        "--fmu-dir",
        dest="fmu_dir",
        help="folder with the built FMUs (default: ./dist); they are shipped to the workers",
    )
    p.add_argument("--figures", help=f"folder of {figures} (default: <out>/figures)")


def _cluster_args(p) -> None:
    p.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:port); default: a LocalCluster")
    p.add_argument(
        "--cluster",
        choices=["local", "slurm", "pbs"],
        help="start the workers: local (default: a LocalCluster), slurm or pbs (batch jobs through "
        "dask-jobqueue, settings in the study's [cluster] table; docs/sweeps.md)",
    )
    p.add_argument("--workers", type=int, help="LocalCluster worker processes, 1 thread each (default: CPU count)")


def _start_cluster(args, spec):
    """``(client, cluster)`` for ``--cluster slurm|pbs``, else ``(None, None)`` (run_study's own)."""
    if args.cluster in (None, "local") or args.scheduler or getattr(args, "serial", False):
        return None, None
    from .cluster import start

    client, cluster, mode = start(args.cluster, spec)
    print(
        f"cluster {mode}: {cluster.job_script().count(chr(10))}-line job script submitted; workers join as the "
        "jobs start",
        file=sys.stderr,
    )
    return client, cluster


@contextlib.contextmanager
def _cluster(args, spec):
    """The client of ``--cluster slurm|pbs`` (None otherwise: the runner starts its own) for the
    duration of the block, closed with its cluster after."""
    client, cluster = _start_cluster(args, spec)
    try:
        yield client
    finally:
        if client is not None:
            client.close()
            cluster.close()


def _where_to_run(args, client) -> dict[str, Any]:
    """The runner's arguments of where the runs go: ``client`` (or the runner's own cluster of
    ``--scheduler`` or ``--workers``), ``--serial``, and the FMUs of ``--fmus``."""
    return {
        "client": client,
        "scheduler": args.scheduler,
        "workers": args.workers,
        "serial": args.serial,
        "fmu_dir": args.fmu_dir,
    }


def _command_line(args, study) -> str:
    """The command that regenerates a summary (paths relative to the current directory when inside)."""
    from ..core.paths import STUDY_DIR
    from ..core.paths import display_path as rel

    builtin = study.path is not None and study.path.parent == STUDY_DIR
    parts = ["astsmc sweep", study.name if builtin else rel(study.path)]
    for flag, v in (("--stop", args.stop), ("--draws", args.draws)):
        if v is not None:
            parts.append(f"{flag} {v:g}")
    if args.out:
        parts.append(f"--out {rel(args.out)}")
    if args.figures:
        parts.append(f"--figures {rel(args.figures)}")
    return " ".join(parts)


def cmd_sweep(args) -> int:
    """Exit status: 0 when every run of the study succeeded, 1 when any failed (the summary and
    ``results.csv`` say which), 2 for an invalid study or set-up, 130 after Ctrl-C."""
    # Ctrl-C outside the runs: before the first one (loading, validating, starting the cluster).
    return _interruptible(_cmd_sweep, args, "interrupted before any run; rerun the same command to start")


def _interruptible(cmd, args, on_ctrl_c: str) -> int:
    """``cmd(args)``, with 130 and a message after Ctrl-C: the runner's own (what is saved)
    when it stopped a running study, else ``on_ctrl_c``."""
    from .sweep.runner import SweepInterrupted

    try:
        return cmd(args)
    except SweepInterrupted as exc:
        print(f"{_eol()}interrupted: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print(f"{_eol()}{on_ctrl_c}", file=sys.stderr)
        return 130


def _eol() -> str:
    """A newline after a progress bar redrawn in place on a terminal."""
    return "\n" if sys.stderr.isatty() else ""


def _cmd_sweep(args) -> int:
    from .sweep.runner import run_study
    from .sweep.storage import MANIFEST_FILE, RESULTS_FILE, default_out_dir, read_results
    from .sweep.study import load_study

    study = load_study(args.study, stop=args.stop, draws=args.draws)
    out_dir = Path(args.out) if args.out else default_out_dir(study)
    if args.scheduler and args.workers:
        print("note: --workers is ignored with --scheduler (the cluster has its own workers)", file=sys.stderr)
    for what, r in study.reductions.items():
        print(f"note: REDUCED study: {what} = {r['used']:g} instead of {r['study']:g}", file=sys.stderr)
    print(
        f"study {study.name}: {study.n_runs} runs ({len(study.runs)} runs x {len(study.grid_points())} grid points x "
        f"{study.n_draws} draws), stop {study.experiment.stop:g} s -> {out_dir / RESULTS_FILE}",
        file=sys.stderr,
    )
    with _cluster(args, study.cluster) as client:
        s = run_study(
            study, out_dir, batch_size=args.batch_size, retry_failed=args.retry_failed, **_where_to_run(args, client)
        )
    print(
        f"{s.ran} runs in {s.wall_s:.1f} s ({s.rate:.2f} runs/s, {s.mode}, {s.batches} tasks); "
        f"{s.skipped} already done; {s.failed} failed in this session"
    )
    ok = s.saved - s.failed_total
    if not args.no_figures:
        from .sweep.summary import write_summary

        fig_dir = Path(args.figures) if args.figures else out_dir / "figures"
        path = write_summary(
            study,
            read_results(s.results),
            fig_dir,
            manifest=out_dir / MANIFEST_FILE,
            command=_command_line(args, study),
        )
        print(f"summary: {path}")
    print(f"results: {s.results}" + (f" and {s.parquet.name}" if s.parquet else ""))
    if s.failed_total:
        print(
            f"FAILED: {s.failed_total} of {s.total} runs failed ({ok} ok, {s.total - s.saved} not run); the errors "
            f"are in the summary's last section and in results.csv (--retry-failed runs them again)",
            file=sys.stderr,
        )
        return 1
    return 0


def add_tune_parser(sub) -> argparse.ArgumentParser:
    """tune a controller's gains with Optuna, every trial co-simulations of the FMUs on Dask

    Tune the gains of a study's run (a study file with a [tune] table, e.g. tune-2link)
    over its Monte Carlo draws, then validate on held-out draws. Rerunning resumes. Exit status: 0
    done, 1 no trial completed, 2 invalid study, 130 interrupted. See docs/tuning.md and
    astsmc_harness/studies/tuning/.
    """
    p = _study_parser(sub, "tune", cmd_tune, add_tune_parser, table="tune")
    p.add_argument("--run", help="the study run to tune (default: [tune] run, else the first)")
    p.add_argument("--trials", type=int, help="trials in all (default: [tune] trials); more continues a finished study")
    figures = "summary.md, search.png, trials.csv and the tuned scenario"
    _run_args(p, "tune/<study>[-<run>][-stop<T>]", figures, draws="tuning")
    p.add_argument("--no-validate", action="store_true", help="skip the held-out validation")
    return p


def _rel(p) -> str:
    from ..core.paths import display_path

    return display_path(p)


def _study_command(verb: str, args, path, name: str, extra: list[str]) -> str:
    from ..core.paths import STUDY_DIR

    builtin = path is not None and Path(path).parent == STUDY_DIR
    parts = [f"python -m astsmc_harness {verb}", name if builtin else _rel(path)] + extra
    for flag in ("stop", "draws", "trials"):
        v = getattr(args, flag, None)
        if v is not None:
            parts.append(f"--{flag} {v:g}")
    for flag in ("out", "figures"):
        if getattr(args, flag, None):
            parts.append(f"--{flag} {_rel(getattr(args, flag))}")
    return " ".join(parts)


def _resume(what: str) -> str:
    return f"interrupted: every finished run and trial is saved; rerun the same command to resume {what}"


def cmd_tune(args) -> int:
    try:
        return _cmd_tune(args)
    except KeyboardInterrupt:
        print(f"{_eol()}{_resume('the tuning')}", file=sys.stderr)
        return 130


def _cmd_tune(args) -> int:
    from ..core.paths import OUT_DIR
    from .tuning import load_tune_study, tune, tuned_scenario_text, validate, write_outputs

    ts = load_tune_study(args.study, stop=args.stop, draws=args.draws, trials=args.trials, run=args.run)
    suffix = (f"-{ts.run.name}" if args.run else "") + (f"-stop{args.stop:g}" if args.stop is not None else "")
    out_dir = Path(args.out) if args.out else OUT_DIR / "tune" / (ts.name + suffix)
    for what, r in ts.study.reductions.items():
        print(f"note: REDUCED study: {what} = {r['used']:g} instead of {r['study']:g}", file=sys.stderr)
    print(
        f"tune {ts.name}: {ts.run.name}, {ts.trials} trials x {ts.study.n_draws} draws of {ts.duration:g} s, "
        f"{len(ts.parameters)} parameters -> {out_dir}",
        file=sys.stderr,
    )
    client = cluster = None
    if not args.serial:  # one cluster for the trials and the validation: workers keep their FMU instances
        if args.scheduler:
            from distributed import Client

            from .sweep.runner import check_cluster_environment

            client = Client(args.scheduler)
            check_cluster_environment(client)
        else:
            from .cluster import start

            client, cluster, mode = start(args.cluster, ts.cluster, args.workers)
            print(f"cluster {mode}", file=sys.stderr)
    try:
        s = tune(ts, out_dir, cluster=args.cluster, **_where_to_run(args, client))
        print(f"{s.ran_trials} trials in {s.wall_s:.1f} s ({s.mode}); {len(s.trials)} in storage")
        if s.best is None:
            print("FAILED: no trial completed (trials.csv has the errors)", file=sys.stderr)
        v = None
        if s.best is not None and not args.no_validate and ts.validation is not None:
            t0 = time.perf_counter()
            kw = {"fmu_dir": args.fmu_dir}
            kw.update({"serial": True} if args.serial else {"client": client})
            v = validate(ts, s.best.params, out_dir, kw)
            print(
                f"validation: {v['draws']} held-out draws x {len(v['runs'])} runs in {time.perf_counter() - t0:.1f} s"
            )
            print(v["verdict"]["text"])
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    fig_dir = Path(args.figures) if args.figures else out_dir / "figures"
    cmd = _study_command("tune", args, ts.study.path, ts.name, [f"--run {args.run}"] if args.run else [])
    path = write_outputs(ts, s, fig_dir, v, cmd)
    if s.best is not None:
        sc_path = fig_dir / f"{ts.study.scenario.slug}-tuned-{ts.run.name}.toml"
        sc_path.write_text(
            tuned_scenario_text(ts, s.best.params, f"Trial {s.best.number}, cost {s.best.value:.5g}."), encoding="utf-8"
        )
        print(
            f"tuned scenario: {sc_path}  "
            f"(run it: python -m astsmc_harness run {_rel(sc_path)} --run {ts.run.name}-tuned)"
        )
        print(
            f"best trial #{s.best.number}: cost {s.best.value:.5g}, (11) {'holds' if s.best_feasible else 'VIOLATED'}; "
            + ", ".join(f"{k} = {v_:.4g}" for k, v_ in s.best.params.items())
        )
    print(f"summary: {path}")
    return 0 if s.best is not None else 1


def add_sensitivity_parser(sub) -> argparse.ArgumentParser:
    """global sensitivity (Sobol indices, SALib) of the metrics to gains, sigma, payload, disturbance

    Sobol indices of a study's metrics with respect to the parameters of its [sensitivity] table;
    the Saltelli sample runs on Dask like a sweep (resumable). See docs/tuning.md and
    astsmc_harness/studies/sensitivity.py.
    """
    p = _study_parser(sub, "sensitivity", cmd_sensitivity, add_sensitivity_parser, table="sensitivity")
    p.add_argument("--n", type=int, help="base sample size N (default: [sensitivity] n); runs = N (D + 2)")
    _run_args(p, "sensitivity/<study>[-stop<T>]", "summary.md, sobol.png and sobol.csv")
    return p


def cmd_sensitivity(args) -> int:
    return _interruptible(_cmd_sensitivity, args, _resume("the sample"))


def _cmd_sensitivity(args) -> int:
    from ..core.paths import OUT_DIR
    from .sensitivity import analyze, load_sensitivity_study, run_sample, write_outputs

    ss = load_sensitivity_study(args.study, stop=args.stop, n=args.n)
    out_dir = (
        Path(args.out)
        if args.out
        else OUT_DIR / "sensitivity" / (ss.name + (f"-stop{args.stop:g}" if args.stop is not None else ""))
    )
    print(
        f"sensitivity {ss.name}: {ss.run.name}, {len(ss.parameters)} parameters, N = {ss.n}: {ss.n_runs} runs of "
        f"{ss.duration:g} s -> {out_dir}",
        file=sys.stderr,
    )
    with _cluster(args, ss.study.cluster) as client:
        s = run_sample(ss, out_dir, **_where_to_run(args, client))
    print(
        f"{s.ran} runs in {s.wall_s:.1f} s ({s.rate:.2f} runs/s, {s.mode}); {s.skipped} already done; {s.failed} failed"
    )
    result = analyze(ss, out_dir)
    fig_dir = Path(args.figures) if args.figures else out_dir / "figures"
    extra = [f"--n {args.n}"] if args.n else []
    path = write_outputs(ss, result, fig_dir, _study_command("sensitivity", args, ss.study.path, ss.name, extra), s)
    print(f"summary: {path}")
    return 1 if result["failed"] else 0
