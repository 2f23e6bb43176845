#!/usr/bin/env bash
# Builds every FMU into dist/<modelIdentifier>.fmu (FMI 2.0) and dist/fmi3/<modelIdentifier>.fmu
# (FMI 3.0, the same models from the same binary), and the SSP archives, then validates each
# with `fmpy validate` and `fmutool -check`. On a fresh Debian machine it first installs what
# is missing: libclang (bindgen, for fmi-sys) and the pinned Python environment in .venv.
# Idempotent: cargo rebuilds only what changed, and the venv is rebuilt only when
# requirements.txt changes.
#
#   ./build-fmu.sh           build, package, validate
#   ./build-fmu.sh --update  also rewrite modelDescription/*.xml and modelDescription/fmi3/*.xml
#                            from the code (after a change of variables; commit the result)
#   ./build-fmu.sh --robot path/to/arm.urdf [--name MyArm] [--force]
#                            also build the FMUs and SSPs of your own robot into dist/MyArm/
#                            (the name defaults to the file's name; a .dh table works too).
#                            A name that is a shipped robot's (Puma560, Panda, UR5) or fmi3,
#                            in any case, is refused: its folder in dist/ holds FMUs this
#                            script builds; --force replaces it all the same.
#
# Besides the 2-link FMUs in dist/, every robot shipped in robots/ gets a folder
# dist/<Robot>/ with <Robot>Arm.fmu (the plant), SlidingModeController.fmu and
# JointTrajectory.fmu, each carrying the robot's description in resources/, and the same
# three as FMI 3.0 in dist/<Robot>/fmi3/.
set -euo pipefail
cd "$(dirname "$0")"
root=$PWD
update=0
force=0
user_robot=""
user_name=""
# The shipped robots: folder in robots/ -> name in dist/.
shipped="puma560:Puma560 panda:Panda ur5:UR5"
while [ $# -gt 0 ]; do
    case "$1" in
        --update) update=1 ;;
        --robot) user_robot="${2:?--robot needs a URDF or DH file}"; shift ;;
        --name) user_name="${2:?--name needs a name}"; shift ;;
        --force) force=1 ;;
        *) echo "usage: $0 [--update] [--robot FILE [--name NAME] [--force]]" >&2; exit 2 ;;
    esac
    shift
done
if [ -z "$user_robot" ]; then
    [ -z "$user_name" ] || { echo "error: --name $user_name names the robot of --robot FILE, and no --robot was given" >&2; exit 2; }
    [ $force = 0 ] || { echo "error: --force replaces the dist/ folder of --robot FILE, and no --robot was given" >&2; exit 2; }
fi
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
    if [ $force = 0 ]; then
        for reserved in fmi3 ${shipped}; do
            reserved=${reserved#*:}
            [ "${user_name,,}" = "${reserved,,}" ] || continue
            what="the shipped robot $reserved's FMUs"
            [ "$reserved" = fmi3 ] && what="the 2-link FMI 3.0 FMUs"
            echo "error: --name $user_name: dist/$reserved/ holds $what; choose another name, or pass --force to replace them" >&2
            exit 2
        done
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

# The FMI 3.0 FMU of model ID, staged in STAGE, into OUT: a built-in model, or the described
# model of STAGE/resources when that folder holds a manifest (put the resources there first).
package_fmi3() {
    local stage=$1 id=$2 out=$3 src=("$2")
    [ -f "$stage/resources/astsmc-model.cfg" ] && src=(--resources "$stage/resources")
    mkdir -p "$stage/binaries/x86_64-linux" "$stage/documentation" "$stage/terminalsAndIcons" "$(dirname "$out")"
    $meta xml3 "${src[@]}" > "$stage/modelDescription.xml"
    $meta html3 "${src[@]}" > "$stage/documentation/index.html"
    $meta terminals "${src[@]}" > "$stage/terminalsAndIcons/terminalsAndIcons.xml"
    cp "$lib" "$stage/binaries/x86_64-linux/$id.so"
    $meta package "$stage" "$out" >/dev/null
}

# Fails (sets stale) when the generated $1 differs from the committed $2, unless --update.
check_xml() {
    cmp -s "$1" "$2" && return 0
    if [ $update = 1 ]; then
        mkdir -p "$(dirname "$2")" && cp "$1" "$2" && echo "    updated $2"
    else
        echo "error: $2 differs from what the code declares;" >&2
        echo "       run ./build-fmu.sh --update and commit the result" >&2
        stale=1
    fi
}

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
    rm -rf "build/fmu3/$id"
    package_fmi3 "build/fmu3/$id" "$id" "dist/fmi3/$id.fmu"
    check_xml "build/fmu3/$id/modelDescription.xml" "modelDescription/fmi3/$id.xml"
    echo "==> dist/fmi3/$id.fmu"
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
        local stage3=build/fmu3/$name/$id
        rm -rf "$stage3"
        mkdir -p "$stage3"
        cp -r "$stage/resources" "$stage3/"
        package_fmi3 "$stage3" "$id" "dist/$name/fmi3/$id.fmu"
        echo "==> dist/$name/fmi3/$id.fmu"
    done
}

for robot in $shipped; do
    build_robot "${robot#*:}" "robots/${robot%%:*}/${robot%%:*}.dh"
done
[ -z "$user_robot" ] || build_robot "$user_name" "$user_robot"

# SSP archives of the closed loop, written by the harness: dist/<scenario>.ssp,
# and dist/<Robot>/<scenario>.ssp for the scenarios that name a robot built above.
if [ -f astsmc_harness/core/ssp.py ]; then
    "$VENV/bin/python" -m astsmc_harness ssp --dist dist
fi

echo "==> validating"
fail=0
for fmu in dist/*.fmu dist/*/*.fmu dist/*/fmi3/*.fmu; do
    version=2.0
    [ "$(basename "$(dirname "$fmu")")" = fmi3 ] && version=3.0
    out=$("$VENV/bin/fmpy" validate "$fmu" 2>&1) || { echo "$out"; echo "fmpy validate failed: $fmu" >&2; fail=1; }
    # fmutool reports problems on its output without failing, so read what it says. From a
    # here-string, not a pipe: under pipefail, `echo | grep -q` fails at random when grep
    # stops reading before echo has written everything (SIGPIPE).
    out=$("$VENV/bin/fmutool" -input "$fmu" -check 2>&1) || { echo "$out"; fail=1; }
    if grep -qE "^(WARNING|ERROR|CRITICAL)" <<< "$out" \
        || ! grep -q "compliant with FMI-$version" <<< "$out" \
        || ! grep -q "No semantic error" <<< "$out"; then
        echo "$out"; echo "fmutool -check reported a problem: $fmu" >&2; fail=1
    fi
done
[ $fail = 0 ] || exit 1
echo "==> all FMUs valid: $(ls dist/*.fmu dist/*/*.fmu dist/*/fmi3/*.fmu | tr '\n' ' ')"
