"""The adaptive law [C1]-[C14] and the fixes of THEORY §6."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, run_offline
from afc_ros.core import linalg
from afc_ros.core.controller import AdaptiveFuzzyController, AfcParams
from afc_ros.core.fuzzy import FuzzyBasis
from afc_ros.core.reference import ReferenceSample, SinusoidReference
from afc_ros.core.tracking import tracking_errors

DT = 1e-3


def paper_controller(**overrides) -> AdaptiveFuzzyController:
    return AdaptiveFuzzyController(AfcParams(**overrides), FuzzyBasis.uniform(4, [-1.25, 0.0, 1.25], 0.5), DT)


def random_ref(rng, m=2) -> ReferenceSample:
    return ReferenceSample(*(tuple(rng.uniform(-1, 1, m)) for _ in range(3)))


def sym_min_eig(theta_g: np.ndarray, m: int) -> np.ndarray:
    t = theta_g.reshape(m, m, -1).transpose(2, 0, 1)
    return np.linalg.eigvalsh(0.5 * (t + t.transpose(0, 2, 1)))[:, 0]


def test_initial_parameters_implement_fixes_1_and_2():
    c = paper_controller()
    f_hat, g_hat = c.estimates(np.array([0.3, -0.2, 0.9, 0.1]))
    np.testing.assert_allclose(f_hat, 0.0)
    np.testing.assert_allclose(g_hat, np.eye(2), atol=1e-15)  # Ĝ(x, 0) = g0 I
    assert c.state.delta == 0.01


def test_regularised_inverse_identity():
    """[C7], [C8]: Ĝ u_c = w − u_0 with w = χ − F̂ + K0 κ, for arbitrary learned parameters."""
    rng = np.random.default_rng(3)
    c = paper_controller()
    for _ in range(20):
        c.state.theta = rng.normal(0.0, 1.0, c.state.theta.shape)
        x, ref = rng.uniform(-1.5, 1.5, 4), random_ref(rng)
        f_hat, g_hat = c.estimates(x)
        _, _, kappa, chi = tracking_errors(tuple(x), ref, c.params.lam)
        w = np.array(chi) - f_hat + np.array(c.params.k0) * np.array(kappa)
        out = c.update(0.0, x, ref)
        np.testing.assert_allclose(g_hat @ np.array(out.internals["u_c"]), w - np.array(out.internals["u_0"]),
                                   rtol=1e-9, atol=1e-9 * np.abs(w).max())
        # and u_c = Ĝᵀ (ε0 I + Ĝ Ĝᵀ)⁻¹ w, [C7]
        u_c = g_hat.T @ np.linalg.solve(c.params.eps0 * np.eye(2) + g_hat @ g_hat.T, w)
        np.testing.assert_allclose(out.internals["u_c"], u_c, rtol=1e-9, atol=1e-12)


def reference_clip(theta_g: np.ndarray, m: int, g_min: float) -> np.ndarray:
    """Textbook form of fix 3, for comparison: eigh of every sym part, clip, add the skew part back."""
    t = theta_g.reshape(m, m, -1).transpose(2, 0, 1).copy()
    s = 0.5 * (t + t.transpose(0, 2, 1))
    lam, v = np.linalg.eigh(s)
    s_clip = v @ (np.maximum(lam, g_min)[:, :, None] * v.transpose(0, 2, 1))
    return (s_clip + (t - s)).transpose(1, 2, 0).reshape(m * m, -1)


@pytest.mark.parametrize("m", [2, 3])
def test_projection_matches_the_eigenvalue_clip_and_keeps_compliant_rules(m):
    rng = np.random.default_rng(m)
    theta_g = rng.normal(0.2, 0.3, (m * m, 81))
    before = theta_g.copy()
    compliant = sym_min_eig(before, m) >= 0.05
    assert 0 < compliant.sum() < 81  # the draw exercises both branches
    changed = linalg.project_sym_part(theta_g, m, 0.05)
    assert changed == int((~compliant).sum())
    np.testing.assert_allclose(theta_g, reference_clip(before, m, 0.05), rtol=1e-12, atol=1e-13)
    np.testing.assert_array_equal(theta_g[:, compliant], before[:, compliant])
    assert sym_min_eig(theta_g, m).min() >= 0.05 - 1e-12
    # The antisymmetric part of every rule is untouched.
    t0, t1 = before.reshape(m, m, -1), theta_g.reshape(m, m, -1)
    np.testing.assert_allclose(t1 - t1.transpose(1, 0, 2), t0 - t0.transpose(1, 0, 2), atol=1e-13)


def test_projection_holds_under_adversarial_adaptation():
    """Huge errors and gains drive θ_g hard; after every tick sym(Ĝ(x)) ≥ g_min I for any x."""
    rng = np.random.default_rng(4)
    c = paper_controller(eta_g=200.0, g_min=0.05)
    probe = rng.uniform(-3, 3, (50, 4))
    for _ in range(300):
        c.update(0.0, rng.uniform(-3, 3, 4), ReferenceSample(*(tuple(rng.uniform(-5, 5, 2)) for _ in range(3))))
        assert sym_min_eig(c.state.theta[2:], 2).min() >= 0.05 - 1e-12
    for x in probe:
        _, g_hat = c.estimates(x)
        assert np.linalg.eigvalsh(0.5 * (g_hat + g_hat.T)).min() >= 0.05 - 1e-12
        assert np.linalg.svd(g_hat, compute_uv=False).min() >= 0.05 - 1e-12


def test_without_projection_the_same_adaptation_breaks_the_bound():
    """Control for the test above: the adversarial drive does violate the bound when unprojected."""
    rng = np.random.default_rng(4)
    c = paper_controller(eta_g=200.0, projection=False)
    for _ in range(300):
        c.update(0.0, rng.uniform(-3, 3, 4), ReferenceSample(*(tuple(rng.uniform(-5, 5, 2)) for _ in range(3))))
    assert sym_min_eig(c.state.theta[2:], 2).min() < 0.0


@pytest.mark.parametrize("delta", [1e-3, 0.0])
def test_robust_term_is_zero_on_the_reference(delta):
    c = paper_controller(delta0=delta, delta_floor=delta > 0.0)  # δ = 0 is the paper-literal setting
    ref = SinusoidReference((1.0, 1.0), (1.0, 1.0), (0.0, 0.0), (0.0, 0.0)).sample(0.7)
    x = np.array([ref.q[0], ref.dq[0], ref.q[1], ref.dq[1]])
    out = c.update(0.7, x, ref)
    assert out.internals["kappa"] == (0.0, 0.0)
    assert out.internals["u_r"] == (0.0, 0.0)
    assert np.all(np.isfinite(out.effort))


def test_robust_term_vanishes_quadratically_near_the_reference_with_delta_at_its_floor():
    """u_r = κΦ/(σ0‖κ‖² + δ) ≈ κ |κ|ᵀb / δ_min: finite, non-zero, and shrinking as ‖κ‖² → 0."""
    c = paper_controller(delta0=1e-3)
    ref = ReferenceSample((0.2, 0.1), (0.0, 0.0), (0.0, 0.0))
    norms = []
    for eps in (1e-4, 1e-7, 1e-10):  # κ ≈ 30 eps, so σ0‖κ‖² ≪ δ_min
        c.reset()
        x = np.array([0.2 - eps, 0.0, 0.1 + eps, 0.0])
        u_r = np.array(c.update(0.0, x, ref).internals["u_r"])
        assert np.all(np.isfinite(u_r)) and np.linalg.norm(u_r) > 0.0
        norms.append(np.linalg.norm(u_r))
    assert norms[0] / norms[1] == pytest.approx(1e6, rel=0.05)  # b itself grows ~3 % with |u_c| ∝ κ
    assert norms[1] / norms[2] == pytest.approx(1e6, rel=0.01)


def test_robust_term_and_delta_law_follow_c9_c10_c14():
    """b, Φ, u_r and the δ step against the formulas, with asymmetric bounds Ξ̄_g and ξ̄_f."""
    rng = np.random.default_rng(8)
    xi_f, xi_g = (0.1, 0.3), (0.2, 0.5, 0.05, 0.4)
    c = paper_controller(xi_f_bar=xi_f, xi_g_bar=xi_g, eta_delta=0.01, delta0=0.02)
    c.state.theta = rng.normal(0.0, 0.5, c.state.theta.shape)
    x, ref = rng.uniform(-1, 1, 4), random_ref(rng)
    out = c.update(0.0, x, ref)
    k, u_c, u_0 = (np.array(out.internals[n]) for n in ("kappa", "u_c", "u_0"))
    b = np.array(xi_f) + np.array(xi_g).reshape(2, 2) @ np.abs(u_c) + np.abs(u_0)  # [C9]
    phi = np.abs(k) @ b
    den = 0.068 * k @ k + 0.02
    assert out.internals["phi"] == pytest.approx(phi, rel=1e-12)
    np.testing.assert_allclose(out.internals["u_r"], k * phi / den, rtol=1e-12)  # [C10]
    np.testing.assert_allclose(out.effort, u_c + k * phi / den, rtol=1e-12)  # [C11]
    assert c.state.delta == pytest.approx(0.02 - DT * 0.01 * phi / den, rel=1e-12)  # [C14]


def test_delta_below_its_floor_is_refused():
    with pytest.raises(ValueError, match="delta0"):
        AfcParams(delta0=0.0)
    assert AfcParams(delta0=0.0, delta_floor=False).delta0 == 0.0  # the paper-literal setting


def test_delta_floor_holds():
    c = paper_controller(eta_delta=10.0)  # fast δ decay
    rng = np.random.default_rng(5)
    for _ in range(200):
        c.update(0.0, rng.uniform(-1, 1, 4), random_ref(rng))
        assert c.state.delta >= 1e-3
    assert c.state.delta == 1e-3
    literal = paper_controller(eta_delta=10.0, delta_floor=False)
    for _ in range(200):
        literal.update(0.0, rng.uniform(-1, 1, 4), random_ref(rng))
    assert literal.state.delta < 0.0  # fix 2 is what keeps δ positive


def test_adaptation_signs_are_the_stable_ones(paper):
    """[C12]-[C14] as printed; flipping the signs of the adaptive laws must track worse."""
    good = run_offline(paper["a"], "afc", 10.0)
    config = paper["a"].controller
    # out of range
    flipped = build_controller(dataclasses.replace(config, afc=dataclasses.replace(config.afc, eta_f=-0.5, eta_g=-0.5)))
    from afc_ros.core.simulate import simulate
    from afc_ros.configuration.build import build_plant
    bad = simulate(build_plant(paper["a"].plant), flipped, paper["a"].reference.shape, paper["a"].plant.x0, 10.0, 1e-3)
    e_good = np.abs(good.qd - good.q)[good.t >= 5.0].max()
    e_bad = np.abs(bad.qd - bad.q)[bad.t >= 5.0].max() if not bad.diverged else np.inf
    assert bad.diverged or e_bad > 5 * e_good


def test_save_load_reset(tmp_path):
    rng = np.random.default_rng(6)
    c = paper_controller()
    for _ in range(50):
        c.update(0.0, rng.uniform(-1, 1, 4), random_ref(rng))
    path = tmp_path / "learned.npz"
    c.save(path)
    other = paper_controller()
    other.load(path)
    x, ref = rng.uniform(-1, 1, 4), random_ref(rng)
    assert other.update(0.0, x, ref).effort == c.update(0.0, x, ref).effort
    c.reset()
    np.testing.assert_array_equal(c.state.theta, paper_controller().state.theta)
    small = AdaptiveFuzzyController(AfcParams(), FuzzyBasis.uniform(4, [-1.0, 1.0], 0.5), DT)
    with pytest.raises(ValueError, match="81 rules"):
        small.load(path)
    np.savez(tmp_path / "bad.npz", version=1, theta=np.zeros((6, 80)), delta=0.01, n_joints=2, n_rules=81)
    with pytest.raises(ValueError, match="shape"):
        paper_controller().load(tmp_path / "bad.npz")


@pytest.mark.parametrize("g", [[[1.0, 1e-9], [0.0, 1e-9]], [[1e4, 0.0], [0.0, 1e-5]], [[0.3, -0.2], [0.5, 0.1]],
                               [[0.0, 0.0], [0.0, 0.0]]])
def test_min_singular_value_is_accurate_for_ill_conditioned_matrices(g):
    expected = np.linalg.svd(np.array(g), compute_uv=False).min()
    assert linalg.min_singular_value(g) == pytest.approx(expected, rel=1e-9, abs=1e-300)


def _three_joint_rms(eta: float) -> np.ndarray:
    """RMS error over the last 2 s of 10 s on q'' = 3 sin 2q + 4 + G u (G coupled, unknown)."""
    m = 3
    params = AfcParams(lam=(10.0,) * m, k0=(5.0,) * m, xi_f_bar=(0.2,) * m, xi_g_bar=(0.2,) * (m * m),
                       robust=False, sigma0=0.5, eta_f=eta, eta_g=eta)
    c = AdaptiveFuzzyController(params, FuzzyBasis.uniform(2 * m, [-1.0, 1.0], 0.8), DT)
    assert c.state.theta.shape == (m + m * m, 2 ** (2 * m))
    ref = SinusoidReference((0.5,) * m, (1.0, 1.5, 2.0), (0.0,) * m, (0.0,) * m)
    g = np.array([[0.8, 0.2, 0.0], [0.1, 1.5, 0.1], [0.0, 0.2, 0.6]])
    x = np.zeros(2 * m)
    errors = []
    for k in range(10000):
        r = ref.sample(k * DT)
        u = np.array(c.update(k * DT, x, r).effort)
        assert np.all(np.isfinite(u))
        x[1::2] += DT * (3.0 * np.sin(2.0 * x[0::2]) + 4.0 + g @ u)
        x[0::2] += DT * x[1::2]
        errors.append(np.array(r.q) - x[0::2])
    return np.sqrt(np.mean(np.square(errors[-2000:]), axis=0))


@pytest.mark.slow
def test_general_in_the_number_of_joints():
    """m = 3, 64 rules: the same code learns an unknown coupled plant (adaptation halves the error)."""
    learned, frozen = _three_joint_rms(0.5), _three_joint_rms(0.0)
    assert np.all(learned < 0.1)
    assert np.all(learned < 0.75 * frozen)
    assert np.linalg.norm(learned) < 0.6 * np.linalg.norm(frozen)


def test_params_validate_shapes():
    with pytest.raises(ValueError):
        AfcParams(lam=(1.0, 2.0), k0=(1.0,))
    with pytest.raises(ValueError, match="inputs"):
        AdaptiveFuzzyController(AfcParams(), FuzzyBasis.uniform(3, [0.0], 1.0), DT)
    assert dataclasses.replace(AfcParams(), robust=False).robust is False


def test_saturation_bounds_the_effort_and_freezes_adaptation():
    """effort_limit: |u_j| <= limit_j on every tick; a clamped tick leaves θ and δ untouched
    (no wind-up on torque the arm never got), an unclamped one adapts."""
    c = paper_controller()
    c.effort_limit = (5.0, 0.0)  # joint 1 limited, joint 2 unlimited
    rng = np.random.default_rng(3)
    clamped = adapted = 0
    for k in range(300):
        x = rng.normal(0.0, 0.5, 4)
        before = (c.state.theta.copy(), c.state.delta)
        out = c.update(k * 1e-3, x, random_ref(rng))
        assert abs(out.effort[0]) <= 5.0
        if out.internals["saturated"]:
            clamped += 1
            assert np.array_equal(c.state.theta, before[0]) and c.state.delta == before[1]
        else:
            adapted += 1
            assert not np.array_equal(c.state.theta, before[0])
    assert clamped > 0 and adapted > 0


def test_saturation_passes_non_finite_effort_through_for_the_divergence_check():
    from afc_ros.core.safety import saturate

    assert saturate((1e9, -1e9, 3.0), (10.0, 10.0, 0.0)) == ((10.0, -10.0, 3.0), True)
    assert saturate((1.0, 2.0), (10.0, 10.0)) == ((1.0, 2.0), False)
    u, clamped = saturate((float("nan"), 1.0), (10.0, 10.0))
    assert np.isnan(u[0]) and not clamped  # never turned into a valid-looking torque


def test_norm_bounds_hold_under_persistent_excitation():
    """fix 6: ‖θ_f‖ and ‖θ_g‖ stay in their balls whatever the errors; without the bound the
    same excitation leaves them."""
    def run(**bounds):
        c = paper_controller(**bounds)
        rng = np.random.default_rng(11)
        norms = []
        for k in range(400):
            c.update(k * DT, rng.normal(0.0, 1.0, 4), random_ref(rng))
            norms.append(c.parameter_norms())
        return np.array(norms)

    bounded = run(theta_f_max=0.05, theta_g_max=12.8)
    assert bounded[:, 0].max() <= 0.05 * (1 + 1e-12)
    assert bounded[:, 1].max() <= 12.8 * 1.01  # the g_min clip after the ball may add a little
    free = run(theta_f_max=0.0, theta_g_max=0.0)
    assert free[:, 0].max() > 0.05 and free[:, 1].max() > 12.8


def test_fix_6_bounds_hold_after_the_projection_of_fix_3_as_documented():
    """θ far outside both balls, every rule's Θ_l antisymmetric (sym part 0 < g_min): after one
    tick ‖θ_f‖ is exactly its bound; ‖θ_g‖ was scaled to its bound, then the g_min clip of fix
    3 raised it to exactly the documented bound √(theta_g_max² + m L g_min²), its worst case."""
    law = paper_controller(theta_f_max=1.0, theta_g_max=10.0, projection=True)
    m, L, g = 2, law.basis.n_rules, law.params.g_min
    law.state.theta[:m] = 5.0
    law.state.theta[m:] = np.tile(np.array([[0.0], [3.0], [-3.0], [0.0]]), (1, L))  # ‖θ_g‖ ≈ 38
    xi = law.basis((0.1, 0.0, -0.1, 0.0))
    law._adapt((0.0, 0.0), (0.0, 0.0), xi, 0.0, law.state.delta)
    assert np.linalg.norm(law.state.theta[:m]) == pytest.approx(1.0, rel=1e-12)
    assert np.linalg.norm(law.state.theta[m:]) == pytest.approx(np.sqrt(10.0 ** 2 + m * L * g * g), rel=1e-12)
    assert sym_min_eig(law.state.theta[m:], m).min() >= g - 1e-12  # fix 3 holds
