"""The robot's interface (afc_ros.core.interface, doc/theory.md §9): a profile changes what the
controller sees and what its commands become exactly as specified, [I1]-[I8]; by direct
calls, the offline loop and the plant's loop protocol (no DDS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant, run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.interface import RobotInterface
from afc_ros.core.simulate import simulate
from afc_ros.errors import ParameterError
from afc_ros.protocol.plant import PlantLoop
from afc_ros.protocol.status import ERROR

from support import CONFIG, SCENARIOS

PROFILES = CONFIG / "interfaces"
RES = 2.0 * math.pi / 2**20


def plant_of(scenario, **interface):
    """The scenario's plant behind an interface of the given interface.* values."""
    changes = {"interface.enabled": True, **{f"interface.{k}": v for k, v in interface.items()}}
    return build_plant(scenario.with_params("plant_node", changes).plant)


def test_the_ideal_profile_is_the_plant_itself(paper, paper_runs):
    scenario = load_scenario(SCENARIOS / "paper_b.yaml", layers=[PROFILES / "ideal.yaml"])
    assert type(build_plant(scenario.plant)) is not RobotInterface
    run, offline = run_offline(scenario, "afc", 20.0), paper_runs("b", "afc")
    np.testing.assert_array_equal(run.x, offline.x)
    np.testing.assert_array_equal(run.u, offline.u)
    assert run.seen is None


def test_an_interface_that_changes_nothing_changes_no_bit(paper, paper_runs):
    """Every feature off: the same RK4 calls, the same run to the last bit (afc, 20 s)."""
    plant = plant_of(paper["b"])
    assert isinstance(plant, RobotInterface)
    run = simulate(plant, build_controller(paper["b"].controller, "afc"), paper["b"].reference.shape,
                   paper["b"].plant.x0, 20.0, paper["b"].control_period)
    offline = paper_runs("b", "afc")
    np.testing.assert_array_equal(run.x, offline.x)
    np.testing.assert_array_equal(run.u, offline.u)


