"""Gain tuning in co-simulation: Optuna over the FMUs, every trial a batch of sweep runs.

``python -m astsmc_harness tune <study> [--cluster local|slurm|pbs] [--scheduler ADDR] [--trials N]``

A *tune study* is a study file (:mod:`astsmc_harness.sweep.study`) with a ``[tune]`` table and an
optional ``[validation]`` table. The study's ``[montecarlo]`` draws are the *tuning draws*
(disturbance, noise seed, plant uncertainty): every trial runs the tuned controller once per
draw, and its cost is the aggregate over the draws, so that the gains are not tuned to one
noise sequence. The runs go through :func:`astsmc_harness.sweep.run_study`: the same study
checks, Dask workers with their FMU instances kept between runs (``fmi2Reset``), the same
``results.csv`` (in ``<out>/runs``) and resuming.

``[tune]``
    ``run``: the study run whose gains are tuned (default: the first); ``trials`` (default 40);
    ``parallel``: trials evaluated at once (default 2; with TPE the later ones of a batch see
    the earlier ones as running, Optuna's "constant liar"); ``seed`` (default 0);
    ``sampler``: ``"tpe"`` (default) or ``"random"``; ``startup_trials``: random trials before
    TPE models the cost (default 8); ``enqueue_defaults``: trial 0 is the run's own gains
    (default true, when they lie in the search box); ``gain_condition``: ``"constraint"``
    (default: Optuna's constraint, the best trial is the best one satisfying (11)) or
    ``"report"`` (recorded per trial, not enforced).
``[tune.parameters]``
    ``"Component.name" = {low, high, log = false}``: the search box (floats). A scalar for an
    array parameter sets every joint (``"Controller.k1"``); name an element
    (``"Controller.k1[2]"``) to tune a joint alone.
``[tune.cost]``
    ``J = e_ss * rms_e_ss + tv_tau * TV + sat_time * S`` per run, where
    ``e_ss = sqrt(Σ_j rms_e_ss[j]²)`` [rad] is the steady-state RMS of ‖e‖,
    ``TV = Σ_j tv_tau[j] / T`` [N·m/s] the chattering index per second of run, and
    ``S = Σ_j sat_time[j] / T`` [-] the share of the run in saturation (summed over joints);
    the keys are the weights (defaults ``rms_e_ss = 1``, ``tv_tau = 1e-6``, ``sat_time = 0.01``),
    ``aggregate`` over the draws: ``"mean"`` (default), ``"median"`` or ``"max"``.
``[validation]``
    ``draws`` (default 20) and ``seed`` (must differ from the tuning seed): held-out draws of
    the same distributions, on which the tuned gains, the run's default gains and every other
    run of ``[study] runs`` (e.g. CTC_PD) are compared.
``[cluster]``
    Batch-job settings for ``--cluster slurm|pbs`` (:mod:`astsmc_harness.cluster`).

**Storage and resuming**: trials are in Optuna's storage ``<out>/optuna.db`` (SQLite); the
runs of every trial in ``<out>/runs/results.csv``. Rerunning the same command resumes: finished
trials are kept, trials left running by an interrupted session are evaluated again (their
finished runs are read back, not rerun), then new trials are asked until ``trials`` are done.
Raising ``--trials`` continues a finished study. A study file changed since the first session
(search box, cost, seed, sampler, parallel, draws, stop, run) is refused for the same ``--out``.

**Reproducible**: each trial is sampled by a sampler seeded from ``(seed, trial number)``, and
a batch's trials are told in trial order, so the same study and seed give the same trials,
whether run in one session or resumed (at a batch boundary), serially or on any cluster.

**Outputs** (``--figures DIR``, default ``<out>/figures``): ``summary.md`` (best trial, its
gains, the held-out comparison), ``search.png`` (the search), ``trials.csv``, and the tuned
scenario ``<scenario>-tuned-<run>.toml`` (the base scenario file with the tuned values in its
``[parameters]``).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
import re
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .core import gain_condition as gc
from .core.progress import CountProgress
from .core.scenario import read_toml, split_key
from .sweep import STATUS_OK, Study, StudyError, StudyRun, read_results, resolve_study_path, run_study, study_from_dict

TUNE_KEYS = {
    "run",
    "trials",
    "parallel",
    "seed",
    "sampler",
    "startup_trials",
    "enqueue_defaults",
    "gain_condition",
    "parameters",
    "cost",
}
COST_KEYS = {"rms_e_ss", "tv_tau", "sat_time", "aggregate"}
DEFAULT_WEIGHTS = {"rms_e_ss": 1.0, "tv_tau": 1e-6, "sat_time": 0.01}
AGGREGATES = ("mean", "median", "max")
CONDITION_MODES = ("constraint", "report")
#: Metrics every tuning run keeps (the cost's terms and the FMU's own verdict on (11)).
COST_METRICS = ("rms_e_ss", "tv_tau", "sat_time")


@dataclass(frozen=True)
class SearchParam:
    key: str
    low: float
    high: float
    log: bool = False


#: How a cost combines its draws (``[tune.cost] aggregate``).
_COMBINE: dict[str, Callable[[np.ndarray], Any]] = {"mean": np.mean, "median": np.median, "max": np.max}


@dataclass(frozen=True)
class Cost:
    weights: dict
    aggregate: str = "mean"

    def terms(self, row: Mapping[str, Any], n_joints: int, duration: float) -> dict[str, float]:
        e = math.sqrt(sum(float(row[f"rms_e_ss[{j}]"]) ** 2 for j in range(1, n_joints + 1)))
        tv = sum(float(row[f"tv_tau[{j}]"]) for j in range(1, n_joints + 1)) / duration
        sat = sum(float(row[f"sat_time[{j}]"]) for j in range(1, n_joints + 1)) / duration
        return {"e_ss": e, "tv_per_s": tv, "sat_share": sat}

    def value(self, t: Mapping[str, float]) -> float:
        w = self.weights
        return w["rms_e_ss"] * t["e_ss"] + w["tv_tau"] * t["tv_per_s"] + w["sat_time"] * t["sat_share"]

    def combine(self, values: Sequence[float]) -> float:
        a = np.asarray(values, dtype=float)
        return float(_COMBINE[self.aggregate](a))

    def describe(self) -> str:
        w = self.weights
        return (
            f"J = {w['rms_e_ss']:g}·e_ss + {w['tv_tau']:g}·TV/T + {w['sat_time']:g}·t_sat/T per draw, "
            f"{self.aggregate} over the draws"
        )


@dataclass
class Validation:
    draws: int = 20
    seed: int = 1


class OnStudy:
    """What an analysis run on a study's draws (tuning, sensitivity) says of its study."""

    study: Study

    @property
    def name(self) -> str:
        return self.study.name

    @property
    def duration(self) -> float:
        """The length of each run [s]."""
        return self.study.experiment.stop - self.study.experiment.start


