"""Reading the package's messages into the core's plain values, with one set of acceptance
rules for every reader: the nodes (live), the analysis (from bags) and the tests.

Attribute access only, no rclpy or message classes: a generated ROS message and a message
decoded from a bag by mcap_ros2 read the same.  Every reader returns a value or raises
Rejected with a short reason; the nodes count the rejections per reason on /diagnostics, so a
malformed message can never become a NaN torque.  (Building messages: afc_ros.protocol.outgoing.)
"""

from __future__ import annotations

import functools
import math
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple

from ..core.reference import SampledTrajectory
from ..core.splines import derivatives
from ..core.timing import NS_PER_S
from ..errors import Rejected

MAX_JOINTS = 1000  # any message claiming more is malformed (protects the loop from huge arrays)


def stamp_to_ns(stamp: Any) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def _finite(values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def joint_order(names: Sequence[str], expected: Sequence[str]) -> Tuple[int, ...]:
    """Index in ``names`` of each expected joint; Rejected unless the names are a permutation."""
    if len(names) != len(expected):
        raise Rejected("wrong number of joints")
    try:
        return _pick(tuple(names), tuple(expected))
    except Rejected:  # a name twice, or one of ours missing: with as many names, one is not ours
        raise Rejected("unknown joint names") from None


@functools.lru_cache(maxsize=64)
def _pick(names: Tuple[str, ...], joints: Tuple[str, ...]) -> Tuple[int, ...]:
    """Index in ``names`` of each of ``joints``; the other names are ignored.  A publisher
    sends the same names every time, so this is computed once per distinct list."""
    index = {n: i for i, n in enumerate(names)}
    if len(index) != len(names):
        raise Rejected("duplicate joint names")
    for joint in joints:
        if joint not in index:
            raise Rejected(f"missing joint {joint}")
    return tuple(index[j] for j in joints)


def _state_order(msg: Any, joints: Sequence[str]) -> Tuple[int, ...]:
    """Where our joints sit in a JointState.  As joint_state_broadcaster publishes every joint
    of the robot, a message may name more joints than ours, in any order: ours are taken by
    name and the others ignored (their values too, even when not finite)."""
    if max(len(msg.name), len(msg.position), len(msg.velocity), len(msg.effort)) > MAX_JOINTS:
        raise Rejected("oversized message")
    order = _pick(tuple(msg.name), tuple(joints))
    if not msg.velocity:
        raise Rejected("missing velocity")
    if len(msg.position) != len(msg.name) or len(msg.velocity) != len(msg.name):
        raise Rejected("array lengths differ from the names")
    return order


def joint_state_to_x(msg: Any, joints: Sequence[str]) -> Tuple[int, Tuple[float, ...]]:
    """(stamp in ns, x = [q1, q1', q2, q2', ...]) in ``joints`` order."""
    return _state(msg, _state_order(msg, joints))


def _state(msg: Any, order: Sequence[int]) -> Tuple[int, Tuple[float, ...]]:
    x: List[float] = []
    for i in order:
        x += (msg.position[i], msg.velocity[i])
    if not _finite(x):
        raise Rejected("non-finite state")
    return stamp_to_ns(msg.header.stamp), tuple(x)


class StateSample(NamedTuple):
    """A JointState as the analysis reads it: the state and the effort the plant reports
    (the torque it applied over the step that ended at the stamp; NaN when not given)."""

    t_ns: int
    x: Tuple[float, ...]
    effort: Tuple[float, ...]


def joint_state_sample(msg: Any, joints: Sequence[str]) -> StateSample:
    """joint_state_to_x plus the effort, by the same rules."""
    order = _state_order(msg, joints)
    t_ns, x = _state(msg, order)
    effort = tuple(msg.effort[i] for i in order) if len(msg.effort) == len(msg.name) else (math.nan,) * len(order)
    return StateSample(t_ns, x, effort)


def command_to_effort(msg: Any, n_joints: int) -> Tuple[float, ...]:
    """The effort of a command, or Rejected (the node keeps the last good one, as ros2_control)."""
    if len(msg.data) != n_joints:
        raise Rejected("wrong command length")
    u = tuple(msg.data)
    if not _finite(u):
        raise Rejected("non-finite command")
    return u


def trajectory_to_sampled(msg: Any, joints: Sequence[str], now_ns: Optional[int] = None) -> SampledTrajectory:
    """The points of a JointTrajectory as absolute-time samples (stamp + time_from_start).

    ``now_ns`` given, joint_trajectory_controller's rules (for messages from ordinary volatile
    publishers): a zero stamp means "start now", and the last point is held once passed.
    Without it (the reference node's latched horizons), stamps are absolute, t = 0 included,
    and a state past the last point waits for the next horizon.  Every point carries the positions of every joint, and
    either velocities and accelerations too, or velocities only, or nothing more: the
    missing derivatives then come from a spline through the points (core.splines.derivatives).
    """
    if len(msg.joint_names) > MAX_JOINTS or len(msg.points) > 100_000:
        raise Rejected("oversized message")
    order = joint_order(msg.joint_names, joints)
    if not msg.points:
        raise Rejected("no points")
    t0 = stamp_to_ns(msg.header.stamp)
    if t0 == 0 and now_ns is not None:
        t0 = now_ns
    times, q, dq, ddq = [], [], [], []
    m = len(joints)
    pick = (lambda v: tuple(v)) if order == tuple(range(m)) else (lambda v: tuple(v[i] for i in order))
    carries = (len(msg.points[0].velocities), len(msg.points[0].accelerations))  # as every point must
    if carries == (0, m):
        raise Rejected("accelerations without velocities")
    if carries not in ((m, m), (m, 0), (0, 0)):
        raise Rejected("velocities or accelerations for some joints only")
    for p in msg.points:
        if len(p.positions) != m:
            raise Rejected("point without a position for every joint")
        if (len(p.velocities), len(p.accelerations)) != carries:
            raise Rejected("points that differ in what they carry")
        times.append(t0 + p.time_from_start.sec * NS_PER_S + p.time_from_start.nanosec)
        q.append(pick(p.positions))
        if carries[0]:
            dq.append(pick(p.velocities))
        if carries[1]:
            ddq.append(pick(p.accelerations))
    if not all(_finite(v) for v in q + dq + ddq):
        raise Rejected("non-finite reference")
    if any(b <= a for a, b in zip(times, times[1:])):
        raise Rejected("point times not increasing")
    if not carries[1]:
        dq, ddq = derivatives(times, q, dq or None)
    return SampledTrajectory(times, q, dq, ddq, hold_end=now_ns is not None)


class LabelledArray:
    """The layout of the controller's ``~/state``: a Float64MultiArray whose single
    dimension's label lists the entries, ``t,kappa.0,kappa.1,...`` (std_msgs arrays have no
    header, so the stamp is entry 0).  Building the message: afc_ros.protocol.outgoing."""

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

    @staticmethod
    def parse(msg: Any) -> Dict[str, float]:
        """Entries by name; Rejected if the layout does not label them or has no stamp ``t``."""
        if len(msg.layout.dim) != 1:
            raise Rejected("unlabelled array")
        names = msg.layout.dim[0].label.split(",")
        if len(names) != len(msg.data):
            raise Rejected("label does not match data")
        if "t" not in names:
            raise Rejected("no stamp entry t")
        return dict(zip(names, msg.data))
