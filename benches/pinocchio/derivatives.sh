#!/usr/bin/env bash
# Times Pinocchio's analytical derivatives of forward dynamics (computeABADerivatives, C++,
# header-only) and its ABA on the Panda and the PUMA 560, beside benches/rigid_body.rs's
# "aba" and "aba derivatives" (criterion medians), and prints the table of docs/robots.md.
#
#   benches/pinocchio/derivatives.sh             build, time both ROUNDS times (default 3),
#                                                alternating; the table is each row's minimum
#   ROUNDS=1 benches/pinocchio/derivatives.sh
#
# The build is Pinocchio's fastest here: header-only (no precompiled template instances),
# -O3 -march=native -DNDEBUG, clang++ if present, else g++ (the script says which). Needs the
# pinned venv (requirements.txt: pin, whose wheel brings the headers and Boost) and Eigen's
# headers (libeigen3-dev, installed if missing). The models are Pinocchio's text
# serialization of the URDF that examples/rigid_body_eval.rs writes, gravity and armature set
# (the wheel ships no urdfdom headers), as in compare.sh.
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/setup.sh
ensure_venv
if [ ! -f /usr/include/eigen3/Eigen/Core ]; then apt_install libeigen3-dev; fi
P=$(find -L "$VENV/lib" -maxdepth 3 -type d -name cmeel.prefix -print -quit)
out=target/pinocchio-timing
mkdir -p "$out"
CXX=$(command -v clang++ || command -v g++)
echo "==> building the Pinocchio derivatives timing program ($("$CXX" --version | head -1); -O3 -march=native, header-only)"
"$CXX" -O3 -march=native -DNDEBUG -std=c++17 -w \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$P/include" -I/usr/include/eigen3 benches/pinocchio/aba_derivatives_timing.cpp \
    -o "$out/aba_derivatives_timing" -L"$P/lib" -lboost_serialization \
    -Wl,-rpath,"$(realpath "$P/lib")"
cargo build --release --quiet --example rigid_body_eval
"$VENV/bin/python" - "$out" <<'PY'
import subprocess, sys
import numpy as np
import pinocchio as pin
out = sys.argv[1]
exe = "target/release/examples/rigid_body_eval"
for name in ["panda", "puma560"]:
    run = lambda cmd: subprocess.run([exe, cmd, f"builtin:{name}"], capture_output=True, text=True, check=True).stdout
    model = pin.buildModelFromXML(run("urdf"))
    info = {l.split()[0]: np.array([float(x) for x in l.split()[1:]]) for l in run("info").splitlines()}
    model.gravity.linear = info["gravity"]
    model.armature = info["armature"]
    model.saveToText(f"{out}/{name}.txt")
PY
rounds=${ROUNDS:-3}
for r in $(seq 1 "$rounds"); do
    echo "==> round $r of $rounds: cargo bench --bench rigid_body -- aba, then Pinocchio" >&2
    cargo bench --quiet --bench rigid_body -- aba --warm-up-time 1 --measurement-time 3 >/dev/null 2>&1
    for name in panda puma560; do
        for alg in aba "aba derivatives"; do
            "$VENV/bin/python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["median"]["point_estimate"])' \
                "target/criterion/$name $alg/new/estimates.json" | sed "s/^/$name ${alg// /_} ours /"
        done
        "$out/aba_derivatives_timing" "$out/$name.txt" | sed "s/^/$name /; s/ \([0-9.]*\)$/ pinocchio \1/"
    done
done > "$out/derivatives.rounds"
"$VENV/bin/python" - "$out/derivatives.rounds" <<'PY'
import sys
from collections import defaultdict
t = defaultdict(list)
for line in open(sys.argv[1]):
    name, alg, who, ns = line.split()
    t[(name, alg, who)].append(float(ns))
print("| robot | algorithm | this crate (ns) | Pinocchio (ns) | ratio |")
print("|---|---|---:|---:|---:|")
for name in ["panda", "puma560"]:
    for alg in ["aba", "aba_derivatives"]:
        ours, theirs = min(t[(name, alg, "ours")]), min(t[(name, alg, "pinocchio")])
        print(f"| {name} | {alg.replace('_', ' ')} | {ours:.0f} | {theirs:.0f} | {ours / theirs:.2f}x |")
print()
print("every round (ns, ours / Pinocchio; ratio):")
for name in ["panda", "puma560"]:
    for alg in ["aba", "aba_derivatives"]:
        rows = zip(t[(name, alg, "ours")], t[(name, alg, "pinocchio")])
        print(f"  {name} {alg}: " + ", ".join(f"{o:.0f}/{p:.0f} ({o / p:.2f}x)" for o, p in rows))
PY
