"""The nodes in one process with real rclpy and DDS, recorded and analysed from the bag:
lockstep equality with the offline loop, determinism, real time, namespaces."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader

from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics
from afc_ros.nodes.pipeline import run_pipeline

from support import SCENARIOS, bag_diagnostics


def run(scenario, duration, bag, **kwargs):
    """The samples the analysis reads back from the run's bag."""
    result = run_pipeline(scenario, duration, bag, **kwargs).result
    return result


@pytest.fixture(scope="module")
def case_b_lockstep(paper, tmp_path_factory):
    """A user's 20 s lockstep run of case (b) through ROS, and a 5 s one for determinism (its
    samples must be the first 5 s of the other's), computed once for the module."""
    return [run(paper["b"], seconds, tmp_path_factory.mktemp("b") / f"run{i}") for i, seconds in enumerate((20.0, 5.0))]


def test_lockstep_reproduces_the_offline_simulation(case_b_lockstep, paper_runs):
    ros, offline = case_b_lockstep[0], paper_runs("b", "afc")
    assert not ros.diverged, ros.message
    assert len(ros.t) == len(offline.t) == 20000
    np.testing.assert_array_equal(ros.t, offline.t)
    assert np.abs(ros.q - offline.q).max() <= 1e-9  # the requirement; in practice 0.0
    assert np.abs(ros.dq - offline.dq).max() <= 1e-9
    assert np.abs(ros.u - offline.u).max() <= 1e-9
    np.testing.assert_array_equal(ros.qd, offline.qd)  # the reference node's samples are the offline ones
    for name in ("delta", "theta_f_norm", "theta_g_norm", "min_sigma_g_hat", "kappa"):
        assert np.abs(ros.internals[name] - offline.internals[name]).max() <= 1e-9, name


def test_lockstep_is_deterministic(case_b_lockstep):
    a, b = case_b_lockstep
    assert len(b.t) == 5000
    np.testing.assert_array_equal(a.x[:5000], b.x)
    np.testing.assert_array_equal(a.u[:5000], b.u)


def test_lockstep_tracks(case_b_lockstep):
    r = case_b_lockstep[0]
    m = tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)
    assert max(m["rms_error_last_half"]) < 0.01 and max(m["max_error_last_half"]) < 0.025


def test_realtime_mode_tracks_with_held_commands_counted(paper, capsys, tmp_path):
    """Paced by the wall clock: the controller answers the states as they come, not synchronised with the plant."""
    r = run(paper["b"], 4.0, tmp_path / "rt", mode="realtime", real_time_factor=1.0)
    assert not r.diverged, r.message
    assert len(r.t) > 0.99 * 4000  # a state, the next one and a reference sample for nearly every tick
    e = np.abs(r.qd - r.q)[r.t >= 2.0]
    assert e.max() < 0.05  # tracking survives the up-to-one-tick delays of an unsynchronised loop
    # paced by the wall clock: not faster (a stalled loop ends the run as diverged, checked above)
    assert r.wall_time_s >= 0.8 * 4.0, r.wall_time_s
    missing = int(np.isnan(r.internals["delta"]).sum())
    with capsys.disabled():
        print(f"\n  realtime 4 s: {missing} of {len(r.t)} ticks without a controller update, "
              f"max |e| after 2 s {e.max():.4f} rad, wall {r.wall_time_s:.2f} s")


