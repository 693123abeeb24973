"""An arm from its URDF through ROS: the planar three-link arm (config/scenarios/planar3.yaml,
the paper's full grid of 729 rules) in lockstep through the nodes, recorded, equals the offline
loop sample for sample, and its bag carries the arm's description."""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.bag import reader as bag_reader
from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline

from support import CONFIG, SCENARIOS


@pytest.mark.parametrize("controller, seconds", [("afc", 20.0), ("ct", 5.0)])
def test_planar3_in_lockstep_through_ros_equals_offline(controller, seconds, tmp_path):
    """afc (its 729 rules) for the whole 20 s of a user's run, ct (the URDF model through the
    nodes) for 5: states, commands and the law's internals."""
    scenario = load_scenario(SCENARIOS / "planar3.yaml")
    ros = run_pipeline(scenario, seconds, tmp_path / "bag", controller=controller).result
    offline = run_offline(scenario, controller, seconds)
    assert not ros.diverged and not offline.diverged, ros.message
    assert ros.q.shape == (int(seconds * 1000), 3)
    np.testing.assert_array_equal(ros.t, offline.t)
    assert np.abs(ros.x - offline.x).max() <= 1e-9  # in practice 0.0
    assert np.abs(ros.u - offline.u).max() <= 1e-9
    for name in offline.internals:
        assert np.abs(ros.internals[name] - offline.internals[name]).max() <= 1e-9, name

    descriptions = [m.msg.data for m in bag_reader.BagReader(tmp_path / "bag").decoded(["/robot_description"])]
    assert descriptions == [(CONFIG / "urdf" / "planar3.urdf").read_text()]  # once, latched, the file's text
