"""Laws that keep tracking behind a real arm's interface (doc/theory.md §9, [C15]): the robust
term's delay layer, the same in both numerics, and what it buys on the shipped profiles, offline
and through ROS in lockstep (20 s, as a user's run)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant, run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.controller import AfcParams, delay_layer, prediction_horizon, robust_delay
from afc_ros.core.metrics import tracking_metrics
from afc_ros.core.simulate import simulate
from afc_ros.nodes.pipeline import run_pipeline

from support import CONFIG, SCENARIOS

PROFILES = CONFIG / "interfaces"


def on(profile: str, scenario: str = "paper_b"):
    return load_scenario(SCENARIOS / f"{scenario}.yaml", layers=[PROFILES / f"{profile}.yaml"])


def last_half_rms(r) -> np.ndarray:
    return np.array(tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)["rms_error_last_half"])


def test_the_delay_layer_is_the_derived_bound():
    """[C15] δ_τ = (3√3/8 ‖b‖ ‖Ĝ‖_F τ / (c π/2))² / σ0, and none without a delay."""
    p = AfcParams(loop_delay=0.002, delay_margin=0.5)
    b, g = (3.0, 4.0), ((1.0, 2.0), (2.0, 4.0))  # ‖b‖ = 5, ‖Ĝ‖_F = 5
    expect = (3 * 3 ** 0.5 / 8 * 5 * 5 * 0.002 / (0.5 * np.pi / 2)) ** 2 / 0.068
    assert delay_layer(p, b, g, 0.002) == pytest.approx(expect, rel=1e-12)
    assert delay_layer(p, b, g, 0.0) == 0.0


def test_the_prediction_covers_the_delay_but_the_hold():
    """[C16] τ_p = τ_d − T/2, and [C15] then allows for min(τ_d, T); with no delay, or predict
    off, the law is [C15]'s (or the paper's) exactly."""
    p = AfcParams(loop_delay=0.002, predict=True)
    assert prediction_horizon(p, 0.001) == pytest.approx(0.0015) and robust_delay(p, 0.001) == 0.001
    assert prediction_horizon(replace(p, predict=False), 0.001) == 0.0
    assert robust_delay(replace(p, predict=False), 0.001) == 0.002
    none = replace(p, loop_delay=0.0)
    assert prediction_horizon(none, 0.001) == 0.0 == robust_delay(none, 0.001)


def test_the_layer_is_the_robust_terms_slope_bound():
    """The slope of u_r = κ|κ|b/(σ0κ² + δ) (one joint) peaks at (3√3/8) b/√(σ0 δ)."""
    sigma0, delta, b = 0.068, 1e-3, 7.0
    kappa = np.linspace(1e-6, 2.0, 400001)
    u = kappa * kappa * b / (sigma0 * kappa ** 2 + delta)
    slope = np.gradient(u, kappa).max()
    assert slope == pytest.approx(3 * 3 ** 0.5 / 8 * b / np.sqrt(sigma0 * delta), rel=1e-4)


def test_both_numerics_keep_the_layer_alike_over_a_whole_run():
    """encoder_1khz (loop_delay 2 ms): the compiled law equals the reference tick by tick (both
    behind the same Python interface), and δ never sits below the layer it reports."""
    scenario = on("encoder_1khz")
    runs = {}
    for impl in ("reference", "compiled"):
        plant = build_plant(replace(scenario.plant, implementation=impl))
        law = build_controller(replace(scenario.controller, implementation=impl), "afc")
        runs[impl] = simulate(plant, law, scenario.reference.shape, scenario.plant.x0, 20.0, scenario.control_period)
    slow, fast = runs["reference"], runs["compiled"]
    assert not slow.diverged and not fast.diverged and len(fast.t) == 20000
    for key in ("x", "u"):
        a, b = getattr(slow, key), getattr(fast, key)
        assert np.abs(a - b).max() <= 1e-9 * np.ptp(a), key
    assert np.abs(slow.internals["delta"] - fast.internals["delta"]).max() <= 1e-9 * np.ptp(slow.internals["delta"])
    assert slow.internals["delta"].max() > 10 * scenario.controller.afc.delta_min  # the layer was in force


@pytest.fixture(scope="module")
def ideal_b():
    return run_offline(load_scenario(SCENARIOS / "paper_b.yaml"), "afc", 20.0)


def test_the_papers_gains_track_at_1khz_with_1ms_of_latency_and_encoder_velocities(ideal_b):
    """The paper's gains behind encoder_1khz (1 kHz, 1 ms latency, velocity from the differences
    of 20-bit positions): as shipped ([C16] on in paper_b.yaml, [C15] with delay_margin 0.5) the
    last-half RMS is within 2x of the ideal interface's (0.9x / 0.9x measured), and it still
    tracks at twice the profile's latency; [C15] alone holds a larger delay margin at 2.3x / 3.6x
    (within 4x here); without either the run diverges (doc/theory.md §9)."""
    scenario = on("encoder_1khz")
    assert scenario.controller.afc.predict and scenario.controller.afc.delay_margin == 0.5
    r = run_offline(scenario, "afc", 20.0)
    assert not r.diverged, r.message
    assert np.all(last_half_rms(r) <= 2.0 * last_half_rms(ideal_b)), (last_half_rms(r), last_half_rms(ideal_b))
    assert np.abs(r.u).max() < 2000.0  # the ideal run's peak is 1118 N m
    late = run_offline(scenario.with_params("plant_node", {"interface.latency": 0.002}), "afc", 20.0)
    assert not late.diverged and np.abs(late.qd - late.q)[late.t >= 10.0].max() <= 0.05, late.message
    layer = run_offline(scenario.with_params("controller_node", {"afc.predict": False}), "afc", 20.0)
    assert not layer.diverged, layer.message
    assert np.abs(layer.qd - layer.q)[layer.t >= 10.0].max() <= 0.05
    assert np.all(last_half_rms(layer) <= 4.0 * last_half_rms(ideal_b)), (last_half_rms(layer), last_half_rms(ideal_b))
    literal = run_offline(scenario.with_params("controller_node", {"afc.loop_delay": 0.0}), "afc", 20.0)
    assert literal.diverged


def test_at_500hz_the_layer_keeps_the_papers_gains_tracking():
    r = run_offline(on("encoder_500hz"), "afc", 20.0)
    assert not r.diverged, r.message
    assert np.abs(r.qd - r.q)[r.t >= 10.0].max() <= 0.05
    assert run_offline(on("encoder_500hz").with_params("controller_node", {"afc.loop_delay": 0.0}),
                       "afc", 20.0).diverged


def test_the_tuned_gains_beat_computed_torque_at_1khz_only_with_the_thin_layer():
    """What the README claims of paper_b_tuned behind encoder_1khz: below the paper's exact-model
    ct (paper_b's gains, as test_tuned compares) on both joints with delay_margin 0.75, and not on
    joint 1 with the shipped 0.5 (the gains were tuned on the ideal interface)."""
    ct = last_half_rms(run_offline(on("encoder_1khz"), "ct", 20.0))
    tuned = on("encoder_1khz", "paper_b_tuned")
    thin = run_offline(tuned.with_params("controller_node", {"afc.delay_margin": 0.75}), "afc", 20.0)
    assert not thin.diverged and np.all(last_half_rms(thin) < ct), (last_half_rms(thin), ct)
    shipped = run_offline(tuned, "afc", 20.0)
    assert not shipped.diverged and last_half_rms(shipped)[0] > ct[0], (last_half_rms(shipped), ct)


def test_through_ros_in_lockstep_the_interfaced_run_equals_offline(tmp_path):
    """The nodes behind encoder_1khz for 10 s (the interface's effects all show in the first
    second; 20 s lockstep runs: ros/test_pipeline.py): the bag's truth (~/ground_truth) and
    commands are the offline run's sample for sample, /joint_states is what the robot measured."""
    scenario = on("encoder_1khz")
    offline = run_offline(scenario, "afc", 10.0)
    ros = run_pipeline(scenario, 10.0, tmp_path / "bag").result
    assert not ros.diverged, ros.message
    assert len(ros.t) == len(offline.t) == 10000
    assert np.abs(ros.x - offline.x).max() <= 1e-9
    assert np.abs(ros.u - offline.u).max() <= 1e-9
    assert ros.seen is not None and np.abs(ros.seen - offline.seen).max() <= 1e-9
    res = 2 * np.pi / 2**20
    assert np.abs(ros.seen[:, 0::2] - ros.x[:, 0::2]).max() <= res / 2 + 1e-12


def test_the_law_commands_within_the_robots_rate_and_does_not_adapt_on_what_it_could_not_make():
    """interface.torque_rate_limit on the controller (both numerics): |u_k − u_k−1| ≤ r T, from 0
    at the first tick, and on a tick whose command was limited θ and δ stand still; the two
    numerics equal over a whole 20 s run in which the limit binds."""
    scenario = load_scenario(SCENARIOS / "paper_b.yaml").with_params("controller_node",
                                                                     {"interface.torque_rate_limit": [2e4]})
    dt = scenario.control_period
    runs = {}
    for impl in ("reference", "compiled"):
        law = build_controller(replace(scenario.controller, implementation=impl), "afc")
        plant = build_plant(scenario.plant)
        x, ref_shape = scenario.plant.x0, scenario.reference.shape
        us, limited = [], 0
        prev = np.zeros(2)
        for k in range(20000):
            t = k * dt
            theta = law.state.theta.copy()
            out = law.update(t, x, ref_shape.sample(t), record=False)
            u = np.array(out.effort)
            assert np.all(np.abs(u - prev) <= 2e4 * dt + 1e-9), (impl, k)
            if out.internals["saturated"]:
                limited += 1
                np.testing.assert_array_equal(law.state.theta, theta)
            prev = u
            us.append(u)
            x = plant.step(t, x, out.effort)
        runs[impl] = np.array(us)
        assert limited > 20, (impl, limited)  # the limit bound (62 ticks of the transient here)
    assert np.abs(runs["reference"] - runs["compiled"]).max() <= 1e-9 * np.ptp(runs["reference"])


def test_the_gains_tuned_behind_the_interface_hold_what_the_docs_say():
    """config/scenarios/paper_b_tuned_1khz.yaml (afc_ros.tune behind encoder_1khz with [C16],
    latencies drawn from 0.5 to 2.5 ms): at its own 1 ms it tracks closer than the paper's gains
    there on both joints, within the paper's peak torque; it keeps tracking at 5 ms of latency;
    it is below ct on joint 2 by more than 5x and on par with it on joint 1 (4 % above measured
    here: the bounds leave room for another CPU's numba code, not for a flip the docs would miss)."""
    tuned = load_scenario(SCENARIOS / "paper_b_tuned_1khz.yaml")
    assert tuned.plant.interface is not None and tuned.plant.interface.name == "encoder_1khz"
    assert tuned.controller.afc.predict
    r = run_offline(tuned, "afc", 20.0)
    paper = run_offline(on("encoder_1khz"), "afc", 20.0)
    assert not r.diverged and np.all(last_half_rms(r) < last_half_rms(paper)), (last_half_rms(r), last_half_rms(paper))
    assert np.abs(r.u).max() <= 1118.0
    late = run_offline(tuned.with_params("plant_node", {"interface.latency": 0.005}), "afc", 20.0)
    assert not late.diverged and np.abs(late.qd - late.q)[late.t >= 10.0].max() <= 0.05
    ratio = last_half_rms(r) / last_half_rms(run_offline(on("encoder_1khz"), "ct", 20.0))
    assert 0.98 <= ratio[0] <= 1.15 and ratio[1] < 0.2, ratio
