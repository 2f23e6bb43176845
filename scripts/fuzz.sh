#!/usr/bin/env bash
# Fuzzes with cargo fuzz (libFuzzer), four targets (fuzz/):
#   call_sequences     random call sequences with random arguments through the C API
#   call_sequences3    the same through the FMI 3 C API
#   deserialize_state  random bytes into fmi2DeSerializeFMUstate, then set state and step
#   robot_description  random text into the URDF and DH parsers, accepted ones through the dynamics
#
#   scripts/fuzz.sh --smoke      30 s per target (what ./test.sh runs)
#   scripts/fuzz.sh              the long run: FUZZ_SECONDS per target (default 1800)
#   FUZZ_SECONDS=7200 scripts/fuzz.sh
#   FUZZ_RUNS=10000000 scripts/fuzz.sh   a number of executions per target instead of a time
#   FUZZ_TARGETS="call_sequences deserialize_state" scripts/fuzz.sh   some targets only
#   FUZZ_SANITIZER=address scripts/fuzz.sh   fuzz under AddressSanitizer itself (5-7x slower)
#   scripts/fuzz.sh --coverage   line coverage of src/fmi/ reached by the seeds and the corpus
#                                (cargo fuzz coverage + llvm-cov; installs llvm-tools if missing)
#
# Two builds. The fast one fuzzes: no sanitizer and no comparison tracing, 5 to 7 times as
# many executions per second as under AddressSanitizer; it still stops at a panic, an abort,
# a timeout, an overflow or a failed debug assertion, and the drivers put guards after every
# array a call writes into (a write past it is a finding). Then, once every target has been
# fuzzed, every input of the seeds and the corpus (each one that reached something new) is
# replayed under AddressSanitizer, which also checks for leaks: a finding there fails the run
# as one of the fuzzing would. What the fast build alone cannot see is a read past the end of
# an array handed to the FMU, or a leak, on a path that no kept input takes.
#
# Rates are printed per second of wall clock and per second of CPU (user + system): on a
# shared machine only the second compares runs.
#
# Each target starts from the committed seeds (fuzz/seeds/<target>/, read only) and the
# local corpus (fuzz/corpus/<target>/, where new inputs are written).
#   FUZZ_TOOLCHAIN=stable scripts/fuzz.sh --smoke   force the stable + RUSTC_BOOTSTRAP path
#
# Installs cargo-fuzz (pinned) if missing. Uses a nightly toolchain if rustup has one;
# otherwise the machine's one stable toolchain with RUSTC_BOOTSTRAP=1 (cargo fuzz needs
# -Z flags for the sanitizer; the stable toolchain ships the sanitizer runtimes). The
# nightly/bootstrap compiler is used for this fuzz build only.
# Fails on any finding (crash, sanitizer report, leak, timeout, caught panic); the input
# that found it is written to fuzz/artifacts/<target>/.
# AddressSanitizer records no allocation and free stacks (malloc_context_size=0): that took a
# fifth of call_sequences' time, and detection does not depend on it. For a finding's full
# report, replay its input with ASAN_OPTIONS= (empty):
#   ASAN_OPTIONS= fuzz/target/x86_64-unknown-linux-gnu/release/<target> fuzz/artifacts/<target>/<input>
# Nor does it move frames to a heap to catch stack use after return
# (detect_stack_use_after_return=0): that took a seventh to a third of the call-sequence
# targets' time, and only a raw pointer to a dead frame can be such a bug. The FFI layer
# hands out no pointer to a local (the strings it returns are static), and the drivers read
# every string returned.
set -euo pipefail
export ASAN_OPTIONS="${ASAN_OPTIONS-malloc_context_size=0:detect_stack_use_after_return=0}"
cd "$(dirname "$0")/.."
CARGO_FUZZ_VERSION=0.13.2

seconds=${FUZZ_SECONDS:-1800}
[ "${1:-}" = "--smoke" ] && seconds=30
targets=${FUZZ_TARGETS:-call_sequences call_sequences3 deserialize_state robot_description}
if [ -n "${FUZZ_RUNS:-}" ] && [ "${1:-}" != "--smoke" ]; then
    limit=(-runs="$FUZZ_RUNS")
    what="$FUZZ_RUNS executions"
else
    limit=(-max_total_time="$seconds")
    what="$seconds s"
fi

# Outputs read whole, not piped into grep -q: under pipefail a writer still writing when grep
# stops reading fails with SIGPIPE, and the test with it.
if ! grep -q "$CARGO_FUZZ_VERSION" <<< "$(cargo fuzz --version 2>/dev/null)"; then
    echo "==> installing cargo-fuzz $CARGO_FUZZ_VERSION (cargo install, from crates.io)"
    cargo install cargo-fuzz --version "$CARGO_FUZZ_VERSION" --locked --quiet
fi

