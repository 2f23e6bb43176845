"""The search: Optuna trials over the FMUs, each trial a batch of sweep runs over the tuning
draws, with storage, resuming and the best trial (see :mod:`astsmc_harness.studies.tuning`)."""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...core import gain_condition
from ...core.progress import CountProgress
from ..analysis import SearchParam, joint_count
from ..sweep import STATUS_OK, Study, StudyError, StudyRun, read_results, run_study
from .study import TuneStudy, default_params, load_fmu_defaults, sub_study, trial_run, with_fmu_defaults


def run_costs(ts: TuneStudy, rows: Sequence[Mapping]) -> dict[str, dict[str, Any]]:
    """Per run name: the cost over its draws and its terms (``None`` cost when a draw failed)."""
    nj = joint_count(rows)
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


def _condition_of(ts: TuneStudy, study: Study, run_name: str) -> list[gain_condition.JointCondition]:
    p = next(p for p in study.points() if p.run == run_name)
    return gain_condition.condition(with_fmu_defaults(ts, "Controller", p.parameters.get("Controller", {})))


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
        d["condition_holds"] = gain_condition.holds(joints)
        d["condition_margin"] = gain_condition.margin(joints)
    return costs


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
                    from ...core.paths import fmu_paths
                    from ..sweep import BatchRunner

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
                        from ..cluster import start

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
