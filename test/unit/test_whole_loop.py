"""The whole-loop kernel (core.compiled.run_whole) against the reference implementation:
the numpy laws and plant of core, stepped by core.simulate.simulate.

Whole 20 s runs of every law on the paper's scenarios, every disturbance model on (the
harsh case: torque, friction, noise, a payload change), and runs that diverge: the same
samples to 1e-9 of their range; a run that diverges stops at the tick, with the message, of
afc_ros.sim's loop.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.configuration.files import load_scenario
from afc_ros.core.compiled import run_whole, runs_whole
from afc_ros.core.simulate import simulate

from support import CONFIG, SCENARIOS

TOL = 1e-9  # of the range over the run


def _runs(scenario, kind: str, duration: float = 20.0, against: str = "reference", **bounds):
    """{"reference": (simulate's run, its law), "compiled": (run_whole's, its law)}; with
    ``against="compiled"`` simulate steps the compiled plant and law tick by tick (what
    afc_ros.sim runs)."""
    out = {}
    for name, impl, run in (("reference", against, simulate), ("compiled", "compiled", run_whole)):
        plant = build_plant(replace(scenario.plant, implementation=impl))
        law = build_controller(replace(scenario.controller, implementation=impl), kind)
        out[name] = (run(plant, law, scenario.reference.shape, scenario.plant.x0, duration,
                         scenario.control_period, **bounds), law)
    return out


def _assert_same(runs, what):
    (slow, slow_law), (fast, fast_law) = runs["reference"], runs["compiled"]
    assert fast.stopped_at == slow.stopped_at, what
    assert fast.diverged == slow.diverged and fast.message == slow.message, what
    assert len(fast.t) == len(slow.t), what
    np.testing.assert_array_equal(fast.t, slow.t)
    for key in ("x", "qd", "dqd", "u"):
        a, b = getattr(slow, key), getattr(fast, key)
        span = max(float(np.ptp(a)), 1e-12)
        gap = float(np.abs(a - b).max())
        assert gap <= TOL * span, (what, key, gap, span)
    return slow_law, fast_law


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_a", "paper_b", "paper_b_harsh"])
@pytest.mark.parametrize("kind", ["afc", "pd", "ct"])
def test_a_whole_run_equals_the_reference(name, kind):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    runs = _runs(scenario, kind)
    slow_law, fast_law = _assert_same(runs, (name, kind))
    assert not runs["compiled"][0].diverged and len(runs["compiled"][0].t) == 20000
    assert np.ptp(runs["reference"][0].q) > 1.0  # a real run, not an arm at rest
    if kind == "afc":  # the learned state is left as simulate leaves it
        theta = slow_law.state.theta
        assert np.abs(fast_law.state.theta - theta).max() <= TOL * np.ptp(theta)
        assert fast_law.state.delta == pytest.approx(slow_law.state.delta, rel=1e-9)


def test_a_diverging_run_stops_where_the_per_tick_loop_stops(paper):
    """η_f = 200 with the paper's sets diverges on case (b): the whole loop
    and afc_ros.sim's per-tick compiled loop stop at the same tick with the same message (one
    compiled code, one CPU).  The reference numerics (numpy) follow the same path to 1e-9 of
    the range while the loop is stable; once it turns unstable (here from t = 2.55 s) it
    multiplies a rounding difference by about ten every 7 ms, so where each run crosses the
    effort bound depends on the last bits, which depend on the processor (numba compiles for
    the host, numpy picks SIMD paths by CPU): 1 ms apart here, 21 ms on an AVX-512 Xeon.  What
    holds on every CPU: both diverge on the effort bound, their stops within 0.1 s (the 16
    decades from a double's rounding to the bound take about 0.11 s), the samples equal up to
    0.3 s before the earlier stop."""
    scenario = paper["b"].with_params("controller_node", {"afc.eta_f": 200.0})
    runs = _runs(scenario, "afc", against="compiled")
    _assert_same(runs, "eta_f 200")
    fast = runs["compiled"][0]
    assert fast.diverged and "diverged at t = " in fast.message and len(fast.t) < 20000
    slow = _runs(scenario, "afc")["reference"][0]
    for run in (slow, fast):
        assert run.diverged and "exceeds the bound" in run.message and 2.0 < run.stopped_at < 4.0, run.message
    assert abs(slow.stopped_at - fast.stopped_at) <= 0.1
    n = int(np.searchsorted(fast.t, min(slow.stopped_at, fast.stopped_at) - 0.3))
    assert n > 2000
    for key in ("x", "u"):
        a, b = getattr(slow, key)[:n], getattr(fast, key)[:n]
        assert np.abs(a - b).max() <= TOL * np.ptp(a), key


@pytest.mark.parametrize("bounds, reason", [({"effort_bound": 50.0}, "effort"),
                                            ({"error_bound": 0.3}, "tracking error")])
def test_each_bound_stops_both_alike(paper, bounds, reason):
    runs = _runs(paper["b"], "pd", against="compiled", **bounds)
    _assert_same(runs, reason)
    assert runs["compiled"][0].diverged and reason in runs["compiled"][0].message


def test_a_non_finite_state_stops_both_alike(paper):
    """An unbounded command (bounds off; no projection, ε0 tiny: Ĝ nearly singular): the
    plant's integration leaves the finite numbers."""
    scenario = paper["b"].with_params("controller_node", {"afc.eta_f": 1000.0, "afc.eta_g": 1000.0,
                                                          "afc.projection": False, "afc.eps0": 1e-9})
    runs = _runs(scenario, "afc", against="compiled", effort_bound=float("inf"), error_bound=float("inf"))
    _assert_same(runs, "non-finite")
    assert runs["compiled"][0].diverged and "not finite" in runs["compiled"][0].message


def test_what_the_kernel_does_not_take(paper):
    """The reference numerics stay with simulate (a URDF arm's kernel: test_urdf_whole_loop.py)."""
    ref = paper["b"].reference.shape
    slow = build_plant(replace(paper["b"].plant, implementation="reference"))
    law = build_controller(paper["b"].controller, "afc")
    assert runs_whole(build_plant(paper["b"].plant), law, ref)
    assert not runs_whole(slow, law, ref)
    with pytest.raises(TypeError, match="simulate"):
        run_whole(slow, law, ref, paper["b"].plant.x0, 1.0, 1e-3)


#: Robot interfaces over the paper's cases: the shipped profiles, and every feature at once
#: (encoder, position and velocity noise, jitter, rate limit, lag, friction compensation).
EVERYTHING = {"interface.enabled": True, "interface.position_resolution": 1e-5, "interface.position_noise": 2e-5,
              "interface.velocity": "true", "interface.velocity_noise": 0.01, "interface.latency": 1.3e-3,
              "interface.latency_jitter": 0.6e-3, "interface.torque_rate_limit": [2e5], "interface.actuator_lag": 2e-4,
              "interface.friction_compensation": 0.8, "interface.seed": 9}


@pytest.mark.slow
@pytest.mark.parametrize("name, profile", [("paper_b", "encoder_1khz"), ("paper_b", "encoder_500hz"),
                                           ("paper_b_tuned", "encoder_1khz"), ("paper_b_harsh", "everything"),
                                           ("paper_b_harsh", "filtered")])
@pytest.mark.parametrize("kind", ["afc", "ct"])
def test_a_whole_run_behind_a_robot_interface_equals_the_per_tick_loop(name, profile, kind):
    """The kernel's interface ([I1]-[I8]) is core.interface's, draw for draw: whole 20 s runs
    equal afc_ros.sim's per-tick loop (the compiled plant and law behind the Python interface)."""
    if profile in ("everything", "filtered"):
        scenario = load_scenario(SCENARIOS / f"{name}.yaml").with_params("plant_node", EVERYTHING)
        if profile == "filtered":
            scenario = scenario.with_params("plant_node", {"interface.velocity": "filtered",
                                                           "interface.velocity_cutoff": 150.0})
        scenario = scenario.with_params("controller_node", {"afc.loop_delay": 0.003})
    else:
        scenario = load_scenario(SCENARIOS / f"{name}.yaml", layers=[CONFIG / "interfaces" / f"{profile}.yaml"])
    runs = _runs(scenario, kind, against="compiled")
    _assert_same(runs, (name, profile, kind))
    fast = runs["compiled"][0]
    assert not fast.diverged, fast.message
    np.testing.assert_array_equal(fast.seen, runs["reference"][0].seen)


def test_the_robots_watchdog_stops_both_alike(paper):
    """Commands lost (seeded) until the watchdog stops the arm: the same tick, the same words."""
    scenario = paper["b"].with_params("plant_node", {"interface.enabled": True, "interface.command_loss": 0.6,
                                                     "interface.watchdog_cycles": 5, "interface.seed": 1})
    runs = _runs(scenario, "pd", against="compiled")
    _assert_same(runs, "watchdog")
    assert runs["compiled"][0].message.startswith("robot stopped: communication_constraints_violation: 5 ")


def test_a_used_interface_is_refused(paper):
    scenario = paper["b"].with_params("plant_node", {"interface.enabled": True})
    plant = build_plant(scenario.plant)
    plant.step(0.0, scenario.plant.x0, (0.0, 0.0))
    with pytest.raises(ValueError, match="fresh robot interface"):
        run_whole(plant, build_controller(scenario.controller, "pd"), scenario.reference.shape, scenario.plant.x0,
                  1.0, 1e-3)
