"""Parameter studies (grids and Monte Carlo draws) of the closed loop, on Dask.

``python -m astsmc_harness sweep <study> [--scheduler tcp://host:port] [--workers N] [--out DIR]``

A *study file* (TOML, ``astsmc_harness/studies/*.toml``) is data: which scenario, which runs (controllers),
fixed overrides, a grid and/or Monte Carlo draws over ``Component.name`` parameters, the metrics
to keep, and the figures and tables of its summary. Its tables:

``[study]``
    ``name`` (default: the file stem), ``title``, ``description``, ``scenario`` (id ``"5.2"``,
    file stem or path), ``runs``: the runs done at every point, each either the name of a run
    of the scenario (``"ASTSMC"``) or a table ``{name, label, run, set}`` (``run``: the scenario
    run it starts from, default none; ``set``: ``{"Component.name" = value}``). Default: every
    run of the scenario.
``[experiment]``
    Overrides of the scenario's ``[experiment]`` (``stop``, ``step``, ``t_ss``, ``master``).
``[set]``
    ``"Component.name" = value`` for every run.
``[grid]``
    ``"Component.name" = [values]``; the points are the Cartesian product, in file order (the
    last key varies fastest).
``[montecarlo]``
    ``draws``, ``seed`` (of the study), ``seed_parameter`` (an Integer FMU parameter, e.g.
    ``"Plant.seed"``, given each draw's own seed), and ``[montecarlo.parameters]``:
    ``"Component.name" = {dist = ..., ...}`` with ``uniform`` (``low``, ``high``),
    ``loguniform`` (``low``, ``high`` > 0), ``normal`` (``mean``, ``std``), ``randint``
    (``low``, ``high``, both included) or ``choice`` (``values``). A scalar drawn for an array
    parameter (``k1``) goes to every element; name an element (``"Controller.k1[2]"``) to draw
    it alone. With a grid too, every grid point gets every draw.
``[output]``
    ``metrics``: per-joint keys of :mod:`astsmc_harness.metrics` (one column per joint,
    ``rms_e_ss[1]``, ``rms_e_ss[2]``), per-run keys (``L_final``, ``L_peak``,
    ``tau_sq_total``) and non-Real outputs at the end of the run (``gain_condition_ok``);
    ``batch_size``: runs per Dask task (default: chosen from the number of runs and workers).
``[[figures]]``, ``[[tables]]``
    The summary (see :mod:`astsmc_harness.sweep_report`).

Precedence of values: scenario ``[parameters]`` < the scenario run's ``set`` < the study's
``[set]`` < the study run's ``set`` < grid and drawn values.

**Run ids** are deterministic: ``<run>/g<grid index>/d<draw index>`` (the parts a study has),
and every draw's values come from its own random stream (``numpy`` ``SeedSequence(seed,
spawn_key=(draw, parameter))``), so a draw does not depend on the number of draws or on the
other parameters: raising ``draws`` from 200 to 400 keeps the first 200 runs. Each row also
carries a ``digest`` of everything that determines the run (experiment and the full merged
parameter set); resuming into a folder whose rows have other digests for the same ids stops
with an error instead of mixing two studies.

**Execution**: the runs are cut into batches; each batch is one Dask task that runs its runs
one after the other in one worker process, on a :class:`~astsmc_harness.system.ClosedLoop`
that the process made once (the FMUs are shipped to each worker by a
:class:`~distributed.WorkerPlugin`, extracted and instantiated once, and reset with
``fmi2Reset`` between runs). A run that fails is a row with ``status = error`` and the error
text; after a failed run the worker makes a fresh loop, so the failure cannot leak into the
next run. Failed runs count as done when resuming (``--retry-failed`` runs them again). A task
lost with its worker (a crash) is split into single runs and resubmitted; a run that still
cannot finish is a row with ``status = lost`` and the error, and resuming runs it again.

**Results**: ``<out>/results.csv``, one row per run (``run_id, digest, run, grid_index, draw,
seed``, the varied parameters, ``status, error``, the metrics, ``sim_s`` (the stepping loop),
``run_s`` (everything of the run on the worker), ``worker``, ``session`` (which extraction of
the FMUs ran it)), appended and flushed as each batch finishes, in completion order.
``<out>/study.json`` records the study, the FMU digests and the last session.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
import tomllib
import uuid
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
from distributed import WorkerPlugin

from .errors import HarnessError, ScenarioError
from .fmu import ModelInfo
from .metrics import PER_JOINT_KEYS, RUN_KEYS
from .paths import OUT_DIR, STUDY_DIR, canonical_role, display_path, fmu_paths
from .scenario import Experiment, ParamSet, Scenario, load_scenario, merge_overrides, resolve_scenario_path, split_key

RESULTS_FILE = "results.csv"
MANIFEST_FILE = "study.json"
DEFAULT_METRICS = ("rms_e_ss", "max_abs_e_ss", "tv_tau", "rms_tau")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "randint", "choice")
STATUS_OK = "ok"
STATUS_ERROR = "error"
STATUS_LOST = "lost"  # the task died (worker crash, package missing on the worker): retried on resume
_PLUGIN_PREFIX = "astsmc-sweep-fmus-"
#: Columns read back as text (a digest may look like a number).
TEXT_COLUMNS = frozenset({"run_id", "digest", "run", "status", "error", "worker", "session"})


class StudyError(HarnessError):
    """A study file is invalid, or a results folder holds another study's rows."""


