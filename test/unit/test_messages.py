"""The message parsers every node trusts: each malformed input is refused with its reason.

Real generated message classes, no DDS: what a node does with a message before any law sees it.
"""

from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from afc_ros.errors import Rejected
from afc_ros.protocol.messages import command_to_effort, joint_state_sample, joint_state_to_x, trajectory_to_sampled
from afc_ros.protocol.outgoing import ns_to_stamp

JOINTS = ["joint1", "joint2"]


def state(name=("joint1", "joint2"), position=(0.5, 0.25), velocity=(0.1, 0.2), effort=(), t_ns=1_000_000):
    msg = JointState(name=list(name), position=list(position), velocity=list(velocity), effort=list(effort))
    msg.header.stamp = ns_to_stamp(t_ns)
    return msg


def test_joint_state_in_the_nodes_order_even_when_reordered():
    assert joint_state_to_x(state(), JOINTS) == (1_000_000, (0.5, 0.1, 0.25, 0.2))
    swapped = state(name=("joint2", "joint1"), position=(0.25, 0.5), velocity=(0.2, 0.1))
    assert joint_state_to_x(swapped, JOINTS) == (1_000_000, (0.5, 0.1, 0.25, 0.2))  # reordered by name


def test_a_joint_state_of_a_larger_robot_gives_our_joints_by_name():
    """joint_state_broadcaster publishes every joint of the robot: ours are taken by name, the
    others ignored, even when their values are not finite (a gripper without velocity)."""
    names = ("base", "shoulder", "joint2", "joint1", "wrist", "gripper")
    msg = state(name=names, position=(9.0, 8.0, 0.25, 0.5, 7.0, 6.0), velocity=(1.0, 1.0, 0.2, 0.1, 1.0, math.nan),
                effort=(0.0, 0.0, -2.0, 3.0, 0.0, math.nan))
    assert joint_state_to_x(msg, JOINTS) == (1_000_000, (0.5, 0.1, 0.25, 0.2))
    assert joint_state_sample(msg, JOINTS).effort == (3.0, -2.0)  # the analysis reads it the same way


@pytest.mark.parametrize("msg,reason", [
    (state(position=(math.nan, 0.0)), "non-finite state"),
    (state(velocity=(0.0, math.inf)), "non-finite state"),
    (state(position=(0.5,)), "array lengths differ from the names"),
    (state(velocity=()), "missing velocity"),
    (state(name=("joint1", "elbow")), "missing joint joint2"),
    (state(name=("joint1", "joint1")), "duplicate joint names"),
    (state(name=("joint1",), position=(0.5,), velocity=(0.1,)), "missing joint joint2"),
    (state(name=("a", "joint1", "joint2", "a"), position=(0.0,) * 4, velocity=(0.0,) * 4), "duplicate joint names"),
    (state(name=("a", "joint1", "joint2"), position=(0.0, math.nan, 0.0), velocity=(0.0,) * 3), "non-finite state"),
    (state(position=[0.0] * 1_000_000), "oversized message"),
])
def test_joint_state_rejections(msg, reason):
    with pytest.raises(Rejected, match=f"^{reason}$"):
        joint_state_to_x(msg, JOINTS)


@pytest.mark.parametrize("data,reason", [
    ([1.0], "wrong command length"),
    ([1.0, 2.0, 3.0], "wrong command length"),
    ([math.nan, 0.0], "non-finite command"),
    ([0.0, -math.inf], "non-finite command"),
    ([0.0] * 1_000_000, "wrong command length"),
])
def test_command_rejections(data, reason):
    with pytest.raises(Rejected, match=f"^{reason}$"):
        command_to_effort(Float64MultiArray(data=data), 2)
    assert command_to_effort(Float64MultiArray(data=[1.5, -2.0]), 2) == (1.5, -2.0)


