"""The harness is an installable package; the project refers to nothing outside itself.

- ``pip install`` of a copy of the package into a fresh venv, then ``astsmc list`` and
  ``astsmc run 5.2 --fmus DIST`` from another folder: what a user does on another machine.
  Offline: the fresh venv sees the project venv's packages through a ``.pth`` path (so pip,
  the build backend and the dependencies are the pinned ones) and pip neither downloads
  (``--no-build-isolation``, ``--no-deps``) nor sees the source tree.
- every direct dependency in ``pyproject.toml`` is pinned in ``requirements.txt`` within its range.
- no tracked file refers to the paper notes outside the repository or to the machine's folders.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REPO = Path(__file__).resolve().parents[2]


def _clean_env() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "ASTSMC_DIST")}
    env["ASTSMC_PROGRESS"] = "0"
    return env


def test_pip_install_then_astsmc_list_and_run_from_another_folder(dist, tmp_path):
    # A copy holding only what the package is made of: nothing else of the repository can leak in.
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(REPO / "pyproject.toml", src)
    shutil.copytree(
        REPO / "astsmc_harness", src / "astsmc_harness", ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
    )
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = Path(
        subprocess.run(
            [py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
    )
    (site / "project-venv.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = _clean_env()
    done = subprocess.run(
        [
            py,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "--no-index",
            "--no-deps",
            "--no-build-isolation",
            str(src),
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    # The declared dependencies are all satisfied by the pinned set.
    check = subprocess.run([py, "-m", "pip", "check"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run(
        [py, "-c", "import astsmc_harness; print(astsmc_harness.__file__)"],
        cwd=elsewhere,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    assert Path(where).is_relative_to(venv), f"imported {where}, not the installed copy"
    # The built-in study files are package data of the studies layer.
    builtin = sorted(p.name for p in (Path(where).parent / "studies" / "builtin").glob("*.toml"))
    assert builtin == sorted(p.name for p in (REPO / "astsmc_harness" / "studies" / "builtin").glob("*.toml")), builtin

    astsmc = venv / "bin" / "astsmc"
    listed = subprocess.run([astsmc, "list"], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert listed.returncode == 0, listed.stderr
    ids = [line.split()[0] for line in listed.stdout.splitlines() if line.strip()]
    assert ids == [
        "5.1",
        "5.2",
        "5.3",
        "5.4",
        "beyond-panda-saturation",  # the files' order: "-" sorts before "."
        "beyond-panda",
        "beyond-puma560-saturation",
        "beyond-puma560",
        "beyond-ur5-saturation",
    ], listed.stdout
    same = subprocess.run([py, "-m", "astsmc_harness", "list"], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert same.returncode == 0 and same.stdout == listed.stdout, same.stderr

    run = subprocess.run(
        [astsmc, "run", "5.2", "--run", "ASTSMC", "--stop", "0.2", "--fmus", str(dist)],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    out = elsewhere / "out" / "5.2-robustness"
    rows = (out / "ASTSMC.csv").read_text().splitlines()
    assert len(rows) == 1 + 201, len(rows)  # header + t = 0, 1 ms, ..., 0.2 s
    assert (out / "metrics.json").is_file()
    # The old spelling of the option still works.
    old = subprocess.run(
        [astsmc, "run", "5.2", "--run", "ASTSMC", "--stop", "0.01", "--fmu-dir", str(dist), "--out", "old"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
    )
    assert old.returncode == 0 and (elsewhere / "old" / "ASTSMC.csv").is_file(), old.stderr
    # Without --fmus (and no ./dist) the error names the option.
    missing = subprocess.run(
        [astsmc, "run", "5.2", "--run", "ASTSMC", "--stop", "0.01", "--out", "none"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
    )
    assert missing.returncode == 2 and "--fmus" in missing.stderr, missing.stderr


def _pins() -> dict[str, str]:
    pins = {}
    for line in (REPO / "requirements.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = line.split("==")
            pins[canonicalize_name(name)] = version
    return pins


def test_every_direct_dependency_is_pinned_within_its_range():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    declared = list(project["project"]["dependencies"]) + list(project["build-system"]["requires"])
    for extra in project["project"]["optional-dependencies"].values():
        declared += extra
    assert set(project["project"]["optional-dependencies"]) >= {"sweeps", "tests"}
    pins = _pins()
    for spec in declared:
        req = Requirement(spec)
        name = canonicalize_name(req.name)
        assert name in pins, f"{spec}: not pinned in requirements.txt"
        assert req.specifier.contains(pins[name], prereleases=True), f"{spec}: pinned {pins[name]} is outside"
    assert project["project"]["scripts"]["astsmc"] == "astsmc_harness.__main__:main"


def test_the_tests_import_the_installed_package():
    from importlib.metadata import distribution

    dist = distribution("astsmc-harness")
    assert dist.read_text("entry_points.txt") and "astsmc" in dist.read_text("entry_points.txt")
    for f in (REPO / "tests" / "python").glob("*.py"):
        assert "sys.path" + ".insert" not in f.read_text(encoding="utf-8"), f"{f.name} imports the source tree by path"


# Spelled in pieces so that this file does not match itself.
OUTSIDE = ("NOTES" + ".md", "/wo" + "rk/", "../" + "shared")


def test_no_tracked_file_refers_outside_the_repository():
    files = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, check=True, capture_output=True).stdout.split(b"\0")
    assert len(files) > 50
    hits = []
    for name in filter(None, files):
        path = REPO / name.decode()
        if not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data[:4096]:  # binary (PNG, ...)
            continue
        text = data.decode("utf-8", errors="replace")
        for n, line in enumerate(text.splitlines(), 1):
            hits += [f"{name.decode()}:{n}: {needle}" for needle in OUTSIDE if needle in line]
    assert not hits, "references outside the repository:\n" + "\n".join(hits)
