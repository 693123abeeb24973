"""Planar two-link arm without gravity, THEORY [P1]-[P5].

The arm is the plant of the paper's example (Slotine & Li's two-link arm with an end
effector lumped into link 2).  Everything the 1 kHz loop touches is written in scalar
closed form: for a 2x2 system, explicit formulas are several times faster than numpy's
general solvers, and the integrator is called 10 times per control period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

#: A torque disturbance d(t, q, dq) -> (d1, d2) added to the applied torque, [P1].
TorqueDisturbance = Callable[[float, Tuple[float, float], Tuple[float, float]], Tuple[float, float]]


@dataclass(frozen=True)
class ArmParams:
    """Physical parameters of the arm (THEORY §1, the paper's values as defaults).

    Link 1 has mass ``m1``, length ``l1``, centre of mass at ``lc1`` and inertia ``i1``;
    link 2 with the end effector has mass ``me``, centre of mass at ``lce`` at angle ``de``
    from the link axis, and inertia ``ie``.
    """

    m1: float = 2.0
    me: float = 3.0
    l1: float = 1.2
    lc1: float = 0.8
    lce: float = 0.75
    i1: float = 0.11
    ie: float = 0.23
    de: float = math.pi / 6.0


class TwoLinkArm:
    """Dynamics ``M(q) q'' + C(q, q') q' = u + d`` of the two-link arm, [P1].

    The state is ``x = [q1, q1', q2, q2']`` (THEORY §1 ordering, also used by the
    fuzzy approximator's input vector).
    """

    n_joints = 2
    home = (0.0, 0.0)  # the pose pd's gains are matched at (THEORY §2: q2 = 0)

    def __init__(self, params: ArmParams | None = None) -> None:
        self.params = params or ArmParams()
        p = self.params
        # [P2] lumped inertia coefficients.
        self.a1 = p.i1 + p.m1 * p.lc1**2 + p.ie + p.me * p.lce**2 + p.me * p.l1**2
        self.a2 = p.ie + p.me * p.lce**2
        self.a3 = p.me * p.l1 * p.lce * math.cos(p.de)
        self.a4 = p.me * p.l1 * p.lce * math.sin(p.de)
        self._accel = _accel_function(self.a1, self.a2, self.a3, self.a4)

    # ------------------------------------------------------------------ matrices
    def mass_matrix(self, q: Sequence[float]) -> np.ndarray:
        """Inertia matrix M(q), [P3] (the seed's eq. 49 is wrong; see doc/theory.md)."""
        c, s = math.cos(q[1]), math.sin(q[1])
        m12 = self.a2 + self.a3 * c + self.a4 * s
        m11 = self.a1 + 2.0 * (self.a3 * c + self.a4 * s)
        return np.array([[m11, m12], [m12, self.a2]])

    def coriolis_matrix(self, q: Sequence[float], dq: Sequence[float]) -> np.ndarray:
        """Coriolis/centripetal matrix C(q, q'), [P4]."""
        h = self.a3 * math.sin(q[1]) - self.a4 * math.cos(q[1])
        return np.array([[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])

    def inverse_dynamics(self, q: Sequence[float], dq: Sequence[float], ddq: Sequence[float]) -> np.ndarray:
        """The torque that gives ``ddq``: ``M(q) q'' + C(q, q') q'``, [P1] (no gravity)."""
        return self.mass_matrix(q) @ np.asarray(ddq, dtype=float) + self.coriolis_matrix(q, dq) @ np.asarray(
            dq, dtype=float)

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """g(q) of [P1]: none, the paper's arm moves in a horizontal plane."""
        return np.zeros(2)

    def kinetic_energy(self, q: Sequence[float], dq: Sequence[float]) -> float:
        """``½ q'ᵀ M q'``, conserved when u = d = 0 (THEORY §1 check)."""
        dq_arr = np.asarray(dq, dtype=float)
        return 0.5 * float(dq_arr @ self.mass_matrix(q) @ dq_arr)

    def forward_dynamics(self, q: Sequence[float], dq: Sequence[float], tau: Sequence[float]) -> np.ndarray:
        """Joint accelerations ``q'' = M⁻¹ (tau − C q')``, [P5] (tau includes any disturbance)."""
        return np.array(self._accel(float(q[1]), float(dq[0]), float(dq[1]), float(tau[0]), float(tau[1])))

    # --------------------------------------------------------------- integration
    def step(
        self,
        t: float,
        x: Sequence[float],
        u: Sequence[float],
        dt: float,
        substeps: int,
        disturbance: Optional[TorqueDisturbance] = None,
    ) -> np.ndarray:
        """Advance ``x`` from ``t`` to ``t + dt`` with ``substeps`` classical RK4 steps.

        ``u`` is held constant over the whole interval (zero-order hold of the control
        period); the disturbance is evaluated at every RK4 stage time, so a smooth d(t)
        is integrated to fourth order.
        """
        q1, dq1, q2, dq2 = (float(v) for v in x)
        u1, u2 = float(u[0]), float(u[1])
        h = dt / substeps
        hh = 0.5 * h
        h6 = h / 6.0
        acc = self._accel
        if disturbance is None:
            for _ in range(substeps):
                k1a, k1b = acc(q2, dq1, dq2, u1, u2)
                v1, v2 = dq1 + hh * k1a, dq2 + hh * k1b
                k2a, k2b = acc(q2 + hh * dq2, v1, v2, u1, u2)
                w1, w2 = dq1 + hh * k2a, dq2 + hh * k2b
                k3a, k3b = acc(q2 + hh * v2, w1, w2, u1, u2)
                o1, o2 = dq1 + h * k3a, dq2 + h * k3b
                k4a, k4b = acc(q2 + h * w2, o1, o2, u1, u2)
                q1 += h6 * (dq1 + 2.0 * (v1 + w1) + o1)
                q2 += h6 * (dq2 + 2.0 * (v2 + w2) + o2)
                dq1 += h6 * (k1a + 2.0 * (k2a + k3a) + k4a)
                dq2 += h6 * (k1b + 2.0 * (k2b + k3b) + k4b)
            return np.array((q1, dq1, q2, dq2))
        d = disturbance
        for i in range(substeps):
            ts = t + i * h
            d1, d2 = d(ts, (q1, q2), (dq1, dq2))
            k1a, k1b = acc(q2, dq1, dq2, u1 + d1, u2 + d2)
            x1, x2, v1, v2 = q1 + hh * dq1, q2 + hh * dq2, dq1 + hh * k1a, dq2 + hh * k1b
            d1, d2 = d(ts + hh, (x1, x2), (v1, v2))
            k2a, k2b = acc(x2, v1, v2, u1 + d1, u2 + d2)
            y1, y2, w1, w2 = q1 + hh * v1, q2 + hh * v2, dq1 + hh * k2a, dq2 + hh * k2b
            d1, d2 = d(ts + hh, (y1, y2), (w1, w2))
            k3a, k3b = acc(y2, w1, w2, u1 + d1, u2 + d2)
            z1, z2, o1, o2 = q1 + h * w1, q2 + h * w2, dq1 + h * k3a, dq2 + h * k3b
            d1, d2 = d(ts + h, (z1, z2), (o1, o2))
            k4a, k4b = acc(z2, o1, o2, u1 + d1, u2 + d2)
            q1 += h6 * (dq1 + 2.0 * (v1 + w1) + o1)
            q2 += h6 * (dq2 + 2.0 * (v2 + w2) + o2)
            dq1 += h6 * (k1a + 2.0 * (k2a + k3a) + k4a)
            dq2 += h6 * (k1b + 2.0 * (k2b + k3b) + k4b)
        return np.array((q1, dq1, q2, dq2))

    def to_urdf(self) -> str:
        """The arm as a URDF (config/urdf/paper_two_link.urdf holds the default one, with the
        reasons): what plant_node publishes as /robot_description, so that a viewer draws the
        paper's arm and a URDF plant can be checked against this one.  Both joints turn about
        z; link 2's centre of mass lies at lce from joint 2 at the angle −de from its axis,
        which gives [P2]'s a3 cos q2 + a4 sin q2 cross term.  Limits are wide: the paper's arm
        has none.  Each link is drawn as a box through its centre of mass (link 1 from joint 1
        to joint 2, link 2 a rod of 2 lce), which a viewer shows; the dynamics ignore it."""
        p = self.params
        link = ('  <link name="link{i}">\n    <inertial>\n      <origin xyz="{x} {y} 0"/>\n'
                '      <mass value="{m}"/>\n'
                '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="{izz}"/>\n    </inertial>\n'
                '    <visual>\n      <origin xyz="{vx} {vy} 0" rpy="0 0 {yaw}"/>\n'
                '      <geometry><box size="{length} 0.06 0.06"/></geometry>\n    </visual>\n  </link>\n')
        joint = ('  <joint name="joint{i}" type="revolute">\n    <parent link="{parent}"/>\n'
                 '    <child link="link{i}"/>\n{origin}    <axis xyz="0 0 1"/>\n'
                 '    <limit lower="-100" upper="100" effort="1000000" velocity="1000"/>\n  </joint>\n')
        return ('<?xml version="1.0"?>\n<robot name="paper_two_link">\n  <link name="base_link"/>\n'
                + link.format(i=1, x=_num(p.lc1), y=0, m=_num(p.m1), izz=_num(p.i1), yaw=0, length=_num(p.l1),
                              vx=_num(p.l1 / 2.0), vy=0)
                + link.format(i=2, x=_num(p.lce * math.cos(p.de)), y=_num(-p.lce * math.sin(p.de)), m=_num(p.me),
                              izz=_num(p.ie), yaw=_num(-p.de), length=_num(2.0 * p.lce),
                              vx=_num(p.lce * math.cos(p.de)), vy=_num(-p.lce * math.sin(p.de)))
                + joint.format(i=1, parent="base_link", origin="")
                + joint.format(i=2, parent="link1", origin=f'    <origin xyz="{_num(p.l1)} 0 0"/>\n')
                + "</robot>\n")

    def min_eig_inverse_mass(self, samples: int = 721) -> float:
        """σ0 of THEORY §1: min over q2 of λ_min(M⁻¹) = 1 / max over q2 of λ_max(M)."""
        q2 = np.linspace(-math.pi, math.pi, samples)
        return float(1.0 / max(np.linalg.eigvalsh(self.mass_matrix((0.0, v))).max() for v in q2))


def _num(v: float) -> str:
    """A number as XML text, every digit kept (repr of the float, whatever its numpy type)."""
    return repr(float(v))


def _accel_function(a1: float, a2: float, a3: float, a4: float) -> Callable[..., Tuple[float, float]]:
    """[P3]-[P5] in closed form, ``(q2, q1', q2', tau1, tau2) -> (q1'', q2'')``.

    A closure over the [P2] coefficients: the integrator calls it 40 times per control
    period, and local constants avoid the attribute look-ups of a method.
    """
    sin, cos = math.sin, math.cos

    def accel(q2: float, dq1: float, dq2: float, t1: float, t2: float) -> Tuple[float, float]:
        if q2 - q2 != 0.0:  # q2 = ±inf or NaN (a diverging integration): NaN on, where math.sin(inf) raises
            return math.nan, math.nan
        s, c = sin(q2), cos(q2)
        p = a3 * c + a4 * s
        h = a3 * s - a4 * c  # [P4]
        m11 = a1 + 2.0 * p  # [P3]
        m12 = a2 + p
        r1 = t1 + h * dq2 * (2.0 * dq1 + dq2)  # tau − C q'
        r2 = t2 - h * dq1 * dq1
        det = m11 * a2 - m12 * m12
        return (a2 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det  # M⁻¹ (tau − C q'), Cramer

    return accel