@dataclass
class TuneStudy(OnStudy):
    study: Study  # the base study: scenario, runs, [set], tuning draws
    run: StudyRun  # the tuned run
    parameters: list[SearchParam]
    cost: Cost
    trials: int = 40
    parallel: int = 2
    seed: int = 0
    sampler: str = "tpe"
    startup_trials: int = 8
    enqueue_defaults: bool = True
    gain_condition: str = "constraint"
    validation: Validation | None = field(default_factory=Validation)
    cluster: dict = field(default_factory=dict)
    #: The FMUs' start values (role -> name -> value, an array as a list) of the gains of (11)
    #: and of every tuned parameter: what a run uses where its scenario sets nothing (the robot
    #: scenarios leave the gains at the FMU's). Read by :func:`load_fmu_defaults`.
    fmu_defaults: dict = field(default_factory=dict)

    def spec_digest(self) -> str:
        """What fixes the trials' meaning: refused on resume when it changed."""
        pts = self.study.points()
        data = {
            "params": [dataclasses.asdict(p) for p in self.parameters],
            "cost": dataclasses.asdict(self.cost),
            "seed": self.seed,
            "sampler": self.sampler,
            "startup": self.startup_trials,
            "run": self.run.name,
            "enqueue": self.enqueue_defaults,
            "condition": self.gain_condition,
            "parallel": self.parallel,
            "digests": [p.digest for p in pts if p.run == self.run.name],
        }
        return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


# ----- loading ---------------------------------------------------------------------------------


def load_tune_study(
    source: str | Path,
    stop: float | None = None,
    draws: int | None = None,
    trials: int | None = None,
    run: str | None = None,
) -> TuneStudy:
    """A tune study file (path or name in ``astsmc_harness/studies/``); ``stop``/``draws`` reduce it (recorded)."""
    path = resolve_study_path(source)
    data = read_toml(path, StudyError)
    return tune_study_from_dict(data, path, stop=stop, draws=draws, trials=trials, run=run)


