"""Global sensitivity of the metrics: Sobol indices (SALib) over a Saltelli sample run on Dask.

``python -m astsmc_harness sensitivity <study> [--n N] [--cluster ...] [--scheduler ADDR]``

A study file (:mod:`astsmc_harness.studies.sweep.study`) with a ``[sensitivity]`` table:

``[sensitivity]``
    ``run``: the study run (default: the first); ``n``: the base sample size N (a power of 2;
    default 32), the sample has ``N (D + 2)`` runs for D parameters (first-order and total
    indices; no second-order ones); ``seed`` (default 0, the scrambled Sobol sequence and the
    bootstrap of the confidence intervals); ``metrics``: what is analysed, among ``e_ss``
    (steady-state RMS of ‖e‖, rad), ``tv_per_s`` (Σ_j TV(τ_j) / T, N·m/s), ``sat_share``
    (Σ_j t_sat,j / T), ``cost`` (the tune cost of :mod:`astsmc_harness.studies.tuning` with the file's
    ``[tune.cost]`` weights, else ``[sensitivity.cost]``'s (the same keys, for a file without
    ``[tune]``), else the defaults) and any metric column of the results (``rms_e_ss[1]``);
    default ``["e_ss", "tv_per_s"]``.
``[sensitivity.parameters]``
    ``"Component.name" = {low, high, log = false}``: each parameter uniform on its range (on
    its logarithm with ``log = true``), independent.

The study's ``[montecarlo]`` (if any) is not used: every sample point is one run with the
scenario's noise seed. The runs go through :func:`astsmc_harness.studies.sweep.run_study` (the same
workers, FMU instances reused between runs, ``<out>/runs/results.csv``; rerunning resumes).
Outputs: ``sobol.csv`` (S1, S1 confidence, ST, ST confidence per metric and parameter, 95 %
bootstrap intervals), ``sobol.png`` (bars with the intervals) and ``summary.md``.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.scenario import read_toml
from .analysis import (
    DEFAULT_WEIGHTS,
    Cost,
    SearchParam,
    StudyAnalysis,
    joint_count,
    parse_cost,
    search_params,
    summary_head,
)
from .sweep import STATUS_OK, Study, StudyError, StudyRun, read_results, resolve_study_path, run_study, study_from_dict
from .tuning.study import tune_study_from_dict

DERIVED = ("e_ss", "tv_per_s", "sat_share", "cost")
SENS_KEYS = {"run", "n", "seed", "metrics", "parameters", "cost"}


@dataclass
class SensitivityStudy(StudyAnalysis):
    study: Study
    run: StudyRun
    parameters: list[SearchParam]
    n: int = 32
    seed: int = 0
    metrics: tuple = ("e_ss", "tv_per_s")
    cost: Cost = dataclasses.field(default_factory=lambda: Cost(dict(DEFAULT_WEIGHTS)))

    @property
    def n_runs(self) -> int:
        return self.n * (len(self.parameters) + 2)

    def problem(self) -> dict:
        return {
            "num_vars": len(self.parameters),
            "names": [p.key for p in self.parameters],
            "bounds": [[math.log(p.low), math.log(p.high)] if p.log else [p.low, p.high] for p in self.parameters],
        }

    def sample(self) -> np.ndarray:
        """The Saltelli sample in the parameters' own units, ``N (D + 2)`` rows."""
        from SALib.sample import sobol

        x = sobol.sample(self.problem(), self.n, calc_second_order=False, seed=self.seed)
        for j, p in enumerate(self.parameters):
            if p.log:
                x[:, j] = np.exp(x[:, j])
        return x

    def runs(self) -> list[StudyRun]:
        out = []
        for i, row in enumerate(self.sample()):
            values = {p.key: float(v) for p, v in zip(self.parameters, row, strict=True)}
            out.append(StudyRun(f"s{i:05d}", f"sample {i}", self.run.base_run, {**self.run.set, **values}))
        return out

    def sub_study(self) -> Study:
        return dataclasses.replace(
            self.study, runs=self.runs(), figures=[], tables=[], draws=None, distributions={}, seed_parameter=None
        )


def load_sensitivity_study(source: str | Path, stop: float | None = None, n: int | None = None) -> SensitivityStudy:
    path = resolve_study_path(source)
    data = read_toml(path, StudyError)
    return sensitivity_study_from_dict(data, path, stop=stop, n=n)


