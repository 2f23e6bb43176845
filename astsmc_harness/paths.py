"""Where things live: the scenario and study files (package data), the built FMUs, outputs.

Nothing here depends on where the package sits: the scenario and study files ship inside the
package, and the FMUs and the outputs are found relative to the current directory (or where
the user says), so an installed ``astsmc`` works from any folder.
"""

from __future__ import annotations

import os
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent

#: The paper's scenarios, shipped as package data (``astsmc list``).
SCENARIO_DIR = _PACKAGE / "scenarios"

#: The built-in parameter studies, shipped as package data (``astsmc sweep NAME``).
STUDY_DIR = _PACKAGE / "studies"

#: Default root of every output (``run``, ``paper``, ``demo``, ``sweep``): ``out/`` of the
#: current directory.
OUT_DIR = Path("out")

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
    """The folder with the built FMUs: ``$ASTSMC_DIST`` if set, else ``dist/`` of the current
    directory (where ``./build-fmu.sh`` writes them). ``--fmus DIR`` overrides both."""
    env = os.environ.get("ASTSMC_DIST")
    return Path(env).resolve() if env else Path.cwd() / "dist"


def display_path(path: Path | str) -> str:
    """``path`` relative to the current directory when inside it, else absolute (for records)."""
    p = Path(path).resolve()
    cwd = Path.cwd().resolve()
    return str(p.relative_to(cwd)) if p.is_relative_to(cwd) else str(p)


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
