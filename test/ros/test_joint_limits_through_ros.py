"""A real arm's joint limits through the nodes: the UR5 in lockstep, its elbow sent past its
upper limit (π), recorded.  With the controller's limit trip (trip.position_margin 0.05) the
controller trips first and says why on /diagnostics; without it the plant stops the arm at the
limit, says why on /diagnostics, and the run ends there, tick for tick as the offline run."""

from __future__ import annotations

import numpy as np

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline

from support import SCENARIOS

PAST_THE_ELBOW = """
plant_node:
  ros__parameters:
    initial_positions: [0.0, -1.0, 2.9, -1.0, 0.0, 0.0]
    initial_velocities: [0.0, 0.0, 0.4, 0.0, 0.0, 0.0]
controller_node:
  ros__parameters:
    controller_type: ct
    trip: {{position_margin: {margin}}}
reference_node:
  ros__parameters:
    offset: [0.0, -1.0, 2.9, -1.0, 0.0, 0.0]
    amplitude: [0.0, 0.0, 0.4, 0.0, 0.0, 0.0]
    phase: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
"""


def past_the_elbow(tmp_path, margin: float):
    """ur5.yaml with q_d,elbow = 2.9 + 0.4 sin t, which passes π at asin(0.6) = 0.64 s."""
    layer = tmp_path / "past_the_elbow.yaml"
    layer.write_text(PAST_THE_ELBOW.format(margin=margin))
    return load_scenario(SCENARIOS / "ur5.yaml", layers=[layer])


def test_the_controller_trips_before_the_limit_and_says_why(tmp_path):
    """The trip comes at the first state 0.05 rad short of π, named on /diagnostics with the
    joint and the limit (zero torque then lets the arm fall: the plant may stop it later)."""
    run = run_pipeline(past_the_elbow(tmp_path, 0.05), 1.0, tmp_path / "bag")
    trips = [e for e in run.metrics["errors_reported"] if e.startswith("/controller_node") and "tripped at t = " in e]
    assert len(trips) == 1, run.metrics["errors_reported"]
    assert "limit: elbow_joint at 3.09" in trips[0] and "within trip.position_margin 0.05 of its upper limit 3.14159" \
        in trips[0]
    elbow = run.result.q[:, 2]
    first = int(np.argmax(elbow >= np.pi - 0.05))
    assert f"tripped at t = {run.result.t[first]:.3f} s" in trips[0] and elbow[:first].max() < np.pi - 0.05


def test_without_the_trip_the_arm_stops_at_the_limit_as_offline(tmp_path):
    """The plant's stop: the run ends at the same tick as offline, the states equal, the
    reason (the joint past its limit) the run's."""
    scenario = past_the_elbow(tmp_path, 0.0)
    ros = run_pipeline(scenario, 2.0, tmp_path / "bag").result
    offline = run_offline(scenario, "ct", 2.0)
    assert offline.message.startswith("robot stopped: elbow_joint at 3.14")
    assert ros.diverged and "past its upper limit 3.14159 (the URDF's <limit>)" in ros.message, ros.message
    assert offline.message.split("robot stopped: ")[1] in ros.message
    assert len(ros.t) == len(offline.t) and 0.6 < ros.t[-1] < 0.8
    np.testing.assert_array_equal(ros.x, offline.x)
