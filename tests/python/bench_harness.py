"""Benchmark of the fmpy harness on scenario 5.2 against what else would run the same loop.

    .venv/bin/python tests/python/bench_harness.py [--rust-json FILE] [--numpy-stop 20] [--json out.json]

A script, not a test (pytest collects ``test_*.py`` only; nothing here asserts a time). On the
same 20 s, 1 ms closed loop of scenario 5.2 (ASTSMC, ANFTSMC, ANSMC), it times:

* the harness: ``run_scenario`` (Gauss–Seidel, recording every output, as ``run 5.2`` does;
  also without recording), its stepping loop only;
* (i) a plain NumPy implementation of the same closed loop written below (arm of eq. (37),
  RK4 with 10 sub-steps, the three laws): what a researcher would otherwise write;
* (ii) ``fmpy.ssp.simulate_ssp`` and libcosimpy on ``dist/5.2-robustness.ssp`` (its ASTSMC
  run), libcosim with no observer and with a time-series observer of every output (its
  set-up, loading the three FMUs, timed apart; libcosim's own threads are counted);
* (iii) fmpy's per-call floor: the harness's FMI calls of one communication step (three
  ``fmi2GetReal`` of 6, 9 and 16 values, two ``fmi2SetReal`` of 10 and 2 values, three
  ``fmi2DoStep``), made in a bare loop on three instances of the trivial ``Feedthrough``
  model, through the same fmpy-loaded function pointers the harness uses (raw), and through
  fmpy's ``FMU2Slave.getReal/setReal/doStep`` (the API a script would use);
* the same calls in a bare loop on the three real FMUs: calls only, with the harness's
  exchange (``numpy.take`` into the input buffers), and with a zero-copy exchange (inputs set
  straight from the row of outputs, value references listed in row order), which separates
  the harness's own bookkeeping from the cost of the calls;
* the Rust side, read from ``cargo bench --bench fmu_step -- --json`` (run here unless
  ``--rust-json`` gives its output): the pure-Rust loop and the loop of the three FMUs through
  the C API, and the native cost of the Feedthrough calls.

Times are the process's CPU time (``time.process_time``: on a shared machine, waiting for a
core is not counted; libcosim's worker threads are counted), median of ``--repeat`` runs; wall
times are printed next to them.

Ratios reported, against the issue's goals: the Rust loop vs the NumPy loop (goal ≥ 1000×);
the harness vs the per-call floor (goal ≤ 1.3×), raw and with the FMUs' own native time
(measured in Rust) taken out of both sides, so that what is compared is the Python side of
the same calls.

The Feedthrough FMU is packaged in a temporary folder from ``fmu-meta xml Feedthrough``
(``cargo run --release --bin fmu-meta``) and the binary inside ``dist/JointTrajectory.fmu``.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

from astsmc_harness import ClosedLoop, load_scenario, run_scenario
from astsmc_harness.core.fmu import FmuComponent
from astsmc_harness.core.paths import dist_dir

REPO = Path(__file__).resolve().parents[2]

LAWS = ("ASTSMC", "ANFTSMC", "ANSMC")
SSP = "5.2-robustness.ssp"


# ----- timing ---------------------------------------------------------------------------------


def timed(f, repeat: int):
    """(median CPU s, median wall s, last result) of ``repeat`` calls of ``f``."""
    cpu, wall, out = [], [], None
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        out = f()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return statistics.median(cpu), statistics.median(wall), out


def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = " ".join(Path("/proc/loadavg").read_text().split()[:3]) if Path("/proc/loadavg").exists() else "?"
    import fmpy

    return {
        "cpu": cpu,
        "nproc": os.cpu_count(),
        "load": load,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "fmpy": fmpy.__version__,
    }


# ----- (i) the closed loop in plain NumPy ---------------------------------------------------------

TRUE_ARM = (0.5, 1.5, 1.0, 0.8, 5.0, 5.0, 9.8)  # m1, m2, l1, l2, J1, J2, g
NOMINAL_ARM = (0.3, 1.0, 1.0, 0.8, 3.0, 3.0, 9.8)


def arm_terms(p, q, dq):
    """M, C, G of the consistent 2-link arm (docs/plant.md)."""
    m1, m2, l1, l2, J1, J2, g = p
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    m12 = m2 * l2**2 + m2 * l1 * l2 * c2
    M = np.array([[(m1 + m2) * l1**2 + m2 * l2**2 + 2 * m2 * l1 * l2 * c2 + J1, m12], [m12, m2 * l2**2 + J2]])
    h = m2 * l1 * l2 * s2
    C = h * np.array([[-dq[1], -(dq[0] + dq[1])], [dq[0], 0.0]])
    c12 = np.cos(q[0] + q[1])
    G = g * np.array([(m1 + m2) * l1 * np.cos(q[0]) + m2 * l2 * c12, m2 * l2 * c12])
    return M, C, G


def disturbance(t):
    hf = 0.5 * np.sin(200 * np.pi * t)
    return np.array([8 * np.sin(t) + hf, 6 * np.cos(2 * t) + hf])


def arm_rhs(t, x, tau):
    q, dq = x[:2], x[2:]
    M, C, G = arm_terms(TRUE_ARM, q, dq)
    ddq = np.linalg.solve(M, tau + disturbance(t) - C @ dq - G)
    return np.concatenate([dq, ddq])


def plant_step(t, x, tau, h, n=10):
    """Classical RK4, ``n`` equal sub-steps over the communication step, torque held."""
    dt = h / n
    for i in range(n):
        ti = t + i * dt
        k1 = arm_rhs(ti, x, tau)
        k2 = arm_rhs(ti + dt / 2, x + dt / 2 * k1, tau)
        k3 = arm_rhs(ti + dt / 2, x + dt / 2 * k2, tau)
        k4 = arm_rhs(ti + dt, x + dt * k3, tau)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def reference(t):
    A, w, phi = np.array([0.5, 0.4]), 2 * np.pi * 0.1, np.array([np.pi / 2, 0.0])
    s, c = np.sin(w * t + phi), np.cos(w * t + phi)
    return A * s, A * w * c, -A * w * w * s


def surface(e, de, alpha=0.5, theta=0.1, hbar1=1.0, hbar2=1.0):
    """s of eq. (2) and the derivative of its terminal term, eqs. (3), (6)."""
    ae = np.abs(e)
    p = ae ** (1 - alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.pi / 2 * p / theta
        outer = p >= theta
        wp = np.where(outer, hbar2 * np.sign(e) * ae**alpha, hbar2 * np.sin(x) * np.sign(e) * ae**alpha)
        sinc = np.where(x == 0, 1.0, np.sin(x) / np.where(x == 0, 1.0, x))
        wp_dot = np.where(
            outer,
            alpha * hbar2 * de / np.where(p == 0, 1.0, p),
            hbar2 * de * (np.pi / (2 * theta)) * (alpha * sinc + (1 - alpha) * np.cos(x)),
        )
    return de + hbar1 * e + wp, wp_dot


class NominalLaw:
    """A law of the paper as computed torque on the nominal arm: the law gives the acceleration
    ``v`` (and advances its adaptive state by ``h``), the torque is C0 dq + G0 + M0 v, clipped."""

    def torque(self, q, dq, qr, dqr, ddqr, h):
        v = self.acceleration(q, dq, q - qr, dq - dqr, ddqr, h)
        M0, C0, G0 = arm_terms(NOMINAL_ARM, q, dq)
        return np.clip(C0 @ dq + G0 + M0 @ v, -1e6, 1e6)

    def acceleration(self, q, dq, e, de, ddqr, h):
        raise NotImplementedError


class Astsmc(NominalLaw):
    """Eq. (7) with the adaptive law (8), Table 1 gains, sigma = 0.05."""

    def __init__(self):
        self.delta, self.L = np.zeros(2), 1.0

    def acceleration(self, q, dq, e, de, ddqr, h):
        s, wp_dot = surface(e, de)
        L = self.L
        Ldot = 10.0 * np.sign(np.linalg.norm(s) - 0.05) if L >= 0.1 else 2.0
        v = ddqr - de - wp_dot - np.sqrt(L) * np.sqrt(np.abs(s)) * np.sign(s) - L * s - Ldot / L * s + self.delta
        self.delta = self.delta + h * (-L * np.sign(s) - L * L * s)
        self.L = L + h * Ldot
        return v


class Anftsmc(NominalLaw):
    """Eq. (38), Table 1 gains."""

    def __init__(self):
        self.b = np.zeros(3)

    def acceleration(self, q, dq, e, de, ddqr, h):
        l1, l2, b1, b2, hh, lam = 0.1, 0.1, 2.0, 1.5, 5.0, np.array([50.0, 50.0, 20.0])
        sig = lambda x, a: np.abs(x) ** a * np.sign(x)  # noqa: E731
        s = e + l1 * sig(e, b1) + l2 * sig(de, b2)
        nq, ndq = np.linalg.norm(q), np.linalg.norm(dq)
        eq = np.abs(de) ** (2 - b2) * (1 + b1 * l1 * np.abs(e) ** (b1 - 1)) * np.sign(de) / (b2 * l2)
        gain = self.b[0] + self.b[1] * nq + self.b[2] * ndq**2
        v = ddqr - eq - hh * s - gain * np.sign(s)
        common = np.linalg.norm(s) * np.linalg.norm(de) ** (b2 - 1)
        self.b = self.b + h * lam * common * np.array([1.0, nq, ndq**2])
        return v


class Ansmc(NominalLaw):
    """Eq. (39) as read in docs/paper-notes.md, Table 1 gains."""

    def __init__(self):
        self.delta = np.zeros(2)

    def acceleration(self, q, dq, e, de, ddqr, h):
        rho, G, vs1, vs2 = 5.0, 1.0, 20.0, 10.0
        s = G * (de + rho * e)
        v = ddqr - rho * de + G * (-vs1 * s - self.delta * np.sign(s))
        self.delta = self.delta + h * vs2 * np.linalg.norm(G * s)
        return v


def numpy_loop(law: str, stop: float, h: float = 1e-3):
    """The 5.2 loop: returns (time, q, tau) at every communication point."""
    ctrl = {"ASTSMC": Astsmc, "ANFTSMC": Anftsmc, "ANSMC": Ansmc}[law]()
    n = int(round(stop / h))
    x = np.array([0.7, -0.1, 0.0, 0.0])
    ts, qs, taus = np.empty(n), np.empty((n, 2)), np.empty((n, 2))
    t = 0.0
    for k in range(n):
        qr, dqr, ddqr = reference(t)
        tau = ctrl.torque(x[:2], x[2:], qr, dqr, ddqr, h)
        ts[k], qs[k], taus[k] = t, x[:2], tau
        x = plant_step(t, x, tau, h)
        t += h
    return ts, qs, taus


# ----- (iii) the per-call floor on Feedthrough -------------------------------------------------------


def feedthrough_fmu(dist: Path, out_dir: Path) -> Path:
    xml = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "--bin", "fmu-meta", "--", "xml", "Feedthrough"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    with zipfile.ZipFile(dist / "JointTrajectory.fmu") as z:
        so = z.read("binaries/linux64/JointTrajectory.so")
    path = out_dir / "Feedthrough.fmu"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", xml)
        z.writestr("binaries/linux64/Feedthrough.so", so)
    return path


#: The harness's calls per Gauss-Seidel step (astsmc_harness/core/closed_loop.py): (role, kind, n values).
GS_CALLS = [("traj", "get", 6), ("plant", "get", 9), ("ctrl", "set", 10), ("ctrl", "get", 16), ("plant", "set", 2)]


def floor_raw(comps: dict, n: int, h: float, t: float) -> float:
    """The harness's calls of ``n`` steps from ``t``, bare, through fmpy's loaded function
    pointers; returns the time reached."""
    ft_in = [comps["traj"].vr(f"u[{i + 1}]") for i in range(10)]
    ft_out = [comps["traj"].vr(f"y[{i + 1}]") for i in range(10)]
    calls = []
    for role, kind, m in GS_CALLS:
        c = comps[role]
        vrs = (ctypes.c_uint * m)(*[(ft_out if kind == "get" else ft_in)[i % 10] for i in range(m)])
        buf = np.zeros(m)
        calls.append(
            (
                c._fn["fmi2GetReal"] if kind == "get" else c._fn["fmi2SetReal"],
                c._c,
                vrs,
                m,
                buf.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                buf,
            )
        )
    (
        (g1, c1, v1, n1, p1, _),
        (g2, c2, v2, n2, p2, _),
        (s3, c3, v3, n3, p3, _),
        (g4, c4, v4, n4, p4, _),
        (s5, c5, v5, n5, p5, _),
    ) = calls
    steps = [(comps[r]._fn["fmi2DoStep"], comps[r]._c) for r in ("traj", "ctrl", "plant")]
    (d1, e1), (d2, e2), (d3, e3) = steps
    for _ in range(n):
        if g1(c1, v1, n1, p1) or g2(c2, v2, n2, p2) or s3(c3, v3, n3, p3) or g4(c4, v4, n4, p4) or s5(c5, v5, n5, p5):
            raise RuntimeError("a get/set call failed")
        if d1(e1, t, h, 1) or d2(e2, t, h, 1) or d3(e3, t, h, 1):
            raise RuntimeError("fmi2DoStep failed")
        t += h
    return t


def bare_real(comps: dict, n: int, h: float, t: float, exchange: bool) -> float:
    """The harness's calls of ``n`` steps from ``t`` on the three real FMUs, in a bare loop;
    with ``exchange``, the outputs are also copied to the inputs as the harness does (one
    ``numpy.take`` per target into the buffer that is set)."""
    tr, ct, pl = comps["Trajectory"], comps["Controller"], comps["Plant"]
    c_p = ctypes.POINTER(ctypes.c_double)

    def buffers(comp, names):
        vrs = (ctypes.c_uint * len(names))(*[comp.vr(x) for x in names])
        buf = np.zeros(len(names))
        return vrs, len(names), buf, buf.ctypes.data_as(c_p)

    t_out, p_out, c_out = (buffers(c, c.names("output")) for c in (tr, pl, ct))
    c_in = buffers(ct, ct.names("input"))
    p_in = buffers(pl, ["tau[1]", "tau[2]"])
    row = np.concatenate([t_out[2], p_out[2]])
    names = tr.names("output") + pl.names("output")
    idx_c = np.array([names.index(x) for x in ct.names("input")])
    idx_p = np.array([ct.names("output").index(x) for x in ("tau[1]", "tau[2]")])
    g, s_, d = tr._fn["fmi2GetReal"], ct._fn["fmi2SetReal"], tr._fn["fmi2DoStep"]
    (ct_, tt_, pt_) = (ct._c, tr._c, pl._c)
    for _ in range(n):
        st = g(tt_, t_out[0], t_out[1], t_out[3]) | g(pt_, p_out[0], p_out[1], p_out[3])
        if exchange:
            row[:6], row[6:] = t_out[2], p_out[2]
            np.take(row, idx_c, out=c_in[2])
        st |= s_(ct_, c_in[0], c_in[1], c_in[3]) | g(ct_, c_out[0], c_out[1], c_out[3])
        if exchange:
            np.take(c_out[2], idx_p, out=p_in[2])
        st |= s_(pt_, p_in[0], p_in[1], p_in[3])
        st |= d(tt_, t, h, 1) | d(ct_, t, h, 1) | d(pt_, t, h, 1)
        if st:
            raise RuntimeError("an FMI call failed")
        t += h
    return t


def bare_zero_copy(comps: dict, n: int, h: float, t: float) -> float:
    """As :func:`bare_real` with the exchange, but without copying: every output is read into
    one row, and each target's inputs are set straight from the row, with its value references
    listed in the order its sources lie there (the controller's ten inputs are the
    trajectory's six outputs followed by the plant's first four; the plant's torque is the
    controller's first two outputs)."""
    tr, ct, pl = comps["Trajectory"], comps["Controller"], comps["Plant"]
    c_p = ctypes.POINTER(ctypes.c_double)
    outs = [(tr, tr.names("output")), (pl, pl.names("output")), (ct, ct.names("output"))]
    cols = [name for _, names in outs for name in names]
    row = np.zeros(len(cols))
    base = row.ctypes.data

    def at(i):
        return ctypes.cast(base + 8 * i, c_p)

    reads, pos = [], 0
    for comp, names in outs:
        reads.append((comp._c, (ctypes.c_uint * len(names))(*[comp.vr(x) for x in names]), len(names), at(pos)))
        pos += len(names)

    def feed(target, first, count):
        # The inputs fed by row[first:first + count], by name, in row order.
        names = cols[first : first + count]
        assert set(names) <= set(target.names("input")), names
        return target._c, (ctypes.c_uint * count)(*[target.vr(x) for x in names]), count, at(first)

    c_in = feed(ct, 0, 10)
    p_in = feed(pl, len(tr.names("output")) + len(pl.names("output")), 2)
    g, s_, d = tr._fn["fmi2GetReal"], ct._fn["fmi2SetReal"], tr._fn["fmi2DoStep"]
    (rt, rp, rc) = reads
    for _ in range(n):
        st = g(*rt) | g(*rp) | s_(*c_in) | g(*rc) | s_(*p_in)
        st |= d(rt[0], t, h, 1) | d(rc[0], t, h, 1) | d(rp[0], t, h, 1)
        if st:
            raise RuntimeError("an FMI call failed")
        t += h
    row.sum()  # keep the row alive to here
    return t


def floor_api(comps: dict, n: int, h: float, t: float) -> float:
    """The same calls through fmpy's FMU2Slave methods (new arrays every call)."""
    ft_in = [comps["traj"].vr(f"u[{i + 1}]") for i in range(10)]
    ft_out = [comps["traj"].vr(f"y[{i + 1}]") for i in range(10)]
    s = {r: comps[r].slave for r in ("traj", "ctrl", "plant")}
    g6, g9, g16 = ([ft_out[i % 10] for i in range(m)] for m in (6, 9, 16))
    s10, s2 = ft_in[:10], ft_in[:2]
    u10, u2 = [0.1] * 10, [0.2] * 2
    for _ in range(n):
        s["traj"].getReal(g6)
        s["plant"].getReal(g9)
        s["ctrl"].setReal(s10, u10)
        s["ctrl"].getReal(g16)
        s["plant"].setReal(s2, u2)
        s["traj"].doStep(t, h)
        s["ctrl"].doStep(t, h)
        s["plant"].doStep(t, h)
        t += h
    return t


def start_feedthrough(path: Path) -> dict:
    comps = {}
    for role in ("traj", "ctrl", "plant"):
        c = FmuComponent(role, path, instance_name=f"floor-{role}")
        c.setup(0.0, None)
        c.enter_initialization()
        c.exit_initialization()
        comps[role] = c
    return comps


# ----- (ii) the SSP in other tools -----------------------------------------------------------------


def run_simulate_ssp(path: Path, stop: float, step: float):
    from astsmc_harness.core.crosscheck import run_fmpy

    return run_fmpy(path, stop, step)[0]


def run_libcosim(path: Path, stop: float, step: float, observe: dict | None):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    c0 = time.process_time()
    ex = CosimExecution.from_ssp_file(str(path), step_size=int(round(step * 1e9)))
    if observe:
        n = int(round(stop / step))
        obs = CosimObserver.create_time_series(buffer_size=n + 10)
        ex.add_observer(obs)
        for slave, names in observe.items():
            idx = ex.slave_index_from_instance_name(slave)
            by_name = {v.name.decode() if isinstance(v.name, bytes) else v.name: v for v in ex.slave_variables(idx)}
            for name in names:
                obs.start_time_series(idx, by_name[name].reference, CosimVariableType.REAL)
    c1 = time.process_time()
    if not ex.simulate_until(int(round(stop * 1e9))):
        raise RuntimeError("libcosim: simulate_until failed")
    return c1 - c0, time.process_time() - c1  # CPU s of the set-up, of the run


# ----- the Rust side -------------------------------------------------------------------------------


def rust_figures(path: str | None) -> dict:
    if path is None:
        fd, tmp = tempfile.mkstemp(suffix=".json")
        os.close(fd)
        print("running: cargo bench --bench fmu_step -- --quick --json ...", file=sys.stderr)
        subprocess.run(
            ["cargo", "bench", "--quiet", "--bench", "fmu_step", "--", "--quick", "--json", tmp],
            cwd=REPO,
            check=True,
            stdout=subprocess.DEVNULL,
        )
        path = tmp
    return json.loads(Path(path).read_text())


# ----- main ----------------------------------------------------------------------------------------


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rust-json", help="output of `cargo bench --bench fmu_step -- --json FILE` (else run here)")
    ap.add_argument("--numpy-stop", type=float, default=20.0, help="simulated seconds of the NumPy loop (per law)")
    ap.add_argument("--ssp-stop", type=float, default=20.0, help="simulated seconds of the SSP runs")
    ap.add_argument("--repeat", type=int, default=5, help="runs per harness/floor measurement (median)")
    ap.add_argument("--json", help="write every figure here")
    args = ap.parse_args(argv)

    dist = dist_dir()
    sc = load_scenario("5.2")
    exp = sc.experiment
    n, h = exp.n_steps, exp.step
    out: dict = {"machine": machine(), "steps": n, "h": h}
    print(f"machine: {out['machine']}")
    print(f"scenario 5.2: {n} steps of {h} s; CPU time, median of {args.repeat} (wall in parentheses)\n")

    # The harness.
    harness = {}
    with ClosedLoop(dist) as loop:
        names = {role: comp.names("output") for role, comp in loop.components.items()}
        for law in LAWS:
            for record in (True, False):
                c, w, res = timed(
                    lambda law=law, record=record: run_scenario(loop, sc, law, progress=False, record=record),
                    args.repeat,
                )
                harness[(law, record)] = (c, w, res)
    gs = {law: harness[(law, True)][2] for law in LAWS}
    print("harness (Gauss-Seidel, run_scenario):")
    for (law, record), (c, w, _) in harness.items():
        print(
            f"  {law:<8} {'recording' if record else 'no record':<10} {c * 1e3:8.1f} ms ({w * 1e3:.1f})"
            f"  {c / n * 1e6:6.2f} us/step"
        )
    out["harness"] = [{"law": law, "record": rec, "cpu_s": c, "wall_s": w} for (law, rec), (c, w, _) in harness.items()]

    # (iii) the floor.
    with tempfile.TemporaryDirectory(prefix="astsmc_bench_") as tmp:
        ft = feedthrough_fmu(dist, Path(tmp))
        comps = start_feedthrough(ft)
        try:
            clock = [0.0]  # the instances run on: each measurement continues from the time reached

            def go(f):
                clock[0] = f(comps, n, h, clock[0])

            f_raw = timed(lambda: go(floor_raw), args.repeat)
            f_api = timed(lambda: go(floor_api), max(1, args.repeat // 2))
        finally:
            for c in comps.values():
                c.close()
    print("\n(iii) per-call floor: the harness's 8 FMI calls per step on Feedthrough:")
    print(
        f"  raw (fmpy's function pointers)  {f_raw[0] * 1e3:8.1f} ms ({f_raw[1] * 1e3:.1f})  "
        f"{f_raw[0] / n * 1e6:6.2f} us/step"
    )
    print(
        f"  fmpy FMU2Slave API              {f_api[0] * 1e3:8.1f} ms ({f_api[1] * 1e3:.1f})  "
        f"{f_api[0] / n * 1e6:6.2f} us/step"
    )
    out["floor"] = {"raw_cpu_s": f_raw[0], "raw_wall_s": f_raw[1], "api_cpu_s": f_api[0], "api_wall_s": f_api[1]}

    # The same calls on the three real FMUs, bare (the FMUs' defaults are the 5.2 ASTSMC run).
    from astsmc_harness.core.paths import fmu_paths

    real = {}
    for role, path in fmu_paths(dist).items():
        c = FmuComponent(role, path, instance_name=f"bare-{role}")
        c.setup(0.0, None)
        c.enter_initialization()
        c.exit_initialization()
        real[role] = c
    try:
        clock = [0.0]

        def go_real(exchange):
            clock[0] = bare_real(real, n, h, clock[0], exchange)

        b0 = timed(lambda: go_real(False), args.repeat)
        b1 = timed(lambda: go_real(True), args.repeat)

        def go_zero():
            clock[0] = bare_zero_copy(real, n, h, clock[0])

        b2 = timed(go_zero, args.repeat)
    finally:
        for c in real.values():
            c.close()
    print("\nthe same 8 calls per step on the three real FMUs, bare loop (5.2 ASTSMC):")
    print(
        f"  calls only                       {b0[0] * 1e3:8.1f} ms ({b0[1] * 1e3:.1f})  {b0[0] / n * 1e6:6.2f} us/step"
    )
    print(
        f"  calls + the harness's exchange   {b1[0] * 1e3:8.1f} ms ({b1[1] * 1e3:.1f})  {b1[0] / n * 1e6:6.2f} us/step"
    )
    print(
        f"  calls + zero-copy exchange       {b2[0] * 1e3:8.1f} ms ({b2[1] * 1e3:.1f})  {b2[0] / n * 1e6:6.2f} us/step"
    )
    out["bare_real"] = {
        "calls_cpu_s": b0[0],
        "calls_wall_s": b0[1],
        "exchange_cpu_s": b1[0],
        "exchange_wall_s": b1[1],
        "zero_copy_cpu_s": b2[0],
        "zero_copy_wall_s": b2[1],
    }

    # (ii) the SSP in fmpy and libcosim.
    ssp = dist / SSP
    m = int(round(args.ssp_stop / h))
    fm = timed(lambda: run_simulate_ssp(ssp, args.ssp_stop, h), 1)
    lc = {}
    for label, obs in (("no observer", None), ("time series of every output", names)):
        runs = [run_libcosim(ssp, args.ssp_stop, h, obs) for _ in range(args.repeat)]
        lc[label] = (statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs))
    print(f"\n(ii) {SSP} (ASTSMC, Jacobi), {args.ssp_stop:g} s:")
    print(
        f"  {'fmpy.ssp.simulate_ssp (set-up included)':<44} {fm[0] * 1e3:9.1f} ms ({fm[1] * 1e3:.1f})"
        f"  {fm[0] / m * 1e6:7.2f} us/step"
    )
    for label, (setup, run) in lc.items():
        print(
            f"  libcosim, {label:<34} {run * 1e3:9.1f} ms + {setup * 1e3:.1f} ms set-up  {run / m * 1e6:7.2f} us/step"
        )
    out["ssp"] = {
        "stop": args.ssp_stop,
        "fmpy_cpu_s": fm[0],
        "fmpy_wall_s": fm[1],
        "libcosim_setup_cpu_s": lc["no observer"][0],
        "libcosim_run_cpu_s": lc["no observer"][1],
        "libcosim_observed_setup_cpu_s": lc["time series of every output"][0],
        "libcosim_observed_run_cpu_s": lc["time series of every output"][1],
    }

    # (i) the NumPy loop.
    numpy_res = {}
    k = int(round(args.numpy_stop / h))
    print(f"\n(i) plain NumPy loop, {args.numpy_stop:g} s per law:")
    for law in LAWS:
        c, w, (ts, qs, taus) = timed(lambda law=law: numpy_loop(law, args.numpy_stop, h), 1)
        ref = gs[law]
        dq = max(float(np.max(np.abs(qs[:, j] - ref[f"Plant.q_true[{j + 1}]"][:k]))) for j in range(2))
        numpy_res[law] = (c, w, dq)
        print(f"  {law:<8} {c:8.2f} s ({w:.2f})  {c / k * 1e6:8.1f} us/step; max |q - q_harness| = {dq:.2e} rad")
    out["numpy"] = [
        {"law": law, "stop": args.numpy_stop, "cpu_s": c, "wall_s": w, "max_abs_dq_vs_harness": d}
        for law, (c, w, d) in numpy_res.items()
    ]

    # The Rust side.
    rust = rust_figures(args.rust_json)
    loops = {r["law"]: r for r in rust.get("loop", [])}
    steps = {r["fmu"]: r for r in rust.get("step", []) if r.get("versus") == "(c)"}
    out["rust"] = rust

    print("\nratios (per communication step, CPU time):")
    goals = {}
    for law in LAWS:
        if law not in loops:
            continue
        rs = loops[law]["rust_run_ms"] * 1e-3 / n
        fs = loops[law]["fmu_loop_ms"] * 1e-3 / n
        np_s = numpy_res[law][0] / k
        hs = harness[(law, True)][0] / n
        ratio = np_s / rs
        goals[f"rust_vs_numpy_{law}"] = ratio
        print(
            f"  {law:<8} NumPy / Rust loop = {ratio:7.0f}x (goal >= 1000x: {'met' if ratio >= 1000 else 'NOT met'});"
            f" NumPy / Rust 3-FMU loop = {np_s / fs:6.0f}x; NumPy / harness = {np_s / hs:5.1f}x;"
            f" harness / Rust 3-FMU loop = {hs / fs:5.1f}x"
        )
    hs = harness[("ASTSMC", True)][0] / n
    hs_nr = harness[("ASTSMC", False)][0] / n
    fl = f_raw[0] / n
    print(
        f"  harness / floor (raw)          = {hs / fl:5.2f}x recording, {hs_nr / fl:5.2f}x without"
        f" (goal <= 1.3x: {'met' if hs / fl <= 1.3 else 'NOT met'})"
    )
    print(f"  harness / floor (fmpy API)     = {hs / (f_api[0] / n):5.2f}x")
    goals["harness_over_floor"] = hs / fl
    if "ASTSMC" in loops and steps:
        native_real = loops["ASTSMC"]["fmu_loop_ms"] * 1e-3 / n
        native_ft = (
            sum(
                s["b_ns"]
                for s in steps.values()
                if s["fmu"].startswith(("JointTrajectory", "TwoLinkArm", "SlidingModeController ASTSMC"))
            )
            * 1e-9
        )
        adj = (hs - native_real) / (fl - native_ft)
        goals["harness_over_floor_python_side"] = adj
        print(
            f"  same, the FMUs' native time ({native_real * 1e6:.2f} us real, {native_ft * 1e6:.2f} us Feedthrough,"
            f" from Rust) taken out: {adj:5.2f}x (goal <= 1.3x: {'met' if adj <= 1.3 else 'NOT met'})"
        )
    print(
        f"  harness / the same calls on the real FMUs, bare = {hs / (b0[0] / n):5.2f}x"
        f" (with the exchange: {hs / (b1[0] / n):5.2f}x)"
    )
    goals["harness_over_bare_real"] = hs / (b0[0] / n)
    sim = fm[0] / m
    l0, l1 = lc["no observer"][1] / m, lc["time series of every output"][1] / m
    print(
        f"  fmpy.ssp.simulate_ssp / harness = {sim / hs:5.1f}x (set-up included); libcosim / harness ="
        f" {l0 / hs:5.2f}x (no observer), {l1 / hs:5.2f}x (observed), set-up excluded"
    )
    out["goals"] = goals
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2, default=float))
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