def _num(spec: Mapping, key: str, where: str, kind=float, minimum=None):
    v = spec[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (kind is int and not float(v).is_integer()):
        raise StudyError(f"{where}: {key} must be {'an integer' if kind is int else 'a number'}")
    v = kind(v)
    if minimum is not None and v < minimum:
        raise StudyError(f"{where}: {key} must be >= {minimum}")
    return v


def search_params(table: Mapping[str, Any] | None, where: str) -> list[SearchParam]:
    """The parameters of a ``{"Component.name" = {low, high, log}}`` table (``where`` names it)."""
    params = []
    for key, spec in (table or {}).items():
        split_key(key, where)
        w = f"{where} {key}"
        if not isinstance(spec, Mapping) or set(spec) - {"low", "high", "log"} or not {"low", "high"} <= set(spec):
            raise StudyError(f"{w}: expected {{low = ..., high = ..., log = false}}")
        low, high = _num(spec, "low", w), _num(spec, "high", w)
        log = bool(spec.get("log", False))
        if not low < high or (log and low <= 0):
            raise StudyError(f"{w}: needs low < high" + (" and low > 0 (log)" if log else ""))
        params.append(SearchParam(key, low, high, log))
    return params


def parse_cost(spec: Mapping[str, Any] | None, where: str) -> Cost:
    """A ``[tune.cost]`` table (weights ``rms_e_ss``, ``tv_tau``, ``sat_time``, ``aggregate``)."""
    cost_spec = dict(spec or {})
    unknown = set(cost_spec) - COST_KEYS
    if unknown:
        raise StudyError(f"{where}: unknown keys {sorted(unknown)} (known: {', '.join(sorted(COST_KEYS))})")
    weights = dict(DEFAULT_WEIGHTS)
    for k in DEFAULT_WEIGHTS:
        if k in cost_spec:
            weights[k] = _num(cost_spec, k, where, minimum=0.0)
    agg = cost_spec.get("aggregate", "mean")
    if agg not in AGGREGATES:
        raise StudyError(f"{where} aggregate: one of {', '.join(AGGREGATES)}")
    return Cost(weights, agg)


def tune_study_from_dict(
    data: Mapping[str, Any],
    path: Path | None = None,
    stop: float | None = None,
    draws: int | None = None,
    trials: int | None = None,
    run: str | None = None,
) -> TuneStudy:
    where = str(path) if path else "tune study"
    data = dict(data)
    tune = dict(data.pop("tune", None) or {})
    val = data.pop("validation", None)
    data.pop("sensitivity", None)  # the same file may also hold a sensitivity study
    if not tune:
        raise StudyError(f"{where}: no [tune] table (see astsmc_harness/tune.py)")
    unknown = set(tune) - TUNE_KEYS
    if unknown:
        raise StudyError(f"{where} [tune]: unknown keys {sorted(unknown)} (known: {', '.join(sorted(TUNE_KEYS))})")
    study = study_from_dict(data, path, stop=stop, draws=draws)
    for m in COST_METRICS:  # the cost needs them whatever [output] keeps
        if m not in study.metrics:
            study.metrics.append(m)
    if "gain_condition_ok" not in study.metrics:
        study.metrics.append("gain_condition_ok")
    names = [r.name for r in study.runs]
    run_name = run or tune.get("run") or names[0]
    if run_name not in names:
        raise StudyError(f"{where} [tune] run {run_name!r}: not a run of the study ({', '.join(names)})")
    tuned = study.runs[names.index(run_name)]

    params = search_params(tune.get("parameters"), f"{where} [tune.parameters]")
    if not params:
        raise StudyError(f"{where} [tune.parameters]: name at least one parameter to tune")
    grid_clash = [p.key for p in params if p.key in study.grid or p.key in study.distributions]
    if grid_clash:
        raise StudyError(f"{where}: {grid_clash} are tuned and also on the grid or drawn")

    ts = TuneStudy(study=study, run=tuned, parameters=params, cost=parse_cost(tune.get("cost"), f"{where} [tune.cost]"))
    for key, kind, minimum in (("trials", int, 1), ("parallel", int, 1), ("seed", int, 0), ("startup_trials", int, 0)):
        if key in tune:
            setattr(ts, key, _num(tune, key, f"{where} [tune]", kind, minimum))
    if trials is not None:
        ts.trials = trials
    ts.sampler = str(tune.get("sampler", "tpe"))
    if ts.sampler not in ("tpe", "random"):
        raise StudyError(f"{where} [tune] sampler: tpe or random")
    ts.enqueue_defaults = bool(tune.get("enqueue_defaults", True))
    ts.gain_condition = str(tune.get("gain_condition", "constraint"))
    if ts.gain_condition not in CONDITION_MODES:
        raise StudyError(f"{where} [tune] gain_condition: one of {', '.join(CONDITION_MODES)}")
    if val is not None:
        val = dict(val)
        unknown = set(val) - {"draws", "seed"}
        if unknown:
            raise StudyError(f"{where} [validation]: unknown keys {sorted(unknown)}")
        v = Validation()
        for key in ("draws", "seed"):
            if key in val:
                setattr(v, key, _num(val, key, f"{where} [validation]", int, 1 if key == "draws" else 0))
        if study.draws is not None and v.seed == study.seed:
            raise StudyError(f"{where} [validation] seed = {v.seed} is the tuning seed: held-out draws need their own")
        ts.validation = v
    elif study.draws is not None:
        ts.validation = Validation(seed=study.seed + 1)
    from .cluster import check_spec

    ts.cluster = check_spec(data.get("cluster"), f"{where} [cluster]")
    return ts


# ----- evaluating trials ---------------------------------------------------------------------


def trial_run(ts: TuneStudy, name: str, params: Mapping[str, Any], label: str | None = None) -> StudyRun:
    """The tuned run with ``params`` on top of its own ``set``."""
    return StudyRun(name, label or name, ts.run.base_run, {**ts.run.set, **params})


def sub_study(ts: TuneStudy, runs: Sequence[StudyRun], **changes) -> Study:
    """The base study with other runs (and e.g. other draws): what :func:`run_study` runs."""
    return dataclasses.replace(ts.study, runs=list(runs), figures=[], tables=[], **changes)


def _n_joints(rows: Sequence[Mapping]) -> int:
    return max(
        (int(m.group(1)) for r in rows[:1] for k in r if (m := re.fullmatch(r"rms_e_ss\[(\d+)\]", k))), default=0
    )


def run_costs(ts: TuneStudy, rows: Sequence[Mapping]) -> dict[str, dict[str, Any]]:
    """Per run name: the cost over its draws and its terms (``None`` cost when a draw failed)."""
    nj = _n_joints(rows)
    out: dict[str, dict[str, Any]] = {}
    # in draw order, not in the order the workers finished: the mean of floats depends on it
    for r in sorted(rows, key=lambda r: (str(r["run"]), -1 if r.get("draw") is None else int(r["draw"]))):
        d = out.setdefault(
            str(r["run"]), {"values": [], "terms": [], "failed": 0, "errors": [], "fmu_ok": [], "draws": []}
        )
        if r.get("status") != STATUS_OK:
            d["failed"] += 1
            d["errors"].append(str(r.get("error", ""))[:300])
            continue
        t = ts.cost.terms(r, nj, ts.duration)
        d["terms"].append(t)
        d["values"].append(ts.cost.value(t))
        d["draws"].append(r.get("draw"))
        d["fmu_ok"].append(r.get("gain_condition_ok"))
    for d in out.values():
        d["cost"] = ts.cost.combine(d["values"]) if d["values"] and not d["failed"] else None
        for k in ("e_ss", "tv_per_s", "sat_share"):
            d[k] = float(np.mean([t[k] for t in d["terms"]])) if d["terms"] else None
    return out


def load_fmu_defaults(ts: TuneStudy, fmu_dir: str | Path | None) -> dict:
    """Read (once) the FMUs' start values of the gains of (11) and of the tuned parameters into
    ``ts.fmu_defaults``: a scenario that does not set a gain runs with the FMU's (a robot FMU's
    k4 is 5, not Table 1's 1), and (11), the defaults' trial and the tuned scenario need it."""
    if ts.fmu_defaults:
        return ts.fmu_defaults
    from .core.fmu import ModelInfo
    from .core.paths import fmu_paths

    paths = fmu_paths(fmu_dir, ts.study.scenario.robot)
    wanted: dict[str, set[str]] = {"Controller": set(gc.GAINS)}
    for sp in ts.parameters:
        role, name = split_key(sp.key)
        wanted.setdefault(role, set()).add(name.partition("[")[0])
    out: dict[str, dict[str, Any]] = {}
    for role, names in wanted.items():
        info = ModelInfo(role, paths[role], ts.study.scenario.connect.get(role))
        for name in sorted(names):
            elems = [e for e, _ in info.expand(name, 0.0)] if _declared(info, name) else []
            starts = [info.variables[e].start for e in elems]
            if not elems or any(v is None for v in starts):
                continue
            vals = [info.convert(e, v) for e, v in zip(elems, starts, strict=True)]
            out.setdefault(role, {})[name] = vals if elems != [name] else vals[0]
    ts.fmu_defaults = out
    return out


def _declared(info, name: str) -> bool:
    return name in info.variables or f"{name}[1]" in info.variables


def with_fmu_defaults(ts: TuneStudy, role: str, table: Mapping[str, Any]) -> dict[str, Any]:
    """A run's parameter table of ``role`` over the FMU's start values (the scenario's win)."""
    return {**ts.fmu_defaults.get(role, {}), **table}


def _condition_of(ts: TuneStudy, study: Study, run_name: str) -> list[gc.JointCondition]:
    p = next(p for p in study.points() if p.run == run_name)
    return gc.condition(with_fmu_defaults(ts, "Controller", p.parameters.get("Controller", {})))


def evaluate(ts: TuneStudy, runs: Sequence[StudyRun], out_dir: Path, run_kw: Mapping[str, Any]) -> dict[str, dict]:
    """Run ``runs`` over the tuning draws (those already in ``out_dir/runs`` are read back)."""
    study = sub_study(ts, runs)
    s = run_study(study, out_dir / "runs", progress=False, **run_kw)
    names = {r.name for r in runs}
    rows = [r for r in read_results(s.results) if str(r["run"]) in names]
    costs = run_costs(ts, rows)
    for r in runs:
        d = costs.setdefault(r.name, {"cost": None, "failed": 0, "errors": ["no row"], "fmu_ok": []})
        joints = _condition_of(ts, study, r.name)
        d["condition_holds"] = gc.holds(joints)
        d["condition_margin"] = gc.margin(joints)
    return costs


# ----- the search -----------------------------------------------------------------------------


def _sampler(ts: TuneStudy, number: int):
    import optuna

    seed = int(np.random.SeedSequence(ts.seed, spawn_key=(number,)).generate_state(1)[0])
    if ts.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    constraints = _constraints if ts.gain_condition == "constraint" else None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # multivariate TPE's "experimental" note
        return optuna.samplers.TPESampler(
            seed=seed,
            n_startup_trials=ts.startup_trials,
            multivariate=True,
            constant_liar=True,
            constraints_func=constraints,
        )


def _constraints(trial) -> list[float]:
    """Optuna's constraint (feasible when <= 0): the worst joint's margin of (11)."""
    return [float(result_of(trial).get("condition_margin", math.inf))]


RESULT = "result"


def result_of(trial) -> dict:
    """What the tuner recorded for a trial: (11) (port and FMU), the cost's terms, failures."""
    return trial.user_attrs.get(RESULT) or {}


def _suggest(trial, p: SearchParam) -> float:
    return trial.suggest_float(p.key, p.low, p.high, log=p.log)


def default_params(ts: TuneStudy) -> dict[str, float] | None:
    """The tuned run's own values of the tuned parameters, if every one is a scalar in the box."""
    p = next(p for p in ts.study.points() if p.run == ts.run.name)
    out = {}
    for sp in ts.parameters:
        role, name = split_key(sp.key)
        base, _, idx = name.partition("[")
        table = with_fmu_defaults(ts, role, p.parameters.get(role, {}))
        v = table.get(name, table.get(base))
        if isinstance(v, list):
            v = v[int(idx[:-1]) - 1] if idx else (v[0] if len(set(map(float, v))) == 1 else None)
        if v is None or not sp.low <= float(v) <= sp.high:
            return None
        out[sp.key] = float(v)
    return out


@dataclass
class TuneSummary:
    name: str
    out_dir: Path
    trials: list  # FrozenTrial, in number order
    best: Any  # FrozenTrial or None
    best_feasible: bool
    ran_trials: int
    wall_s: float
    mode: str
    defaults: dict | None = None


def _open_study(ts: TuneStudy, out_dir: Path):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{(out_dir / 'optuna.db').resolve()}"
    study = optuna.create_study(storage=storage, study_name=ts.name, direction="minimize", load_if_exists=True)
    digest = ts.spec_digest()
    stored = study.user_attrs.get("spec_digest")
    if stored is None:
        study.set_user_attr("spec_digest", digest)
        study.set_user_attr("cost", ts.cost.describe())
        study.set_user_attr("run", ts.run.name)
    elif stored != digest:
        raise StudyError(
            f"{out_dir / 'optuna.db'}: its trials were made by another version of the study (search box, "
            "cost, seed, draws, stop or run changed); use another --out"
        )
    return study


def tune(
    ts: TuneStudy,
    out_dir: str | Path,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    fmu_dir: str | Path | None = None,
    progress: bool | None = None,
    cluster: str | None = None,
) -> TuneSummary:
    """Run the trials of ``ts`` that its storage lacks; return them all and the best."""
    import optuna
    from optuna.trial import TrialState

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    study = _open_study(ts, out_dir)
    load_fmu_defaults(ts, fmu_dir)
    defaults = default_params(ts)
    if ts.enqueue_defaults and defaults is not None and not study.trials:
        study.enqueue_trial(defaults)
    own = None
    serial_runner = None
    mode = "serial" if serial else (scheduler or cluster or "local")
    run_kw: dict[str, Any] = {"fmu_dir": fmu_dir}
    t0 = time.perf_counter()
    ran = 0

    def finished() -> list:
        return [t for t in study.get_trials(deepcopy=False) if t.state in (TrialState.COMPLETE, TrialState.FAIL)]

    prog = CountProgress(
        f"tune {ts.name}", ts.trials, done=min(len(finished()), ts.trials), enabled=progress, unit="trials"
    )
    try:
        while True:
            running = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.RUNNING]
            batch: list[tuple[Any, dict]] = []
            if running:  # left by an interrupted session: evaluate again (saved runs are read back)
                # Optuna has no public way back into a RUNNING trial: a Trial on its storage id
                # (FrozenTrial._trial_id, private) is how its own ask() makes one.
                batch = [(optuna.trial.Trial(study, t._trial_id), dict(t.params)) for t in running]
            else:
                left = ts.trials - len(finished())
                if left <= 0:
                    break
                for _ in range(min(ts.parallel, left)):
                    study.sampler = _sampler(ts, len(study.get_trials(deepcopy=False)))
                    trial = study.ask()
                    batch.append((trial, {p.key: _suggest(trial, p) for p in ts.parameters}))
            if serial:
                if serial_runner is None:  # one loop for every trial, as a Dask worker keeps its own
                    from .core.paths import fmu_paths
                    from .sweep import BatchRunner

                    serial_runner = BatchRunner(fmu_paths(fmu_dir, ts.study.scenario.robot))
                run_kw = {"fmu_dir": fmu_dir, "serial": True, "runner": serial_runner}
            elif client is not None:
                run_kw = {"fmu_dir": fmu_dir, "client": client}
            else:
                if own is None:  # one cluster for every trial: its workers keep their FMU instances
                    if scheduler:
                        from distributed import Client

                        own = (Client(scheduler), None)
                    else:
                        from .cluster import start

                        c, cl, mode = start(cluster, ts.cluster, workers)
                        own = (c, cl)
                run_kw = {"fmu_dir": fmu_dir, "client": own[0]}
            runs = [trial_run(ts, f"t{trial.number:05d}", params, f"trial {trial.number}") for trial, params in batch]
            costs = _evaluate_batch(ts, runs, out_dir, run_kw)
            for (trial, _), r in zip(batch, runs, strict=True):
                d = costs[r.name]
                fmu = [v for v in d.get("fmu_ok", []) if v is not None]
                result = {
                    "condition_margin": d["condition_margin"],
                    "condition_holds": d["condition_holds"],
                    "fmu_gain_condition_ok": bool(all(fmu)) if fmu else None,
                    "failed_draws": d["failed"],
                    **{k: d.get(k) for k in ("e_ss", "tv_per_s", "sat_share")},
                }
                if d["cost"] is None:
                    result["error"] = "; ".join(d.get("errors", []))[:500]
                trial.set_user_attr(RESULT, result)  # one write to the storage per trial
                # tell() runs the sampler's after_trial (the constraint is stored there): the same
                # sampler whether this trial was asked in this session or an interrupted one
                study.sampler = _sampler(ts, trial.number)
                if d["cost"] is None:
                    study.tell(trial, state=TrialState.FAIL)
                else:
                    study.tell(trial, d["cost"])
                ran += 1
            prog.update(len(batch), sum(1 for r in runs if costs[r.name]["cost"] is None))
    finally:
        prog.finish()
        if serial_runner is not None:
            serial_runner.close()
        if own is not None:
            own[0].close()
            if own[1] is not None:
                own[1].close()
    trials = sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
    best, feasible = best_trial(ts, trials)
    return TuneSummary(ts.name, out_dir, trials, best, feasible, ran, time.perf_counter() - t0, mode, defaults)


