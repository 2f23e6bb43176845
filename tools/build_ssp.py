#!/usr/bin/env python3
"""Write dist/<scenario>.ssp for the robot scenarios (5.2, 5.3, 5.4); see astsmc_harness.ssp.

    tools/build_ssp.py [--dist DIR | --fmu-dir DIR --out DIR] [--no-validate] [scenario ...]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from astsmc_harness.ssp import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
