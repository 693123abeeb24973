"""Multi-process: colcon-built executables resolved exactly as ``ros2 run`` resolves them.

``ros2 run afc_ros plant_node`` looks up the package prefix in the ament index
(AMENT_PREFIX_PATH) and runs ``<prefix>/lib/afc_ros/plant_node``.  ros2cli is not installable
here, so the test does the same two steps itself, then starts the three executables as
separate processes with the scenario file, and watches the loop from its own node.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from afc_ros.errors import Rejected
from afc_ros.nodes import qos
from afc_ros.protocol.messages import joint_state_to_x

from support import CONFIG, PROGRESS_TIMEOUT, RosProbe


EXECUTABLES = ("plant_node", "controller_node", "reference_node")


class Watcher(RosProbe):
    """A separate node collecting /joint_states and /diagnostics; created before the nodes start,
    so the plant (which waits until every state subscriber is matched) includes it from tick 0."""

    def __init__(self, domain_id: int) -> None:
        super().__init__(domain_id, "test_watcher")
        self.states, self.diagnostics, self.rejected = {}, [], 0
        # KEEP_ALL, as the recorder: a watcher descheduled on a loaded machine keeps every state in
        # its history, and with the plant's wait_for_node naming it (and so the lockstep
        # back-pressure) the loop waits for it instead of outrunning it; /clock too, which the
        # plant's wait_for_node also waits on
        keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
        self.sub = self.node.create_subscription(JointState, "/joint_states", self._on_state, keep_all)
        self.node.create_subscription(Clock, "/clock", lambda msg: None, keep_all)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, qos.DIAGNOSTICS)

    def _on_state(self, msg: JointState) -> None:
        try:
            t_ns, x = joint_state_to_x(msg, ["joint1", "joint2"])
        except Rejected:
            self.rejected += 1
            return
        self.states[t_ns] = x

    def matched(self) -> None:
        """Wait until the plant's state publisher is matched (then it also counts us before starting)."""
        self.wait(lambda: self.sub.get_publisher_count() >= 1, "plant_node appearing")
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def until(self, duration: float, what, timeout: float = 2 * PROGRESS_TIMEOUT) -> None:
        """Spin until a state at t >= ``duration`` (sim time) came; fail naming ``what`` (a callable:
        the nodes' logs) after ``timeout`` wall seconds."""
        end_ns = int(duration * 1e9)
        self.wait(lambda: max(self.states, default=-1) >= end_ns,
                  lambda: f"the loop reaching t = {duration:g} s ({len(self.states)} states)\n" + what(), timeout)

    def plant_diagnostics(self, key: str, wall_limit: float = PROGRESS_TIMEOUT) -> list:
        """Values of ``key`` in the plant's /diagnostics so far, waiting for one report if needed."""
        deadline = time.monotonic() + wall_limit
        while True:
            values = [kv.value for d in self.diagnostics for s in d.status if "plant" in s.name
                      for kv in s.values if kv.key == key]
            if values or time.monotonic() > deadline:
                return values
            self.executor.spin_once(timeout_sec=0.1)


@pytest.fixture
def watcher(domain):
    w = Watcher(int(domain["ROS_DOMAIN_ID"]))
    yield w
    w.close()


def test_three_processes_in_lockstep_reproduce_the_offline_run(domain, processes, watcher, paper_runs):
    installed = domain
    # Started in the "wrong" order: the plant must wait for the controller, which waits for a reference.
    processes.start(installed, "plant_node")
    watcher.matched()
    processes.start(installed, "controller_node", "-p", "use_sim_time:=true")
    time.sleep(1.0)
    processes.start(installed, "reference_node", "-p", "use_sim_time:=true")
    watcher.until(3.0, lambda: processes.output("plant_node"))
    states = watcher.states
    codes = processes.stop()
    offline = paper_runs("b", "afc")
    ticks = sorted(states)
    assert ticks[-1] >= 3_000_000_000, f"loop did not close: {len(ticks)} states\n" + processes.output("plant_node")
    k = np.array(ticks[:3000]) // 1_000_000
    assert np.array_equal(k, np.arange(3000))  # no tick skipped: the watcher saw every state
    x = np.array([states[t] for t in ticks[:3000]])
    assert np.abs(x - offline.x[:3000]).max() <= 1e-9
    assert codes == {name: 0 for name in EXECUTABLES}, codes  # clean exit on SIGINT


def test_three_processes_in_real_time(domain, processes, watcher):
    """Paced by the wall clock, unsynchronised, with config/realtime.yaml over the scenario (as
    a second --params-file): the plant's clock starts with the first command, the nodes keep
    pace, held commands are counted on /diagnostics, the arm tracks, everything stops cleanly.

    Without the file's limits this run diverged in about half the starts here: the paper's
    law, unlimited, tolerates one period of loop delay and no more (test_closed_loop), and
    three Python processes on two cores hold 30-40 % of the plant's steps.  Measured with
    them, 12 of 12 runs: max |e| after 1.5 s 0.008-0.012 rad."""
    installed = domain
    realtime = ("--params-file", str(CONFIG / "realtime.yaml"))
    processes.start(installed, "plant_node", *realtime)
    watcher.matched()
    processes.start(installed, "reference_node", *realtime)
    processes.start(installed, "controller_node", *realtime)
    start = time.monotonic()
    watcher.until(3.0, lambda: processes.output("plant_node") + processes.output("controller_node"))
    wall = time.monotonic() - start
    ticks = sorted(watcher.states)
    assert ticks and ticks[-1] >= 3_000_000_000, processes.output("plant_node") + processes.output("controller_node")
    assert ticks[0] == 0 and len(ticks) > 0.99 * (ticks[-1] // 1_000_000)  # watched from the first state
    # paced by the wall clock: 3 s of the plant's time took at least about 3 s (a stalled loop
    # fails the wait above, after the progress timeout)
    assert wall >= 0.8 * 3.0, wall
    held = [int(v) for v in watcher.plant_diagnostics("held commands")]
    steps = [int(v) for v in watcher.plant_diagnostics("steps")]
    trips = [kv.value for d in watcher.diagnostics for s in d.status if "controller" in s.name
             for kv in s.values if kv.key == "trips"]
    codes = processes.stop()
    assert codes == {name: 0 for name in EXECUTABLES}, codes
    assert held and steps and 0 <= held[-1] <= steps[-1]  # reported
    assert trips and trips[-1] == "0"
    t = np.array(ticks) * 1e-9
    q = np.array([watcher.states[k][0::2] for k in ticks])
    e = np.abs(np.sin(t)[:, None] - q)[t >= 1.5]
    print(f"\n  multi-process realtime 3 s: max |e| after 1.5 s {e.max():.4f} rad, "
          f"held commands {held[-1]} of {steps[-1]} steps, wall {wall:.1f} s")
    assert e.max() < 0.05  # lockstep: 0.0055; diverging or falling runs: 1-70 rad
