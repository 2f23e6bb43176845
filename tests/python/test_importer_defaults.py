"""Every FMU and SSP archive in dist/ runs under an importer's defaults.

- ``fmpy.simulate_fmu(path)`` with no options at all, for each of the three FMUs (fmpy picks
  the DefaultExperiment's stop time and an output interval of its own, 32 ms for 20 s);
- ``fmpy.ssp.simulation.simulate_ssp(path)`` with no ``step_size``: fmpy reads no
  DefaultExperiment from the SSD and runs 0 to 1 s in steps of 10 ms (``stop_time * 1e-2``),
  with the FMUs' defaults (it applies no parameter binding) or with the archive's own
  parameter sets passed in;
- the closed loop at communication steps of 0.5, 1, 3, 32 and 100 ms (the controller samples
  every 1 ms whatever the step): every step is taken and every value stays finite; the loop
  tracks where the plant's torque is refreshed often enough (up to 3 ms here);
- ``fmi2ExitInitializationMode`` of the controller returns fmi2OK (strict importers such as
  OMSimulator stop on anything else) while the gain-condition finding reaches the logger as a
  warning;
- every SSD names its system, its components and itself with identifiers
  (``[A-Za-z_][A-Za-z0-9_]*``), which OMSimulator's import requires.
"""

from __future__ import annotations

import math
import re
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from lxml import etree

from astsmc_harness.core.fmu import FmuComponent
from astsmc_harness.core.paths import FMU_FILES
from astsmc_harness.core.ssp import NS, fmpy_parameter_set, robot_scenarios, validate_ssp

SSP_SLUGS = [sc.slug for sc in robot_scenarios()]


def _finite_columns(res) -> list[str]:
    """Names of the numeric columns of a result that hold a NaN or an infinity."""
    bad = []
    for name in res.dtype.names:
        col = np.asarray(res[name], dtype=float)
        if not np.all(np.isfinite(col)):
            bad.append(name)
    return bad


def test_every_fmu_and_archive_is_covered(dist):
    assert sorted(p.name for p in dist.glob("*.fmu")) == sorted(FMU_FILES.values())
    assert sorted(p.stem for p in dist.glob("*.ssp")) == sorted(SSP_SLUGS)


@pytest.mark.parametrize("name", sorted(FMU_FILES.values()))
def test_simulate_fmu_with_no_options(dist, name):
    path = str(dist / name)
    stop = fmpy.read_model_description(path).defaultExperiment.stopTime
    res = fmpy.simulate_fmu(path)
    assert res["time"][0] == 0.0
    assert res["time"][-1] == pytest.approx(float(stop), abs=1e-9)
    assert len(res) > 100
    assert _finite_columns(res) == []


@pytest.mark.parametrize("slug", SSP_SLUGS)
def test_simulate_ssp_with_no_step_size(dist, slug):
    res = simulate_ssp(str(dist / f"{slug}.ssp"))
    # fmpy's defaults: stop 1 s, step 10 ms, a row before each step.
    assert len(res) == 100
    assert res["time"][-1] == pytest.approx(0.99, abs=1e-9)
    assert _finite_columns(res) == []


@pytest.mark.parametrize("slug", SSP_SLUGS)
def test_simulate_ssp_with_the_archives_parameters_and_no_step_size(dist, slug):
    path = dist / f"{slug}.ssp"
    res = simulate_ssp(str(path), parameter_set=fmpy_parameter_set(path))
    assert len(res) == 100
    assert _finite_columns(res) == []
    if slug.startswith("5.4"):
        # The archive's limits of +-35 N.m were applied, and bind.
        tau = np.concatenate([res[f"Controller.tau[{i}]"] for i in (1, 2)])
        assert float(np.max(np.abs(tau))) == 35.0
    else:
        # The loop is closed and tracking: the error at 1 s is far below the initial 0.2 rad.
        e = [res[f"Plant.q_true[{i}]"][-1] - res[f"Trajectory.q_ref[{i}]"][-1] for i in (1, 2)]
        assert max(abs(x) for x in e) < 0.05, e


STEPS = [0.5e-3, 1e-3, 3e-3, 32e-3, 0.1]


@pytest.mark.parametrize("h", STEPS, ids=[f"{1e3 * h:g}ms" for h in STEPS])
def test_the_closed_loop_runs_at_any_communication_step(dist, h):
    path = dist / "5.2-robustness.ssp"
    stop = 2.0
    res = simulate_ssp(str(path), stop_time=stop, step_size=h, parameter_set=fmpy_parameter_set(path))
    # fmpy adds h to the time until it reaches the stop time: one row more where that rounds low.
    assert len(res) in (round(stop / h), round(stop / h) + 1)
    assert _finite_columns(res) == []
    if h <= 3e-3:
        # Tracking over the second second: the 5.2 error starts at 0.2 rad and is below
        # 2.3e-3 rad there at these steps. (Longer steps hold the plant's torque and the
        # controller's measurement for the whole step: fmpy's master, which also delays
        # every connection by one step, loses track at 32 ms within 20 s and at 100 ms
        # within 2 s; docs/controller.md has the numbers.)
        late = res["time"] >= 1.0
        e = np.concatenate([res[f"Plant.q_true[{i}]"][late] - res[f"Trajectory.q_ref[{i}]"][late] for i in (1, 2)])
        assert float(np.max(np.abs(e))) < 5e-3


def test_exit_initialization_returns_ok_and_logs_the_finding(dist):
    c = FmuComponent("Controller", dist / FMU_FILES["Controller"])
    try:
        c.setup(0.0, None)
        c.enter_initialization()
        status = c.slave.exitInitializationMode()
        assert status == 0, f"fmi2ExitInitializationMode returned {status}, not fmi2OK"
        warnings = [m for m in c.log if m.startswith("[Warning] gain condition (11)")]
        assert len(warnings) == 1 and "VIOLATED" in warnings[0], list(c.log)
        assert not math.isnan(c.get_values(["L"])["L"])
    finally:
        c.close()


IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _ssd(path):
    with zipfile.ZipFile(path) as zf:
        return etree.fromstring(zf.read("SystemStructure.ssd"))


@pytest.mark.parametrize("slug", SSP_SLUGS)
def test_every_ssd_name_is_an_identifier(dist, slug):
    root = _ssd(dist / f"{slug}.ssp")
    ssd = f"{{{NS['ssd']}}}"
    named = [root, *root.iter(f"{ssd}System"), *root.iter(f"{ssd}Component")]
    assert len(named) == 5  # the SSD, one system, three components
    names = [el.get("name") for el in named]
    for c in root.iter(f"{ssd}Connection"):
        names += [c.get("startElement"), c.get("endElement")]
    bad = [n for n in names if not (n and IDENT.fullmatch(n))]
    assert bad == []
    assert root.get("name") == "astsmc_" + slug.replace("-", "_").replace(".", "_")


def test_the_validator_refuses_a_name_that_is_not_an_identifier(dist, tmp_path):
    src = dist / "5.2-robustness.ssp"
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "SystemStructure.ssd":
                data = data.replace(b'name="astsmc_5_2_robustness"', b'name="astsmc-5.2-robustness"', 1)
                assert b"astsmc-5.2-robustness" in data
            zout.writestr(item, data)
    assert validate_ssp(src) == []
    assert validate_ssp(bad) == ["SystemStructureDescription name 'astsmc-5.2-robustness' is not an identifier"]
