"""Tracking metrics of THEORY §7, computed the same way from a simulation or from a bag.

Per joint: RMS and max of e = q_d − q over [0, T] and over the last half [T/2, T], RMS of
the velocity error, and max |u|.  The last-half figures measure the steady behaviour after
the initial transient, which is what "tracks" means in the tests and the paper's figures.
"""

from __future__ import annotations

from typing import Dict, List

import numpy as np

PER_JOINT_KEYS = (
    "rms_error",
    "max_error",
    "rms_error_last_half",
    "max_error_last_half",
    "rms_velocity_error",
    "max_effort",
)


def tracking_metrics(
    t: np.ndarray, q: np.ndarray, dq: np.ndarray, qd: np.ndarray, dqd: np.ndarray, u: np.ndarray
) -> Dict[str, List[float]]:
    """Per-joint metrics (lists, joint order) from samples ``t`` (N) and arrays of shape (N, m).

    The last half is ``t ≥ t_0 + (t_end − t_0)/2``; empty input gives NaN-free empty lists.
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return {k: [] for k in PER_JOINT_KEYS}
    e = np.abs(np.asarray(qd) - np.asarray(q))
    ev = np.asarray(dqd) - np.asarray(dq)
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    out = {
        "rms_error": np.sqrt(np.mean(e**2, axis=0)),
        "max_error": e.max(axis=0),
        "rms_error_last_half": np.sqrt(np.mean(e[half] ** 2, axis=0)),
        "max_error_last_half": e[half].max(axis=0),
        "rms_velocity_error": np.sqrt(np.mean(ev**2, axis=0)),
        "max_effort": np.abs(np.asarray(u)).max(axis=0),
    }
    return {k: [float(v) for v in out[k]] for k in PER_JOINT_KEYS}
