"""The SSP archives run by other tools, against the harness's own masters.

How each tool runs an archive (read from their sources) fixes what the harness must do to
run the same co-simulation:

* ``fmpy.ssp.simulate_ssp`` ignores the SSD's parameter bindings (we pass the archive's own
  parameter sets, :func:`~astsmc_harness.core.ssp.fmpy_parameter_set`), starts every connection at
  0 for the first step, then steps all FMUs (Jacobi) with ``t += h``; the row it records at
  ``t_k`` holds the outputs *after* the step, i.e. at ``t_{k+1}``. Harness: Jacobi,
  ``jacobi_init="zero"``, time grid ``accumulate``; fmpy's row ``k`` is the harness's ``k+1``.
* libcosim applies the component-level parameter sets (but drops FMI 2.0 Enumeration
  variables), propagates initial values through the connections in initialization mode (as
  many passes as FMUs), then steps all FMUs (Jacobi) on an integer-nanosecond clock, each step
  being the difference of two clock values. Harness: Jacobi, ``jacobi_init="consistent"``,
  time grid ``ns``.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .closed_loop import ClosedLoop, run_scenario
from .results import SimulationResult
from .ssp import build_ssp, fmpy_parameter_set, libcosim_ignored_parameters


def max_abs_diff(pairs) -> tuple[float, str]:
    """Largest |a − b| over ``(name, a, b)`` triples, with the name where it occurs."""
    worst, name = 0.0, ""
    for n, a, b in pairs:
        d = np.abs(np.asarray(a, float) - np.asarray(b, float))
        err = float(np.max(d)) if d.size else 0.0
        if not np.isfinite(err):
            return float("inf"), n
        if err > worst:
            worst, name = err, n
    return worst, name


def max_rel_diff(pairs) -> tuple[float, str]:
    """Largest |a − b| / (1 + |b|) over ``(name, a, b)`` triples."""
    return max_abs_diff(
        (n, np.asarray(a, float) / (1.0 + np.abs(b)), np.asarray(b, float) / (1.0 + np.abs(b))) for n, a, b in pairs
    )


def run_fmpy(path: str | Path, stop: float, step: float):
    """``fmpy.ssp.simulate_ssp`` on the archive with its own parameter sets; (array, wall s)."""
    from fmpy.ssp.simulation import simulate_ssp

    t0 = time.perf_counter()
    out = simulate_ssp(str(path), stop_time=stop, step_size=step, parameter_set=fmpy_parameter_set(path))
    return out, time.perf_counter() - t0


def fmpy_pairs(out, res: SimulationResult, n: int):
    """Aligned (name, fmpy, harness) for every harness output fmpy recorded (row k ↔ k+1)."""
    names = [c for c in out.dtype.names if c != "time" and c in res.columns]
    return [(c, out[c][:n], res[c][1 : n + 1]) for c in names]


def run_libcosim(path: str | Path, stop: float, step: float, names_by_slave: Mapping[str, list[str]]):
    """libcosimpy ``CosimExecution.from_ssp_file`` with a time-series observer on the given
    Real variables; returns ``({"Slave.var": (time s, values)}, wall s)``."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    n = int(round(stop / step))
    t0 = time.perf_counter()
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
            if not obs.start_time_series(idx, v.reference, CosimVariableType.REAL):
                raise RuntimeError(f"libcosim: cannot observe {slave}.{name}")
    if not ex.simulate_until(int(round(stop * 1e9))):
        raise RuntimeError("libcosim: simulate_until failed")
    series = {}
    for col, (idx, ref) in refs.items():
        times, _steps, values = obs.time_series_real_samples(idx, ref, from_step=0, sample_count=n + 1)
        series[col] = (np.asarray(times) / 1e9, np.asarray(values))
    return series, time.perf_counter() - t0


def libcosim_pairs(series, res: SimulationResult, start: float, step: float):
    pairs = []
    for col, (times, values) in series.items():
        idx = np.rint((times - start) / step).astype(int)
        if np.any(np.abs(times - res["time"][idx]) > 1e-9):
            raise AssertionError(f"libcosim sample times of {col} are off the harness grid")
        pairs.append((col, values, res[col][idx]))
    return pairs


def crosscheck(scenario, loop: ClosedLoop, fmu_dir: str | Path | None = None, tools: bool = True) -> dict:
    """Measured agreement of the scenario's SSP run: Gauss–Seidel vs Jacobi, fmpy and libcosim
    vs the harness's matching Jacobi master. Differences are max |a − b| over all outputs."""
    sc = scenario
    run = sc.ssp.get("run", sc.runs[0].name)
    exp = sc.experiment
    out: dict = {"scenario": sc.id, "run": run}
    gs = run_scenario(loop, sc, run, progress=False)
    jc = run_scenario(loop, sc, run, master="jacobi", progress=False)
    q = [c for c in gs.names if c.startswith("Plant.q_true[")]
    out["gs_vs_jacobi_q"] = max_abs_diff((c, gs[c], jc[c]) for c in q)[0]
    out["gs_rms_e_ss"] = [j["rms_e_ss"] for j in gs.metrics()["joints"]]
    out["jacobi_rms_e_ss"] = [j["rms_e_ss"] for j in jc.metrics()["joints"]]
    if not tools:
        return out
    with tempfile.TemporaryDirectory(prefix="astsmc_xcheck_") as tmp:
        path = build_ssp(sc, fmu_dir, tmp)
        jz = run_scenario(loop, sc, run, master="jacobi", jacobi_init="zero", progress=False)
        arr, wall = run_fmpy(path, exp.stop, exp.step)
        out["fmpy_vs_jacobi_zero"] = max_abs_diff(fmpy_pairs(arr, jz, exp.n_steps))[0]
        out["fmpy_vs_jacobi_consistent_q"] = max_abs_diff(p for p in fmpy_pairs(arr, jc, exp.n_steps) if p[0] in q)[0]
        out["fmpy_wall_s"] = wall
        ignored = libcosim_ignored_parameters(path)
        out["libcosim_ignored"] = ignored
        jns = run_scenario(loop, sc, run, master="jacobi", time_grid="ns", progress=False)
        names = {role: comp.names("output") for role, comp in loop.components.items()}
        series, wall = run_libcosim(path, exp.stop, exp.step, names)
        out["libcosim_vs_jacobi_ns"] = max_abs_diff(libcosim_pairs(series, jns, exp.start, exp.step))[0]
        out["libcosim_wall_s"] = wall
        out["ns_vs_accumulate_grid_q"] = max_abs_diff((c, jns[c], jc[c]) for c in q)[0]
    return out
