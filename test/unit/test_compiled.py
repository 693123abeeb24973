"""The compiled kernels against the reference implementation (the readable numpy code).

Whole closed-loop runs of the paper's scenarios, each implementation driving its own plant:
q, u, θ and δ agree at every tick to 1e-9 of their range over the run (rounding differences
only: libm's and numpy's exp may differ by an ulp, sums run in another order).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.configuration.files import load_scenario
from afc_ros.core import compiled, internals
from afc_ros.core.compiled import CompiledAdaptiveFuzzyController, CompiledPlant, CompiledUrdfPlant
from afc_ros.core.controller import AdaptiveFuzzyController, AfcParams
from afc_ros.core.fuzzy import FuzzyBasis
from afc_ros.core.kernels import afc as afc_kernel
from afc_ros.core.laws import IMPLEMENTATIONS, LAWS, LAW_NAMES, PLANT
from afc_ros.core.plant import Plant
from afc_ros.core.reference import ReferenceSample
from afc_ros.errors import SimulationDiverged

from support import SCENARIOS

TOL = 1e-9  # of the range over the run


def _pair(scenario, kind: str):
    loops = {}
    for impl in ("reference", "compiled"):
        controller = replace(scenario.controller, implementation=impl)
        plant = replace(scenario.plant, implementation=impl)
        loops[impl] = (build_plant(plant), build_controller(controller, kind), plant.x0)
    return loops


def test_every_registered_law_builds_in_both_implementations(paper):
    """The registry the declarations, builders and CLIs share: each law's compiled twin exists
    and is what the builder makes; controller_type's choices are the registry's."""
    for implementation in IMPLEMENTATIONS:
        assert build_plant(replace(paper["b"].plant, implementation=implementation)).__class__ is \
            PLANT.cls(implementation)
        for name in LAW_NAMES:
            law = build_controller(replace(paper["b"].controller, implementation=implementation), name)
            expected = LAWS[name].numerics.cls(implementation)
            assert type(law) is expected and expected.__name__.startswith(
                "Compiled" if implementation == "compiled" else expected.__name__)
    assert LAWS["afc"].numerics.cls("compiled") is CompiledAdaptiveFuzzyController
    ur5 = load_scenario(SCENARIOS / "ur5.yaml").plant  # a URDF arm: its own plant kernel
    assert type(build_plant(replace(ur5, implementation="compiled"))) is CompiledUrdfPlant
    assert type(build_plant(replace(ur5, implementation="reference"))) is Plant
    assert LAWS["afc"].numerics.cls("reference") is AdaptiveFuzzyController


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_a", "paper_b", "paper_b_harsh"])
def test_whole_run_equals_the_reference_at_every_tick(name):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    reference = scenario.reference.shape
    loops = _pair(scenario, "afc")
    assert isinstance(loops["compiled"][0], CompiledPlant)
    assert isinstance(loops["compiled"][1], CompiledAdaptiveFuzzyController)
    dt = scenario.control_period
    n = int(round(20.0 / dt))
    trace = {impl: {"q": np.empty((n, 2)), "u": np.empty((n, 2)), "delta": np.empty(n)} for impl in loops}
    theta_gap = np.empty(n)
    x = {impl: loop[2] for impl, loop in loops.items()}
    for k in range(n):
        t = k * dt
        ref = reference.sample(t)
        for impl, (plant, law, _) in loops.items():
            out = law.update(t, x[impl], ref)
            trace[impl]["q"][k] = x[impl][0::2]
            trace[impl]["u"][k] = out.effort
            trace[impl]["delta"][k] = law.state.delta
            x[impl] = plant.step(t, x[impl], out.effort)
        theta_gap[k] = np.abs(loops["reference"][1].state.theta - loops["compiled"][1].state.theta).max()
        if k % 1000 == 0:  # θ's range so far, checked as the run goes
            theta_range = np.ptp(loops["reference"][1].state.theta)
            assert theta_gap[: k + 1].max() <= TOL * max(theta_range, 1.0), (name, t)
    for key in ("q", "u", "delta"):
        ref_trace, fast = trace["reference"][key], trace["compiled"][key]
        span = max(float(np.ptp(ref_trace)), 1e-12)
        gap = float(np.abs(ref_trace - fast).max())
        assert gap <= TOL * span, (name, key, gap, span)
    assert theta_gap.max() <= TOL * np.ptp(loops["reference"][1].state.theta)
    assert np.ptp(trace["reference"]["q"]) > 1.0  # a real run, not two arms at rest


@pytest.mark.parametrize("kind", ["pd", "ct"])
def test_baselines_equal_the_reference(paper, kind):
    scenario = paper["b"]
    reference = scenario.reference.shape
    loops = _pair(scenario, kind)
    x = {impl: loop[2] for impl, loop in loops.items()}
    for k in range(3000):
        t = k * 1e-3
        ref = reference.sample(t)
        u = {}
        for impl, (plant, law, _) in loops.items():
            out = law.update(t, x[impl], ref)
            u[impl] = np.array(out.effort)
            x[impl] = plant.step(t, x[impl], out.effort)
        np.testing.assert_allclose(u["compiled"], u["reference"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(x["compiled"], x["reference"], rtol=1e-12, atol=1e-12)


def _three_joint_pair(rules_per_input: int = 3):
    basis = FuzzyBasis.uniform(6, np.linspace(-1.25, 1.25, rules_per_input), 0.5)
    params = AfcParams(lam=(30.0,) * 3, k0=(5.0,) * 3, xi_f_bar=(0.2,) * 3, xi_g_bar=(0.2,) * 9, g_min=0.5)
    return (AdaptiveFuzzyController(params, basis, 1e-3, (0.0, 0.0, 0.0)),
            CompiledAdaptiveFuzzyController(params, basis, 1e-3, (0.0, 0.0, 0.0)))


def test_three_joints_729_rules_with_the_general_projection():
    """m = 3 takes the kernel's general paths (Cholesky solve, eigenvalue clip per rule)."""
    slow, fast = _three_joint_pair()
    assert fast.basis.n_rules == 729
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = rng.uniform(-2.0, 2.0, 6)
        ref = ReferenceSample(*(tuple(rng.uniform(-3.0, 3.0, 3)) for _ in range(3)))
        a, b = slow.update(0.0, x, ref), fast.update(0.0, x, ref)
        np.testing.assert_allclose(b.effort, a.effort, rtol=1e-9, atol=1e-9)
        for name in ("kappa", "u_c", "u_0", "u_r", "phi", "theta_f_norm", "theta_g_norm", "min_sigma_g_hat"):
            np.testing.assert_allclose(b.internals[name], a.internals[name], rtol=1e-9, atol=1e-9, err_msg=name)
    np.testing.assert_allclose(fast.state.theta, slow.state.theta, rtol=0.0, atol=1e-9)
    assert fast.state.delta == pytest.approx(slow.state.delta, rel=1e-12)
    sym_min = min(np.linalg.eigvalsh(0.5 * (g + g.T)).min()
                  for g in fast.state.theta[3:].reshape(3, 3, -1).transpose(2, 0, 1))
    assert sym_min >= 0.5 - 1e-9  # fix 3 held on every rule


