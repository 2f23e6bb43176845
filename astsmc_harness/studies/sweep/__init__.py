"""Parameter studies (grids and Monte Carlo draws) of the closed loop, on Dask.

``python -m astsmc_harness sweep <study> [--scheduler tcp://host:port] [--workers N] [--out DIR]``

One module per concern:

:mod:`~astsmc_harness.studies.sweep.study`
    Study files (TOML, ``astsmc_harness/studies/builtin/*.toml``): the format (its reference is
    that module's docstring), parsing, validation, and the runs a study declares with their ids,
    draws and digests.
:mod:`~astsmc_harness.studies.sweep.runner`
    :func:`run_study`: the pending runs in batches on a Dask cluster (or here, ``serial``),
    failures recorded, Ctrl-C keeping every finished run; the Dask worker side is
    :mod:`~astsmc_harness.studies.sweep.workers`, the runs of one batch on one closed loop
    :mod:`~astsmc_harness.studies.sweep.batch`.
:mod:`~astsmc_harness.studies.sweep.storage`
    ``results.csv`` (appended as runs finish; resuming skips what it has), ``results.parquet``,
    ``study.json``.
:mod:`~astsmc_harness.studies.sweep.summary`, :mod:`~astsmc_harness.studies.sweep.figures`
    ``summary.md``: its tables and PNG figures, from the results alone
    (:mod:`~astsmc_harness.studies.sweep.columns` reads the rows).

Library use::

    from astsmc_harness.studies.sweep import load_study, read_results, run_study

    study = load_study("smoke")
    summary = run_study(study, "out/smoke", workers=2)
    rows = read_results(summary.results)

The command line ``sweep`` is in :mod:`astsmc_harness.studies.cli`. Importing this package
loads neither Dask nor matplotlib: they load when a study runs on Dask, and when a summary is
written (:func:`astsmc_harness.studies.sweep.summary.write_summary`).
"""

from .batch import BatchRunner, extract_metrics
from .runner import SweepInterrupted, auto_batch_size, run_study
from .storage import (
    MANIFEST_FILE,
    RESULTS_FILE,
    STATUS_ERROR,
    STATUS_LOST,
    STATUS_OK,
    TEXT_COLUMNS,
    ResultsFile,
    SweepSummary,
    default_out_dir,
    read_results,
    write_parquet,
)
from .study import (
    DEFAULT_METRICS,
    DISTRIBUTIONS,
    Distribution,
    RunPoint,
    Study,
    StudyError,
    StudyRun,
    list_studies,
    load_study,
    resolve_study_path,
    run_digest,
    study_from_dict,
)

__all__ = [
    "DEFAULT_METRICS",
    "DISTRIBUTIONS",
    "MANIFEST_FILE",
    "RESULTS_FILE",
    "STATUS_ERROR",
    "STATUS_LOST",
    "STATUS_OK",
    "TEXT_COLUMNS",
    "BatchRunner",
    "Distribution",
    "ResultsFile",
    "RunPoint",
    "Study",
    "StudyError",
    "StudyRun",
    "SweepInterrupted",
    "SweepSummary",
    "auto_batch_size",
    "default_out_dir",
    "extract_metrics",
    "list_studies",
    "load_study",
    "read_results",
    "resolve_study_path",
    "run_digest",
    "run_study",
    "study_from_dict",
    "write_parquet",
]
