"""The SSP archives run in fmpy and libcosim and agree with the harness's Jacobi master.

What the harness does to run "the same" co-simulation as each tool is described in
:mod:`astsmc_harness.core.crosscheck` (fmpy: Jacobi with connections at 0 for the first step and
``t += h``; libcosim: Jacobi with consistent initial values on a nanosecond clock).

Stated tolerance for both: max |a − b| / (1 + |b|) ≤ 1e-12 over every recorded output. (The
closed loop is sensitive: a rounding-level change of the time grid alone moves q by ~1e-3 rad,
so only the same algorithm can agree this closely; measured: bit-identical.)
"""

import pytest

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.core.crosscheck import fmpy_pairs, libcosim_pairs, max_rel_diff, run_fmpy, run_libcosim
from astsmc_harness.core.ssp import build_ssp, libcosim_ignored_parameters, robot_scenarios, validate_ssp

TOL = 1e-12
ROBOT = [s.id for s in robot_scenarios()]


@pytest.fixture(scope="module")
def archives(dist, tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp")
    return {sc.id: build_ssp(sc, dist, out) for sc in robot_scenarios()}


@pytest.fixture(scope="module")
def loop(dist):
    with ClosedLoop(dist) as lp:
        yield lp


def _harness(loop, sc_id, **kw):
    sc = load_scenario(sc_id)
    return sc, run_scenario(loop, sc, sc.ssp["run"], master="jacobi", progress=False, **kw)


def test_archives_in_dist_are_valid(dist):
    for sc in robot_scenarios():
        path = dist / f"{sc.slug}.ssp"
        assert path.is_file(), f"{path} missing: build-fmu.sh writes it (python -m astsmc_harness ssp --dist dist)"
        assert validate_ssp(path) == []


@pytest.mark.parametrize("sc_id", ROBOT)
def test_fmpy_simulate_ssp_agrees_with_jacobi(sc_id, archives, loop):
    path = archives[sc_id]
    assert validate_ssp(path) == []
    sc, res = _harness(loop, sc_id, jacobi_init="zero", time_grid="accumulate")
    exp = sc.experiment
    out, _ = run_fmpy(path, exp.stop, exp.step)
    assert len(out) >= exp.n_steps
    pairs = fmpy_pairs(out, res, exp.n_steps)
    assert len(pairs) >= 30
    worst, name = max_rel_diff(pairs)
    assert worst <= TOL, f"fmpy vs harness: {worst:.3e} in {name}"


def _libcosim_cases():
    """5.4 selects its reference profile and controller through FMI Enumeration parameters,
    which libcosim (libcosimpy 0.0.6) drops from the model description: it cannot run that
    scenario at all. The selectors stay Enumerations, as the FMUs' interface specifies; the
    case is a strict expected failure, so it turns red the day libcosim applies them."""
    cases = []
    for sc in robot_scenarios():
        if sc.id.startswith("5.4"):
            reason = "libcosim ignores FMI 2.0 Enumeration variables (profile, controller)"
            cases.append(pytest.param(sc.id, marks=pytest.mark.xfail(reason=reason, strict=True)))
        else:
            cases.append(sc.id)
    return cases


@pytest.mark.parametrize("sc_id", _libcosim_cases())
def test_libcosim_agrees_with_jacobi(sc_id, archives, loop):
    path = archives[sc_id]
    ignored = libcosim_ignored_parameters(path)
    assert not ignored, (
        "libcosim drops FMI 2.0 Enumeration variables, so these parameters of the archive would not be "
        f"applied there and the run would be another scenario: {', '.join(ignored)} (declare the selectors as Integer)"
    )
    sc, res = _harness(loop, sc_id, jacobi_init="consistent", time_grid="ns")
    exp = sc.experiment
    names = {role: comp.names("output") for role, comp in loop.components.items()}
    series, _ = run_libcosim(path, exp.stop, exp.step, names)
    pairs = libcosim_pairs(series, res, exp.start, exp.step)
    assert len(pairs) >= 30 and min(len(p[1]) for p in pairs) >= exp.n_steps
    worst, name = max_rel_diff(pairs)
    assert worst <= TOL, f"libcosim vs harness: {worst:.3e} in {name}"
