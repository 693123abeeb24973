"""Robust adaptive fuzzy MIMO tracking controller, THEORY [C1]-[C16] with the fixes of §6.

Per control tick: fuzzy estimates F̂ = θ_f ξ, Ĝ = θ_g ξ ([F1], §3); the regularised-inverse
certainty-equivalence law u_c, its residual u_0 and the robust term u_r ([C6]-[C11]); then
one forward-Euler step of the adaptive laws ([C12]-[C14]) over the control period, followed
by the δ floor (fix 2) and the projection of Ĝ's rule consequents (fix 3).

The effort of a tick is computed from the parameters *before* that tick's adaptation
(THEORY §5, "discretisation used as the reference").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .fuzzy import FuzzyBasis
from .linalg import min_singular_value, project_sym_part, spd_solve
from .reference import ReferenceSample
from .safety import limit_command, rate_steps
from .tracking import ControlOutput, tracking_errors

_FORMAT_VERSION = 1


@dataclass(frozen=True)
class AfcParams:
    """Design parameters, THEORY §7 defaults; each §6 fix is a named switch or value.

    ``xi_g_bar`` is the m×m bound matrix Ξ̄_g given row-major; ``xi_f_bar`` and ``xi_g_bar``
    may be one value, the same for every entry.
    """

    lam: Sequence[float] = (30.0, 30.0)
    k0: Sequence[float] = (5.0, 5.0)
    eps0: float = 1e-3  # fix 4 (paper: 0.1)
    eta_f: float = 0.5
    eta_g: float = 0.5
    eta_delta: float = 0.001
    xi_f_bar: Sequence[float] = (0.2, 0.2)
    xi_g_bar: Sequence[float] = (0.2, 0.2, 0.2, 0.2)
    sigma0: float = 0.068  # fix 5
    delta0: float = 0.01  # fix 2 (paper: 0)
    delta_min: float = 1e-3  # fix 2
    delta_floor: bool = True  # fix 2 (paper: no floor)
    g0: float = 1.0  # fix 1 (paper: 0)
    g_min: float = 0.05  # fix 3
    projection: bool = True  # fix 3 (paper: none)
    theta_f_max: float = 100.0  # fix 6: ‖θ_f‖ ≤ bound, 0 = none (paper: none); ~0.4 on the paper's runs
    theta_g_max: float = 1000.0  # fix 6: ‖θ_g‖ ≤ bound, 0 = none (paper: none); ~12.5 on the paper's runs
    robust: bool = True  # [C11]: case (a) off, case (b) on
    loop_delay: float = 0.0  # [C15] s from the sample to the torque's action the law allows for; 0 = none (paper)
    delay_margin: float = 0.5  # [C15] the robust term's loop gain times delay, a fraction of π/2 (gain margin 2)
    predict: bool = False  # [C16] the robust term acts on κ predicted over the loop delay; False = none (paper)

    @property
    def n_joints(self) -> int:
        return len(self.lam)

    def __post_init__(self) -> None:
        for name in ("lam", "k0", "xi_f_bar", "xi_g_bar"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        m = len(self.lam)
        for name, size in (("xi_f_bar", m), ("xi_g_bar", m * m)):
            if len(getattr(self, name)) == 1:
                object.__setattr__(self, name, getattr(self, name) * size)
        if m == 0 or len(self.k0) != m or len(self.xi_f_bar) != m or len(self.xi_g_bar) != m * m:
            raise ValueError("lam, k0, xi_f_bar need m entries and xi_g_bar m*m entries")
        if self.delta_floor and self.delta0 < self.delta_min:
            # δ0 = 0 with a floor would make u_r = κΦ/(σ0‖κ‖²): discontinuous at κ = 0, it chatters.
            raise ValueError(f"delta0 ({self.delta0:g}) must be >= delta_min ({self.delta_min:g}) "
                             "with the delta floor on")


def delay_layer(p: AfcParams, b: Sequence[float], g_hat: Sequence[Sequence[float]], delay: float) -> float:
    """[C15] the least δ the loop delay τ (``delay``: robust_delay's) allows: within its layer
    u_r is a feedback on κ of slope at most (3√3/8) ‖b‖ / √(σ0 δ); through G (‖Ĝ‖_F bounds
    σ_max(Ĝ)) and τ that loop is stable while slope ‖G‖ τ < π/2; held at delay_margin c of
    that, δ_τ = (3√3/8 ‖b‖ ‖Ĝ‖_F τ / (c π/2))² / σ0.  δ is projected onto [δ_τ, ∞) each tick
    (a floor that moves, as fix 2's δ_min is a fixed one), and adapts by [C14] from there.  0
    without a delay (the paper's law)."""
    if delay <= 0.0:
        return 0.0
    norm_b = math.sqrt(sum(v * v for v in b))
    norm_g = math.sqrt(sum(v * v for row in g_hat for v in row))
    return (LAYER_SLOPE * norm_b * norm_g * delay / (p.delay_margin * 0.5 * math.pi)) ** 2 / p.sigma0


def robust_delay(p: AfcParams, dt: float) -> float:
    """[C15]'s τ: the whole loop_delay τ_d; with [C16]'s prediction only what it cannot remove,
    min(τ_d, T): the hold of the command being computed (T/2 on average: a prediction cannot
    contain the command it computes) and as much again for the prediction's own error (the
    learned model, the previous command assumed over the horizon).  T/2 alone was measured to
    chatter at 2 ms of latency behind encoder_1khz (doc/decisions/0071-prediction-c16.md)."""
    return min(p.loop_delay, dt) if p.predict else p.loop_delay


def prediction_horizon(p: AfcParams, dt: float) -> float:
    """[C16]'s τ_p: from the sample to the command's action, τ_d less the hold's T/2 (the
    latency and the velocity's lag, over which the previous command acts); 0 = no prediction."""
    return max(p.loop_delay - 0.5 * dt, 0.0) if p.predict else 0.0


LAYER_SLOPE = 3.0 * math.sqrt(3.0) / 8.0  # [C15] max over κ of d/dκ of κ|κ| / (σ0 κ² + δ), times √(σ0 δ)


#: The seed's parameters as printed (THEORY §6): shows why the fixes exist.
PAPER_LITERAL = dict(eps0=0.1, delta0=0.0, delta_floor=False, g0=0.0, projection=False, theta_f_max=0.0,
                     theta_g_max=0.0)


def _bound_norm(block: np.ndarray, limit: float) -> None:
    """Scale ``block`` (in place) back to Frobenius norm ``limit`` if it is larger; 0 = no bound."""
    if limit > 0.0:
        norm = math.sqrt(float(np.vdot(block, block)))
        if norm > limit:
            block *= limit / norm


@dataclass
class AdaptiveState:
    """Everything the controller learns: θ = [θ_f; vec_rowmajor(θ_g)] (rows) × rules, and δ."""

    theta: np.ndarray
    delta: float


class AdaptiveFuzzyController:
    """The paper's controller for an m-joint, relative-degree-2 plant, state x = [q1, q1', …]."""

    def __init__(self, params: AfcParams, basis: FuzzyBasis, dt: float,
                 effort_limit: Optional[Sequence[float]] = None,
                 torque_rate_limit: Optional[Sequence[float]] = None) -> None:
        """``effort_limit``: per joint, |u_j| ≤ limit_j (0 = unlimited); ``torque_rate_limit``:
        per joint, |u_j,k − u_j,k−1| ≤ rate_j dt (N m/s, 0 = none: the robot's [I5], commanded
        within); while any joint is clamped or rate-limited the adaptation is frozen (no
        wind-up; doc/decisions/0010-effort-saturation.md, 0067-torque-rate-limit.md)."""
        m = params.n_joints
        if basis.n_inputs != 2 * m:
            raise ValueError(f"the fuzzy basis needs {2 * m} inputs (the state), has {basis.n_inputs}")
        if not dt > 0.0:
            raise ValueError("dt must be > 0")
        self.basis = basis
        self.dt = float(dt)
        self.n_joints = m
        if effort_limit is not None and len(effort_limit) != m:
            raise ValueError(f"effort_limit needs {m} entries")
        self.effort_limit = None if effort_limit is None else tuple(float(v) for v in effort_limit)
        self.max_change = rate_steps(torque_rate_limit, m, self.dt)
        self.params = params
        self.state = self.initial_state()
        self.last_effort = (0.0,) * m  # the command of the tick before (an interface's rate starts from 0)

    @property
    def params(self) -> AfcParams:
        return self._params

    @params.setter
    def params(self, params: AfcParams) -> None:
        """Swap design parameters (e.g. adaptation gains at run time), keeping what was learned."""
        if params.n_joints != self.n_joints:
            raise ValueError(f"parameters for {params.n_joints} joints, controller has {self.n_joints}")
        m = self.n_joints
        self._params = params
        self._xi_g_bar = [tuple(params.xi_g_bar[i * m : (i + 1) * m]) for i in range(m)]  # Ξ̄_g rows
        self._delay, self._horizon = robust_delay(params, self.dt), prediction_horizon(params, self.dt)

    # ----------------------------------------------------------------- parameters
    def initial_state(self) -> AdaptiveState:
        """θ_f(0) = 0, Ĝ(x, 0) = g0 I (fix 1), δ(0) = δ0 (fix 2)."""
        m, L = self.n_joints, self.basis.n_rules
        theta = np.zeros((m + m * m, L))
        for i in range(m):
            theta[m + i * m + i, :] = self.params.g0
        return AdaptiveState(theta=theta, delta=float(self.params.delta0))

    def reset(self) -> None:
        self.state = self.initial_state()
        self.forget_command()

    def forget_command(self) -> None:
        self.last_effort = (0.0,) * self.n_joints

    def save(self, path: str | Path) -> None:
        """Write the learned parameters (θ, δ) with the shape they belong to, as ``.npz``."""
        np.savez(
            Path(path),
            version=_FORMAT_VERSION,
            theta=self.state.theta,
            delta=self.state.delta,
            n_joints=self.n_joints,
            n_rules=self.basis.n_rules,
        )

    def load(self, path: str | Path) -> None:
        """Restore parameters saved by :meth:`save`; refuses a file of another shape."""
        with np.load(Path(path)) as f:
            if int(f["version"]) != _FORMAT_VERSION:
                raise ValueError(f"{path}: unsupported parameter file version {int(f['version'])}")
            if int(f["n_joints"]) != self.n_joints or int(f["n_rules"]) != self.basis.n_rules:
                raise ValueError(
                    f"{path}: parameters for {int(f['n_joints'])} joints × {int(f['n_rules'])} rules, "
                    f"controller has {self.n_joints} × {self.basis.n_rules}"
                )
            theta, delta = np.ascontiguousarray(f["theta"], dtype=float), float(f["delta"])
        if theta.shape != self.state.theta.shape:
            raise ValueError(f"{path}: θ has shape {theta.shape}, expected {self.state.theta.shape}")
        if not (np.all(np.isfinite(theta)) and np.isfinite(delta)):
            raise ValueError(f"{path}: parameters are not finite")
        self.state = AdaptiveState(theta=theta, delta=delta)

    def estimates(self, x: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """F̂(x) = θ_f ξ (m) and Ĝ(x) = θ_g ξ (m×m) as arrays ([F1], THEORY §3), for analysis."""
        m = self.n_joints
        est = self.state.theta @ self.basis(x)
        return est[:m], est[m:].reshape(m, m)

    def parameter_norms(self) -> tuple[float, float]:
        """Frobenius norms ‖θ_f‖, ‖θ_g‖ (boundedness over long runs, THEORY §7 metrics)."""
        m = self.n_joints
        th = self.state.theta
        f, g = th[:m].ravel(), th[m:].ravel()
        return math.sqrt(float(f @ f)), math.sqrt(float(g @ g))

    # ------------------------------------------------------------------ the law
    def update(self, t: float, x: Sequence[float], ref: ReferenceSample, record: bool = True) -> ControlOutput:
        """Effort u for this tick ([C6]-[C11]), then adapt θ, δ over one period ([C12]-[C14]).
        ``record``: return every internal; else only ``saturated`` (the norms and σ_min(Ĝ),
        for analysis only, are then not computed)."""
        p = self.params
        m = self.n_joints
        x = tuple(float(v) for v in x)
        _, _, kappa, chi = tracking_errors(x, ref, p.lam)  # [C1]-[C3]
        xi = self.basis(x)  # [F1]
        est = (self.state.theta @ xi).tolist()
        f_hat, g_hat = est[:m], [est[m + i * m : m + (i + 1) * m] for i in range(m)]  # §3
        w = [c - f + k * kk for c, f, k, kk in zip(chi, f_hat, p.k0, kappa)]  # [C6]
        ggt = [[sum(a * b for a, b in zip(gi, gj)) for gj in g_hat] for gi in g_hat]
        for i in range(m):
            ggt[i][i] += p.eps0
        y = spd_solve(ggt, w)  # y = R w, R = (ε0 I + Ĝ Ĝᵀ)⁻¹  [C6]
        u_c = tuple(sum(g_hat[i][j] * y[i] for i in range(m)) for j in range(m))  # [C7] Ĝᵀ R w
        u_0 = tuple(p.eps0 * v for v in y)  # [C8]
        b = [
            xf + sum(xg * abs(uc) for xg, uc in zip(row, u_c)) + abs(u0)
            for xf, row, u0 in zip(p.xi_f_bar, self._xi_g_bar, u_0)
        ]
        # [C16] the robust term acts on κ at the command's action: κ̂ = κ + τ_p (χ − F̂ − Ĝ u_k−1)
        # (κ' = χ − q'', q'' = F + G u predicted by the learned model under the last command)
        kappa_hat = kappa
        if self._horizon > 0.0:
            kappa_hat = tuple(k + self._horizon * (c - f - sum(g * u for g, u in zip(row, self.last_effort)))
                              for k, c, f, row in zip(kappa, chi, f_hat, g_hat))
        phi = sum(abs(k) * bi for k, bi in zip(kappa_hat, b))  # [C9]
        delta = self.state.delta
        if self._delay > 0.0:  # [C15]: δ projected onto [δ_τ, ∞); without a delay δ is the paper's, even < 0
            delta = max(delta, delay_layer(p, b, g_hat, self._delay))
        den = p.sigma0 * sum(k * k for k in kappa_hat) + delta
        # [C10]; u_r = 0 when Φ = 0 (κ = 0) whatever δ is, so δ = 0 (paper-literal) gives 0, not 0/0.
        gain = phi / den if (p.robust and phi != 0.0) else 0.0
        u_r = tuple(k * gain for k in kappa_hat)
        u, saturated = limit_command(tuple(a + r for a, r in zip(u_c, u_r)), self.last_effort, self.max_change,
                                     self.effort_limit)  # [C11], within the rate and effort limits
        self.last_effort = u
        if record:
            theta_f_norm, theta_g_norm = self.parameter_norms()  # of the θ that produced u

        if not saturated:  # conditional integration: no adaptation on a torque the arm did not get
            self._adapt(kappa, u_c, xi, gain, delta)

        if not record:
            return ControlOutput(u, {"saturated": float(saturated)})
        internals = {
            "kappa": kappa,
            "u_c": u_c,
            "u_0": u_0,
            "u_r": u_r,
            "delta": delta,
            "phi": phi,
            "theta_f_norm": theta_f_norm,
            "theta_g_norm": theta_g_norm,
            "min_sigma_g_hat": min_singular_value(g_hat),
            "saturated": float(saturated),
        }
        return ControlOutput(u, internals)

    def _adapt(self, kappa: Sequence[float], u_c: Sequence[float], xi: np.ndarray, gain: float,
               delta: float) -> None:
        """One forward-Euler step of [C12]-[C14] over dt, then the norm bounds (fix 6), the δ
        floor and the projection (fixes 2, 3)."""
        p, m = self.params, self.n_joints
        # [C12], [C13]: θ_fi' = −η_f ξ κ_i,  θ_gij' = −η_g ξ κ_i u_cj.
        step_f, step_g = -self.dt * p.eta_f, -self.dt * p.eta_g
        coeff = [step_f * k for k in kappa] + [step_g * k * uc for k in kappa for uc in u_c]
        self.state.theta += np.multiply.outer(coeff, xi)
        # fix 6: projection onto norm balls (a parameter update that leaves the ball is scaled
        # back to its surface; invisible inside the ball).  ‖θ_f‖ ≤ theta_f_max then holds;
        # θ_g is in its ball here, and the projection of fix 3 after it may take it out again,
        # but only to ‖θ_g‖² ≤ theta_g_max² + m L g_min² (doc/theory.md, fix 6).
        _bound_norm(self.state.theta[:m], p.theta_f_max)
        _bound_norm(self.state.theta[m:], p.theta_g_max)
        if gain != 0.0:
            # [C14] δ' = −η0 Φ / (σ0‖κ‖² + δ), frozen at the floor δ_min (fix 2).
            delta_next = delta - self.dt * p.eta_delta * gain
            if p.delta_floor:
                delta_next = max(delta_next, p.delta_min)
            self.state.delta = delta_next
        if p.projection:
            project_sym_part(self.state.theta[m:], m, p.g_min)  # fix 3
