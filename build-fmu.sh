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
#   ./build-fmu.sh --robot path/to/arm.urdf [--name MyArm] [--base LINK] [--tip LINK]
#                  [--branches merge|drop] [--force]
#                            build only your own robot: its FMUs (FMI 2.0 and 3.0) and its
#                            closed-loop SSP into dist/MyArm/ (the name defaults to the file's
#                            name; a .dh table works too), in seconds once the crate is built.
#                            --base and --tip pick the arm's chain out of a tree (a hand, a
#                            mobile base, a quadruped); --branches says whether the links off
#                            it are merged as payload (default) or dropped. Built in a
#                            temporary folder and moved into dist/MyArm/ only when every FMU
#                            and the SSP are valid: a failure leaves dist/ as it was. A name
#                            that is a shipped robot's (Puma560, Panda, UR5) or fmi3, in any
#                            case, is refused: its folder in dist/ holds FMUs this script
#                            builds; --force replaces it all the same.
#
# Besides the 2-link FMUs in dist/, every robot shipped in robots/ gets a folder
# dist/<Robot>/ with <Robot>Arm.fmu (the plant), SlidingModeController.fmu and
# JointTrajectory.fmu, each carrying the robot's description in resources/, the same
# three as FMI 3.0 in dist/<Robot>/fmi3/, and closed-loop.ssp (the three at their defaults).
set -euo pipefail
caller=$PWD
cd "$(dirname "$0")"
root=$PWD
update=0
force=0
user_robot=""
user_name=""
chain=()
# The shipped robots: folder in robots/ -> name in dist/.
shipped="puma560:Puma560 panda:Panda ur5:UR5"
while [ $# -gt 0 ]; do
    case "$1" in
        --update) update=1 ;;
        --robot) user_robot="${2:?--robot needs a URDF or DH file}"; shift ;;
        --name) user_name="${2:?--name needs a name}"; shift ;;
        --base|--tip|--branches) chain+=("$1" "${2:?$1 needs a value}"); shift ;;
        --force) force=1 ;;
        *) echo "usage: $0 [--update] [--robot FILE [--name NAME] [--base LINK] [--tip LINK] [--branches merge|drop] [--force]]" >&2; exit 2 ;;
    esac
    shift
