"""The paper's two cases closed offline: tracking, comparison with PD, long-run boundedness.

Bounds are set from what the alternatives achieve on the same scenario, so that they fail
when the law is wrong rather than when it is merely noisy:
* matched PD leaves last-half RMS errors of 0.013-0.031 rad (both cases);
* the adaptive law must stay below 0.01 rad (0.57°) in the last half on every joint, and
  below PD on every joint, i.e. learn what PD cannot correct;
* a wrong sign, a missing fix or a broken Ĝ inverse gives errors of 0.1-1 rad or divergence.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant, run_offline
from afc_ros.configuration.files import PAPER_LITERAL_OVERRIDES, load_scenario
from afc_ros.core.metrics import tracking_metrics
from afc_ros.core.simulate import simulate
from afc_ros.core.tracking import ControlOutput
from afc_ros.errors import SimulationDiverged
from afc_ros.results.report import run_metrics

from support import CONFIG, SCENARIOS


def metrics(r):
    return tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)


@pytest.mark.parametrize("case", ["a", "b"])
def test_adaptive_law_tracks_and_beats_pd(case, paper_runs):
    afc, pd = metrics(paper_runs(case, "afc")), metrics(paper_runs(case, "pd"))
    assert not paper_runs(case, "afc").diverged
    for j in range(2):
        assert afc["rms_error_last_half"][j] < 0.01
        assert afc["max_error_last_half"][j] < 0.025
        assert afc["rms_error_last_half"][j] < pd["rms_error_last_half"][j]
    assert sum(afc["rms_error_last_half"]) < 0.6 * sum(pd["rms_error_last_half"])


def test_computed_torque_is_near_exact_without_disturbance(paper_runs):
    ct = metrics(paper_runs("a", "ct"))
    assert max(ct["rms_error_last_half"]) < 1e-4


def test_robust_term_matters_under_disturbance(paper):
    """Case (b) with the robust term off tracks measurably worse than with it on."""
    on = metrics(run_offline(paper["b"], "afc", 20.0))
    off_scenario = load_scenario(SCENARIOS / "paper_b.yaml", {"controller_node": {"afc.robust": False}})
    off = metrics(run_offline(off_scenario, "afc", 20.0))
    assert sum(on["rms_error_last_half"]) < 0.7 * sum(off["rms_error_last_half"])


@pytest.mark.slow
def test_case_b_stays_bounded_over_100_s(paper_runs):
    r = paper_runs("b", "afc", 100.0)
    assert not r.diverged
    e = np.abs(r.qd - r.q)
    late = r.t >= 20.0
    # The error does not grow: the last 20 s are no worse than 20-40 s (+20 % slack).
    window = lambda a, b: e[(r.t >= a) & (r.t < b)].max()
    assert window(80.0, 100.0) <= 1.2 * window(20.0, 40.0)
    assert e[late].max() < 0.025
    theta_f, theta_g = r.internals["theta_f_norm"], r.internals["theta_g_norm"]
    assert np.all(np.isfinite(theta_f)) and np.all(np.isfinite(theta_g))
    assert theta_f[late].max() < 5.0 and theta_g[late].max() < 50.0
    assert r.internals["min_sigma_g_hat"][late].min() >= 0.05 - 1e-9  # fix 3 holds all along
    assert np.abs(r.u[late]).max() < 100.0  # no chattering spikes after the transient


def test_paper_literal_case_b_is_detected_as_diverged():
    literal = load_scenario(SCENARIOS / "paper_b.yaml", {"controller_node": PAPER_LITERAL_OVERRIDES})
    r = run_offline(literal, "afc", 20.0)
    assert r.diverged
    assert "diverged at t =" in r.message
    assert np.all(np.isfinite(r.u[:-1]))  # recorded samples stay finite up to the trip
    assert r.internals["delta"][-1] < 0.0  # fix 2's failure mode: δ went negative


def test_paper_literal_case_a_is_stuck_at_the_dead_fixed_point():
    """θ_g(0) = 0 ⇒ u_c = 0 ⇒ θ_g' = 0 (fix 1): no torque at all, the arm never follows."""
    literal = load_scenario(SCENARIOS / "paper_a.yaml", {"controller_node": PAPER_LITERAL_OVERRIDES})
    r = run_offline(literal, "afc", 5.0)
    assert np.all(r.u == 0.0)
    assert max(metrics(r)["rms_error_last_half"]) > 0.5


def test_adaptive_law_copes_with_friction_noise_and_a_payload_change():
    """paper_b_harsh.yaml: case (b) + friction + seeded noise + heavier link 2 from t = 10 s."""
    s = load_scenario(SCENARIOS / "paper_b_harsh.yaml")
    afc, pd = metrics(run_offline(s, "afc", 20.0)), metrics(run_offline(s, "pd", 20.0))
    for j in range(2):
        assert afc["rms_error_last_half"][j] < 0.01
        assert afc["rms_error_last_half"][j] < pd["rms_error_last_half"][j]