def _evaluate_batch(ts: TuneStudy, runs: Sequence[StudyRun], out_dir: Path, run_kw: Mapping[str, Any]) -> dict:
    return evaluate(ts, runs, out_dir, run_kw)


def best_trial(ts: TuneStudy, trials: Sequence) -> tuple[Any, bool]:
    """The best complete trial (in ``constraint`` mode: among those satisfying (11), if any);
    and whether it satisfies (11)."""
    from optuna.trial import TrialState

    done = [t for t in trials if t.state == TrialState.COMPLETE]
    if not done:
        return None, False
    pool = done
    if ts.gain_condition == "constraint":
        feasible = [t for t in done if result_of(t).get("condition_holds")]
        pool = feasible or done
    best = min(pool, key=lambda t: (t.value, t.number))
    return best, bool(result_of(best).get("condition_holds"))


# ----- held-out validation --------------------------------------------------------------------


TUNED = "tuned"


def validation_runs(ts: TuneStudy, best_params: Mapping[str, Any]) -> list[StudyRun]:
    """The tuned gains, then every run of the study (the tuned run itself with its defaults)."""
    return [trial_run(ts, f"{ts.run.name}-{TUNED}", best_params, f"{ts.run.label} (tuned)")] + list(ts.study.runs)


def validate(ts: TuneStudy, best_params: Mapping[str, Any], out_dir: Path, run_kw: Mapping[str, Any]) -> dict:
    """Held-out draws (``[validation]`` seed) for every validation run, and the tuning draws for
    the tuned and default gains; per run its cost (mean and spread), terms and metric medians."""
    runs = validation_runs(ts, best_params)
    load_fmu_defaults(ts, run_kw.get("fmu_dir"))
    v = ts.validation
    if v is None:
        raise StudyError(f"tune study {ts.name}: no [validation] table to validate with")
    held = sub_study(ts, runs, seed=v.seed, draws=v.draws)
    s = run_study(held, out_dir / "validation", progress=False, **run_kw)
    rows_h = read_results(s.results)
    ins = sub_study(ts, runs[:2])
    s2 = run_study(ins, out_dir / "validation-tuning-draws", progress=False, **run_kw)
    rows_i = read_results(s2.results)
    names = [r.name for r in runs]
    out = {
        "runs": names,
        "labels": {r.name: r.label for r in runs},
        "held_out": {},
        "tuning": {},
        "draws": v.draws,
        "seed": v.seed,
        "tuning_draws": ts.study.n_draws,
        "tuning_seed": ts.study.seed,
    }
    for key, rows in (("held_out", rows_h), ("tuning", rows_i)):
        rows = [r for r in rows if str(r["run"]) in names]
        costs = run_costs(ts, rows)
        for name, d in costs.items():
            by_draw = dict(zip(d["draws"], d["values"], strict=True))
            metric_rows = [r for r in rows if str(r["run"]) == name and r.get("status") == STATUS_OK]
            d["by_draw"] = by_draw
            d["p10"], d["p90"] = (
                (float(np.percentile(d["values"], 10)), float(np.percentile(d["values"], 90)))
                if d["values"]
                else (None, None)
            )
            d["mean"] = float(np.mean(d["values"])) if d["values"] else None
            d["metrics"] = {
                k: float(np.median([float(r[k]) for r in metric_rows]))
                for k in (metric_rows[0] if metric_rows else {})
                if "[" in k and _is_float(metric_rows[0][k])
            }
            ctrl = with_fmu_defaults(
                ts, "Controller", next(p for p in held.points() if p.run == name).parameters.get("Controller", {})
            )
            d["condition_holds"] = (
                gc.holds(gc.condition(ctrl)) if str(ctrl.get("controller", "")).startswith("ASTSMC") else None
            )  # (11) is a condition of ASTSMC/ASTSMCSC only
        out[key] = costs
    out["verdict"] = verdict(ts, out)
    return out


