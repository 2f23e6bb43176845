"""Where things live: the scenario and study files (package data), the built FMUs, outputs.

Nothing here depends on where the package sits: the scenario and study files ship inside the
package, and the FMUs and the outputs are found relative to the current directory (or where
the user says), so an installed ``astsmc`` works from any folder.
"""

from __future__ import annotations

import os
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent.parent  # astsmc_harness/, whose data folders these are

#: The paper's scenarios, shipped as package data (``astsmc list``).
SCENARIO_DIR = _PACKAGE / "scenarios"

#: The built-in parameter studies, shipped as package data (``astsmc sweep NAME``), beside the
#: code that runs them.
STUDY_DIR = _PACKAGE / "studies" / "builtin"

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


def arm_identifier(robot: str) -> str:
    """The plant FMU's modelIdentifier for a robot: ``Panda`` -> ``PandaArm`` (a name that
    already ends in ``Arm`` is kept), the rule ``build-fmu.sh`` names ``dist/<Robot>/`` by."""
    return robot if robot.endswith("Arm") else f"{robot}Arm"


def robot_fmu_files(robot: str) -> dict[str, str]:
    """The FMU file of each role in a robot's folder ``dist/<Robot>/``."""
    return {
        "Trajectory": FMU_FILES["Trajectory"],
        "Controller": FMU_FILES["Controller"],
        "Plant": f"{arm_identifier(robot)}.fmu",
    }


def robot_dir(directory: Path | str | None, robot: str) -> Path:
    """The folder of a robot's FMUs: ``<directory>/<robot>/`` (``dist/Panda/``), or
    ``directory`` itself when it already is that folder (it holds ``<Robot>Arm.fmu``)."""
    d = Path(directory) if directory is not None else dist_dir()
    if not (d / robot).is_dir() and (d / robot_fmu_files(robot)["Plant"]).is_file():
        return d
    return d / robot


def fmu_paths(directory: Path | str | None = None, robot: str | None = None) -> dict[str, Path]:
    """Paths of the three FMUs in ``directory`` (default :func:`dist_dir`), by role.

    ``robot`` (``"Panda"``): the FMUs of that robot, ``<directory>/<robot>/`` with the plant
    ``<Robot>Arm.fmu`` (:func:`robot_dir`). Without it, the 2-link set of ``directory``; a
    folder that lacks a file of that name (a user's robot built with ``build-fmu.sh --robot``)
    gets the FMU whose modelDescription fits the role, when exactly one does
    (:func:`discover_roles`)."""
    if robot is not None:
        d = robot_dir(directory, robot)
        return {role: d / name for role, name in robot_fmu_files(robot).items()}
    d = Path(directory) if directory is not None else dist_dir()
    paths = {role: d / name for role, name in FMU_FILES.items()}
    missing = [role for role, p in paths.items() if not p.is_file()]
    if missing and d.is_dir():
        found = discover_roles(d)
        for role in missing:
            if role in found:
                paths[role] = found[role]
    return paths


def fmu_role(model_description) -> str | None:
    """The role an FMU can play, from its interface (fmpy's ``ModelDescription``): the
    trajectory has Real outputs ``q_ref[i]`` and no inputs; the controller reads ``q_ref[i]``
    and ``q[i]`` and writes ``tau[i]``; the plant reads ``tau[i]`` and writes ``q[i]``."""
    ins = {v.name.split("[")[0] for v in model_description.modelVariables if v.causality == "input"}
    outs = {v.name.split("[")[0] for v in model_description.modelVariables if v.causality == "output"}
    if "q_ref" in outs and not ins:
        return "Trajectory"
    if {"q_ref", "q"} <= ins and "tau" in outs:
        return "Controller"
    if "tau" in ins and "q" in outs:
        return "Plant"
    return None


def discover_roles(directory: Path | str) -> dict[str, Path]:
    """Role -> the one FMU of ``directory`` whose modelDescription fits it (:func:`fmu_role`);
    a role that no FMU or several fit is left out."""
    from fmpy import read_model_description

    by_role: dict[str, list[Path]] = {}
    for path in sorted(Path(directory).glob("*.fmu")):
        try:
            role = fmu_role(read_model_description(str(path), validate=False))
        except Exception:  # not an FMU we can read: not a candidate
            continue
        if role is not None:
            by_role.setdefault(role, []).append(path)
    return {role: paths[0] for role, paths in by_role.items() if len(paths) == 1}


def canonical_role(name: str) -> str:
    """Map a component name as a user may type it to its role name, or raise ``KeyError``."""
    key = name.strip().lower()
    if key in ROLE_ALIASES:
        return ROLE_ALIASES[key]
    if key.endswith("arm") and key[:-3].isalnum():  # a robot's plant: PandaArm, Puma560Arm
        return "Plant"
    raise KeyError(
        f"unknown component {name!r}; expected one of {', '.join(FMU_FILES)} "
        "(or the FMU model names JointTrajectory, SlidingModeController, TwoLinkArm, <Robot>Arm)"
    )
