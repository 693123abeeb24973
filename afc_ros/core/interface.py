"""The robot's interface: what a controller of a real arm sees and what its commands become.

The plant of core/plant.py is the arm itself.  A real arm sits behind an interface that
samples it at its own cycle, measures positions with an encoder, reports a velocity it
computed, acts on a command some time after the sample it answered, limits how fast the
torque may change, lags, adds its own gravity and friction compensation, and stops the arm
when commands go missing.  ``RobotInterface`` models these (doc/theory.md §9, labels
[I1]-[I8]) between the arm and everything that reads or commands it: the offline loop, the
plant node, the studies.  It has the Plant's interface (``step_size``, ``actuate``, ``step``)
plus ``sense``, so the loops take either; without an interface (``ideal``) the loops use the
Plant unchanged, bit for bit today's runs.

Per control cycle k (t_k = k T, T the robot's cycle = the plant's step_size):

* ``sense(t_k, x_k)`` once: the state the robot reports, [I1]-[I3];
* ``actuate(u_k)``: the command as the robot accepts it, [I5] (pure: for the report);
* ``step(t_k, x_k, u_k)``: the command becomes active at t_k + latency [I4], the torque
  through the actuator [I6] plus the robot's compensation [I7] acts over [t_k, t_k+1), and a
  cycle without a new command counts towards the watchdog [I8].

No rclpy import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from .plant import Plant, braked, not_finite
from .safety import limit_command, saturate

VELOCITY_SOURCES = ("true", "difference", "filtered")
STREAMS = ("position noise", "velocity noise", "command loss", "latency jitter")
POSITION, VELOCITY, LOSS, JITTER = range(len(STREAMS))


@dataclass(frozen=True)
class InterfaceParams:
    """A robot's interface, as its documentation gives it (doc/theory.md §9; the shipped
    profiles in config/interfaces/ name their sources).  Zero switches a feature off."""

    name: str = "custom"
    position_resolution: float = 0.0  # [I1] rad (or m) per encoder count: 2π / 2^bits
    position_noise: float = 0.0  # [I1] standard deviation of the measured position [rad or m]
    velocity: str = "true"  # [I2] true | difference | filtered
    velocity_noise: float = 0.0  # [I2] standard deviation added to a true velocity [rad/s]
    velocity_cutoff: float = 0.0  # [I3] Hz of the robot's low-pass on the difference (filtered)
    latency: float = 0.0  # [I4] from the sample to the command's action [s]
    latency_jitter: float = 0.0  # [I4] the latency varies uniformly by ± this [s]
    torque_rate_limit: Tuple[float, ...] = (0.0,)  # [I5] |Δu| / T per joint (one value: all) [N m/s]
    actuator_lag: float = 0.0  # [I6] time constant of the actuator's first-order lag [s]
    gravity_compensation: bool = False  # [I7] the robot adds its model's gravity torque
    friction_compensation: float = 0.0  # [I7] the robot adds this share of the arm's friction model
    compensation_mass_scale: float = 1.0  # [I7] the robot's model: masses and inertias times this
    command_loss: float = 0.0  # [I8] probability that a cycle's command never arrives
    watchdog_cycles: int = 0  # [I8] consecutive cycles without a command after which the arm stops
    watchdog_reason: str = "communication_constraints_violation"  # [I8] how the robot reports the stop
    seed: int = 0  # the draws of noise, jitter and loss

    def __post_init__(self) -> None:
        if self.velocity not in VELOCITY_SOURCES:
            raise ValueError(f"velocity: one of {', '.join(VELOCITY_SOURCES)}, got {self.velocity!r}")
        if self.velocity == "filtered" and self.velocity_cutoff <= 0.0:
            raise ValueError("velocity_cutoff: a filtered velocity needs the filter's cutoff (> 0 Hz)")
        if self.latency_jitter > self.latency:
            raise ValueError(f"latency_jitter ({self.latency_jitter:g} s) must not exceed latency "
                             f"({self.latency:g} s): a command never acts before its sample")


class RobotInterface:
    """A Plant behind a robot's interface (module docstring).  ``compensation``: the robot's
    own model of the arm (an arm with ``gravity(q)``, masses off as declared), or None."""

    def __init__(self, plant: Plant, params: InterfaceParams, compensation: Optional[Any] = None,
                 friction: Optional[Any] = None) -> None:
        """``friction``: the arm's friction model the robot compensates a share of (a
        disturbance.Friction, as the plant's), or None."""
        self.plant, self.params = plant, params
        self.step_size, self.n_joints, self.substeps = plant.step_size, plant.n_joints, plant.substeps
        self.effort_limit = plant.effort_limit
        m = self.n_joints
        rate = params.torque_rate_limit * m if len(params.torque_rate_limit) == 1 else params.torque_rate_limit
        if len(rate) != m:
            raise ValueError(f"torque_rate_limit: one value or one per joint ({m}), got {len(rate)}")
        self.max_change = tuple(r * self.step_size for r in rate)  # [I5] per cycle
        self._compensation = compensation if params.gravity_compensation else None
        self.friction = friction if params.friction_compensation > 0.0 else None
        # one stream per draw, each drawn once per cycle that needs it: the whole-loop kernel
        # takes them drawn ahead (draws_ahead), the same numbers in the same order
        self._rng = [np.random.default_rng([params.seed, i]) for i in range(len(STREAMS))]
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * params.velocity_cutoff * self.step_size)  # [I3]
        self.reset()

    def reset(self) -> None:
        """Back to the robot's state before its first cycle (a restarted plant)."""
        self._last_q: Optional[np.ndarray] = None  # [I2] the previous measured positions
        self._velocity: Optional[np.ndarray] = None  # [I3] the filter's state
        self._accepted = (0.0,) * self.n_joints  # [I5] the last command the robot accepted
        self._torque = np.zeros(self.n_joints)  # [I6] the actuators' torque now
        self._pending: List[Tuple[float, Tuple[float, ...]]] = []  # [I4] (acts at, command), in time order
        self._active = (0.0,) * self.n_joints  # [I4] the command acting now
        self._last_act = -math.inf
        self.cycles = 0  # cycles stepped
        self.missed = 0  # [I8] consecutive cycles without a command
        self.lost = 0  # [I8] commands lost in all
        self.rate_limited = 0  # [I5] cycles whose command the rate limit changed
        self.stopped: Optional[str] = None  # [I8] why the robot stopped the arm

    @property
    def compensation(self) -> Optional[Any]:
        """[I7] the robot's model whose gravity it compensates, or None (it compensates none)."""
        return self._compensation

    @property
    def torque(self) -> np.ndarray:
        """[I6] the actuators' torque now (the command, past the lag)."""
        return self._torque.copy()

    # ------------------------------------------------------------------ sensing
    def sense(self, t: float, x: Sequence[float]) -> np.ndarray:
        """The state the robot reports for the sample at ``t``: [I1] positions through the
        encoder (noise, then quantised), [I2] velocities true (plus noise) or the backward
        difference of the measured positions, [I3] that difference low-passed.  Call it once
        per cycle, in order: it keeps the previous sample."""
        p = self.params
        x = np.asarray(x, dtype=float)
        q, dq = x[0::2].copy(), x[1::2].copy()
        if p.position_noise > 0.0:
            q = q + p.position_noise * self._rng[POSITION].standard_normal(self.n_joints)
        if p.position_resolution > 0.0:
            q = np.round(q / p.position_resolution) * p.position_resolution  # [I1]
        if p.velocity == "true":
            v = dq + p.velocity_noise * self._rng[VELOCITY].standard_normal(self.n_joints) \
                if p.velocity_noise > 0.0 else dq
        else:
            # [I2]: no sample before the first: the robot starts from the velocity it is at
            v = dq if self._last_q is None else (q - self._last_q) / self.step_size
            if p.velocity == "filtered":  # [I3]
                v = v if self._velocity is None else self._velocity + self.alpha * (v - self._velocity)
                self._velocity = v
        self._last_q = q
        out = np.empty_like(x)
        out[0::2], out[1::2] = q, v
        return out

    # ------------------------------------------------------------------ actuation
    def actuate(self, u: Sequence[float]) -> Tuple[Tuple[float, ...], bool]:
        """The command as the robot accepts it for this cycle: [I5] at most the rate limit
        away from the previous one, then the effort limit; and whether either changed it.
        Pure: ``step`` commits it."""
        return limit_command(u, self._accepted, self.max_change, self.effort_limit)

    def step(self, t: float, x: Sequence[float], u: Optional[Sequence[float]], fresh: bool = True) -> np.ndarray:
        """State at ``t + T`` from ``x`` at ``t``.  ``u``: the command answering the sample at
        ``t``; ``fresh`` false (or ``u`` None): none came this cycle (the real-time plant
        holds the previous one), which the watchdog counts [I8]; a command may also be lost
        (``command_loss``).  Raises SimulationDiverged as Plant.step does."""
        p = self.params
        self.cycles += 1
        if self.stopped is not None:
            return braked(x, None)
        arrived = fresh and u is not None
        if arrived and p.command_loss > 0.0 and self._rng[LOSS].random() < p.command_loss:
            arrived = False
            self.lost += 1
        if arrived:
            self.missed = 0
            self.rate_limited += limit_command(u, self._accepted, self.max_change, None)[1]
            accepted, _ = self.actuate(u)
            self._accepted = accepted
            delay = p.latency
            if p.latency_jitter > 0.0:
                delay += p.latency_jitter * (2.0 * self._rng[JITTER].random() - 1.0)
            acts = max(t + delay, self._last_act)  # [I4] a command never overtakes the one before
            self._last_act = acts
            self._pending.append((acts, accepted))  # in time order: acts never decreases
        else:
            self.missed += 1
            if p.watchdog_cycles and self.missed >= p.watchdog_cycles:
                self.stopped = self.watchdog_stop(t)
                return braked(x, None)
        x_next = self._integrate(t, np.asarray(x, dtype=float))
        x_next, self.stopped = self.plant.limit_stop(t + self.step_size, x_next)  # the joints' limits
        return x_next

    def watchdog_stop(self, t: float) -> str:
        """[I8] the robot's word for the stop at ``t``."""
        p = self.params
        return (f"{p.watchdog_reason}: {p.watchdog_cycles} consecutive cycles without a command (the robot "
                f"tolerates {p.watchdog_cycles - 1}); stopped at t = {t:.3f} s")

    def _compensation_torque(self, x: np.ndarray) -> np.ndarray:
        """[I7] what the robot adds, from the state at the start of its cycle: its model's
        gravity, and its share of the friction model."""
        extra = np.zeros(self.n_joints)
        if self._compensation is not None:
            extra += self._compensation.gravity(x[0::2])
        if self.friction is not None:  # the disturbance is −friction: compensating adds it back
            extra -= self.params.friction_compensation * np.asarray(self.friction(0.0, tuple(x[0::2]),
                                                                                  tuple(x[1::2])))
        return extra

    def _integrate(self, t: float, x: np.ndarray) -> np.ndarray:
        """Integrate the cycle [t, t + T) piecewise: the command in force changes at the
        activation times [I4] inside it; the actuator lag [I6] works per RK4 sub-step (the
        sub-step's mean torque of the first-order response), the robot's compensation [I7]
        is held over the cycle, the total clamped to the effort limit."""
        T, h = self.step_size, self.step_size / self.substeps
        extra = self._compensation_torque(x)
        lag = self.params.actuator_lag
        # the pieces as offsets into the cycle, so that a whole cycle is exactly T long
        cuts = [i * h for i in range(1, self.substeps)] if lag > 0.0 else []
        cuts = sorted(set(cuts + [a - t for a, _ in self._pending if 1e-12 < a - t < T - 1e-12]))
        begin = 0.0
        for end in [*cuts, T]:
            while self._pending and self._pending[0][0] <= t + begin + 1e-12:
                self._active = self._pending.pop(0)[1]
            target = np.asarray(self._active, dtype=float)
            span = end - begin
            if lag > 0.0:  # [I6] exact mean of τ' = (target − τ)/lag over the piece
                decay = math.exp(-span / lag)
                torque = target + (self._torque - target) * (lag / span) * (1.0 - decay)
                self._torque = target + (self._torque - target) * decay
            else:
                self._torque = torque = target
            total, _ = saturate(tuple(torque + extra), self.effort_limit)
            n = self.substeps if span == T else max(1, round(span / h))
            x = self.plant.advance(t + begin, x, total, span, n)
            if not np.all(np.isfinite(x)):
                raise not_finite(t + begin, total)
            begin = end
        return x

    def draws_ahead(self, n: int) -> np.ndarray:
        """The random numbers a fresh interface draws over ``n`` cycles of an offline run (every
        command arrives, one loss draw per cycle), for the whole-loop kernels: (n, 2m + 2),
        position noise (m), velocity noise (m), loss, jitter; zeros where a stream is not drawn."""
        p, m = self.params, self.n_joints
        out = np.zeros((n, 2 * m + 2))
        rng = [np.random.default_rng([p.seed, i]) for i in range(len(STREAMS))]
        if p.position_noise > 0.0:
            out[:, 0:m] = rng[POSITION].standard_normal((n, m))
        if p.velocity == "true" and p.velocity_noise > 0.0:
            out[:, m:2 * m] = rng[VELOCITY].standard_normal((n, m))
        if p.command_loss > 0.0:
            out[:, 2 * m] = rng[LOSS].random(n)
        if p.latency_jitter > 0.0:
            out[:, 2 * m + 1] = rng[JITTER].random(n)
        return out

    def values(self) -> dict:
        """The interface's counts under their /diagnostics labels."""
        return {"interface": self.params.name, "commands rate-limited": self.rate_limited,
                "commands lost": self.lost, "cycles without a command": self.missed}
