"""Physics of the two-link arm, THEORY [P1]-[P5] and the checks of §1."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from afc_ros.core.arm import ArmParams, TwoLinkArm
from afc_ros.core.disturbance import SinusoidalTorque

ARM = TwoLinkArm()
Q2_GRID = np.linspace(-math.pi, math.pi, 361)


def test_mass_matrix_symmetric_positive_definite_for_all_q2():
    dets = []
    for q2 in Q2_GRID:
        m = ARM.mass_matrix((0.3, q2))
        assert np.linalg.eigvals(m).real.min() > 0.0 and np.allclose(m, m.T)
        dets.append(np.linalg.det(m))
    # THEORY §1: det M >= about 3.66 on the paper's arm (the printed eq. 49 goes negative).
    assert min(dets) == pytest.approx(3.66, abs=0.01)


def test_sigma0_is_the_assumption_1_bound():
    # σ0 = min over q2 of λ_min(M⁻¹) ≈ 0.068 (THEORY §1, fix 5).
    assert ARM.min_eig_inverse_mass() == pytest.approx(0.068, abs=5e-4)
    for q2 in Q2_GRID[::10]:
        assert np.linalg.eigvalsh(np.linalg.inv(ARM.mass_matrix((0.0, q2)))).min() >= ARM.min_eig_inverse_mass() - 1e-6


def test_mdot_minus_2c_is_skew_symmetric():
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, 2)
        dq = rng.uniform(-3, 3, 2)
        # Ṁ along the motion by a central difference: M depends on q2 only.
        mdot = (ARM.mass_matrix(q + h * dq) - ARM.mass_matrix(q - h * dq)) / (2 * h)
        n = mdot - 2.0 * ARM.coriolis_matrix(q, dq)
        assert np.abs(n + n.T).max() < 1e-7


def test_forward_dynamics_inverts_the_equation_of_motion():
    rng = np.random.default_rng(2)
    for _ in range(50):
        q, dq, tau = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2), rng.uniform(-50, 50, 2)
        ddq = ARM.forward_dynamics(q, dq, tau)
        lhs = ARM.mass_matrix(q) @ ddq + ARM.coriolis_matrix(q, dq) @ dq
        np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-10)


def test_kinetic_energy_conserved_without_torque():
    x = np.array([0.5, 1.0, 0.25, -2.0])
    e0 = ARM.kinetic_energy(x[0::2], x[1::2])
    for k in range(5000):  # 5 s at the configured 1 ms step and 10 sub-steps
        x = ARM.step(k * 1e-3, x, (0.0, 0.0), 1e-3, 10)
    assert abs(ARM.kinetic_energy(x[0::2], x[1::2]) - e0) / e0 < 1e-9


def test_rk4_at_the_configured_substep_matches_an_adaptive_solver(capsys):
    """Fixed-step RK4 (1 ms, 10 sub-steps, ZOH torque) against DOP853 at rtol = atol = 1e-13."""
    d = SinusoidalTorque((2.0, 1.0), (5.0, 2.5), 2.0)
    u = (3.0, -1.0)

    def rhs(t, x):
        dd = d(t, (x[0], x[2]), (x[1], x[3]))
        a = ARM.forward_dynamics(x[0::2], x[1::2], (u[0] + dd[0], u[1] + dd[1]))
        return [x[1], a[0], x[3], a[1]]

    x0 = np.array([0.5, 0.0, 0.25, 0.0])
    ts = np.arange(5001) * 1e-3
    ref = solve_ivp(rhs, (0.0, 5.0), x0, method="DOP853", rtol=1e-13, atol=1e-13, t_eval=ts).y.T
    deviation = {}
    for substeps in (1, 10):
        x, worst = x0.copy(), 0.0
        for k in range(5000):
            x = ARM.step(k * 1e-3, x, u, 1e-3, substeps, d)
            worst = max(worst, float(np.abs(x - ref[k + 1]).max()))
        deviation[substeps] = worst
    with capsys.disabled():
        print(f"\n  RK4 vs DOP853 over 5 s, max |dx|: 1 sub-step {deviation[1]:.1e}, 10 sub-steps {deviation[10]:.1e}")
    assert deviation[10] < 1e-10
    # One sub-step is measurably worse: the comparison resolves the integrator's own error.
    assert deviation[1] > 10 * deviation[10]


def test_parameters_enter_through_p2():
    heavy = TwoLinkArm(ArmParams(me=6.0))
    assert heavy.mass_matrix((0, 0.4))[1, 1] > ARM.mass_matrix((0, 0.4))[1, 1]
    assert ARM.a2 == pytest.approx(0.23 + 3.0 * 0.75**2)


def test_a_diverging_integration_is_told_from_a_bug_by_what_happened_not_by_a_message():
    """An infinite angle ends the period as SimulationDiverged (the arm's accel gives NaN where
    math.sin(inf) would raise); a ValueError from anything else, even one reading "math
    domain error", is a bug and propagates as one."""
    from afc_ros.core.plant import Plant
    from afc_ros.errors import SimulationDiverged

    plant = Plant(TwoLinkArm(), 0.001, 10)
    with pytest.raises(SimulationDiverged, match="state not finite after t = 0.500 s"):
        plant.step(0.5, (0.0, 0.0, math.inf, 0.0), (0.0, 0.0))

    def broken(t, q, dq):
        raise ValueError("math domain error")

    with pytest.raises(ValueError, match="math domain error"):
        Plant(TwoLinkArm(), 0.001, 10, disturbance=broken).step(0.0, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0))
