"""The studies layer: what is computed over many runs, or beside the closed loop.

:mod:`.sweep` (parameter grids and Monte Carlo draws on Dask), :mod:`.tuning` (Optuna gain
tuning on the sweep runner), :mod:`.sensitivity` (Sobol indices on the sweep runner),
:mod:`.analysis` (what tuning and sensitivity share: parameter ranges, the cost), :mod:`.cluster`
(the Dask clusters: local, Slurm, PBS), :mod:`.surface_dynamics` (Section 5.1: the error
dynamics on the sliding surface, no FMU) and :mod:`.cli` (the commands ``sweep``, ``tune``,
``sensitivity``). The built-in study files are package data in ``builtin/``. It builds on the
core only; the report may use it, it never uses the report.
"""