# ----- study files ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Distribution:
    kind: str
    args: tuple  # (low, high) | (mean, std) | (values,)

    @classmethod
    def from_spec(cls, spec: Any, where: str) -> "Distribution":
        if not isinstance(spec, Mapping) or "dist" not in spec:
            raise StudyError(f"{where}: expected a table {{dist = ..., ...}} (one of {', '.join(DISTRIBUTIONS)})")
        kind = str(spec["dist"]).lower()
        need = {"uniform": ("low", "high"), "loguniform": ("low", "high"), "normal": ("mean", "std"),
                "randint": ("low", "high"), "choice": ("values",)}
        if kind not in need:
            raise StudyError(f"{where}: unknown dist {kind!r} (one of {', '.join(DISTRIBUTIONS)})")
        unknown = set(spec) - {"dist", *need[kind]}
        missing = [k for k in need[kind] if k not in spec]
        if unknown or missing:
            raise StudyError(f"{where}: dist {kind} takes {', '.join(need[kind])}"
                             + (f"; unknown {sorted(unknown)}" if unknown else "")
                             + (f"; missing {missing}" if missing else ""))
        if kind == "choice":
            values = list(spec["values"])
            if not values:
                raise StudyError(f"{where}: choice needs at least one value")
            return cls(kind, (tuple(values),))
        a, b = (float(spec[k]) for k in need[kind])
        if kind in ("uniform", "loguniform", "randint") and not a <= b:
            raise StudyError(f"{where}: low ({a}) must not exceed high ({b})")
        if kind == "loguniform" and not a > 0:
            raise StudyError(f"{where}: loguniform needs low > 0")
        if kind == "normal" and not b >= 0:
            raise StudyError(f"{where}: std must be >= 0")
        if kind == "randint" and not (a.is_integer() and b.is_integer()):
            raise StudyError(f"{where}: randint bounds must be integers")
        return cls(kind, (a, b))

    def sample(self, rng: np.random.Generator) -> Any:
        if self.kind == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(self.args[0]), math.log(self.args[1]))))
        if self.kind == "normal":
            return float(rng.normal(self.args[0], self.args[1]))
        if self.kind == "randint":
            return int(rng.integers(int(self.args[0]), int(self.args[1]), endpoint=True))
        values = self.args[0]
        return values[int(rng.integers(0, len(values)))]

    def describe(self) -> str:
        if self.kind == "choice":
            return f"choice of {list(self.args[0])}"
        if self.kind == "normal":
            return f"normal(mean {self.args[0]:g}, std {self.args[1]:g})"
        return f"{self.kind}[{self.args[0]:g}, {self.args[1]:g}]"


@dataclass
class StudyRun:
    """One run done at every point of the study (usually one controller)."""

    name: str
    label: str
    base_run: str | None = None  # run of the scenario it starts from
    set: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class RunPoint:
    """One run of the study: what a worker needs, and the row's identity."""

    index: int
    run_id: str
    digest: str
    run: str
    grid_index: int | None
    draw: int | None
    seed: int | None
    values: dict  # varied parameter -> value (grid and draws)
    parameters: dict  # the merged ParamSet
    experiment: Experiment


