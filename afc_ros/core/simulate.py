"""Offline closed loop: the reference implementation the ROS pipeline must reproduce.

Timeline of one control tick k (t_k = k·T, T the control period, also the plant step):
sample the state x_k, evaluate the reference at t_k, compute u_k = controller.update(t_k,
x_k, ref_k), hold u_k while the plant advances one step to t_{k+1}.  Sample k of the result
is (t_k, x_k, ref_k, u_k).  This is exactly what plant_node, reference_node and
controller_node do in lockstep mode, with times on the same integer-nanosecond grid.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from ..errors import SimulationDiverged
from .plant import Plant
from .reference import SinusoidReference
from .timing import ns_to_seconds, seconds_to_ns
from .tracking import Controller


ERROR_BOUND = 10.0  # rad: the arm is lost
EFFORT_BOUND = 1e5  # N m: no actuator of this arm delivers it


@dataclass
class SimResult:
    """Samples at the control ticks; arrays are truncated at divergence."""

    t: np.ndarray
    x: np.ndarray  # (N, 2m) state at t_k
    qd: np.ndarray  # (N, m)
    dqd: np.ndarray  # (N, m)
    u: np.ndarray  # (N, m) effort applied over [t_k, t_k+1) (after the plant's effort limit)
    internals: Dict[str, np.ndarray] = field(default_factory=dict)
    seen: Optional[np.ndarray] = None  # (N, 2m) the state the controller saw, where a robot interface measured it
    diverged: bool = False
    message: str = ""
    stopped_at: Optional[float] = None  # the time of the tick that stopped a diverged run
    wall_time_s: Optional[float] = None  # None: not timed (a bag recorded outside the run tool)

    @property
    def q(self) -> np.ndarray:
        return self.x[:, 0::2]

    @property
    def dq(self) -> np.ndarray:
        return self.x[:, 1::2]


def check_lockstep_periods(control_period: float, step_size: float) -> int:
    """The control period in ns; one plant step per control tick, so the two must agree."""
    period_ns = seconds_to_ns(control_period)
    if seconds_to_ns(step_size) != period_ns:
        raise ValueError(
            f"the plant step_size ({step_size:g} s) must equal the control period 1/control_rate "
            f"({control_period:g} s) for a lockstep or offline run"
        )
    return period_ns


def simulate(
    plant: Plant,
    controller: Controller,
    reference: SinusoidReference,
    x0: np.ndarray,
    duration: float,
    control_period: float,
    error_bound: float = ERROR_BOUND,
    effort_bound: float = EFFORT_BOUND,
) -> SimResult:
    """Run the loop for ``duration`` s; stop early and flag ``diverged`` if the state or effort
    stops being finite, a tracking error exceeds ``error_bound`` rad (the arm is lost) or an
    effort exceeds ``effort_bound`` N·m (about 200× the largest transient of any working law
    on the paper's arm: no actuator delivers it)."""
    period_ns = check_lockstep_periods(control_period, plant.step_size)
    n = int(round(duration / control_period))
    m = reference.n_joints
    ts = np.array([ns_to_seconds(k * period_ns) for k in range(n)])
    log = []  # per tick (x, reference sample, applied effort, internals, state seen); arrays at the end
    x = np.asarray(x0, dtype=float).copy()
    diverged, message, stopped_at = False, "", None
    start = time.perf_counter()
    with np.errstate(all="ignore"):
        for k in range(n):
            t = float(ts[k])
            ref = reference.sample(t)
            seen = plant.sense(t, x)  # a robot interface's measurement (core.interface), else x itself
            out = controller.update(t, seen, ref)
            applied, _ = plant.actuate(out.effort)  # what the plant reports, as plant_node does
            log.append((x, ref, applied, out.internals, seen))
            reason, finite = divergence(x, applied, ref.q, error_bound, effort_bound)
            if reason:
                diverged, message, stopped_at = True, f"diverged at t = {t:.3f} s: {reason}", t
                n = k + 1 if finite else k  # a non-finite sample is reported, never recorded
                break
            try:
                x = plant.step(t, x, out.effort)
            except SimulationDiverged as exc:
                diverged, message, n, stopped_at = True, f"diverged: {exc}", k + 1, t
                break
            if getattr(plant, "stopped", None):  # a robot interface's watchdog stopped the arm
                diverged, message, n, stopped_at = True, f"robot stopped: {plant.stopped}", k + 1, t
                break
    wall = time.perf_counter() - start
    log = log[:n]

    def column(i: int, width: int, pick=lambda v: v) -> np.ndarray:
        return np.array([pick(row[i]) for row in log], dtype=float).reshape(len(log), width)

    rows = [row[3] for row in log]
    internals = {name: np.array([row.get(name, np.nan) for row in rows], dtype=float)
                 for name in (rows[0] if rows else ())}
    return SimResult(
        t=ts[:n],
        x=column(0, 2 * m),
        qd=column(1, m, lambda r: r.q),
        dqd=column(1, m, lambda r: r.dq),
        u=column(2, m),
        internals=internals,
        seen=column(4, 2 * m) if log and log[0][4] is not log[0][0] else None,
        diverged=diverged,
        message=message,
        stopped_at=stopped_at,
        wall_time_s=wall,
    )


def divergence(
    x: Sequence[float], u: Sequence[float], qd: Sequence[float],
    error_bound: float = ERROR_BOUND, effort_bound: float = EFFORT_BOUND,
) -> Tuple[Optional[str], bool]:
    """(reason to stop or None, whether the sample is finite) for one sample of a run."""
    x = x.tolist() if isinstance(x, np.ndarray) else x  # floats: a tenth of numpy's per-call cost here
    if not all(math.isfinite(v) for v in x):
        return "state is not finite", False
    if not all(math.isfinite(v) for v in u):
        return "effort is not finite", False
    umax = max(abs(v) for v in u)
    if umax > effort_bound:
        return f"effort {umax:.3g} N m exceeds the bound {effort_bound:g} N m", True
    err = max(abs(a - b) for a, b in zip(qd, x[0::2]))
    if err > error_bound:
        return f"tracking error {err:.3g} rad exceeds the bound {error_bound:g} rad", True
    return None, True
