"""Reading a run's outcome for an assertion or its message."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def max_error_after(result, t0: float) -> str:
    """``max |e|`` of a run after ``t0`` for a report line, or why there is none: a run that
    diverged or tripped before ``t0`` ends there (a loop starved beside a busy core can)."""
    e = np.abs(result.qd - result.q)[result.t >= t0]
    if e.size:
        return f"{e.max():.4f} rad"
    end = float(result.t[-1]) if len(result.t) else 0.0
    return f"none (the run ends at t = {end:.3f} s: {result.message})"


def bag_diagnostics(bag: Path) -> dict[str, dict[str, str]]:
    """Per node (``/controller_node``, ...), the latest value of every key its /diagnostics
    reports carried in the bag."""
    from afc_ros.bag import reader

    out: dict[str, dict[str, str]] = {}
    for m in reader.BagReader(bag).decoded(["/diagnostics"]):
        for status in m.msg.status:
            out.setdefault(status.name.split(":")[0], {}).update({kv.key: kv.value for kv in status.values})
    return out
