"""Compiled closed loop of a URDF arm: a whole offline run of afc_ros.core.simulate.simulate
in one kernel call, as kernels/loop.py is the two-link arm's, for the studies of any arm.

Tick k is simulate's tick, operation for operation: t_k = k·P_ns / 1e9, the sinusoid
reference at t_k, the state the robot's interface reports ([I1]-[I3], the helpers of
kernels/loop.py), the law's update (the kernels the nodes call: residual_update for afc's
per-joint rule base, pd_tree_update, ct_tree_update), the torque the interface accepts
([I5]) or the actuators apply, simulate.divergence's checks in its order, then one plant
period (urdf_plant_period; behind an interface its pieces, [I4], [I6], with the robot's
compensation [I7]) and the joints' limits (Plant.limit_stop: past a limit the run ends).

Argument layout (built by afc_ros.core.compiled.run_whole, the only caller):

* ``law``: loop.LAW_AFC, LAW_PD or LAW_CT; ``model``: the law's model's tree (parent, kind,
  frames, axes, inertia, gravity, work; kernels/tree.py); ``design``, ``theta``, ``out``: the
  law's arrays (afc: residual_update's design, state and out; pd: design = [Λ, limit], theta
  = [K_p; K_d] (2m x m); ct: design = [Λ, K0, limit]); ``scratch`` (4, m);
* ``ref``: the reference's amplitude, ω, phase, offset (m each);
* ``plant``: urdf_plant_period's arrays from cfg to vectors (its argument order, ``linear``
  apart); ``limit``: the actuators' effort limit (0 = none);
* ``x0``; ``period_ns``; ``bounds``: [error bound (rad), effort bound (N m)];
* ``limits`` (3, m): the joints' lower, upper and velocity limits (∓inf, inf: none), checked
  when ``check_limits``;
* ``icfg``, ``draws``, ``pending``: the interface's, as kernels/loop.py lays them out;
  ``compensation``: the robot's model's tree for its gravity compensation [I7] (checked when
  ``compensates``);
* ``log`` (N x 7m): per tick x (2m), q_d (m), q_d' (m), the applied torque (m), the state the
  controller saw (2m); ``last`` (2m): the state after the tick that stopped the run.

Returns (samples recorded, status) as kernels/loop.py's closed_loop; STOP_LIMIT: a joint past
a limit after the period (``last`` holds the state there).
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel
from .arm import actuate
from .baselines import ct_tree_update, pd_tree_update
from .loop import (I_FRICTION, I_LAG, I_ON, LAW_AFC, LAW_PD, OK, STOP_EFFORT, STOP_LIMIT, STOP_ROBOT, STOP_STEP, accept,
                   command_sent, interface_pieces, observe, record)
from .residual import residual_update
from .tree import rnea
from .urdf_plant import U_DT, U_SUBSTEPS, urdf_plant_period


def log_size(m: int) -> int:
    """The columns of ``log``: x (2m), q_d, q_d', u (m each), the state seen (2m)."""
    return 7 * m


@helper
def _period(t: float, x: np.ndarray, torque: np.ndarray, cfg: np.ndarray, plant: tuple, linear: bool,
            x_next: np.ndarray) -> bool:
    """urdf_plant_period with ``cfg`` in place of the plant's own (a piece's period)."""
    (_, joint, parent, kind, frames, axes, inertia, loaded, gravity, friction, smoothing, noise, work, composite,
     square, vectors) = plant
    return urdf_plant_period(t, x, torque, cfg, joint, parent, kind, frames, axes, inertia, loaded, gravity,
                             friction, smoothing, linear, noise, work, composite, square, vectors, x_next)


@helper
def _compensation(x: np.ndarray, icfg: np.ndarray, plant: tuple, compensation: tuple, compensates: bool,
                  scratch: np.ndarray, extra: np.ndarray) -> None:
    """RobotInterface._compensation_torque, [I7]: the robot's model's gravity at the cycle's
    start, minus its share of the friction models (the disturbance is −friction)."""
    m = extra.shape[0]
    friction, smoothing = plant[9], plant[10]
    q, zero = scratch[2], scratch[3]
    for i in range(m):
        extra[i] = 0.0
    if compensates:
        parent, kind, frames, axes, inertia, gravity, work = compensation
        for i in range(m):
            q[i], zero[i] = x[2 * i], 0.0
        rnea(parent, kind, frames, axes, inertia, gravity, q, zero, zero, work, extra)
    share = icfg[I_FRICTION]
    if share > 0.0 and friction.shape[0] > 0:
        for i in range(m):
            v = x[2 * i + 1]
            total = 0.0
            for f in range(friction.shape[0]):
                total += -(friction[f, 0, i] * v + friction[f, 1, i] * math.tanh(v / smoothing[f]))
            extra[i] = extra[i] - share * total


