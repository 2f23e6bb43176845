"""Results are never overwritten or mixed without a word.

``run``/``paper``/``demo`` write into a new or empty folder, refuse a non-empty one, and
``--force`` empties it first. ``paper`` writes to ``out/report`` of the current directory by
default, records the commit it ran from, and refuses to write into a folder tracked by git from
a tree with uncommitted changes unless ``--allow-dirty`` (then the report says so loudly).
The ``paper`` runs here use scenario 5.1 only (surface dynamics, no FMU), so they are quick.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from astsmc_harness.core.errors import OutputFolderError
from astsmc_harness.core.results import prepare_output_folder
from astsmc_harness.report.paper import paper, source_state


def _cli(*args, cwd):
    env = dict(os.environ, ASTSMC_PROGRESS="0")
    return subprocess.run(
        [sys.executable, "-m", "astsmc_harness", *args], cwd=cwd, env=env, capture_output=True, text=True
    )


def test_run_refuses_a_non_empty_folder_and_force_empties_it(dist, tmp_path):
    out = tmp_path / "o"
    first = _cli(
        "run", "5.2", "--run", "ASTSMC", "--stop", "0.05", "--out", str(out), "--fmus", str(dist), cwd=tmp_path
    )
    assert first.returncode == 0, first.stderr
    assert sorted(p.name for p in out.iterdir()) == ["ASTSMC.csv", "metrics.json"]
    before = (out / "ASTSMC.csv").read_bytes()

    again = _cli("run", "5.2", "--run", "ANSMC", "--stop", "0.05", "--out", str(out), "--fmus", str(dist), cwd=tmp_path)
    assert again.returncode == 2 and "not empty" in again.stderr and "--force" in again.stderr
    assert sorted(p.name for p in out.iterdir()) == ["ASTSMC.csv", "metrics.json"]  # untouched
    assert (out / "ASTSMC.csv").read_bytes() == before

    forced = _cli(
        "run",
        "5.2",
        "--run",
        "ANSMC",
        "--stop",
        "0.05",
        "--out",
        str(out),
        "--fmus",
        str(dist),
        "--force",
        cwd=tmp_path,
    )
    assert forced.returncode == 0, forced.stderr
    assert sorted(p.name for p in out.iterdir()) == ["ANSMC.csv", "metrics.json"]  # nothing of the first run
    assert list(json.loads((out / "metrics.json").read_text())["runs"]) == ["ANSMC"]


def test_run_writes_under_out_of_the_current_folder_by_default(dist, tmp_path):
    done = _cli("run", "5.1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "5.1-surface" / "surface.csv").is_file()
    again = _cli("run", "5.1", cwd=tmp_path)
    assert again.returncode == 2 and "not empty" in again.stderr


def test_force_does_not_empty_a_repository_or_the_current_folder(tmp_path, monkeypatch):
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    (repo / "file").write_text("x")
    with pytest.raises(OutputFolderError, match="not emptying"):
        prepare_output_folder(repo, force=True)
    assert (repo / "file").is_file()
    here = tmp_path / "here"
    (here / "sub").mkdir(parents=True)
    (here / "keep").write_text("x")
    monkeypatch.chdir(here / "sub")
    with pytest.raises(OutputFolderError, match="not emptying"):
        prepare_output_folder(here, force=True)
    assert (here / "keep").is_file()


def test_paper_writes_to_out_report_of_the_current_folder_by_default(tmp_path):
    done = _cli("paper", "5.1", "--no-tools", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    report = tmp_path / "out" / "report"
    assert (report / "README.md").is_file() and (report / "metrics.json").is_file()
    again = _cli("paper", "5.1", "--no-tools", cwd=tmp_path)
    assert again.returncode == 2 and "not empty" in again.stderr
    (report / "figures" / "stale.png").write_bytes(b"old")
    forced = _cli("paper", "5.1", "--no-tools", "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert not (report / "figures" / "stale.png").exists()


def _git(repo: Path, *args: str) -> str:
    env = dict(
        os.environ, GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t", GIT_COMMITTER_NAME="t", GIT_COMMITTER_EMAIL="t@t"
    )
    return subprocess.run(["git", *args], cwd=repo, env=env, check=True, capture_output=True, text=True).stdout.strip()


@pytest.fixture
def repo(tmp_path) -> Path:
    """A git repository with a committed report folder (like docs/report) and an ignored out/."""
    r = tmp_path / "repo"
    (r / "docs" / "report").mkdir(parents=True)
    _git(r, "init", "-q")
    (r / ".gitignore").write_text("/out\n")
    (r / "code.py").write_text("x = 1\n")
    (r / "docs" / "report" / "README.md").write_text("old report\n")
    _git(r, "add", "-A")
    _git(r, "commit", "-q", "-m", "initial")
    return r


def test_paper_records_the_commit_of_a_clean_tree(repo, monkeypatch):
    monkeypatch.chdir(repo)
    head = _git(repo, "rev-parse", "HEAD")
    path = paper(repo / "docs" / "report", scenarios=["5.1"], tools=False, progress=False, force=True)
    text = path.read_text()
    assert f"- commit: `{head}`" in text and "NOT REPRODUCIBLE" not in text
    source = json.loads((repo / "docs" / "report" / "metrics.json").read_text())["source"]
    assert source["commit"] == head and source["dirty"] == [] and source["tracked_output"] is True


def test_paper_refuses_a_committed_report_from_a_dirty_tree(repo, monkeypatch):
    monkeypatch.chdir(repo)
    (repo / "code.py").write_text("x = 2\n")
    state = source_state(repo / "docs" / "report")
    assert state["dirty"] == ["code.py"] and state["tracked_output"]
    with pytest.raises(OutputFolderError, match="uncommitted changes"):
        paper(repo / "docs" / "report", scenarios=["5.1"], tools=False, progress=False, force=True)
    assert (repo / "docs" / "report" / "README.md").read_text() == "old report\n"  # untouched

    cli = _cli("paper", "5.1", "--no-tools", "--out", "docs/report", "--force", cwd=repo)
    assert cli.returncode == 2 and "uncommitted changes" in cli.stderr and "code.py" in cli.stderr

    path = paper(repo / "docs" / "report", scenarios=["5.1"], tools=False, progress=False, force=True, allow_dirty=True)
    assert "NOT REPRODUCIBLE FROM A COMMIT" in path.read_text() and "`code.py`" in path.read_text()


def test_paper_into_an_ignored_folder_marks_a_dirty_tree_without_refusing(repo, monkeypatch):
    monkeypatch.chdir(repo)
    (repo / "code.py").write_text("x = 3\n")
    path = paper(Path("out") / "report", scenarios=["5.1"], tools=False, progress=False)
    assert path == Path("out") / "report" / "README.md"
    assert "NOT REPRODUCIBLE FROM A COMMIT" in path.read_text()
    # Changes inside the output folder itself do not make the tree dirty.
    _git(repo, "checkout", "code.py")
    (repo / "docs" / "report" / "README.md").write_text("half-written\n")
    assert source_state(repo / "docs" / "report")["dirty"] == []
