"""Compiled plant period: ``substeps`` RK4 steps of [P1] (closed form [P2]-[P5]) under a held
torque plus every disturbance model, as afc_ros.core.arm.TwoLinkArm.step with the
disturbances of afc_ros.core.disturbance (the reference implementation), in the same order
of operations.

``cfg`` layout (built by afc_ros.core.compiled): the ``P_*`` offsets below.  ``noise`` holds
the noise samples (rows of 2) and must reach the sample after ``t + dt`` (the caller draws
them ahead).
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel

P_A, P_A_LOADED = 0, 4  # [P2] a1..a4 of the nominal arm and of the arm with the payload
P_PAYLOAD_TIME = 8  # +inf: no payload change
P_DT, P_SUBSTEPS = 9, 10
P_TORQUE, P_BIAS, P_AMPLITUDE, P_OMEGA, P_PHASE = 11, 12, 14, 16, 17  # SinusoidalTorque
P_FRICTION, P_VISCOUS, P_COULOMB, P_SMOOTHING = 18, 19, 21, 23  # Friction
P_NOISE, P_NOISE_PERIOD = 24, 25  # RandomTorqueNoise
P_LIMIT = 26  # effort limit of the actuators, per joint (0 = unlimited)
P_SIZE = 28


@helper
def accel(a1: float, a2: float, a3: float, a4: float, q2: float, dq1: float, dq2: float, t1: float,
          t2: float) -> tuple:
    """[P3]-[P5]: q'' = M⁻¹ (τ − C q') by Cramer's rule (arm._accel_function)."""
    s, c = math.sin(q2), math.cos(q2)
    p = a3 * c + a4 * s
    h = a3 * s - a4 * c  # [P4]
    m11 = a1 + 2.0 * p  # [P3]
    m12 = a2 + p
    r1 = t1 + h * dq2 * (2.0 * dq1 + dq2)
    r2 = t2 - h * dq1 * dq1
    det = m11 * a2 - m12 * m12
    return (a2 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


@helper
def disturbance(cfg: np.ndarray, noise: np.ndarray, t: float, dq1: float, dq2: float) -> tuple:
    """d(t, q, q') [P1]: torque + friction + noise, summed in that order (SumOfDisturbances)."""
    d1 = d2 = 0.0
    if cfg[P_TORQUE] != 0.0:
        s = math.sin(cfg[P_OMEGA] * t + cfg[P_PHASE])
        d1 += cfg[P_BIAS] + cfg[P_AMPLITUDE] * s
        d2 += cfg[P_BIAS + 1] + cfg[P_AMPLITUDE + 1] * s
    if cfg[P_FRICTION] != 0.0:
        vs = cfg[P_SMOOTHING]
        d1 += -(cfg[P_VISCOUS] * dq1 + cfg[P_COULOMB] * math.tanh(dq1 / vs))
        d2 += -(cfg[P_VISCOUS + 1] * dq2 + cfg[P_COULOMB + 1] * math.tanh(dq2 / vs))
    if cfg[P_NOISE] != 0.0:
        s = max(t, 0.0) / cfg[P_NOISE_PERIOD]
        k = int(s)
        a = s - k
        d1 += noise[k, 0] + a * (noise[k + 1, 0] - noise[k, 0])
        d2 += noise[k, 1] + a * (noise[k + 1, 1] - noise[k, 1])
    return d1, d2


@helper
def within(u: float, previous: float, max_change: float, limit: float) -> float:
    """safety.limit_command for one joint: at most max_change from ``previous`` (0 = no rate
    limit), then ``actuate``."""
    v = previous + max(-max_change, min(max_change, u - previous)) if max_change > 0.0 and math.isfinite(u) else u
    return actuate(v, limit)


@helper
def actuate(u: float, limit: float) -> float:
    """The torque the actuators apply, or a law's clamped command (safety.saturate): clamped to
    ±limit (0 = unlimited), a non-finite one left as it is."""
    return max(-limit, min(limit, u)) if limit > 0.0 and math.isfinite(u) else u


@kernel
def plant_period(t: float, x: np.ndarray, u_1: float, u_2: float, cfg: np.ndarray, noise: np.ndarray,
                 x_next: np.ndarray) -> bool:
    """x(t) -> x_next = x(t + dt) under the constant torque the actuators make of (u_1, u_2)
    (zero-order hold), disturbance at every RK4 stage time; the payload's model from the first
    period starting at its time.  Returns whether x_next is finite."""
    o = P_A_LOADED if t >= cfg[P_PAYLOAD_TIME] - 1e-12 else P_A
    a1, a2, a3, a4 = cfg[o], cfg[o + 1], cfg[o + 2], cfg[o + 3]
    substeps = int(cfg[P_SUBSTEPS])
    h = cfg[P_DT] / substeps
    hh = 0.5 * h
    h6 = h / 6.0
    q1, dq1, q2, dq2 = x[0], x[1], x[2], x[3]
    u1, u2 = actuate(u_1, cfg[P_LIMIT]), actuate(u_2, cfg[P_LIMIT + 1])
    for i in range(substeps):
        ts = t + i * h
        d1, d2 = disturbance(cfg, noise, ts, dq1, dq2)
        k1a, k1b = accel(a1, a2, a3, a4, q2, dq1, dq2, u1 + d1, u2 + d2)
        x2, v1, v2 = q2 + hh * dq2, dq1 + hh * k1a, dq2 + hh * k1b
        d1, d2 = disturbance(cfg, noise, ts + hh, v1, v2)
        k2a, k2b = accel(a1, a2, a3, a4, x2, v1, v2, u1 + d1, u2 + d2)
        y2, w1, w2 = q2 + hh * v2, dq1 + hh * k2a, dq2 + hh * k2b
        d1, d2 = disturbance(cfg, noise, ts + hh, w1, w2)
        k3a, k3b = accel(a1, a2, a3, a4, y2, w1, w2, u1 + d1, u2 + d2)
        z2, o1, o2 = q2 + h * w2, dq1 + h * k3a, dq2 + h * k3b
        d1, d2 = disturbance(cfg, noise, ts + h, o1, o2)
        k4a, k4b = accel(a1, a2, a3, a4, z2, o1, o2, u1 + d1, u2 + d2)
        q1 += h6 * (dq1 + 2.0 * (v1 + w1) + o1)
        q2 += h6 * (dq2 + 2.0 * (v2 + w2) + o2)
        dq1 += h6 * (k1a + 2.0 * (k2a + k3a) + k4a)
        dq2 += h6 * (k1b + 2.0 * (k2b + k3b) + k4b)
    x_next[0], x_next[1], x_next[2], x_next[3] = q1, dq1, q2, dq2
    return math.isfinite(q1) and math.isfinite(dq1) and math.isfinite(q2) and math.isfinite(dq2)
