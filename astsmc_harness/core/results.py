"""A run's recorded signals (``time`` plus ``Component.variable`` columns) and metadata."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import metrics_from_signals

#: Controllers that use the adaptive coefficient L (its metrics are reported for these only).
SUPER_TWISTING = ("ASTSMC", "ASTSMCSC")


class SimulationResult:
    def __init__(self, columns: Mapping[str, np.ndarray], meta: dict | None = None):
        self.columns = dict(columns)
        self.meta = dict(meta or {})

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    @property
    def time(self) -> np.ndarray:
        return self.columns["time"]

    @property
    def names(self) -> list[str]:
        return list(self.columns)

    def uses_L(self) -> bool:
        law = self.meta.get("controller_law")
        return law is None or str(law).upper() in SUPER_TWISTING

    def metrics(self, t_ss: float | None = None) -> dict:
        t_ss = self.meta.get("t_ss", 10.0) if t_ss is None else t_ss
        n = self.meta.get("n_joints") or sum(1 for c in self.columns if c.startswith("Controller.tau["))
        return metrics_from_signals(self.columns, n, self.uses_L(), t_ss=t_ss)

    def to_csv(self, path: str | Path, precision: int = 17) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = list(self.columns)
        arr = np.column_stack([np.asarray(self.columns[n], dtype=float) for n in names])
        header = ",".join(names)
        np.savetxt(path, arr, delimiter=",", header=header, comments="", fmt=f"%.{precision}g")
        return path

    @classmethod
    def from_csv(cls, path: str | Path) -> SimulationResult:
        with open(path, newline="") as f:
            header = next(csv.reader(f))
        arr = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        return cls({n: arr[:, i] for i, n in enumerate(header)})


def jsonable(obj: Any) -> Any:
    """Convert NaN/inf to None and NumPy scalars to Python, recursively, for JSON."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    return obj


def write_json(path: str | Path, data: Any) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(jsonable(data), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


def prepare_output_folder(path: str | Path, force: bool = False, option: str = "--force") -> Path:
    """The folder one command writes its results into, so that results are never mixed.

    A missing folder is created and an empty one used as it is. A non-empty one is refused
    (:class:`OutputFolderError`) unless ``force``, which first empties it. Emptying refuses a
    folder that holds the current directory or a ``.git`` (a repository, not an output).
    """
    import shutil

    from .errors import OutputFolderError

    out = Path(path)
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"{out} exists and is not a folder")
    entries = sorted(out.iterdir()) if out.is_dir() else []
    if entries:
        if not force:
            shown = ", ".join(e.name for e in entries[:5]) + (", ..." if len(entries) > 5 else "")
            raise OutputFolderError(
                f"{out} is not empty ({shown}): results of another run would be mixed with these; "
                f"choose a new folder with --out, or give {option} to empty it first"
            )
        resolved, cwd = out.resolve(), Path.cwd().resolve()
        if cwd == resolved or cwd.is_relative_to(resolved) or (out / ".git").exists():
            raise OutputFolderError(f"{out} holds the current directory or a repository: not emptying it")
        for e in entries:
            if e.is_dir() and not e.is_symlink():
                shutil.rmtree(e)
            else:
                e.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out
