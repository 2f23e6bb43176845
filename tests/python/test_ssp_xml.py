"""SSP archive writing, checked without FMU binaries (modelDescription-only FMUs)."""

import zipfile

from lxml import etree

from astsmc_harness.core.scenario import scenario_from_dict
from astsmc_harness.core.ssp import NS, build_ssp, fmpy_parameter_set, validate_ssp

SCENARIO = {
    "scenario": {"id": "9.1", "title": "xml test"},
    "experiment": {"start": 0.0, "stop": 2.0, "step": 1e-3},
    "parameters": {
        "Trajectory": {"profile": "exponential", "amplitude": [0.5, 0.4], "phase": ["pi/2", 0.0]},
        "Controller": {"controller": "ANFTSMC", "sigma": 0.02, "theta": 0.2},
        "Plant": {"seed": 7, "q0": [0.3, 0.2], "disturbance": "none"},
    },
    "runs": [{"name": "only"}],
    "ssp": {"run": "only"},
}


def build(fake_fmu_dir, tmp_path):
    sc = scenario_from_dict(SCENARIO)
    return build_ssp(sc, fake_fmu_dir, tmp_path / "out")


def test_archive_layout_and_validation(fake_fmu_dir, tmp_path):
    path = build(fake_fmu_dir, tmp_path)
    assert path.name == "9.1.ssp"
    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
        ssd = zf.read("SystemStructure.ssd").decode()
    assert {
        "SystemStructure.ssd",
        "resources/JointTrajectory.fmu",
        "resources/SlidingModeController.fmu",
        "resources/TwoLinkArm.fmu",
        "resources/Controller.ssv",
        "resources/Plant.ssv",
        "resources/Trajectory.ssv",
    } <= names
    assert validate_ssp(path) == []
    # literal prefixes, as libcosim matches them textually
    assert "<ssd:SystemStructureDescription" in ssd and "<ssd:Connection " in ssd and "<ssc:Real/>" in ssd
    assert "LinearTransformation" not in ssd


def test_connections_by_name_with_both_elements(fake_fmu_dir, tmp_path):
    path = build(fake_fmu_dir, tmp_path)
    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    conns = [
        (c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
        for c in root.iter(f"{{{NS['ssd']}}}Connection")
    ]
    assert ("Trajectory", "q_ref[1]", "Controller", "q_ref[1]") in conns
    assert ("Plant", "dq[2]", "Controller", "dq[2]") in conns
    assert ("Controller", "tau[2]", "Plant", "tau[2]") in conns
    assert len(conns) == 10 + 2  # 10 controller inputs, 2 plant torques
    assert all(c[1] == c[3] for c in conns)
    # the unconnected tau_ext inputs get no connector (fmpy needs a source for each input connector)
    names = [c.get("name") for c in root.iter(f"{{{NS['ssd']}}}Connector")]
    assert "tau_ext[1]" not in names
    de = root.find(f"{{{NS['ssd']}}}DefaultExperiment")
    assert float(de.get("stopTime")) == 2.0
    assert (
        de.find(".//{http://opensimulationplatform.com/SSP/OSPAnnotations}FixedStepAlgorithm").get("baseStepSize")
        == "0.001"
    )


def test_parameter_sets_types_and_values(fake_fmu_dir, tmp_path):
    path = build(fake_fmu_dir, tmp_path)
    with zipfile.ZipFile(path) as zf:
        ctrl = etree.fromstring(zf.read("resources/Controller.ssv"))
        traj = etree.fromstring(zf.read("resources/Trajectory.ssv"))
    p = {e.get("name"): e[0] for e in ctrl.iter(f"{{{NS['ssv']}}}Parameter")}
    assert p["controller"].tag == f"{{{NS['ssv']}}}Integer" and p["controller"].get("value") == "3"
    assert p["theta[2]"].get("value") == "0.2"
    t = {e.get("name"): e[0] for e in traj.iter(f"{{{NS['ssv']}}}Parameter")}
    assert float(t["phase[1]"].get("value")) == 1.5707963267948966  # exact round trip


def test_fmpy_reads_the_archive_and_gets_a_prefixed_parameter_set(fake_fmu_dir, tmp_path):
    from fmpy.ssp.ssd import get_connections, read_ssd

    path = build(fake_fmu_dir, tmp_path)
    ssd = read_ssd(str(path))  # validates against fmpy's SSP 1.0 schema
    assert len(get_connections(ssd.system)) == 12
    pset = fmpy_parameter_set(path)
    names = {p.name: p.value for p in pset.parameters}
    assert names["Controller.sigma"] == "0.02"
    assert names["Plant.seed"] == "7"
    assert names["Plant.disturbance"] == "1"


def test_validation_catches_a_broken_archive(fake_fmu_dir, tmp_path):
    path = build(fake_fmu_dir, tmp_path)
    broken = tmp_path / "broken.ssp"
    with zipfile.ZipFile(path) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.namelist():
            data = zin.read(item)
            if item == "SystemStructure.ssd":
                root = etree.fromstring(data)
                conn = next(root.iter(f"{{{NS['ssd']}}}Connection"))
                del conn.attrib["endElement"]
                comp = next(root.iter(f"{{{NS['ssd']}}}Component"))
                comp.remove(comp.find(f"{{{NS['ssd']}}}ParameterBindings"))
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            zout.writestr(item, data)
    problems = validate_ssp(broken)
    assert any("endElement" in p for p in problems)
    assert any("0 parameter bindings" in p for p in problems)


def test_a_scenario_without_a_trajectory_table_is_valid(fake_fmu_dir, tmp_path):
    """Every component gets its parameter set, empty when the scenario sets nothing of it."""
    data = {k: v for k, v in SCENARIO.items() if k != "parameters"}
    data["parameters"] = {"Plant": SCENARIO["parameters"]["Plant"]}
    path = build_ssp(scenario_from_dict(data), fake_fmu_dir, tmp_path / "out")
    assert validate_ssp(path) == []
    with zipfile.ZipFile(path) as zf:
        trajectory = etree.fromstring(zf.read("resources/Trajectory.ssv"))
    assert [p.get("name") for p in trajectory.iter(f"{{{NS['ssv']}}}Parameter")] == []
