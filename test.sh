#!/usr/bin/env bash
# Every test: builds and validates the FMUs, then formatting, clippy (-D warnings), the API
# docs (-D warnings), the Rust tests (unit, integration against the built FMUs), the Python
# lint, format and type checks (ruff, mypy) and the Python tests (fmpy, SSP, harness).
# Fails on the first failure.
set -euo pipefail
cd "$(dirname "$0")"

./build-fmu.sh
# The worked example of docs/robots.md (your own URDF) is built too, and tested (--robot
# builds only that robot).
./build-fmu.sh --robot examples/robots/three_link.urdf --name ThreeLink
source scripts/setup.sh

echo "==> cargo fmt --check"
cargo fmt --all -- --check
echo "==> cargo clippy --all-targets -- -D warnings"
cargo clippy --quiet --all-targets -- -D warnings
echo "==> cargo doc (-D warnings: no broken or ambiguous doc link)"
RUSTDOCFLAGS="-D warnings" cargo doc --quiet --no-deps
echo "==> cargo test"
cargo test --quiet
echo "==> ruff check, ruff format --check, mypy (the Python harness; pyproject.toml)"
"$VENV/bin/ruff" check astsmc_harness tests/python
"$VENV/bin/ruff" format --check astsmc_harness tests/python
"$VENV/bin/mypy" astsmc_harness
echo "==> pytest"
"$VENV/bin/python" -m pytest -q tests/python

# --- reliability: memory check of every FMU, fuzz smoke run (30 s per target) ---
echo "==> valgrind memcheck"
scripts/valgrind.sh
echo "==> fuzz smoke run"
scripts/fuzz.sh --smoke
