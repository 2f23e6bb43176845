"""``./build-fmu.sh``'s refusals of arguments that would lose or overwrite FMUs.

Each case is refused in one line on standard error, with exit status 2, before anything is
installed, built or written: ``dist/`` is the same before and after.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
URDF = "examples/robots/three_link.urdf"


def tree(folder: Path) -> list[tuple[str, int, int]]:
    """Every file and folder below ``folder`` with its size and modification time."""
    if not folder.exists():
        return []
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*"))


def refused(*args: str) -> str:
    before = tree(REPO / "dist")
    out = subprocess.run(["./build-fmu.sh", *args], cwd=REPO, capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    assert out.stdout == ""
    assert tree(REPO / "dist") == before
    lines = out.stderr.splitlines()
    assert len(lines) == 1, out.stderr
    return lines[0]


def test_name_without_robot_is_an_error() -> None:
    assert refused("--name", "MyArm") == (
        "error: --name MyArm names the robot of --robot FILE, and no --robot was given"
    )


def test_force_without_robot_is_an_error() -> None:
    assert refused("--force") == ("error: --force replaces the dist/ folder of --robot FILE, and no --robot was given")


@pytest.mark.parametrize(
    ("name", "folder"), [("Panda", "Panda"), ("panda", "Panda"), ("UR5", "UR5"), ("Puma560", "Puma560")]
)
def test_a_shipped_robots_name_is_refused(name: str, folder: str) -> None:
    assert refused("--robot", URDF, "--name", name) == (
        f"error: --name {name}: dist/{folder}/ holds the shipped robot {folder}'s FMUs; "
        "choose another name, or pass --force to replace them"
    )


def test_the_fmi3_folder_is_refused_as_a_name() -> None:
    assert refused("--robot", URDF, "--name", "Fmi3") == (
        "error: --name Fmi3: dist/fmi3/ holds the 2-link FMI 3.0 FMUs; "
        "choose another name, or pass --force to replace them"
    )
