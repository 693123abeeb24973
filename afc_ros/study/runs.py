"""One run of a study, as ``python -m afc_ros.sim`` runs it: the base scenario with the run's
changes, validated as a file's values are (Scenario.with_params), built by the same
builders, the closed loop of core.simulate (in one kernel call where core.compiled.run_whole
takes it: the two-link arm's laws; a URDF arm tick by tick), and one row of results.
"""

from __future__ import annotations

import json
import math
import os
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..configuration.build import build_controller, build_plant
from ..configuration.files import Scenario
from ..core.compiled import run_whole, runs_whole
from ..core.metrics import tracking_metrics
from ..core.simulate import SimResult, simulate
from ..errors import ParameterError
from .spec import RunKey, Study, base_scenario, with_changes


def simulate_run(scenario: Scenario, law: str, duration: float) -> SimResult:
    """The closed loop of ``scenario`` with ``law``: the whole-loop kernel where it applies,
    else simulate (the per-tick loop of afc_ros.sim)."""
    plant, controller = build_plant(scenario.plant), build_controller(scenario.controller, law)
    reference = scenario.reference.shape
    run = run_whole if runs_whole(plant, controller, reference) else simulate
    return run(plant, controller, reference, scenario.plant.x0, duration, scenario.control_period)


#: The per-joint metrics of a row (columns ``<metric>:<joint>``).
PER_JOINT = ("rms_error_last_half", "max_error_last_half", "rms_error", "max_effort", "settling_time")
LAST_HALF = PER_JOINT[:3]  # empty when a run diverged: it has no last half (rms_error with them: one verdict)


def metric_columns(joints: Sequence[str]) -> List[Tuple[str, str]]:
    """(column, SQL type) of the metrics in a row, per joint by its name."""
    return ([(f"{k}:{j}", "REAL") for k in PER_JOINT for j in joints]
            + [("worst_rms_error_last_half", "REAL"), ("max_effort", "REAL"), ("tracked", "INTEGER"),
               ("diverged", "INTEGER"), ("diverged_at", "REAL"), ("message", "TEXT"), ("wall_time_s", "REAL"),
               ("worker", "TEXT")])


def settling_time(t: np.ndarray, e: np.ndarray, tolerance: float) -> Optional[float]:
    """The first sample time from which |e| stays within ``tolerance`` to the end (None: it
    ends outside)."""
    outside = np.flatnonzero(np.abs(e) > tolerance)
    if outside.size == 0:
        return float(t[0])
    last = int(outside[-1])
    return float(t[last + 1]) if last + 1 < t.size else None


def row_of(study: Study, result: SimResult, joints: Sequence[str]) -> Dict[str, Any]:
    """The metrics of one run (doc/studies.md): last-half figures of a run that diverged are
    empty (it has no last half); max |u| and where it stopped are kept."""
    row: Dict[str, Any] = {}
    metrics = tracking_metrics(result.t, result.q, result.dq, result.qd, result.dqd, result.u)
    complete = not result.diverged
    e = np.abs(result.qd - result.q)
    for i, j in enumerate(joints):
        for k in LAST_HALF:
            row[f"{k}:{j}"] = _finite(metrics[k][i]) if complete and metrics[k] else None
        row[f"max_effort:{j}"] = _finite(metrics["max_effort"][i]) if metrics["max_effort"] else None
        row[f"settling_time:{j}"] = settling_time(result.t, e[:, i], study.settling_tolerance) if complete else None
    rms = [row[f"rms_error_last_half:{j}"] for j in joints]
    row["worst_rms_error_last_half"] = max(rms) if complete else None
    efforts = [v for v in (row[f"max_effort:{j}"] for j in joints) if v is not None]
    row["max_effort"] = max(efforts) if efforts else None
    worst_max = max(row[f"max_error_last_half:{j}"] for j in joints) if complete else math.inf
    row["tracked"] = int(complete and worst_max <= study.tracking_bound)
    row["diverged"] = int(result.diverged)
    row["diverged_at"] = result.stopped_at
    row["message"] = result.message
    row["wall_time_s"] = result.wall_time_s
    return row


def _finite(v: float) -> Optional[float]:
    return v if math.isfinite(v) else None


def execute(study: Study, keys: Sequence[RunKey]) -> List[Dict[str, Any]]:
    """Run ``keys`` (a batch, one task of the engine) and return one row each: its id, law,
    grid point, draw, the study seed, the factor values and the metrics.  A run whose drawn
    values a rule refuses is a row with that message and no metrics (it would refuse again);
    anything else fails the batch (a bug is not a result)."""
    rows = []
    worker = f"{os.uname().nodename}:{os.getpid()}"
    for key in keys:
        values, changes = study.run(key)
        row: Dict[str, Any] = {"run_id": key.run_id, "law": key.law, "grid": key.grid, "draw": key.draw,
                               "seed": study.seed, **{f"factor:{k}": _cell(v) for k, v in values.items()}}
        start = time.perf_counter()
        try:
            scenario = with_changes(base_scenario(study), changes)
            result = simulate_run(scenario, key.law, study.duration)
            row.update(row_of(study, result, scenario.plant.joint_names))
        except ParameterError as exc:
            row.update({"error": str(exc), "diverged": None, "tracked": 0,
                        "wall_time_s": time.perf_counter() - start})
        row["worker"] = worker
        rows.append(row)
    return rows


def _cell(v: Any) -> Any:
    """A factor's value as a table cell: numbers as they are, arrays as JSON text."""
    if isinstance(v, (tuple, list)):
        return json.dumps(list(v))
    return v