done
if [ -z "$user_robot" ]; then
    [ -z "$user_name" ] || { echo "error: --name $user_name names the robot of --robot FILE, and no --robot was given" >&2; exit 2; }
    [ $force = 0 ] || { echo "error: --force replaces the dist/ folder of --robot FILE, and no --robot was given" >&2; exit 2; }
    [ ${#chain[@]} = 0 ] || { echo "error: ${chain[0]} chooses the chain of --robot FILE, and no --robot was given" >&2; exit 2; }
fi
if [ -n "$user_robot" ]; then
    # The path as the user wrote it, for messages; the file itself, from where they are.
    user_arg=$user_robot
    case "$user_robot" in /*) ;; *) user_robot=$caller/$user_robot ;; esac
    [ -f "$user_robot" ] || { echo "error: --robot $user_arg: no such file" >&2; exit 2; }
    case "$user_robot" in
        *.urdf|*.dh) ;;
        *) echo "error: --robot $user_arg: a robot description is a .urdf or a .dh file" >&2; exit 2 ;;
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
# Staging folders live in one temporary folder, removed on exit whatever happens; the stage
# folders of earlier versions of this script (build/fmu, build/fmu3: 28 MB per FMU) go too.
rm -rf build/fmu build/fmu3
tmp=$(mktemp -d build/stage.XXXXXX)
building=""
on_exit() {
    local rc=$?
    rm -rf "$tmp" dist/.*.partial
    if [ $rc != 0 ] && [ -n "$building" ]; then
        echo "error: dist/$building/ not written (see above); dist/ is as it was" >&2
    fi
}
trap on_exit EXIT

# fmpy validate and fmutool -check on one FMU; prints what is wrong and fails if anything is.
validate_one() {
    local fmu=$1 version=2.0 out fail=0
    [ "$(basename "$(dirname "$fmu")")" = fmi3 ] && version=3.0
    out=$("$VENV/bin/fmpy" validate "$fmu" 2>&1) || { echo "$out"; echo "fmpy validate failed: $fmu"; fail=1; }
    # fmutool reports problems on its output without failing, so read what it says. From a
    # here-string, not a pipe: under pipefail, `echo | grep -q` fails at random when grep
    # stops reading before echo has written everything (SIGPIPE).
    out=$("$VENV/bin/fmutool" -input "$fmu" -check 2>&1) || { echo "$out"; fail=1; }
    if grep -qE "^(WARNING|ERROR|CRITICAL)" <<< "$out" \
        || ! grep -q "compliant with FMI-$version" <<< "$out" \
        || ! grep -q "No semantic error" <<< "$out"; then
        echo "$out"; echo "fmutool -check reported a problem: $fmu"; fail=1
    fi
    return $fail
}

# validate_one on each FMU given, as many at a time as there are cores; fails if any fails.
validate() {
    local fmu k=0 fail=0 jobs
    jobs=$(nproc 2>/dev/null || echo 2)
    local logs=$tmp/validate
    mkdir -p "$logs"
    for fmu in "$@"; do
        k=$((k + 1))
        (validate_one "$fmu" > "$logs/$k.log" 2>&1 || echo "$fmu" > "$logs/$k.failed") &
        if (( k % jobs == 0 )); then wait; fi
    done
    wait
    for ((; k > 0; k--)); do
        if [ -f "$logs/$k.failed" ]; then cat "$logs/$k.log" >&2; fail=1; fi
    done
    rm -rf "$logs"
    return $fail
}

# One robot's FMUs, FMI 2.0 and 3.0, and its closed-loop SSP, into dist/<name>/: built and
# validated in dist/.<name>.partial/, then moved in place of the old folder. Each FMU
# carries the description and a manifest naming its family and chain in resources/;
# fmu-meta writes the XML from them with the loader the binary runs at instantiation, so
# the XML and the instance agree by construction.
families=$($meta families)
build_robot() {
    local name=$1 description=$2 family id stage file joints
    shift 2
    local options=("$@")
    building=$name
    file=$(basename "$description")
    joints=$($meta check "$description" "$@" | tr '\n' ' ')
    local out=dist/.$name.partial
    rm -rf "$out"
    mkdir -p "$out/fmi3"
    local arm_id=$name
    [[ "$arm_id" == *Arm ]] || arm_id="${name}Arm"
    for spec in "robot-arm:$arm_id" "robot-controller:SlidingModeController" "robot-trajectory:JointTrajectory"; do
        family=${spec%%:*}
        id=${spec#*:}
        grep -qx "$family" <<<"$families" || continue
        stage=$tmp/$name/$id
        mkdir -p "$stage/binaries/linux64" "$stage/documentation" "$stage/resources"
        cp "$description" "$stage/resources/$file"
        {
            printf '# Which model this FMU is; read by the binary at instantiation.\n'
            printf 'family = %s\nidentifier = %s\nrobot = %s\n' "$family" "$id" "$file"
            local k
            for ((k = 0; k < ${#options[@]}; k += 2)); do
                printf '%s = %s\n' "${options[k]#--}" "${options[k + 1]}"
            done
            printf '# The joints, in the order of the variables (q[1] is the first).\njoints = %s\n' "${joints% }"
        } > "$stage/resources/astsmc-model.cfg"
        $meta xml --resources "$stage/resources" > "$stage/modelDescription.xml"
        $meta html --resources "$stage/resources" > "$stage/documentation/index.html"
        cp "$lib" "$stage/binaries/linux64/$id.so"
        $meta package "$stage" "$out/$id.fmu" >/dev/null
        rm -rf "$stage/binaries"
        local stage3=$tmp/fmi3/$name/$id
        mkdir -p "$stage3"
        cp -r "$stage/resources" "$stage3/"
        package_fmi3 "$stage3" "$id" "$out/fmi3/$id.fmu"
        rm -rf "$stage" "$stage3"
    done
    validate "$out"/*.fmu "$out"/fmi3/*.fmu || return 1
    "$VENV/bin/python" -m astsmc_harness ssp --robot "$name" --fmu-dir "$out" --out "$out" >/dev/null
    # In place: the old folder's scenario SSPs are rewritten by the SSP step after this.
    rm -rf "dist/.$name.old"
    [ ! -e "dist/$name" ] || mv "dist/$name" "dist/.$name.old"
    mv "$out" "dist/$name"
    rm -rf "dist/.$name.old"
    for f in "dist/$name"/*.fmu "dist/$name"/fmi3/*.fmu "dist/$name"/*.ssp; do echo "==> $f"; done
    building=""
}

if [ -n "$user_robot" ]; then
    # Only the user's robot: refused before anything is written when the description is.
    if ! msg=$(cd "$caller" && "$root/$meta" check "$user_arg" "${chain[@]}" 2>&1 >/dev/null); then
        echo "error: $msg" >&2
        exit 1
    fi
    start=$(date +%s%N)
    build_robot "$user_name" "$user_robot" "${chain[@]}"
    ms=$(( ($(date +%s%N) - start) / 1000000 ))
    printf '==> dist/%s/ built and valid in %d.%01d s\n' "$user_name" $((ms / 1000)) $((ms % 1000 / 100))
    exit 0
fi

stale=0
for id in $($meta list); do
    stage=$tmp/$id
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
    package_fmi3 "$tmp/fmi3/$id" "$id" "dist/fmi3/$id.fmu"
    check_xml "$tmp/fmi3/$id/modelDescription.xml" "modelDescription/fmi3/$id.xml"
    echo "==> dist/fmi3/$id.fmu"
    rm -rf "$stage" "$tmp/fmi3/$id"
done
[ $stale = 0 ] || exit 1

for robot in $shipped; do
    build_robot "${robot#*:}" "robots/${robot%%:*}/${robot%%:*}.dh"
done

# SSP archives of the scenarios, written by the harness: dist/<scenario>.ssp, and
# dist/<Robot>/<scenario>.ssp for the scenarios that name a robot built above.
"$VENV/bin/python" -m astsmc_harness ssp --dist dist

echo "==> validating"
validate dist/*.fmu dist/fmi3/*.fmu
echo "==> all FMUs valid: $(ls dist/*.fmu dist/*/*.fmu dist/*/fmi3/*.fmu | tr '\n' ' ')"