def trajectory(names=("joint1", "joint2"), points=None):
    msg = JointTrajectory(joint_names=list(names))
    msg.header.stamp = ns_to_stamp(0)
    msg.points = points if points is not None else [
        JointTrajectoryPoint(positions=[0.1 * k, 0.2 * k], velocities=[1.0, 1.0], accelerations=[0.0, 0.0],
                             time_from_start=Duration(sec=0, nanosec=k * 1_000_000)) for k in range(3)]
    return msg


def point(positions=(0.0, 0.0), velocities=(0.0, 0.0), accelerations=(0.0, 0.0), ns=0):
    return JointTrajectoryPoint(positions=list(positions), velocities=list(velocities),
                                accelerations=list(accelerations), time_from_start=Duration(sec=0, nanosec=ns))


def test_reference_reordered_by_name():
    swapped = trajectory(names=("joint2", "joint1"))
    sampled = trajectory_to_sampled(swapped, JOINTS)
    assert sampled.sample(2_000_000).q == (0.4, 0.2)


@pytest.mark.parametrize("msg,reason", [
    (trajectory(points=[point(positions=(math.nan, 0.0))]), "non-finite reference"),
    (trajectory(points=[point(velocities=(math.inf, 0.0))]), "non-finite reference"),
    (trajectory(points=[point(positions=(0.0,))]), "point without a position for every joint"),
    (trajectory(points=[point(velocities=())]), "accelerations without velocities"),
    (trajectory(points=[point(velocities=(0.0,), accelerations=())]),
     "velocities or accelerations for some joints only"),
    (trajectory(points=[point(), point(accelerations=(), ns=1_000_000)]), "points that differ in what they carry"),
    (trajectory(points=[]), "no points"),
    (trajectory(names=("joint1",)), "wrong number of joints"),
    (trajectory(names=("joint1", "wrist")), "unknown joint names"),
    (trajectory(points=[point(ns=2_000_000), point(ns=1_000_000)]), "point times not increasing"),
    (trajectory(points=[point(ns=k) for k in range(100_001)]), "oversized message"),
])
def test_reference_rejections(msg, reason):
    with pytest.raises(Rejected, match=f"^{reason}"):
        trajectory_to_sampled(msg, JOINTS)


