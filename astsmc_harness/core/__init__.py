"""The bottom layer: FMU access (FMI 2 and 3), scenario files, the closed loop and its masters,
metrics and results, SSP archives and the cross-check with fmpy and libcosim, paths, errors,
and the formatting and figure style the layers above share. Nothing here imports the studies,
the report or the command line."""
