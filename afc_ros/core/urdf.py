"""An arm from its URDF: THEORY [P1] for any number of joints, by Pinocchio.

``M(q) q'' + C(q, q') q' + g(q) = u + d`` with M, C and g those of the URDF's kinematic tree;
Pinocchio's articulated-body algorithm (ABA) gives q'' without forming M⁻¹.  The state and
the integration follow the closed-form arm (core/arm.py): ``x = [q1, q1', q2, q2', …]``,
classical RK4 over a control period with the torque held and the disturbance evaluated at
every stage time, so both arms integrate the same way and agree where they describe the same
arm (config/urdf/paper_two_link.urdf, test/test_urdf.py).

Only revolute and prismatic joints: a continuous joint is two coordinates (cos, sin) in
Pinocchio, which the one-angle state of the controller does not have.  No rclpy import.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Sequence, Tuple

import numpy as np
import pinocchio as pin

from .arm import TorqueDisturbance

#: Standard gravity along −z, the URDF convention for a robot standing on its base.
GRAVITY = (0.0, 0.0, -9.81)


class UrdfError(ValueError):
    """A URDF this plant cannot use; the message says which part and why."""


class UrdfArm:
    """The dynamics of a URDF's joints (all of them one degree of freedom), by Pinocchio."""

    def __init__(self, urdf: str, gravity: Sequence[float] = GRAVITY, source: str = "robot_description") -> None:
        """``urdf``: the description's XML text (the ``robot_description`` a ROS node gets);
        ``source`` names it in errors."""
        try:
            self.model = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as exc:
            raise UrdfError(f"{source}: not a URDF Pinocchio reads: {exc}") from None
        wrong = [(name, j.shortname()) for name, j in zip(self.model.names[1:], self.model.joints[1:])
                 if j.nq != 1 or j.nv != 1]
        if wrong:
            listed = ", ".join(f"{name}: {kind}" for name, kind in wrong)
            raise UrdfError(f"{source}: joints with other than one coordinate ({listed}); make them revolute or "
                            "prismatic (a continuous joint is two coordinates)")
        if self.model.nv == 0:
            raise UrdfError(f"{source}: no movable joint")
        self.model.gravity.linear[:] = np.asarray(gravity, dtype=float)
        self.data = self.model.createData()
        self.joint_names: Tuple[str, ...] = tuple(self.model.names[1:])
        self.n_joints = self.model.nv

    @classmethod
    def from_file(cls, path: str | Path, gravity: Sequence[float] = GRAVITY) -> "UrdfArm":
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise UrdfError(f"{path}: cannot read: {exc.strerror}") from None
        return cls(text, gravity, str(path))

    def mass_matrix(self, q: Sequence[float]) -> np.ndarray:
        """M(q), [P3] generalised (CRBA; Pinocchio fills the upper triangle)."""
        m = pin.crba(self.model, self.data, np.asarray(q, dtype=float))
        return np.triu(m) + np.triu(m, 1).T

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
