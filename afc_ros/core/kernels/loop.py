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
* ``icfg``, ``draws``, ``pending``: the robot's interface (core.interface.RobotInterface,
  doc/theory.md [I1]-[I8]), ``icfg[I_ON] = 0`` for none (the ideal interface, the plant itself):
  its parameters at the ``I_*`` offsets (i_size(m) in all); the random numbers its streams
  draw, drawn ahead (row k: position noise (m), velocity noise (m), loss; the jitter column is
  read one row per command that arrived; n_draws(m) columns); ``pending``: work space for the
  commands not yet acting (rows of acts at, command (m));
* ``log`` (N x 14): per tick x (4), q_d (2), q_d' (2), the applied torque (2), the state the
  controller saw (4).

Returns (samples recorded, status): status OK, or why the run stopped (the STOP_* codes,
which simulate's messages name).  The interface's helpers take m joints: the URDF arms' loop
(kernels/urdf_loop.py) shares them.
"""

from __future__ import annotations

import math

import numpy as np

from . import helper, kernel
from .afc import afc_update
from .arm import P_COULOMB, P_DT, P_FRICTION, P_LIMIT, P_SMOOTHING, P_SUBSTEPS, P_VISCOUS, actuate, plant_period, within
from .baselines import ct_update, pd_update

LAW_AFC, LAW_PD, LAW_CT = 0, 1, 2
OK, STOP_STATE, STOP_EFFORT, STOP_EFFORT_BOUND, STOP_ERROR_BOUND, STOP_STEP, STOP_ROBOT, STOP_LIMIT = range(8)
N_LOG = 14  # x (4), q_d (2), q_d' (2), u applied (2), the state seen (4)
# icfg offsets: on, [I1] resolution and noise, [I2] velocity source (0 true, 1 difference, 2 filtered) and
# noise, [I3] the filter's α, [I4] latency and jitter, [I6] lag, [I7] friction share, [I8] loss probability
# and watchdog cycles; then [I5] the largest change per cycle (m, from I_RATE)
I_ON, I_RES, I_PNOISE, I_VEL, I_VNOISE, I_ALPHA, I_LATENCY, I_JITTER = 0, 1, 2, 3, 4, 5, 6, 7
I_LAG, I_FRICTION, I_LOSS, I_WATCHDOG = 8, 9, 10, 11
I_RATE = 12


def i_size(m: int) -> int:
    """The length of ``icfg`` for m joints."""
    return I_RATE + m


def n_draws(m: int) -> int:
    """The columns of ``draws`` for m joints: position noise (m), velocity noise (m), loss, jitter."""
    return 2 * m + 2


@helper
def sense(k: int, x: np.ndarray, icfg: np.ndarray, draws: np.ndarray, T: float, mem: np.ndarray,
          seen: np.ndarray) -> None:
    """RobotInterface.sense, [I1]-[I3], into ``seen``; ``mem`` (2m + 2): [have last q, last q
    (m), have filter, filter (m)], updated."""
    m = seen.shape[0] // 2
    for i in range(m):
        q, dq = x[2 * i], x[2 * i + 1]
        if icfg[I_PNOISE] > 0.0:
            q = q + icfg[I_PNOISE] * draws[k, i]
        if icfg[I_RES] > 0.0:
            q = np.round(q / icfg[I_RES]) * icfg[I_RES]  # [I1]
        if icfg[I_VEL] == 0.0:
            v = dq + icfg[I_VNOISE] * draws[k, m + i] if icfg[I_VNOISE] > 0.0 else dq
        else:
            v = dq if mem[0] == 0.0 else (q - mem[1 + i]) / T  # [I2]
            if icfg[I_VEL] == 2.0:  # [I3]
                v = v if mem[m + 1] == 0.0 else mem[m + 2 + i] + icfg[I_ALPHA] * (v - mem[m + 2 + i])
                mem[m + 2 + i] = v
        mem[1 + i] = q
        seen[2 * i], seen[2 * i + 1] = q, v
    mem[0] = 1.0
    if icfg[I_VEL] == 2.0:
        mem[m + 1] = 1.0


@helper
def accept(u: np.ndarray, accepted: np.ndarray, icfg: np.ndarray, limit: np.ndarray, out: np.ndarray) -> None:
    """RobotInterface.actuate: [I5] the rate limit from the last accepted command, then the
    effort limit, into ``out``."""
    for i in range(u.shape[0]):
        out[i] = within(u[i], accepted[i], icfg[I_RATE + i], limit[i])


@helper
def command_sent(k: int, t: float, icfg: np.ndarray, draws: np.ndarray, applied: np.ndarray, accepted: np.ndarray,
                 pending: np.ndarray, istate: np.ndarray, clock: np.ndarray) -> bool:
    """RobotInterface.step's command: lost ([I8], False: the watchdog's count goes on) or
    accepted and queued to act after the latency [I4]; ``clock``: [the last activation time,
    cycles missed, jitter rows read].  False when the watchdog stops the robot."""
    m = applied.shape[0]
    if icfg[I_LOSS] > 0.0 and draws[k, 2 * m] < icfg[I_LOSS]:
        clock[1] += 1.0
        return not (icfg[I_WATCHDOG] > 0.0 and clock[1] >= icfg[I_WATCHDOG])  # [I8]
    clock[1] = 0.0
    for i in range(m):
        accepted[i] = applied[i]
    delay = icfg[I_LATENCY]
    if icfg[I_JITTER] > 0.0:
        delay += icfg[I_JITTER] * (2.0 * draws[int(clock[2]), 2 * m + 1] - 1.0)
        clock[2] += 1.0
    acts = max(t + delay, clock[0])  # [I4]
    clock[0] = acts
    tail = int(istate[1])
    if tail == pending.shape[0]:  # compact the rows already acting
        head = int(istate[0])
        for r in range(head, tail):
            pending[r - head] = pending[r]
        istate[0], istate[1], tail = 0.0, tail - head, tail - head
    pending[tail, 0] = acts
    for i in range(m):
        pending[tail, 1 + i] = accepted[i]
    istate[1] = tail + 1
    return True


@helper
def interface_pieces(t: float, T: float, substeps: int, lag: float, extra: np.ndarray, limit: np.ndarray,
                     pending: np.ndarray, state: np.ndarray) -> tuple:
    """RobotInterface._integrate's pieces of [t, t + T): cut at the activation times [I4]
    (and at the sub-steps, with a lag [I6]); per piece its start offset, span and sub-steps,
    and the torque over it (the command past the lag, plus the robot's compensation ``extra``
    [I7] held from the cycle's start, clamped).  ``state``: [head, tail, active (m), torque
    (m)] of the pending rows (rows of acts at, command (m)), updated.  Returns (count, starts,
    spans, sub-steps, torques)."""
    m = extra.shape[0]
    h = T / substeps
    head, tail = int(state[0]), int(state[1])
    n_cuts = substeps - 1 if lag > 0.0 else 0
    cand = np.empty(n_cuts + tail - head)
    for i in range(n_cuts):
        cand[i] = (i + 1) * h
    c = n_cuts
    for r in range(head, tail):
        off = pending[r, 0] - t
        if 1e-12 < off < T - 1e-12:
            cand[c] = off
            c += 1
    cuts = np.unique(cand[:c])
    count = cuts.size + 1
    starts, spans, steps, torques = np.empty(count), np.empty(count), np.empty(count, np.int64), np.empty((count, m))
    begin = 0.0
    for j in range(count):
        end = cuts[j] if j < cuts.size else T
        while head < tail and pending[head, 0] <= t + begin + 1e-12:
            for i in range(m):
                state[2 + i] = pending[head, 1 + i]
            head += 1
        span = end - begin
        for i in range(m):
            target = state[2 + i]
            if lag > 0.0:  # [I6]
                decay = math.exp(-span / lag)
                torque = target + (state[2 + m + i] - target) * (lag / span) * (1.0 - decay)
                state[2 + m + i] = target + (state[2 + m + i] - target) * decay
            else:
                state[2 + m + i] = target
                torque = target
            torques[j, i] = actuate(torque + extra[i], limit[i])
        starts[j], spans[j] = begin, span
        steps[j] = substeps if span == T else max(1, round(span / h))
        begin = end
    state[0] = head
    return count, starts, spans, steps, torques


@helper
def interface_period(t: float, x: np.ndarray, icfg: np.ndarray, cfg: np.ndarray, piece: np.ndarray,
                     noise: np.ndarray, pending: np.ndarray, state: np.ndarray, x_next: np.ndarray) -> bool:
    """RobotInterface._integrate over [t, t + T) of the two-link arm: its pieces
    (interface_pieces), the friction share compensated from the cycle's start [I7], each
    piece one plant period (``piece``: a copy of cfg whose period, sub-steps and limit each
    piece sets).  Whether x_next is finite."""
    extra = np.zeros(2)
    if icfg[I_FRICTION] > 0.0 and cfg[P_FRICTION] != 0.0:
        vs = cfg[P_SMOOTHING]
        for i in range(2):
            v = x[2 * i + 1]
            friction = -(cfg[P_VISCOUS + i] * v + cfg[P_COULOMB + i] * math.tanh(v / vs))
            extra[i] = extra[i] - icfg[I_FRICTION] * friction
    count, starts, spans, steps, torques = interface_pieces(t, cfg[P_DT], int(cfg[P_SUBSTEPS]), icfg[I_LAG], extra,
                                                            cfg[P_LIMIT:P_LIMIT + 2], pending, state)
    y = x.copy()
    for j in range(count):
        piece[P_DT], piece[P_SUBSTEPS] = spans[j], steps[j]
        if not plant_period(t + starts[j], y, torques[j, 0], torques[j, 1], piece, noise, x_next):
            return False
        for i in range(4):
            y[i] = x_next[i]
    return True


@helper
def observe(k: int, t: float, x: np.ndarray, robot: bool, icfg: np.ndarray, draws: np.ndarray, T: float,
            mem: np.ndarray, ref: np.ndarray, seen: np.ndarray, inp: np.ndarray) -> None:
    """The law's input of tick k: the state the robot reports (sense; x itself on the ideal
    interface) and SinusoidReference.sample at t, into inp = [seen, q_d, q_d', q_d'']."""
    m = seen.shape[0] // 2
    if robot:
        sense(k, x, icfg, draws, T, mem, seen)
    else:
        for i in range(2 * m):
            seen[i] = x[i]
    for i in range(2 * m):
        inp[i] = seen[i]
    for i in range(m):
        a, w, p, o = ref[i], ref[m + i], ref[2 * m + i], ref[3 * m + i]
        s, c = math.sin(w * t + p), math.cos(w * t + p)
        inp[2 * m + i] = a * s + o
        inp[3 * m + i] = a * w * c
        inp[4 * m + i] = -a * w * w * s


@helper
def record(x: np.ndarray, seen: np.ndarray, inp: np.ndarray, applied: np.ndarray, bounds: np.ndarray,
           row: np.ndarray) -> int:
    """The tick's log row (x, q_d, q_d', the applied torque, the state seen), then
    simulate.divergence's checks in its order: OK, or the STOP_* code that ends the run
    (STOP_STATE and STOP_EFFORT: a sample that is not finite, not recorded)."""
    m = applied.shape[0]
    finite_x = True
    for i in range(2 * m):
        row[i] = x[i]
        row[5 * m + i] = seen[i]
        finite_x = finite_x and math.isfinite(x[i])
    finite_u, umax, err = True, 0.0, 0.0
    for i in range(m):
        row[2 * m + i] = inp[2 * m + i]
        row[3 * m + i] = inp[3 * m + i]
        row[4 * m + i] = applied[i]
        finite_u = finite_u and math.isfinite(applied[i])
        umax = max(umax, abs(applied[i]))
        err = max(err, abs(inp[2 * m + i] - x[2 * i]))
    if not finite_x:
        return STOP_STATE
    if not finite_u:
        return STOP_EFFORT
    if umax > bounds[1]:
        return STOP_EFFORT_BOUND
    if err > bounds[0]:
        return STOP_ERROR_BOUND
    return OK


@kernel
def closed_loop(law: int, design: np.ndarray, theta: np.ndarray, work: np.ndarray, ref: np.ndarray,
                cfg: np.ndarray, noise: np.ndarray, x0: np.ndarray, period_ns: int, bounds: np.ndarray,
                icfg: np.ndarray, draws: np.ndarray, pending: np.ndarray, log: np.ndarray) -> tuple:
    """The run of simulate() over log.shape[0] ticks; (ticks recorded, status)."""
    m = 2
    inp = np.empty(5 * m)
    out = np.zeros(5)
    x = x0.copy()
    x_next = np.empty(2 * m)
    u = np.empty(m)
    robot = icfg[I_ON] != 0.0
    seen = np.empty(2 * m)
    mem = np.zeros(6)  # sense's memory
    applied = np.empty(m)
    accepted = np.zeros(m)  # [I5] the last command the robot accepted
    istate = np.zeros(6)  # [head, tail, active (2), torque (2)]
    piece = cfg.copy()
    piece[P_LIMIT], piece[P_LIMIT + 1] = 0.0, 0.0
    clock = np.zeros(3)  # [the last activation time, cycles missed, jitter rows read]
    clock[0] = -np.inf
    T = cfg[P_DT]
    for k in range(log.shape[0]):
        t = (k * period_ns) / 1e9  # timing.ns_to_seconds: the int is exact in a double, one rounding
        observe(k, t, x, robot, icfg, draws, T, mem, ref, seen, inp)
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
        if robot:
            accept(u, accepted, icfg, cfg[P_LIMIT:P_LIMIT + 2], applied)
        else:
            for i in range(m):
                applied[i] = actuate(u[i], cfg[P_LIMIT + i])
        status = record(x, seen, inp, applied, bounds, log[k])
        if status != OK:  # a non-finite sample is not recorded
            return (k if status <= STOP_EFFORT else k + 1), status
        if not robot:
            if not plant_period(t, x, u[0], u[1], cfg, noise, x_next):
                return k + 1, STOP_STEP
        else:  # RobotInterface.step
            if not command_sent(k, t, icfg, draws, applied, accepted, pending, istate, clock):
                return k + 1, STOP_ROBOT  # [I8]
            if not interface_period(t, x, icfg, cfg, piece, noise, pending, istate, x_next):
                return k + 1, STOP_STEP
        for i in range(2 * m):
            x[i] = x_next[i]
    return log.shape[0], OK
