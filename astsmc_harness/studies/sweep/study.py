"""Study files: parsing, validation, and the runs they declare (:class:`Study`, :func:`load_study`).

A *study file* (TOML, ``astsmc_harness/studies/builtin/*.toml``) is data: which scenario, which runs (controllers),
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
    ``metrics``: per-joint keys of :mod:`astsmc_harness.core.metrics` (one column per joint,
    ``rms_e_ss[1]``, ``rms_e_ss[2]``), per-run keys (``L_final``, ``L_peak``,
    ``tau_sq_total``) and non-Real outputs at the end of the run (``gain_condition_ok``);
    ``batch_size``: runs per Dask task (default: chosen from the number of runs and workers).
``[[figures]]``, ``[[tables]]``
    The summary (see :mod:`astsmc_harness.studies.sweep.figures` and :mod:`astsmc_harness.studies.sweep.summary`).
``[cluster]``
    Batch-job settings (cores, memory, walltime, queue, ...) for ``--cluster slurm|pbs``
    (see :mod:`astsmc_harness.studies.cluster`); ignored on a LocalCluster.

Precedence of values: scenario ``[parameters]`` < the scenario run's ``set`` < the study's
``[set]`` < the study run's ``set`` < grid and drawn values.

**Run ids** are deterministic: ``<run>/g<grid index>/d<draw index>`` (the parts a study has),
and every draw's values come from its own random stream (``numpy`` ``SeedSequence(seed,
spawn_key=(draw, parameter))``), so a draw does not depend on the number of draws or on the
other parameters: raising ``draws`` from 200 to 400 keeps the first 200 runs. Each row also
carries a ``digest`` of everything that determines the run (experiment and the full merged
parameter set); resuming into a folder whose rows have other digests for the same ids stops
with an error instead of mixing two studies.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...core.errors import HarnessError, ScenarioError
from ...core.fmu import ModelInfo
from ...core.metrics import PER_JOINT_KEYS, RUN_KEYS
from ...core.paths import STUDY_DIR
from ...core.scenario import (
    Experiment,
    ParamSet,
    Scenario,
    load_scenario,
    merge_overrides,
    read_toml,
    resolve_scenario_path,
    split_key,
)

DEFAULT_METRICS = ("rms_e_ss", "max_abs_e_ss", "tv_tau", "rms_tau")
DISTRIBUTIONS = ("uniform", "loguniform", "normal", "randint", "choice")


class StudyError(HarnessError):
    """A study file is invalid, or a results folder holds another study's rows."""


