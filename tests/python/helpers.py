"""Helpers of the Python tests: made-up closed-loop results for the figure tests (known shapes,
no FMU run), and the record of a tuning's trials."""

from __future__ import annotations

import numpy as np

from astsmc_harness.core.results import SimulationResult


def synthetic_run(
    joints: int, chatter: float, seed: int, *, settle: float, q_noise: float, s_noise: float | None = None
) -> SimulationResult:
    """``joints`` joints, 2 s at 1 ms: q tracks a sine reference but for a decaying offset
    ``settle``·e^(-3t) and noise of ``q_noise``; the torque is smooth plus a ±``chatter`` square
    wave. With ``s_noise``, also the surface s (decaying, plus noise of ``s_noise``) and L."""
    rng = np.random.default_rng(seed)
    t = np.arange(0, 2.001, 1e-3)
    cols = {"time": t}
    for j in range(1, joints + 1):
        ref = 0.5 * np.sin(t + j)
        cols[f"Trajectory.q_ref[{j}]"] = ref
        cols[f"Plant.q_true[{j}]"] = ref + settle * np.exp(-3 * t) + q_noise * rng.standard_normal(t.size)
        cols[f"Controller.tau[{j}]"] = 10 * np.sin(t) + chatter * np.where(np.arange(t.size) % 2, 1.0, -1.0)
        if s_noise is not None:
            cols[f"Controller.s[{j}]"] = 0.1 * np.exp(-t) + s_noise * np.abs(rng.standard_normal(t.size))
    if s_noise is not None:
        cols["Controller.L"] = 1 + t
    return SimulationResult(cols, {})


def trial_record(trials) -> list:
    """What identifies a tuning's trials: number, state, cost, parameters and margin of (11)."""
    from astsmc_harness.studies.tuning import result_of

    return [(t.number, t.state.name, t.value, dict(t.params), result_of(t).get("condition_margin")) for t in trials]


def tune_cut_in_second_batch(monkeypatch, ts, out, fmu_dir) -> None:
    """Tune ``ts`` into ``out`` with Ctrl-C during the second batch of trials (it must stop there)."""
    import pytest

    from astsmc_harness.studies.tuning import search as tune_search

    real = tune_search._evaluate_batch
    calls = {"n": 0}

    def cut_in_the_second_batch(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(tune_search, "_evaluate_batch", cut_in_the_second_batch)
    with pytest.raises(KeyboardInterrupt):
        tune_search.tune(ts, out, serial=True, fmu_dir=fmu_dir, progress=False)
    monkeypatch.setattr(tune_search, "_evaluate_batch", real)
