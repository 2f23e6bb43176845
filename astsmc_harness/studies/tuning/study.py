"""A tune study (the ``[tune]`` and ``[validation]`` tables of a study file, see
:mod:`astsmc_harness.studies.tuning`): loading and checking it, the runs of a trial, and the
FMUs' own values of the gains where the scenario sets none."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...core import gain_condition
from ...core.scenario import read_toml, split_key
from ..analysis import COST_METRICS, Cost, SearchParam, StudyAnalysis, parse_cost, search_params, table_number
from ..sweep import Study, StudyError, StudyRun, resolve_study_path, study_from_dict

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

CONDITION_MODES = ("constraint", "report")


@dataclass
class Validation:
    draws: int = 20
    seed: int = 1


@dataclass
class TuneStudy(StudyAnalysis):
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


def load_tune_study(
    source: str | Path,
    stop: float | None = None,
    draws: int | None = None,
    trials: int | None = None,
    run: str | None = None,
) -> TuneStudy:
    """A tune study file (path or name in ``astsmc_harness/studies/builtin/``); ``stop``/``draws``
    reduce it (recorded)."""
    path = resolve_study_path(source)
    data = read_toml(path, StudyError)
    return tune_study_from_dict(data, path, stop=stop, draws=draws, trials=trials, run=run)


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
        raise StudyError(f"{where}: no [tune] table (see astsmc_harness/studies/tuning/)")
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
            setattr(ts, key, table_number(tune, key, f"{where} [tune]", kind, minimum))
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
                setattr(v, key, table_number(val, key, f"{where} [validation]", int, 1 if key == "draws" else 0))
        if study.draws is not None and v.seed == study.seed:
            raise StudyError(f"{where} [validation] seed = {v.seed} is the tuning seed: held-out draws need their own")
        ts.validation = v
    elif study.draws is not None:
        ts.validation = Validation(seed=study.seed + 1)
    from ..cluster import check_spec

    ts.cluster = check_spec(data.get("cluster"), f"{where} [cluster]")
    return ts


def trial_run(ts: TuneStudy, name: str, params: Mapping[str, Any], label: str | None = None) -> StudyRun:
    """The tuned run with ``params`` on top of its own ``set``."""
    return StudyRun(name, label or name, ts.run.base_run, {**ts.run.set, **params})


def sub_study(ts: TuneStudy, runs: Sequence[StudyRun], **changes) -> Study:
    """The base study with other runs (and e.g. other draws): what :func:`run_study` runs."""
    return dataclasses.replace(ts.study, runs=list(runs), figures=[], tables=[], **changes)


def load_fmu_defaults(ts: TuneStudy, fmu_dir: str | Path | None) -> dict:
    """Read (once) the FMUs' start values of the gains of (11) and of the tuned parameters into
    ``ts.fmu_defaults``: a scenario that does not set a gain runs with the FMU's (a robot FMU's
    k4 is 5, not Table 1's 1), and (11), the defaults' trial and the tuned scenario need it."""
    if ts.fmu_defaults:
        return ts.fmu_defaults
    from ...core.fmu import ModelInfo
    from ...core.paths import fmu_paths

    paths = fmu_paths(fmu_dir, ts.study.scenario.robot)
    wanted: dict[str, set[str]] = {"Controller": set(gain_condition.GAINS)}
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


TUNED = "tuned"
