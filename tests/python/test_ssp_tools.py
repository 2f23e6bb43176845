"""The SSP archives run in fmpy and libcosim and agree with the harness's Jacobi master.

How each tool runs the archive (read from their sources) fixes what the harness must do to
run "the same" co-simulation:

* ``fmpy.ssp.simulate_ssp`` ignores the SSD's parameter bindings (we pass the archive's own
  parameter sets, see ``fmpy_parameter_set``), starts every connection at 0 for the first step,
  then steps all FMUs (Jacobi) with ``t += h``; the row it records at ``t_k`` holds the outputs
  *after* the step, i.e. at ``t_{k+1}``. Harness: Jacobi, ``jacobi_init="zero"``, time grid
  ``accumulate``, compared row ``k+1`` against fmpy's row ``k``.
* libcosim applies the component-level parameter sets, propagates initial values through the
  connections in initialization mode (as many passes as FMUs), then steps all FMUs (Jacobi) on
  an integer-nanosecond clock. Harness: Jacobi, ``jacobi_init="consistent"``, time grid ``ns``.

Stated tolerance for both: max |a − b| / (1 + |b|) ≤ 1e-12 over every recorded output.
"""

from pathlib import Path

import numpy as np
import pytest

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.ssp import build_ssp, fmpy_parameter_set, libcosim_ignored_parameters, robot_scenarios, validate_ssp

TOL = 1e-12
ROBOT = [s.id for s in robot_scenarios()]


def _worst(pairs):
    worst, name = 0.0, ""
    for n, a, b in pairs:
        err = float(np.max(np.abs(a - b) / (1.0 + np.abs(b))))
        if err > worst or not np.isfinite(err):
            worst, name = err, n
    return worst, name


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
        assert path.is_file(), f"{path} missing: build-fmu.sh writes it (python -m astsmc_harness.ssp --dist dist)"
        assert validate_ssp(path) == []


@pytest.mark.parametrize("sc_id", ROBOT)
def test_fmpy_simulate_ssp_agrees_with_jacobi(sc_id, archives, loop):
    from fmpy.ssp.simulation import simulate_ssp

    path = archives[sc_id]
    assert validate_ssp(path) == []
    sc, res = _harness(loop, sc_id, jacobi_init="zero", time_grid="accumulate")
    exp = sc.experiment
    out = simulate_ssp(str(path), stop_time=exp.stop, step_size=exp.step, parameter_set=fmpy_parameter_set(path))
    n = exp.n_steps
    assert len(out) >= n
    names = [c for c in out.dtype.names if c in res.columns and c != "time"]  # outputs (fmpy also lists inputs)
    assert len(names) >= 30
    worst, name = _worst((c, out[c][:n], res[c][1:n + 1]) for c in names)
    assert worst <= TOL, f"fmpy vs harness: {worst:.3e} in {name}"


def _libcosim_run(path: Path, stop: float, step: float, names_by_slave):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)

    n = int(round(stop / step))
    ex = CosimExecution.from_ssp_file(str(path), step_size=int(round(step * 1e9)))
    obs = CosimObserver.create_time_series(buffer_size=n + 10)  # the default keeps 10 000 samples
    ex.add_observer(obs)
    refs = {}
    for slave, names in names_by_slave.items():
        idx = ex.slave_index_from_instance_name(slave)
        by_name = {v.name.decode() if isinstance(v.name, bytes) else v.name: v for v in ex.slave_variables(idx)}
        for name in names:
            v = by_name[name]
            refs[f"{slave}.{name}"] = (idx, v.reference)
            assert obs.start_time_series(idx, v.reference, CosimVariableType.REAL)
    assert ex.simulate_until(int(round(stop * 1e9)))
    series = {}
    for col, (idx, ref) in refs.items():
        times, steps, values = obs.time_series_real_samples(idx, ref, from_step=0, sample_count=n + 1)
        series[col] = (np.asarray(times) / 1e9, np.asarray(steps), np.asarray(values))
    return ex, series


@pytest.mark.parametrize("sc_id", ROBOT)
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
    ex, series = _libcosim_run(path, exp.stop, exp.step, names)
    pairs = []
    for col, (times, steps, values) in series.items():
        # align libcosim's samples with the harness's grid by time
        idx = np.rint((times - exp.start) / exp.step).astype(int)
        assert np.all(np.abs(times - res["time"][idx]) < 1e-9)
        pairs.append((col, values, res[col][idx]))
    assert min(len(p[1]) for p in pairs) >= exp.n_steps
    worst, name = _worst(pairs)
    assert worst <= TOL, f"libcosim vs harness: {worst:.3e} in {name}"
