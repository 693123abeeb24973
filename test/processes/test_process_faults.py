"""Process faults with the colcon-built executables: a node killed and started again.

Real processes (resolved as ``ros2 run`` resolves them), real DDS; the test watches the loop
from its own node and injects the fault with SIGKILL.
"""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from afc_ros.errors import Rejected
from afc_ros.nodes import qos
from afc_ros.protocol.messages import LabelledArray, joint_state_to_x

from support import CONFIG, RosProbe

SIM = ("-p", "use_sim_time:=true")


class Timeline(RosProbe):
    """Every state in arrival order (a restart repeats stamps) with the plant writer's
    publication sequence number, and the latest diagnostics."""

    def __init__(self, domain_id: int) -> None:
        super().__init__(domain_id, "fault_watcher", message_info=True)
        self.states: list = []
        self.diagnostics: dict = {}
        self.sub = self.node.create_subscription(JointState, "/joint_states", self._on_state, qos.inbound(qos.STATE))
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, qos.DIAGNOSTICS)
        # /clock too, as a recorder would: a plant told to wait for this watcher waits for both topics
        self.node.create_subscription(Clock, "/clock", lambda msg: None, qos.inbound(qos.CLOCK))
        self.theta_f: list = []  # (arrival index in states, ‖θ_f‖) from the controller's ~/state
        self.node.create_subscription(Float64MultiArray, "/controller_node/state", self._on_internals,
                                      qos.inbound(qos.STATE))

    def _on_state(self, msg: JointState, info: dict) -> None:
        try:
            t_ns, x = joint_state_to_x(msg, ["joint1", "joint2"])
        except Rejected:
            return
        self.states.append((t_ns, x, info["publication_sequence_number"]))

    def _on_internals(self, msg: Float64MultiArray) -> None:
        self.theta_f.append((len(self.states), LabelledArray.parse(msg)["theta_f_norm"]))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            self.diagnostics[s.name.split(":")[0]] = {kv.key: kv.value for kv in s.values}

    def spin_for(self, seconds: float) -> None:
        """Spin a fixed wall time: a settling pause, or a window in which something must NOT happen."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)

    def wait_matched(self) -> None:
        self.wait(lambda: self.sub.get_publisher_count() >= 1, "plant_node appearing")
        self.spin_for(0.5)

    def latest(self) -> int:
        return self.states[-1][0] if self.states else -1


@pytest.fixture
def timeline(domain):
    t = Timeline(int(domain["ROS_DOMAIN_ID"]))
    yield t
    t.close()


def by_writer(states) -> list:
    """``states`` (in arrival order) cut where the sequence number falls: one list per plant
    process (a restarted plant's writer counts from 1 again)."""
    cuts = [i for i in range(1, len(states)) if states[i][2] <= states[i - 1][2]]
    return [states[a:b] for a, b in zip([0, *cuts], [*cuts, len(states)])]


def skipped_ticks(states) -> list:
    """Where the plant's stamps skipped a tick: consecutive states received whose stamps are
    further apart than one 1 ms tick per sample the plant's writer published in between (its
    sequence numbers).  A state the watcher missed (on a loaded machine, without priority, in
    real time) is no gap here: its number is skipped too.  A re-sent state repeats its stamp."""
    return [(a[0], b[0]) for a, b in zip(states, states[1:])
            if not 0 <= b[0] - a[0] <= (b[2] - a[2]) * 1_000_000]


def error(states) -> np.ndarray:
    """|sin t - q| per joint for (t_ns, x) states (the paper's reference)."""
    t = np.array([s[0] for s in states]) * 1e-9
    q = np.array([s[1][0::2] for s in states])
    return np.abs(np.sin(t)[:, None] - q)


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_plant_restart_time_jumps_back_and_the_loop_resumes_learned(domain, processes, timeline, capsys, mode):
    """The plant is killed at t >= 1 s and started again: its /clock starts over at 0. The
    controller and the reference node follow the new time, the loop closes again, and the
    controller keeps what it learned (its ‖θ_f‖ carries on instead of starting from 0).
    In real time (config/realtime.yaml) the controller meanwhile commands zero torque (its
    state timeout), and the new plant's clock starts with the first command."""
    extra = ("--params-file", str(CONFIG / "realtime.yaml")) if mode == "realtime" else ()
    # the watcher named as the plant's recorder: in lockstep the plant then waits for its
    # acknowledgements, so a watcher starved on a loaded machine misses no state (a fresh-clone
    # run beside a busy core saw gaps at the end of the restarted run: the watcher's, not the loop's)
    plant = (*extra, "-p", "wait_for_node:=fault_watcher")
    processes.start(domain, "plant_node", *plant)
    timeline.wait_matched()
    processes.start(domain, "reference_node", *SIM, *extra)
    processes.start(domain, "controller_node", *SIM, *extra)
    # the first run goes on until the watcher also hears the controller's ~/state (DDS discovery
    # of a new process took up to 3 s here)
    timeline.wait(lambda: timeline.latest() >= 1_000_000_000 and timeline.theta_f,
                  lambda: "the first run reaching t = 1 s with the controller's ~/state heard\n"
                          + processes.output("plant_node"))
    assert processes.stop_one("plant_node", signal.SIGKILL) == -signal.SIGKILL
    processes.start(domain, "plant_node", *plant)
    # the old plant's last states can still arrive after the kill: the new plant is the new writer
    timeline.wait(lambda: len(by_writer(timeline.states)) > 1,
                  lambda: "a state of the restarted plant\n" + processes.output("controller_node")
                          + processes.output("reference_node"))
    first = by_writer(timeline.states)[0]
    restarted = lambda: timeline.states[len(first):]
    # The watcher may match the new plant after its first states (discovery again), so the new
    # run is checked from the first state seen, over 0.8 s, against the same window of the first.
    seen = restarted()[0][0]
    start, end = max(seen, 200_000_000), max(seen, 200_000_000) + 800_000_000
    timeline.wait(lambda: restarted()[-1][0] >= end,
                  lambda: f"the restarted run reaching t = {end / 1e9:g} s\n" + processes.output("controller_node"))
    second = restarted()
    assert len(by_writer(second)) == 1 and not skipped_ticks(second)  # the new plant's time runs tick by tick
    if mode == "lockstep":  # and the watcher, as the plant's recorder, saw every tick
        ticks = sorted({s[0] for s in second})
        assert np.array_equal(np.diff(ticks), np.full(len(ticks) - 1, 1_000_000))
    # time went back, and the controller followed it
    timeline.wait(lambda: int(timeline.diagnostics.get("/controller_node", {}).get("time jumps back", 0)) >= 1,
                  "a controller report of the time jump back")
    window = lambda states: [s for s in states if start <= s[0] <= end]
    first_window = window(first)
    if len(first_window) < 100:  # the first run stopped before this window: compare with its 0.2-1 s
        first_window = [s for s in first if 200_000_000 <= s[0] <= 1_000_000_000]
    e1, e2 = error(first_window).max(), error(window(second)).max()
    assert np.all(np.isfinite(error(second)))
    before = [v for i, v in timeline.theta_f if i <= len(first)]
    after = [v for i, v in timeline.theta_f if i > len(first)]
    assert before and after and before[-1] > 0.1, processes.output("controller_node") + processes.output("plant_node")
    assert after[0] > 0.5 * before[-1]  # not the initial θ_f = 0: the learned parameters were kept
    # and the second transient is no worse than the first (real time: jitter, a looser bound)
    assert e2 < (1.2 if mode == "lockstep" else 2.0) * e1, (
        processes.output("controller_node") + processes.output("plant_node"))
    codes = processes.stop()
    assert all(code == 0 for code in codes.values()), codes
    if mode == "realtime":
        assert int(timeline.diagnostics["/controller_node"]["state timeouts (zero torque)"]) >= 1
    with capsys.disabled():
        print(f"\n  plant restart ({mode}): max |e| over {start / 1e9:.1f}-{end / 1e9:.1f} s {e1:.4f} rad before, "
              f"{e2:.4f} rad after "
              f"(‖θ_f‖ {before[-1]:.3f} before, {after[0]:.3f} at the first update after)")


def test_controller_restart_the_plant_waits_and_the_loop_resumes(domain, processes, timeline, capsys):
    """The controller is killed at t >= 1 s: the plant waits (lockstep, nothing applied in
    between) and says so; a new controller process picks the loop up at the plant's time."""
    processes.start(domain, "plant_node")
    timeline.wait_matched()
    processes.start(domain, "reference_node", *SIM)
    processes.start(domain, "controller_node", *SIM)
    timeline.wait(lambda: timeline.latest() >= 1_000_000_000,
                  lambda: "the loop reaching t = 1 s\n" + processes.output("plant_node"))
    assert processes.stop_one("controller_node", signal.SIGKILL) == -signal.SIGKILL
    # The last states in flight arrive; delivery to this watcher can stall for seconds after the
    # kill (DDS recovering from the dead process), so wait for a copy of the state the plant
    # waits at: it re-sends it every 0.5 s without a command, and states arrive in order.
    timeline.spin_for(2.0)
    seen = len(timeline.states)
    resent = lambda: any(timeline.states[i][0] == timeline.states[i - 1][0]
                         for i in range(max(seen, 1), len(timeline.states)))
    timeline.wait(resent, lambda: "the plant re-sending the state it waits at\n" + processes.output("plant_node"))
    stopped_at = timeline.latest()
    timeline.spin_for(1.5)
    assert timeline.latest() == stopped_at  # lockstep: the plant does not run on without commands
    # and it says why it waits (after command_timeout)
    timeline.wait(lambda: "no command for" in processes.output("plant_node"),
                  lambda: "the plant logging that it waits for a command\n" + processes.output("plant_node"))
    assert timeline.latest() == stopped_at
    processes.procs.pop("controller_node")
    processes.start(domain, "controller_node", *SIM)
    timeline.wait(lambda: timeline.latest() >= stopped_at + 1_000_000_000,
                  lambda: "the loop running 1 s on with the new controller\n" + processes.output("controller_node")
                  + f"\nits last report: {timeline.diagnostics.get('/controller_node')}")
    after = [s for s in timeline.states if s[0] > stopped_at]
    # no tick skipped from the state the plant waited at on: its stamps against its writer's
    # sequence numbers (a state this watcher missed beside a busy core, which the plant does not
    # wait for, is no gap)
    assert not skipped_ticks([s for s in timeline.states if s[0] >= stopped_at])
    e = error(after)
    assert np.all(np.isfinite(e)) and e[-200:].max() < 0.05  # a fresh controller learns again
    # The new process took the killed one's participant id; with the package's Fast DDS profile it
    # listens on UDP only, so no shared-memory port of the dead one could be taken over half-made
    # (fastdds_profiles.xml: one writer's states or references then never arrived, 1 restart in 30)
    from afc_ros.system import dds

    if dds.configure() == str(dds.PROFILES):  # not with a profile of the user's
        with open(f"/proc/{processes.procs['controller_node'].pid}/maps") as maps:
            assert "fastrtps_port" not in maps.read()
    codes = processes.stop()
    assert all(code == 0 for code in codes.values()), codes
    with capsys.disabled():
        print(f"\n  controller restart at t = {stopped_at / 1e9:.3f} s: resumed, max |e| over the last 0.2 s "
              f"{e[-200:].max():.4f} rad")
