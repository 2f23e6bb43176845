#!/usr/bin/env bash
# Instructions per call of RNEA, CRBA, ABA and M + bias, ours beside Pinocchio's, counted by
# valgrind --tool=callgrind: each side's driver calls one algorithm K1 and then K2 times at a
# fixed state, and (count(K2) − count(K1)) / (K2 − K1) is the cost of one call, set-up and
# model loading cancelled. Unlike the wall-clock figures of compare.sh this does not depend
# on the machine's load (it counts instructions, not cycles: a cache miss or a division
# counts as one).
#
#   benches/pinocchio/crba_instructions.sh               crba only, both sides
#   ALGS="rnea crba aba mass_and_bias" benches/pinocchio/crba_instructions.sh
#   CXXS="clang++ g++" benches/pinocchio/crba_instructions.sh    both Pinocchio builds
#
# Both sides are built as compare.sh builds them, but for one flag: Pinocchio header-only
# from the pin wheel's headers in $VENV with `-O3 -march=native -DNDEBUG`
# (benches/pinocchio/crba_instructions.cpp), ours with RUSTFLAGS="-C target-cpu=native"
# (benches/crba_instructions.rs, the release profile), and on both sides AVX-512 off
# (`-mno-avx512f`, `-C target-feature=-avx512f`): valgrind 3.19 does not decode EVEX
# instructions, and this machine's native target has AVX-512, which both compilers use (the
# model's constructor on one side, our set-up on the other). Ours goes into
# CARGO_TARGET_DIR=target/native-noavx512, so that compare.sh's target/native stays built.
# The state is the LCG of rigid_body_timing.cpp on both sides. Needs $VENV (requirements.txt:
# pin), Eigen's headers, clang++ and valgrind; nothing is installed here.
set -euo pipefail
cd "$(dirname "$0")/../.."
VENV=${VENV:-$PWD/.venv}
robots=${ROBOTS:-"panda puma560 ur5"}
algs=${ALGS:-crba}
cxxs=${CXXS:-clang++}
k1=${K1:-1000}
k2=${K2:-3000}
P=$(find "$VENV/lib" -maxdepth 3 -type d -name cmeel.prefix -print -quit)
out=target/pinocchio-timing
mkdir -p "$out"
for cxx in $cxxs; do
    exe="$out/crba_instructions.$cxx"
    if [ "$exe" -nt benches/pinocchio/crba_instructions.cpp ] && [ "$exe" -nt "$0" ]; then continue; fi
    echo "==> building the Pinocchio driver, header-only ($cxx -O3 -march=native -mno-avx512f, $($cxx --version | head -1))"
    "$cxx" -O3 -march=native -mno-avx512f -DNDEBUG -std=c++17 -w \
        -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
        -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
        -I"$P/include" -I/usr/include/eigen3 benches/pinocchio/crba_instructions.cpp \
        -o "$exe" -L"$P/lib" -lboost_serialization -Wl,-rpath,"$(realpath "$P/lib")"
done
rustflags="-C target-cpu=native -C target-feature=-avx512f"
echo "==> building ours (cargo bench --no-run --bench crba_instructions, $rustflags, target/native-noavx512)"
ours=$(RUSTFLAGS="$rustflags" CARGO_TARGET_DIR=target/native-noavx512 \
    cargo bench --quiet --no-run --bench crba_instructions --message-format=json |
    "$VENV/bin/python" -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "crba_instructions" and m.get("executable"):
        print(m["executable"])')
RUSTFLAGS="$rustflags" CARGO_TARGET_DIR=target/native-noavx512 \
    cargo build --release --quiet --example rigid_body_eval
# The models as compare.sh writes them: Pinocchio's text serialization of the model built
# from the URDF that examples/rigid_body_eval.rs writes, gravity and armature set.
"$VENV/bin/python" - "$out" target/native-noavx512/release/examples/rigid_body_eval $robots <<'PY'
import subprocess, sys
import numpy as np
import pinocchio as pin
out, exe = sys.argv[1], sys.argv[2]
for name in sys.argv[3:]:
    run = lambda cmd: subprocess.run([exe, cmd, f"builtin:{name}"], capture_output=True, text=True, check=True).stdout
    model = pin.buildModelFromXML(run("urdf"))
    info = {l.split()[0]: np.array([float(x) for x in l.split()[1:]]) for l in run("info").splitlines()}
    model.gravity.linear = info["gravity"]
    model.armature = info["armature"]
    model.saveToText(f"{out}/{name}.txt")
PY
# Total instructions (Ir) of one run under callgrind.
count() {
    local f
    f=$(mktemp "$out/callgrind.XXXXXX")
    if ! valgrind --tool=callgrind --callgrind-out-file="$f" "$@" >"$f.log" 2>&1; then
        cat "$f.log" >&2
        exit 1
    fi
    sed -n 's/^totals: *\([0-9]*\).*/\1/p; s/^summary: *\([0-9]*\).*/\1/p' "$f" | head -1
    rm -f "$f" "$f.log"
}
per_call() {
    local a b
    a=$(count "$@" "$k1")
    b=$(count "$@" "$k2")
    echo $(( (b - a) / (k2 - k1) ))
}
echo
echo "instructions per call (callgrind Ir, (count at K=$k2 − count at K=$k1) / $((k2 - k1)))"
header="| robot | algorithm | this crate |"
rule="|---|---|---:|"
for cxx in $cxxs; do header="$header Pinocchio $cxx |"; rule="$rule---:|"; done
header="$header ours / fastest |"; rule="$rule---:|"
echo "$header"
echo "$rule"
for name in $robots; do
    for alg in $algs; do
        o=$(per_call "$ours" "$name" "$alg")
        row="| $name | $alg | $o |"
        best=
        for cxx in $cxxs; do
            p=$(per_call "$out/crba_instructions.$cxx" "$out/$name.txt" "$alg")
            row="$row $p |"
            if [ -z "$best" ] || [ "$p" -lt "$best" ]; then best=$p; fi
        done
        echo "$row $(awk -v o="$o" -v p="$best" 'BEGIN { printf "%.2fx", o / p }') |"
    done
done