@helper
def _behind_interface(t: float, x: np.ndarray, icfg: np.ndarray, plant: tuple, linear: bool, limit: np.ndarray,
                      compensation: tuple, compensates: bool, scratch: np.ndarray, pending: np.ndarray,
                      istate: np.ndarray, x_next: np.ndarray) -> bool:
    """RobotInterface._integrate over [t, t + T): the pieces of kernels/loop.interface_pieces,
    each a plant period of its span.  Whether x_next is finite."""
    m = limit.shape[0]
    cfg = plant[0]
    extra = np.empty(m)
    _compensation(x, icfg, plant, compensation, compensates, scratch, extra)
    count, starts, spans, steps, torques = interface_pieces(t, cfg[U_DT], int(cfg[U_SUBSTEPS]), icfg[I_LAG], extra,
                                                            limit, pending, istate)
    piece = cfg.copy()
    y = x.copy()
    for j in range(count):
        piece[U_DT], piece[U_SUBSTEPS] = spans[j], steps[j]
        if not _period(t + starts[j], y, torques[j], piece, plant, linear, x_next):
            return False
        for i in range(2 * m):
            y[i] = x_next[i]
    return True


@helper
def _past_limits(x: np.ndarray, limits: np.ndarray) -> bool:
    """JointLimits.violation's test: a position past its limit or a speed past its limit."""
    for i in range(limits.shape[1]):
        q, dq = x[2 * i], x[2 * i + 1]
        if q < limits[0, i] or q > limits[1, i] or abs(dq) > limits[2, i]:
            return True
    return False


@kernel
def urdf_closed_loop(law: int, model: tuple, design: np.ndarray, theta: np.ndarray, out: np.ndarray,
                     scratch: np.ndarray, ref: np.ndarray, plant: tuple, linear: bool, limit: np.ndarray,
                     x0: np.ndarray, period_ns: int, bounds: np.ndarray, limits: np.ndarray, check_limits: bool,
                     icfg: np.ndarray, draws: np.ndarray, pending: np.ndarray, compensation: tuple,
                     compensates: bool, log: np.ndarray, last: np.ndarray) -> tuple:
    """The run of simulate() over log.shape[0] ticks; (ticks recorded, status)."""
    m = limit.shape[0]
    inp = np.empty(5 * m)
    x = x0.copy()
    x_next = np.empty(2 * m)
    u = np.empty(m)
    robot = icfg[I_ON] != 0.0
    seen = np.empty(2 * m)
    mem = np.zeros(2 * m + 2)  # sense's memory
    applied = np.empty(m)
    accepted = np.zeros(m)  # [I5] the last command the robot accepted
    istate = np.zeros(2 + 2 * m)  # [head, tail, active (m), torque (m)]
    clock = np.zeros(3)  # [the last activation time, cycles missed, jitter rows read]
    clock[0] = -np.inf
    cfg = plant[0]
    T = cfg[U_DT]
    for k in range(log.shape[0]):
        t = (k * period_ns) / 1e9  # timing.ns_to_seconds: the int is exact in a double, one rounding
        observe(k, t, x, robot, icfg, draws, T, mem, ref, seen, inp)
        if law == LAW_AFC:
            parent, kind, frames, axes, inertia, gravity, work = model
            residual_update(inp, parent, kind, frames, axes, inertia, gravity, work, design, theta, out)
        elif law == LAW_PD:
            pd_tree_update(inp, theta[0:m], theta[m:2 * m], design[0:m], design[m:2 * m], model, scratch, out)
        else:
            ct_tree_update(inp, design[0:m], design[m:2 * m], design[2 * m:3 * m], model, scratch, out)
        for i in range(m):
            u[i] = out[i]
        if robot:
            accept(u, accepted, icfg, limit, applied)
        else:
            for i in range(m):
                applied[i] = actuate(u[i], limit[i])
        status = record(x, seen, inp, applied, bounds, log[k])
        if status != OK:  # a non-finite sample is not recorded
            return (k if status <= STOP_EFFORT else k + 1), status
        if not robot:  # Plant.step
            if not _period(t, x, applied, cfg, plant, linear, x_next):
                return k + 1, STOP_STEP
        else:  # RobotInterface.step
            if not command_sent(k, t, icfg, draws, applied, accepted, pending, istate, clock):
                return k + 1, STOP_ROBOT  # [I8]
            if not _behind_interface(t, x, icfg, plant, linear, limit, compensation, compensates, scratch, pending,
                                     istate, x_next):
                return k + 1, STOP_STEP
        for i in range(2 * m):
            x[i] = x_next[i]
        if check_limits and _past_limits(x, limits):  # Plant.limit_stop
            for i in range(2 * m):
                last[i] = x[i]
            return k + 1, STOP_LIMIT
    return log.shape[0], OK