def test_non_finite_effort_stops_the_run_without_recording_nan(paper):
    """A controller that emits NaN at tick 50: the run stops there, samples and metrics stay finite."""

    class Broken:
        n_joints, ticks = 2, 0

        def update(self, t, x, ref):
            self.ticks += 1
            return ControlOutput((float("nan") if self.ticks > 50 else 0.0, 0.0), {"delta": float("nan")})

        def reset(self):
            pass

    s = paper["a"]
    r = simulate(build_plant(s.plant), Broken(), s.reference.shape, s.plant.x0, 1.0, 1e-3)
    assert r.diverged and "effort is not finite" in r.message and len(r.t) == 50
    assert np.all(np.isfinite(r.u))
    doc = run_metrics(r, controller="broken", scenario="x", duration=1.0, joint_names=("a", "b"))
    assert all(v is not None for v in doc["rms_error"]) and doc["delta"] is None
    json.dumps(doc, allow_nan=False)


def limited(case: str, controller: float, plant: float):
    return load_scenario(SCENARIOS / f"paper_{case}.yaml", {"controller_node": {"effort_limit": [controller] * 2},
                                                            "plant_node": {"effort_limit": [plant] * 2}})


def test_saturated_adaptive_law_still_tracks(paper_runs):
    """Case (b) with 200 N m per joint (the unlimited law peaks at 1118 N m during learning):
    the torque never exceeds it, learning pauses while clamped, and tracking degrades gracefully."""
    r = run_offline(limited("b", 200.0, 200.0), "afc", 20.0)
    free = paper_runs("b", "afc")
    assert not r.diverged and np.abs(r.u).max() <= 200.0
    assert r.internals["saturated"].sum() > 10
    for j in range(2):
        assert metrics(r)["rms_error_last_half"][j] < 1.5 * metrics(free)["rms_error_last_half"][j]


def test_plant_limit_holds_whatever_the_controller_commands():
    """The plant's effort_limit is independent: a controller allowed 400 N m, actuators 150 N m."""
    r = run_offline(limited("b", 400.0, 150.0), "afc", 5.0)
    assert np.abs(r.u).max() <= 150.0  # the recorded effort is what the plant applied
    assert not r.diverged


def test_an_overflowing_integration_is_reported_never_returned(paper):
    """A finite but absurd torque overflows RK4: Plant.step raises SimulationDiverged (naming
    the time and the torque) instead of returning inf/NaN, and simulate() reports it."""
    s = paper["a"]
    plant = build_plant(s.plant)
    x0 = s.plant.x0
    with pytest.raises(SimulationDiverged, match=r"t = 0\.250 s under torque \[1e\+300, 0\] N m"):
        plant.step(0.25, x0, (1e300, 0.0))
    assert np.all(np.isfinite(plant.step(0.25, x0, (1e3, 0.0))))  # a large torque is no fault

    class Absurd:
        n_joints = 2

        def update(self, t, x, ref):
            return ControlOutput((1e300 if t >= 0.1 else 0.0, 0.0), {})

        def reset(self):
            pass

    r = simulate(plant, Absurd(), s.reference.shape, x0, 1.0, 1e-3, effort_bound=math.inf)
    assert r.diverged and re.match(r"diverged: .* t = 0\.100 s under torque \[1e\+300, 0\] N m", r.message)
    assert len(r.t) == 101 and np.all(np.isfinite(r.x))


class Delayed:
    """A law whose torque reaches the arm ``periods`` control periods late (a loop across
    processes: transport, scheduling, the plant's next step)."""

    def __init__(self, law, periods: int) -> None:
        self.law, self.n_joints = law, law.n_joints
        self.queue = [ControlOutput((0.0,) * law.n_joints, {})] * periods

    def update(self, t, x, ref):
        self.queue.append(self.law.update(t, x, ref))
        return self.queue.pop(0)

    def reset(self):
        self.law.reset()


def delayed_run(scenario, periods: int, duration: float = 6.0):
    return simulate(build_plant(scenario.plant), Delayed(build_controller(scenario.controller), periods),
                    scenario.reference.shape, scenario.plant.x0, duration,
                    scenario.control_period)


def test_loop_delay_margin_without_and_with_the_realtime_limits(paper):
    """Why config/realtime.yaml limits the torque: unlimited, the paper's law (case b, 1 kHz)
    tracks with one period of loop delay and diverges with two; with the file's 200 N m per
    joint it still tracks through ten periods (10 ms), degraded, not lost."""
    free = paper["b"]
    one = delayed_run(free, 1)
    assert not one.diverged and np.abs(one.q - one.qd)[one.t >= 3.0].max() < 0.01
    two = delayed_run(free, 2)
    assert two.diverged and two.t[-1] < 3.0, two.message
    realtime = load_scenario(SCENARIOS / "paper_b.yaml", layers=[CONFIG / "realtime.yaml"])
    assert realtime.controller.effort_limit == (200.0, 200.0) == realtime.plant.effort_limit  # one value: every joint
    for periods, bound in ((2, 0.02), (10, 0.1)):
        r = delayed_run(realtime, periods)
        e = np.abs(r.q - r.qd)[r.t >= 3.0].max()
        print(f"\n  loop delay {periods} ms, 200 N m: max |e| after 3 s {e:.4f} rad")
        assert not r.diverged and e < bound, (periods, e)
