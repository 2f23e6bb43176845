#!/usr/bin/env bash
# Builds every FMU into dist/<modelIdentifier>.fmu (and the SSP archives), then validates each
# with `fmpy validate` and `fmutool -check`. On a fresh Debian machine it first installs what
# is missing: libclang (bindgen, for fmi-sys) and the pinned Python environment in .venv.
# Idempotent: cargo rebuilds only what changed, and the venv is rebuilt only when
# requirements.txt changes.
#
#   ./build-fmu.sh           build, package, validate
#   ./build-fmu.sh --update  also rewrite modelDescription/*.xml from the code (after a
#                            change of variables; commit the result)
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
update=0
[ "${1:-}" = "--update" ] && update=1

# shellcheck source=scripts/setup.sh
source scripts/setup.sh
ensure_system_packages
ensure_venv

echo "==> cargo build --release"
cargo build --release --quiet -p astsmc_fmu --lib --bin fmu-meta
meta=target/release/fmu-meta
lib=target/release/libastsmc_fmu.so

mkdir -p dist build
stale=0
for id in $($meta list); do
    stage=build/fmu/$id
    rm -rf "$stage"
    mkdir -p "$stage/binaries/linux64" "$stage/documentation"
    $meta xml "$id" > "$stage/modelDescription.xml"
    if ! cmp -s "$stage/modelDescription.xml" "modelDescription/$id.xml"; then
        if [ $update = 1 ]; then
            cp "$stage/modelDescription.xml" "modelDescription/$id.xml"
            echo "    updated modelDescription/$id.xml"
        else
            echo "error: modelDescription/$id.xml differs from what the code declares;" >&2
            echo "       run ./build-fmu.sh --update and commit the result" >&2
            stale=1
            continue
        fi
    fi
    $meta html "$id" > "$stage/documentation/index.html"
    cp "$lib" "$stage/binaries/linux64/$id.so"
    $meta package "$stage" "dist/$id.fmu" >/dev/null
    echo "==> dist/$id.fmu"
done
[ $stale = 0 ] || exit 1

# SSP archives of the closed loop, once the harness that writes them exists.
if [ -f astsmc_harness/ssp.py ]; then
    "$VENV/bin/python" -m astsmc_harness.ssp --dist dist
fi

echo "==> validating"
fail=0
for fmu in dist/*.fmu; do
    out=$("$VENV/bin/fmpy" validate "$fmu" 2>&1) || { echo "$out"; echo "fmpy validate failed: $fmu" >&2; fail=1; }
    # fmutool reports problems on its output without failing, so read what it says.
    out=$("$VENV/bin/fmutool" -input "$fmu" -check 2>&1) || { echo "$out"; fail=1; }
    if echo "$out" | grep -qE "^(WARNING|ERROR|CRITICAL)" \
        || ! echo "$out" | grep -q "compliant with FMI-2.0" \
        || ! echo "$out" | grep -q "No semantic error"; then
        echo "$out"; echo "fmutool -check reported a problem: $fmu" >&2; fail=1
    fi
done
[ $fail = 0 ] || exit 1
echo "==> all FMUs valid: $(ls dist/*.fmu | tr '\n' ' ')"
