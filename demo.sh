#!/usr/bin/env bash
# The main job: builds the FMUs (installing what is missing), then runs the paper's Section 5.2
# closed loop (JointTrajectory -> SlidingModeController <-> TwoLinkArm in fmpy) for ASTSMC,
# ANFTSMC and ANSMC with the default settings, prints the metrics and writes the plots.
set -euo pipefail
cd "$(dirname "$0")"
./build-fmu.sh
source scripts/setup.sh
# out/demo is the demo's own folder: each run replaces it (--force), as it replaces a folder
# given with --out.
"$VENV/bin/python" -m astsmc_harness demo --force "$@"