def test_namespace_and_remapping(paper, tmp_path):
    """-r __ns:=/arm1 moves every topic (the recorder's too); a remapped joint_states topic still
    closes the loop and is recorded under its new name."""
    analysis = run_pipeline(paper["a"], 0.5, tmp_path / "ns",
                            ros_args=["-r", "__ns:=/arm1", "-r", "joint_states:=measured"])
    r, analysed = analysis.result, analysis.run
    assert not r.diverged and len(r.t) == 500
    assert analysed.state_topic == "/arm1/measured"
    assert analysed.internals_topic == "/arm1/controller_node/state"
    offline_start = load_scenario(SCENARIOS / "paper_a.yaml").plant.initial_positions
    assert tuple(r.q[0]) == offline_start
    with open(tmp_path / "ns" / "frames.mcap", "rb") as f:  # the arm drawn from the moved topics
        summary = make_reader(f).get_summary()
    counts = {c.topic: summary.statistics.channel_message_counts.get(i, 0) for i, c in summary.channels.items()}
    assert counts["/arm1/robot_description"] == 1 and counts["/tf"] == 51


def test_one_point_per_reference_message_does_not_starve_the_controller(tmp_path):
    """publish_rate 1000 Hz with a 20-point horizon: every message carries a single new point."""
    text = (SCENARIOS / "paper_a.yaml").read_text().replace(
        "reference_node:\n  ros__parameters:\n", "reference_node:\n  ros__parameters:\n    publish_rate: 1000.0\n")
    path = tmp_path / "fast_reference.yaml"
    path.write_text(text)
    r = run(load_scenario(path), 0.5, tmp_path / "bag")
    assert not r.diverged, r.message
    assert len(r.t) == 500 and not np.isnan(r.qd).any()


def test_effort_limits_in_lockstep_match_offline_and_are_counted(tmp_path):
    """Controller limit 200 N m, actuators 150 N m: the ROS loop still equals the offline loop
    sample for sample, and both nodes count their clamped ticks on /diagnostics."""
    from afc_ros.results.analysis import BagRun
    from afc_ros.configuration.build import run_offline

    text = (SCENARIOS / "paper_b.yaml").read_text()
    text = text.replace("plant_node:\n  ros__parameters:\n", "plant_node:\n  ros__parameters:\n"
                        "    effort_limit: [150.0, 150.0]\n")
    text = text.replace("controller_node:\n  ros__parameters:\n", "controller_node:\n  ros__parameters:\n"
                        "    effort_limit: [200.0, 200.0]\n")
    path = tmp_path / "limited.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    r = run(scenario, 3.0, tmp_path / "bag")
    offline = run_offline(scenario, "afc", 3.0)
    np.testing.assert_array_equal(r.x, offline.x)
    np.testing.assert_array_equal(r.u, offline.u)
    assert np.abs(r.u).max() == 150.0
    np.testing.assert_array_equal(r.internals["saturated"], offline.internals["saturated"])
    diag = bag_diagnostics(tmp_path / "bag")
    assert int(diag["/controller_node"]["saturated ticks"]) > 0
    assert int(diag["/plant_node"]["saturated steps"]) > 0
    assert BagRun(tmp_path / "bag").conflicts == 0


def test_the_reference_implementation_runs_the_same_loop_through_ros(paper_runs, tmp_path):
    """implementation: reference for plant and controller (a second --params-file): the nodes
    run the numpy code and reproduce the compiled offline run to rounding."""
    layer = tmp_path / "reference.yaml"
    layer.write_text("plant_node:\n  ros__parameters:\n    implementation: reference\n"
                     "controller_node:\n  ros__parameters:\n    implementation: reference\n")
    scenario = load_scenario(SCENARIOS / "paper_b.yaml", layers=[layer])
    ros, offline = run(scenario, 2.0, tmp_path / "ref"), paper_runs("b", "afc")
    assert not ros.diverged, ros.message
    n = len(ros.t)
    assert n == 2000
    assert np.abs(ros.q - offline.q[:n]).max() <= 1e-9 and np.abs(ros.u - offline.u[:n]).max() <= 1e-9
    assert np.abs(ros.internals["delta"] - offline.internals["delta"][:n]).max() <= 1e-9
    diagnostics = bag_diagnostics(tmp_path / "ref")
    assert diagnostics["/plant_node"]["numerics"] == diagnostics["/controller_node"]["numerics"] == "reference"
