"""Gain tuning in co-simulation: Optuna over the FMUs, every trial a batch of sweep runs.

``python -m astsmc_harness tune <study> [--cluster local|slurm|pbs] [--scheduler ADDR] [--trials N]``

A *tune study* is a study file (:mod:`astsmc_harness.studies.sweep.study`) with a ``[tune]`` table and an
optional ``[validation]`` table. The study's ``[montecarlo]`` draws are the *tuning draws*
(disturbance, noise seed, plant uncertainty): every trial runs the tuned controller once per
draw, and its cost is the aggregate over the draws, so that the gains are not tuned to one
noise sequence. The runs go through :func:`astsmc_harness.studies.sweep.run_study`: the same study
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
    Batch-job settings for ``--cluster slurm|pbs`` (:mod:`astsmc_harness.studies.cluster`).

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

Modules: :mod:`.study` (the tune study file, the trials' runs, the FMUs' default gains),
:mod:`.search` (the Optuna search), :mod:`.validation` (held-out draws, the verdict),
:mod:`.outputs` (summary, figure, trials CSV, tuned scenario).
"""

from .outputs import search_figure, tuned_scenario_text, validation_tables, write_outputs, write_trials_csv
from .search import TuneSummary, best_trial, evaluate, result_of, run_costs, tune
from .study import (
    TUNED,
    TuneStudy,
    Validation,
    default_params,
    load_fmu_defaults,
    load_tune_study,
    sub_study,
    trial_run,
    tune_study_from_dict,
    with_fmu_defaults,
)
from .validation import validate, validation_runs, verdict

__all__ = [
    "TUNED",
    "TuneStudy",
    "TuneSummary",
    "Validation",
    "best_trial",
    "default_params",
    "evaluate",
    "load_fmu_defaults",
    "load_tune_study",
    "result_of",
    "run_costs",
    "search_figure",
    "sub_study",
    "trial_run",
    "tune",
    "tune_study_from_dict",
    "tuned_scenario_text",
    "validate",
    "validation_runs",
    "validation_tables",
    "verdict",
    "with_fmu_defaults",
    "write_outputs",
    "write_trials_csv",
]
