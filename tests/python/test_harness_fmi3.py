"""The FMI 3.0 FMUs (``dist/fmi3/``) in the harness's closed loop, through fmpy's ``FMU3Slave``:
the Gauss-Seidel master at 1 ms gives, for every run of the scenarios 5.2, 5.3 and 5.4, exactly
the results of the FMI 2.0 FMUs, bit for bit, over the scenarios' whole experiments."""

from __future__ import annotations

import numpy as np
import pytest

from astsmc_harness import ClosedLoop, ScenarioError, load_scenario, run_scenario
from astsmc_harness.core.fmu3 import Fmu3Component
from astsmc_harness.core.paths import FMU_FILES


@pytest.fixture(scope="module")
def dist3(dist):
    d = dist / "fmi3"
    missing = [n for n in FMU_FILES.values() if not (d / n).is_file()]
    if missing:
        pytest.fail(f"missing FMI 3 FMUs in {d}: {', '.join(missing)} — build them with ./build-fmu.sh", pytrace=False)
    return d


@pytest.fixture(scope="module")
def loops(dist, dist3):
    with ClosedLoop(dist) as fmi2, ClosedLoop(dist3) as fmi3:
        yield fmi2, fmi3


def test_the_fmi3_loop_is_made_of_fmi3_components_with_the_same_connections(loops):
    fmi2, fmi3 = loops
    assert all(isinstance(c, Fmu3Component) for c in fmi3.components.values())
    assert all(c.model_description.fmiVersion == "3.0" for c in fmi3.components.values())
    assert not any(isinstance(c, Fmu3Component) for c in fmi2.components.values())
    assert [str(c) for c in fmi3.connections] == [str(c) for c in fmi2.connections]
    assert fmi3.columns == fmi2.columns


@pytest.mark.parametrize("scenario", ["5.2", "5.3", "5.4"])
def test_every_run_reproduces_the_fmi2_run_bit_for_bit(loops, scenario):
    fmi2, fmi3 = loops
    sc = load_scenario(scenario)
    assert sc.experiment.step == 1e-3 and sc.experiment.master == "gauss-seidel"
    for run in sc.runs:
        a = run_scenario(fmi2, sc, run.name, progress=False)
        b = run_scenario(fmi3, sc, run.name, progress=False)
        assert a.names == b.names
        assert len(a["time"]) == sc.experiment.n_steps + 1
        differ = [n for n in a.names if not np.array_equal(a[n], b[n])]
        assert not differ, f"{scenario} {run.name}: {differ[:5]} differ"
        assert a.meta["final_outputs"] == b.meta["final_outputs"]
        assert a.meta["controller_law"] == b.meta["controller_law"]
        assert a.meta["parameters"] == b.meta["parameters"]
        # The run is alive: the torque changes over it.
        assert np.ptp(a["Controller.tau[1]"]) > 0


def test_parameters_given_for_some_elements_of_an_array_keep_the_others(loops):
    _, fmi3 = loops
    ctrl = fmi3.components["Controller"]
    ctrl.reset()  # before a run, as ClosedLoop does (the instance may have run already)
    start = ctrl.get_values(["theta[1]", "theta[2]"])
    ctrl.set_values(ctrl.resolve({"theta[2]": 0.25}))
    assert ctrl.get_values(["theta[1]", "theta[2]"]) == {"theta[1]": start["theta[1]"], "theta[2]": 0.25}
    ctrl.reset()


def test_an_array_is_exchanged_whole(loops):
    _, fmi3 = loops
    plant = fmi3.components["Plant"]
    with pytest.raises(ScenarioError, match=r"array tau whole"):
        plant.real_writer(["tau[2]"], np.zeros(1))


def test_a_robot_loop_in_fmi3_reproduces_the_fmi2_run_bit_for_bit(dist):
    # The Panda's FMI 3 twins (dist/Panda/fmi3/), 1 s of its scenario under both laws the
    # paper proposes, with the scenario's payload, armature and disturbance.
    sc = load_scenario("beyond-panda")
    exp = sc.experiment.replace(stop=1.0, t_ss=0.5)
    with ClosedLoop(dist / "Panda") as fmi2, ClosedLoop(dist / "Panda" / "fmi3") as fmi3:
        assert all(isinstance(c, Fmu3Component) for c in fmi3.components.values())
        for run in ("ASTSMC", "ASTSMCSC"):
            a = run_scenario(fmi2, sc, run, experiment=exp, progress=False)
            b = run_scenario(fmi3, sc, run, experiment=exp, progress=False)
            assert a.names == b.names and "Controller.tau[7]" in a.names
            differ = [n for n in a.names if not np.array_equal(a[n], b[n])]
            assert not differ, f"beyond-panda {run}: {differ[:5]} differ"
            assert np.ptp(a["Controller.tau[7]"]) > 0


def test_the_integer_outputs_are_recorded_in_both_versions(dist):
    # ANFTSMC with Table 1's gains throws the Panda's joints into their stops within 1 s of the
    # saturation scenario: the plant's at_limit[i] and limit_contacts (Integer outputs) are
    # recorded at every communication point, the same through FMI 2 and FMI 3.
    sc = load_scenario("beyond-panda-saturation")
    exp = sc.experiment.replace(stop=1.0, t_ss=0.5)
    with ClosedLoop(dist / "Panda") as fmi2, ClosedLoop(dist / "Panda" / "fmi3") as fmi3:
        a = run_scenario(fmi2, sc, "ANFTSMC", experiment=exp, progress=False)
        b = run_scenario(fmi3, sc, "ANFTSMC", experiment=exp, progress=False)
    names = [f"Plant.at_limit[{j}]" for j in range(1, 8)] + ["Plant.limit_contacts"]
    for n in names:
        assert n in a.names and np.array_equal(a[n], b[n]), n
    at = np.column_stack([a[n] for n in names[:-1]])
    assert set(np.unique(at)) <= {-1.0, 0.0, 1.0} and np.any(at != 0)
    contacts = a["Plant.limit_contacts"]
    assert contacts[0] == 0 and np.all(np.diff(contacts) >= 0)
    assert contacts[-1] == a.meta["final_outputs"]["Plant.limit_contacts"] > 0
    m = a.metrics()
    assert m["limit_contacts"] == contacts[-1] and m["stops"]
    first = min(s["first_time"] for s in m["stops"])
    assert first == a["time"][np.flatnonzero(np.any(at != 0, axis=1))[0]]
