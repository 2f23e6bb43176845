"""The claim checks decide from numbers: synthetic contexts with known answers."""

import numpy as np
import pytest

from astsmc_harness.core.results import SimulationResult
from astsmc_harness.report.claims import FAILS, HOLDS, MISSING, PARTLY, Context, evaluate


def joints(*values, key="rms_e"):
    return {"joints": [{key: v} for v in values]}


def ctx_metrics(**runs):
    return Context({name: {"metrics": m} for name, m in runs.items()})


def test_lowest_holds_partly_fails():
    claim = {"kind": "lowest", "metrics": ["rms_e"], "best": "A", "among": ["A", "B", "C"]}
    assert evaluate(claim, ctx_metrics(A=joints(1, 1), B=joints(2, 2), C=joints(3, 3))).verdict == HOLDS
    assert evaluate(claim, ctx_metrics(A=joints(1, 5), B=joints(2, 2), C=joints(3, 3))).verdict == PARTLY
    r = evaluate(claim, ctx_metrics(A=joints(4, 5), B=joints(2, 2), C=joints(3, 3)))
    assert r.verdict == FAILS and any("not lowest" in e for e in r.evidence)
    # ties are not "lowest"
    assert evaluate(claim, ctx_metrics(A=joints(2, 2), B=joints(2, 3), C=joints(3, 3))).verdict == PARTLY


def test_missing_run_is_not_evaluated():
    claim = {"kind": "lower", "metrics": ["rms_e"], "a": "A", "b": "B"}
    assert evaluate(claim, ctx_metrics(A=joints(1, 1))).verdict == MISSING


def test_lower_greater_comparable():
    c = ctx_metrics(A=joints(1, 3), B=joints(2, 2))
    assert evaluate({"kind": "lower", "metrics": ["rms_e"], "a": "A", "b": "B"}, c).verdict == PARTLY
    run_level = Context(
        {"A": {"metrics": {"joints": [], "L_final": 50.0}}, "B": {"metrics": {"joints": [], "L_final": 20.0}}}
    )
    g = {"kind": "greater", "metrics": ["L_final"], "a": "A", "b": "B", "factor": 2.0}
    assert evaluate(g, run_level).verdict == HOLDS
    g["factor"] = 3.0
    assert evaluate(g, run_level).verdict == FAILS
    comp = {"kind": "comparable", "metrics": ["rms_e"], "among": ["A", "B"], "factor": 1.6}
    assert evaluate(comp, c).verdict == PARTLY  # 2/1 > 1.6 on joint 1, 3/2 <= 1.6 on joint 2


def _L_run(L):
    t = np.linspace(0.0, 20.0, len(L))
    return {"metrics": {"joints": []}, "result": SimulationResult({"time": t, "Controller.L": np.asarray(L, float)})}


def test_adaptation_checks_on_L():
    t = np.linspace(0.0, 20.0, 2001)
    up_down = 1 + 5 * np.abs(np.sin(t))
    ramp = 1 + 10 * t
    flat_end = np.minimum(1 + 10 * t, 100.0)
    ctx = Context({"ud": _L_run(up_down), "ramp": _L_run(ramp), "flat": _L_run(flat_end)})
    assert evaluate({"kind": "rises_and_falls", "run": "ud"}, ctx).verdict == HOLDS
    assert evaluate({"kind": "rises_and_falls", "run": "ramp"}, ctx).verdict == FAILS
    assert evaluate({"kind": "never_falls", "run": "ramp"}, ctx).verdict == HOLDS
    assert evaluate({"kind": "never_falls", "run": "ud"}, ctx).verdict == FAILS
    assert evaluate({"kind": "settles", "run": "flat", "window": 5.0}, ctx).verdict == HOLDS
    assert evaluate({"kind": "settles", "run": "ramp", "window": 5.0}, ctx).verdict == FAILS
    assert evaluate({"kind": "keeps_growing", "run": "ramp", "window": 5.0}, ctx).verdict == HOLDS
    assert evaluate({"kind": "keeps_growing", "run": "flat", "window": 5.0}, ctx).verdict == FAILS


def test_saturates_early():
    t = np.linspace(0.0, 10.0, 10001)
    cmd = np.where(t < 1.0, 50.0, 10.0)
    res = SimulationResult({"time": t, "Controller.tau[1]": np.clip(cmd, -35, 35), "Controller.tau_cmd[1]": cmd})
    late = SimulationResult(
        {"time": t, "Controller.tau[1]": np.full_like(t, 1.0), "Controller.tau_cmd[1]": np.full_like(t, 1.0)}
    )
    ctx = Context({"a": {"metrics": {}, "result": res}, "b": {"metrics": {}, "result": late}})
    r = evaluate({"kind": "saturates_early", "runs": ["a", "b"], "window": 2.0}, ctx)
    assert r.verdict == PARTLY and "1 s" in r.evidence[0]


def test_sweep_lowest_reports_where_it_holds():
    sweeps = {
        "sigma": {
            "parameter": "Controller.sigma",
            "values": [0.01, 0.1, 1.0],
            "runs": {"A": [joints(1, 1), joints(2, 2), joints(9, 9)]},
            "baseline": {"B": joints(3, 3)},
        }
    }
    ctx = Context({}, sweeps)
    r = evaluate({"kind": "sweep_lowest", "sweep": "sigma", "metrics": ["rms_e"], "best": "A", "among": ["B"]}, ctx)
    assert r.verdict == PARTLY
    assert "0.01, 0.1" in r.evidence[0]


def test_unknown_kind_is_an_error():
    with pytest.raises(ValueError):
        evaluate({"kind": "vibes"}, Context())
