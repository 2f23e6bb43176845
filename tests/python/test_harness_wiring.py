"""No silent open loop: every input is connected or set, and a differently named plant can be mapped.

The renamed plant is a copy of dist/TwoLinkArm.fmu whose modelDescription.xml calls the outputs
``q[i]``, ``dq[i]`` ``theta[i]``, ``omega[i]``; the binary looks variables up by value
reference, so the copy runs exactly as the original.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.core.closed_loop import HELD_INPUTS, check_wiring, plan_connections
from astsmc_harness.core.errors import ScenarioError
from astsmc_harness.core.fmu import ModelInfo
from astsmc_harness.core.paths import FMU_FILES, SCENARIO_DIR

REPO = Path(__file__).resolve().parents[2]
STOP = 2.0  # 2000 steps: long enough for the controller to act, short for a test


def rename_outputs(src: Path, dst: Path, names: dict[str, str]) -> Path:
    """Copy an FMU, renaming variables (``{"q": "theta"}`` renames q[1], q[2]) in its modelDescription."""
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zo:
        for item in zi.infolist():
            data = zi.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode("utf-8")
                for old, new in names.items():
                    text, n = re.subn(rf'name="{re.escape(old)}\[(\d+)\]"', rf'name="{new}[\1]"', text)
                    assert n == 2, (old, n)
                data = text.encode("utf-8")
            zo.writestr(item, data)
    return dst


@pytest.fixture(scope="module")
def renamed_dist(dist, tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("renamed_dist")
    for role, name in FMU_FILES.items():
        if role == "Plant":
            rename_outputs(dist / name, d / name, {"q": "theta", "dq": "omega"})
        else:
            shutil.copy(dist / name, d / name)
    return d


MAPPING = {"Plant.theta[1]": "q[1]", "Plant.theta[2]": "q[2]", "Plant.omega": "dq"}  # an element, and an array


def _experiment():
    sc = load_scenario("5.2")
    return sc, sc.experiment.replace(stop=STOP, t_ss=0.5 * STOP)


def test_renamed_plant_is_refused_listing_the_unconnected_inputs(renamed_dist):
    sc, exp = _experiment()
    with ClosedLoop(renamed_dist) as lp:
        assert len(lp.connections) == 8  # of the 12 the standard FMUs have
        with pytest.raises(ScenarioError) as info:
            run_scenario(lp, sc, "ASTSMC", experiment=exp, progress=False)
        assert lp.runs == 0
    text = str(info.value)
    assert "8 connections for 14 inputs (4 unconnected, 0 wrong" in text
    for name in ("Controller.q[1]", "Controller.q[2]", "Controller.dq[1]", "Controller.dq[2]"):
        assert f"\n  {name};" in text
    assert "Plant.theta[1]" in text and "Plant.omega[2]" in text  # the candidates are named
    assert "--connect" in text


def test_mapped_plant_runs_bit_for_bit_as_the_original(dist, renamed_dist):
    sc, exp = _experiment()
    with ClosedLoop(dist) as lp:
        ref = run_scenario(lp, sc, "ASTSMC", experiment=exp, progress=False)
    with ClosedLoop(renamed_dist, connect=MAPPING) as lp:
        assert len(lp.connections) == 12
        assert lp.renames == {"Plant": {"theta[1]": "q[1]", "theta[2]": "q[2]", "omega": "dq"}}
        res = run_scenario(lp, sc, "ASTSMC", experiment=exp, progress=False)
    assert res.names == ref.names  # the renamed outputs are recorded under the harness names
    for name in ref.names:
        assert np.array_equal(res[name], ref[name]), name
    assert res.meta["connections"] == ref.meta["connections"]
    assert res.meta["renames"] == {"Plant": {"theta[1]": "q[1]", "theta[2]": "q[2]", "omega": "dq"}}
    assert np.max(np.abs(res["Controller.tau[1]"])) > 1.0  # the loop is closed: the controller acts


def _cli(*args, cwd=REPO) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "astsmc_harness", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        env={"ASTSMC_PROGRESS": "0", "PATH": "/usr/bin:/bin"},
        timeout=300,
    )


def test_cli_refuses_then_runs_with_connect_and_with_a_connect_table(dist, renamed_dist, tmp_path):
    common = ["--run", "ASTSMC", "--stop", str(STOP)]
    ref = _cli("run", "5.2", *common, "--fmu-dir", str(dist), "--out", str(tmp_path / "ref"))
    assert ref.returncode == 0, ref.stderr

    refused = _cli("run", "5.2", *common, "--fmu-dir", str(renamed_dist), "--out", str(tmp_path / "refused"))
    assert refused.returncode == 2
    assert refused.stderr.startswith("error: the closed loop is not fully connected")
    assert "Controller.dq[2]" in refused.stderr and "Traceback" not in refused.stderr
    assert not (tmp_path / "refused" / "ASTSMC.csv").exists()

    flags = [a for k, v in MAPPING.items() for a in ("--connect", f"{k}={v}")]
    mapped = _cli("run", "5.2", *common, "--fmu-dir", str(renamed_dist), "--out", str(tmp_path / "mapped"), *flags)
    assert mapped.returncode == 0, mapped.stderr
    expected = (tmp_path / "ref" / "ASTSMC.csv").read_bytes()
    assert (tmp_path / "mapped" / "ASTSMC.csv").read_bytes() == expected

    # the same mapping as a [connect] table of a copy of the scenario file
    text = (SCENARIO_DIR / "5.2-robustness.toml").read_text(encoding="utf-8")
    table = '\n[connect]\n"Plant.theta[1]" = "q[1]"\n"Plant.theta[2]" = "q[2]"\n\n[connect.Plant]\nomega = "dq"\n'
    scenario = tmp_path / "5.2-renamed.toml"
    scenario.write_text(text + table, encoding="utf-8")
    tabled = _cli("run", str(scenario), *common, "--fmu-dir", str(renamed_dist), "--out", str(tmp_path / "table"))
    assert tabled.returncode == 0, tabled.stderr
    assert (tmp_path / "table" / "ASTSMC.csv").read_bytes() == expected


def test_an_input_not_held_must_be_set(dist):
    sc, exp = _experiment()
    exp = exp.replace(stop=0.01, t_ss=0.005)
    with ClosedLoop(dist, held_inputs=()) as lp:
        with pytest.raises(ScenarioError) as info:
            run_scenario(lp, sc, "ASTSMC", experiment=exp, progress=False)
        text = str(info.value)
        assert "12 connections for 14 inputs (2 unconnected" in text
        assert re.search(r"\n  Plant\.tau_ext\[1\][;\n].*\n  Plant\.tau_ext\[2\][;\n]", text), text
        res = run_scenario(lp, sc, "ASTSMC", {"Plant.tau_ext": 0.0}, experiment=exp, progress=False)  # set: runs
    assert res.meta["parameters"]["Plant"]["tau_ext[1]"] == 0.0
    assert HELD_INPUTS == ("Plant.tau_ext",)


def test_a_non_output_or_a_wrong_type_is_a_wrong_connection(dist, renamed_dist, fake_fmu_dir):
    sc, exp = _experiment()
    # a parameter (the Integer seed) mapped to an input's name cannot feed it
    with ClosedLoop(renamed_dist, connect={"Plant.theta": "q", "Plant.omega[1]": "dq[1]", "Plant.seed": "dq[2]"}) as lp:
        with pytest.raises(ScenarioError) as info:
            run_scenario(lp, sc, "ASTSMC", experiment=exp.replace(stop=0.01, t_ss=0.005), progress=False)
    text = str(info.value)
    assert "(0 unconnected, 1 wrong" in text
    assert (
        "Controller.dq[2] would be fed by Plant.dq[2] (the FMU's seed), but that is a parameter (Integer), "
        "not an output"
    ) in text

    # an Integer output of the input's name: a type mismatch (modelDescriptions only)
    infos = {r: ModelInfo(r, fake_fmu_dir / FMU_FILES[r]) for r in FMU_FILES}
    infos["Plant"] = ModelInfo("Plant", fake_fmu_dir / FMU_FILES["Plant"], renames={"q": "q_meas"})
    conns, problems = plan_connections(infos)
    assert len(conns) == 10 and problems == []
    infos["Controller"].variables["q[1]"].type = "Integer"  # the fake controller reads q[1] as an Integer
    infos["Plant"] = ModelInfo("Plant", fake_fmu_dir / FMU_FILES["Plant"])
    conns, problems = plan_connections(infos)
    assert problems == [(("Controller", "q[1]"), "Plant.q[1] -> Controller.q[1]: type Real feeds Integer")]
    assert len(conns) == 11
    with pytest.raises(ScenarioError, match=r"11 connections for 14 inputs \(0 unconnected, 1 wrong"):
        check_wiring(infos, {}, conns=conns, problems=problems)


@pytest.mark.parametrize(
    "mapping, message",
    [
        ({"Plant.thet": "q"}, "has no variable 'thet'; did you mean theta"),
        ({"Plant.theta": "q[1]"}, "theta is an array; map it to an array name (q), not to q[1]"),
        ({"Plant.theta": "q_true"}, "'q_true[1]' would name both theta[1] and q_true[1] of the FMU"),
        ({"Plant.theta[1]": "Controller.q[1]"}, "it cannot name a variable of Controller"),
    ],
)
def test_bad_mappings_are_refused(renamed_dist, mapping, message):
    with pytest.raises(ScenarioError) as info:
        ClosedLoop(renamed_dist, connect=mapping)
    assert message in str(info.value)
