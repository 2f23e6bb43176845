"""``./build-fmu.sh``'s refusals of arguments that would lose or overwrite FMUs.

Each case is refused in one line on standard error: a bad argument with exit status 2 before
anything is installed or built, a description the reader refuses with exit status 1 before
anything is written. ``dist/`` is the same before and after.
"""

from __future__ import annotations

import os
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


def test_chain_options_without_robot_are_an_error() -> None:
    assert refused("--tip", "tool0") == ("error: --tip chooses the chain of --robot FILE, and no --robot was given")


# --- descriptions refused by the reader: one line naming the user's file (and the line), exit
# status 1, before anything is written; an earlier dist/ThreeLink/ (test.sh builds it) stays.

INERTIAL = (
    '<inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/>'
    '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>'
)


def serial(n: int) -> str:
    """l0 -> l1 -> ... -> ln, one element per line (line 1 is <robot>)."""
    lines = ['<robot name="s">', '  <link name="l0"/>']
    for i in range(1, n + 1):
        lines.append(f'  <link name="l{i}">{INERTIAL}</link>')
        lines.append(
            f'  <joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
            '<origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>'
        )
    return "\n".join([*lines, "</robot>"]) + "\n"


def hand() -> str:
    """serial(2) with two fingers on l2: a tree."""
    text = serial(2).replace("</robot>", "")
    for f in ("f1", "f2"):
        text += (
            f'  <link name="{f}">{INERTIAL}</link>\n'
            f'  <joint name="{f}_joint" type="prismatic"><parent link="l2"/><child link="{f}"/>'
            '<axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>\n'
        )
    return text + "</robot>\n"


BAD = {
    "empty": ("", [], "malformed description: the file is empty"),
    "truncated": (
        serial(2)[: serial(2).index('<joint name="j2"') + 20],
        [],
        "malformed description: the file ends at line 6 inside <robot> (opened at line 1): is it truncated?",
    ),
    "not XML": (
        "name my arm\njoint j1 revolute a=0\n",
        [],
        'line 1: malformed description: this is not XML: the text begins with "name my arm\\njoint j1 rev", not with <',
    ),
    "a word for a number": (
        serial(2).replace('<mass value="1"/>', '<mass value="heavy"/>', 1),
        [],
        'line 3: malformed description: link l1: <mass value="heavy">: "heavy" is not a number',
    ),
    "no inertial on a moving link": (
        serial(2).replace(f'<link name="l2">{INERTIAL}</link>', '<link name="l2"/>'),
        [],
        "line 5: link l2: mass 0 kg is not positive (a moving body needs an <inertial> with mass > 0)",
    ),
    "a joint type URDF does not have": (
        serial(2).replace('type="revolute"', 'type="ball"', 1),
        [],
        'line 4: malformed description: joint j1: type "ball" is not a URDF joint type '
        "(revolute, continuous, prismatic, fixed, floating, planar, spherical)",
    ),
    "nine joints": (serial(9), [], "9 moving joints: at most 8 are supported"),
    "seventeen joints": (serial(17), [], "17 moving joints: at most 8 are supported"),
    "a tree without a tip": (
        hand(),
        [],
        "the links form a tree (link l2 carries two moving branches): name the arm's last link "
        "with --tip, one of: f1, f2",
    ),
    "an unknown tip": (hand(), ["--tip", "tool0"], "--tip tool0: the description has no link tool0"),
    "an unknown base": (hand(), ["--base", "world", "--tip", "f1"], "--base world: the description has no link world"),
    "branches neither merged nor dropped": (
        hand(),
        ["--tip", "f1", "--branches", "keep"],
        "--branches keep: the branches are merge or drop",
    ),
}


@pytest.mark.parametrize("case", BAD)
def test_a_bad_description_is_refused_in_one_line_and_dist_is_unchanged(tmp_path: Path, case: str) -> None:
    text, options, message = BAD[case]
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    before = tree(REPO / "dist")
    out = subprocess.run(
        ["./build-fmu.sh", "--robot", str(path), "--name", "ThreeLink", *options],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode == 1, (out.returncode, out.stdout, out.stderr)
    assert out.stderr.splitlines() == [f"error: {path}: {message}"]
    assert tree(REPO / "dist") == before


def test_a_description_over_the_size_limit_is_refused_before_it_is_read(tmp_path: Path) -> None:
    path = tmp_path / "huge.urdf"
    path.write_text(serial(2) + " " * (4 << 20))
    size = path.stat().st_size
    before = tree(REPO / "dist")
    out = subprocess.run(
        ["./build-fmu.sh", "--robot", str(path)], cwd=REPO, capture_output=True, text=True, timeout=300, check=False
    )
    assert out.returncode == 1, out.stderr
    assert out.stderr.splitlines() == [f"error: {path}: the description is {size} bytes long; at most 4194304 are read"]
    assert tree(REPO / "dist") == before


def test_the_path_is_named_as_the_user_wrote_it(tmp_path: Path) -> None:
    (tmp_path / "arm.urdf").write_text("")
    out = subprocess.run(
        [str(REPO / "build-fmu.sh"), "--robot", "arm.urdf"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert out.returncode == 1, out.stderr
    assert out.stderr.splitlines() == ["error: arm.urdf: malformed description: the file is empty"]


def test_a_build_that_fails_after_the_check_leaves_the_previous_folder(tmp_path: Path) -> None:
    """A failure past the description check (here fmutool reporting an error on every FMU,
    through a venv whose fmutool is a stand-in) leaves dist/ThreeLink/ as it was and no
    partial folder behind. Needs dist/ThreeLink/ (test.sh builds it first)."""
    venv = REPO / ".venv"
    fake = tmp_path / "venv"
    (fake / "bin").mkdir(parents=True)
    for name in ("python", "fmpy"):
        (fake / "bin" / name).symlink_to(venv / "bin" / name)
    (fake / ".requirements.sha256").write_text((venv / ".requirements.sha256").read_text())
    fmutool = fake / "bin" / "fmutool"
    fmutool.write_text("#!/bin/sh\necho 'ERROR: a stand-in that fails'\n")
    fmutool.chmod(0o755)
    assert (REPO / "dist" / "ThreeLink" / "ThreeLinkArm.fmu").is_file(), "build ThreeLink first (test.sh does)"
    before = tree(REPO / "dist")
    out = subprocess.run(
        ["./build-fmu.sh", "--robot", URDF, "--name", "ThreeLink"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
        env={**os.environ, "VENV": str(fake)},
    )
    assert out.returncode == 1, (out.stdout, out.stderr)
    assert "fmutool -check reported a problem" in out.stderr
    assert out.stderr.splitlines()[-1] == "error: dist/ThreeLink/ not written (see above); dist/ is as it was"
    assert tree(REPO / "dist") == before
    assert not list((REPO / "dist").glob(".*.partial"))