def positions_only(times_ns, positions, stamp_ns=0):
    msg = JointTrajectory(joint_names=list(JOINTS))
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.points = [JointTrajectoryPoint(positions=list(q), time_from_start=Duration(sec=t // 10**9, nanosec=t % 10**9))
                  for t, q in zip(times_ns, positions)]
    return msg


def test_positions_only_points_get_the_derivatives_of_a_cubic_spline():
    """JTC accepts positions only; so does the controller: q' and q'' from the spline through
    the points.  Through samples of sin t, the spline's derivatives are those of sin t."""
    times = [k * 50_000_000 for k in range(41)]  # 2 s every 50 ms
    msg = positions_only(times, [(math.sin(t * 1e-9), 0.5 * math.sin(t * 1e-9)) for t in times])
    sampled = trajectory_to_sampled(msg, JOINTS)
    for t in times[5:-5]:
        s = sampled.sample(t)
        assert s.dq[0] == pytest.approx(math.cos(t * 1e-9), abs=1e-4)
        assert s.ddq[0] == pytest.approx(-math.sin(t * 1e-9), abs=2e-3)
        assert s.dq[1] == pytest.approx(0.5 * math.cos(t * 1e-9), abs=1e-4)


def test_two_points_are_a_line_and_one_point_is_a_set_point():
    line = trajectory_to_sampled(positions_only([0, 500_000_000], [(0.0, 1.0), (1.0, 1.0)]), JOINTS)
    assert line.sample(250_000_000) == ((0.5, 1.0), (2.0, 0.0), (0.0, 0.0))
    hold = trajectory_to_sampled(positions_only([0], [(0.3, -0.3)]), JOINTS)
    assert hold.sample(0) == ((0.3, -0.3), (0.0, 0.0), (0.0, 0.0))


def test_a_planners_trajectory_holds_its_last_point_and_a_horizon_does_not():
    """From a volatile publisher (``now`` given) the last point is held at rest once passed, as
    joint_trajectory_controller holds it: a set point stays a set point.  The reference node's
    latched horizons do not hold: a state past one waits for the next horizon."""
    msg = positions_only([0, 10**9], [(0.0, 0.0), (1.0, 0.5)])
    held = trajectory_to_sampled(msg, JOINTS, now_ns=5 * 10**9)
    assert held.sample(60 * 10**9) == ((1.0, 0.5), (0.0, 0.0), (0.0, 0.0))
    assert held.sample(4 * 10**9) is None  # before it starts: nothing
    assert trajectory_to_sampled(msg, JOINTS).sample(2 * 10**9) is None


def test_spline_derivatives_keep_their_precision_on_wall_clock_stamps():
    """Stamps of ~1.8e18 ns as float seconds keep only ~0.2 us: the spline works from the first point."""
    t0 = 1_797_000_000_123_456_789
    times = [k * 1_000_000 for k in range(200)]  # 1 ms points
    msg = positions_only(times, [(math.sin(t * 1e-9), 0.0) for t in times], stamp_ns=t0)
    s = trajectory_to_sampled(msg, JOINTS)
    assert s.sample(t0 + 100_000_000).ddq[0] == pytest.approx(-math.sin(0.1), abs=1e-3)


def test_positions_and_velocities_give_accelerations_from_the_hermite_spline():
    msg = positions_only([0, 10**9], [(0.0, 0.0), (1.0, 0.0)])
    for p, v in zip(msg.points, ((0.0, 0.0), (0.0, 0.0))):
        p.velocities = list(v)
    s = trajectory_to_sampled(msg, JOINTS)
    # the Hermite cubic from rest to rest over 1 s: q'' = 6 at the start, -6 at the end
    assert s.sample(0).ddq[0] == pytest.approx(6.0) and s.sample(10**9).ddq[0] == pytest.approx(-6.0)


def test_a_zero_stamp_starts_now_when_now_is_given():
    """joint_trajectory_controller's rule for stamp 0; without ``now`` (the reference node's
    latched messages, the analysis) a zero stamp is t = 0."""
    msg = positions_only([0, 10**9], [(0.0, 0.0), (1.0, 0.0)])
    assert trajectory_to_sampled(msg, JOINTS, now_ns=5 * 10**9).times_ns == [5 * 10**9, 6 * 10**9]
    assert trajectory_to_sampled(msg, JOINTS).times_ns == [0, 10**9]
    stamped = positions_only([0, 10**9], [(0.0, 0.0), (1.0, 0.0)], stamp_ns=2 * 10**9)
    assert trajectory_to_sampled(stamped, JOINTS, now_ns=5 * 10**9).times_ns == [2 * 10**9, 3 * 10**9]


def test_status_names_and_recorder_counters_read_back_as_they_are_written():
    """protocol.status: the one home of the names the nodes report under and the analysis reads:
    a status name carries its node (namespaced too) and what it is about; the recorder's
    per-topic counters read back per topic, other keys of its report left alone."""
    from afc_ros.protocol.status import LOOP_STATUSES, Status, topic_counter, topic_counters

    assert Status.CONTROL_LOOP.of("/arm1/controller_node") == "/arm1/controller_node: control loop"
    assert Status.parse("/arm1/controller_node: control loop") is Status.CONTROL_LOOP
    assert Status.parse("/plant_node: plant") in LOOP_STATUSES
    assert Status.parse("/recorder_node: recorder") not in LOOP_STATUSES
    assert Status.parse("/some_other_node: its own") is None and Status.parse("no colon") is None
    report = {topic_counter("/joint_states", "received"): 5, topic_counter("/joint_states", "written"): 4,
              topic_counter("/arm1/reference", "lost"): 2, "waiting for": "-", "rejected /x: too short": 1}
    assert topic_counters(report) == {"/joint_states": {"received": 5, "written": 4}, "/arm1/reference": {"lost": 2}}
    with pytest.raises(KeyError, match="received, written, lost"):
        topic_counter("/joint_states", "dropped")
