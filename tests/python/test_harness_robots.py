"""The harness at N joints: robot scenarios select dist/<Robot>/, the wiring comes from the
model descriptions, a short run gives per-joint metrics, the 7-joint figure is readable, the
report gets its section "Beyond the paper", and each robot's SSP archive is valid and runs in
fmpy and libcosim as in the harness.

The runs are 0.5 s (the scenarios' own 20 s runs are in the report, docs/report/).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from helpers import synthetic_run

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.core.metrics import PER_JOINT_KEYS
from astsmc_harness.core.paths import discover_roles, dist_dir, fmu_paths, fmu_role, robot_fmu_files
from astsmc_harness.core.results import SimulationResult
from astsmc_harness.core.scenario import list_scenarios, scenario_from_dict
from astsmc_harness.core.ssp import arm_scenarios, build_ssp, libcosim_ignored_parameters, validate_ssp
from astsmc_harness.core.values import number
from astsmc_harness.report import figures

REPO = Path(__file__).resolve().parents[2]
ROBOTS = {"beyond-puma560": ("Puma560", 6), "beyond-panda": ("Panda", 7)}
#: The scenarios where the drives saturate (issue 23, item 5): robot, joints, its rated payload (kg).
SATURATION = {
    "beyond-panda-saturation": ("Panda", 7, 3.0),
    "beyond-puma560-saturation": ("Puma560", 6, 2.5),
    "beyond-ur5-saturation": ("UR5", 6, 5.0),
}
STOP = 0.5


@pytest.fixture(scope="module")
def robot_dists() -> dict[str, Path]:
    """dist/<Robot>/ of the robot scenarios; fails (not skips) when an FMU is missing."""
    out = {}
    for robot in {r for r, *_ in (*ROBOTS.values(), *SATURATION.values())}:
        paths = fmu_paths(dist_dir(), robot)
        missing = [str(p) for p in paths.values() if not p.is_file()]
        if missing:
            pytest.fail(f"missing robot FMUs: {', '.join(missing)} — build them with ./build-fmu.sh", pytrace=False)
        out[robot] = paths["Plant"].parent
    return out


def description(dist: Path, robot: str) -> dict[str, list[float]]:
    """Per joint effort, lower and upper limit from the .dh file the controller FMU carries."""
    with zipfile.ZipFile(dist / robot / "SlidingModeController.fmu") as zf:
        name = next(n for n in zf.namelist() if n.startswith("resources/") and n.endswith(".dh"))
        text = zf.read(name).decode()
    out: dict[str, list[float]] = {"effort": [], "lower": [], "upper": []}
    for line in text.splitlines():
        if line.startswith("joint "):
            fields = dict(re.findall(r"(\w+)=(\S+)", line))
            for key in out:
                out[key].append(number(fields[key]))
    return out


# ----- scenarios ------------------------------------------------------------------------


def test_robot_scenarios_name_their_robot_and_the_paper_ones_do_not():
    by_id = {sc.id: sc for sc in list_scenarios()}
    for sc_id, (robot, _) in ROBOTS.items():
        sc = by_id[sc_id]
        assert sc.robot == robot
        assert {r.name for r in sc.runs} == {"ASTSMC", "ASTSMCSC", "ANFTSMC", "ANSMC", "CTC_PD"}
        assert sc.experiment.stop == 20.0 and sc.experiment.step == 1e-3
        assert sc.ssp["run"] == "ASTSMC"
        assert load_scenario(sc.slug) is not None  # `astsmc run beyond-panda`
    assert all(by_id[i].robot is None for i in ("5.1", "5.2", "5.3", "5.4"))
    assert {sc.id for sc in arm_scenarios()} == set(ROBOTS) | set(SATURATION)


@pytest.mark.parametrize("sc_id", list(SATURATION))
def test_the_saturation_scenarios_load_and_keep_inside_the_joint_ranges(sc_id, robot_dists):
    from fmpy import read_model_description

    robot, n, rated = SATURATION[sc_id]
    sc = load_scenario(sc_id)
    assert (
        sc.robot == robot and sc.experiment.stop == 20.0 and sc.ssp["run"] == "ASTSMC"
    )  # libcosim: no Enumeration parameters
    assert {"ASTSMC", "ASTSMCSC", "ANFTSMC", "ANSMC", "CTC_PD"} <= {r.name for r in sc.runs}
    plant = sc.parameters["Plant"]
    assert 0.8 * rated <= plant["payload_mass"] <= rated  # near the rated payload, not beyond it
    desc = description(dist_dir(), robot)
    ctrl = sc.parameters["Controller"]
    assert ctrl["tau_max"] == desc["effort"] and ctrl["tau_min"] == [-x for x in desc["effort"]]
    md = read_model_description(str(robot_dists[robot] / "JointTrajectory.fmu"))
    start = {v.name: float(v.start) for v in md.modelVariables if v.start is not None and v.type == "Real"}
    traj = sc.parameters["Trajectory"]
    assert traj["profile"] == "sinusoid"
    for j in range(n):
        amp = abs(float(traj.get("amplitude", start[f"amplitude[{j + 1}]"])))
        off = start[f"offset[{j + 1}]"]
        assert desc["lower"][j] < off - amp and off + amp < desc["upper"][j], (robot, j + 1)
    kinds = {c["kind"] for c in sc.claims}
    assert {"saturates_share", "lower", "lowest"} <= kinds


def test_robot_names_are_checked():
    with pytest.raises(Exception, match="robot must name a folder"):
        scenario_from_dict({"scenario": {"id": "x", "robot": "../Panda"}})


def test_a_robot_selects_its_folder_and_plant(tmp_path):
    assert robot_fmu_files("Panda")["Plant"] == "PandaArm.fmu"
    assert robot_fmu_files("MyArm")["Plant"] == "MyArm.fmu"  # build-fmu.sh's rule
    paths = fmu_paths(tmp_path, "Panda")
    assert paths["Plant"] == tmp_path / "Panda" / "PandaArm.fmu"
    assert paths["Controller"] == tmp_path / "Panda" / "SlidingModeController.fmu"
    # a folder that already is the robot's (it holds <Robot>Arm.fmu)
    (tmp_path / "PandaArm.fmu").write_bytes(b"")
    assert fmu_paths(tmp_path, "Panda")["Plant"] == tmp_path / "PandaArm.fmu"


def test_the_scenarios_stay_inside_the_joint_limits_with_the_descriptions_torque_limits(robot_dists):
    from fmpy import read_model_description

    for sc_id, (robot, n) in ROBOTS.items():
        sc = load_scenario(sc_id)
        desc = description(dist_dir(), robot)
        assert len(desc["effort"]) == n
        ctrl = sc.parameters["Controller"]
        assert ctrl["tau_max"] == desc["effort"] and ctrl["tau_min"] == [-x for x in desc["effort"]]
        md = read_model_description(str(robot_dists[robot] / "JointTrajectory.fmu"))
        start = {v.name: float(v.start) for v in md.modelVariables if v.start is not None and v.type == "Real"}
        traj = sc.parameters.get("Trajectory", {})
        assert set(traj) <= {"profile"}  # the FMU's default reference
        for j in range(n):
            amp, off = start[f"amplitude[{j + 1}]"], start[f"offset[{j + 1}]"]
            assert desc["lower"][j] < off - abs(amp) and off + abs(amp) < desc["upper"][j], (robot, j + 1)
        plant = read_model_description(str(robot_dists[robot] / f"{robot}Arm.fmu"))
        q0 = [float(v.start) for v in plant.modelVariables if v.name.startswith("q0[")]
        assert q0 == [start[f"offset[{j + 1}]"] for j in range(n)]  # at rest, mid-range


def test_the_uncertainty_is_what_the_scenario_files_say(robot_dists):
    from fmpy import read_model_description

    panda = load_scenario("beyond-panda").parameters["Plant"]
    assert panda["payload_mass"] == 2.0 and panda["armature"] == [0.1] * 4 + [0.0] * 3
    puma = load_scenario("beyond-puma560").parameters["Plant"]
    md = read_model_description(str(robot_dists["Puma560"] / "Puma560Arm.fmu"))
    default = [float(v.start) for v in md.modelVariables if v.name.startswith("armature[")]
    assert [number(a) for a in puma["armature"]] == pytest.approx([1.2 * a for a in default], rel=1e-15)
    assert puma["payload_mass"] == 2.0
    for sc_id in ROBOTS:
        ctrl = load_scenario(sc_id).parameters["Controller"]
        assert ctrl["nominal_payload_mass"] == 0.0  # the controllers do not know the payload


# ----- wiring and a short run -------------------------------------------------------------


@pytest.mark.parametrize("sc_id", list(ROBOTS))
def test_wiring_is_derived_for_n_joints(sc_id, robot_dists):
    robot, n = ROBOTS[sc_id]
    with ClosedLoop(robot=robot) as lp:
        assert lp.n_joints == n
        assert lp.components["Plant"].model == f"{robot}Arm"
        for role, comp in lp.components.items():
            assert fmu_role(comp.model_description) == role
        conns = {str(c) for c in lp.connections}
        assert len(conns) == 6 * n  # q, dq, q_ref, dq_ref, ddq_ref into the controller, tau into the plant
        for j in range(1, n + 1):
            assert f"Plant.q[{j}] -> Controller.q[{j}]" in conns
            assert f"Trajectory.ddq_ref[{j}] -> Controller.ddq_ref[{j}]" in conns
            assert f"Controller.tau[{j}] -> Plant.tau[{j}]" in conns
        assert not lp.wiring_problems


@pytest.mark.parametrize("sc_id", list(ROBOTS))
def test_a_short_run_gives_metrics_for_every_joint(sc_id, robot_dists):
    robot, n = ROBOTS[sc_id]
    sc = load_scenario(sc_id)
    exp = sc.experiment.replace(stop=STOP, t_ss=0.25)
    with ClosedLoop(robot=robot) as lp:
        res = run_scenario(lp, sc, "ASTSMC", experiment=exp, progress=False, time_components=True)
    m = res.metrics()
    assert len(m["joints"]) == n and all(set(PER_JOINT_KEYS) <= set(j) for j in m["joints"])
    assert all(np.isfinite(v) for j in m["joints"] for v in j.values())
    t = res["time"]
    ss = t >= 0.25 - 1e-12
    for j in range(1, n + 1):
        e = res[f"Plant.q_true[{j}]"] - res[f"Trajectory.q_ref[{j}]"]
        assert m["joints"][j - 1]["max_abs_e_ss"] == float(np.max(np.abs(e[ss])))
        assert m["joints"][j - 1]["tv_tau"] == pytest.approx(np.sum(np.abs(np.diff(res[f"Controller.tau[{j}]"]))))
    assert m["L_final"] is not None  # ASTSMC adapts L
    assert res.meta["parameters"]["Plant"]["payload_mass"] == 2.0
    walls = res.meta["step_wall_s"]
    assert set(walls) == {"Trajectory", "Controller", "Plant"} and all(w > 0 for w in walls.values())


def test_cli_runs_a_robot_scenario_and_plots_it(robot_dists, tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "astsmc_harness", "run", "beyond-panda", "--run", "ASTSMC", "--run", "CTC_PD"]
    cmd += ["--stop", str(STOP), "--plot", "--out", str(out), "--set", "Plant.payload_mass=1.5"]
    done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, env=dict(os.environ, ASTSMC_PROGRESS="0"))
    assert done.returncode == 0, done.stderr
    res = SimulationResult.from_csv(out / "CTC_PD.csv")
    assert len(res["time"]) == 501 and "Plant.q_true[7]" in res and "Plant.q_true[8]" not in res
    data = json.loads((out / "metrics.json").read_text())
    assert len(data["runs"]["ASTSMC"]["metrics"]["joints"]) == 7
    assert data["runs"]["CTC_PD"]["parameters"]["Plant"]["payload_mass"] == 1.5
    assert (out / "beyond_panda_joints.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"figure: {out / 'beyond_panda_joints.png'}" in done.stdout


# ----- the 7-joint figure -------------------------------------------------------------------


def synthetic(n: int, chatter: float, seed: int) -> SimulationResult:
    return synthetic_run(n, chatter, seed, settle=0.3, q_noise=1e-5)


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_the_7_joint_figure_is_readable(tmp_path, drawn):
    runs = {"smooth": synthetic(7, 0.01, 1), "wild": synthetic(7, 5.0, 2)}
    runs["copy"] = SimulationResult(dict(runs["smooth"].columns), {})
    figures.joints_figure(runs, {"smooth": "Smooth"}, tmp_path / "j.png", title="t", limits=[(-12.0, 12.0)] * 7)
    fig = drawn[-1]
    legend_ax, *panels = fig.axes
    assert len(panels) == 14 and not legend_ax.axison
    grid = np.array(panels).reshape(7, 2)
    # one legend for the figure, naming each run once (and the limits)
    assert [a for a in panels if a.get_legend() is not None] == []
    texts = [t.get_text() for t in legend_ax.get_legend().get_texts()]
    assert texts == ["Smooth", "wild", "copy (identical to Smooth)", "torque limits"]
    # units on every panel, the error scale said once per column
    for j in range(7):
        ax_e, ax_tau = grid[j]
        assert ax_e.get_ylabel() == f"e{j + 1} [mrad]" and ax_e.get_yscale() == "symlog"
        assert ax_tau.get_ylabel() == f"τ{j + 1} [N·m]"
        assert len(ax_e.get_yticks()) <= 7  # a symlog axis with a label on every decade is unreadable
        lines = {ln.get_label(): ln for ln in ax_tau.get_lines()}
        assert lines["Smooth"].get_zorder() > lines["wild"].get_zorder()  # the smooth torque on top
        copy = lines["copy (identical to Smooth)"]  # dashed on top of the run it repeats
        assert copy.get_linestyle() != "-" and copy.get_zorder() > lines["Smooth"].get_zorder()
    assert "symlog: linear for |e| < 1 mrad" in grid[0, 0].get_title()
    assert "[mrad]" in grid[0, 0].get_title() and "torque" in grid[0, 1].get_title()
    # one time axis: shared, labelled at the bottom only
    for ax in panels:
        assert ax.get_shared_x_axes().joined(ax, grid[0, 0])
    assert [ax.get_xlabel() for ax in grid[-1]] == ["t [s]", "t [s]"]
    assert all(
        ax.get_xlabel() == "" and not any(t.get_visible() for t in ax.get_xticklabels()) for ax in grid[:-1].flat
    )
    # nothing overlaps: each panel with its labels and ticks, and the legend
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # the saved layout, on a canvas of its own (the figure is closed)
    canvas.draw()
    renderer = canvas.get_renderer()
    boxes = [ax.get_tightbbox(renderer) for ax in panels] + [legend_ax.get_legend().get_window_extent(renderer)]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not _overlap(a, b)
    assert (tmp_path / "j.png").stat().st_size > 10_000


def with_tool(res: SimulationResult, scale: float) -> SimulationResult:
    """``res`` with a tool frame recorded: the tool ``scale`` mm off a fixed reference, and
    turned by ``scale`` mdeg about z."""
    t = res["time"]
    cols = dict(res.columns)
    angle = np.radians(1e-3 * scale * (1 + np.sin(t)))
    R = np.zeros((len(t), 3, 3))
    R[:, 0, 0] = R[:, 1, 1] = np.cos(angle)
    R[:, 0, 1], R[:, 1, 0], R[:, 2, 2] = -np.sin(angle), np.sin(angle), 1.0
    for i in range(3):
        cols[f"Trajectory.ee_position_ref[{i + 1}]"] = np.full(len(t), 0.5)
        cols[f"Plant.ee_position[{i + 1}]"] = 0.5 + (1e-3 * scale * (1 + np.sin(t)) if i == 0 else np.zeros(len(t)))
    for k in range(9):
        cols[f"Trajectory.ee_rotation_ref[{k + 1}]"] = np.full(len(t), float(k in (0, 4, 8)))
        cols[f"Plant.ee_rotation[{k + 1}]"] = R[:, k // 3, k % 3]
    return SimulationResult(cols, dict(res.meta))


def test_the_7_joint_figure_has_the_tool_in_its_own_row(tmp_path, drawn):
    runs = {"smooth": with_tool(synthetic(7, 0.01, 1), 0.05), "wild": with_tool(synthetic(7, 5.0, 2), 30.0)}
    figures.joints_figure(runs, {}, tmp_path / "j.png", title="t", limits=[(-12.0, 12.0)] * 7)
    fig = drawn[-1]
    legend_ax, *panels = fig.axes
    assert len(panels) == 16  # 7 joints x (error, torque), then the tool's position and orientation
    joints, (ax_p, ax_r) = np.array(panels[:14]).reshape(7, 2), panels[14:]
    assert ax_p.get_ylabel() == "‖p − p_ref‖ [mm]" and ax_r.get_ylabel() == "e_R [deg]"
    assert ax_p.get_yscale() == ax_r.get_yscale() == "symlog"
    assert "mm" in ax_p.get_title() and "deg" in ax_r.get_title()
    # the tool's row is at the top, under the legend, on the joints' time axis
    assert ax_p.get_position().y0 > joints[0, 0].get_position().y1
    assert ax_p.get_shared_x_axes().joined(ax_p, joints[0, 0])
    peak = max(float(np.max(ln.get_ydata())) for ln in ax_p.get_lines())
    assert peak == pytest.approx(60.0, rel=1e-3)  # 30 mm × (1 + sin t), t up to 2 s
    assert len(ax_p.get_yticks()) <= 7 and len(ax_r.get_yticks()) <= 7
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    boxes = [ax.get_tightbbox(renderer) for ax in panels] + [legend_ax.get_legend().get_window_extent(renderer)]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            assert not _overlap(a, b)


# ----- the report's section -----------------------------------------------------------------


def _section5(text: str) -> list[str]:
    """The report up to the section "Beyond the paper", without its wall times."""
    head = text.split("## Beyond the paper")[0].rstrip("\n")
    return [re.sub(r"\d+(\.\d+)? s\b", "_ s", line) for line in head.splitlines() if "commit" not in line]


def _no_walls(data):
    return json.loads(re.sub(r'"wall_time_s": [0-9.e-]+', '"wall_time_s": 0', json.dumps(data)))


def test_the_report_gets_the_section_and_section_5_stays_as_it_is(dist, robot_dists, tmp_path):
    from astsmc_harness.report.paper import paper

    kw = {"stop": STOP, "sweeps": False, "progress": False, "tools": False}
    with_arms = paper(tmp_path / "a", scenarios=["5.2", "beyond-panda"], **kw)
    alone = paper(tmp_path / "b", scenarios=["5.2"], **kw)
    text = with_arms.read_text(encoding="utf-8")
    assert "## Beyond the paper: 6- and 7-joint arms" in text
    beyond = text.split("## Beyond the paper")[1]
    assert "### Franka Emika Panda (7 joints): `beyond-panda`" in beyond
    assert "![beyond_panda_joints](figures/beyond_panda_joints.png)" in beyond
    assert (tmp_path / "a" / "figures" / "beyond_panda_joints.png").is_file()
    # the metrics table of Section 5's form: 5 laws x 7 joints
    rows = [
        line for line in beyond.splitlines() if re.match(r"\| (ASTSMC|ASTSMCSC|ANFTSMC|ANSMC|CTC-PD) \| \d \|", line)
    ]
    assert len(rows) == 35
    findings = [line for line in beyond.splitlines() if line.startswith("- **")]
    assert any(f.startswith("- **Accuracy.**") for f in findings) and all(re.search(r"\d", f) for f in findings)
    assert "ASTSMCSC" in beyond and "Summary over the robots and laws" in beyond
    assert "- **ASTSMCSC**: `beyond-panda` " in beyond and "Identical to ASTSMC on every robot" in beyond
    # Section 5 is the same with or without the robots (but for wall times and the commit line)
    assert _section5(text) == _section5(alone.read_text(encoding="utf-8"))
    for png in (tmp_path / "b" / "figures").glob("*.png"):
        assert png.read_bytes() == (tmp_path / "a" / "figures" / png.name).read_bytes()
    a = json.loads((tmp_path / "a" / "metrics.json").read_text())
    b = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert a["runs"] == b["runs"] == 3 and a["beyond"]["runs"] == 5
    assert _no_walls(a["scenarios"]) == _no_walls(b["scenarios"])
    assert len(a["beyond"]["scenarios"][0]["runs"]["ASTSMC"]["metrics"]["joints"]) == 7


# ----- SSP archives ---------------------------------------------------------------------------


def test_robot_archives_in_dist_are_valid(robot_dists):
    for sc in arm_scenarios():
        path = robot_dists[sc.robot] / f"{sc.slug}.ssp"
        assert path.is_file(), f"{path} missing: build-fmu.sh writes it (python -m astsmc_harness ssp --dist dist)"
        assert validate_ssp(path) == []
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
        assert f"resources/{sc.robot}Arm.fmu" in names and "resources/Plant.ssv" in names
        assert libcosim_ignored_parameters(path) == []  # libcosim runs the same scenario


@pytest.mark.parametrize("sc_id", list(ROBOTS) + list(SATURATION))
def test_robot_archive_runs_in_fmpy_and_libcosim_as_in_the_harness(sc_id, robot_dists, tmp_path):
    from astsmc_harness.core.crosscheck import fmpy_pairs, libcosim_pairs, max_rel_diff, run_fmpy, run_libcosim

    robot, n, *_ = ROBOTS.get(sc_id) or SATURATION[sc_id]
    sc = load_scenario(sc_id)
    path = build_ssp(sc, dist_dir(), tmp_path)
    assert validate_ssp(path) == []
    exp = sc.experiment.replace(stop=STOP)
    with ClosedLoop(robot=robot) as lp:
        run = sc.ssp["run"]
        zero = run_scenario(lp, sc, run, experiment=exp, master="jacobi", jacobi_init="zero", progress=False)
        ns = run_scenario(lp, sc, run, experiment=exp, master="jacobi", time_grid="ns", progress=False)
        names = {role: comp.names("output") for role, comp in lp.components.items()}
    out, _ = run_fmpy(path, exp.stop, exp.step)
    pairs = fmpy_pairs(out, zero, exp.n_steps)
    assert len(pairs) >= 12 * n
    worst, name = max_rel_diff(pairs)
    assert worst <= 1e-12, f"fmpy vs harness: {worst:.3e} in {name}"
    series, _ = run_libcosim(path, exp.stop, exp.step, names)
    pairs = libcosim_pairs(series, ns, exp.start, exp.step)
    assert len(pairs) >= 12 * n and min(len(p[1]) for p in pairs) >= exp.n_steps
    worst, name = max_rel_diff(pairs)
    assert worst <= 1e-12, f"libcosim vs harness: {worst:.3e} in {name}"


def test_a_folder_without_the_2_link_names_gets_its_roles_from_the_model_descriptions(robot_dists, tmp_path):
    """A user's robot folder (``build-fmu.sh --robot``) under ``--fmus DIR``: each role is the
    one FMU whose interface fits it, whatever the files are called."""
    for i, name in enumerate(["JointTrajectory.fmu", "SlidingModeController.fmu", "PandaArm.fmu"]):
        shutil.copy(robot_dists["Panda"] / name, tmp_path / f"fmu{i}.fmu")
    found = discover_roles(tmp_path)
    assert found == {
        "Trajectory": tmp_path / "fmu0.fmu",
        "Controller": tmp_path / "fmu1.fmu",
        "Plant": tmp_path / "fmu2.fmu",
    }
    with ClosedLoop(tmp_path) as lp:
        assert lp.n_joints == 7 and len(lp.connections) == 42
    shutil.copy(tmp_path / "fmu2.fmu", tmp_path / "fmu3.fmu")  # two plants: ambiguous, not guessed
    assert "Plant" not in discover_roles(tmp_path)


@pytest.mark.parametrize("sc_id", list(SATURATION))
def test_the_gains_table_puts_each_tuned_gain_beside_the_fmus_default(sc_id, robot_dists):
    import tomllib

    from astsmc_harness.core.formatting import fmt
    from astsmc_harness.report.outcomes import ScenarioOutcome, controller_defaults
    from astsmc_harness.report.robot_section import gain_rows

    laws = ("ASTSMC", "ASTSMCSC", "ANFTSMC", "ANSMC", "CTC_PD")

    robot, *_ = SATURATION[sc_id]
    sc = load_scenario(sc_id)
    tuned = [r for r in sc.runs if r.name.endswith("_tuned")]
    assert sorted(r.name for r in tuned) == sorted(f"{law}_tuned" for law in laws)
    with ClosedLoop(robot=robot) as loop:
        defaults = controller_defaults(loop)
    o = ScenarioOutcome(sc, runs={r.name: {"label": r.label or r.name} for r in tuned}, gain_defaults=defaults)
    header, rows = gain_rows(o)
    assert header[2:4] == ["default (the robot FMU's)", "tuned"]
    slug = {"ASTSMC": "astsmc", "ASTSMCSC": "astsmcsc", "ANFTSMC": "anftsmc", "ANSMC": "ansmc", "CTC_PD": "ctc-pd"}
    n = 0
    for r in tuned:
        law = r.name.removesuffix("_tuned")
        study = REPO / "astsmc_harness/studies/builtin" / f"tune-{robot.lower()}-sat-{slug[law]}.toml"
        searched = tomllib.loads(study.read_text())["tune"]["parameters"]
        gains = {k: v for k, v in r.set.items() if k != "Controller.controller"}
        assert set(gains) == set(searched)  # each tuned gain is one the study searched, within its box
        for key, value in gains.items():
            assert searched[key]["low"] <= value <= searched[key]["high"]
            name = key.split(".", 1)[1]
            row = next(x for x in rows if x[0] == (r.label or r.name) and x[1] == f"`{name}`")
            assert row[2] == fmt(defaults[f"{name}[1]"] if f"{name}[1]" in defaults else defaults[name])
            assert row[3] == fmt(value)
            n += 1
    assert len(rows) == n
