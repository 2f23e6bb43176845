"""Where things live: the repository root, the built FMUs, the scenario files, the report."""

from __future__ import annotations

import os
from pathlib import Path

#: The repository root (the package sits at the root, so ``python -m astsmc_harness`` works there).
REPO_ROOT = Path(__file__).resolve().parent.parent

#: Scenario data files shipped with the repository.
SCENARIO_DIR = REPO_ROOT / "scenarios"

#: Where the generated report goes (``python -m astsmc_harness paper``).
REPORT_DIR = REPO_ROOT / "docs" / "report"

#: The three FMUs of the closed loop, by role. The role names are the component (element)
#: names used everywhere: ``--set Controller.sigma=0.02``, CSV columns, SSP elements.
FMU_FILES = {
    "Trajectory": "JointTrajectory.fmu",
    "Controller": "SlidingModeController.fmu",
    "Plant": "TwoLinkArm.fmu",
}

#: Accepted spellings of each role (case-insensitive), so that the FMU model names work too.
ROLE_ALIASES = {
    "trajectory": "Trajectory",
    "jointtrajectory": "Trajectory",
    "traj": "Trajectory",
    "reference": "Trajectory",
    "controller": "Controller",
    "slidingmodecontroller": "Controller",
    "ctrl": "Controller",
    "plant": "Plant",
    "twolinkarm": "Plant",
    "arm": "Plant",
    "robot": "Plant",
}


def dist_dir() -> Path:
    """The folder with the built FMUs: ``$ASTSMC_DIST`` if set, else ``<repo>/dist``."""
    env = os.environ.get("ASTSMC_DIST")
    return Path(env).resolve() if env else REPO_ROOT / "dist"


def fmu_paths(directory: Path | str | None = None) -> dict[str, Path]:
    """Paths of the three FMUs in ``directory`` (default :func:`dist_dir`), by role."""
    d = Path(directory) if directory is not None else dist_dir()
    return {role: d / name for role, name in FMU_FILES.items()}


def canonical_role(name: str) -> str:
    """Map a component name as a user may type it to its role name, or raise ``KeyError``."""
    key = name.strip().lower()
    if key in ROLE_ALIASES:
        return ROLE_ALIASES[key]
    raise KeyError(
        f"unknown component {name!r}; expected one of {', '.join(FMU_FILES)} "
        "(or the FMU model names JointTrajectory, SlidingModeController, TwoLinkArm)"
    )