def test_positions_come_through_the_encoder_and_velocities_as_the_robot_computes_them(paper):
    """[I1] q_m = res round((q + n) / res); [I2] v = (q_m,k − q_m,k−1) / T; [I3] the
    low-pass v_f,k = v_f,k−1 + α (v_k − v_f,k−1), α = 1 − exp(−2π f_c T)."""
    T = paper["b"].plant.step_size
    rng = np.random.default_rng(3)
    xs = [np.array([0.5 + 0.01 * k, 0.3, 0.25 - 0.02 * k, -0.7]) + rng.normal(0, 1e-4, 4) for k in range(50)]
    diff = plant_of(paper["b"], position_resolution=RES, velocity="difference")
    filt = plant_of(paper["b"], position_resolution=RES, velocity="filtered", velocity_cutoff=50.0)
    alpha = 1.0 - math.exp(-2.0 * math.pi * 50.0 * T)
    prev_q, vf = None, None
    for k, x in enumerate(xs):
        seen, smooth = diff.sense(k * T, x), filt.sense(k * T, x)
        q = seen[0::2]
        assert np.all(np.abs(q - x[0::2]) <= RES / 2 + 1e-15)  # within half a count
        assert np.allclose(np.round(q / RES), q / RES, rtol=0, atol=1e-6)  # whole counts
        v = x[1::2] if prev_q is None else (q - prev_q) / T  # the first sample: the velocity it is at
        np.testing.assert_array_equal(seen[1::2], v)
        vf = v if vf is None else vf + alpha * (v - vf)
        np.testing.assert_allclose(smooth[1::2], vf, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(smooth[0::2], q)
        prev_q = q


def test_position_and_velocity_noise_have_the_declared_spread(paper):
    x = np.array([0.5, 0.3, 0.25, -0.7])
    noisy = plant_of(paper["b"], position_noise=1e-4, velocity_noise=0.02, seed=5)
    seen = np.array([noisy.sense(k * 1e-3, x) for k in range(4000)])
    assert np.std(seen[:, 0::2] - x[0::2]) == pytest.approx(1e-4, rel=0.05)
    assert np.std(seen[:, 1::2] - x[1::2]) == pytest.approx(0.02, rel=0.05)
    again = plant_of(paper["b"], position_noise=1e-4, velocity_noise=0.02, seed=5)
    np.testing.assert_array_equal(again.sense(0.0, x), seen[0])  # seeded: reproducible


def _response(plant, commands, x0):
    """The states of ``plant`` stepped under ``commands`` (one per cycle) from ``x0``."""
    xs, x = [np.asarray(x0, dtype=float)], np.asarray(x0, dtype=float)
    for k, u in enumerate(commands):
        x = plant.step(k * plant.step_size, x, u)
        xs.append(x)
    return np.array(xs)


def test_a_whole_cycle_of_latency_is_the_command_one_cycle_late(paper):
    """[I4] latency T: the command answering sample k acts over cycle k+1, the first cycle
    under the torque the actuators had (zero): the ideal plant under the shifted commands, bit
    for bit."""
    rng = np.random.default_rng(1)
    commands = [tuple(rng.uniform(-50, 50, 2)) for _ in range(200)]
    x0 = paper["b"].plant.x0
    late = _response(plant_of(paper["b"], latency=paper["b"].plant.step_size), commands, x0)
    shifted = _response(build_plant(paper["b"].plant), [(0.0, 0.0)] + commands[:-1], x0)
    np.testing.assert_array_equal(late, shifted)


def test_a_fraction_of_a_cycle_splits_the_cycle_where_the_command_acts(paper):
    """[I4] latency 0.3 T: over each cycle the previous command for 0.3 T, then the new one,
    each piece integrated with RK4 steps of at most the plant's sub-step."""
    c = paper["b"].plant
    T, h = c.step_size, c.step_size / c.substeps
    commands = [(20.0, -10.0), (-30.0, 5.0), (10.0, 40.0)]
    late = _response(plant_of(paper["b"], latency=0.3 * T), commands, c.x0)
    arm = build_plant(c)
    x, prev = np.asarray(c.x0, dtype=float), (0.0, 0.0)
    for k, u in enumerate(commands):
        t = k * T
        x = arm.advance(t, x, prev, 0.3 * T, max(1, round(0.3 * T / h)))
        x = arm.advance(t + 0.3 * T, x, u, 0.7 * T, max(1, round(0.7 * T / h)))
        np.testing.assert_allclose(late[k + 1], x, rtol=0, atol=1e-14)
        prev = u


def test_jitter_varies_the_latency_and_never_reorders_commands(paper):
    c = paper["b"].plant
    plant = plant_of(paper["b"], latency=1.5e-3, latency_jitter=1e-3, seed=2)
    acts = []
    x = np.asarray(c.x0, dtype=float)
    for k in range(300):
        x = plant.step(k * c.step_size, x, (1.0, 1.0))
        acts.append(plant._last_act - k * c.step_size)
    acts = np.array(acts)
    assert acts.min() >= 0.5e-3 - 1e-12 and acts.max() <= 2.5e-3 + 1e-12 and acts.std() > 2e-4
    assert np.all(np.diff(acts + np.arange(300) * c.step_size) >= 0)  # activation times in order
    with pytest.raises(ParameterError, match="latency_jitter"):
        plant_of(paper["b"], latency=1e-3, latency_jitter=2e-3)


def test_the_torque_rate_limit_lets_one_newton_metre_per_millisecond_through(paper):
    """[I5] Franka's 1000 N m/s: a 100 N m step takes 100 cycles; the report says what was accepted."""
    c = paper["b"].plant
    plant = plant_of(paper["b"], torque_rate_limit=[1000.0])
    x = np.asarray(c.x0, dtype=float)
    accepted = []
    for k in range(120):
        accepted.append(plant.actuate((100.0, -100.0))[0])
        x = plant.step(k * c.step_size, x, (100.0, -100.0))
    a = np.array(accepted)
    np.testing.assert_allclose(a[:100, 0], np.arange(1, 101) * 1.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a[:100, 1], -np.arange(1, 101) * 1.0, rtol=0, atol=1e-9)
    assert np.all(a[100:] == (100.0, -100.0)) and plant.rate_limited == 99
    assert plant.actuate((100.0, -100.0)) == ((100.0, -100.0), False)  # no change left to limit


def test_the_actuator_lag_is_first_order(paper):
    """[I6] from zero torque, a held command u: τ(t) = u (1 − e^(−t/τ_a))."""
    c = paper["b"].plant
    plant = plant_of(paper["b"], actuator_lag=5e-3)
    x = np.asarray(c.x0, dtype=float)
    for k in range(10):
        x = plant.step(k * c.step_size, x, (10.0, 4.0))
    expect = np.array([10.0, 4.0]) * (1.0 - math.exp(-10 * c.step_size / 5e-3))
    np.testing.assert_allclose(plant.torque, expect, rtol=1e-12)


def test_the_robot_compensates_gravity_with_its_own_model(tmp_path):
    """[I7] A UR5 at rest under zero command: with the robot's exact model it stays; with its
    model 20 % light it sinks as under 20 % of gravity, q'' = −0.2 M⁻¹ g at the first cycle."""
    ur5 = load_scenario(SCENARIOS / "ur5.yaml")
    x0 = ur5.plant.x0
    zero = (0.0,) * 6
    exact = plant_of(ur5, gravity_compensation=True)
    x = exact.step(0.0, x0, zero)
    assert np.abs(x[1::2]).max() < 1e-9
    light = plant_of(ur5, gravity_compensation=True, compensation_mass_scale=0.8)
    arm = build_plant(ur5.plant).nominal_arm
    q = x0[0::2]
    ddq = -0.2 * np.linalg.solve(arm.mass_matrix(q), arm.gravity(q))
    v = light.step(0.0, x0, zero)[1::2]
    np.testing.assert_allclose(v / ur5.plant.step_size, ddq, rtol=2e-2, atol=1e-6)
    fallen = build_plant(ur5.plant).step(0.0, x0, zero)[1::2]  # without the robot's compensation: 5x that
    np.testing.assert_allclose(fallen, 5.0 * v, rtol=2e-2, atol=1e-9)


def test_the_robot_compensates_its_share_of_friction(paper):
    """[I7] UR's friction compensation: with scale 1 the plant's own friction is cancelled."""
    harsh = load_scenario(SCENARIOS / "paper_b_harsh.yaml").with_params(
        "plant_node", {"disturbance.noise.enabled": False, "disturbance.torque.enabled": False})
    x0 = np.array([0.5, 2.0, 0.25, -1.5])
    frictionless = build_plant(harsh.with_params("plant_node", {"disturbance.friction.enabled": False}).plant)
    zero = (0.0, 0.0)
    free = frictionless.step(0.0, x0, zero)
    rubbing = build_plant(harsh.plant).step(0.0, x0, zero)
    for share in (1.0, 0.8):
        got = plant_of(harsh, friction_compensation=share).step(0.0, x0, zero)
        # the robot's torque is held from the cycle's start: cancelled to first order in T
        np.testing.assert_allclose(got - free, (1.0 - share) * (rubbing - free), rtol=0,
                                   atol=2e-3 * np.abs(rubbing - free).max())


def test_the_watchdog_stops_the_arm_after_the_missed_cycles(paper):
    """[I8] N consecutive cycles without a command: the arm stops (braked), as the robot says."""
    c = paper["b"].plant
    plant = plant_of(paper["b"], watchdog_cycles=20)
    x = np.asarray(c.x0, dtype=float)
    for k in range(5):
        x = plant.step(k * c.step_size, x, (1.0, 1.0))
    for k in range(5, 24):
        x = plant.step(k * c.step_size, x, (1.0, 1.0), fresh=False)
        assert plant.stopped is None
    x = plant.step(24 * c.step_size, x, (1.0, 1.0), fresh=False)
    assert plant.stopped and plant.stopped.startswith("communication_constraints_violation: 20 consecutive")
    held = plant.step(25 * c.step_size, x, (5.0, 5.0))
    np.testing.assert_array_equal(held[0::2], x[0::2])
    assert np.all(held[1::2] == 0.0)


def test_lost_commands_stop_an_offline_run_as_the_robot_reports_it(paper):
    scenario = paper["b"].with_params("plant_node", {"interface.enabled": True, "interface.command_loss": 0.5,
                                                     "interface.watchdog_cycles": 6, "interface.seed": 4,
                                                     "interface.watchdog_reason": "no commands"})
    run = run_offline(scenario, "afc", 20.0)
    assert run.diverged and run.message.startswith("robot stopped: no commands: 6 consecutive cycles")
    assert 0.0 < run.stopped_at < 20.0


def test_the_real_time_plant_counts_held_cycles_towards_the_watchdog(paper):
    """The plant's loop in real time: ticks whose command did not come are the robot's missed
    cycles; after watchdog_cycles of them the loop ends with the robot's reason, ERROR."""
    notes = []
    c = paper["b"].with_params("plant_node", {"mode": "realtime", "interface.enabled": True,
                                              "interface.watchdog_cycles": 3, "command_grace": 0.0}).plant
    loop = PlantLoop(build_plant(c), c.x0, c.loop, 2, notify=lambda kind, level, text: notes.append((level, text)))
    loop.start(0.0)
    loop.on_command((1.0, 1.0), 0.0)
    assert len(loop.on_tick(0.001)) == 1  # fresh
    for k in range(2):
        assert len(loop.on_tick(0.002 + k * 0.001)) == 1 and loop.stopped is None
    loop.on_tick(0.004)
    assert loop.stopped and "3 consecutive cycles" in loop.stopped
    assert loop.status(0.005)[0] == ERROR and loop.status(0.005)[1].startswith("robot stopped: ")
    assert (ERROR, f"robot stopped: {loop.stopped}; restart plant_node") in notes
    assert loop.on_tick(0.005) == [] and loop.on_command((1.0, 1.0), 0.005) is None  # ended for good


def test_the_plant_loop_publishes_what_the_robot_measures_and_keeps_the_truth(paper):
    c = paper["b"].with_params("plant_node", {"interface.enabled": True, "interface.position_resolution": 1e-3,
                                              "interface.velocity": "difference"}).plant
    loop = PlantLoop(build_plant(c), c.x0, c.loop, 2)
    first = loop.start(0.0)
    assert first.truth == tuple(c.x0) and first.x[0] == pytest.approx(0.5, abs=5e-4)
    s = loop.on_command((100.0, 50.0), 0.0)
    assert s.truth == tuple(loop.x) and s.x != s.truth
    assert max(abs(a - b) for a, b in zip(s.x[0::2], s.truth[0::2])) <= 5e-4
    assert loop.values()["interface"] == "custom"


def test_a_profile_reads_over_any_scenario(paper):
    """The shipped profiles: each builds over the paper's case (b) and the UR5, at its rate."""
    for name in ("franka", "ur_direct_torque", "encoder_1khz", "encoder_500hz"):
        for scenario in ("paper_b", "ur5"):
            s = load_scenario(SCENARIOS / f"{scenario}.yaml", layers=[PROFILES / f"{name}.yaml"])
            plant = build_plant(s.plant)
            assert isinstance(plant, RobotInterface) and plant.params.name == name
            assert s.control_period == pytest.approx(plant.step_size)
            assert s.reference.sample_period == pytest.approx(plant.step_size)
    ur = load_scenario(SCENARIOS / "ur5.yaml", layers=[PROFILES / "ur_direct_torque.yaml"])
    assert ur.controller.gravity_compensation and ur.control_period == pytest.approx(0.002)
    model = build_controller(ur.controller, "ct").model
    assert np.abs(model.gravity(ur.plant.x0[0::2])).max() == 0.0  # the robot compensates: the law's model has none


def test_behind_an_interface_without_a_watchdog_stopped_commands_still_give_zero_torque(paper):
    """on_command_timeout: zero in real time: the robot lets go (its active command becomes 0)."""
    c = paper["b"].with_params("plant_node", {"mode": "realtime", "interface.enabled": True, "command_grace": 0.0,
                                              "command_timeout": 0.05}).plant
    loop = PlantLoop(build_plant(c), c.x0, c.loop, 2)
    loop.start(0.0)
    loop.on_command((10.0, -10.0), 0.0)
    loop.on_tick(0.001)
    np.testing.assert_array_equal(loop.plant.torque, (10.0, -10.0))
    loop.on_tick(0.002)  # held: the robot keeps the last command
    np.testing.assert_array_equal(loop.plant.torque, (10.0, -10.0))
    loop.on_tick(0.2)  # commands stopped for command_timeout
    np.testing.assert_array_equal(loop.plant.torque, (0.0, 0.0))
    assert loop.counters.timeout_steps == 1 and loop.stopped is None
