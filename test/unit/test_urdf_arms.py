"""Real arms from their URDFs: the shipped scenarios run with every law, and afc's
per-joint rule base meets the targets.

ur5, panda and so101: over the last half (after the payload change), with the scenario's model
error in every model-based part, afc's RMS error is at most pd's (PD + gravity) and ct's on
every joint, or the arm stops the law at its limits (pd on the Panda).  planar3 (the paper's
full grid, 729 rules): every law tracks.  Whole 20 s runs, the user's duration.
"""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics

from support import SCENARIOS

LAWS = ("afc", "pd", "ct")


def last_half_rms(result) -> np.ndarray:
    metrics = tracking_metrics(result.t, result.q, result.dq, result.qd, result.dqd, result.u)
    return np.asarray(metrics["rms_error_last_half"])


@pytest.fixture(scope="module")
def runs():
    cache = {}

    def get(name: str) -> dict:
        if name not in cache:
            scenario = load_scenario(SCENARIOS / f"{name}.yaml")
            cache[name] = {law: run_offline(scenario, law, 20.0) for law in LAWS}
        return cache[name]

    return get


#: Runs the arm itself stops (its joints' limits, decision 0073), and why.  On the Panda pd's
#: independent-joint gains drive joints 1 and 3, nearly coaxial at this pose, into a chatter at
#: the effort limit (±87 N m) whose speed passes joint 1's limit within 0.05 s: a real Panda's
#: reflex stops it there.
STOPPED = {"panda": {"pd": "robot stopped: panda_joint1 at 2.2"}}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "so101"])
def test_afc_beats_pd_and_ct_on_every_joint_after_the_payload(runs, name):
    """A law the arm stops has lost; the others are compared over the last half."""
    results, stops = runs(name), STOPPED.get(name, {})
    for law, result in results.items():
        assert result.diverged == (law in stops) and result.message.startswith(stops.get(law, "")), \
            (law, result.message)
    rms = {law: last_half_rms(r) for law, r in results.items() if law not in stops}
    assert all(np.all(rms["afc"] <= other) for other in rms.values()), rms
    assert np.all(rms["afc"] < 0.1), rms["afc"]  # and it tracks: mrad to cm on a 0.3 rad motion


@pytest.mark.slow
def test_every_law_tracks_the_planar_three_link_arm(runs):
    for law, result in runs("planar3").items():
        assert not result.diverged, (law, result.message)
        assert np.all(last_half_rms(result) < 0.15), (law, last_half_rms(result))
