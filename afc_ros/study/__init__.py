"""Studies: many closed-loop runs of one scenario over declared factors (grids of gains and
random draws of the conditions), on a Dask cluster, into one results table (doc/studies.md).

spec (the study file and its run plan), runs (one run, as the offline loop runs it), store
(the results table), engine (Dask), report (what the table says), export (a run as a
scenario file); ``python -m afc_ros.study`` is the tool.
"""
