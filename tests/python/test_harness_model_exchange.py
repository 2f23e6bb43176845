"""``astsmc run SCENARIO --plant-interface me``: the closed loop with the plant's Model Exchange
face integrated by CVODE tracks like the Co-Simulation plant.

The Co-Simulation plant integrates with its own method; the Model Exchange one is CVODE at
rtol 1e-10 (:data:`~astsmc_harness.core.fmu_me.DEFAULT_RTOL`), restarted at every communication
point. Both hold the torque over each step, so they integrate the same equations and differ by
the two integrators' errors, which the closed loop carries on. Stated tolerance: the joint
angles of the two runs agree to 1e-6 rad over the run (5.2 on the 2-link arm, 2 s; the Panda's
scenario, 1 s), and the metrics the report prints agree to 3 significant digits.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import REPO

from astsmc_harness.__main__ import main
from astsmc_harness.core.closed_loop import ClosedLoop
from astsmc_harness.core.errors import ScenarioError
from astsmc_harness.core.scenario import load_scenario
from astsmc_harness.report.outcomes import ScenarioRunner

TOL_Q = 1e-6  # rad


@pytest.mark.parametrize(("scenario", "stop"), [("5.2", 2.0), ("beyond-panda", 1.0)])
def test_me_plant_tracks_like_the_cs_plant(scenario: str, stop: float) -> None:
    sc = load_scenario(scenario)
    run = sc.runs[0].name
    res = {}
    for iface in ("cs", "me"):
        runner = ScenarioRunner(REPO / "dist", stop=stop, progress=False, plant_interface=iface)
        try:
            res[iface] = runner.run(sc, run)
        finally:
            runner.close()
    assert res["me"].meta["plant_interface"] == "me"
    cols = [c for c in res["cs"].names if c.startswith("Plant.q[")]
    assert cols
    worst = max(float(np.max(np.abs(res["cs"][c] - res["me"][c]))) for c in cols)
    print(f"{scenario} {run}: max |q_cs - q_me| = {worst:.3g} rad over {stop} s")
    assert worst < TOL_Q
    # and the runs are not trivially equal: the plant moved
    assert max(float(np.ptp(res["cs"][c])) for c in cols) > 1e-2


def test_the_cli_runs_the_me_plant(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    code = main(
        ["run", "5.2", "--run", "ASTSMC", "--stop", "0.2", "--plant-interface", "me", "--fmus", str(REPO / "dist")]
        + ["--out", str(out)]
    )
    assert code == 0
    assert (out / "ASTSMC.csv").is_file()


def test_an_unknown_plant_interface_is_refused() -> None:
    with pytest.raises(ScenarioError, match="plant_interface must be one of"):
        ClosedLoop(REPO / "dist", plant_interface="xx")