def sensitivity_study_from_dict(
    data: Mapping[str, Any], path: Path | None = None, stop: float | None = None, n: int | None = None
) -> SensitivityStudy:
    where = str(path) if path else "sensitivity study"
    data = dict(data)
    spec = dict(data.pop("sensitivity", None) or {})
    if not spec:
        raise StudyError(f"{where}: no [sensitivity] table (see astsmc_harness/studies/sensitivity.py)")
    unknown = set(spec) - SENS_KEYS
    if unknown:
        raise StudyError(
            f"{where} [sensitivity]: unknown keys {sorted(unknown)} (known: {', '.join(sorted(SENS_KEYS))})"
        )
    if "tune" in data and "cost" in spec:
        raise StudyError(f"{where}: the cost's weights are [tune.cost] or [sensitivity.cost], not both")
    if "tune" in data:  # the cost's weights (and a check of the whole [tune] table)
        cost = tune_study_from_dict(data, path, stop=stop).cost
    else:  # a file without [tune]: its own weights (a robot's torques are not the 2-link arm's)
        cost = parse_cost(spec.get("cost"), f"{where} [sensitivity.cost]")
    data.pop("tune", None)
    data.pop("validation", None)
    study = study_from_dict(data, path, stop=stop)
    for m in ("rms_e_ss", "tv_tau", "sat_time"):
        if m not in study.metrics:
            study.metrics.append(m)
    names = [r.name for r in study.runs]
    run = spec.get("run") or names[0]
    if run not in names:
        raise StudyError(f"{where} [sensitivity] run {run!r}: not a run of the study ({', '.join(names)})")
    params = search_params(spec.get("parameters"), f"{where} [sensitivity.parameters]")
    if len(params) < 2:
        raise StudyError(f"{where} [sensitivity.parameters]: name at least two parameters")
    ss = SensitivityStudy(study, study.runs[names.index(run)], params, cost=cost)
    ss.n = int(n if n is not None else spec.get("n", 32))
    if ss.n < 2 or ss.n & (ss.n - 1):
        raise StudyError(f"{where} [sensitivity] n = {ss.n}: a power of 2 (the Sobol sequence's balance)")
    ss.seed = int(spec.get("seed", 0))
    ss.metrics = tuple(spec.get("metrics", ("e_ss", "tv_per_s")))
    kept = set(study.metric_columns(32))
    for m in ss.metrics:
        if m not in DERIVED and m not in kept:
            raise StudyError(f"{where} [sensitivity] metric {m!r}: one of {', '.join(DERIVED)} or a kept metric column")
    return ss


def run_sample(ss: SensitivityStudy, out_dir: str | Path, **kw):
    """Run the sample (the runs that ``out_dir/runs`` lacks); returns the sweep's summary."""
    return run_study(ss.sub_study(), Path(out_dir) / "runs", **kw)


def outputs_of(ss: SensitivityStudy, rows: Sequence[Mapping]) -> tuple[dict[str, np.ndarray], int]:
    """Per analysed metric, one value per sample row (NaN where the run failed or is missing)."""
    by_run = {str(r["run"]): r for r in rows}
    nj = joint_count(rows)
    out = {m: np.full(ss.n_runs, np.nan) for m in ss.metrics}
    failed = 0
    for i in range(ss.n_runs):
        r = by_run.get(f"s{i:05d}")
        if r is None or r.get("status") != STATUS_OK:
            failed += 1
            continue
        t = ss.cost.terms(r, nj, ss.duration)
        t["cost"] = ss.cost.value(t)
        for m in ss.metrics:
            out[m][i] = t[m] if m in t else float(r[m])
    return out, failed


def analyze(ss: SensitivityStudy, out_dir: str | Path) -> dict[str, Any]:
    """Sobol S1 and ST (95 % bootstrap intervals) of every metric; a metric with failed runs is
    not analysed (Sobol's estimators need every run)."""
    from SALib.analyze import sobol

    rows = read_results(Path(out_dir) / "runs" / "results.csv")
    ys, failed = outputs_of(ss, rows)
    result: dict[str, Any] = {"failed": failed, "metrics": {}, "n": ss.n, "runs": ss.n_runs}
    for m, y in ys.items():
        if np.isnan(y).any():
            result["metrics"][m] = None
            continue
        si = sobol.analyze(ss.problem(), y, calc_second_order=False, conf_level=0.95, seed=ss.seed)
        result["metrics"][m] = {k: [float(x) for x in si[k]] for k in ("S1", "S1_conf", "ST", "ST_conf")}
        result["metrics"][m]["mean"] = float(np.mean(y))
        result["metrics"][m]["std"] = float(np.std(y))
    return result


