"""An arm from its URDF: THEORY [P1] for any number of joints, by Pinocchio.

``M(q) q'' + C(q, q') q' + g(q) = u + d`` with M, C and g those of the URDF's kinematic tree;
Pinocchio's articulated-body algorithm (ABA) gives q'' without forming M⁻¹.  The state and
the integration follow the closed-form arm (core/arm.py): ``x = [q1, q1', q2, q2', …]``,
classical RK4 over a control period with the torque held and the disturbance evaluated at
every stage time, so both arms integrate the same way and agree where they describe the same
arm (config/urdf/paper_two_link.urdf, test/unit/test_urdf_model.py).

Only revolute and prismatic joints (the held ones too): a continuous joint is two coordinates (cos, sin) in
Pinocchio, which the one-angle state of the controller does not have.  No rclpy import.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Mapping, Optional, Sequence, Tuple

import numpy as np
import pinocchio as pin

from ..errors import UrdfError
from .arm import TorqueDisturbance

#: Standard gravity along −z, the URDF convention for a robot standing on its base.
GRAVITY = (0.0, 0.0, -9.81)


class UrdfArm:
    """The dynamics of a URDF's movable joints (each of one coordinate), by Pinocchio.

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
        wrong = [(name, j.shortname()) for name, j in zip(full.names[1:], full.joints[1:]) if j.nq != 1 or j.nv != 1]
        if wrong:
            listed = ", ".join(f"{name}: {kind}" for name, kind in wrong)
            raise UrdfError(f"{source}: joints with other than one coordinate ({listed}); make them revolute or "
                            "prismatic (a continuous joint is two coordinates)")
        held = dict(held or {})
        movable = tuple(full.names[1:])
        unknown = [name for name in held if name not in movable]
        if unknown:
            raise UrdfError(f"{source}: no movable joint {', '.join(unknown)} to hold; its movable joints are "
                            f"{', '.join(movable)}")
        if held:
            q_ref = pin.neutral(full)
            for name, position in held.items():
                q_ref[full.joints[full.getJointId(name)].idx_q] = position
            full = pin.buildReducedModel(full, [full.getJointId(name) for name in held], q_ref)
        self.model = full
        if self.model.nv == 0:
            raise UrdfError(f"{source}: no movable joint" + (" that is not held" if held else ""))
        self.model.gravity.linear[:] = np.asarray(gravity, dtype=float)
        self.data = self.model.createData()
        self.source, self.held = source, held
        self.joint_names: Tuple[str, ...] = tuple(self.model.names[1:])
        self.n_joints = self.model.nv

    # ------------------------------------------------------------------ what the URDF declares
    @property
    def effort_limit(self) -> Tuple[float, ...]:
        """The URDF's ``<limit effort>`` per joint [N m or N]."""
        return tuple(float(v) for v in self.model.effortLimit)

    @property
    def position_limits(self) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
        """The URDF's ``<limit lower upper>`` per joint."""
        return (tuple(float(v) for v in self.model.lowerPositionLimit),
                tuple(float(v) for v in self.model.upperPositionLimit))

    @property
    def home(self) -> Tuple[float, ...]:
        """The middle of each joint's position limits: where pd's gains are matched."""
        low, high = self.position_limits
        return tuple(0.5 * (a + b) for a, b in zip(low, high))

    @property
    def velocity_limit(self) -> Tuple[float, ...]:
        """The URDF's ``<limit velocity>`` per joint."""
        return tuple(float(v) for v in self.model.velocityLimit)

    @property
    def joint_friction(self) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
        """The URDF's ``<dynamics damping friction>`` per joint: (viscous, Coulomb); the plant
        applies them as a Friction disturbance (Pinocchio's ABA leaves them out)."""
        return tuple(float(v) for v in self.model.damping), tuple(float(v) for v in self.model.friction)

    # ------------------------------------------------------------------ variants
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
        m = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(m) + np.triu(m, 1).T

    def coriolis_matrix(self, q: Sequence[float], dq: Sequence[float]) -> np.ndarray:
        """C(q, q') of [P1] generalised, the Christoffel form (Ṁ − 2C skew-symmetric, the
        property the per-joint law's stability argument uses, doc/theory.md §8)."""
        return pin.computeCoriolisMatrix(self.model, self.data, np.asarray(q, dtype=float),
                                         np.asarray(dq, dtype=float)).copy()

    def inverse_dynamics(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> np.ndarray:
        """The torque that gives ``ddq``: ``M q'' + C q' + g``, [P1] generalised (RNEA)."""
        return pin.rnea(self.model, self.data, np.asarray(q, dtype=float), np.asarray(dq, dtype=float),
                        np.asarray(ddq, dtype=float)).copy()

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """g(q), the torque that holds the arm still at ``q``."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, dtype=float)).copy()

    def forward_dynamics(self, q: Sequence[float], dq: Sequence[float], tau: Sequence[float]) -> np.ndarray:
        """q'' = M⁻¹ (tau − C q' − g), [P5] generalised (ABA; tau includes any disturbance)."""
        return pin.aba(self.model, self.data, np.asarray(q, dtype=float), np.asarray(dq, dtype=float),
                       np.asarray(tau, dtype=float)).copy()

    def step(self, t: float, x: Sequence[float], u: Sequence[float], dt: float, substeps: int,
             disturbance: Optional[TorqueDisturbance] = None) -> np.ndarray:
        """Advance ``x`` from ``t`` to ``t + dt`` with ``substeps`` classical RK4 steps, ``u``
        held, the disturbance at every stage time (as TwoLinkArm.step)."""
        x = np.asarray(x, dtype=float)
        q, v = x[0::2].copy(), x[1::2].copy()
        u = np.asarray(u, dtype=float)
        h = dt / substeps

        def accel(ts: float, qs: np.ndarray, vs: np.ndarray) -> np.ndarray:
            tau = u if disturbance is None else u + np.asarray(disturbance(ts, tuple(qs), tuple(vs)))
            return self.forward_dynamics(qs, vs, tau)

        for i in range(substeps):
            ts = t + i * h
            a1 = accel(ts, q, v)
            q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
            a2 = accel(ts + 0.5 * h, q2, v2)
            q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = accel(ts + 0.5 * h, q3, v3)
            q4, v4 = q + h * v3, v + h * a3
            a4 = accel(ts + h, q4, v4)
            q = q + h / 6.0 * (v + 2.0 * (v2 + v3) + v4)
            v = v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
        out = np.empty_like(x)
        out[0::2], out[1::2] = q, v
        return out


def read_urdf(path: str | Path) -> str:
    """The text of a URDF file; UrdfError naming the file if it cannot be read."""
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise UrdfError(f"{path}: cannot read: {exc.strerror}") from None
