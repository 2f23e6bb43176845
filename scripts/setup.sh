# Shared set-up for build-fmu.sh, demo.sh and test.sh (sourced, not run).
# Installs only what is missing, so a second run costs nothing, and says what it installs.
#
#   ensure_system_packages   libclang for bindgen (fmi-sys), the Python venv module
#   ensure_venv              the pinned Python environment in $VENV (requirements.txt) and the
#                            harness installed in it (editable; pyproject.toml)
#   ensure_valgrind          valgrind (scripts/valgrind.sh)
#   missing_system_packages [ROOT]   prints the Debian packages missing under ROOT (default /);
#                                    the detection the functions above act on, testable on a fake root

VENV=${VENV:-$PWD/.venv}
export VENV

apt_install() {
    echo "==> installing Debian packages: $* (apt-get install)"
    local sudo=()
    [ "$(id -u)" = 0 ] || sudo=(sudo)
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
}

# True when ROOT holds a libclang that bindgen (clang-sys) can load, and clang's own headers
# (stddef.h, ...) that it parses the FMI headers with. clang-sys loads libclang.so,
# libclang.so.<n> or libclang-<version>.so*; libclang-cpp.so.* is the C++ interface, which it
# cannot use, and it is all that a fresh machine of this kind has.
has_loadable_libclang() {
    local root=${1:-} dir f name lib=0 headers=0
    local dirs=("$root"/usr/lib/llvm-*/lib "$root"/usr/lib/x86_64-linux-gnu "$root"/usr/lib "$root"/usr/local/lib)
    [ -z "$root" ] && [ -n "${LIBCLANG_PATH:-}" ] && dirs=("$LIBCLANG_PATH" "${dirs[@]}")
    for dir in "${dirs[@]}"; do
        for f in "$dir"/libclang*.so*; do
            [ -e "$f" ] || continue
            name=${f##*/}
            case $name in
                libclang-cpp*) ;;
                libclang.so | libclang.so.[0-9]* | libclang-[0-9]*.so*) lib=1 ;;
            esac
        done
    done
    for f in "$root"/usr/lib/llvm-*/lib/clang/*/include/stddef.h; do
        [ -e "$f" ] && headers=1
    done
    [ $lib = 1 ] && [ $headers = 1 ]
}

missing_system_packages() {
    local root=${1:-}
    local missing=()
    has_loadable_libclang "$root" || missing+=(libclang-dev)
    # `python3 -m venv` needs ensurepip, which Debian's python3 has only with python3-venv.
    if [ -z "$root" ]; then
        python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || missing+=(python3-venv)
    fi
    echo "${missing[@]}"
}

ensure_system_packages() {
    local missing
    missing=$(missing_system_packages)
    if [ -n "$missing" ]; then
        # shellcheck disable=SC2086
        apt_install $missing
        if ! has_loadable_libclang; then
            echo "error: libclang-dev is installed but no loadable libclang was found;" >&2
            echo "       set LIBCLANG_PATH to the folder of libclang.so" >&2
            return 1
        fi
    fi
}

ensure_valgrind() {
    command -v valgrind >/dev/null 2>&1 || apt_install valgrind
}

# The pinned set (requirements.txt), then the harness itself, editable, so that `astsmc` and
# `import astsmc_harness` work from any folder. The pinned set includes the build backend, so
# the package installs without a build environment (--no-build-isolation) and without pip
# re-resolving what is pinned (--no-deps).
ensure_venv() {
    local stamp="$VENV/.requirements.sha256"
    local want f inputs=()
    for f in requirements.txt pyproject.toml; do [ -f "$f" ] && inputs+=("$f"); done
    want=$(cat "${inputs[@]}" | sha256sum | cut -d' ' -f1)
    if [ ! -x "$VENV/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
        echo "==> creating $VENV: pinned packages from requirements.txt (pip install)"
        python3 -m venv "$VENV"
        "$VENV/bin/pip" install --quiet --disable-pip-version-check -r requirements.txt
        if [ -f pyproject.toml ]; then
            echo "==> installing the harness into $VENV (pip install --editable .)"
            "$VENV/bin/pip" install --quiet --disable-pip-version-check --no-deps --no-build-isolation --editable .
        fi
        echo "$want" > "$stamp"
    fi
}
