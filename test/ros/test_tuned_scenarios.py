"""config/scenarios/paper_b_tuned.yaml, what afc_ros.tune found for the paper's case (b)
(config/studies/paper_b_tune.yaml), holds what doc/studies.md says of it: in the paper's
20 s run it beats exact-model computed torque on both joints (last-half RMS) with no more
peak torque than the paper's own settings, offline and through ROS in lockstep."""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics
from afc_ros.nodes.pipeline import run_pipeline

from support import SCENARIOS


def _metrics(result):
    assert not result.diverged, result.message
    return tracking_metrics(result.t, result.q, result.dq, result.qd, result.dqd, result.u)


@pytest.fixture(scope="module")
def offline():
    tuned, paper = load_scenario(SCENARIOS / "paper_b_tuned.yaml"), load_scenario(SCENARIOS / "paper_b.yaml")
    assert paper.controller.model_mass_scale == 1.0  # ct's model is the exact arm
    return {"tuned": run_offline(tuned, "afc", 20.0), "paper": run_offline(paper, "afc", 20.0),
            "ct": run_offline(paper, "ct", 20.0)}


def test_the_tuned_afc_beats_exact_computed_torque_on_both_joints(offline):
    tuned, paper, ct = (_metrics(offline[k]) for k in ("tuned", "paper", "ct"))
    for j in range(2):
        assert tuned["rms_error_last_half"][j] < ct["rms_error_last_half"][j], j
        assert tuned["rms_error_last_half"][j] < paper["rms_error_last_half"][j], j
    assert max(tuned["max_effort"]) <= max(paper["max_effort"])


def test_the_tuned_scenario_through_ros_in_lockstep_equals_offline(offline, tmp_path):
    """The nodes read the tuned file as the offline loop does: 5 s through ROS are the first 5 s
    of the offline run (20 s lockstep runs of other files: ros/test_pipeline.py)."""
    ros = run_pipeline(load_scenario(SCENARIOS / "paper_b_tuned.yaml"), 5.0, tmp_path / "bag").result
    reference = offline["tuned"]
    assert not ros.diverged, ros.message
    np.testing.assert_array_equal(ros.t, reference.t[:5000])
    assert np.abs(ros.x - reference.x[:5000]).max() <= 1e-9
    assert np.abs(ros.u - reference.u[:5000]).max() <= 1e-9
