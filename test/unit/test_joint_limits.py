"""A real arm's joint limits: where the plant stops the arm, and the controller's trip before them.

Past a URDF's position or velocity <limit> a real arm's protective stop brakes it and the run
ends (the plant, core.plant.Plant.limit_stop, behind a robot's interface too); the controller
trips a margin before (protocol.controller, trip.position_margin / trip.velocity_margin), with
the joint and the limit in its reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.configuration.build import build_controller, build_plant, controller_limits, run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.interface import InterfaceParams, RobotInterface
from afc_ros.core.plant import Plant
from afc_ros.core.reference import SampledTrajectory
from afc_ros.core.urdf import UrdfArm
from afc_ros.errors import ParameterError
from afc_ros.protocol.controller import ControllerLoop
from afc_ros.protocol.status import ERROR

from support import SCENARIOS
from support.urdfs import robots, turntable

MS = 1_000_000


def push(plant, torque: float, seconds: float):
    """Step ``plant`` from rest at 0 under a constant torque until it stops or ``seconds`` pass:
    (the time stepped to, the last state)."""
    x, t = np.zeros(2), 0.0
    for k in range(int(round(seconds * 1e3))):
        x = plant.step(k * 1e-3, x, [torque])
        t = (k + 1) * 1e-3
        if plant.stopped:
            break
    return t, x


def test_the_arm_stops_at_its_position_limit_and_stays_there():
    """1 N m on 1 kg m² from rest: q = t²/2 reaches the upper limit 1 rad at √2 s. The arm is
    stopped at the first period past it, braked at exactly 1 rad, at rest, the joint and the
    limit named; later steps leave it there whatever the torque."""
    arm = turntable(1.0, lower=-2.0, upper=1.0)
    plant = Plant(arm, 1e-3, 2, limits=arm.joint_limits)
    t, x = push(plant, 1.0, 3.0)
    assert t == pytest.approx(np.sqrt(2.0), abs=1.5e-3) and tuple(x) == (1.0, 0.0)
    assert plant.stopped.startswith("spin at 1.00") and "past its upper limit 1 (the URDF's <limit>)" in plant.stopped
    assert plant.stopped.endswith(f"the arm stopped at t = {t:.3f} s")
    assert tuple(plant.step(t, x, [-5.0])) == (1.0, 0.0)


def test_the_arm_stops_past_its_velocity_limit_and_without_limits_moves_on():
    """20 N m on 1 kg m²: q' = 20 t passes the 10 rad/s limit at 0.5 s, where the arm stops;
    without limits (plant_node.joint_limits false) the same push runs the whole second."""
    arm = turntable(1.0, velocity=10.0)
    plant = Plant(arm, 1e-3, 2, limits=arm.joint_limits)
    t, x = push(plant, 20.0, 1.0)
    assert t == pytest.approx(0.5, abs=1.5e-3) and x[1] == 0.0 and abs(x[0] - 2.5) < 0.03
    assert "spin at 10" in plant.stopped and "past its velocity limit 10/s" in plant.stopped
    free = Plant(arm, 1e-3, 2)
    t, x = push(free, 20.0, 1.0)
    assert t == 1.0 and free.stopped is None and x[1] == pytest.approx(20.0)


def test_a_robot_interface_stops_the_arm_at_its_limit_too():
    """Behind a robot's interface (3 ms of latency) the plant's rule stops the arm: the same
    limit, the interface's ``stopped`` the reason (what simulate and plant_node read)."""
    arm = turntable(1.0, lower=-2.0, upper=1.0)
    robot = RobotInterface(Plant(arm, 1e-3, 2, limits=arm.joint_limits), InterfaceParams(latency=0.003))
    t, x = push(robot, 1.0, 3.0)
    assert t == pytest.approx(np.sqrt(2.0) + 0.003, abs=1.5e-3) and tuple(x) == (1.0, 0.0)
    assert "past its upper limit 1" in robot.stopped


def test_a_continuous_joint_has_no_position_limit():
    """The Kinova Jaco 2's continuous joints 1, 4 and 6 have none (∓inf), its others the URDF's."""
    arm = UrdfArm.from_file(robots() / "kinova_description/robots/kinova.urdf")
    limits = arm.joint_limits
    free = [name for name, low, high in zip(limits.names, limits.lower, limits.upper) if low == -np.inf == -high]
    assert free == list(arm.continuous) and len(free) == 3
    x = np.zeros(2 * arm.n_joints)
    x[0::2] = [0.5 * (a + b) if np.isfinite(a) else 0.0 for a, b in zip(limits.lower, limits.upper)]
    x[0] = 20.0  # three turns and more
    assert limits.violation(1.0, x) is None


