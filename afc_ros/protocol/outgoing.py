"""Building the messages the nodes publish, reusing one message object per publisher where
rclpy allows it (rclpy serialises in publish(), so refilling is safe).  Reading them:
afc_ros.protocol.messages (no rclpy), one set of rules for nodes and analysis alike.
"""

from __future__ import annotations

from array import array
from typing import Mapping, Optional, Sequence

from builtin_interfaces.msg import Duration, Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..core.timing import NS_PER_S
from .messages import LabelledArray


def ns_to_stamp(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def ns_to_duration(ns: int) -> Duration:
    return Duration(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


class JointStateOut:
    """The plant's JointState, one message object refilled for every publish (rclpy serialises
    it in publish(), so reuse is safe): only the stamp and the three arrays change."""

    def __init__(self, joints: Sequence[str]) -> None:
        self.msg = JointState(name=list(joints))

    def __call__(self, t_ns: int, x: Sequence[float], effort: Sequence[float]) -> JointState:
        msg = self.msg
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, NS_PER_S)
        msg.position = array("d", x[0::2])  # array converts numpy floats itself: no copy to floats first
        msg.velocity = array("d", x[1::2])
        msg.effort = array("d", effort)
        return msg


class CommandOut:
    """The controller's command, one Float64MultiArray refilled for every publish."""

    def __init__(self) -> None:
        self.msg = Float64MultiArray()

    def __call__(self, u: Sequence[float]) -> Float64MultiArray:
        self.msg.data = array("d", u)
        return self.msg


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
    """The controller's ~/state (LabelledArray layout), one message refilled for every
    publish.  The labels come from the first internals given; later ones must have the same
    keys in the same order (one control law produces them)."""

    def __init__(self) -> None:
        self.msg: Optional[Float64MultiArray] = None

    def __call__(self, t_ns: int, values: Mapping[str, object]) -> Float64MultiArray:
        if self.msg is None:
            self.msg = labelled_message(LabelledArray.flatten(t_ns, values))
        self.msg.data = array("d", LabelledArray.entries(t_ns, values))
        return self.msg


def labelled_message(flat: Mapping[str, float]) -> Float64MultiArray:
    """A LabelledArray message of ``flat`` (entry name -> value, in order)."""
    msg = Float64MultiArray(data=list(flat.values()))
    msg.layout.dim = [MultiArrayDimension(label=",".join(flat), size=len(flat), stride=len(flat))]
    return msg
