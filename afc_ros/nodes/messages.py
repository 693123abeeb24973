"""Conversions between ROS messages and the core's plain values, with input validation.

Every parser returns a value or raises Rejected with a short reason; the nodes count the
rejections per reason and report them on /diagnostics, so a malformed message can never
become a NaN torque.
"""

from __future__ import annotations

import math
from array import array
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

from builtin_interfaces.msg import Duration, Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..core.reference import SampledTrajectory
from ..core.timing import NS_PER_S

MAX_JOINTS = 64  # any message claiming more is malformed (protects the loop from huge arrays)


class Rejected(ValueError):
    """An input message that the node refuses; the text is the counter's key."""


def stamp_to_ns(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def ns_to_stamp(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def ns_to_duration(ns: int) -> Duration:
    return Duration(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def _finite(values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def joint_order(names: Sequence[str], expected: Sequence[str]) -> List[int]:
    """Index in ``names`` of each expected joint; Rejected unless the names are a permutation."""
    if len(names) != len(expected):
        raise Rejected("wrong number of joints")
    index = {n: i for i, n in enumerate(names)}
    if len(index) != len(names) or set(index) != set(expected):
        raise Rejected("unknown joint names")
    return [index[n] for n in expected]


def joint_state_to_x(msg: JointState, joints: Sequence[str]) -> Tuple[int, Tuple[float, ...]]:
    """(stamp in ns, x = [q1, q1', q2, q2', ...]) in ``joints`` order."""
    if max(len(msg.name), len(msg.position), len(msg.velocity), len(msg.effort)) > MAX_JOINTS:
        raise Rejected("oversized message")
    order = joint_order(msg.name, joints)
    if not msg.velocity:
        raise Rejected("missing velocity")
    if len(msg.position) != len(msg.name) or len(msg.velocity) != len(msg.name):
        raise Rejected("array lengths differ from the names")
    x: List[float] = []
    for i in order:
        x += (msg.position[i], msg.velocity[i])
    if not _finite(x):
        raise Rejected("non-finite state")
    return stamp_to_ns(msg.header.stamp), tuple(x)


class JointStateOut:
    """The plant's JointState, one message object refilled for every publish (rclpy serialises
    it in publish(), so reuse is safe): only the stamp and the three arrays change."""

    def __init__(self, joints: Sequence[str]) -> None:
        self.msg = JointState(name=list(joints))

    def __call__(self, t_ns: int, x: Sequence[float], effort: Sequence[float]) -> JointState:
        msg, values = self.msg, [float(v) for v in x]
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, NS_PER_S)
        msg.position = array("d", values[0::2])
        msg.velocity = array("d", values[1::2])
        msg.effort = array("d", effort)
        return msg


def command_to_effort(msg: Float64MultiArray, n_joints: int) -> Tuple[float, ...]:
    """The effort of a command, or Rejected (the node keeps the last good one, as ros2_control)."""
    if len(msg.data) != n_joints:
        raise Rejected("wrong command length")
    u = tuple(msg.data)
    if not _finite(u):
        raise Rejected("non-finite command")
    return u


class CommandOut:
    """The controller's command, one Float64MultiArray refilled for every publish."""

    def __init__(self) -> None:
        self.msg = Float64MultiArray()

    def __call__(self, u: Sequence[float]) -> Float64MultiArray:
        self.msg.data = array("d", u)
        return self.msg


def trajectory_to_sampled(msg: JointTrajectory, joints: Sequence[str]) -> SampledTrajectory:
    """The points of a JointTrajectory as absolute-time samples (stamp + time_from_start)."""
    if len(msg.joint_names) > MAX_JOINTS or len(msg.points) > 100_000:
        raise Rejected("oversized message")
    order = joint_order(msg.joint_names, joints)
    if not msg.points:
        raise Rejected("no points")
    t0 = stamp_to_ns(msg.header.stamp)
    times, q, dq, ddq = [], [], [], []
    m = len(joints)
    pick = (lambda v: tuple(v)) if order == list(range(m)) else (lambda v: tuple(v[i] for i in order))
    for p in msg.points:
        if not (len(p.positions) == len(p.velocities) == len(p.accelerations) == m):
            raise Rejected("point without positions, velocities and accelerations for every joint")
        times.append(t0 + p.time_from_start.sec * NS_PER_S + p.time_from_start.nanosec)
        q.append(pick(p.positions))
        dq.append(pick(p.velocities))
        ddq.append(pick(p.accelerations))
    if not all(_finite(v) for v in q + dq + ddq):
        raise Rejected("non-finite reference")
    try:
        return SampledTrajectory(times, q, dq, ddq)
    except ValueError:
        raise Rejected("point times not increasing") from None


def sampled_to_trajectory(t0_ns: int, step_ns: int, joints: Sequence[str], samples: Sequence) -> JointTrajectory:
    """JointTrajectory stamped at its first point, points every ``step_ns``."""
    msg = JointTrajectory()
    msg.header.stamp = ns_to_stamp(t0_ns)
    msg.joint_names = list(joints)
    for i, s in enumerate(samples):
        msg.points.append(JointTrajectoryPoint(positions=list(s.q), velocities=list(s.dq), accelerations=list(s.ddq),
                                               time_from_start=ns_to_duration(i * step_ns)))
    return msg


class LabelledArrayOut:
    """The controller's ~/state as a LabelledArray, one message refilled for every publish.
    The labels come from the first internals given; later ones must have the same keys in
    the same order (one control law produces them)."""

    def __init__(self) -> None:
        self.msg: Optional[Float64MultiArray] = None

    def __call__(self, t_ns: int, values: Mapping[str, object]) -> Float64MultiArray:
        if self.msg is None:
            flat = LabelledArray.flatten(t_ns, values)
            self.msg = LabelledArray(list(flat)).message(flat)
        self.msg.data = array("d", LabelledArray.entries(t_ns, values))
        return self.msg


class LabelledArray:
    """Float64MultiArray whose single dimension's label lists the entries, ``t,kappa.0,...``.

    The controller's ~/state: no header exists in std_msgs arrays, so the stamp is entry 0.
    """

    def __init__(self, names: Sequence[str]) -> None:
        self.names = list(names)
        self.label = ",".join(self.names)

    @staticmethod
    def labels(values: Mapping[str, object]) -> List[str]:
        """``t``, then each key, a vector's as ``key.0``, ``key.1``, … (the order of entries)."""
        out = ["t"]
        for key, v in values.items():
            out += [f"{key}.{i}" for i in range(len(v))] if isinstance(v, (tuple, list)) else [key]
        return out

    @staticmethod
    def entries(t_ns: int, values: Mapping[str, object]) -> List[float]:
        """The stamp in seconds, then the values in the order of :meth:`labels`."""
        out = [t_ns / NS_PER_S]
        for v in values.values():
            if isinstance(v, (tuple, list)):
                out.extend(float(e) for e in v)
            else:
                out.append(float(v))
        return out

    @staticmethod
    def flatten(t_ns: int, values: Mapping[str, object]) -> Dict[str, float]:
        return dict(zip(LabelledArray.labels(values), LabelledArray.entries(t_ns, values)))

    def message(self, flat: Mapping[str, float]) -> Float64MultiArray:
        msg = Float64MultiArray(data=[flat[n] for n in self.names])
        msg.layout.dim = [MultiArrayDimension(label=self.label, size=len(self.names), stride=len(self.names))]
        return msg

    @staticmethod
    def parse(msg: Float64MultiArray) -> Dict[str, float]:
        """Entries by name (for analysis); Rejected if the layout does not label them."""
        if len(msg.layout.dim) != 1:
            raise Rejected("unlabelled array")
        names = msg.layout.dim[0].label.split(",")
        if len(names) != len(msg.data):
            raise Rejected("label does not match data")
        return dict(zip(names, msg.data))
