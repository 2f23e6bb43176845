#!/usr/bin/env bash
# Memory check of every FMU in dist/, dist/fmi3/ and each robot's dist/<Robot>/ (fmi3/): valgrind
# memcheck over
# examples/valgrind_driver.rs (FMI 2) and examples/valgrind_driver3.rs (FMI 3), which dlopen the
# FMU's binary and run instantiate -> initialize -> 1000 steps -> get/set/serialize/deserialize
# state -> error paths -> reset -> ... -> free, several times (FMI 3: also under event mode,
# the clock activated at every step, for the FMU that has one), and for a plant its Model
# Exchange face: event iteration, explicit Euler steps with directional (FMI 3: and adjoint)
# derivatives, state round trip, error paths.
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

# integers XML CHOICES: the `vr=value` settings of MEMCHECK_INTEGERS for the enumeration items
# of CHOICES ("name=item ...") present in the model (FMI 2 or 3), so that a path the defaults
# leave out is checked.
integers() {
    python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
want = dict(c.split("=") for c in sys.argv[2].split())
items = {}
for t in r.iter():
    if t.tag in ("SimpleType", "EnumerationType"):
        e = t.find("Enumeration") if t.tag == "SimpleType" else t
        items[t.get("name")] = {i.get("name"): i.get("value") for i in e.iter("Item")}
out = []
for v in r.find("ModelVariables"):
    name = v.get("name")
    if name in want:
        decl = v.get("declaredType") or v.find("Enumeration").get("declaredType")
        out.append(v.get("valueReference") + "=" + items[decl][want[name]])
print(",".join(out))' "$1" "$2"
}

# exchange XML: MEMCHECK_ME for a model with a <ModelExchange> face ("nx;derivative vrs;state
# and Float64 input vrs;their number of values"; FMI 2 or 3), empty for one without: the driver
# then runs that face too.
exchange() {
    python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
if r.find("ModelExchange") is None:
    sys.exit()
sv = list(r.find("ModelVariables"))
if r.get("fmiVersion", "").startswith("3"):
    by_vr = {v.get("valueReference"): v for v in sv}
    ders = [by_vr[d.get("valueReference")] for d in r.find("ModelStructure").iter("ContinuousStateDerivative")]
    states = [by_vr[d.get("derivative")] for d in ders]
    inputs = [v for v in sv if v.tag == "Float64" and v.get("causality") == "input"]
else:
    ders = [sv[int(u.get("index")) - 1] for u in r.find("ModelStructure").find("Derivatives")]
    states = [sv[int(d.find("Real").get("derivative")) - 1] for d in ders]
    inputs = [v for v in sv if v.get("causality") == "input" and v.find("Real") is not None]
size = lambda vs: sum(int(v.find("Dimension").get("start")) if v.find("Dimension") is not None else 1 for v in vs)
vr = lambda vs: ",".join(v.get("valueReference") for v in vs)
print(f"{size(ders)};{vr(ders)};{vr(states + inputs)};{size(states + inputs)}")' "$1"
}

# fmi2 FMU NAME [CHOICES] / fmi3 FMU NAME [CHOICES]: memcheck of one archive.
fmi2() {
    local fmu=$1 id dir guid reals
    id=$(basename "$fmu" .fmu)
    dir="$work/${2//\//-}"
    python3 -m zipfile -e "$fmu" "$dir"
    guid=$(grep -o -m1 'guid="[^"]*"' "$dir/modelDescription.xml" | cut -d'"' -f2)
    reals=$(python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
print(",".join(v.get("valueReference") for v in r.iter("ScalarVariable") if v.find("Real") is not None))' "$dir/modelDescription.xml")
    MEMCHECK_INTEGERS=$(integers "$dir/modelDescription.xml" "${3:-}") \
        MEMCHECK_ME=$(exchange "$dir/modelDescription.xml") \
        memcheck "$2" "$driver" "$dir/binaries/linux64/$id.so" "$guid" "$repeat" "$reals"
}
fmi3() {
    local fmu=$1 id dir token reals n clock
    id=$(basename "$fmu" .fmu)
    dir="$work/${2//\//-}"
    python3 -m zipfile -e "$fmu" "$dir"
    # instantiationToken, the Float64 variables (not time) with their number of values, the clock
    read -r token reals n clock < <(python3 -c 'import sys, xml.etree.ElementTree as E
r = E.parse(sys.argv[1]).getroot()
v = [x for x in r.find("ModelVariables") if x.tag == "Float64" and x.get("causality") != "independent"]
n = sum(int(x.find("Dimension").get("start")) if x.find("Dimension") is not None else 1 for x in v)
c = [x.get("valueReference") for x in r.find("ModelVariables") if x.tag == "Clock"]
print(r.get("instantiationToken"), ",".join(x.get("valueReference") for x in v), n, c[0] if c else "-")' "$dir/modelDescription.xml")
    MEMCHECK_INTEGERS=$(integers "$dir/modelDescription.xml" "${3:-}") \
        MEMCHECK_ME=$(exchange "$dir/modelDescription.xml") \
        memcheck "$2" "$driver3" "$dir/binaries/x86_64-linux/$id.so" "$token" "$repeat" "$reals" "$n" "$clock"
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
for fmu in dist/*.fmu; do fmi2 "$fmu" "$(basename "$fmu" .fmu)"; done
for fmu in dist/fmi3/*.fmu; do fmi3 "$fmu" "fmi3/$(basename "$fmu" .fmu)"; done
# The robots' FMUs (joint stops, end effector, a Cartesian path of the trajectory), if built.
robots=$(for d in dist/*/; do if [ -f "$d$(basename "$d")Arm.fmu" ]; then basename "$d"; fi; done)
# The Panda's trajectory follows a circle from its default start posture (the 6-joint arms'
# default start posture, the middle of every range, is singular: the path would be refused).
for robot in $robots; do
    choices=""
    if [ "$robot" = Panda ]; then choices="cartesian_path=circle"; fi
    for fmu in "dist/$robot"/*.fmu; do fmi2 "$fmu" "$robot/$(basename "$fmu" .fmu)" "$choices"; done
    for fmu in "dist/$robot"/fmi3/*.fmu; do fmi3 "$fmu" "$robot/fmi3/$(basename "$fmu" .fmu)" "$choices"; done
done
[ $fail = 0 ] || { echo "valgrind found errors or leaks" >&2; exit 1; }
echo "==> valgrind: no invalid access, no definite or indirect leak in $(ls dist/*.fmu dist/fmi3/*.fmu $(for r in $robots; do echo "dist/$r/*.fmu dist/$r/fmi3/*.fmu"; done) | wc -l) FMUs"
