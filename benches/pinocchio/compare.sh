#!/usr/bin/env bash
# Times Pinocchio's RNEA, CRBA and ABA (C++, the pin wheel's headers and libraries) on the
# Panda and the PUMA 560 and sets them beside benches/rigid_body.rs (criterion medians).
#
#   benches/pinocchio/compare.sh            build, time both, print the table of docs/robots.md
#   SKIP_CARGO_BENCH=1 benches/pinocchio/compare.sh   reuse target/criterion's last run
#
# Needs the pinned venv (requirements.txt: pin) and Eigen's headers (Debian's libeigen3-dev,
# installed here if missing). The model files are Pinocchio's own text serialization of the
# model built from the URDF that examples/rigid_body_eval.rs writes (gravity and armature set),
# because the wheel ships urdfdom's libraries but not its headers.
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/setup.sh
ensure_venv
if [ ! -f /usr/include/eigen3/Eigen/Core ]; then apt_install libeigen3-dev; fi
P=$(find "$VENV/lib" -maxdepth 3 -type d -name cmeel.prefix -print -quit)
out=target/pinocchio-timing
mkdir -p "$out"
echo "==> building the Pinocchio timing program (g++ -O3)"
g++ -O3 -DNDEBUG -std=c++17 -w \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION \
    -I"$P/include" -I/usr/include/eigen3 benches/pinocchio/rigid_body_timing.cpp \
    -o "$out/rigid_body_timing" -L"$P/lib" -lpinocchio_default -lboost_serialization \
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
if [ -z "${SKIP_CARGO_BENCH:-}" ]; then
    echo "==> cargo bench --bench rigid_body"
    cargo bench --quiet --bench rigid_body >/dev/null
fi
echo "==> Pinocchio"
for name in panda puma560; do
    "$out/rigid_body_timing" "$out/$name.txt" | sed "s/^/$name /" > "$out/$name.pin"
done
"$VENV/bin/python" - "$out" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1])
print(f"| robot | algorithm | this crate (ns) | Pinocchio (ns) | ratio |")
print(f"|---|---|---:|---:|---:|")
for name in ["panda", "puma560"]:
    pin_ns = {l.split()[1]: float(l.split()[2]) for l in (out / f"{name}.pin").read_text().splitlines()}
    for alg in ["rnea", "crba", "aba"]:
        est = json.loads(Path(f"target/criterion/{name} {alg}/new/estimates.json").read_text())
        ours = est["median"]["point_estimate"]
        print(f"| {name} | {alg.upper()} | {ours:.0f} | {pin_ns[alg]:.0f} | {ours / pin_ns[alg]:.2f}x |")
PY