@pytest.mark.parametrize("implementation", ["compiled", "reference"])
@pytest.mark.parametrize("kind", ["afc", "pd", "ct"])
def test_record_false_changes_nothing_but_the_internals(paper, implementation, kind):
    config = replace(paper["b"].controller, implementation=implementation)
    law, twin = build_controller(config, kind), build_controller(config, kind)
    x = paper["b"].plant.x0
    ref = ReferenceSample((0.1, 0.2), (1.0, 0.5), (0.0, -0.3))
    for k in range(5):
        full, lean = law.update(k * 1e-3, x, ref), twin.update(k * 1e-3, x, ref, record=False)
        assert lean.effort == full.effort and set(internals.ALWAYS) <= set(lean.internals)
    # exactly the law's declared internals, each of its declared shape (core.internals)
    assert tuple(full.internals) == LAWS[kind].internals
    for name, value in full.internals.items():
        assert isinstance(value, tuple) and len(value) == 2 if internals.INTERNALS[name].per_joint \
            else isinstance(value, float), name
    if kind == "afc":
        assert set(lean.internals) == set(internals.ALWAYS)
        np.testing.assert_array_equal(law.state.theta, twin.state.theta)


def test_no_compilation_after_ready():
    """Arguments of another type raise instead of compiling inside the loop."""
    assert compiled.ready().compiled + compiled.ready().loaded >= 4
    with pytest.raises(TypeError):
        afc_kernel.afc_update(np.zeros(10, dtype=np.float32), np.zeros(1), np.zeros((6, 1)), np.zeros(1))


