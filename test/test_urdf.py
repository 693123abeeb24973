"""The arm from a URDF (afc_ros.core.urdf, Pinocchio) against the paper's closed-form arm.

config/urdf/paper_two_link.urdf describes the paper's arm; both models must give the same
accelerations everywhere and the same states at every tick of a whole run.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.core.arm import ArmParams, TwoLinkArm
from afc_ros.core.simulate import simulate
from afc_ros.core.urdf import UrdfArm, UrdfError

from conftest import CONFIG

PAPER_URDF = CONFIG / "urdf" / "paper_two_link.urdf"


@pytest.fixture(scope="module")
def urdf_arm() -> UrdfArm:
    return UrdfArm.from_file(PAPER_URDF)


def test_the_paper_urdf_has_the_closed_form_dynamics(urdf_arm):
    """[P3]-[P5]: the same M(q) and q'' at random states (gravity acts along −z, off the plane)."""
    arm = TwoLinkArm(ArmParams())
    assert urdf_arm.joint_names == ("joint1", "joint2") and urdf_arm.n_joints == 2
    rng = np.random.default_rng(7)
    for _ in range(500):
        q, dq, tau = rng.uniform(-3.0, 3.0, 2), rng.uniform(-5.0, 5.0, 2), rng.uniform(-50.0, 50.0, 2)
        np.testing.assert_allclose(urdf_arm.mass_matrix(q), arm.mass_matrix(q), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(urdf_arm.forward_dynamics(q, dq, tau), arm.forward_dynamics(q, dq, tau),
                                   rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("case", ["a", "b"])
def test_the_urdf_arm_follows_a_whole_run_tick_for_tick(urdf_arm, paper, case):
    """The closed loop of case (a) or (b) (its torque disturbance included) run with the
    closed-form plant; the URDF arm, given the same applied torque at every tick, is at the
    same state at every tick of the 20 s (1e-9)."""
    scenario = paper[case]
    plant_config = replace(scenario.plant, implementation="reference")
    plant = build_plant(plant_config)
    result = simulate(plant, build_controller(scenario.controller), scenario.reference.shape, plant_config.x0,
                      20.0, scenario.control_period)
    assert not result.diverged
    x, worst = result.x[0].copy(), 0.0
    for k in range(len(result.t) - 1):
        x = urdf_arm.step(result.t[k], x, result.u[k], plant.step_size, plant.substeps, plant.disturbance)
        worst = max(worst, float(np.max(np.abs(x - result.x[k + 1]))))
    assert worst < 1e-9, worst


def test_a_urdf_it_cannot_use_is_refused_with_the_reason(tmp_path):
    with pytest.raises(UrdfError, match="not a URDF"):
        UrdfArm("<robot name='x'><link name='a'/><joint name='j' type='revolute'></robot>", source="bad.urdf")
    continuous = PAPER_URDF.read_text().replace('name="joint2" type="revolute"', 'name="joint2" type="continuous"')
    with pytest.raises(UrdfError, match=r"joint2: JointModelRUBZ.*continuous joint is two coordinates"):
        UrdfArm(continuous)
    with pytest.raises(UrdfError, match="cannot read"):
        UrdfArm.from_file(tmp_path / "missing.urdf")
