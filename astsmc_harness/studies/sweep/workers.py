"""The Dask worker side of a sweep: the FMUs shipped to each worker, and the task that runs a batch.

Imported by :func:`astsmc_harness.studies.sweep.runner.run_study` when a study runs on Dask (and by the
workers when they unpickle the plugin and the task), so that the rest of the package, and the
command line that registers ``astsmc sweep``, load without Dask.
"""

from __future__ import annotations

import shutil
import tempfile
import threading
from collections.abc import Mapping
from pathlib import Path

from distributed import WorkerPlugin

from .batch import BatchRunner


class SweepFmus(WorkerPlugin):
    """Ships the FMUs to each worker (no shared file system needed) and keeps one
    :class:`BatchRunner` per worker thread; closes them and deletes the files on teardown."""

    idempotent = True  # registering the same FMUs again (a second study) keeps the loops

    def __init__(self, name: str, blobs: Mapping[str, tuple[str, bytes]]):
        self.name = name
        self.blobs = dict(blobs)
        self.dir: Path | None = None
        self.paths: dict[str, Path] = {}
        self._runners: dict[int, BatchRunner] = {}
        self._lock = threading.Lock()
        self.worker_name = "?"

    def setup(self, worker) -> None:
        base = getattr(worker, "local_directory", None) or tempfile.gettempdir()
        self.dir = Path(tempfile.mkdtemp(prefix="astsmc_fmus_", dir=base))
        for role, (fname, data) in self.blobs.items():
            (self.dir / fname).write_bytes(data)
            self.paths[role] = self.dir / fname
        self.blobs = {}
        self.worker_name = str(worker.name)

    def runner(self) -> BatchRunner:
        key = threading.get_ident()  # FMU instances are not shared between threads
        with self._lock:
            if key not in self._runners:
                self._runners[key] = BatchRunner(self.paths, worker=self.worker_name)
            return self._runners[key]

    def teardown(self, worker) -> None:
        for r in self._runners.values():
            r.close()
        self._runners = {}
        if self.dir is not None:
            shutil.rmtree(self.dir, ignore_errors=True)
            self.dir = None

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_lock", None)
        state["_runners"] = {}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()


def run_batch_on_worker(plugin_name: str, tasks: list[dict]) -> list[dict]:
    """The Dask task: run ``tasks`` on this worker's loop (see :class:`BatchRunner`)."""
    from distributed import get_worker

    worker = get_worker()
    plugin = worker.plugins.get(plugin_name)
    if not isinstance(plugin, SweepFmus):
        raise RuntimeError(f"worker {worker.name}: plugin {plugin_name} is not registered")
    return plugin.runner().run(tasks)
