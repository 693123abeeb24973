"""Compiled plant period of a URDF arm: ``substeps`` RK4 steps of [P1] over the arm's tree
(kernels/tree.py) under the held torque plus the sinusoidal torque and the noise, each
between two half steps of the torque and the joints' friction by backward Euler, [P6]; as
afc_ros.core.urdf.UrdfArm.step with the disturbances of afc_ros.core.disturbance (the
reference), in the same order of operations.

``cfg`` holds the scalars (the ``U_*`` offsets), ``joint`` the per-joint rows (the ``J_*``
rows: the torque's bias and amplitude), ``friction`` (F, 2, n) the viscous
and Coulomb coefficients of each friction model and ``smoothing`` (F) their tanh scales,
``noise`` the noise samples (rows of n, reaching the sample after ``t + dt``), ``vectors``
(N_VECTORS, n) the scratch of the stages and the Newton iterations, and in its last two rows
what ``square[0]`` and ``work``'s poses hold between periods: with friction a period ends
on M(q) at its final q (the last friction step's), which is the next period's first; row
V_HELD_Q is that q, ``vectors[V_HELD_BODY, 0]`` which body (1 unloaded, 2 loaded; anything
else, as the zeros a caller allocates: nothing held).
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel
from .tree import accelerations, cholesky_solve, crba, forward_dynamics

U_DT, U_SUBSTEPS, U_PAYLOAD_TIME = 0, 1, 2  # +inf: no payload change
U_TORQUE, U_OMEGA, U_PHASE = 3, 4, 5  # SinusoidalTorque
U_NOISE, U_NOISE_PERIOD = 6, 7  # RandomTorqueNoise
U_SIZE = 8
J_BIAS, J_AMPLITUDE = 0, 1
J_SIZE = 2
V_HELD_Q, V_HELD_BODY = 18, 19
N_VECTORS = 20
NEWTON_ITERATIONS, NEWTON_TOLERANCE = 50, 1e-12  # as core.urdf's [P6]


@helper
def _disturbance(cfg: np.ndarray, joint: np.ndarray, noise: np.ndarray, t: float, out: np.ndarray) -> None:
    """out = d(t): the sinusoidal torque, then the interpolated noise (SumOfDisturbances' order)."""
    n = out.shape[0]
    for j in range(n):
        out[j] = 0.0
    if cfg[U_TORQUE] != 0.0:
        s = math.sin(cfg[U_OMEGA] * t + cfg[U_PHASE])
        for j in range(n):
            out[j] += joint[J_BIAS, j] + joint[J_AMPLITUDE, j] * s
    if cfg[U_NOISE] != 0.0:
        s = max(t, 0.0) / cfg[U_NOISE_PERIOD]
        k = int(s)
        a = s - k
        for j in range(n):
            out[j] += noise[k, j] + a * (noise[k + 1, j] - noise[k, j])


@helper
def _dissipation(friction: np.ndarray, smoothing: np.ndarray, w: np.ndarray) -> float:
    """Σ over the models and joints of Φ(w) = b w²/2 + c φ log cosh(w/φ), [P6]."""
    total = 0.0
    for f in range(friction.shape[0]):
        vs = smoothing[f]
        for j in range(w.shape[0]):
            x = abs(w[j]) / vs
            log_cosh = x + math.log1p(math.exp(-2.0 * x)) - math.log(2.0)
            total += 0.5 * friction[f, 0, j] * w[j] * w[j] + friction[f, 1, j] * vs * log_cosh
    return total


@helper
def friction_step(mass: np.ndarray, v: np.ndarray, u: np.ndarray, tau: float, friction: np.ndarray,
                  smoothing: np.ndarray, linear: bool, square: np.ndarray, vectors: np.ndarray,
                  out: np.ndarray) -> bool:
    """out = the velocities after ``tau`` s of ``u`` and the friction alone, backward Euler by
    damped Newton on ½ (w − v)ᵀ M (w − v) + tau (Σ Φ(w) − uᵀ w), [P6] (UrdfArm.friction_step);
    False if M + tau D is not positive definite (out then undefined)."""
    n = v.shape[0]
    w, gradient, step, trial, diff = vectors[8], vectors[9], vectors[10], vectors[11], vectors[12]
    system, factor = square[1], square[2]  # square[0] is M's
    for j in range(n):
        w[j] = v[j]
    value = 0.0
    if not linear:
        value = tau * (_dissipation(friction, smoothing, w) - _dot(u, w))  # w = v: the quadratic term is 0
    for _ in range(NEWTON_ITERATIONS):
        for j in range(n):
            diff[j] = w[j] - v[j]
        for r in range(n):
            acc = 0.0
            for k in range(n):
                acc += mass[r, k] * diff[k]
                system[r, k] = mass[r, k]
            d = 0.0
            slope = 0.0
            for f in range(friction.shape[0]):
                th = math.tanh(w[r] / smoothing[f])
                d -= friction[f, 0, r] * w[r] + friction[f, 1, r] * th
                slope += friction[f, 0, r] + friction[f, 1, r] / smoothing[f] * (1.0 - th * th)
            gradient[r] = acc - tau * (u[r] + d)
            system[r, r] += tau * slope
            trial[r] = -gradient[r]
        if not cholesky_solve(system, trial, factor, step):
            return False
        biggest, largest_w = 0.0, 0.0
        for j in range(n):
            biggest = max(biggest, abs(step[j]))
            largest_w = max(largest_w, abs(w[j]))
        if linear or biggest <= NEWTON_TOLERANCE * (1.0 + largest_w):  # solved, or converged
            for j in range(n):
                out[j] = w[j] + step[j]
            return True
        length, slope_along = 1.0, _dot(gradient, step)
        while True:
            for j in range(n):
                trial[j] = w[j] + length * step[j]
                diff[j] = trial[j] - v[j]
            quadratic = 0.0
            for r in range(n):
                acc = 0.0
                for k in range(n):
                    acc += mass[r, k] * diff[k]
                quadratic += diff[r] * acc
            trial_value = 0.5 * quadratic + tau * (_dissipation(friction, smoothing, trial) - _dot(u, trial))
            if trial_value <= value + 1e-4 * length * slope_along or length < 1e-6:
                break
            length *= 0.5
        for j in range(n):
            w[j] = trial[j]
        value = trial_value
    for j in range(n):
        out[j] = w[j]
    return True


@helper
def _stage(cfg: np.ndarray, joint: np.ndarray, noise: np.ndarray, ts: float, driven: float, u: np.ndarray,
           d: np.ndarray, tau: np.ndarray, parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray,
           body: np.ndarray, gravity: np.ndarray, q: np.ndarray, v: np.ndarray, work: np.ndarray,
           composite: np.ndarray, square: np.ndarray, mass_at_q: bool, out: np.ndarray) -> bool:
    """One RK4 stage: out = q'' at (q, v) under the torque driven · u plus the disturbances at
    ``ts`` (UrdfArm.step's accel); ``mass_at_q``: M(q) and the poses are already in square[0]
    and ``work`` (the friction step's).  False if the solve failed."""
    _disturbance(cfg, joint, noise, ts, d)
    for j in range(u.shape[0]):
        tau[j] = driven * u[j] + d[j]
    if mass_at_q:
        return accelerations(parent, kind, axes, body, gravity, v, tau, work, square, out)
    return forward_dynamics(parent, kind, frames, axes, body, gravity, q, v, tau, work, composite, square, out)


@helper
def _failed(x_next: np.ndarray) -> bool:
    """A period whose solve failed: NaN, so that the plant reports it as diverged."""
    for j in range(x_next.shape[0]):
        x_next[j] = math.nan
    return False


@helper
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    acc = 0.0
    for j in range(a.shape[0]):
        acc += a[j] * b[j]
    return acc


@kernel
def urdf_plant_period(t: float, x: np.ndarray, u_in: np.ndarray, cfg: np.ndarray, joint: np.ndarray,
                      parent: np.ndarray, kind: np.ndarray, frames: np.ndarray, axes: np.ndarray,
                      inertia: np.ndarray, loaded: np.ndarray, gravity: np.ndarray, friction: np.ndarray,
                      smoothing: np.ndarray, linear: bool, noise: np.ndarray, work: np.ndarray,
                      composite: np.ndarray, square: np.ndarray, vectors: np.ndarray, x_next: np.ndarray) -> bool:
    """x(t) -> x_next = x(t + dt) under the torque ``u_in`` held (as given: Plant.step has made
    it the actuators'), the disturbances at every RK4 stage time, the friction implicit around
    each RK4 step ([P6]; with no friction model, u in RK4); the loaded body's inertia from the
    first period starting at the payload's time.  Returns whether x_next is finite; a mass
    matrix that is not positive definite (a solve that fails) makes it NaN."""
    n = parent.shape[0]
    body = loaded if t >= cfg[U_PAYLOAD_TIME] - 1e-12 else inertia
    substeps = int(cfg[U_SUBSTEPS])
    h = cfg[U_DT] / substeps
    hh, h6 = 0.5 * h, h / 6.0
    rubs = friction.shape[0] > 0
    q, v, u, d = vectors[0], vectors[1], vectors[2], vectors[3]
    qs, vs, tau = vectors[4], vectors[5], vectors[6]
    a1, a2, a3, a4 = vectors[13], vectors[14], vectors[15], vectors[7]
    for j in range(n):
        q[j], v[j], u[j] = x[2 * j], x[2 * j + 1], u_in[j]
    driven = 0.0 if rubs else 1.0  # with friction, u is in the half steps [P6]
    dq2, dq3 = vectors[16], vectors[17]  # the velocities of stages 2 and 3
    which = 2.0 if t >= cfg[U_PAYLOAD_TIME] - 1e-12 else 1.0
    held = rubs and vectors[V_HELD_BODY, 0] == which
    for j in range(n):
        held = held and vectors[V_HELD_Q, j] == q[j]
    vectors[V_HELD_BODY, 0] = 0.0  # the stages overwrite M and the poses; held again at the end
    for i in range(substeps):
        ts = t + i * h
        if rubs:
            if i == 0 and not held:  # later sub-steps start where the last one's friction step left M(q)
                crba(parent, kind, frames, axes, body, q, work, composite, square[0])
            if not friction_step(square[0], v, u, hh, friction, smoothing, linear, square, vectors, vs):
                return _failed(x_next)
            for j in range(n):
                v[j] = vs[j]
        if not _stage(cfg, joint, noise, ts, driven, u, d, tau, parent, kind, frames, axes, body, gravity, q, v,
                      work, composite, square, rubs, a1):  # with friction, M(q) is the friction step's
            return _failed(x_next)
        for j in range(n):
            qs[j], vs[j] = q[j] + hh * v[j], v[j] + hh * a1[j]
            dq2[j] = vs[j]
        if not _stage(cfg, joint, noise, ts + hh, driven, u, d, tau, parent, kind, frames, axes, body, gravity, qs,
                      vs, work, composite, square, False, a2):
            return _failed(x_next)
        for j in range(n):
            qs[j], vs[j] = q[j] + hh * dq2[j], v[j] + hh * a2[j]
            dq3[j] = vs[j]
        if not _stage(cfg, joint, noise, ts + hh, driven, u, d, tau, parent, kind, frames, axes, body, gravity, qs,
                      vs, work, composite, square, False, a3):
            return _failed(x_next)
        for j in range(n):
            qs[j], vs[j] = q[j] + h * dq3[j], v[j] + h * a3[j]
        if not _stage(cfg, joint, noise, ts + h, driven, u, d, tau, parent, kind, frames, axes, body, gravity, qs,
                      vs, work, composite, square, False, a4):
            return _failed(x_next)
        for j in range(n):
            q[j] += h6 * (v[j] + 2.0 * (dq2[j] + dq3[j]) + vs[j])
            v[j] += h6 * (a1[j] + 2.0 * (a2[j] + a3[j]) + a4[j])
        if rubs:
            crba(parent, kind, frames, axes, body, q, work, composite, square[0])
            if not friction_step(square[0], v, u, hh, friction, smoothing, linear, square, vectors, vs):
                return _failed(x_next)
            for j in range(n):
                v[j] = vs[j]
    if rubs:  # M(q) and the poses at the final q, the next period's first (what crba would give again)
        vectors[V_HELD_BODY, 0] = which
        for j in range(n):
            vectors[V_HELD_Q, j] = q[j]
    finite = True
    for j in range(n):
        x_next[2 * j], x_next[2 * j + 1] = q[j], v[j]
        finite = finite and math.isfinite(q[j]) and math.isfinite(v[j])
    return finite
