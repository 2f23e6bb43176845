"""A scenario run for the report: its runs, sweeps or surface dynamics and the claims' verdicts
(:class:`ScenarioOutcome`), the :class:`ScenarioRunner` that runs them on one closed loop, and
the figures drawn from them."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..core.closed_loop import ClosedLoop
from ..core.results import SimulationResult
from ..core.scenario import Scenario, parse_connect
from ..core.values import number
from ..studies.surface_dynamics import SurfaceResult, simulate_surfaces
from . import figures
from .claims import ClaimResult, Context, evaluate_all


class ScenarioRunner:
    """One :class:`ClosedLoop` shared by every run (reset between runs), with a run counter."""

    def __init__(
        self,
        fmu_dir: str | Path | None = None,
        stop: float | None = None,
        progress: bool | None = None,
        total: int | None = None,
        master: str | None = None,
        connect: Mapping[str, Any] | None = None,
        plant_interface: str = "cs",
    ):
        self.fmu_dir = fmu_dir
        self.plant_interface = plant_interface
        self.connect = parse_connect(connect or {})  # on top of each scenario's [connect]
        self.stop = stop
        self.progress = progress
        self.total = total
        self.master = master
        self.count = 0
        self._loop: ClosedLoop | None = None

    @property
    def loop(self) -> ClosedLoop:
        if self._loop is None:
            self._loop = ClosedLoop(self.fmu_dir, connect=self.connect, plant_interface=self.plant_interface)
        return self._loop

    def loop_for(self, sc: Scenario) -> ClosedLoop:
        """The loop of the scenario's robot (``dist/<robot>/``, or the 2-link set), with the
        scenario's ``[connect]`` renames (and the runner's on top)."""
        renames = {r: dict(m) for r, m in sc.connect.items()}
        for r, m in self.connect.items():
            renames.setdefault(r, {}).update(m)
        renames = {r: m for r, m in renames.items() if m}
        if self._loop is not None and (self._loop.renames != renames or self._loop.robot != sc.robot):
            self.close()
        if self._loop is None:
            self._loop = ClosedLoop(self.fmu_dir, connect=renames, robot=sc.robot, plant_interface=self.plant_interface)
        return self._loop

    def close(self) -> None:
        if self._loop is not None:
            self._loop.close()
            self._loop = None

    def experiment(self, sc: Scenario):
        exp = sc.experiment
        if self.stop is not None:
            exp = exp.replace(stop=min(self.stop, exp.stop), t_ss=min(exp.t_ss, 0.5 * min(self.stop, exp.stop)))
        return exp

    def run(
        self, sc: Scenario, run: str, overrides: Mapping[str, Any] | None = None, tag: str = ""
    ) -> SimulationResult:
        self.count += 1
        spec = sc.run(run)
        counter = f"[{self.count}/{self.total}] " if self.total else ""
        label = f"{counter}{sc.id} {spec.name}{(' ' + tag) if tag else ''}"
        params = sc.run_parameters(spec, overrides)
        res = self.loop_for(sc).run(
            self.experiment(sc),
            params,
            master=self.master,
            progress=self.progress,
            label=label,
            time_components=sc.robot is not None,  # the plant's share of an N-joint run
        )
        res.meta.update(scenario=sc.id, run=spec.name, label=spec.label)
        return res


@dataclass
class ScenarioOutcome:
    scenario: Scenario
    runs: dict[str, dict] = field(default_factory=dict)
    sweeps: dict[str, dict] = field(default_factory=dict)
    surface: SurfaceResult | None = None
    claims: list[ClaimResult] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    #: run -> the earlier run it repeats bit for bit (:func:`~astsmc_harness.report.figures.identical_runs`)
    identical: dict[str, str] = field(default_factory=dict)
    #: the controller FMU's start value of each Real parameter (what a run that sets none uses):
    #: the default gains beside a tuned run's (:func:`controller_defaults`)
    gain_defaults: dict[str, float] = field(default_factory=dict)

    def context(self) -> Context:
        return Context(self.runs, self.sweeps, self.surface)


def count_runs(scenarios: Iterable[Scenario], sweeps: bool = True) -> int:
    n = 0
    for sc in scenarios:
        if sc.kind != "closed_loop":
            continue
        n += len(sc.runs)
        if sweeps:
            n += sum(len(s.values) * len(s.runs) for s in sc.sweeps)
    return n


def surface_params(sc: Scenario) -> dict:
    s = dict(sc.surface)
    out: dict[str, Any] = {
        k: number(s[k], f"5.1 {k}")
        for k in ("e0", "alpha", "hbar1", "hbar2", "c1", "c2", "b1", "b2", "stop", "dt")
        if k in s
    }
    if "thetas" in s:
        out["thetas"] = tuple(number(x, "5.1 theta") for x in s["thetas"])
    return out


def run_scenario_outcome(
    sc: Scenario,
    runner: ScenarioRunner | None,
    sweeps: bool = True,
    keep_signals: bool = True,
    only_runs: Iterable[str] | None = None,
) -> ScenarioOutcome:
    out = ScenarioOutcome(sc)
    if sc.kind == "surface":
        out.surface = simulate_surfaces(**surface_params(sc))
    else:
        if runner is None:
            raise ValueError(f"scenario {sc.id}: a closed-loop scenario needs a ScenarioRunner")
        wanted = [r.name for r in sc.runs] if only_runs is None else [sc.run(r).name for r in only_runs]
        for name in wanted:
            res = runner.run(sc, name)
            out.runs[name] = {
                "metrics": res.metrics(),
                "result": res if keep_signals else None,
                "label": sc.run(name).label,
                "wall_time_s": res.meta["wall_time_s"],
                "final_outputs": res.meta.get("final_outputs", {}),
            }
            if "step_wall_s" in res.meta:
                out.runs[name]["step_wall_s"] = res.meta["step_wall_s"]
        if sweeps:
            for sw in sc.sweeps:
                entry: dict[str, Any] = {
                    "parameter": sw.parameter,
                    "label": sw.label,
                    "values": list(sw.values),
                    "runs": {},
                    "baseline": {},
                    "wall_time_s": 0.0,
                }
                for name in sw.runs:
                    series = []
                    for v in sw.values:
                        res = runner.run(sc, name, {sw.parameter: v}, tag=f"{sw.parameter}={v:g}")
                        series.append(res.metrics())
                        entry["wall_time_s"] += res.meta["wall_time_s"]
                    entry["runs"][name] = series
                for name in sw.baseline:
                    entry["baseline"][name] = (
                        out.runs[name]["metrics"] if name in out.runs else runner.run(sc, name).metrics()
                    )
                out.sweeps[sw.name] = entry
    out.claims = evaluate_all(sc.claims, out.context())
    return out


def draw_figures(
    out: ScenarioOutcome, fig_dir: Path, specs: Iterable[Mapping] | None = None, note: str = ""
) -> list[Path]:
    """Draw ``specs`` (default: the scenario's ``[[figures]]``); ``note`` is added to every title."""
    sc = out.scenario
    paths = []
    labels = {n: r["label"] for n, r in out.runs.items()}
    for f in sc.figures if specs is None else specs:
        kind, file = f["kind"], fig_dir / f["file"]
        title = f.get("title", f"{sc.id}: {sc.title}") + (f"\n{note}" if note else "")
        if kind == "surface" and out.surface is not None:
            paths.append(figures.surface_figure(out.surface, file, title=title))
            continue
        runs = {
            n: out.runs[n]["result"] for n in f.get("runs", []) if n in out.runs and out.runs[n]["result"] is not None
        }
        sigma = None
        if runs:
            first = next(iter(runs.values()))
            sigma = first.meta.get("parameters", {}).get("Controller", {}).get("sigma")
        if kind in ("tracking", "joints") and runs:
            limits = None
            if f.get("limits"):
                p = next(iter(runs.values())).meta["parameters"]["Controller"]
                nj = next(iter(runs.values())).meta["n_joints"]
                limits = [
                    (p.get(f"tau_min[{j}]", -math.inf), p.get(f"tau_max[{j}]", math.inf)) for j in range(1, nj + 1)
                ]
            draw = figures.tracking_figure if kind == "tracking" else figures.joints_figure
            paths.append(draw(runs, labels, file, title=title, limits=limits))
        elif kind == "adaptation" and runs:
            paths.append(figures.adaptation_figure(runs, labels, file, sigma=sigma, title=title))
        elif kind == "noise" and runs:
            paths.append(figures.noise_figure(runs, labels, file, sigma=sigma, title=title))
        elif kind == "sweep" and f["sweep"] in out.sweeps:
            sw = out.sweeps[f["sweep"]]
            metrics = next(s.metrics for s in sc.sweeps if s.name == f["sweep"])
            paths.append(
                figures.sweep_figure(
                    sw, labels, file, metrics, title=title if "title" in f else f"{sc.id}: sweep of {sw['parameter']}"
                )
            )
    out.figures = paths
    return paths


_RUN_FIGURES = ("tracking", "joints", "adaptation", "noise")


def plot_runs(
    sc: Scenario, results: Mapping[str, SimulationResult], out_dir: Path, overrides: Mapping[str, Any] | None = None
) -> list[Path]:
    """The figures of ``run --plot``: the scenario's figures of runs (tracking, adaptation,
    noise) drawn with the runs that were run, or, for a scenario without any, the tracking
    figure of every run (the per-joint small multiples beyond two joints; plus L and ‖s‖
    when the controller adapts L)."""
    out = ScenarioOutcome(
        sc, runs={n: {"result": r, "label": sc.run(n).label, "metrics": r.metrics()} for n, r in results.items()}
    )
    specs = [f for f in sc.figures if f.get("kind") in _RUN_FIGURES and set(f.get("runs", [])) & set(results)]
    if not specs and results:
        many = any((r.meta.get("n_joints") or 0) > 2 for r in results.values())
        specs = [{"kind": "joints" if many else "tracking", "file": "tracking.png", "runs": list(results)}]
        if any(r.meta.get("controller_law") in ("ASTSMC", "ASTSMCSC") for r in results.values()):
            specs.append({"kind": "adaptation", "file": "adaptation.png", "runs": list(results)})
    note = ", ".join(f"{k} = {v}" for k, v in (overrides or {}).items())
    return draw_figures(out, Path(out_dir), specs, note=f"overrides: {note}" if note else "")


def outcome_json(o: ScenarioOutcome) -> dict:
    d: dict[str, Any] = {"id": o.scenario.id, "title": o.scenario.title, "claims": [c.as_dict() for c in o.claims]}
    if o.surface is not None:
        d["surface"] = {"params": o.surface.params, "curves": {c.label: c.metrics for c in o.surface.curves}}
    if o.runs:
        d["runs"] = {
            n: {
                "label": r["label"],
                "metrics": r["metrics"],
                "wall_time_s": r["wall_time_s"],
                "final_outputs": r["final_outputs"],
                "parameters": r["result"].meta.get("parameters") if r["result"] is not None else None,
            }
            for n, r in o.runs.items()
        }
        for n, r in o.runs.items():
            if "step_wall_s" in r:
                d["runs"][n]["step_wall_s"] = r["step_wall_s"]
        if o.identical:
            d["identical_runs"] = dict(o.identical)
    if o.sweeps:
        d["sweeps"] = o.sweeps
    return d


def controller_defaults(loop: ClosedLoop) -> dict[str, float]:
    """The controller FMU's start value of each Real parameter of the loop."""
    ctrl = loop.components["Controller"]
    out = {}
    for name, v in ctrl.variables.items():
        if v.causality == "parameter" and v.type == "Real" and v.start is not None:
            out[name] = float(v.start)
    return out


def n_joints_of(res: SimulationResult) -> int:
    return res.meta.get("n_joints") or sum(1 for c in res.names if c.startswith("Controller.tau["))
