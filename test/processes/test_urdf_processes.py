"""A URDF arm through the colcon-built executables, as ``ros2 run`` starts them: the UR5
scenario's three processes in lockstep for 10 s equal the offline run (the 60 s recipe across
processes is processes/test_recorded_processes.py's), and the plant's robot_description reaches
a late subscriber (latched, as robot_state_publisher's)."""

from __future__ import annotations

import time

import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.errors import Rejected
from afc_ros.nodes import qos
from afc_ros.protocol.messages import joint_state_to_x
from afc_ros.system.share import resolve

from support import PROGRESS_TIMEOUT, SCENARIOS, RosProbe

SIM_S = 10.0  # simulated seconds
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


class Progress:
    """Whether ``count()`` has stopped growing for PROGRESS_TIMEOUT wall seconds."""

    def __init__(self, count) -> None:
        self.count, self.last, self.since = count, -1, time.monotonic()

    def stalled(self) -> bool:
        n = self.count()
        if n != self.last:
            self.last, self.since = n, time.monotonic()
        return time.monotonic() - self.since > PROGRESS_TIMEOUT


class ArmWatcher(RosProbe):
    """Every state of the arm's joints (KEEP_ALL, and named by the plant's wait_for_node, so a
    starved watcher holds the loop back rather than missing states)."""

    def __init__(self, domain_id: int, joints) -> None:
        super().__init__(domain_id, "arm_watcher")
        self.joints, self.states = list(joints), {}
        self.sub = self.node.create_subscription(JointState, "/joint_states", self._on_state, KEEP_ALL)
        self.node.create_subscription(Clock, "/clock", lambda msg: None, KEEP_ALL)

    def _on_state(self, msg: JointState) -> None:
        try:
            t_ns, x = joint_state_to_x(msg, self.joints)
        except Rejected:
            return
        self.states[t_ns] = x


def test_the_ur5_through_three_processes_equals_offline(domain, processes):
    scenario = load_scenario(SCENARIOS / "ur5.yaml")
    watcher = ArmWatcher(int(domain["ROS_DOMAIN_ID"]), scenario.plant.joint_names)
    try:
        processes.start(domain, "plant_node", "-p", "wait_for_node:=arm_watcher", scenario="ur5")
        processes.start(domain, "controller_node", "-p", "use_sim_time:=true", scenario="ur5")
        processes.start(domain, "reference_node", "-p", "use_sim_time:=true", scenario="ur5")
        progress = Progress(lambda: len(watcher.states))  # a slow machine takes longer: only a stall fails
        watcher.wait(lambda: max(watcher.states, default=-1) >= SIM_S * 1_000_000_000 or progress.stalled(),
                     "the loop", timeout=3600.0)
        assert not progress.stalled(), (f"no new state for {PROGRESS_TIMEOUT:g} s at {len(watcher.states)} "
                                        "states\n" + processes.output("plant_node")
                                        + processes.output("controller_node"))
        late = []  # a subscriber that comes after the plant published its description, once
        watcher.node.create_subscription(String, "/robot_description", late.append, qos.ROBOT_DESCRIPTION)
        watcher.wait(lambda: late, "the latched robot_description")
    finally:
        watcher.close()
    assert processes.stop() == {"plant_node": 0, "controller_node": 0, "reference_node": 0}
    assert late[0].data == resolve(scenario.plant.robot.urdf_file).read_text()
    n = int(SIM_S * 1000)
    ticks = sorted(watcher.states)[:n + 1]
    assert np.array_equal(np.array(ticks) // 1_000_000, np.arange(n + 1))  # every state, none skipped
    offline = run_offline(scenario, "afc", SIM_S)
    x = np.array([watcher.states[t] for t in ticks[:n]])
    assert np.abs(x - offline.x[:n]).max() <= 1e-9