def sobol_figure(path: Path, ss: SensitivityStudy, result: Mapping) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = [m for m, v in result["metrics"].items() if v is not None]
    names = [p.key.removeprefix("Controller.") + (" (log)" if p.log else "") for p in ss.parameters]
    fig, axes = plt.subplots(1, max(1, len(metrics)), figsize=(4.2 * max(1, len(metrics)), 3.4), squeeze=False)
    x = np.arange(len(names))
    for ax, m in zip(axes[0], metrics, strict=True):
        v = result["metrics"][m]
        ax.bar(x - 0.2, v["S1"], 0.4, yerr=v["S1_conf"], capsize=3, label="first order S1", color="tab:blue")
        ax.bar(x + 0.2, v["ST"], 0.4, yerr=v["ST_conf"], capsize=3, label="total ST", color="tab:orange")
        ax.axhline(0, c="k", lw=0.6)
        ax.set_xticks(x, names, rotation=45, ha="right", fontsize=8)
        ax.set_title(f"{m} ({_UNITS.get(m, '')})", fontsize=9)
        ax.set_ylabel("Sobol index (95 % CI)", fontsize=8)
        ax.tick_params(axis="y", labelsize=7)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{ss.name}: {ss.run.name}, N = {ss.n}, {ss.n_runs} runs of {ss.duration:g} s", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


_UNITS = {
    "e_ss": "steady-state RMS ‖e‖, rad",
    "tv_per_s": "Σ TV(τ)/T, N·m/s",
    "sat_share": "Σ t_sat/T",
    "cost": "tune cost J",
}


def write_outputs(ss: SensitivityStudy, result: Mapping, fig_dir: Path, command: str, sweep_summary=None) -> Path:
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    with open(fig_dir / "sobol.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["metric", "parameter", "S1", "S1_conf", "ST", "ST_conf"])
        for m, v in result["metrics"].items():
            if v is None:
                continue
            for j, p in enumerate(ss.parameters):
                w.writerow([m, p.key, *(f"{v[k][j]:.4g}" for k in ("S1", "S1_conf", "ST", "ST_conf"))])
    sobol_figure(fig_dir / "sobol.png", ss, result)
    title = f"Sobol sensitivity: {ss.name} ({ss.run.name} on scenario {ss.study.scenario.id})"
    lines = summary_head(title, ss.study, command)
    lines += [
        f"Saltelli sample (SALib, scrambled Sobol sequence, seed {ss.seed}), N = {ss.n}, D = "
        f"{len(ss.parameters)}: {ss.n_runs} runs of {ss.duration:g} s; {result['failed']} failed. "
        "S1: first-order index (the share of the variance explained by the parameter alone); ST: total index "
        "(with all its interactions). Intervals: 95 % bootstrap; at this N they are wide, and small negative "
        "S1 values are estimator noise around 0.",
        "",
    ]
    if sweep_summary is not None:  # every session that ran part of the sample (the sweep's record)
        import json

        try:
            sessions = json.loads((sweep_summary.out_dir / "study.json").read_text(encoding="utf-8"))["sessions"]
        except (OSError, ValueError, KeyError):
            sessions = []
        for x in sessions:
            lines.append(
                f"* Session of {x['finished']}: {x['ran']} runs in {x['wall_s']:.1f} s "
                f"({x['runs_per_s']:.2f} runs/s, {x['mode']}, {x['workers']} workers)."
            )
        lines += [""] if sessions else []
    lines += ["| parameter | range |", "|---|---|"]
    lines += [f"| `{p.key}` | [{p.low:g}, {p.high:g}]{' (log-uniform)' if p.log else ''} |" for p in ss.parameters]
    for m, v in result["metrics"].items():
        lines += ["", f"## {m} ({_UNITS.get(m, 'result column')})", ""]
        if v is None:
            lines.append("Not analysed: some runs failed (Sobol's estimators need every run).")
            continue
        lines += [
            f"Mean {v['mean']:.4g}, standard deviation {v['std']:.4g} over the sample.",
            "",
            "| parameter | S1 | ST |",
            "|---|---|---|",
        ]
        order = sorted(range(len(ss.parameters)), key=lambda j: -v["ST"][j])
        lines += [
            f"| `{ss.parameters[j].key}` | {v['S1'][j]:.3f} ± {v['S1_conf'][j]:.3f} | "
            f"{v['ST'][j]:.3f} ± {v['ST_conf'][j]:.3f} |"
            for j in order
        ]
    lines += ["", "![Sobol indices](sobol.png)", ""]
    path = fig_dir / "summary.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
