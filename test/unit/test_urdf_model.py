"""The arm from a URDF (afc_ros.core.urdf, Pinocchio) against the paper's closed-form arm.

config/urdf/paper_two_link.urdf describes the paper's arm; both models must give the same
accelerations everywhere and the same states at every tick of a whole run.  On real arms'
URDFs (example-robot-data) Pinocchio is checked against MuJoCo, an independent engine.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant
from afc_ros.core.arm import ArmParams, TwoLinkArm
from afc_ros.core.baselines import ComputedTorqueController, PdController
from afc_ros.core.reference import SinusoidReference
from afc_ros.core.simulate import simulate
from afc_ros.core.urdf import GRAVITY, UrdfArm
from afc_ros.errors import UrdfError

from support import CONFIG
from support.urdfs import assert_same_dynamics, inertial_only, robots

PAPER_URDF = CONFIG / "urdf" / "paper_two_link.urdf"


@pytest.fixture(scope="module")
def urdf_arm() -> UrdfArm:
    return UrdfArm.from_file(PAPER_URDF)


def test_the_paper_urdf_has_the_closed_form_dynamics(urdf_arm):
    """[P3]-[P5]: the same M(q) and q'' at random states (gravity acts along −z, off the plane)."""
    arm = TwoLinkArm(ArmParams())
    assert urdf_arm.joint_names == ("joint1", "joint2") and urdf_arm.n_joints == 2
    assert_same_dynamics(urdf_arm, arm, np.random.default_rng(7), 500, rtol=1e-11)


@pytest.mark.slow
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
    planar = PAPER_URDF.read_text().replace('name="joint2" type="revolute"', 'name="joint2" type="planar"')
    with pytest.raises(UrdfError, match=r"more than one degree of freedom \(joint2: JointModelPlanar\).*fix the base"):
        UrdfArm(planar)
    with pytest.raises(UrdfError, match="cannot read"):
        UrdfArm.from_file(tmp_path / "missing.urdf")


@pytest.mark.parametrize("path", ["ur_description/urdf/ur5_robot.urdf", "panda_description/urdf/panda.urdf",
                                  "so_arm_description/urdf/so101.urdf"])
def test_pinocchio_and_mujoco_agree_on_real_arms(path):
    """Forward dynamics of the UR5 (6 joints), the Panda (7 + 2 fingers) and the SO-101 (6):
    UrdfArm (Pinocchio's ABA) against MuJoCo, an independent engine, on the same URDF, with
    gravity, at 200 random states inside the joint limits (relative to the largest q'')."""
    urdf = inertial_only((robots() / path).read_text())
    arm = UrdfArm(urdf, source=path)
    engine = mujoco.MjModel.from_xml_string(urdf)
    engine.opt.gravity[:] = GRAVITY
    engine.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_CONTACT
    engine.dof_damping[:] = engine.dof_armature[:] = engine.dof_frictionloss[:] = 0.0  # the URDF's ABA has none
    data = mujoco.MjData(engine)
    joints = [engine.joint(name) for name in arm.joint_names]
    qpos, dof = [int(j.qposadr[0]) for j in joints], [int(j.dofadr[0]) for j in joints]
    low, high = arm.model.lowerPositionLimit, arm.model.upperPositionLimit
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(low, high)
        dq, tau = rng.uniform(-1.0, 1.0, arm.n_joints), rng.uniform(-5.0, 5.0, arm.n_joints)
        data.qpos[qpos], data.qvel[dof], data.qfrc_applied[dof] = q, dq, tau
        mujoco.mj_forward(engine, data)
        ours = arm.forward_dynamics(q, dq, tau)
        worst = max(worst, float(np.max(np.abs(ours - data.qacc[dof])) / max(1.0, float(np.max(np.abs(ours))))))
    assert worst < 1e-9, worst


@pytest.fixture(scope="module")
def ur5() -> UrdfArm:
    return UrdfArm(inertial_only((robots() / "ur_description/urdf/ur5_robot.urdf").read_text()), source="ur5")


def closed_loop(arm: UrdfArm, law, reference: SinusoidReference, seconds: float) -> float:
    """The law on the arm at 1 kHz (10 RK4 sub-steps), from the reference's state at t = 0;
    the largest |e| over the run."""
    start = reference.sample(0.0)
    x = np.empty(2 * arm.n_joints)
    x[0::2], x[1::2] = start.q, start.dq
    worst = 0.0
    for k in range(int(round(seconds * 1000))):
        t = k * 1e-3
        ref = reference.sample(t)
        worst = max(worst, float(np.max(np.abs(np.asarray(ref.q) - x[0::2]))))
        x = arm.step(t, x, law.update(t, x, ref).effort, 1e-3, 10)
    return worst


class WithoutGravity:
    """A model of ``arm`` that knows everything but g(q)."""

    def __init__(self, arm: UrdfArm) -> None:
        self.arm, self.n_joints, self.home = arm, arm.n_joints, arm.home

    def mass_matrix(self, q):
        return self.arm.mass_matrix(q)

    def inverse_dynamics(self, q, dq, ddq):
        return self.arm.inverse_dynamics(q, dq, ddq) - self.arm.gravity(q)

    def gravity(self, q):
        return np.zeros(self.n_joints)


def test_computed_torque_with_the_exact_urdf_model_tracks_the_ur5(ur5):
    """[C5] with Pinocchio's inverse dynamics (gravity included) on the UR5 itself, every joint
    moving: the error is only the zero-order hold's (the torque is exact at the ticks, held
    over the 1 ms between); the same law without g(q) loses the arm by a hundred times more."""
    q0 = (0.0, -1.2, 1.5, -1.8, -1.57, 0.0)
    reference = SinusoidReference((0.3,) * 6, (1.0,) * 6, tuple(0.5 * i for i in range(6)), q0)
    assert np.max(np.abs(ur5.gravity(q0))) > 10.0  # gravity matters here
    exact = closed_loop(ur5, ComputedTorqueController(ur5, (30.0,) * 6, (5.0,) * 6), reference, 1.0)
    blind = closed_loop(ur5, ComputedTorqueController(WithoutGravity(ur5), (30.0,) * 6, (5.0,) * 6), reference, 1.0)
    assert exact < 1e-4 and blind > 100 * exact, (exact, blind)


def test_pd_with_gravity_compensation_holds_the_ur5_still(ur5):
    """THEORY §2's PD with g(q) from the URDF model holds a pose exactly; the same gains without
    it sag (the gains, matched at q = 0, are stiff, but a steady error remains)."""
    q0 = (0.0, -1.2, 1.5, -1.8, -1.57, 0.0)
    still = SinusoidReference((0.0,) * 6, (1.0,) * 6, (0.0,) * 6, q0)
    law = PdController(ur5, (30.0,) * 6, (5.0,) * 6)
    assert closed_loop(ur5, law, still, 0.5) < 1e-9
    assert closed_loop(ur5, PdController(WithoutGravity(ur5), (30.0,) * 6, (5.0,) * 6), still, 0.5) > 1e-3
