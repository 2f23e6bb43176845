"""``python -m astsmc_harness sweep``: the command line of :mod:`astsmc_harness.sweep`.

Kept apart so that registering the subcommand imports nothing heavy (Dask, fmpy, NumPy are
imported when the command runs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub) -> argparse.ArgumentParser:
    """Register ``sweep`` on the harness's subcommand parser."""
    p = sub.add_parser(
        "sweep", help="run a parameter study (grid / Monte Carlo) on Dask: one CSV row per run",
        description="Run a study file (astsmc_harness/studies/*.toml) on a LocalCluster or an existing Dask cluster; "
                    "rerunning resumes. Exit status: 0 all runs ok, 1 some failed, 2 invalid study, 130 "
                    "interrupted (Ctrl-C keeps every finished run). See docs/sweeps.md and astsmc_harness/sweep.py.")
    p.add_argument("study", help="study file (.toml) or the name of a built-in study (astsmc_harness/studies/)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:port); default: a LocalCluster")
    p.add_argument("--workers", type=int, help="LocalCluster worker processes, 1 thread each (default: CPU count)")
    p.add_argument("--out", help="output folder (default: out/sweeps/<study>[-stop<T>])")
    p.add_argument("--batch-size", type=int, help="runs per Dask task (default: the study's, else automatic)")
    p.add_argument("--stop", type=float, help="REDUCED study: this stop time instead of the study's (recorded as such)")
    p.add_argument("--draws", type=int, help="REDUCED study: only the first N Monte Carlo draws (recorded as such)")
    p.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    p.add_argument("--retry-failed", action="store_true", help="run again the runs recorded as failed")
    p.add_argument("--fmus", "--fmu-dir", dest="fmu_dir", help="folder with the built FMUs (default: ./dist); they are shipped to the workers")
    p.add_argument("--figures", help="folder of the summary (summary.md + PNG; default: <out>/figures)")
    p.add_argument("--no-figures", action="store_true", help="do not write the summary and its figures")
    p.set_defaults(func=cmd_sweep)
    return p


def _command_line(args, study) -> str:
    """The command that regenerates a summary (paths relative to the current directory when inside)."""
    from .paths import STUDY_DIR, display_path as rel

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
    from .sweep import SweepInterrupted

    try:
        return _cmd_sweep(args)
    except SweepInterrupted as exc:
        print(f"{_eol()}interrupted: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:  # before the first run (loading, validating, starting the cluster)
        print(f"{_eol()}interrupted before any run; rerun the same command to start", file=sys.stderr)
        return 130


def _eol() -> str:
    """A newline after a progress bar redrawn in place on a terminal."""
    return "\n" if sys.stderr.isatty() else ""


def _cmd_sweep(args) -> int:
    from .sweep import MANIFEST_FILE, RESULTS_FILE, default_out_dir, load_study, read_results, run_study

    study = load_study(args.study, stop=args.stop, draws=args.draws)
    out_dir = Path(args.out) if args.out else default_out_dir(study)
    if args.scheduler and args.workers:
        print("note: --workers is ignored with --scheduler (the cluster has its own workers)", file=sys.stderr)
    for what, r in study.reductions.items():
        print(f"note: REDUCED study: {what} = {r['used']:g} instead of {r['study']:g}", file=sys.stderr)
    print(f"study {study.name}: {study.n_runs} runs ({len(study.runs)} runs x {len(study.grid_points())} grid points x "
          f"{study.n_draws} draws), stop {study.experiment.stop:g} s -> {out_dir / RESULTS_FILE}", file=sys.stderr)
    s = run_study(study, out_dir, scheduler=args.scheduler, workers=args.workers, serial=args.serial,
                  batch_size=args.batch_size, retry_failed=args.retry_failed, fmu_dir=args.fmu_dir)
    print(f"{s.ran} runs in {s.wall_s:.1f} s ({s.rate:.2f} runs/s, {s.mode}, {s.batches} tasks); "
          f"{s.skipped} already done; {s.failed} failed in this session")
    ok = s.saved - s.failed_total
    if not args.no_figures:
        from .sweep_report import write_summary

        fig_dir = Path(args.figures) if args.figures else out_dir / "figures"
        path = write_summary(study, read_results(s.results), fig_dir, manifest=out_dir / MANIFEST_FILE,
                             command=_command_line(args, study))
        print(f"summary: {path}")
    print(f"results: {s.results}" + (f" and {s.parquet.name}" if s.parquet else ""))
    if s.failed_total:
        print(f"FAILED: {s.failed_total} of {s.total} runs failed ({ok} ok, {s.total - s.saved} not run); the errors "
              f"are in the summary's last section and in results.csv (--retry-failed runs them again)", file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m astsmc_harness.sweep <study> ...`` (the same as the ``sweep`` subcommand)."""
    from .errors import HarnessError

    ap = argparse.ArgumentParser(prog="python -m astsmc_harness")
    sub = ap.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = ap.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    try:
        return args.func(args)
    except (HarnessError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