@dataclass
class Study:
    name: str
    title: str
    description: str
    path: Path | None
    scenario: Scenario
    experiment: Experiment
    runs: list[StudyRun]
    set: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list] = field(default_factory=dict)
    draws: int | None = None
    seed: int = 0
    seed_parameter: str | None = None
    distributions: dict[str, Distribution] = field(default_factory=dict)
    metrics: list[str] = field(default_factory=lambda: list(DEFAULT_METRICS))
    batch_size: int | None = None
    figures: list[dict] = field(default_factory=list)
    tables: list[dict] = field(default_factory=list)
    #: What was reduced relative to the study file (``--stop``, ``--draws``), for the record.
    reductions: dict[str, Any] = field(default_factory=dict)

    # -- shape -------------------------------------------------------------------------------

    @property
    def varied(self) -> list[str]:
        """Columns of the varied parameters: grid keys, then drawn keys."""
        return list(self.grid) + [k for k in self.distributions if k not in self.grid]

    def grid_points(self) -> list[dict[str, Any]]:
        if not self.grid:
            return [{}]
        keys = list(self.grid)
        return [dict(zip(keys, combo)) for combo in itertools.product(*(self.grid[k] for k in keys))]

    @property
    def n_draws(self) -> int:
        return self.draws if self.draws is not None else 1

    @property
    def n_runs(self) -> int:
        return len(self.grid_points()) * self.n_draws * len(self.runs)

    # -- draws -------------------------------------------------------------------------------

    def draw_values(self, draw: int) -> tuple[dict[str, Any], int]:
        """The drawn values of draw ``draw`` and its seed; independent of everything else."""
        values = {}
        for key, dist in self.distributions.items():
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(draw, _key_code(key))))
            values[key] = dist.sample(rng)
        seq = np.random.SeedSequence(self.seed, spawn_key=(draw, _key_code("seed")))
        seed = int(seq.generate_state(1)[0] & 0x7FFFFFFF)  # an FMI Integer (int32)
        return values, seed

    # -- the runs ------------------------------------------------------------------------------

    def points(self) -> list[RunPoint]:
        """Every run of the study, in study order: grid point, then draw, then run."""
        out: list[RunPoint] = []
        grid = self.grid_points()
        mc = self.draws is not None
        base_cache: dict[str, ParamSet] = {}
        for gi, gvals in enumerate(grid):
            for d in range(self.n_draws):
                dvals, seed = self.draw_values(d) if mc else ({}, None)
                values = {**dvals, **gvals}
                for spec in self.runs:
                    if spec.name not in base_cache:
                        params = self.scenario.run_parameters(spec.base_run) if spec.base_run else \
                            self.scenario.run_parameters(None)
                        merge_overrides(params, self.set, f"study {self.name} [set]")
                        merge_overrides(params, spec.set, f"study {self.name} run {spec.name}")
                        base_cache[spec.name] = params
                    params = json.loads(json.dumps(base_cache[spec.name]))  # a deep copy of plain data
                    merge_overrides(params, values, f"study {self.name}")
                    if mc and self.seed_parameter:
                        merge_overrides(params, {self.seed_parameter: seed}, f"study {self.name} seed")
                    parts = [spec.name]
                    if self.grid:
                        parts.append(f"g{gi:05d}")
                    if mc:
                        parts.append(f"d{d:05d}")
                    out.append(RunPoint(
                        index=len(out), run_id="/".join(parts), digest=run_digest(self.experiment, params),
                        run=spec.name, grid_index=gi if self.grid else None, draw=d if mc else None, seed=seed,
                        values=values, parameters=params, experiment=self.experiment,
                    ))
        return out

    def metric_columns(self, n_joints: int) -> list[str]:
        cols = []
        for key in self.metrics:
            if key in PER_JOINT_KEYS:
                cols += [f"{key}[{j}]" for j in range(1, n_joints + 1)]
            else:
                cols.append(key)
        return cols

    def columns(self, n_joints: int) -> list[str]:
        return (["run_id", "digest", "run", "grid_index", "draw", "seed"] + self.varied + ["status", "error"]
                + self.metric_columns(n_joints) + ["sim_s", "run_s", "worker", "session"])

    def validate(self, infos: Mapping[str, ModelInfo]) -> None:
        """Every parameter name exists on its FMU and every metric is known (fail before running)."""
        keys = list(self.set) + list(self.grid) + list(self.distributions)
        keys += [k for r in self.runs for k in r.set]
        if self.seed_parameter:
            keys.append(self.seed_parameter)
        for key in keys:
            role, name = split_key(key, f"study {self.name}")
            info = infos[role]
            if name not in info.variables and f"{name}[1]" not in info.variables:
                info.variable(name)  # raises with a suggestion
        if self.seed_parameter:
            role, name = split_key(self.seed_parameter)
            if infos[role].variable(name).type != "Integer":
                raise StudyError(f"study {self.name}: seed_parameter {self.seed_parameter} must be an Integer parameter")
        # The loop of every run must be closed: resolve one point per run (the grid and the draws
        # set the same names at every point) and check the wiring, as each run would.
        from .system import check_wiring

        seen: set[str] = set()
        for p in self.points():
            if p.run in seen:
                continue
            seen.add(p.run)
            resolved = {role: infos[role].resolve(table) for role, table in p.parameters.items()}
            try:
                check_wiring(infos, resolved)
            except ScenarioError as exc:
                raise StudyError(f"study {self.name}, run {p.run}: {exc}") from None
        finals = {n for n in infos["Controller"].names("output", types=("Integer", "Enumeration", "Boolean"))}
        for role in ("Trajectory", "Plant"):
            finals |= {f"{role}.{n}" for n in infos[role].names("output", types=("Integer", "Enumeration", "Boolean"))}
        for key in self.metrics:
            if key not in PER_JOINT_KEYS and key not in RUN_KEYS and key not in finals:
                raise StudyError(f"study {self.name}: unknown metric {key!r}; known: per joint {', '.join(PER_JOINT_KEYS)}; "
                                 f"per run {', '.join(RUN_KEYS)}; final outputs {', '.join(sorted(finals))}")


def _key_code(key: str) -> int:
    """A stable integer for a parameter name (Python's hash() is salted per process)."""
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:4], "little")


