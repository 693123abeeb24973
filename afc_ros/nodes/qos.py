"""QoS of every topic, chosen once (doc/ros_interfaces.md explains each choice).

* ``STATE``: /joint_states and ~/state. Reliable, because in lockstep a lost sample stalls the
  loop and the recorder must not lose one; volatile, so ``ros2 topic echo`` and
  robot_state_publisher (best effort) connect; a writer history of ``PER_TICK_HISTORY`` (1 s
  at 1 kHz): a sample a reader missed (its receive thread preempted) can be re-sent for that
  long, and the lockstep back-pressure (backpressure.AckWindow, every ``ACK_EVERY`` ticks) never
  lets the history overwrite an unacknowledged one.
* ``COMMAND``: the ros2_control forward-command-controller profile (reliable, volatile), so a
  real JointGroupEffortController interoperates; the writer keeps ``PER_TICK_HISTORY`` as the
  states do (a writer's depth is its own: it takes no part in QoS matching).
* ``REFERENCE``: reliable and transient-local ("latched"): a controller that starts after the
  reference node still receives the current horizon. Subscribers must ask for
  transient-local too (``ros2 topic pub --qos-durability transient_local`` to publish one).
  Its history covers the whole horizon (``reference_history``): each point goes out once,
  so a late joiner needs every message of the last horizon, not only the newest.
* ``CLOCK``: reliable, depth ``PER_TICK_HISTORY`` for the recorder; rclpy's own /clock subscription is
  best effort with depth 1, which a reliable publisher serves.
* ``DIAGNOSTICS``: the diagnostic_aggregator default, reliable depth 10.
* ``ROBOT_DESCRIPTION``: robot_state_publisher's: reliable, transient-local, depth 1. The
  URDF is published once; a viewer, a controller manager or a recorder that starts later
  still receives it.
"""

from __future__ import annotations

import importlib
import math

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

PER_TICK_HISTORY = 1000  # writer history of the per-tick topics: 1 s at 1 kHz
ACK_EVERY = PER_TICK_HISTORY // 2  # lockstep, recorded: ticks between waits for every acknowledgement

STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PER_TICK_HISTORY, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PER_TICK_HISTORY, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
REFERENCE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=PER_TICK_HISTORY, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)
DIAGNOSTICS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)

ROBOT_DESCRIPTION = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)

INBOUND_DEPTH = 1000


def reference_history(horizon_s: float, publish_rate: float) -> QoSProfile:
    """REFERENCE with a history deep enough that a late-joining subscriber receives the
    messages of one whole horizon (one message per publish period), at least REFERENCE's and
    at most INBOUND_DEPTH (a subscriber keeps no more; reference_node warns beyond it)."""
    depth = max(REFERENCE.depth, min(INBOUND_DEPTH, math.ceil(horizon_s * publish_rate) + 2))
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=REFERENCE.reliability,
                      durability=REFERENCE.durability)


def inbound(offered: QoSProfile) -> QoSProfile:
    """A node's subscription to a topic offered with ``offered``: the same reliability and
    durability, and a deep queue of its own.  A burst (malformed or foreign messages, a slow
    callback such as a 10^6-element message) must never push a genuine message out of the
    reader's history: in lockstep one lost state, command or reference point stalls the loop
    (doc/ros_interfaces.md, "QoS, and why")."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=INBOUND_DEPTH, reliability=offered.reliability,
                      durability=offered.durability)


def latest(offered: QoSProfile, depth: int = 2) -> QoSProfile:
    """A real-time node's subscription to a per-tick topic: the same reliability and
    durability, and a short queue.  In real time only the newest state or command matters; a
    deep queue would, once the node fell behind (CPU load), make it work through a backlog of
    stale samples, each one late, and never catch up."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=offered.reliability,
                      durability=offered.durability)


def per_tick(offered: QoSProfile, lockstep: bool) -> QoSProfile:
    """The subscription to a topic that carries one message per tick: every message in
    lockstep (one lost state or command stalls the loop), the newest in real time."""
    return inbound(offered) if lockstep else latest(offered)


# Topic names, relative unless global by convention (so -r __ns:=/arm1 moves the arm's topics).
JOINT_STATES = "joint_states"
COMMANDS = "effort_controller/commands"
REFERENCE_TOPIC = "reference"
CONTROLLER_STATE = "~/state"
GROUND_TRUTH = "~/ground_truth"  # plant_node behind a robot interface: the simulated state
CLOCK_TOPIC = "/clock"
DIAGNOSTICS_TOPIC = "/diagnostics"
ROBOT_DESCRIPTION_TOPIC = "robot_description"

#: What this package's nodes publish: topic (as the nodes name it) -> (type, offered QoS).
#: The recorder subscribes to these at once, before any publisher exists.
PUBLISHED = {
    JOINT_STATES: ("sensor_msgs/msg/JointState", STATE),
    REFERENCE_TOPIC: ("trajectory_msgs/msg/JointTrajectory", REFERENCE),
    COMMANDS: ("std_msgs/msg/Float64MultiArray", COMMAND),
    "controller_node/state": ("std_msgs/msg/Float64MultiArray", STATE),  # the controller's ~/state
    "plant_node/ground_truth": ("sensor_msgs/msg/JointState", STATE),  # the plant's ~/ground_truth
    CLOCK_TOPIC: ("rosgraph_msgs/msg/Clock", CLOCK),
    DIAGNOSTICS_TOPIC: ("diagnostic_msgs/msg/DiagnosticArray", DIAGNOSTICS),
    ROBOT_DESCRIPTION_TOPIC: ("std_msgs/msg/String", ROBOT_DESCRIPTION),
}


def message_class(type_name: str) -> type:
    """``sensor_msgs/msg/JointState`` -> the generated Python class (what a bag's topic names:
    the recorder subscribes, the replay publishes by it)."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
