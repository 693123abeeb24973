"""The simulated plant: arm + disturbances + an optional payload change, stepped per period.

The arm is the paper's closed-form two-link arm (core/arm.py) or any arm from its URDF
(core/urdf.py); both step a period the same way (RK4 sub-steps, torque held).

One class owns "what the plant does in one period" so that the offline simulation and the
ROS plant_node integrate identically (a requirement for the lockstep equality test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Optional, Sequence, Tuple

import numpy as np

from ..errors import SimulationDiverged
from .arm import TorqueDisturbance, TwoLinkArm
from .disturbance import Friction
from .safety import JointLimits, saturate


@dataclass(frozen=True)
class PayloadChange:
    """A load the arm picks up at ``time``.

    The paper's two-link arm (``frame`` empty): the mass and inertia of link 2 with its load
    become ``mass`` and ``inertia``.  An arm from a URDF: a body of ``mass`` and ``inertia``
    (about each axis through its centre) is fixed at the origin of ``frame``.  The change
    takes effect at the first plant step that starts at or after ``time`` (a step never
    straddles two models), like grasping an object between two samples.
    """

    time: float
    mass: float
    inertia: float
    frame: str = ""


def loaded(arm: Any, payload: PayloadChange) -> Any:
    """``arm`` after the payload change."""
    if isinstance(arm, TwoLinkArm):
        if payload.frame:
            raise ValueError(f"the two-link arm carries its payload in link 2, not at a frame ({payload.frame!r})")
        return TwoLinkArm(replace(arm.params, me=payload.mass, ie=payload.inertia))
    return arm.with_payload(payload.frame, payload.mass, payload.inertia)


class Plant:
    """Integrates [P1] over one period ``step_size`` with ``substeps`` RK4 sub-steps (ZOH on u)."""

    def __init__(
        self,
        arm: Any,
        step_size: float,
        substeps: int,
        disturbance: Optional[TorqueDisturbance] = None,
        payload: Optional[PayloadChange] = None,
        effort_limit: Optional[Sequence[float]] = None,
        limits: Optional[JointLimits] = None,
    ) -> None:
        """``arm``: a TwoLinkArm or a UrdfArm (anything with ``step`` and ``n_joints``).
        ``effort_limit``: what the actuators deliver, |u_j| ≤ limit_j (0 = unlimited),
        independent of any limit in the controller.  ``limits``: the joints' position and
        velocity limits, where the arm stops for good (``limit_stop``); None: it has none."""
        self.step_size = step_size
        self.effort_limit = None if effort_limit is None else tuple(float(v) for v in effort_limit)
        self.substeps = substeps
        self.disturbance = disturbance
        self.payload = payload
        self.nominal_arm = arm
        self.loaded_arm = loaded(arm, payload) if payload else None
        self.n_joints: int = arm.n_joints
        self.limits = limits if limits is not None and limits.any else None
        self.stopped: Optional[str] = None  # why the arm stopped at a limit, for good

    def arm_at(self, t: float) -> Any:
        """The arm model in force for a step starting at ``t``."""
        if self.loaded_arm is not None and t >= self.payload.time - 1e-12:
            return self.loaded_arm
        return self.nominal_arm

    def actuate(self, u: Sequence[float]) -> Tuple[Tuple[float, ...], bool]:
        """The torque the actuators apply for a command ``u`` (clamped), and whether it was."""
        return saturate(u, self.effort_limit)

    def sense(self, t: float, x: np.ndarray) -> np.ndarray:
        """The state a controller sees of the sample at ``t``: the arm's own (an ideal
        interface; core.interface.RobotInterface models a robot's)."""
        return x

    def step(self, t: float, x: Sequence[float], u: Sequence[float], fresh: bool = True) -> np.ndarray:
        """State at ``t + step_size`` from state ``x`` at ``t`` under the constant torque the
        actuators make of ``u`` (``actuate``).  Raises SimulationDiverged rather than return
        a state that is not finite.  ``fresh``: whether ``u`` came this cycle or is held (only
        a robot's interface, whose watchdog counts the held ones, tells them apart)."""
        if self.stopped is not None:
            return braked(x, None)
        applied, _ = self.actuate(u)
        x_next = self.advance(t, x, applied, self.step_size, self.substeps)
        if not np.all(np.isfinite(x_next)):
            raise not_finite(t, applied)
        x_next, self.stopped = self.limit_stop(t + self.step_size, x_next)
        return x_next

    def limit_stop(self, t: float, x: np.ndarray) -> Tuple[np.ndarray, Optional[str]]:
        """The state at ``t`` as the robot leaves it, and why it stopped (None: it did not):
        past a joint's position or velocity limit the robot brakes the arm where it stands,
        a position past its limit at the limit (a hard stop), every joint at rest; the run
        ends there, as a real arm's protective stop ends it.  One home for the plant and a
        robot's interface around it."""
        if self.limits is None:
            return x, None
        reason = self.limits.violation(t, x)
        return (x, None) if reason is None else (braked(x, self.limits), reason)

    def advance(self, t: float, x: Sequence[float], torque: Sequence[float], dt: float, substeps: int) -> np.ndarray:
        """``x`` from ``t`` to ``t + dt`` with ``substeps`` RK4 steps under ``torque`` held (as
        given: no effort limit here), the disturbances at every stage, the arm model in
        force at ``t``; one home for a period and for a robot interface's pieces of one."""
        try:
            return self.arm_at(t).step(t, x, torque, dt, substeps, self.disturbance)
        except OverflowError as exc:  # a float power past 1e308 raises instead of giving inf
            raise SimulationDiverged(f"integration failed at t = {t:.3f} s under torque {_fmt(torque)} N m: "
                                     f"{exc}") from exc


#: h / τ up to which classical RK4 is stable on a decay of time constant τ (2.785 exactly),
#: with a margin.
RK4_REAL_LIMIT = 2.5


def stable_substeps(arm: TwoLinkArm, friction: Friction, step_size: float) -> Tuple[int, float]:
    """The fewest RK4 sub-steps per ``step_size`` with ``friction`` explicit in the right-hand
    side, and the friction's steepest time constant τ = 1 / max over q of λ_max(M(q)⁻¹ D), D
    its slope at rest (where the tanh is steepest).  The two-link arm's M depends on q2 alone,
    which a 5° grid covers."""
    slope = np.diag(friction.damping(np.zeros(arm.n_joints)))
    rate = max(float(np.max(np.linalg.eigvals(np.linalg.solve(arm.mass_matrix((0.0, q2)), slope)).real))
               for q2 in np.linspace(-np.pi, np.pi, 73))
    return max(1, math.ceil(step_size * rate / RK4_REAL_LIMIT)), 1.0 / rate if rate > 0.0 else math.inf


def braked(x: Sequence[float], limits: Optional[JointLimits]) -> np.ndarray:
    """The arm held by its brakes: where it stands (inside ``limits``, if given), at rest."""
    out = np.array(x, dtype=float)
    if limits is not None:
        out[0::2] = np.clip(out[0::2], limits.lower, limits.upper)
    out[1::2] = 0.0
    return out


def not_finite(t: float, applied: Sequence[float]) -> SimulationDiverged:
    """The error for a period that ended in a non-finite state."""
    return SimulationDiverged(f"state not finite after t = {t:.3f} s under torque {_fmt(applied)} N m")


def _fmt(values: Sequence[float]) -> str:
    return "[" + ", ".join(f"{v:.3g}" for v in values) + "]"
