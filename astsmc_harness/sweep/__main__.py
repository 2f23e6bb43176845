"""``python -m astsmc_harness.sweep <study> ...``: the same as ``python -m astsmc_harness sweep``."""

import sys

from .cli import main

sys.exit(main())