@dataclass(frozen=True)
class Distribution:
    kind: str
    args: tuple  # (low, high) | (mean, std) | (values,)

    @classmethod
    def from_spec(cls, spec: Any, where: str) -> Distribution:
        if not isinstance(spec, Mapping) or "dist" not in spec:
            raise StudyError(f"{where}: expected a table {{dist = ..., ...}} (one of {', '.join(DISTRIBUTIONS)})")
        kind = str(spec["dist"]).lower()
        need = {
            "uniform": ("low", "high"),
            "loguniform": ("low", "high"),
            "normal": ("mean", "std"),
            "randint": ("low", "high"),
            "choice": ("values",),
        }
        if kind not in need:
            raise StudyError(f"{where}: unknown dist {kind!r} (one of {', '.join(DISTRIBUTIONS)})")
        unknown = set(spec) - {"dist", *need[kind]}
        missing = [k for k in need[kind] if k not in spec]
        if unknown or missing:
            raise StudyError(
                f"{where}: dist {kind} takes {', '.join(need[kind])}"
                + (f"; unknown {sorted(unknown)}" if unknown else "")
                + (f"; missing {missing}" if missing else "")
            )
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
    #: ``[cluster]``: batch-job settings for ``--cluster slurm|pbs`` (:mod:`astsmc_harness.studies.cluster`).
    cluster: dict[str, Any] = field(default_factory=dict)

    # -- shape -------------------------------------------------------------------------------

    @property
    def varied(self) -> list[str]:
        """Columns of the varied parameters: grid keys, then drawn keys."""
        return list(self.grid) + [k for k in self.distributions if k not in self.grid]

    def grid_points(self) -> list[dict[str, Any]]:
        if not self.grid:
            return [{}]
        keys = list(self.grid)
        return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(self.grid[k] for k in keys))]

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
                        params = (
                            self.scenario.run_parameters(spec.base_run)
                            if spec.base_run
                            else self.scenario.run_parameters(None)
                        )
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
                    out.append(
                        RunPoint(
                            index=len(out),
                            run_id="/".join(parts),
                            digest=run_digest(self.experiment, params),
                            run=spec.name,
                            grid_index=gi if self.grid else None,
                            draw=d if mc else None,
                            seed=seed,
                            values=values,
                            parameters=params,
                            experiment=self.experiment,
                        )
                    )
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
        return (
            ["run_id", "digest", "run", "grid_index", "draw", "seed"]
            + self.varied
            + ["status", "error"]
            + self.metric_columns(n_joints)
            + ["sim_s", "run_s", "worker", "session"]
        )

    def parameter_keys(self) -> list[str]:
        """Every parameter the study sets, once each: fixed, varied, per run, the seed."""
        keys = list(self.set) + list(self.grid) + list(self.distributions)
        keys += [k for r in self.runs for k in r.set]
        if self.seed_parameter:
            keys.append(self.seed_parameter)
        return list(dict.fromkeys(keys))

    def units(self, infos: Mapping[str, ModelInfo]) -> dict[str, str]:
        """The unit of each parameter that has one (``{"Controller.r": "1/s"}``), from the FMUs'
        model descriptions: for the axes and lists of the summary."""
        out = {}
        for key in self.parameter_keys():
            role, name = split_key(key, f"study {self.name}")
            unit = infos[role].unit(name)
            if unit:
                out[key] = unit
        return out

    def validate(self, infos: Mapping[str, ModelInfo]) -> None:
        """Every parameter name exists on its FMU and every metric is known (fail before running)."""
        for key in self.parameter_keys():
            role, name = split_key(key, f"study {self.name}")
            info = infos[role]
            if name not in info.variables and f"{name}[1]" not in info.variables:
                info.variable(name)  # raises with a suggestion
        if self.seed_parameter:
            role, name = split_key(self.seed_parameter)
            if infos[role].variable(name).type != "Integer":
                raise StudyError(
                    f"study {self.name}: seed_parameter {self.seed_parameter} must be an Integer parameter"
                )
        # The loop of every run must be closed: resolve one point per run (the grid and the draws
        # set the same names at every point) and check the wiring, as each run would.
        from ...core.closed_loop import check_wiring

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
                raise StudyError(
                    f"study {self.name}: unknown metric {key!r}; known: per joint {', '.join(PER_JOINT_KEYS)}; "
                    f"per run {', '.join(RUN_KEYS)}; final outputs {', '.join(sorted(finals))}"
                )


def _key_code(key: str) -> int:
    """A stable integer for a parameter name (Python's hash() is salted per process)."""
    return int.from_bytes(hashlib.sha256(key.encode()).digest()[:4], "little")