def _is_float(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def verdict(ts: TuneStudy, v: Mapping) -> dict[str, Any]:
    """Did tuning help on the held-out draws, and does it over-fit the tuning draws?"""
    tuned, default = f"{ts.run.name}-{TUNED}", ts.run.name
    h, i = v["held_out"], v["tuning"]
    need = [
        h.get(tuned, {}).get("mean"),
        h.get(default, {}).get("mean"),
        i.get(tuned, {}).get("mean"),
        i.get(default, {}).get("mean"),
    ]
    if any(x is None for x in need):
        return {"text": "not judged: a validation run failed (see the tables)", "overfit": None, "helped": None}
    ht, hd, it, id_ = need
    common = sorted(set(h[tuned]["by_draw"]) & set(h[default]["by_draw"]))
    wins = sum(1 for d in common if h[tuned]["by_draw"][d] < h[default]["by_draw"][d])
    gap_t = (ht - it) / it if it else math.inf
    gap_d = (hd - id_) / id_ if id_ else math.inf
    helped = ht < hd
    # Over-fit: the tuned gains lose on unseen draws much more of their advantage than the
    # defaults' own change between the two sets of draws explains.
    overfit = (not helped) or (gap_t - gap_d > 0.10 and gap_t > 0.10)
    text = (
        f"held-out mean cost {ht:.4g} (tuned) vs {hd:.4g} (defaults): tuned better in {wins} of {len(common)} "
        f"held-out draws; from tuning to held-out draws the mean cost changed by {100 * gap_t:+.1f} % (tuned) and "
        f"{100 * gap_d:+.1f} % (defaults). "
    )
    if not helped:
        text += "TUNING DID NOT HELP on held-out draws: the tuned gains are no better than the defaults there."
    elif overfit:
        text += (
            "TUNING OVER-FITS: the tuned gains are still better than the defaults on held-out draws, but lose "
            "more than 10 % of their cost on draws the tuning never saw, more than the defaults do."
        )
    else:
        text += "No sign of over-fitting: the advantage holds on draws the tuning never saw."
    return {
        "text": text,
        "overfit": bool(overfit),
        "helped": bool(helped),
        "wins": wins,
        "draws": len(common),
        "gap_tuned": gap_t,
        "gap_default": gap_d,
    }


# ----- outputs --------------------------------------------------------------------------------


def tuned_scenario_text(ts: TuneStudy, best_params: Mapping[str, float], note: str = "") -> str:
    """The base scenario file with the tuned values written into its ``[parameters]`` tables
    (and a new id), as text: comments and every other table kept."""
    sc = ts.study.scenario
    if sc.path is None:
        raise StudyError(f"scenario {sc.id} has no file to write the tuned values into")
    text = sc.path.read_text(encoding="utf-8")
    lines = text.splitlines()
    by_role: dict[str, dict[str, Any]] = {}
    for key, value in {**ts.study.set, **best_params}.items():  # the study's [set] was part of the tuning
        role, name = split_key(key)
        by_role.setdefault(role, {})[name] = value
    # elements of an array parameter: write the whole array, the elements not tuned kept at the
    # scenario's values, else at the FMU's (a robot scenario leaves the gains at the FMU's)
    for role, vals in by_role.items():
        table = with_fmu_defaults(ts, role, sc.parameters.get(role, {}))
        elements: dict[str, dict[int, Any]] = {}
        for name in [n for n in vals if "[" in n]:
            base, idx = name[:-1].split("[")
            elements.setdefault(base, {})[int(idx)] = vals.pop(name)
        for base, by_index in elements.items():
            cur = vals.get(base, table.get(base))
            fmu = ts.fmu_defaults.get(role, {}).get(base)
            n = max(len(cur) if isinstance(cur, list) else 0, len(fmu) if isinstance(fmu, list) else 0, max(by_index))
            arr = list(cur) if isinstance(cur, list) else [cur] * n
            arr += [None] * (n - len(arr))
            for i, value in by_index.items():
                arr[i - 1] = value
            if any(a is None for a in arr):
                raise StudyError(f"tuned scenario: {role}.{base}: elements set by neither the scenario nor the FMU")
            vals[base] = arr
    for role, vals in by_role.items():
        cur = with_fmu_defaults(ts, role, sc.parameters.get(role, {}))
        for name in list(vals):
            if isinstance(cur.get(name), list) and not isinstance(vals[name], list):
                vals[name] = [vals[name]] * len(cur[name])
    section = None
    seen: set[tuple[str, str]] = set()
    out = []
    for line in lines:
        m = re.match(r"\s*\[\[?([^\[\]]+)\]\]?\s*(#.*)?$", line)  # [table] or [[array of tables]]
        if m:
            if section is not None:  # the table's new keys go before the blank lines that end it
                blanks = 0
                while out and not out[-1].strip():
                    out.pop()
                    blanks += 1
                out += _missing(section, by_role, seen) + [""] * blanks
            section = m.group(1).strip()
        km = re.match(r"(\s*)([A-Za-z_][A-Za-z0-9_]*)\s*=", line)
        if section == "scenario" and km and km.group(2) == "id":
            line = f'id = "{sc.id}-tuned-{ts.run.name}"'
        elif section == "scenario" and km and km.group(2) == "title":
            line = f'title = "{sc.title} (gains tuned for {ts.run.name})"'
        elif section and section.startswith("parameters.") and km:
            role = section.split(".", 1)[1]
            if km.group(2) in by_role.get(role, {}):
                line = f"{km.group(2)} = {_toml(by_role[role][km.group(2)])}   # tuned"
                seen.add((role, km.group(2)))
        out.append(line)
    if section is not None:
        out += _missing(section, by_role, seen)
    base_set = sc.run(ts.run.base_run).set if ts.run.base_run else {}
    run_set = {k: v for k, v in {**base_set, **ts.run.set}.items() if k not in best_params}
    out += [
        "",
        "[[runs]]",
        f'name = "{ts.run.name}-{TUNED}"',
        f'label = "{ts.run.label} (tuned)"',
        f'description = "the gains tuned by the study {ts.name}"',
        "set = {" + ", ".join(f"{json.dumps(k)} = {_toml(v)}" for k, v in run_set.items()) + "}",
    ]
    head = [
        f"# Generated by `python -m astsmc_harness tune {ts.name}` from {sc.path.name}: the gains below",
        (
            f"# marked `# tuned` are the best trial's (or the tune study's [set]); run `{ts.run.name}-{TUNED}`. {note}"
        ).rstrip(),
    ]
    return "\n".join(head + out) + "\n"


def _missing(section: str, by_role: Mapping, seen: set) -> list[str]:
    if not section.startswith("parameters."):
        return []
    role = section.split(".", 1)[1]
    lines = []
    for k, v in by_role.get(role, {}).items():
        if (role, k) not in seen:
            seen.add((role, k))
            lines.append(f"{k} = {_toml(v)}   # tuned")
    return lines


def _toml(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, float):
        return repr(v)
    return json.dumps(v)


def write_trials_csv(path: Path, ts: TuneStudy, trials: Sequence) -> Path:
    keys = [p.key for p in ts.parameters]
    attrs = [
        "e_ss",
        "tv_per_s",
        "sat_share",
        "condition_margin",
        "condition_holds",
        "fmu_gain_condition_ok",
        "failed_draws",
    ]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["number", "state", "cost", *keys, *attrs])
        for t in trials:
            w.writerow(
                [
                    t.number,
                    t.state.name,
                    "" if t.value is None else repr(t.value),
                    *[repr(t.params.get(k, "")) for k in keys],
                    *[_cell(result_of(t).get(a)) for a in attrs],
                ]
            )
    return path


