#!/usr/bin/env bash
# The yardsticks at their best, in one run: Pinocchio's RNEA, CRBA, ABA and CRBA +
# nonLinearEffects (against our `mass_and_bias`) on the Panda, the PUMA 560 and the UR5, built
# header-only from the pin wheel's headers with g++ and with clang++, and set beside
# benches/rigid_body.rs; then MuJoCo on the same Panda (benches/pinocchio/mujoco_panda.py).
#
#   benches/pinocchio/compare.sh                    build, time everything, print the tables
#   SKIP_CARGO_BENCH=1 benches/pinocchio/compare.sh reuse target/native/criterion's last run
#   ROUNDS=5 benches/pinocchio/compare.sh           rounds of both sides, alternated (default 3)
#   SKIP_MUJOCO=1 benches/pinocchio/compare.sh      the rigid-body table only
#
# Pinocchio: header-only (no -lpinocchio_default, no PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION:
# every algorithm is instantiated and inlined for this program), each compiler with
# `-O3 -march=native -DNDEBUG`; the table takes the faster build per row and names it.
# Ours: `cargo bench --bench rigid_body` with RUSTFLAGS="-C target-cpu=native" (the same
# target CPU as -march=native) into CARGO_TARGET_DIR=target/native, so the normal build in
# target/ is not invalidated; nothing else differs from the release profile.
#
# Needs the pinned venv (requirements.txt: pin), Eigen's headers (Debian's libeigen3-dev) and
# clang++ (Debian's clang), both installed here if missing; the MuJoCo part also installs
# benches/requirements.txt (the mujoco wheel) into the venv. The model files are Pinocchio's
# own text serialization of the model built from the URDF that examples/rigid_body_eval.rs
# writes (gravity and armature set), so the timing program needs no URDF parser.
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/setup.sh
ensure_venv
if [ ! -f /usr/include/eigen3/Eigen/Core ]; then apt_install libeigen3-dev; fi
if ! command -v clang++ >/dev/null 2>&1; then apt_install clang; fi
P=$(find "$VENV/lib" -maxdepth 3 -type d -name cmeel.prefix -print -quit)
out=target/pinocchio-timing
mkdir -p "$out"
robots="panda puma560 ur5"
for cxx in g++ clang++; do
    # Rebuilt only when the source or this script is newer (each build takes minutes: every
    # algorithm is instantiated here).
    exe="$out/rigid_body_timing.$cxx"
    if [ "$exe" -nt benches/pinocchio/rigid_body_timing.cpp ] && [ "$exe" -nt "$0" ]; then continue; fi
    echo "==> building the Pinocchio timing program, header-only ($cxx -O3 -march=native, $($cxx --version | head -1))"
    "$cxx" -O3 -march=native -DNDEBUG -std=c++17 -w \
        -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
        -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
        -I"$P/include" -I/usr/include/eigen3 benches/pinocchio/rigid_body_timing.cpp \
        -o "$out/rigid_body_timing.$cxx" -L"$P/lib" -lboost_serialization \
        -Wl,-rpath,"$(realpath "$P/lib")"
done
cargo build --release --quiet --example rigid_body_eval
"$VENV/bin/python" - "$out" $robots <<'PY'
import subprocess, sys
import numpy as np
import pinocchio as pin
out = sys.argv[1]
exe = "target/release/examples/rigid_body_eval"
for name in sys.argv[2:]:
    run = lambda cmd: subprocess.run([exe, cmd, f"builtin:{name}"], capture_output=True, text=True, check=True).stdout
    model = pin.buildModelFromXML(run("urdf"))
    info = {l.split()[0]: np.array([float(x) for x in l.split()[1:]]) for l in run("info").splitlines()}
    model.gravity.linear = info["gravity"]
    model.armature = info["armature"]
    model.saveToText(f"{out}/{name}.txt")
PY
# Rounds alternate our bench and both Pinocchio builds, so that a change of the machine's
# load hits both sides; each figure is the median over the rounds.
rounds=${ROUNDS:-3}
: > "$out/ours.txt"
for name in $robots; do : > "$out/$name.pin"; done
for round in $(seq "$rounds"); do
    if [ -z "${SKIP_CARGO_BENCH:-}" ]; then
        echo "==> round $round/$rounds: cargo bench --bench rigid_body (RUSTFLAGS=\"-C target-cpu=native\", CARGO_TARGET_DIR=target/native)"
        RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=target/native \
            cargo bench --quiet --bench rigid_body -- --warm-up-time 1 --measurement-time 3 \
            >"$out/cargo-bench.log" 2>&1 || { cat "$out/cargo-bench.log"; exit 1; }
    fi
    for name in $robots; do
        for alg in rnea crba aba mass_and_bias; do
            "$VENV/bin/python" -c 'import json, sys; print(sys.argv[2], sys.argv[3], json.load(open(sys.argv[1]))["median"]["point_estimate"])' \
                "target/native/criterion/$name $alg/new/estimates.json" "$name" "$alg" >> "$out/ours.txt"
        done
    done
    echo "==> round $round/$rounds: Pinocchio, g++ and clang++ builds"
    for name in $robots; do
        for cxx in g++ clang++; do
            "$out/rigid_body_timing.$cxx" "$out/$name.txt" | sed "s/^/$cxx /" >> "$out/$name.pin"
        done
    done
done
"$VENV/bin/python" - "$out" $robots <<'PY'
import json, statistics, sys
from pathlib import Path
out = Path(sys.argv[1])
ours_runs = {}
for line in (out / "ours.txt").read_text().splitlines():
    robot, alg, ns = line.split()
    ours_runs.setdefault((robot, alg), []).append(float(ns))
print()
print(f"medians over {len(ours_runs[(sys.argv[2], 'rnea')])} rounds")
print("| robot | algorithm | this crate (ns) | Pinocchio g++ (ns) | Pinocchio clang++ (ns) | fastest | ours / fastest |")
print("|---|---|---:|---:|---:|---|---:|")
worst = 0.0
for name in sys.argv[2:]:
    runs = {}
    for line in (out / f"{name}.pin").read_text().splitlines():
        cxx, alg, ns = line.split()
        runs.setdefault((cxx, alg), []).append(float(ns))
    pin_ns = {k: statistics.median(v) for k, v in runs.items()}
    for alg in ["rnea", "crba", "aba", "mass_and_bias"]:
        ours = statistics.median(ours_runs[(name, alg)])
        g, c = pin_ns[("g++", alg)], pin_ns[("clang++", alg)]
        best, who = min((g, "g++"), (c, "clang++"))
        label = "M + bias (crba + nonLinearEffects)" if alg == "mass_and_bias" else alg.upper()
        print(f"| {name} | {label} | {ours:.0f} | {g:.0f} | {c:.0f} | {who} | {ours / best:.2f}x |")
        worst = max(worst, ours / best)
print()
print(f"worst ratio {worst:.2f}x (goal: every row at most 1.0x, aim 0.7x): {'met' if worst <= 1.0 else 'not met'}")
PY
if [ -z "${SKIP_MUJOCO:-}" ]; then
    echo
    echo "==> MuJoCo beside our Panda plant (benches/pinocchio/mujoco_panda.py)"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r benches/requirements.txt
    cargo build --release --quiet --example rigid_body_eval --example plant_cost
    "$VENV/bin/python" benches/pinocchio/mujoco_panda.py
fi
