"""Benchmark of the Panda closed loop in the fmpy harness (issue 26, item 5): 20 s at 1 ms of
scenario ``beyond-panda`` (run ASTSMC, its plant on the robot plants' default integrator), the
three FMUs of ``dist/Panda/`` through fmpy, Gauss–Seidel, every output recorded, as
``astsmc run beyond-panda`` runs it.

    ./build-fmu.sh && .venv/bin/python benches/python/bench_panda_loop.py [--repeat 3] [--stop 20]

A script, not a test (never collected by pytest). Prints per repetition the wall time of the
whole ``run_scenario`` call (set-up of the run, the stepping loop, the result), the wall time of
its stepping loop alone (``loop_wall_time_s``), and the process's CPU time; then the medians and
the goal (at most 1 s wall). The FMUs are loaded once, outside the timed region (as a study's
worker does); the machine's load average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from astsmc_harness import ClosedLoop, load_scenario, run_scenario  # noqa: E402

GOAL_WALL_S = 1.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--run", default="ASTSMC")
    args = ap.parse_args()
    os.environ.setdefault("ASTSMC_PROGRESS", "0")
    sc = load_scenario("beyond-panda")
    exp = sc.experiment.replace(stop=args.stop)
    print(f"beyond-panda {args.run}, {args.stop:g} s at {exp.step:g} s ({exp.n_steps} steps), fmpy harness")
    print(f"cores: {os.cpu_count()}, load average before {os.getloadavg()[0]:.1f}")
    walls, loops, cpus = [], [], []
    with ClosedLoop(robot="Panda") as lp:
        for k in range(args.repeat):
            c0, w0 = time.process_time(), time.perf_counter()
            res = run_scenario(lp, sc, args.run, experiment=exp, progress=False)
            wall, cpu = time.perf_counter() - w0, time.process_time() - c0
            loop = float(res.meta.get("loop_wall_time_s", float("nan")))
            walls.append(wall)
            loops.append(loop)
            cpus.append(cpu)
            print(f"  run {k + 1}: wall {wall:.3f} s (stepping loop {loop:.3f} s), CPU {cpu:.3f} s")
    wall, loop, cpu = statistics.median(walls), statistics.median(loops), statistics.median(cpus)
    met = "met" if wall <= GOAL_WALL_S else "not met"
    print(
        f"median: wall {wall:.3f} s (stepping loop {loop:.3f} s, {1e6 * loop / exp.n_steps:.1f} us/step), "
        f"CPU {cpu:.3f} s; goal <= {GOAL_WALL_S:g} s wall: {met}"
    )
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