if [ "${FUZZ_TOOLCHAIN:-}" != stable ] && grep -q '^nightly' <<< "$(rustup toolchain list 2>/dev/null)"; then
    fuzz=(cargo +nightly fuzz)
    echo "==> toolchain: $(rustup run nightly rustc --version)"
else
    # No nightly to be had (a machine of this kind fetches no toolchain): use stable with
    # RUSTC_BOOTSTRAP=1 rather than try to install one.
    export RUSTC_BOOTSTRAP=1
    fuzz=(cargo fuzz)
    echo "==> toolchain: $(rustc --version) with RUSTC_BOOTSTRAP=1"
fi
# CPU seconds (user + system) of this shell's finished children so far, written to $1 (bash's
# `times`, run in this shell: in a command substitution it would count the subshell's own).
children_cpu() {
    times >"$1.times"
    tail -1 "$1.times" | awk '{
        n = 0
        for (i = 1; i <= 2; i++) { split($i, p, "m"); sub("s", "", p[2]); n += p[1] * 60 + p[2] }
        print n
    }' >"$1"
    rm -f "$1.times"
}
# The fuzz builds have their own target dirs (sanitizer flags differ from every other build):
# the AddressSanitizer build in fuzz/target, the fast one's binaries in fuzz/target/fast. They
# share one build directory (cargo's build.build-dir, fuzz/target): what does not depend on
# the sanitizer flags, the build scripts and proc macros (bindgen, clang-sys, the C build
# helpers) and their dependencies, is compiled once; the instrumented crates twice, the
# dependencies side by side (cargo keeps artifacts of different RUSTFLAGS apart), the crate
# itself in turn (see the replay below).
export CARGO_TARGET_DIR="${FUZZ_TARGET_DIR:-$PWD/fuzz/target}"
asan_dir=$CARGO_TARGET_DIR
shared_build_dir=$CARGO_TARGET_DIR
asan_build=(-O --debug-assertions)
case "${FUZZ_SANITIZER:-none}" in
    none) fuzz_dir=$CARGO_TARGET_DIR/fast
          fuzz_build=(-O --debug-assertions -s none --no-trace-compares) ;;
    address) fuzz_dir=$asan_dir
          fuzz_build=("${asan_build[@]}") ;;
    *) echo "FUZZ_SANITIZER is none (the default) or address, not ${FUZZ_SANITIZER}" >&2; exit 2 ;;
esac

if [ "${1:-}" = "--coverage" ]; then
    # The profile runtime's llvm-cov must be the toolchain's own (the format follows its LLVM).
    toolchain=nightly
    [ "${fuzz[0]}${fuzz[1]}" = "cargo+nightly" ] || toolchain=$(rustup show active-toolchain | cut -d' ' -f1)
    sysroot=$(rustc +"$toolchain" --print sysroot)
    llvm_bin=$(echo "$sysroot"/lib/rustlib/*/bin)
    if [ ! -x "$llvm_bin/llvm-cov" ]; then
        echo "==> installing llvm-tools for $toolchain (rustup component add)"
        rustup component add llvm-tools --toolchain "$toolchain"
        llvm_bin=$(echo "$sysroot"/lib/rustlib/*/bin)
    fi
    triple=$(rustc +"$toolchain" -vV | sed -n 's/^host: //p')
    profiles=()
    for target in $targets; do
        mkdir -p "fuzz/corpus/$target" "fuzz/seeds/$target"
        # A copy: a fuzzer running meanwhile replaces corpus files as it shortens them.
        inputs="fuzz/coverage/$target/inputs"
        rm -rf "$inputs" && mkdir -p "$inputs"
        cp "fuzz/corpus/$target/." "fuzz/seeds/$target/." -r "$inputs/" 2>/dev/null || true
        echo "==> coverage of $target (replaying $(find "$inputs" -type f | wc -l) inputs: seeds and corpus)"
        (cd fuzz && "${fuzz[@]}" coverage "$target" "coverage/$target/inputs") >"fuzz/coverage/$target.log" 2>&1 ||
            { tail -5 "fuzz/coverage/$target.log"; exit 1; }
        profiles+=("fuzz/coverage/$target/coverage.profdata")
        bins+=("$CARGO_TARGET_DIR/$triple/coverage/$triple/release/$target")
    done
    # Every target's lines of src/fmi/ together: one report over the merged profiles.
    "$llvm_bin/llvm-profdata" merge -sparse "${profiles[@]}" -o fuzz/coverage/all.profdata
    objects=()
    for b in "${bins[@]:1}"; do objects+=(-object "$b"); done
    "$llvm_bin/llvm-cov" report "${bins[0]}" "${objects[@]}" \
        -instr-profile=fuzz/coverage/all.profdata "$PWD/src/fmi/" | tee fuzz/coverage/report.txt
    echo "fuzz coverage of src/fmi/ ($targets): $(awk '/^TOTAL/ {print $(NF-3), "of lines"}' fuzz/coverage/report.txt)"
    exit 0
