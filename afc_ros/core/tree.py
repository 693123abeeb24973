"""A URDF arm's kinematic tree, taken once from Pinocchio's model, for the compiled dynamics
(afc_ros.core.kernels.tree): the same M(q), inverse and forward dynamics as UrdfArm's
Pinocchio calls ([P1], [P3], [P5] generalised), without a Python call per algorithm.

Pinocchio stays the parser and the reference: fixed joints are merged into their parent's
body by its URDF parser, held joints locked by its reduced model, a payload added to a body's
inertia (UrdfArm.with_payload); the tree is whatever model results.  Revolute, continuous
(its angle, [P7]) and prismatic joints, any axis.  The kernels compile (or load from the
cache) with all the others in afc_ros.core.compiled.ready, which calls ``warm_up``.  No rclpy
import.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pinocchio as pin

from .kernels import tree as kernel


class KinematicTree:
    """The arrays of kernels/tree.py for ``model`` (a Pinocchio model whose joints each have
    one velocity), with the work arrays its calls need."""

    def __init__(self, model: pin.Model) -> None:
        joints = model.joints[1:]
        n = len(joints)
        if any(j.nv != 1 for j in joints):
            raise ValueError("the compiled dynamics take joints of one velocity each")
        self.n_joints = n
        self.parent = np.array([model.parents[j] - 1 for j in range(1, n + 1)], dtype=np.int64)
        self.kind = np.empty(n, dtype=np.int64)
        self.axes = np.empty((n, 3))
        neutral = pin.neutral(model)
        for i, joint in enumerate(joints):
            data = joint.createData()
            joint.calc(data, neutral)
            s = np.asarray(data.S).ravel()  # (linear; angular) motion subspace in the joint's frame
            revolute = bool(np.any(s[3:]))
            self.kind[i] = kernel.REVOLUTE if revolute else kernel.PRISMATIC
            self.axes[i] = s[3:] if revolute else s[:3]
        self.frames = np.array([np.concatenate([model.jointPlacements[j].rotation.ravel(),
                                                model.jointPlacements[j].translation])
                                for j in range(1, n + 1)])
        self.inertia = np.array([model.inertias[j].matrix() for j in range(1, n + 1)])
        self.gravity = np.array(model.gravity.linear, dtype=float)
        # scratch of the kernels (KinematicTree's calls, and the URDF plant kernel's)
        self.work = np.zeros((n, 6, kernel.WORK))
        self.composite = np.zeros((n, 6, 6))
        self.square = np.zeros((3, n, n))

    def inverse_dynamics(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> np.ndarray:
        """M q'' + C q' + g (RNEA)."""
        tau = np.empty(self.n_joints)
        kernel.rnea(self.parent, self.kind, self.frames, self.axes, self.inertia, self.gravity, _vector(q),
                    _vector(dq), _vector(ddq), self.work, tau)
        return tau

    def reference_dynamics(self, q: Sequence[float], dq: Sequence[float], dq_r: Sequence[float],
                           ddq_r: Sequence[float]) -> np.ndarray:
        """M q_r'' + C(q, q') q_r' + g, C the factorisation with Ṁ − 2C skew ([R2]'s model
        terms; rnea_reference)."""
        tau = np.empty(self.n_joints)
        kernel.rnea_reference(self.parent, self.kind, self.frames, self.axes, self.inertia, self.gravity, _vector(q),
                              _vector(dq), _vector(dq_r), _vector(ddq_r), self.work, tau)
        return tau

    def gravity_torque(self, q: Sequence[float]) -> np.ndarray:
        """g(q): RNEA at rest."""
        zero = np.zeros(self.n_joints)
        return self.inverse_dynamics(q, zero, zero)

    def mass_matrix(self, q: Sequence[float]) -> np.ndarray:
        """M(q) (CRBA), both triangles."""
        mass = np.empty((self.n_joints, self.n_joints))
        kernel.crba(self.parent, self.kind, self.frames, self.axes, self.inertia, _vector(q), self.work,
                    self.composite, mass)
        return mass

    def forward_dynamics(self, q: Sequence[float], dq: Sequence[float], tau: Sequence[float]) -> np.ndarray:
        """q'' = M⁻¹ (tau − C q' − g) (CRBA, RNEA, Cholesky); ValueError if M is not positive
        definite (a body without mass on a joint's axis)."""
        ddq = np.empty(self.n_joints)
        if not kernel.forward_dynamics(self.parent, self.kind, self.frames, self.axes, self.inertia, self.gravity,
                                       _vector(q), _vector(dq), _vector(tau), self.work, self.composite,
                                       self.square, ddq):
            raise ValueError("the mass matrix is not positive definite")
        return ddq


def tiny() -> KinematicTree:
    """A tree of a revolute and a prismatic joint, for the kernels' warm-up (compiled.ready)."""
    tree = KinematicTree.__new__(KinematicTree)
    tree.n_joints = 2
    tree.parent = np.array([-1, 0], dtype=np.int64)
    tree.kind = np.array([kernel.REVOLUTE, kernel.PRISMATIC], dtype=np.int64)
    tree.axes = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    tree.frames = np.tile(np.concatenate([np.eye(3).ravel(), np.zeros(3)]), (2, 1))
    tree.inertia, tree.gravity = np.tile(np.eye(6), (2, 1, 1)), np.array([0.0, 0.0, -9.81])
    tree.work, tree.composite = np.zeros((2, 6, kernel.WORK)), np.zeros((2, 6, 6))
    tree.square = np.zeros((3, 2, 2))
    return tree


def warm_up() -> None:
    """One call of each tree kernel with the argument types KinematicTree passes."""
    tree = tiny()
    tree.forward_dynamics(np.zeros(2), np.zeros(2), np.zeros(2))  # crba and rnea inside
    tree.mass_matrix(np.zeros(2))
    tree.inverse_dynamics(np.zeros(2), np.zeros(2), np.zeros(2))
    tree.reference_dynamics(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))


def _vector(values: Sequence[float]) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64)
