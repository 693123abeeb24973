"""An arm from its URDF: THEORY [P1] for any number of joints, by Pinocchio.

``M(q) q'' + C(q, q') q' + g(q) = u + d`` with M, C and g those of the URDF's kinematic tree;
Pinocchio's articulated-body algorithm (ABA) gives q'' without forming M⁻¹.  The state and
the integration follow the closed-form arm (core/arm.py): ``x = [q1, q1', q2, q2', …]``,
classical RK4 over a control period with the torque held and the disturbance evaluated at
every stage time, so both arms integrate the same way and agree where they describe the same
arm (config/urdf/paper_two_link.urdf, test/unit/test_urdf_model.py).  The joints' friction
(the URDF's ``<dynamics damping friction>`` and any configured) is the one part a URDF can make
stiff: it is integrated implicitly around the RK4 step, [P6].

Revolute, prismatic and continuous joints (the held ones too).  A continuous joint's state is
its unwrapped angle, as its encoder counts it; Pinocchio's configuration holds its (cos, sin),
[P7].  No rclpy import.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Mapping, Optional, Sequence, Tuple

import numpy as np
import pinocchio as pin

from ..errors import UrdfError
from .arm import TorqueDisturbance
from .disturbance import Friction
from .safety import JointLimits

#: Standard gravity along −z, the URDF convention for a robot standing on its base.
GRAVITY = (0.0, 0.0, -9.81)


class UrdfArm:
    """The dynamics of a URDF's movable joints (each of one velocity), by Pinocchio.

    ``held`` names joints of the URDF that do not move: each is locked at its given position
    (Pinocchio's reduced model), the way a Panda's fingers stay closed while its seven arm
    joints are controlled.  The others, in the URDF's order, are the arm's joints.
    """

    def __init__(self, urdf: str, gravity: Sequence[float] = GRAVITY, source: str = "robot_description",
                 held: Optional[Mapping[str, float]] = None) -> None:
        """``urdf``: the description's XML text (the ``robot_description`` a ROS node gets);
        ``source`` names it in errors."""
        try:
            full = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as exc:
            raise UrdfError(f"{source}: not a URDF Pinocchio reads: {exc}") from None
        wrong = [(name, j.shortname()) for name, j in zip(full.names[1:], full.joints[1:])
                 if j.nv != 1 or j.nq not in (1, 2)]
        if wrong:
            listed = ", ".join(f"{name}: {kind}" for name, kind in wrong)
            raise UrdfError(f"{source}: joints of more than one degree of freedom ({listed}); the arm's joints are "
                            "revolute, continuous or prismatic (fix the base of a floating or planar robot)")
        held = dict(held or {})
        movable = tuple(full.names[1:])
        unknown = [name for name in held if name not in movable]
        if unknown:
            raise UrdfError(f"{source}: no movable joint {', '.join(unknown)} to hold; its movable joints are "
                            f"{', '.join(movable)}")
        if held:
            q_ref = pin.neutral(full)
            for name, position in held.items():
                j = full.joints[full.getJointId(name)]
                q_ref[j.idx_q:j.idx_q + j.nq] = joint_coordinates(j.nq, position)
            full = pin.buildReducedModel(full, [full.getJointId(name) for name in held], q_ref)
        self.model = full
        if self.model.nv == 0:
            raise UrdfError(f"{source}: no movable joint" + (" that is not held" if held else ""))
        self.model.gravity.linear[:] = np.asarray(gravity, dtype=float)
        self.data = self.model.createData()
        self.source, self.held = source, held
        self.joint_names: Tuple[str, ...] = tuple(self.model.names[1:])
        self.n_joints = self.model.nv
        joints = self.model.joints[1:]
        self.continuous: Tuple[str, ...] = tuple(n for n, j in zip(self.joint_names, joints) if j.nq == 2)
        # [P7] where each joint's angle goes in Pinocchio's configuration
        self._plain = (np.array([j.idx_v for j in joints if j.nq == 1], dtype=int),
                       np.array([j.idx_q for j in joints if j.nq == 1], dtype=int))
        self._unbounded = (np.array([j.idx_v for j in joints if j.nq == 2], dtype=int),
                           np.array([j.idx_q for j in joints if j.nq == 2], dtype=int))
        self.friction: Tuple[Friction, ...] = ()

    # ------------------------------------------------------------------ what the URDF declares
    @property
    def effort_limit(self) -> Tuple[float, ...]:
        """The URDF's ``<limit effort>`` per joint [N m or N]."""
        return tuple(float(v) for v in self.model.effortLimit)

    @property
    def position_limits(self) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
        """The URDF's ``<limit lower upper>`` per joint; ∓inf for a continuous joint."""
        low, high = np.full(self.n_joints, -np.inf), np.full(self.n_joints, np.inf)
        v, q = self._plain
        low[v], high[v] = self.model.lowerPositionLimit[q], self.model.upperPositionLimit[q]
        return tuple(float(a) for a in low), tuple(float(b) for b in high)

    @property
    def home(self) -> Tuple[float, ...]:
        """The middle of each joint's position limits (0 for a continuous joint): where pd's
        gains are matched."""
        low, high = self.position_limits
        return tuple(0.5 * (a + b) if np.isfinite(a + b) else 0.0 for a, b in zip(low, high))

    @property
    def velocity_limit(self) -> Tuple[float, ...]:
        """The URDF's ``<limit velocity>`` per joint."""
        return tuple(float(v) for v in self.model.velocityLimit)

    @property
    def tip_frame(self) -> str:
        """The arm's tip: the last frame of a link (a tool or flange, merged into the last
        joint's body by Pinocchio's parser) that the last movable joint carries."""
        last = self.model.njoints - 1
        tips = [f.name for f in self.model.frames if f.parentJoint == last and f.type == pin.FrameType.BODY]
        if not tips:
            raise UrdfError(f"{self.source}: no link on the last joint {self.joint_names[-1]!r} to call its tip; "
                            "name the frame")
        return tips[-1]

    @property
    def joint_limits(self) -> JointLimits:
        """The position and velocity limits a real arm stops at (core.safety.JointLimits): the
        URDF's ``<limit>``; none for a continuous joint's position, a velocity of 0 or a range
        that is empty (lower ≥ upper: a URDF that gives no limit)."""
        low, high = (np.asarray(v) for v in self.position_limits)
        none = ~(low < high)
        low, high = np.where(none, -np.inf, low), np.where(none, np.inf, high)
        velocity = np.asarray(self.velocity_limit)
        velocity = np.where(velocity > 0.0, velocity, np.inf)
        return JointLimits(self.joint_names, tuple(float(v) for v in low), tuple(float(v) for v in high),
                           tuple(float(v) for v in velocity))

    @property
    def joint_friction(self) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
        """The URDF's ``<dynamics damping friction>`` per joint: (viscous, Coulomb), which
        Pinocchio's ABA leaves out; the plant's arm integrates them (``with_friction``, [P6])."""
        return tuple(float(v) for v in self.model.damping), tuple(float(v) for v in self.model.friction)

    def configuration(self, q: Sequence[float]) -> np.ndarray:
        """Pinocchio's configuration for the joint positions ``q`` (one per joint), [P7]: the
        positions themselves, but (cos q_j, sin q_j) for a continuous joint j."""
        if not len(self.continuous):
            return np.asarray(q, dtype=float)
        q = np.asarray(q, dtype=float)
        out = np.empty(self.model.nq)
        v, i = self._plain
        out[i] = q[v]
        v, i = self._unbounded
        out[i], out[i + 1] = np.cos(q[v]), np.sin(q[v])
        return out

    # ------------------------------------------------------------------ variants
    def with_friction(self, friction: Sequence[Friction]) -> "UrdfArm":
        """The arm whose joints have the friction models ``friction`` (summed): the URDF's own
        and any configured, integrated implicitly by ``step`` ([P6])."""
        rubbing = copy.copy(self)
        rubbing.friction = tuple(friction)
        return rubbing

    def with_payload(self, frame: str, mass: float, inertia: float) -> "UrdfArm":
        """The arm holding a payload: a body of ``mass`` [kg] with ``inertia`` [kg m²] about
        each axis through its centre, fixed at the origin of ``frame`` (a URDF link or joint
        frame).  Its inertia joins the body the frame is attached to."""
        if not self.model.existFrame(frame):
            raise UrdfError(f"{self.source}: no frame {frame!r} to carry the payload (its links: "
                            + ", ".join(f.name for f in self.model.frames if f.type == pin.FrameType.BODY) + ")")
        loaded = copy.copy(self)
        loaded.model = self.model.copy()
        f = loaded.model.frames[loaded.model.getFrameId(frame)]
        body = pin.Inertia(float(mass), np.zeros(3), float(inertia) * np.eye(3))
        loaded.model.inertias[f.parentJoint] = loaded.model.inertias[f.parentJoint] + f.placement.act(body)
        loaded.data = loaded.model.createData()
        return loaded

    def scaled(self, mass_scale: float) -> "UrdfArm":
        """The same arm with every link's mass and inertia times ``mass_scale``: a model with a
        declared mass error, for the model-based laws."""
        scaled = copy.copy(self)
        scaled.model = self.model.copy()
        for j in range(1, scaled.model.njoints):
            i = scaled.model.inertias[j]
            scaled.model.inertias[j] = pin.Inertia(i.mass * mass_scale, i.lever.copy(), i.inertia * mass_scale)
        scaled.data = scaled.model.createData()
        return scaled

    # ------------------------------------------------------------------ dynamics
    @classmethod
    def from_file(cls, path: str | Path, gravity: Sequence[float] = GRAVITY,
                  held: Optional[Mapping[str, float]] = None) -> "UrdfArm":
        return cls(read_urdf(path), gravity, str(path), held)

    def mass_matrix(self, q: Sequence[float]) -> np.ndarray:
        """M(q), [P3] generalised (CRBA; Pinocchio fills the upper triangle)."""
        m = pin.crba(self.model, self.data, self.configuration(q))
        return np.triu(m) + np.triu(m, 1).T

    def coriolis_matrix(self, q: Sequence[float], dq: Sequence[float]) -> np.ndarray:
        """C(q, q') of [P1] generalised, the Christoffel form (Ṁ − 2C skew-symmetric, the
        property the per-joint law's stability argument uses, doc/theory.md §8)."""
        return pin.computeCoriolisMatrix(self.model, self.data, self.configuration(q),
                                         np.asarray(dq, dtype=float)).copy()

    def inverse_dynamics(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> np.ndarray:
        """The torque that gives ``ddq``: ``M q'' + C q' + g``, [P1] generalised (RNEA)."""
        return pin.rnea(self.model, self.data, self.configuration(q), np.asarray(dq, dtype=float),
                        np.asarray(ddq, dtype=float)).copy()

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """g(q), the torque that holds the arm still at ``q``."""
        return pin.computeGeneralizedGravity(self.model, self.data, self.configuration(q)).copy()

    def forward_dynamics(self, q: Sequence[float], dq: Sequence[float], tau: Sequence[float]) -> np.ndarray:
        """q'' = M⁻¹ (tau − C q' − g), [P5] generalised (ABA; tau includes any disturbance)."""
        return pin.aba(self.model, self.data, self.configuration(q), np.asarray(dq, dtype=float),
                       np.asarray(tau, dtype=float)).copy()

    def step(self, t: float, x: Sequence[float], u: Sequence[float], dt: float, substeps: int,
             disturbance: Optional[TorqueDisturbance] = None) -> np.ndarray:
        """Advance ``x`` from ``t`` to ``t + dt`` with ``substeps`` classical RK4 steps, ``u``
        held, the disturbance at every stage time (as TwoLinkArm.step).  With joint friction,
        each RK4 step (of everything but u and the friction) sits between two half steps of u
        and the friction, implicit in the friction ([P6])."""
        x = np.asarray(x, dtype=float)
        q, v = x[0::2].copy(), x[1::2].copy()
        u = np.asarray(u, dtype=float)
        h = dt / substeps
        rubs = bool(self.friction)
        driven = np.zeros_like(u) if rubs else u  # with friction, u is in the half steps [P6]

        def accel(ts: float, qs: np.ndarray, vs: np.ndarray) -> np.ndarray:
            tau = driven if disturbance is None else driven + np.asarray(disturbance(ts, tuple(qs), tuple(vs)))
            return self.forward_dynamics(qs, vs, tau)

        for i in range(substeps):
            ts = t + i * h
            if rubs:
                v = self.friction_step(q, v, u, 0.5 * h)
            a1 = accel(ts, q, v)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = accel(ts + 0.5 * h, q2, v2)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = accel(ts + 0.5 * h, q3, v3)
            q4, v4 = q + h * v3, v + h * a3
            a4 = accel(ts + h, q4, v4)
            q = q + h / 6.0 * (v + 2.0 * (v2 + v3) + v4)
            v = v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
            if rubs:
                v = self.friction_step(q, v, u, 0.5 * h)
        out = np.empty_like(x)
        out[0::2], out[1::2] = q, v
        return out

    def friction_step(self, q: np.ndarray, v: np.ndarray, u: np.ndarray, tau: float) -> np.ndarray:
        """The velocities after ``tau`` s of the torque ``u`` and the joints' friction alone, by
        backward Euler, [P6]: w minimises ½ (w − v)ᵀ M(q) (w − v) + tau (Σ Φ(w) − uᵀw), a
        strictly convex function, by Newton's method, ``(M + tau D(w)) δ = tau (u + d(w)) −
        M (w − v)``, halving a step that does not decrease it.  Stable for any friction and
        step: a stiff joint comes to rest rather than overshooting, and a joint whose torque
        Coulomb friction outweighs stays at the creep of the smoothed model (u + d(w) = 0), not
        kicked by a sub-step's worth of torque and stopped again."""
        mass = self.mass_matrix(q)
        friction = self.friction

        def objective(w: np.ndarray) -> float:
            d = w - v
            return 0.5 * float(d @ mass @ d) + tau * (sum(f.dissipation(w) for f in friction) - float(u @ w))

        w = v.copy()
        value = objective(w) if not all(f.linear for f in friction) else 0.0
        for _ in range(NEWTON_ITERATIONS):
            gradient = mass @ (w - v) - tau * (u + sum(f.torque(w) for f in friction))
            system = mass.copy()
            system[np.diag_indices_from(system)] += tau * sum(f.damping(w) for f in friction)
            try:
                step = np.linalg.solve(system, -gradient)
            except np.linalg.LinAlgError:  # a body without inertia on a joint's axis: Plant.step reports it
                return np.full_like(v, np.nan)
            if all(f.linear for f in friction):
                return w + step  # a linear equation: solved
            if float(np.max(np.abs(step))) <= NEWTON_TOLERANCE * (1.0 + float(np.max(np.abs(w)))):
                return w + step  # converged: the full Newton step is below the tolerance
            length, slope = 1.0, float(gradient @ step)
            while True:
                trial = w + length * step
                trial_value = objective(trial)
                if trial_value <= value + 1e-4 * length * slope or length < 1e-6:
                    break
                length *= 0.5
            w, value = trial, trial_value
        return w


#: Newton's iterations of the friction step [P6], at most, and the change in q' [rad/s,
#: relative] below which it has converged.
NEWTON_ITERATIONS = 50
NEWTON_TOLERANCE = 1e-12


def joint_coordinates(nq: int, position: float) -> Tuple[float, ...]:
    """A joint's Pinocchio coordinates at ``position``: itself, or (cos, sin) for a continuous
    joint ([P7])."""
    return (position,) if nq == 1 else (float(np.cos(position)), float(np.sin(position)))


def read_urdf(path: str | Path) -> str:
    """The text of a URDF file; UrdfError naming the file if it cannot be read."""
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise UrdfError(f"{path}: cannot read: {exc.strerror}") from None
