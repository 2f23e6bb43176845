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
#   ./build-fmu.sh --robot path/to/arm.urdf [--name MyArm]
#                            also build the FMUs and SSPs of your own robot into dist/MyArm/
#                            (the name defaults to the file's name; a .dh table works too)
#
# Besides the 2-link FMUs in dist/, every robot shipped in robots/ gets a folder
# dist/<Robot>/ with <Robot>Arm.fmu (the plant), SlidingModeController.fmu and
# JointTrajectory.fmu, each carrying the robot's description in resources/.
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
update=0
user_robot=""
user_name=""
while [ $# -gt 0 ]; do
    case "$1" in
        --update) update=1 ;;
        --robot) user_robot="${2:?--robot needs a URDF or DH file}"; shift ;;
        --name) user_name="${2:?--name needs a name}"; shift ;;
        *) echo "usage: $0 [--update] [--robot FILE [--name NAME]]" >&2; exit 2 ;;
    esac
    shift
done
if [ -n "$user_robot" ]; then
    [ -f "$user_robot" ] || { echo "error: --robot $user_robot: no such file" >&2; exit 2; }
    case "$user_robot" in
        *.urdf|*.dh) ;;
        *) echo "error: --robot $user_robot: a robot description is a .urdf or a .dh file" >&2; exit 2 ;;
    esac
    user_robot=$(cd "$(dirname "$user_robot")" && pwd)/$(basename "$user_robot")
    if [ -z "$user_name" ]; then
        # arm_v2.urdf -> ArmV2
        user_name=$(basename "$user_robot" | sed -E 's/\.(urdf|dh)$//; s/(^|[_ -])([a-z])/\U\2/g; s/[^A-Za-z0-9]//g')
    fi
    if ! [[ "$user_name" =~ ^[A-Za-z][A-Za-z0-9_]*$ ]]; then
        echo "error: --name $user_name: a name is a letter then letters, digits or _" >&2; exit 2
    fi
fi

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

# One robot's FMUs into dist/<name>/: each FMU carries the description and a manifest naming
# its family in resources/; fmu-meta writes the XML from them with the loader the binary runs
# at instantiation, so the XML and the instance agree by construction.
families=$($meta families)
build_robot() {
    local name=$1 description=$2 family id stage file
    file=$(basename "$description")
    rm -rf "build/fmu/$name" "dist/$name"
    mkdir -p "dist/$name"
    local arm_id=$name
    [[ "$arm_id" == *Arm ]] || arm_id="${name}Arm"
    for spec in "robot-arm:$arm_id" "robot-controller:SlidingModeController" "robot-trajectory:JointTrajectory"; do
        family=${spec%%:*}
        id=${spec#*:}
        grep -qx "$family" <<<"$families" || continue
        stage=build/fmu/$name/$id
        mkdir -p "$stage/binaries/linux64" "$stage/documentation" "$stage/resources"
        cp "$description" "$stage/resources/$file"
        printf '# Which model this FMU is; read by the binary at instantiation.\nfamily = %s\nidentifier = %s\nrobot = %s\n' \
            "$family" "$id" "$file" > "$stage/resources/astsmc-model.cfg"
        $meta xml --resources "$stage/resources" > "$stage/modelDescription.xml"
        $meta html --resources "$stage/resources" > "$stage/documentation/index.html"
        cp "$lib" "$stage/binaries/linux64/$id.so"
        $meta package "$stage" "dist/$name/$id.fmu" >/dev/null
        echo "==> dist/$name/$id.fmu"
    done
}

# The shipped robots: folder in robots/ -> name in dist/.
for robot in puma560:Puma560 panda:Panda ur5:UR5; do
    build_robot "${robot#*:}" "robots/${robot%%:*}/${robot%%:*}.dh"
done
[ -z "$user_robot" ] || build_robot "$user_name" "$user_robot"

# SSP archives of the closed loop, once the harness that writes them exists: dist/<scenario>.ssp,
# and dist/<Robot>/<scenario>.ssp for the scenarios that name a robot built above.
if [ -f astsmc_harness/ssp.py ]; then
    "$VENV/bin/python" -m astsmc_harness.ssp --dist dist
fi

echo "==> validating"
fail=0
for fmu in dist/*.fmu dist/*/*.fmu; do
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
echo "==> all FMUs valid: $(ls dist/*.fmu dist/*/*.fmu | tr '\n' ' ')"