def test_a_short_joint_has_no_position_trip():
    """The Panda with its fingers moving: their 4 cm range is narrower than twice the 0.05
    margin, so a finger anywhere in it does not trip; a wrist 0.03 rad from its limit does."""
    arm = UrdfArm.from_file(robots() / "panda_description/urdf/panda.urdf")
    limits = arm.joint_limits
    x = np.zeros(2 * arm.n_joints)
    x[0::2] = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0, 0.02, 0.001]
    assert limits.trip_reason(x, 0.05, 0.05) is None
    x[12] = 2.8973 - 0.03  # panda_joint7
    assert "panda_joint7 at 2.8673, within trip.position_margin 0.05 of its upper limit 2.8973" in \
        limits.trip_reason(x, 0.05, 0.05)


@pytest.fixture(scope="module")
def ur5():
    return load_scenario(SCENARIOS / "ur5.yaml")


def test_an_offline_run_past_a_limit_ends_there_as_the_robot_stops(ur5):
    """The UR5 asked to swing its elbow to 3.3 rad (its limit π): the run ends at the stop, the
    elbow braked at π, the reason in the result; with joint_limits false it runs through."""
    past = ur5.with_params("reference_node", {"offset": [0.0, -1.0, 2.9, -1.0, 0.0, 0.0],
                                              "amplitude": [0.0, 0.0, 0.4, 0.0, 0.0, 0.0], "phase": [0.0] * 6})
    with pytest.raises(ParameterError, match=r"plant_node\.initial_positions / initial_velocities: elbow_joint at "
                                             r"3\.3, past its upper limit 3\.14159 .*start inside the limits"):
        build_plant(past.with_params("plant_node", {"initial_positions": [0.0, -1.0, 3.3, -1.0, 0.0, 0.0]}).plant)
    start = past.reference.shape.sample(0.0)
    past = past.with_params("plant_node", {"initial_positions": list(start.q), "initial_velocities": list(start.dq)})
    stopped = run_offline(past, "ct", 3.0)
    assert stopped.diverged and stopped.message.startswith("robot stopped: elbow_joint at 3.14")
    assert "past its upper limit 3.14159 (the URDF's <limit>)" in stopped.message
    assert 0.5 < stopped.t[-1] < 2.0  # q_d reaches π at t = asin(0.6) = 0.64 s
    through = run_offline(past.with_params("plant_node", {"joint_limits": False}), "ct", 3.0)
    assert not through.diverged and through.q[:, 2].max() > 3.25


def test_the_controller_trips_a_margin_before_a_limit_with_the_reason(ur5):
    """controller_node with the UR5's limits: a state 0.03 rad inside the elbow's upper limit
    (margin 0.05) trips it, zero torque, ERROR naming the joint and the limit; a wrist at 97 %
    of its speed limit trips the speed check (margin 0.05); with both margins 0 nothing trips."""
    def loop(**trip) -> ControllerLoop:
        c = ur5.with_params("controller_node", {f"trip.{k}": v for k, v in trip.items()}).controller
        notes = []
        made = ControllerLoop(build_controller(c), c.loop, 6, notify=lambda *note: notes.append(note),
                              limits=controller_limits(c))
        made.on_reference(_hold(ur5), 0.0)
        return made

    near = np.zeros(12)
    near[0::2] = [0.0, -1.0, np.pi - 0.03, -1.0, 0.0, 0.0]
    tripping = loop()
    command = tripping.on_state(0, tuple(near), 0.0)
    assert command.effort == (0.0,) * 6 and tripping.counters.trips == 1
    assert "limit: elbow_joint at 3.11159, within trip.position_margin 0.05 of its upper limit 3.14159" \
        in tripping.tripped
    assert tripping.status(0.0, 0)[0] == ERROR

    fast = np.zeros(12)
    fast[0::2] = [0.0, -1.0, 1.0, -1.0, 0.0, 0.0]
    fast[11] = 0.97 * 3.2
    speeding = loop()
    speeding.on_state(0, tuple(fast), 0.0)
    assert "wrist_3_joint at 3.104/s, beyond 95% of its velocity limit 3.2/s" in speeding.tripped

    off = loop(position_margin=0.0, velocity_margin=0.0)
    assert off.on_state(0, tuple(near), 0.0).effort != (0.0,) * 6 and off.tripped is None


def _hold(scenario) -> SampledTrajectory:
    """A reference that holds the scenario's start for 20 ms, as a reference node sends it."""
    q = tuple(scenario.plant.x0[0::2])
    stamps = [k * MS for k in range(21)]
    return SampledTrajectory(stamps, [q] * 21, [(0.0,) * 6] * 21, [(0.0,) * 6] * 21)