def _cell(v: Any) -> Any:
    return "" if v is None else repr(v) if isinstance(v, float) else v


def search_figure(path: Path, ts: TuneStudy, trials: Sequence, best) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from optuna.trial import TrialState

    done = [t for t in trials if t.state == TrialState.COMPLETE]
    n_p = len(ts.parameters)
    ncol = min(4, n_p)
    nrow = 1 + math.ceil(n_p / ncol)
    fig = plt.figure(figsize=(3.2 * ncol + 1, 2.6 * nrow + 0.4))
    gs = fig.add_gridspec(nrow, ncol)
    ax = fig.add_subplot(gs[0, :])
    ok = [t for t in done if result_of(t).get("condition_holds")]
    bad = [t for t in done if not result_of(t).get("condition_holds")]
    ax.scatter([t.number for t in ok], [t.value for t in ok], s=18, c="tab:blue", label="(11) holds")
    ax.scatter([t.number for t in bad], [t.value for t in bad], s=18, c="tab:red", marker="x", label="(11) violated")
    failed = [t.number for t in trials if t.state == TrialState.FAIL]
    if failed:
        ax.scatter(
            failed,
            [max((t.value for t in done), default=1.0)] * len(failed),
            s=18,
            c="k",
            marker="v",
            label="failed run",
        )
    pool = ok if ts.gain_condition == "constraint" and ok else done
    nums, best_so_far, cur = [], [], math.inf
    for t in sorted(done, key=lambda t: t.number):
        if t in pool:
            cur = min(cur, t.value)
        nums.append(t.number)
        best_so_far.append(cur if math.isfinite(cur) else np.nan)
    ax.step(
        nums,
        best_so_far,
        where="post",
        c="k",
        lw=1.2,
        label="best so far" + (" (satisfying (11))" if ts.gain_condition == "constraint" else ""),
    )
    if ts.enqueue_defaults and done and done[0].number == 0:
        ax.axhline(done[0].value, c="0.5", ls="--", lw=1, label="trial 0: default gains")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("cost J")
    ax.set_title(
        f"{ts.name}: {ts.run.name}, {len(trials)} trials × {ts.study.n_draws} draws of "
        f"{ts.duration:g} s; {ts.cost.describe()}",
        fontsize=8,
    )
    ax.legend(fontsize=7, loc="upper right")
    for i, p in enumerate(ts.parameters):
        a = fig.add_subplot(gs[1 + i // ncol, i % ncol])
        a.scatter(
            [t.params[p.key] for t in done], [t.value for t in done], s=10, c=[t.number for t in done], cmap="viridis"
        )
        if best is not None:
            a.scatter([best.params[p.key]], [best.value], s=60, facecolors="none", edgecolors="r", label="best")
        if p.log:
            a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel(p.key, fontsize=8)
        if i % ncol == 0:
            a.set_ylabel("cost J (colour: trial)", fontsize=8)
        a.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def validation_tables(ts: TuneStudy, v: Mapping) -> str:
    from .core.formatting import markdown_table
    from .core.metrics import LABELS

    names = v["runs"]
    tuned, default = names[0], ts.run.name
    head = [
        "run",
        "(11) holds",
        f"cost on tuning draws ({v['tuning_draws']}), mean",
        f"cost on held-out draws ({v['draws']}), mean [p10–p90]",
        "e_ss [rad]",
        "TV/T [N·m/s]",
        "t_sat/T",
    ]
    rows = []
    for n in names:
        h = v["held_out"].get(n, {})
        i = v["tuning"].get(n, {}) if n in (tuned, default) else {}
        cost_h = (
            "failed"
            if h.get("failed")
            else (
                f"{_fmt(h.get('mean'))} [{_fmt(h.get('p10'))}–{_fmt(h.get('p90'))}]"
                if h.get("mean") is not None
                else "—"
            )
        )
        rows.append(
            [
                v["labels"].get(n, n),
                _fmt(h.get("condition_holds")),
                _fmt(i.get("mean")),
                cost_h,
                _fmt(h.get("e_ss")),
                _fmt(h.get("tv_per_s")),
                _fmt(h.get("sat_share")),
            ]
        )
    out = [markdown_table(head, rows), ""]
    keys = [
        k
        for k in ("rms_e", "rms_e_ss", "max_abs_e_ss", "rms_tau", "tv_tau", "sat_time", "peak_tau")
        if k in ts.study.metrics
    ]
    head = ["run", "joint"] + [f"{LABELS[k][0]} [{LABELS[k][1]}]" for k in keys]
    rows = []
    for n in names:
        m = v["held_out"].get(n, {}).get("metrics", {})
        nj = max((int(k.split("[")[1][:-1]) for k in m), default=0)
        for j in range(1, nj + 1):
            rows.append([v["labels"].get(n, n), str(j)] + [_fmt(m.get(f"{k}[{j}]")) for k in keys])
    out += [
        f"Median over the {v['draws']} held-out draws, per joint (the report's metrics):",
        "",
        markdown_table(head, rows),
    ]
    return "\n".join(out)


def summary_head(title: str, study, command: str) -> list[str]:
    """The first lines of a study's summary.md: its title, the command that wrote it and, for
    a reduced study, what was reduced."""
    lines = [f"# {title}", "", f"Generated by `{command}`.", ""]
    if study.reductions:
        lines += [
            "**REDUCED STUDY**: "
            + ", ".join(f"{k} = {r['used']:g} instead of {r['study']:g}" for k, r in study.reductions.items()),
            "",
        ]
    return lines


def write_outputs(ts: TuneStudy, s: TuneSummary, fig_dir: Path, v: Mapping | None, command: str) -> Path:
    from .core.results import write_json

    fig_dir.mkdir(parents=True, exist_ok=True)
    write_trials_csv(fig_dir / "trials.csv", ts, s.trials)
    search_figure(fig_dir / "search.png", ts, s.trials, s.best)
    lines = summary_head(f"Tuning {ts.name}: {ts.run.name} on scenario {ts.study.scenario.id}", ts.study, command)
    from optuna.trial import TrialState

    n_ok = sum(1 for t in s.trials if t.state == TrialState.COMPLETE)
    n_fail = sum(1 for t in s.trials if t.state == TrialState.FAIL)
    n_hold = sum(1 for t in s.trials if t.state == TrialState.COMPLETE and result_of(t).get("condition_holds"))
    lines += [
        f"* {len(s.trials)} trials ({n_ok} complete, {n_fail} failed; (11) holds in {n_hold}), each "
        f"{ts.study.n_draws} draw(s) of {ts.duration:g} s (tuning seed {ts.study.seed}); sampler {ts.sampler}, "
        f"seed {ts.seed}, {ts.parallel} trials at a time; gain condition (11): {ts.gain_condition}.",
        f"* Cost: {ts.cost.describe()}; e_ss = √Σ_j rms_e_ss[j]² [rad], TV = Σ_j TV(τ_j) [N·m], "
        f"t_sat = Σ_j sat_time[j] [s], T = {ts.duration:g} s.",
        f"* This session: {s.ran_trials} trials in {s.wall_s:.1f} s ({s.mode}).",
    ]
    if s.best is not None:
        lines += [
            "",
            f"## Best trial: #{s.best.number}, cost {s.best.value:.5g}"
            + ("" if s.best_feasible else " — (11) does NOT hold for it"),
            "",
            "| parameter | default | tuned |",
            "|---|---|---|",
        ]
        for p in ts.parameters:
            lines.append(f"| `{p.key}` | {_fmt((s.defaults or {}).get(p.key))} | {s.best.params[p.key]:.5g} |")
        if ts.gain_condition == "constraint" and not s.best_feasible:
            lines += ["", "No complete trial satisfied (11): the best trial overall is reported."]
    else:
        lines += ["", "No trial completed."]
    lines += ["", "![the search](search.png)", ""]
    if v is not None:
        lines += [
            "## Held-out validation",
            "",
            f"{v['draws']} draws of the same distributions with seed {v['seed']} (the tuning used seed "
            f"{v['tuning_seed']}): draws the tuning never saw.",
            "",
            f"**{v['verdict']['text']}**",
            "",
            validation_tables(ts, v),
            "",
        ]
        write_json(fig_dir / "validation.json", {k: val for k, val in v.items()})
    path = fig_dir / "summary.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