def test_the_compiled_plant_reports_divergence(paper):
    plant = build_plant(paper["a"].plant)
    with pytest.raises(SimulationDiverged, match=r"t = 0\.250 s"):
        plant.step(0.25, paper["a"].plant.x0, (1e300, 0.0))
    assert all(math.isfinite(v) for v in plant.step(0.25, paper["a"].plant.x0, (1e3, 0.0)))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "ur5+ur_direct_torque"])
def test_the_per_joint_rule_base_equals_its_reference_over_a_whole_run(name):
    """afc with residual.* (core.residual and its kernel): each implementation drives its own
    URDF plant for the whole 20 s, the payload change included; q, u, θ and ρ agree at every
    tick to 1e-9 of their range, and both report exactly the declared internals.  Behind the
    UR profile ([R8]'s boundary from the loop delay, the robot's gravity compensation)."""
    from afc_ros.core.compiled import CompiledResidualFuzzyController
    from afc_ros.core.residual import ResidualFuzzyController

    arm, _, profile = name.partition("+")
    layers = [SCENARIOS.parent / "interfaces" / f"{profile}.yaml"] if profile else []
    scenario = load_scenario(SCENARIOS / f"{arm}.yaml", layers=layers)
    assert bool(profile) == (scenario.controller.afc.loop_delay > 0.0)
    loops = _pair(scenario, "afc")
    assert type(loops["compiled"][1]) is CompiledResidualFuzzyController
    assert type(loops["reference"][1]) is ResidualFuzzyController
    reference, dt = scenario.reference.shape, scenario.control_period
    n, m = int(round(20.0 / dt)), len(scenario.controller.joint_names)
    trace = {impl: {"q": np.empty((n, m)), "u": np.empty((n, m)), "rho": np.empty((n, m))} for impl in loops}
    state_gap = 0.0
    x = {impl: loop[2] for impl, loop in loops.items()}
    for k in range(n):
        t = k * dt
        ref = reference.sample(t)
        for impl, (plant, law, _) in loops.items():
            out = law.update(t, x[impl], ref, record=k % 100 == 0)
            if k % 100 == 0:
                assert tuple(out.internals) == LAWS["afc"].per_joint.internals
            trace[impl]["q"][k], trace[impl]["u"][k] = x[impl][0::2], out.effort
            trace[impl]["rho"][k] = law.state[:, -1]
            x[impl] = plant.step(t, x[impl], out.effort)
        state_gap = max(state_gap, float(np.abs(loops["reference"][1].state - loops["compiled"][1].state).max()))
    for key in ("q", "u", "rho"):
        ref_trace, fast = trace["reference"][key], trace["compiled"][key]
        gap, span = float(np.abs(ref_trace - fast).max()), max(float(np.ptp(ref_trace)), 1e-12)
        assert gap <= TOL * span, (name, key, gap, span)
    assert state_gap <= TOL * np.ptp(loops["reference"][1].state)
    assert np.ptp(trace["reference"]["q"]) > 0.5 and np.ptp(trace["reference"]["rho"]) > 0.0  # it moved, it learned
