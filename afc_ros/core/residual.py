"""The adaptive fuzzy law with a rule base linear in the number of joints, THEORY §8 [R1]-[R7].

The paper's full grid has 3^(2m) rules over the whole state: 81 at two joints, 531 441 at six.
This structure keeps what the arm's URDF knows and learns what it does not: a nominal model
(M0, C0, g0, from the URDF with its declared error) gives the Slotine-Li torque [R2], and per
joint one fuzzy system on that joint's own (q_i, q_i') learns the rest of the torque joint i
needs [R3] (model error, payload, friction, disturbance); a smooth robust term with an adaptive
gain per joint covers what the per-joint systems cannot represent, the coupling included [R4].
With N sets per input it has m N² rules: 54 at six joints with the paper's three sets.

Per joint i, the inputs are normalised, z_i = ((q_i − c_i) / s_i, q_i' / v_i), so the same
memberships (the paper's centres and width) fit a shoulder and a wrist; c_i, s_i, v_i default to
the middle and half the span of the URDF's position limits and to its velocity limit.  Rates and
bounds scale with the joint's nominal inertia at the home pose (the middle of the limits), so
one setting fits a 3 kg m² shoulder and a 0.01 kg m² wrist.  No rclpy import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np

from .disturbance import Friction
from .fuzzy import FuzzyBasis
from .reference import ReferenceSample
from .safety import limit_command, rate_steps
from .tracking import ControlOutput, tracking_errors

#: Polycarpou & Ioannou's constant: |x| − x tanh(x / φ) ≤ 0.2785 φ for every x (THEORY §8).
TANH_BOUND = 0.2785


@dataclass(frozen=True)
class ResidualParams:
    """The per-joint structure's design parameters (controller_node's residual.*).

    Per-joint arrays are one entry per joint; 0 in ``position_span`` or ``velocity_span``
    takes the URDF's limits (the arm's ``position_limits`` / ``velocity_limit``; a continuous
    joint, which has none, one turn: ±π about 0)."""

    eta: float = 50.0  # [R5] rate of θ_i, per unit of the joint's nominal inertia [1/s²]
    eta_rho: float = 1.0  # [R6] rate of ρ_i, per unit of nominal inertia [1/s]
    rho0: float = 0.0  # ρ_i(0) per unit of nominal inertia [rad/s²]
    boundary: float = 0.05  # φ of the robust term's tanh [rad/s]
    position_center: Sequence[float] = (0.0, 0.0)  # c_i where position_span_i > 0 [rad]
    position_span: Sequence[float] = (0.0, 0.0)  # s_i, 0 = half the URDF's range, centred [rad]
    velocity_span: Sequence[float] = (0.0, 0.0)  # v_i, 0 = the URDF's velocity limit [rad/s]
    payload_rating: float = 0.0  # [R9] the load the arm is rated for [kg]: in the design inertia, 0 = none
    payload_frame: str = ""  # [R9] where the rated load sits; "" = the arm's tip (UrdfArm.tip_frame)

    def __post_init__(self) -> None:
        for name in ("position_center", "position_span", "velocity_span"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))


def design_inertia(model: Any, home: np.ndarray, params: ResidualParams) -> np.ndarray:
    """[R9] each joint's design inertia: M0_ii at the home pose with the load the arm is rated
    for held at ``payload_frame`` (a point mass), so that the gain, the rates and the delay
    layer, all per unit of it, cover a load that dominates a light joint (a UR10's first wrist
    joint holding its 10 kg: 21 times its own inertia).  Without a rating, the nominal model's
    own."""
    if params.payload_rating <= 0.0:
        return np.diag(model.mass_matrix(home)).copy()
    loaded = model.with_payload(params.payload_frame or model.tip_frame, params.payload_rating, 0.0)
    return np.diag(loaded.mass_matrix(home)).copy()


class ResidualFuzzyController:
    """[R1]-[R7] for an m-joint arm with a nominal model (mass_matrix, coriolis_matrix, gravity,
    position_limits, velocity_limit, effort_limit: a UrdfArm, its masses scaled or not)."""

    def __init__(self, model: Any, lam: Sequence[float], k0: Sequence[float], params: ResidualParams,
                 centers: Sequence[float], width: float, dt: float,
                 effort_limit: Optional[Sequence[float]] = None, loop_delay: float = 0.0,
                 delay_margin: float = 0.5, torque_rate_limit: Optional[Sequence[float]] = None) -> None:
        """``loop_delay``, ``delay_margin``: [R8], afc's [C15] values (afc.loop_delay, afc.delay_margin);
        ``torque_rate_limit``: commanded within it, no adaptation on a limited command (as the full-grid law)."""
        m = model.n_joints
        self.model, self.n_joints, self.dt, self.params = model, m, float(dt), params
        self.effort_limit = None if effort_limit is None else tuple(float(v) for v in effort_limit)
        self._lam, self._k0 = np.asarray(lam, dtype=float), np.asarray(k0, dtype=float)
        low, high = (np.asarray(v, dtype=float) for v in model.position_limits)
        bounded = np.isfinite(low) & np.isfinite(high)  # a continuous joint's are not: one turn about 0
        low_b, high_b = np.where(bounded, low, -math.pi), np.where(bounded, high, math.pi)
        span = np.asarray(params.position_span)
        self.center = np.where(span > 0.0, params.position_center, 0.5 * (low_b + high_b))
        self.span = np.where(span > 0.0, span, 0.5 * (high_b - low_b))
        self.velocity_span = np.where(np.asarray(params.velocity_span) > 0.0, params.velocity_span,
                                      model.velocity_limit)
        home = np.clip(self.center, low, high)
        self.inertia = design_inertia(model, home, params)  # [R9] M0_ii at the home pose, the rated load held
        viscous, coulomb = model.joint_friction  # [R2] the URDF's <dynamics>: part of the nominal model
        self.friction = Friction(viscous, coulomb) if any(viscous) or any(coulomb) else None
        self.gain = self._k0 * self.inertia  # [R2] K = diag(k0_i M0_ii(home))
        self.bound = np.asarray(model.effort_limit, dtype=float)  # [R7] |θ_il|, ρ_i within the effort limit
        self.delay = loop_delay / (delay_margin * 0.5 * math.pi)  # [R8] τ_d / (c π/2); 0: the boundary as given
        self.basis = FuzzyBasis.uniform(2, centers, width)  # the same two-input rule base for every joint
        self.max_change = rate_steps(torque_rate_limit, m, self.dt)
        self.state = self.initial_state()
        self.last_effort = (0.0,) * m

    def initial_state(self) -> np.ndarray:
        """Row i: joint i's consequents θ_i (N² of them), then ρ_i; θ(0) = 0, ρ(0) = rho0 M0_ii."""
        state = np.zeros((self.n_joints, self.basis.n_rules + 1))
        state[:, -1] = self.params.rho0 * self.inertia
        return state

    def reset(self) -> None:
        self.state = self.initial_state()
        self.forget_command()

    def forget_command(self) -> None:
        self.last_effort = (0.0,) * self.n_joints

    def memberships(self, x: Sequence[float]) -> np.ndarray:
        """ξ_i(z_i) of every joint, one row each ([F1] on the two inputs of [R3])."""
        x = np.asarray(x, dtype=float)
        z_q = (x[0::2] - self.center) / self.span
        z_v = x[1::2] / self.velocity_span
        return np.array([self.basis((a, b)) for a, b in zip(z_q, z_v)])

    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        """u = u_model + K κ + ŵ + u_r ([R1]-[R4]), then θ and ρ over one period ([R5]-[R7])."""
        x = np.asarray(x, dtype=float)
        q, dq = x[0::2], x[1::2]
        e, _, kappa, chi = (np.asarray(v) for v in tracking_errors(x, ref, self._lam))  # [C1]-[C3]
        dq_r = np.asarray(ref.dq) + self._lam * e  # [R1] q_r' = q_d' + Λ e; q_r'' = χ
        u_model = self.model.mass_matrix(q) @ chi + self.model.coriolis_matrix(q, dq) @ dq_r + self.model.gravity(q)
        if self.friction is not None:  # [R2] the model's friction at q_r': −d_f(q_r')
            u_model = u_model - self.friction.torque(dq_r)
        xi = self.memberships(x)
        theta, rho = self.state[:, :-1], self.state[:, -1]
        w_hat = np.einsum("il,il->i", theta, xi)  # [R3]
        squash = np.tanh(kappa / self.boundary(rho))
        u_r = rho * squash  # [R4]
        u, saturated = limit_command(tuple((u_model + self.gain * kappa + w_hat + u_r).tolist()), self.last_effort,
                                     self.max_change, self.effort_limit)
        self.last_effort = u
        internals = {"saturated": float(saturated)}
        if record:  # of the θ, ρ that produced u
            internals = {
                "kappa": tuple(kappa.tolist()), "u_model": tuple(u_model.tolist()), "u_w": tuple(w_hat.tolist()),
                "u_r": tuple(u_r.tolist()), "rho": tuple(rho.tolist()),
                "theta_w_norm": math.sqrt(float(np.vdot(theta, theta))), **internals}
        if not saturated:  # no adaptation on a torque the arm did not get, as the full-grid law
            self._adapt(kappa, xi, squash)
        return ControlOutput(u, internals)

    def boundary(self, rho: np.ndarray) -> np.ndarray:
        """[R8] φ_i = max(φ, ρ_i τ_d / (c π/2 · M0_ii)): the slope ρ_i/φ_i of u_r,i through the
        joint's 1/M0_ii times the loop delay held at c of the stability limit π/2 (as [C15])."""
        return np.maximum(self.params.boundary, rho * self.delay / self.inertia)

    def _adapt(self, kappa: np.ndarray, xi: np.ndarray, squash: np.ndarray) -> None:
        """One forward-Euler step of [R5], [R6], then the projection [R7]."""
        p = self.params
        theta, rho = self.state[:, :-1], self.state[:, -1]
        theta += (self.dt * p.eta * self.inertia * kappa)[:, None] * xi  # [R5] θ_i' = η M0_ii κ_i ξ_i
        rho += self.dt * p.eta_rho * self.inertia * kappa * squash  # [R6] ρ_i' = η_ρ M0_ii κ_i tanh(κ_i/φ) ≥ 0
        np.clip(theta, -self.bound[:, None], self.bound[:, None], out=theta)  # [R7]
        np.clip(rho, 0.0, self.bound, out=rho)
