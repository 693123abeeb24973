"""Real arms from their URDFs: the shipped scenarios run with every law, and afc's
per-joint rule base meets the targets.

ur5, panda and so101: over the last half (after the payload change), with the scenario's model
error in every model-based part, afc's RMS error is at most pd's (PD + gravity) and ct's on
every joint.  planar3 (the paper's full grid, 729 rules): every law tracks.  Whole 20 s runs,
the user's duration, and 120 s ones of afc (the whole-loop kernel), ideal and behind the
robots' profiles: a law that holds for 20 s may not for two minutes.
"""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, model_of_the_arm, run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics
from afc_ros.core.residual import design_inertia
from afc_ros.study.runs import simulate_run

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


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "so101"])
def test_afc_beats_pd_and_ct_on_every_joint_after_the_payload(runs, name):
    results = runs(name)
    for law, result in results.items():
        assert not result.diverged, (law, result.message)
    rms = {law: last_half_rms(r) for law, r in results.items()}
    assert all(np.all(rms["afc"] <= other) for other in rms.values()), rms
    assert np.all(rms["afc"] < 0.1), rms["afc"]  # and it tracks: mrad to cm on a 0.3 rad motion


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "ur5+ur_direct_torque", "panda+franka"])
def test_afc_holds_for_two_minutes(name):
    """120 s of afc, the payload held from 10 s: no stop, and the last half's RMS as small as
    the 20 s run's (a thin robust layer on a weakly inertial mode shows only after tens of
    seconds: the Panda through q2 = 0 stopped at 51 s, 13 s behind Franka's interface)."""
    arm, _, profile = name.partition("+")
    layers = [SCENARIOS.parent / "interfaces" / f"{profile}.yaml"] if profile else []
    scenario = load_scenario(SCENARIOS / f"{arm}.yaml", layers=layers)
    result = simulate_run(scenario, "afc", 120.0)
    assert not result.diverged, result.message
    assert len(result.t) == int(round(120.0 / scenario.control_period))
    assert np.all(last_half_rms(result) < 0.01), last_half_rms(result)


@pytest.mark.slow
def test_every_law_tracks_the_planar_three_link_arm(runs):
    for law, result in runs("planar3").items():
        assert not result.diverged, (law, result.message)
        assert np.all(last_half_rms(result) < 0.15), (law, last_half_rms(result))


@pytest.mark.slow
@pytest.mark.parametrize("urdf, rating", [("ur3_robot.urdf", 3.0), ("ur10_robot.urdf", 10.0)])
def test_the_ur5_file_carries_over_to_its_siblings(urdf, rating):
    """ur5.yaml with only the URDF and the datasheet's payload rating changed ([R9]), half the
    rating picked up at 10 s: afc tracks every joint to 2 cm RMS over the last half, below pd's
    and ct's (which the UR10 stops at its wrist's speed limit)."""
    path = f"package://example-robot-data/robots/ur_description/urdf/{urdf}"
    scenario = load_scenario(SCENARIOS / "ur5.yaml", overrides={
        "plant_node": {"urdf_file": path, "disturbance.payload.mass": rating / 2},
        "controller_node": {"urdf_file": path, "residual.payload_rating": rating}})
    results = {law: run_offline(scenario, law, 20.0) for law in LAWS}
    assert not results["afc"].diverged, results["afc"].message
    rms = {law: last_half_rms(r) if not r.diverged else np.full(6, np.inf) for law, r in results.items()}
    assert np.all(rms["afc"] < 0.02), rms["afc"]
    assert np.all(rms["afc"] <= rms["pd"]) and np.all(rms["afc"] <= rms["ct"]), rms


def test_the_design_inertia_holds_the_rated_load_at_the_tip():
    """[R9] on the UR5 (rating 5 kg at tool0): each joint's design inertia is M0_ii at home with
    a 5 kg point mass at the tip, and the gain K follows it; the last joint's is its own (the
    point mass sits on its axis), and a rating of 0 is the bare model's."""
    scenario = load_scenario(SCENARIOS / "ur5.yaml")
    params, model = scenario.controller.residual, model_of_the_arm(scenario.controller)
    assert params.payload_rating == 5.0 and model.tip_frame == "tool0"
    law = build_controller(scenario.controller)
    home = np.clip(law.center, *(np.asarray(v) for v in model.position_limits))
    bare = design_inertia(model, home, type(params)(**{**params.__dict__, "payload_rating": 0.0}))
    np.testing.assert_allclose(bare, np.diag(model.mass_matrix(home)), rtol=1e-12)
    expected = np.diag(model.with_payload("tool0", 5.0, 0.0).mass_matrix(home))
    np.testing.assert_allclose(law.inertia, expected, rtol=1e-12)
    np.testing.assert_allclose(law.gain, np.asarray(scenario.controller.afc.k0) * expected, rtol=1e-12)
    growth = law.inertia / bare
    assert np.all(growth >= 1.0 - 1e-12) and growth[5] == pytest.approx(1.0) and growth.max() > 2.0, growth
