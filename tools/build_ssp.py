#!/usr/bin/env python3
"""Write dist/<scenario>.ssp for the robot scenarios (5.2, 5.3, 5.4); see astsmc_harness.core.ssp.

    tools/build_ssp.py [--dist DIR | --fmus DIR --out DIR] [--no-validate] [scenario ...]
"""

import sys

from astsmc_harness.core.ssp import main  # the installed harness (scripts/setup.sh installs it into .venv)

if __name__ == "__main__":
    sys.exit(main())