fi

start=$(date +%s)
echo "==> cargo fuzz build ${fuzz_build[*]}"
(cd fuzz && CARGO_TARGET_DIR=$fuzz_dir CARGO_BUILD_BUILD_DIR=$shared_build_dir "${fuzz[@]}" build "${fuzz_build[@]}")
echo "    built in $(( $(date +%s) - start )) s"

# Reports a finding of target $2 (what and when: $3, exit $4) from the log $1.
report() {
    grep -E "ERROR|panicked|SUMMARY|Test unit written|timeout|abort|logger|wrote past|serialized past" "$1" | head -20
    echo "fuzz $2: $3 (exit $4); see fuzz/artifacts/$2/"
}

fail=0
replay=()
for target in $targets; do
    # A target without committed seeds gets an empty folder (libFuzzer needs it to exist).
    mkdir -p "fuzz/corpus/$target" "fuzz/artifacts/$target" "fuzz/seeds/$target"
    log=$(mktemp)
    echo "==> fuzzing $target for $what"
    t0=$(date +%s)
    children_cpu "$log.cpu0"
    set +e
    (cd fuzz && CARGO_TARGET_DIR=$fuzz_dir CARGO_BUILD_BUILD_DIR=$shared_build_dir "${fuzz[@]}" run "${fuzz_build[@]}" "$target" \
        "corpus/$target" "seeds/$target" -- \
        "${limit[@]}" -seed=1 -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1) >"$log" 2>&1
    rc=$?
    set -e
    took=$(( $(date +%s) - t0 ))
    children_cpu "$log.cpu1"
    cpu=$(awk -v a="$(cat "$log.cpu0")" -v b="$(cat "$log.cpu1")" 'BEGIN {print b - a}')
    rm -f "$log.cpu0" "$log.cpu1"
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    corpus=$(find "fuzz/corpus/$target" -type f | wc -l)
    # Edges reached: after the seeds and corpus were run, and at the end.
    edges0=$(grep -m1 'INITED' "$log" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || true)
    edges1=$(grep -E '^#[0-9]+' "$log" | tail -1 | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || true)
    if [ $rc = 0 ]; then
        per_cpu=$(awk -v n="${execs:-0}" -v c="$cpu" 'BEGIN {if (c > 0) printf "%d", n / c; else print "?"}')
        echo "fuzz $target: ${execs:-?} executions in $took s (${rate:-?}/s; $per_cpu per CPU second), edges ${edges0:-?} -> ${edges1:-?}, corpus $corpus, no finding"
        replay+=("$target")
    else
        fail=1
        report "$log" "$target" "FINDING after ${execs:-?} executions" $rc
    fi
    rm -f "$log"
done

# Every kept input of each target fuzzed without a finding, once under AddressSanitizer
# (-runs=0: run the corpus, mutate nothing). Built only now, after all the fuzzing: the
# crate is also a cdylib, whose outputs carry no hash, so the two builds of it overwrite each
# other in the shared build directory, and `cargo fuzz run` would rebuild the other one at
# every switch.
if [ "$fuzz_dir" != "$asan_dir" ] && [ ${#replay[@]} -gt 0 ]; then
    t0=$(date +%s)
    echo "==> cargo fuzz build ${asan_build[*]} (AddressSanitizer, for the replay)"
    (cd fuzz && CARGO_TARGET_DIR=$asan_dir CARGO_BUILD_BUILD_DIR=$shared_build_dir "${fuzz[@]}" build "${asan_build[@]}")
    echo "    built in $(( $(date +%s) - t0 )) s"
    for target in "${replay[@]}"; do
        log=$(mktemp)
        t0=$(date +%s)
        set +e
        (cd fuzz && CARGO_TARGET_DIR=$asan_dir CARGO_BUILD_BUILD_DIR=$shared_build_dir "${fuzz[@]}" run "${asan_build[@]}" "$target" \
            "corpus/$target" "seeds/$target" -- -runs=0 -timeout=10 -rss_limit_mb=2048) >"$log" 2>&1
        rc=$?
        set -e
        inputs=$(find "fuzz/corpus/$target" "fuzz/seeds/$target" -type f | wc -l)
        if [ $rc = 0 ]; then
            echo "fuzz $target: the $inputs inputs of seeds and corpus replayed under AddressSanitizer in $(( $(date +%s) - t0 )) s, no finding"
        else
            fail=1
            report "$log" "$target" "FINDING under AddressSanitizer, replaying the $inputs inputs of seeds and corpus" $rc
        fi
        rm -f "$log"
    done
fi
echo "==> fuzzing took $(( $(date +%s) - start )) s in all"
[ $fail = 0 ] || exit 1
