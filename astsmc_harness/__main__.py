"""Command line: ``astsmc {run,paper,demo,sweep,ssp,list,linearize}`` (or ``python -m astsmc_harness``).

Examples::

    astsmc list
    astsmc run 5.2 --run ASTSMC --set Controller.sigma=0.02 --out out/sigma
    astsmc run 5.1
    astsmc run 5.2 --fmus path/to/dist --stop 2      # FMUs from another folder
    astsmc paper                                     # every scenario -> out/report/
    astsmc paper --out docs/report --force           # regenerate the committed report
    astsmc demo                                      # 5.2: ASTSMC vs ANFTSMC vs ANSMC
    astsmc ssp --dist dist                           # SSP archives of 5.2, 5.3, 5.4
    astsmc run beyond-panda --plant-interface me     # the plant's Model Exchange face, CVODE
    astsmc linearize Panda --q 0,-0.785,0,-2.356,0,1.571,0.785   # A, B at a posture

The FMUs are read from ./dist (or $ASTSMC_DIST, or --fmus DIR); outputs go under ./out.
An output folder must be new or empty: --force empties a non-empty one first.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .core.errors import exit_status
from .core.paths import OUT_DIR


def _overrides(pairs: list[str]) -> dict:
    from .core.errors import ScenarioError
    from .core.values import parse_cli_value

    out = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ScenarioError(f"--set {pair!r}: expected Component.name=value")
        key, value = pair.split("=", 1)
        out[key.strip()] = parse_cli_value(value)
    return out


def cmd_list(args) -> int:
    from .core.scenario import list_scenarios

    scenarios = list_scenarios()
    w_id = max(5, *(len(sc.id) for sc in scenarios))
    w_slug = max(22, *(len(sc.slug) for sc in scenarios))
    for sc in scenarios:
        runs = ", ".join(r.name for r in sc.runs) if sc.kind == "closed_loop" else "(surface dynamics, no FMU)"
        robot = f" (robot {sc.robot}: dist/{sc.robot}/)" if sc.robot else ""
        print(f"{sc.id:{w_id}} {sc.slug:{w_slug}} {sc.title}{robot}  [{runs}]")
    return 0


def cmd_run(args) -> int:
    from .core.formatting import text_table
    from .core.results import prepare_output_folder, write_json
    from .core.scenario import load_scenario
    from .report.outcomes import ScenarioOutcome, ScenarioRunner, surface_params
    from .report.sections import metrics_rows, surface_rows
    from .studies.surface_dynamics import simulate_surfaces

    sc = load_scenario(args.scenario)
    out_dir = prepare_output_folder(Path(args.out) if args.out else OUT_DIR / sc.slug, force=args.force)
    if sc.kind == "surface":
        surf = simulate_surfaces(**surface_params(sc))
        from .core.results import SimulationResult

        SimulationResult(surf.to_columns()).to_csv(out_dir / "surface.csv")
        write_json(
            out_dir / "metrics.json",
            {"scenario": sc.id, "params": surf.params, "curves": {c.label: c.metrics for c in surf.curves}},
        )
        print(text_table(*surface_rows(ScenarioOutcome(sc, surface=surf))))
        print(f"\nwrote {out_dir / 'surface.csv'} and {out_dir / 'metrics.json'}")
        return 0
    overrides = _overrides(args.set)
    runner = ScenarioRunner(
        args.fmu_dir,
        stop=args.stop,
        master=args.master,
        total=None,
        connect=_connect(args.connect),
        plant_interface=args.plant_interface,
    )
    names = args.run or [r.name for r in sc.runs]
    results = {}
    signals = {}  # for --plot
    try:
        for name in names:
            res = runner.run(sc, name, overrides)
            if args.plot:
                signals[sc.run(name).name] = res
            path = res.to_csv(out_dir / f"{sc.run(name).name}.csv", precision=args.precision)
            results[sc.run(name).name] = {
                "label": sc.run(name).label,
                "metrics": res.metrics(),
                "parameters": res.meta["parameters"],
                "final_outputs": res.meta.get("final_outputs"),
                "wall_time_s": res.meta["wall_time_s"],
                "csv": str(path),
                "master": res.meta["master"],
                "stop": res.meta["stop"],
                "step": res.meta["step"],
            }
            print(f"wrote {path} ({res.meta['wall_time_s']:.2f} s)", file=sys.stderr)
    finally:
        runner.close()
    write_json(out_dir / "metrics.json", {"scenario": sc.id, "overrides": overrides, "runs": results})
    o = ScenarioOutcome(sc, runs={n: {"metrics": r["metrics"], "label": r["label"]} for n, r in results.items()})
    print(text_table(*metrics_rows(o)))
    print(f"\nmetrics: {out_dir / 'metrics.json'}")
    if args.plot:
        from .report.outcomes import plot_runs

        for path in plot_runs(sc, signals, out_dir, overrides):
            print(f"figure: {path}")
    return 0


def _connect(pairs: list[str] | None) -> dict:
    """``--connect Plant.theta[1]=q[1]`` (repeatable) -> ``{"Plant.theta[1]": "q[1]"}``."""
    from .core.errors import ScenarioError

    out = {}
    for pair in pairs or []:
        if "=" not in pair:
            raise ScenarioError(
                f"--connect {pair!r}: expected Component.fmu_name=harness_name (e.g. Plant.theta[1]=q[1])"
            )
        key, value = pair.split("=", 1)
        if key.strip() in out:
            raise ScenarioError(f"--connect: {key.strip()} is mapped twice")
        out[key.strip()] = value.strip()
    return out


def cmd_paper(args) -> int:
    from .report.paper import paper

    path = paper(
        args.out or OUT_DIR / "report",
        stop=args.stop,
        scenarios=args.scenarios or None,
        sweeps=not args.no_sweeps,
        fmu_dir=args.fmu_dir,
        tools=not args.no_tools,
        force=args.force,
        allow_dirty=args.allow_dirty,
    )
    print(f"report: {path}")
    return 0


def cmd_demo(args) -> int:
    from .report.demo import demo

    return demo(args.out, stop=args.stop, fmu_dir=args.fmu_dir, force=args.force)


def cmd_linearize(args) -> int:
    from .core.linearize import linearize, plant_fmu
    from .core.results import prepare_output_folder

    def vec(text: str | None) -> list[float] | None:
        return None if text is None else [float(x) for x in text.split(",")]

    params = {}
    for key, value in _overrides(args.set).items():
        params[key.split(".", 1)[1] if key.lower().startswith("plant.") else key] = value
    fmu = plant_fmu(args.robot, args.fmu_dir)
    lin = linearize(fmu, vec(args.q) or [], vec(args.dq), vec(args.tau), params, inputs=args.inputs, time=args.time)
    out = prepare_output_folder(Path(args.out) if args.out else OUT_DIR / f"linearize-{fmu.stem}", force=args.force)
    paths = lin.write(out)
    print(f"{fmu}: x = ({', '.join(lin.x_names)}), u = ({', '.join(lin.u_names)})")
    print("eigenvalues of A (1/s):")
    for ev in lin.eigenvalues():
        print(f"  {ev.real: .6g} {'+' if ev.imag >= 0 else '-'} {abs(ev.imag):.6g}j")
    for p in paths:
        print(f"wrote {p}")
    return 0


def _folder_args(p, out: str, force: str, stop: str) -> None:
    """The options of a command that runs the FMUs into an output folder."""
    p.add_argument("--out", help=out)
    p.add_argument("--force", action="store_true", help=force)
    p.add_argument("--stop", type=float, help=stop)
    p.add_argument("--fmus", "--fmu-dir", dest="fmu_dir", help="folder with the built FMUs (default: ./dist)")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="astsmc", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the scenarios and their runs")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("run", help="run a scenario: CSV of all signals per run + metrics JSON")
    p.add_argument("scenario", help="id (5.2), file stem (5.2-robustness) or path of a scenario file")
    p.add_argument("--run", action="append", help="run name(s) of the scenario (default: all)")
    p.add_argument(
        "--set",
        action="append",
        metavar="Component.name=value",
        help="override a parameter (repeatable), e.g. Controller.sigma=0.02, Plant.q0=0.1,0.2",
    )
    _folder_args(
        p,
        "output folder, new or empty (default: out/<scenario>)",
        "empty a non-empty output folder first",
        "stop time instead of the scenario's",
    )
    p.add_argument("--master", choices=["gauss-seidel", "jacobi"], help="co-simulation master")
    p.add_argument("--precision", type=int, default=17, help="significant digits in the CSV (default 17: exact)")
    p.add_argument(
        "--connect",
        action="append",
        metavar="Component.fmu_name=name",
        help="know an FMU's variable by another name, so the connections by name find it (repeatable), "
        "e.g. Plant.theta[1]=q[1], or a whole array: Plant.theta=q (astsmc_harness/README.md)",
    )
    p.add_argument("--plot", action="store_true", help="also draw the runs' figures (PNG) into the output folder")
    p.add_argument(
        "--plant-interface",
        choices=["cs", "me"],
        default="cs",
        help="cs: the plant's own integrator (Co-Simulation, default); me: its Model Exchange face, "
        "integrated by fmpy's CVODE with the inputs held over each step",
    )
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("paper", help="run every scenario and write the report (Markdown + PNG) to out/report/")
    p.add_argument("scenarios", nargs="*", help="only these scenarios (default: all)")
    _folder_args(
        p,
        "report folder, new or empty (default: out/report; the committed one: docs/report)",
        "empty a non-empty report folder first",
        "shorten every run to this stop time (tests)",
    )
    p.add_argument(
        "--allow-dirty",
        action="store_true",
        help="write into a folder tracked by git although the tree has uncommitted changes (the report says so)",
    )
    p.add_argument("--no-sweeps", action="store_true", help="skip the parameter sweeps")
    p.add_argument("--no-tools", action="store_true", help="skip running the SSP archives in fmpy and libcosim")
    p.set_defaults(func=cmd_paper)

    p = sub.add_parser("demo", help="5.2: ASTSMC vs ANFTSMC vs ANSMC, print the metrics table and write the figures")
    _folder_args(
        p,
        "figure folder, new or empty (default: out/demo)",
        "empty a non-empty figure folder first",
        "stop time instead of 20 s",
    )
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "linearize",
        help="A = dxdot/dx and B = dxdot/du of a plant FMU at a posture, from its exact directional derivatives",
    )
    p.add_argument("robot", help="TwoLinkArm, a robot's name (Panda: dist/Panda/PandaArm.fmu) or a plant .fmu")
    p.add_argument("--q", required=True, help="joint angles, rad, comma-separated")
    p.add_argument("--dq", help="joint velocities, rad/s (default 0)")
    p.add_argument("--tau", help="joint torques, N.m (default 0)")
    p.add_argument("--time", type=float, default=0.0, help="time, s (the disturbance depends on it; default 0)")
    p.add_argument("--inputs", default="tau", help="the inputs u of B (default tau; or tau_ext)")
    p.add_argument(
        "--set", action="append", metavar="name=value", help="a plant parameter (repeatable), e.g. payload_mass=2"
    )
    p.add_argument("--out", help="output folder, new or empty (default: out/linearize-<FMU>)")
    p.add_argument("--force", action="store_true", help="empty a non-empty output folder first")
    p.add_argument("--fmus", "--fmu-dir", dest="fmu_dir", help="folder with the built FMUs (default: ./dist)")
    p.set_defaults(func=cmd_linearize)

    from .studies.cli import add_sensitivity_parser, add_sweep_parser, add_tune_parser

    add_sweep_parser(sub)  # parameter studies on Dask
    add_tune_parser(sub)  # gain tuning and global sensitivity
    add_sensitivity_parser(sub)

    p = sub.add_parser("ssp", help="write the SSP archives (see astsmc_harness.core.ssp)", add_help=False)
    p.set_defaults(func=None)

    args, rest = ap.parse_known_args(argv)

    def command() -> int:
        if args.command == "ssp":
            from .core.ssp import main as ssp_main

            return ssp_main(rest)
        if rest:
            ap.error(f"unrecognized arguments: {' '.join(rest)}")
        return args.func(args)

    return exit_status(command)


if __name__ == "__main__":
    sys.exit(main())
