#!/usr/bin/env bash
# Memory check of every FMU in dist/ and dist/fmi3/: valgrind memcheck over
# examples/valgrind_driver.rs (FMI 2) and examples/valgrind_driver3.rs (FMI 3), which dlopen the
# FMU's binary and run instantiate -> initialize -> 1000 steps -> get/set/serialize/deserialize
# state -> error paths -> reset -> ... -> free, several times (FMI 3: also under event mode,
# the clock activated at every step, for the FMU that has one).
# Fails on any invalid read/write, any use of uninitialised memory, and any leak that is
# "definitely lost" or "indirectly lost". Installs valgrind (Debian package) if missing.
#
#   scripts/valgrind.sh            every dist/*.fmu, 3 repetitions each
#   REPEAT=10 scripts/valgrind.sh  more repetitions
set -euo pipefail
cd "$(dirname "$0")/.."
repeat=${REPEAT:-3}

# shellcheck source=scripts/setup.sh
source scripts/setup.sh
ensure_valgrind
ls dist/*.fmu >/dev/null 2>&1 || { echo "error: no dist/*.fmu: run ./build-fmu.sh first" >&2; exit 1; }

echo "==> cargo build --release --example valgrind_driver --example valgrind_driver3"
cargo build --release --quiet --example valgrind_driver --example valgrind_driver3
driver="${CARGO_TARGET_DIR:-target}/release/examples/valgrind_driver"
driver3="${CARGO_TARGET_DIR:-target}/release/examples/valgrind_driver3"

# memcheck NAME DRIVER ARGS...: runs the driver under valgrind, prints one line, sets fail.
memcheck() {
    local name=$1 log="$work/${1//\//-}.valgrind.log" status summary
    shift
    if valgrind --tool=memcheck --error-exitcode=99 --leak-check=full \
        --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect \
        --track-origins=yes --log-file="$log" "$@"; then
        status=ok
    else
        status=FAILED
        fail=1
        cat "$log"
    fi
    summary=$(grep -E "ERROR SUMMARY|definitely lost|indirectly lost|total heap usage" "$log" \
        | sed 's/^==[0-9]*== *//' | tr '\n' ';')
    echo "valgrind $name: $status; $summary"
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
for fmu in dist/*.fmu; do
    id=$(basename "$fmu" .fmu)
    python3 -m zipfile -e "$fmu" "$work/$id"
    guid=$(grep -o -m1 'guid="[^"]*"' "$work/$id/modelDescription.xml" | cut -d'"' -f2)
    reals=$(python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
print(",".join(v.get("valueReference") for v in r.iter("ScalarVariable") if v.find("Real") is not None))' "$work/$id/modelDescription.xml")
    memcheck "$id" "$driver" "$work/$id/binaries/linux64/$id.so" "$guid" "$repeat" "$reals"
done
for fmu in dist/fmi3/*.fmu; do
    id=$(basename "$fmu" .fmu)
    python3 -m zipfile -e "$fmu" "$work/fmi3-$id"
    # instantiationToken, the Float64 variables (not time) with their number of values, the clock
    read -r token reals n clock < <(python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
v = [x for x in r.find("ModelVariables") if x.tag == "Float64" and x.get("causality") != "independent"]
n = sum(int(x.find("Dimension").get("start")) if x.find("Dimension") is not None else 1 for x in v)
c = [x.get("valueReference") for x in r.find("ModelVariables") if x.tag == "Clock"]
print(r.get("instantiationToken"), ",".join(x.get("valueReference") for x in v), n, c[0] if c else "-")' "$work/fmi3-$id/modelDescription.xml")
    memcheck "fmi3/$id" "$driver3" "$work/fmi3-$id/binaries/x86_64-linux/$id.so" "$token" "$repeat" "$reals" "$n" "$clock"
done
[ $fail = 0 ] || { echo "valgrind found errors or leaks" >&2; exit 1; }
echo "==> valgrind: no invalid access, no definite or indirect leak in $(ls dist/*.fmu dist/fmi3/*.fmu | wc -l) FMUs"
