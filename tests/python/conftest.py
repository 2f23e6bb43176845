"""Shared fixtures of the Python tests.

Nothing is skipped: a test that needs the built FMUs fails (with the command to build them)
when ``dist/`` lacks them. ``ASTSMC_DIST`` points the tests at another folder. The tests import
the installed package (``scripts/setup.sh`` installs it into ``.venv``), never the source tree
by path.

``ASTSMC_TEST_STOP`` (seconds) shortens the closed-loop runs of the "every scenario runs"
tests; by default they run the scenarios' own stop times.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import pytest

from astsmc_harness.core.paths import FMU_FILES, dist_dir

REPO = Path(__file__).resolve().parents[2]

# The harness looks for the FMUs in ./dist; the tests mean this repository's, from any folder.
os.environ.setdefault("ASTSMC_DIST", str(REPO / "dist"))


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def dist() -> Path:
    """The folder with the three built FMUs; fails (not skips) when one is missing."""
    d = dist_dir()
    missing = [name for name in FMU_FILES.values() if not (d / name).is_file()]
    if missing:
        pytest.fail(f"missing FMUs in {d}: {', '.join(missing)} — build them with ./build-fmu.sh", pytrace=False)
    return d


@pytest.fixture(scope="session")
def fmus(dist) -> dict[str, Path]:
    return {role: dist / name for role, name in FMU_FILES.items()}


@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib figures the harness's figure functions draw (still saved to their files)."""
    from astsmc_harness.core import plot_style

    figs = []
    save = plot_style.save_png

    def keep(fig, path):
        figs.append(fig)
        fig.canvas.draw()  # lay out while the figure is open
        return save(fig, path)

    monkeypatch.setattr(plot_style, "save_png", keep)
    return figs


@pytest.fixture(scope="session")
def test_stop() -> float | None:
    value = os.environ.get("ASTSMC_TEST_STOP")
    return float(value) if value else None


# ----- FMUs with a modelDescription only (for XML tests that need no binary) ------------------

_MD_HEAD = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{name}" guid="{{fake-{name}}}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{name}" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions>
{types}
  </TypeDefinitions>
  <ModelVariables>
{vars}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outputs}
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"""


def _fake_fmu(path: Path, name: str, variables: list[tuple], enums: dict[str, list[str]]) -> Path:
    types = "\n".join(
        f'    <SimpleType name="{t}"><Enumeration>'
        + "".join(f'<Item name="{it}" value="{i + 1}"/>' for i, it in enumerate(items))
        + "</Enumeration></SimpleType>"
        for t, items in enums.items()
    )
    lines, outputs = [], []
    for i, (vname, causality, vtype, start) in enumerate(variables):
        var = (
            "fixed"
            if causality == "parameter"
            else ("discrete" if vtype in ("Integer", "Enumeration") else "continuous")
        )
        if vtype == "Enumeration":
            body = f'<Enumeration declaredType="{start[0]}" start="{start[1]}"/>'
        elif causality == "output":
            body = f"<{vtype}/>"
        else:
            body = f'<{vtype} start="{start}"/>'
        extra = ' initial="calculated"' if causality == "output" else ""
        lines.append(
            f'    <ScalarVariable name="{vname}" valueReference="{i}" causality="{causality}" '
            f'variability="{var}"{extra}>{body}</ScalarVariable>'
        )
        if causality == "output":
            outputs.append(f'      <Unknown index="{i + 1}" dependencies=""/>')
    xml = _MD_HEAD.format(name=name, types=types, vars="\n".join(lines), outputs="\n".join(outputs))
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", xml)
    return path


@pytest.fixture
def fake_fmu_dir(tmp_path) -> Path:
    """Three FMU archives with only a modelDescription, mimicking the real interfaces."""
    d = tmp_path / "fake_dist"
    d.mkdir()
    traj = [("profile", "parameter", "Enumeration", ("Profile", 1))]
    for base in ("amplitude", "phase"):
        traj += [(f"{base}[{i}]", "parameter", "Real", 0.1) for i in (1, 2)]
    for base in ("q_ref", "dq_ref", "ddq_ref"):
        traj += [(f"{base}[{i}]", "output", "Real", None) for i in (1, 2)]
    ctrl = [("controller", "parameter", "Enumeration", ("Law", 1)), ("sigma", "parameter", "Real", 0.05)]
    ctrl += [(f"theta[{i}]", "parameter", "Real", 0.1) for i in (1, 2)]
    for base in ("q", "dq", "q_ref", "dq_ref", "ddq_ref"):
        ctrl += [(f"{base}[{i}]", "input", "Real", 0.0) for i in (1, 2)]
    for base in ("tau", "tau_cmd", "e", "s"):
        ctrl += [(f"{base}[{i}]", "output", "Real", None) for i in (1, 2)]
    ctrl += [("L", "output", "Real", None)]
    plant = [
        ("seed", "parameter", "Integer", 0),
        ("noise_q", "parameter", "Real", 0.0),
        ("disturbance", "parameter", "Enumeration", ("Disturbance", 2)),
    ]
    plant += [(f"q0[{i}]", "parameter", "Real", 0.0) for i in (1, 2)]
    for base in ("tau", "tau_ext"):
        plant += [(f"{base}[{i}]", "input", "Real", 0.0) for i in (1, 2)]
    for base in ("q", "dq", "q_true", "dq_true"):
        plant += [(f"{base}[{i}]", "output", "Real", None) for i in (1, 2)]
    _fake_fmu(d / FMU_FILES["Trajectory"], "JointTrajectory", traj, {"Profile": ["sinusoid", "exponential"]})
    _fake_fmu(
        d / FMU_FILES["Controller"],
        "SlidingModeController",
        ctrl,
        {"Law": ["ASTSMC", "ASTSMCSC", "ANFTSMC", "ANSMC", "CTC_PD"]},
    )
    _fake_fmu(d / FMU_FILES["Plant"], "TwoLinkArm", plant, {"Disturbance": ["none", "paper_5_2"]})
    return d
