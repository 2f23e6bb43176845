"""The closed loop of the three FMUs in plain fmpy, without the harness.

    python examples/plain_fmpy.py [--dist dist] [--stop 20] [--out .]

JointTrajectory -> SlidingModeController <-> TwoLinkArm at a 1 ms communication step (the
controller is sampled: it needs the step it was designed for), ANFTSMC selected through the
enumeration ``controller`` (fmpy sets enumerations by their integer: ANFTSMC = 3; each FMU's
documentation/index.html lists the items with their numbers). The FMUs' defaults are the
paper's Section 5.2. Writes ``plain_fmpy.png`` (q[1] against q_ref[1]) and ``plain_fmpy.csv``.
"""

import argparse
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402


def load(path, start=None):
    """Instantiate one FMU, apply start values (by name) and enter initialization mode."""
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=md.modelName,
                    modelIdentifier=md.coSimulation.modelIdentifier)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    for name, value in (start or {}).items():  # an int sets an Integer or an Enumeration
        (fmu.setInteger if isinstance(value, int) else fmu.setReal)([vr[name]], [value])
    fmu.enterInitializationMode()
    return fmu, vr


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dist", default="dist", help="folder with the built FMUs")
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--out", default=".", help="folder of plain_fmpy.png and plain_fmpy.csv")
    args = ap.parse_args(argv)
    d, h, n = Path(args.dist), 1e-3, round(args.stop / 1e-3)

    traj, tv = load(str(d / "JointTrajectory.fmu"))
    ctrl, cv = load(str(d / "SlidingModeController.fmu"), {"controller": 3})  # 3 = ANFTSMC
    plant, pv = load(str(d / "TwoLinkArm.fmu"))
    ref = [f"{b}[{i}]" for b in ("q_ref", "dq_ref", "ddq_ref") for i in (1, 2)]
    meas = [f"{b}[{i}]" for b in ("q", "dq") for i in (1, 2)]
    tau = ["tau[1]", "tau[2]"]

    def exchange():  # Gauss-Seidel: references and measurements in, torque out (feedthrough)
        ctrl.setReal([cv[x] for x in ref], traj.getReal([tv[x] for x in ref]))
        ctrl.setReal([cv[x] for x in meas], plant.getReal([pv[x] for x in meas]))
        plant.setReal([pv[x] for x in tau], ctrl.getReal([cv[x] for x in tau]))

    exchange()
    for fmu in (traj, ctrl, plant):
        fmu.exitInitializationMode()
    rows, t = [], 0.0
    for k in range(n + 1):
        exchange()
        rows.append((t, traj.getReal([tv["q_ref[1]"]])[0], plant.getReal([pv["q[1]"]])[0]))
        if k < n:
            for fmu in (traj, ctrl, plant):
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
    for fmu in (traj, ctrl, plant):
        fmu.terminate()
        fmu.freeInstance()
        shutil.rmtree(fmu.unzipDirectory, ignore_errors=True)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "plain_fmpy.csv", "w") as f:
        f.write("time,q_ref[1],q[1]\n" + "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in rows))
    time, q_ref1, q1 = zip(*rows)
    plt.plot(time, q_ref1, "k--", label="q_ref[1]")
    plt.plot(time, q1, label="q[1] (ANFTSMC)")
    plt.xlabel("t [s]")
    plt.ylabel("rad")
    plt.legend()
    plt.savefig(out / "plain_fmpy.png", dpi=120)
    print(f"wrote {out / 'plain_fmpy.png'} and {out / 'plain_fmpy.csv'}")


if __name__ == "__main__":
    main()
