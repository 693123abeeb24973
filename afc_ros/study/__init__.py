"""Studies: many closed-loop runs of one scenario over declared factors (grids of gains and
random draws of the conditions), on a Dask cluster, into one results table (doc/studies.md).

spec (the study file and its run plan), runs (one run, as the offline loop runs it), store
(the results table), engine (Dask), report (what the table says), export (a run as a
scenario file), tune (Optuna over a study's conditions); ``python -m afc_ros.study`` and
``python -m afc_ros.tune`` are the tools.
"""

__all__ = ["engine", "export", "report", "runs", "spec", "store", "tune"]
