"""Compiled closed loop: a whole offline run of afc_ros.core.simulate.simulate in one kernel
call, for the studies (thousands of runs, where Python's per-tick calls cost more than the
arithmetic).

Tick k is simulate's tick, operation for operation: t_k = k·P_ns / 1e9 (timing.ns_to_seconds),
the sinusoid reference at t_k (SinusoidReference.sample), the law's update (the same kernels
the nodes call: afc_update, pd_update, ct_update), the torque the actuators apply, the
divergence checks of simulate.divergence in its order, then one plant period (plant_period).

Argument layout (built by afc_ros.core.compiled.run_whole, the only caller):

* ``law``: LAW_AFC, LAW_PD or LAW_CT;
* ``design``, ``theta``, ``work``: the law's own arrays. afc: its kernel's design, θ and
  work (δ at work[0], both updated in place); pd: design = [Λ (2), limit (2)], theta =
  [K_p; K_d] (4 x 2); ct: design = [a1..a4, Λ (2), K0 (2), limit (2)];
* ``ref``: the reference's amplitude, ω, phase, offset (m each);
* ``cfg``, ``noise``: the plant kernel's (noise drawn up to the run's end);
* ``x0``; ``period_ns``; ``bounds``: [error bound (rad), effort bound (N m)];
* ``log`` (N x 10): per tick x (4), q_d (2), q_d' (2), the applied torque (2).

Returns (samples recorded, status): status OK, or why the run stopped (the STOP_* codes,
which simulate's messages name).
"""

from __future__ import annotations

import math

import numpy as np

from . import kernel
from .afc import afc_update
from .arm import P_LIMIT, actuate, plant_period
from .baselines import ct_update, pd_update

LAW_AFC, LAW_PD, LAW_CT = 0, 1, 2
OK, STOP_STATE, STOP_EFFORT, STOP_EFFORT_BOUND, STOP_ERROR_BOUND, STOP_STEP = range(6)
N_LOG = 10  # x (4), q_d (2), q_d' (2), u applied (2)


@kernel
def closed_loop(law: int, design: np.ndarray, theta: np.ndarray, work: np.ndarray, ref: np.ndarray,
                cfg: np.ndarray, noise: np.ndarray, x0: np.ndarray, period_ns: int, bounds: np.ndarray,
                log: np.ndarray) -> tuple:
    """The run of simulate() over log.shape[0] ticks; (ticks recorded, status)."""
    m = 2
    inp = np.empty(5 * m)
    out = np.zeros(5)
    x = x0.copy()
    x_next = np.empty(2 * m)
    u = np.empty(m)
    for k in range(log.shape[0]):
        t = (k * period_ns) / 1e9  # timing.ns_to_seconds: the int is exact in a double, one rounding
        for i in range(2 * m):
            inp[i] = x[i]
        for i in range(m):  # SinusoidReference.sample
            a, w, p, o = ref[i], ref[m + i], ref[2 * m + i], ref[3 * m + i]
            s, c = math.sin(w * t + p), math.cos(w * t + p)
            inp[2 * m + i] = a * s + o
            inp[3 * m + i] = a * w * c
            inp[4 * m + i] = -a * w * w * s
        if law == LAW_AFC:
            afc_update(inp, design, theta, work)
            for i in range(m):
                u[i] = work[1 + i]
        elif law == LAW_PD:
            pd_update(inp, theta[0:2], theta[2:4], design[0:2], design[2:4], out)
            for i in range(m):
                u[i] = out[i]
        else:
            ct_update(inp, design[0:4], design[4:6], design[6:8], design[8:10], out)
            for i in range(m):
                u[i] = out[i]
        row = log[k]
        finite_x = True
        for i in range(2 * m):
            row[i] = x[i]
            finite_x = finite_x and math.isfinite(x[i])
        finite_u, umax, err = True, 0.0, 0.0
        for i in range(m):
            row[4 + i] = inp[2 * m + i]
            row[6 + i] = inp[3 * m + i]
            applied = actuate(u[i], cfg[P_LIMIT + i])
            row[8 + i] = applied
            finite_u = finite_u and math.isfinite(applied)
            umax = max(umax, abs(applied))
            err = max(err, abs(inp[2 * m + i] - x[2 * i]))
        if not finite_x:  # simulate.divergence, in its order; a non-finite sample is not recorded
            return k, STOP_STATE
        if not finite_u:
            return k, STOP_EFFORT
        if umax > bounds[1]:
            return k + 1, STOP_EFFORT_BOUND
        if err > bounds[0]:
            return k + 1, STOP_ERROR_BOUND
        if not plant_period(t, x, u[0], u[1], cfg, noise, x_next):
            return k + 1, STOP_STEP
        for i in range(2 * m):
            x[i] = x_next[i]
    return log.shape[0], OK