def run_digest(exp: Experiment, params: Mapping) -> str:
    data = {"experiment": asdict(exp), "parameters": params}
    text = json.dumps(data, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


_STUDY_KEYS = {"study", "experiment", "set", "grid", "montecarlo", "output", "figures", "tables", "cluster"}
#: Tables of the ``tune`` and ``sensitivity`` commands (checked by them): a sweep of such a
#: file runs its runs over its draws with the scenario's gains.
_OTHER_COMMANDS_KEYS = {"tune", "validation", "sensitivity"}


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
    """Load a study file (path or name in ``astsmc_harness/studies/builtin/``); ``stop``/``draws``
    reduce it (recorded)."""
    path = resolve_study_path(source)
    data = read_toml(path, StudyError)
    return study_from_dict(data, path, stop=stop, draws=draws)


def _scenario_for(ref: str, base: Path | None) -> Scenario:
    if base is not None and ref.endswith(".toml"):
        candidate = base.parent / ref
        if candidate.is_file():
            return load_scenario(candidate)
    return load_scenario(resolve_scenario_path(ref))


def _check_keys(table: Mapping, where: str) -> dict[str, Any]:
    out = {}
    for key, value in table.items():
        split_key(key, where)
        out[key] = value
    return out


def study_from_dict(
    data: Mapping[str, Any], path: Path | None = None, stop: float | None = None, draws: int | None = None
) -> Study:
    where = str(path) if path else "study"
    unknown = set(data) - _STUDY_KEYS - _OTHER_COMMANDS_KEYS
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
        runs.append(
            StudyRun(
                str(r["name"]),
                str(r.get("label", r["name"])),
                base,
                _check_keys(r.get("set", {}), f"{where} run {r['name']}"),
            )
        )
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
        name=name,
        title=str(head.get("title", name)),
        description=str(head.get("description", "")).strip(),
        path=path,
        scenario=sc,
        experiment=exp,
        runs=runs,
        set=_check_keys(data.get("set", {}), f"{where} [set]"),
        grid=grid,
        draws=n_draws,
        seed=seed,
        seed_parameter=seed_parameter,
        distributions=dists,
        metrics=metrics,
        batch_size=batch,
        figures=list(data.get("figures", [])),
        tables=list(data.get("tables", [])),
        reductions=reductions,
        cluster=_cluster_spec(data.get("cluster"), where),
    )
    problems = summary_spec_problems(study)
    if problems:
        raise StudyError(f"{where}: the summary's figures and tables are invalid:\n  " + "\n  ".join(problems))
    return study


def _cluster_spec(spec: Any, where: str) -> dict[str, Any]:
    from ..cluster import ClusterError, check_spec

    try:
        return check_spec(spec, f"{where} [cluster]")
    except ClusterError as exc:
        raise StudyError(str(exc)) from None


#: The keys of each ``[[figures]]`` / ``[[tables]]`` kind (see :mod:`astsmc_harness.studies.sweep.figures`
#: and :mod:`astsmc_harness.studies.sweep.summary`): required, optional. Every spec may also have
#: ``title``; figures a ``file``.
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


def summary_spec_problems(study: Study) -> list[str]:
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

    known_columns = (
        f"run, draw, seed, the varied parameters ({', '.join(study.varied) or 'none'}), the kept metrics "
        f"({', '.join(study.metrics)})"
    )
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
                    problems.append(
                        f"{where}: {key} = {spec[key]!r} is not a column of the results; known: {known_columns}"
                    )
            if kind == "heatmap":
                for key in ("x", "y"):
                    if key in spec and spec[key] not in study.grid:
                        problems.append(
                            f"{where}: {key} = {spec[key]!r} must be a grid parameter "
                            f"({', '.join(study.grid) or 'the study has no [grid]'})"
                        )
                if spec.get("agg", "median") not in AGGREGATES:
                    problems.append(f"{where}: agg must be one of {', '.join(AGGREGATES)} (got {spec.get('agg')!r})")
            metrics = spec.get("metrics", [])
            if not isinstance(metrics, list) or not metrics and "metrics" in spec:
                problems.append(f"{where}: metrics must be a non-empty list")
                metrics = []
            for m in list(metrics) + ([spec["metric"]] if "metric" in spec else []):
                if not isinstance(m, str) or not is_metric(m):
                    problems.append(
                        f"{where}: metric {m!r} is not kept by the study ([output] metrics: {', '.join(study.metrics)})"
                    )
            if "metrics" not in spec and section == "figures" and kind != "scatter":
                defaults = ["rms_e_ss"] if kind == "heatmap" else ["rms_e_ss", "tv_tau"]
                for m in defaults:
                    if not is_metric(m):
                        problems.append(
                            f"{where}: without metrics it plots {', '.join(defaults)}, but the study does "
                            f"not keep {m}; give metrics"
                        )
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
                    problems.append(
                        f"{where}: file {fname} is also written by {files[fname]}; give each figure its file"
                    )
                files.setdefault(fname, where)
    return problems


def list_studies() -> list[Path]:
    return sorted(STUDY_DIR.glob("*.toml"))