def run_digest(exp: Experiment, params: Mapping) -> str:
    data = {"experiment": asdict(exp), "parameters": params}
    text = json.dumps(data, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


_STUDY_KEYS = {"study", "experiment", "set", "grid", "montecarlo", "output", "figures", "tables"}


def resolve_study_path(source: str | Path) -> Path:
    p = Path(source)
    if p.suffix == ".toml" and p.is_file():
        return p.resolve()
    for c in sorted(STUDY_DIR.glob("*.toml")):
        if c.stem == str(source):
            return c
    known = ", ".join(c.stem for c in sorted(STUDY_DIR.glob("*.toml"))) or "(none)"
    raise StudyError(f"no study {str(source)!r}; built-in: {known} (or give a .toml path)")


def load_study(source: str | Path, stop: float | None = None, draws: int | None = None) -> Study:
    """Load a study file (path or name in ``astsmc_harness/studies/``); ``stop``/``draws`` reduce it (recorded)."""
    path = resolve_study_path(source)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{path}: invalid TOML: {exc}") from None
    return study_from_dict(data, path, stop=stop, draws=draws)


def _scenario_for(ref: str, base: Path | None) -> Scenario:
    if base is not None and ref.endswith(".toml"):
        candidate = (base.parent / ref)
        if candidate.is_file():
            return load_scenario(candidate)
    return load_scenario(resolve_scenario_path(ref))


def _check_keys(table: Mapping, where: str) -> dict[str, Any]:
    out = {}
    for key, value in table.items():
        split_key(key, where)
        out[key] = value
    return out


def study_from_dict(data: Mapping[str, Any], path: Path | None = None, stop: float | None = None,
                    draws: int | None = None) -> Study:
    where = str(path) if path else "study"
    unknown = set(data) - _STUDY_KEYS
    if unknown:
        raise StudyError(f"{where}: unknown top-level tables {sorted(unknown)}")
    head = dict(data.get("study", {}))
    unknown = set(head) - {"name", "title", "description", "scenario", "runs"}
    if unknown:
        raise StudyError(f"{where} [study]: unknown keys {sorted(unknown)}")
    if "scenario" not in head:
        raise StudyError(f"{where} [study]: needs a scenario")
    sc = _scenario_for(str(head["scenario"]), path)
    if sc.kind != "closed_loop":
        raise StudyError(f"{where}: scenario {sc.id} is not a closed-loop scenario")
    name = str(head.get("name") or (path.stem if path else "study"))

    runs: list[StudyRun] = []
    for i, r in enumerate(head.get("runs") or [x.name for x in sc.runs]):
        if isinstance(r, str):
            spec = sc.run(r)
            runs.append(StudyRun(spec.name, spec.label, spec.name, {}))
            continue
        if not isinstance(r, Mapping) or "name" not in r:
            raise StudyError(f"{where} [study] runs #{i + 1}: a scenario run name or a table with a name")
        unknown = set(r) - {"name", "label", "run", "set"}
        if unknown:
            raise StudyError(f"{where} run {r['name']}: unknown keys {sorted(unknown)}")
        base = sc.run(r["run"]).name if r.get("run") else None
        runs.append(StudyRun(str(r["name"]), str(r.get("label", r["name"])), base,
                             _check_keys(r.get("set", {}), f"{where} run {r['name']}")))
    names = [r.name for r in runs]
    if len(set(names)) != len(names):
        raise StudyError(f"{where}: duplicate run names in {names}")
    for n in names:
        if "/" in n or "," in n:
            raise StudyError(f"{where}: run name {n!r} may not contain '/' or ','")

    exp_over = dict(data.get("experiment", {}))
    unknown = set(exp_over) - {"start", "stop", "step", "master", "t_ss"}
    if unknown:
        raise StudyError(f"{where} [experiment]: unknown keys {sorted(unknown)}")
    exp = sc.experiment.replace(**exp_over)
    reductions: dict[str, Any] = {}
    if stop is not None and stop != exp.stop:
        reductions["stop"] = {"study": exp.stop, "used": stop}
        exp = exp.replace(stop=stop, t_ss=min(exp.t_ss, 0.5 * stop))

    grid = {}
    for key, values in _check_keys(data.get("grid", {}), f"{where} [grid]").items():
        if not isinstance(values, list) or not values:
            raise StudyError(f"{where} [grid] {key}: expected a non-empty list of values")
        grid[key] = list(values)

    mc = dict(data.get("montecarlo", {}))
    n_draws = None
    seed = 0
    seed_parameter = None
    dists: dict[str, Distribution] = {}
    if mc:
        unknown = set(mc) - {"draws", "seed", "seed_parameter", "parameters"}
        if unknown:
            raise StudyError(f"{where} [montecarlo]: unknown keys {sorted(unknown)}")
        n_draws = mc.get("draws")
        if not isinstance(n_draws, int) or n_draws < 1:
            raise StudyError(f"{where} [montecarlo]: draws must be a positive integer")
        seed = mc.get("seed", 0)
        if not isinstance(seed, int) or seed < 0:
            raise StudyError(f"{where} [montecarlo]: seed must be a non-negative integer")
        seed_parameter = mc.get("seed_parameter")
        if seed_parameter is not None:
            split_key(seed_parameter, f"{where} [montecarlo] seed_parameter")
        for key, spec in _check_keys(mc.get("parameters", {}), f"{where} [montecarlo.parameters]").items():
            if key in grid:
                raise StudyError(f"{where}: {key} is both on the grid and drawn")
            dists[key] = Distribution.from_spec(spec, f"{where} [montecarlo.parameters] {key}")
        if draws is not None and draws != n_draws:
            reductions["draws"] = {"study": n_draws, "used": draws}
            n_draws = draws
    elif draws is not None:
        raise StudyError(f"{where}: --draws given but the study has no [montecarlo]")

    out = dict(data.get("output", {}))
    unknown = set(out) - {"metrics", "batch_size"}
    if unknown:
        raise StudyError(f"{where} [output]: unknown keys {sorted(unknown)}")
    metrics = list(out.get("metrics", DEFAULT_METRICS))
    if not metrics or not all(isinstance(m, str) for m in metrics):
        raise StudyError(f"{where} [output]: metrics must be a non-empty list of names")
    batch = out.get("batch_size")
    if batch is not None and (not isinstance(batch, int) or batch < 1):
        raise StudyError(f"{where} [output]: batch_size must be a positive integer")

    study = Study(
        name=name, title=str(head.get("title", name)), description=str(head.get("description", "")).strip(),
        path=path, scenario=sc, experiment=exp, runs=runs, set=_check_keys(data.get("set", {}), f"{where} [set]"),
        grid=grid, draws=n_draws, seed=seed, seed_parameter=seed_parameter, distributions=dists, metrics=metrics,
        batch_size=batch, figures=list(data.get("figures", [])), tables=list(data.get("tables", [])),
        reductions=reductions,
    )
    problems = summary_spec_problems(study)
    if problems:
        raise StudyError(f"{where}: the summary's figures and tables are invalid:\n  " + "\n  ".join(problems))
    return study


#: The keys of each ``[[figures]]`` / ``[[tables]]`` kind (see :mod:`astsmc_harness.sweep_report`):
#: required, optional. Every spec may also have ``title``; figures a ``file``.
FIGURE_KINDS = {
    "heatmap": (("x", "y"), ("metrics", "agg")),
    "histogram": ((), ("metrics", "by")),
    "scatter": (("x", "y"), ("color",)),
}
TABLE_KINDS = {
    "by": (("column",), ("metrics",)),
    "top": ((), ("metric", "n", "metrics")),
    "wins": ((), ("metrics", "among")),
    "same": (("a", "b"), ("metrics",)),
    "reference": (("where",), ("metrics",)),
    "sensitivity": ((), ("metrics", "parameters", "runs")),
}
AGGREGATES = ("median", "mean", "min", "max")
#: Columns of every results row a figure or table may name (besides parameters and metrics).
ROW_COLUMNS = ("run", "grid_index", "draw", "seed", "status", "sim_s", "run_s")


def summary_spec_problems(study: "Study") -> list[str]:
    """What is wrong with the study's ``[[figures]]`` and ``[[tables]]`` (empty: all good).

    Checked when the study is loaded, so that a bad figure stops the sweep before its first
    run, not after the last."""
    problems: list[str] = []
    runs = [r.name for r in study.runs]
    kept = set(study.metrics)

    def is_metric(key: str) -> bool:
        base, _, rest = key.partition("[")
        if key in kept:
            return True
        return bool(rest) and base in kept and base in PER_JOINT_KEYS and rest[:-1].isdigit() and rest.endswith("]")

    def column_ok(key: Any) -> bool:
        return isinstance(key, str) and (key in ROW_COLUMNS or key in study.varied or is_metric(key))

    known_columns = f"run, draw, seed, the varied parameters ({', '.join(study.varied) or 'none'}), the kept metrics " \
                    f"({', '.join(study.metrics)})"
    files: dict[str, str] = {}
    for section, kinds in (("figures", FIGURE_KINDS), ("tables", TABLE_KINDS)):
        specs = study.figures if section == "figures" else study.tables
        for i, spec in enumerate(specs, start=1):
            where = f"[[{section}]] #{i}"
            if not isinstance(spec, Mapping):
                problems.append(f"{where}: expected a table")
                continue
            kind = spec.get("kind")
            if kind not in kinds:
                problems.append(f"{where}: kind must be one of {', '.join(kinds)} (got {kind!r})")
                continue
            where = f"[[{section}]] #{i} ({kind})"
            need, optional = kinds[kind]
            allowed = {"kind", "title", *need, *optional} | ({"file"} if section == "figures" else set())
            missing = [k for k in need if k not in spec]
            if missing:
                problems.append(f"{where}: needs {', '.join(missing)}")
            unknown = sorted(set(spec) - allowed)
            if unknown:
                problems.append(f"{where}: unknown keys {unknown} (it takes {', '.join(sorted(allowed - {'kind'}))})")
            for key in ("x", "y", "by", "color", "column"):
                if key in spec and not column_ok(spec[key]):
                    problems.append(f"{where}: {key} = {spec[key]!r} is not a column of the results; known: {known_columns}")
            if kind == "heatmap":
                for key in ("x", "y"):
                    if key in spec and spec[key] not in study.grid:
                        problems.append(f"{where}: {key} = {spec[key]!r} must be a grid parameter "
                                        f"({', '.join(study.grid) or 'the study has no [grid]'})")
                if spec.get("agg", "median") not in AGGREGATES:
                    problems.append(f"{where}: agg must be one of {', '.join(AGGREGATES)} (got {spec.get('agg')!r})")
            metrics = spec.get("metrics", [])
            if not isinstance(metrics, list) or not metrics and "metrics" in spec:
                problems.append(f"{where}: metrics must be a non-empty list")
                metrics = []
            for m in list(metrics) + ([spec["metric"]] if "metric" in spec else []):
                if not isinstance(m, str) or not is_metric(m):
                    problems.append(f"{where}: metric {m!r} is not kept by the study ([output] metrics: "
                                    f"{', '.join(study.metrics)})")
            if "metrics" not in spec and section == "figures" and kind != "scatter":
                defaults = ["rms_e_ss"] if kind == "heatmap" else ["rms_e_ss", "tv_tau"]
                for m in defaults:
                    if not is_metric(m):
                        problems.append(f"{where}: without metrics it plots {', '.join(defaults)}, but the study does "
                                        f"not keep {m}; give metrics")
            if "n" in spec and (not isinstance(spec["n"], int) or isinstance(spec["n"], bool) or spec["n"] < 1):
                problems.append(f"{where}: n must be a positive integer")
            for key in ("among", "runs"):
                for r in spec.get(key, []) if isinstance(spec.get(key, []), list) else [spec.get(key)]:
                    if r not in runs:
                        problems.append(f"{where}: {key} names {r!r}, not a run of the study ({', '.join(runs)})")
            for key in ("a", "b"):
                if key in spec and spec[key] not in runs:
                    problems.append(f"{where}: {key} = {spec[key]!r} is not a run of the study ({', '.join(runs)})")
            if "where" in spec:
                if not isinstance(spec["where"], Mapping) or not spec["where"]:
                    problems.append(f"{where}: where must be a table {{column = value}}")
                else:
                    for col in spec["where"]:
                        if not column_ok(col):
                            problems.append(f"{where}: where names {col!r}, not a column; known: {known_columns}")
            for p_ in spec.get("parameters", []) if isinstance(spec.get("parameters", []), list) else ["?"]:
                if p_ not in study.varied:
                    problems.append(f"{where}: parameter {p_!r} is not varied by the study ({', '.join(study.varied)})")
            if section == "figures":
                fname = str(spec.get("file", f"{kind}.png"))
                if not fname.endswith(".png") or "/" in fname or "\\" in fname:
                    problems.append(f"{where}: file {fname!r} must be a .png name without a folder")
                elif fname in files:
                    problems.append(f"{where}: file {fname} is also written by {files[fname]}; give each figure its file")
                files.setdefault(fname, where)
    return problems


def list_studies() -> list[Path]:
    return sorted(STUDY_DIR.glob("*.toml"))


# ----- running batches (in a worker process, or here) ------------------------------------------


def _task(p: RunPoint, metric_keys: Sequence[str], connect: Mapping | None = None) -> dict:
    """What a worker gets for one run (plain data and an Experiment)."""
    return {"run_id": p.run_id, "parameters": p.parameters, "experiment": p.experiment, "metrics": list(metric_keys),
            "connect": connect or {}}


def _one_line(text: str) -> str:
    return " | ".join(line.strip() for line in str(text).splitlines() if line.strip())


class BatchRunner:
    """Runs tasks on one :class:`ClosedLoop`, made once and reused (``fmi2Reset``) between runs.

    After a run that failed in an FMU (or otherwise unexpectedly), the loop is closed and the
    next run makes a fresh one: a failure never leaks into the following runs. ``sessions``
    counts the loops made (extractions of the FMUs)."""

    def __init__(self, fmus: Mapping[str, str | Path], worker: str = "local"):
        self.fmus = {canonical_role(r): Path(p) for r, p in fmus.items()}
        self.worker = worker
        self._loop = None
        self.sessions = 0
        self.runs = 0

    def _get_loop(self, connect: Mapping | None = None):
        if self._loop is not None and self._loop.renames != (connect or {}):
            self.close()  # another study's [connect]: another view of the FMUs
        if self._loop is None:
            from .system import ClosedLoop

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
            row.update(status=STATUS_ERROR, error=_one_line(f"{type(exc).__name__}: {exc}"))
        except Exception as exc:  # noqa: BLE001 - recorded in the row, never dropped
            row.update(status=STATUS_ERROR, error=_one_line(f"{type(exc).__name__}: {exc}"))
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


class SweepFmus(WorkerPlugin):
    """Ships the FMUs to each worker (no shared file system needed) and keeps one
    :class:`BatchRunner` per worker thread; closes them and deletes the files on teardown."""

    idempotent = True  # registering the same FMUs again (a second study) keeps the loops

    def __init__(self, name: str, blobs: Mapping[str, tuple[str, bytes]]):
        self.name = name
        self.blobs = dict(blobs)
        self.dir: Path | None = None
        self.paths: dict[str, Path] = {}
        self._runners: dict[int, BatchRunner] = {}
        self._lock = threading.Lock()
        self.worker_name = "?"

    def setup(self, worker) -> None:
        base = getattr(worker, "local_directory", None) or tempfile.gettempdir()
        self.dir = Path(tempfile.mkdtemp(prefix="astsmc_fmus_", dir=base))
        for role, (fname, data) in self.blobs.items():
            (self.dir / fname).write_bytes(data)
            self.paths[role] = self.dir / fname
        self.blobs = {}
        self.worker_name = str(worker.name)

    def runner(self) -> BatchRunner:
        key = threading.get_ident()  # FMU instances are not shared between threads
        with self._lock:
            if key not in self._runners:
                self._runners[key] = BatchRunner(self.paths, worker=self.worker_name)
            return self._runners[key]

    def teardown(self, worker) -> None:
        for r in self._runners.values():
            r.close()
        self._runners = {}
        if self.dir is not None:
            shutil.rmtree(self.dir, ignore_errors=True)
            self.dir = None

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_lock", None)
        state["_runners"] = {}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()


def run_batch_on_worker(plugin_name: str, tasks: list[dict]) -> list[dict]:
    """The Dask task: run ``tasks`` on this worker's loop (see :class:`BatchRunner`)."""
    from distributed import get_worker

    worker = get_worker()
    plugin = worker.plugins.get(plugin_name)
    if plugin is None:
        raise RuntimeError(f"worker {worker.name}: plugin {plugin_name} is not registered")
    return plugin.runner().run(tasks)


# ----- results file -----------------------------------------------------------------------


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


# ----- progress ------------------------------------------------------------------------------


class SweepProgress:
    """Runs done out of the total, failures, rate (runs/s of this session) and ETA, on stderr.

    A redrawn line on a terminal; otherwise a line at most every ``interval`` s and at the end.
    ``ASTSMC_PROGRESS=0`` turns it off."""

    def __init__(self, label: str, total: int, done: int = 0, stream=None, enabled: bool | None = None,
                 interval: float = 10.0):
        self.label = label
        self.total = total
        self.done = done
        self.start_done = done
        self.failed = 0
        self.stream = stream if stream is not None else sys.stderr
        env = os.environ.get("ASTSMC_PROGRESS")
        self.enabled = (env not in ("0", "", "false", "no") if env is not None else True) if enabled is None else enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval = 0.2 if self.tty else interval
        self.t0 = time.perf_counter()
        self._last = -1e9 if self.tty else self.t0

    def rate(self) -> float:
        dt = time.perf_counter() - self.t0
        return (self.done - self.start_done) / dt if dt > 0 else 0.0

    def text(self) -> str:
        f = self.done / self.total if self.total else 1.0
        width = 24
        bar = "#" * int(round(f * width)) + "." * (width - int(round(f * width)))
        rate = self.rate()
        left = self.total - self.done
        eta = _duration(left / rate) if rate > 0 else "?"
        fail = f", {self.failed} failed" if self.failed else ""
        wall = time.perf_counter() - self.t0
        return (f"{self.label} [{bar}] {self.done}/{self.total} runs{fail}, {rate:.2f} runs/s, "
                f"{_duration(wall)} elapsed, ETA {eta}")

    def update(self, n: int, failed: int = 0) -> None:
        self.done += n
        self.failed += failed
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < self.interval:
            return
        self._last = now
        self._draw(final=False)

    def finish(self) -> None:
        if self.enabled:
            self._draw(final=True)

    def _draw(self, final: bool) -> None:
        if self.tty:
            self.stream.write("\r" + self.text() + ("\n" if final else ""))
        else:
            self.stream.write(self.text() + "\n")
        self.stream.flush()


def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else (f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s")


# ----- the driver ---------------------------------------------------------------------------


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


def _fmu_blobs(paths: Mapping[str, Path]) -> tuple[dict[str, tuple[str, bytes]], dict[str, str]]:
    blobs, digests = {}, {}
    for role, p in paths.items():
        data = Path(p).read_bytes()
        blobs[role] = (Path(p).name, data)
        digests[role] = hashlib.sha256(data).hexdigest()
    return blobs, digests


def _batches(items: Sequence, size: int) -> list[list]:
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def auto_batch_size(pending: int, workers: int) -> int:
    """About four tasks per worker (balance), at most 16 runs per task (results flow steadily)."""
    return max(1, min(16, math.ceil(pending / max(1, 4 * workers))))


def _done_ids(rows: list[dict], points: Mapping[str, RunPoint], retry_failed: bool, path: Path) -> set[str]:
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


def _row(p: RunPoint, result: Mapping) -> dict:
    row = {"run_id": p.run_id, "digest": p.digest, "run": p.run, "grid_index": p.grid_index, "draw": p.draw,
           "seed": p.seed}
    row.update(p.values)
    row.update(result)
    return row


def write_manifest(out_dir: Path, study: Study, fmu_digests: Mapping[str, str], summary: SweepSummary | None,
                   n_joints: int) -> Path:
    from .results import write_json

    data = {
        "study": study.name, "title": study.title,
        "file": display_path(study.path) if study.path else None,
        "file_sha256": hashlib.sha256(study.path.read_bytes()).hexdigest() if study.path else None,
        "scenario": study.scenario.id, "experiment": asdict(study.experiment), "reductions": study.reductions,
        "runs": [r.name for r in study.runs], "grid": study.grid,
        "montecarlo": None if study.draws is None else {
            "draws": study.draws, "seed": study.seed, "seed_parameter": study.seed_parameter,
            "parameters": {k: d.describe() for k, d in study.distributions.items()}},
        "n_runs": study.n_runs, "n_joints": n_joints, "metrics": study.metrics, "fmu_sha256": dict(fmu_digests),
    }
    path = out_dir / MANIFEST_FILE
    try:
        sessions = list(json.loads(path.read_text(encoding="utf-8")).get("sessions", []))
    except (OSError, ValueError):
        sessions = []
    if summary is not None and summary.ran:  # a session that only read the results is not one
        sessions.append({
            "mode": summary.mode, "workers": summary.workers, "batches": summary.batches, "ran": summary.ran,
            "skipped": summary.skipped, "failed": summary.failed, "wall_s": summary.wall_s,
            "runs_per_s": summary.rate, "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        })
    data["sessions"] = sessions
    return write_json(path, data)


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
) -> SweepSummary:
    """Run the runs of ``study`` that ``out_dir/results.csv`` lacks; return what was done.

    ``client``: an existing :class:`distributed.Client` (used as is, not closed); else
    ``scheduler`` (an address) to connect to; else a ``LocalCluster`` of ``workers`` processes
    with one thread each (default: the number of CPUs); ``serial=True`` runs here, without
    Dask. ``limit`` runs at most that many of the pending runs (tests of resuming)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = fmu_paths(fmu_dir)
    connect = study.scenario.connect
    infos = {role: ModelInfo(role, p, connect.get(role)) for role, p in paths.items()}
    study.validate(infos)
    n_joints = sum(1 for n in infos["Controller"].names("output") if n.startswith("tau["))
    points = study.points()
    by_id = {p.run_id: p for p in points}
    results_path = out_dir / RESULTS_FILE
    writer = ResultsFile(results_path, study.columns(n_joints))  # checks the header, drops a cut last line
    try:
        done = _done_ids(read_results(results_path), by_id, retry_failed, results_path)
    except BaseException:
        writer.close()
        raise
    pending = [p for p in points if p.run_id not in done]
    if limit is not None:
        pending = pending[:limit]
    blobs, digests = _fmu_blobs(paths)
    prog = SweepProgress(f"sweep {study.name}", len(points), done=len(done), enabled=progress)
    t0 = time.perf_counter()
    state = {"ran": 0, "failed": 0, "batches": 0}

    def record(batch_points: Sequence[RunPoint], results: Sequence[Mapping], task_done: bool = True) -> None:
        rows = [_row(p, r) for p, r in zip(batch_points, results)]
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
        write_manifest(out_dir, study, digests, None, n_joints)
        if pending:
            if serial:
                runner = BatchRunner(paths)
                try:
                    size = batch_size or study.batch_size or 8
                    for chunk in _batches(pending, size):
                        for i, p in enumerate(chunk):  # each run recorded as it ends: Ctrl-C loses none
                            record([p], [runner.run_one(_task(p, metric_keys, connect))], task_done=i == len(chunk) - 1)
                finally:
                    runner.close()
            else:
                mode, n_workers = _run_dask(pending, metric_keys, blobs, digests, record, client=client,
                                            scheduler=scheduler, workers=workers,
                                            batch_size=batch_size or study.batch_size, connect=connect)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        writer.close()
        if interrupted:
            prog.enabled = False  # no final progress line over the interruption's message
        prog.finish()
    summary = SweepSummary(study.name, out_dir, results_path, len(points), len(done), state["ran"], state["failed"],
                           time.perf_counter() - t0, n_workers, state["batches"], mode)
    if interrupted:
        _ignore_sigint()  # finish writing in peace
    try:
        write_manifest(out_dir, study, digests, summary, n_joints)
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


def _importable() -> str:
    """Run on the scheduler and the workers: is this package there? (Its own unpickling fails if not.)"""
    return str(Path(__file__).resolve().parent)


def _check_cluster_environment(client) -> None:
    """The scheduler (it unpickles the task graph) and every worker need this package importable."""
    hint = ("start the scheduler and each worker with this package importable and the venv's packages, e.g. "
            "`cd <repo> && PYTHONPATH=$PWD .venv/bin/dask scheduler` and "
            "`cd <repo> && PYTHONPATH=$PWD .venv/bin/dask worker tcp://HOST:PORT --nthreads 1` (docs/sweeps.md)")
    for where, call in (("scheduler", client.run_on_scheduler), ("workers", client.run)):
        try:
            call(_importable)
        except Exception as exc:  # noqa: BLE001 - turned into one clear message
            raise StudyError(f"the Dask {where} cannot import astsmc_harness "
                             f"({type(exc).__name__}: {_one_line(str(exc))[:200]}); {hint}") from None


def _run_dask(pending: Sequence[RunPoint], metric_keys, blobs, digests, record: Callable, client=None,
              scheduler: str | None = None, workers: int | None = None, batch_size: int | None = None,
              connect: Mapping | None = None):
    from distributed import Client, LocalCluster, as_completed

    own_cluster = own_client = None
    futures: dict = {}
    try:
        if client is None:
            if scheduler:
                client = own_client = Client(scheduler)
                mode = scheduler
            else:
                n = workers or os.cpu_count() or 1
                # The worker processes share the terminal's process group, so Ctrl-C reaches them
                # too; started with SIGINT ignored (inherited), they leave stopping to this
                # process, which closes the cluster, instead of each printing a traceback.
                main = threading.current_thread() is threading.main_thread()
                handler = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
                try:
                    own_cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                               dashboard_address=":0", silence_logs=40)
                finally:
                    if main:
                        signal.signal(signal.SIGINT, handler)
                client = own_client = Client(own_cluster)
                mode = f"local:{n}"
        else:
            mode = getattr(client.scheduler, "address", "client")
        n_workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
        if n_workers == 0:
            print("note: the scheduler has no workers yet; tasks wait until workers join", file=sys.stderr)
        n_workers = max(1, n_workers)
        if scheduler:
            _check_cluster_environment(client)
        plugin_name = _PLUGIN_PREFIX + hashlib.sha256("".join(sorted(digests.values())).encode()).hexdigest()[:12]
        plugin = SweepFmus(plugin_name, blobs)
        try:
            client.register_plugin(plugin, name=plugin_name)
        except Exception as exc:  # typically: the workers cannot import this package
            raise StudyError(
                f"the Dask workers could not load the FMUs ({type(exc).__name__}: {_one_line(str(exc))}); "
                "start each worker with this package importable and the venv's packages, e.g. "
                "`cd <repo> && PYTHONPATH=$PWD .venv/bin/dask worker tcp://HOST:PORT --nthreads 1` (docs/sweeps.md)"
            ) from None
        size = batch_size or auto_batch_size(len(pending), n_workers)
        token = uuid.uuid4().hex[:8]
        for i, chunk in enumerate(_batches(pending, size)):
            fut = client.submit(run_batch_on_worker, plugin_name, [_task(p, metric_keys, connect) for p in chunk],
                                key=f"astsmc-sweep-{token}-{i}", pure=False)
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
                        f2 = client.submit(run_batch_on_worker, plugin_name, [_task(p, metric_keys, connect)],
                                           key=f"astsmc-sweep-{token}-r{retried}", pure=False)
                        futures[f2] = [p]
                        ac.add(f2)
                    continue
                results = [{"run_id": chunk[0].run_id, "status": STATUS_LOST,
                            "error": _one_line(f"task failed: {type(exc).__name__}: {exc}")}]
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


# ----- command line (astsmc_harness/sweep_cli.py) ----------------------------------------------


def default_out_dir(study: Study) -> Path:
    suffix = ""
    if "stop" in study.reductions:
        suffix += f"-stop{study.reductions['stop']['used']:g}"
    return OUT_DIR / "sweeps" / (study.name + suffix)


def main(argv: list[str] | None = None) -> int:
    from .sweep_cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    sys.exit(main())
