#!/usr/bin/env bash
# Memory check of every FMU in dist/: valgrind memcheck over examples/valgrind_driver.rs, which
# dlopens the FMU's binary and runs instantiate -> initialize -> 1000 steps -> get/set/
# serialize/deserialize state -> error paths -> reset -> ... -> free, several times.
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

echo "==> cargo build --release --example valgrind_driver"
cargo build --release --quiet --example valgrind_driver
driver="${CARGO_TARGET_DIR:-target}/release/examples/valgrind_driver"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
for fmu in dist/*.fmu; do
    id=$(basename "$fmu" .fmu)
    python3 -m zipfile -e "$fmu" "$work/$id"
    guid=$(grep -o 'guid="[^"]*"' "$work/$id/modelDescription.xml" | head -1 | cut -d'"' -f2)
    reals=$(python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
print(",".join(v.get("valueReference") for v in r.iter("ScalarVariable") if v.find("Real") is not None))' "$work/$id/modelDescription.xml")
    log="$work/$id.valgrind.log"
    if valgrind --tool=memcheck --error-exitcode=99 --leak-check=full \
        --errors-for-leak-kinds=definite,indirect --show-leak-kinds=definite,indirect \
        --track-origins=yes --log-file="$log" \
        "$driver" "$work/$id/binaries/linux64/$id.so" "$guid" "$repeat" "$reals"; then
        status=ok
    else
        status=FAILED
        fail=1
        cat "$log"
    fi
    summary=$(grep -E "ERROR SUMMARY|definitely lost|indirectly lost|total heap usage" "$log" \
        | sed 's/^==[0-9]*== *//' | tr '\n' ';')
    echo "valgrind $id: $status; $summary"
done
[ $fail = 0 ] || { echo "valgrind found errors or leaks" >&2; exit 1; }
echo "==> valgrind: no invalid access, no definite or indirect leak in $(ls dist/*.fmu | wc -l) FMUs"
