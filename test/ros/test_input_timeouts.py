"""Safe outputs when an input stops, with real nodes on real DDS (one process).

* plant_node in real time whose commands stop: zero torque after command_timeout (or the
  last command, with on_command_timeout: hold), flagged on /diagnostics;
* controller_node in real time whose joint states stop: zero-torque commands after
  state_timeout, flagged; control resumes when states return.

The tests wait on progress (``Harness.spin_until``: a count reached, a report seen), never
for a fixed wall time followed by a count; fixed windows remain only where something must
not happen.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from afc_ros.nodes import qos
from afc_ros.nodes.controller_node import ControllerNode
from afc_ros.nodes.plant_node import PlantNode
from afc_ros.nodes.reference_node import ReferenceNode
from afc_ros.nodes.upstream import events_executor

from support import PROGRESS_TIMEOUT, SCENARIOS, spin_until


class Harness:
    """Nodes under test plus a probe node, spun by one EventsExecutor."""

    def __init__(self) -> None:
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, args=["--ros-args", "--params-file", str(SCENARIOS / "paper_b.yaml")])
        self.probe = rclpy.create_node("probe", context=self.ctx)
        self.executor = events_executor(context=self.ctx)
        self.executor.add_node(self.probe)
        self.nodes = []
        self.diagnostics: dict = {}
        self.probe.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, qos.DIAGNOSTICS)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            self.diagnostics[s.name.split(":")[0]] = (s.message, {kv.key: kv.value for kv in s.values})

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def _spin_once(self, each=None) -> None:
        if each:
            each()
        self.executor.spin_once(timeout_sec=0.001)

    def spin(self, seconds: float, each=None) -> None:
        """Spin for a fixed wall time: only for windows in which something must NOT happen."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._spin_once(each)

    def spin_until(self, done, what, each=None, timeout: float = PROGRESS_TIMEOUT) -> None:
        """Spin (calling ``each`` before every spin) until ``done()``; fail naming ``what``."""
        spin_until(lambda: self._spin_once(each), done, what, timeout)

    def report(self, node: str):
        """(message, values) of the latest /diagnostics status of ``node``, or ("", {})."""
        return self.diagnostics.get(node, ("", {}))

    def close(self) -> None:
        self.executor.shutdown()
        for n in [*self.nodes, self.probe]:
            n.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture
def harness():
    h = Harness()
    yield h
    h.close()


@pytest.mark.parametrize("policy", ["zero", "hold"])
def test_plant_without_commands_lets_go_or_holds_as_configured(harness, policy):
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("wait_for_controller", value=False),
        Parameter("command_timeout", value=0.2), Parameter("on_command_timeout", value=policy)]))
    efforts = []
    harness.probe.create_subscription(JointState, "/joint_states", lambda m: efforts.append(tuple(m.effort)),
                                      qos.inbound(qos.STATE))
    pub = harness.probe.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    last = [0.0]

    def command() -> None:
        if time.monotonic() - last[0] > 0.005:
            pub.publish(Float64MultiArray(data=[5.0, -3.0]))
            last[0] = time.monotonic()

    harness.spin_until(lambda: (5.0, -3.0) in efforts[-50:], "the plant applying the commanded 5 / -3 N m",
                       each=command)  # a controller commanding 5 / -3 N m
    harness.diagnostics.clear()
    # ... then silent: past command_timeout, and a diagnostics report saying so (with zero: of
    # a step already made at zero torque)
    harness.spin_until(lambda: "no command for 0.2 s" in harness.report("/plant_node")[0]
                       and (policy == "hold" or int(harness.report("/plant_node")[1]["command timeout steps"]) > 0),
                       lambda: f"a plant report of the command timeout (last: {harness.report('/plant_node')})")
    efforts.clear()
    harness.spin_until(lambda: len(efforts) >= 100, "100 states after the command timeout")
    late = efforts[len(efforts) // 2:]
    assert late and all(e == ((0.0, 0.0) if policy == "zero" else (5.0, -3.0)) for e in late)
    message, values = harness.diagnostics["/plant_node"]
    assert "no command for 0.2 s" in message
    assert (int(values["command timeout steps"]) > 0) == (policy == "zero")
    assert plant.loop.started


def test_controller_without_states_commands_zero_then_resumes(harness):
    sim = Parameter("use_sim_time", value=False)
    harness.add(ReferenceNode(context=harness.ctx, parameter_overrides=[sim]))
    controller = harness.add(ControllerNode(context=harness.ctx, parameter_overrides=[
        sim, Parameter("mode", value="realtime"), Parameter("state_timeout", value=0.1)]))
    commands = []
    harness.probe.create_subscription(Float64MultiArray, "/effort_controller/commands",
                                      lambda m: commands.append(tuple(m.data)), qos.inbound(qos.COMMAND))
    # a plant stand-in: the plant's own subscription, so the controller's command gate opens
    harness.probe.create_subscription(Float64MultiArray, "/effort_controller/commands", lambda m: None, qos.COMMAND)
    pub = harness.probe.create_publisher(JointState, "/joint_states", qos.STATE)
    last = [0.0]

    def state() -> None:
        if time.monotonic() - last[0] > 0.002:
            msg = JointState(name=["joint1", "joint2"], position=[0.4, 0.2], velocity=[0.0, 0.0])
            msg.header.stamp = controller.get_clock().now().to_msg()
            pub.publish(msg)
            last[0] = time.monotonic()

    harness.spin_until(lambda: controller.loop.counters.updates > 100 and any(c != (0.0, 0.0) for c in commands[-20:]),
                       lambda: f"100 controller updates with commands (updates {controller.loop.counters.updates}, "
                               f"commands {len(commands)})", each=state)
    commands.clear()
    # the states stop: after state_timeout (wall) the controller commands zero torque
    zero = (0.0, 0.0)
    harness.spin_until(lambda: controller.loop.counters.stale_episodes >= 1 and zero in commands,
                       "a zero-torque command after the states stopped")
    updates = controller.loop.counters.updates
    harness.spin(1.2)
    assert controller.loop.counters.updates == updates  # no update without a state: nothing learned from nothing
    harness.spin_until(lambda: "commanding zero torque" in harness.report("/controller_node")[0],
                       lambda: f"a controller report of the state timeout (last: {harness.report('/controller_node')})")
    assert controller.loop.counters.updates == updates
    # zero torque from the timeout on (answers to states still in flight may come before it)
    assert all(c == zero for c in commands[commands.index(zero):])
    message, values = harness.diagnostics["/controller_node"]
    assert "commanding zero torque" in message and int(values["state timeouts (zero torque)"]) == 1
    commands.clear()
    harness.spin_until(lambda: controller.loop.counters.updates > updates and any(c != zero for c in commands[-20:]),
                       "control resuming once the states are back", each=state)  # states are back


def test_divergence_trip_stops_commanding_keeps_parameters_and_resets(harness):
    """trip.max_error 0.3 rad against the initial error of 0.5 rad: the controller trips on
    the first state, answers every state with zero torque (lockstep goes on), learns nothing,
    reports ERROR; after trip.max_error is raised and ~/reset_trip called, control resumes."""
    from std_srvs.srv import Trigger

    sim = Parameter("use_sim_time", value=True)
    harness.add(ReferenceNode(context=harness.ctx, parameter_overrides=[sim]))
    controller = harness.add(ControllerNode(context=harness.ctx, parameter_overrides=[
        sim, Parameter("trip.max_error", value=0.3)]))
    plant = harness.add(PlantNode(context=harness.ctx))
    efforts = []
    harness.probe.create_subscription(JointState, "/joint_states", lambda m: efforts.append(tuple(m.effort)),
                                      qos.inbound(qos.STATE))
    theta0 = controller.law.state.theta.copy()
    harness.spin_until(lambda: plant.loop.k > 100 and harness.report("/controller_node")[0].startswith("tripped"),
                       lambda: f"100 plant steps and a controller report of the trip (steps {plant.loop.k}, "
                               f"last report {harness.report('/controller_node')[0]!r})")
    assert controller.loop.tripped and "|e| = 0.5 rad > trip.max_error 0.3 rad" in controller.loop.tripped
    assert plant.loop.k > 100 and set(efforts[1:]) == {(0.0, 0.0)}  # the loop runs, on zero torque
    assert np.array_equal(controller.law.state.theta, theta0) and controller.loop.counters.updates == 0
    message, values = harness.diagnostics["/controller_node"]
    assert message.startswith("tripped at t = 0.000 s") and values["trips"] == "1"

    assert controller.set_parameters([Parameter("trip.max_error", value=100.0)])[0].successful
    client = harness.probe.create_client(Trigger, "/controller_node/reset_trip")
    assert client.wait_for_service(timeout_sec=PROGRESS_TIMEOUT)
    future = client.call_async(Trigger.Request())
    updates = lambda: (f"the reset answered ({future.done()}) "
                       f"and 100 updates after it ({controller.loop.counters.updates})")
    harness.spin_until(lambda: future.done() and controller.loop.counters.updates > 100
                       and any(e != (0.0, 0.0) for e in efforts[-50:]), updates)
    assert future.done() and future.result().success and "trip reset" in future.result().message
    assert controller.loop.tripped is None and controller.loop.counters.updates > 100
    assert any(e != (0.0, 0.0) for e in efforts[-50:])  # commanding again
    assert not np.array_equal(controller.law.state.theta, theta0)  # and learning


def test_plant_stops_at_its_last_finite_state_when_the_simulation_diverges(harness):
    """A finite but absurd torque (1e300 N m, no effort_limit) overflows the integration: the
    plant stops its clock and states at the last finite state, reports ERROR, ignores later
    commands, and keeps running its node (no traceback, never a non-finite JointState)."""
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[
        Parameter("wait_for_controller", value=False)]))
    states = []
    harness.probe.create_subscription(JointState, "/joint_states", states.append, qos.inbound(qos.STATE))
    pub = harness.probe.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    harness.spin_until(lambda: plant.loop.started and len(states) >= 1 and pub.get_subscription_count() >= 1,
                       "the plant started, its first state seen, our command publisher matched")
    for i in range(20):  # lockstep: each command advances one step
        pub.publish(Float64MultiArray(data=[1.0, -1.0]))
        harness.spin_until(lambda: plant.loop.k >= i + 1, f"plant step {i + 1}")
    assert plant.loop.k == 20 and plant.loop.diverged is None
    pub.publish(Float64MultiArray(data=[1e300, 1e300]))
    harness.spin_until(lambda: plant.loop.diverged is not None, "the plant stopping on the diverged step")
    assert plant.loop.diverged and "under torque [1e+300, 1e+300] N m" in plant.loop.diverged
    assert plant.loop.k == 20  # the step that diverged never happened
    for _ in range(5):
        pub.publish(Float64MultiArray(data=[1.0, -1.0]))
    # later commands are ignored (counted); a diagnostics report with the count comes
    ignored = lambda: harness.report("/plant_node")[1].get("commands before start or after divergence")
    harness.spin_until(lambda: plant.loop.counters.unexpected >= 5 and ignored() == str(plant.loop.counters.unexpected)
                       and any(m.header.stamp.nanosec == 20_000_000 for m in states),
                       lambda: f"5 commands counted as ignored and reported (counted {plant.loop.counters.unexpected}, "
                               f"reported {ignored()})")
    assert plant.loop.k == 20 and plant.loop.counters.unexpected == 5
    assert all(np.all(np.isfinite(list(m.position) + list(m.velocity))) for m in states)
    assert max(m.header.stamp.nanosec for m in states) == 20_000_000  # t = 0.020 s was the last state
    message, values = harness.diagnostics["/plant_node"]
    assert message.startswith("simulation diverged") and values["commands before start or after divergence"] == "5"


def test_controller_warns_when_the_plant_steps_at_another_period(harness):
    """A plant stepping 2 ms (its own file) against control_rate 1 kHz: the law would adapt at
    half speed.  Every state is counted as off the control period, and /diagnostics says why."""
    sim = Parameter("use_sim_time", value=True)
    harness.add(ReferenceNode(context=harness.ctx, parameter_overrides=[sim]))
    controller = harness.add(ControllerNode(context=harness.ctx, parameter_overrides=[sim]))
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[Parameter("step_size", value=0.002)]))
    off = lambda: int(harness.report("/controller_node")[1].get("states off the control period", 0))
    harness.spin_until(lambda: plant.loop.k > 100 and off() > 100,
                       lambda: f"100 plant steps and a report of > 100 states off the period ({plant.loop.k}, {off()})")
    assert plant.loop.k > 100 and controller.loop.counters.off_period >= plant.loop.k - 2
    message, values = harness.diagnostics["/controller_node"]
    assert message == "states 2 ms apart, control period 1 ms: plant step_size must be 1/control_rate"
    assert int(values["states off the control period"]) > 100


def test_plant_in_lockstep_warns_about_a_second_command_publisher(harness):
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[
        Parameter("wait_for_controller", value=False)]))
    first = harness.probe.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    second = harness.probe.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    publishers = lambda: harness.report("/plant_node")[1].get("command publishers")
    harness.spin_until(lambda: publishers() == "2", lambda: f"a plant report of 2 command publishers ({publishers()})")
    message, values = harness.diagnostics["/plant_node"]
    assert plant.command_publishers == 2 and values["command publishers"] == "2"
    assert message == "2 command publishers: lockstep needs exactly one"
    harness.probe.destroy_publisher(second)
    harness.spin_until(lambda: publishers() == "1", lambda: f"a plant report of 1 command publisher ({publishers()})")
    message, values = harness.diagnostics["/plant_node"]
    assert plant.command_publishers == 1 and "command publishers" not in message
    first.publish(Float64MultiArray(data=[1.0, 1.0]))
    harness.spin_until(lambda: plant.loop.k >= 1, "a plant step on the command")
    harness.spin(0.1)
    assert plant.loop.k == 1  # one publisher: the loop steps as always


def test_real_time_plant_waits_for_a_controller_with_a_reference(harness):
    """Real time, the reference node not up yet: the controller has states but nothing to
    track, commands nothing (not even its state-timeout zero), and the plant's clock does not
    start; once the reference comes, the first command starts it and the arm is tracked."""
    sim = Parameter("use_sim_time", value=True)
    realtime = Parameter("mode", value="realtime")
    controller = harness.add(ControllerNode(context=harness.ctx, parameter_overrides=[sim, realtime]))
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[realtime]))
    commands = []
    harness.probe.create_subscription(Float64MultiArray, "/effort_controller/commands",
                                      lambda m: commands.append(tuple(m.data)), qos.inbound(qos.COMMAND))
    harness.spin_until(lambda: (plant.loop.started and plant.loop.counters.resent >= 1
                                and controller.loop.pending is not None),
                       "the plant started, state 0 re-sent, the controller holding it")
    harness.spin(0.5)  # nothing to track: no command may come
    # state 0 out (and re-sent), clock stopped
    assert plant.loop.started and plant.loop.k == 0 and plant.loop.counters.resent >= 1
    assert controller.loop.counters.updates == 0 and controller.loop.pending is not None and not commands
    harness.add(ReferenceNode(context=harness.ctx, parameter_overrides=[sim]))
    harness.spin_until(lambda: controller.loop.counters.updates > 500 and plant.loop.k > 500 and commands,
                       lambda: f"500 updates and steps once the reference came "
                               f"({controller.loop.counters.updates}, {plant.loop.k})")
    assert controller.loop.counters.updates > 500 and plant.loop.k > 500 and commands
    assert controller.loop.counters.stale_episodes == 0


def test_real_time_updates_follow_the_control_grid_whatever_the_plant_step(harness):
    """A plant stepping 0.75 ms in real time, the law at 1 kHz: the controller answers the first
    state at or past each 1 ms grid time, so updates plus counted skips cover every grid time
    (answering one period after the previous update would make one update per 1.5 ms and
    adapt a third too slowly, uncounted)."""
    sim = Parameter("use_sim_time", value=True)
    realtime = Parameter("mode", value="realtime")
    harness.add(ReferenceNode(context=harness.ctx, parameter_overrides=[sim]))
    controller = harness.add(ControllerNode(context=harness.ctx, parameter_overrides=[sim, realtime]))
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[realtime,
                                                                            Parameter("step_size", value=0.00075)]))
    harness.spin_until(lambda: controller.loop.last_ns is not None and controller.loop.last_ns >= 1_500_000_000,
                       lambda: f"1.5 s of states answered (controller at {controller.loop.last_ns}, "
                               f"plant step {plant.loop.k})")
    grid_times = controller.loop.last_ns // 1_000_000 + 1  # the grid starts at the first update, t = 0
    assert controller.loop.counters.updates + controller.loop.counters.skipped == grid_times
    assert controller.loop.counters.updates > 0.2 * grid_times  # the law ran (a loaded machine skips more, counted)


def test_real_time_plant_waits_a_grace_for_a_missing_command_then_holds_the_previous(harness):
    """A controller that answers only every other state (as if it overran): on the unanswered
    ticks the plant waits command_grace of a period, then steps under the previous command,
    counted as held; it never stalls and never applies a command twice as new.  Each command
    can make at most one step not held, so held >= steps - commands sent, whatever the speed."""
    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[
        Parameter("mode", value="realtime"), Parameter("wait_for_controller", value=False),
        Parameter("command_grace", value=0.5)]))
    pub = harness.probe.create_publisher(Float64MultiArray, "/effort_controller/commands", qos.COMMAND)
    states, sent = [], [0]

    def on_state(msg: JointState) -> None:
        k = round((msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec) / 1e6)
        states.append((k, tuple(msg.effort)))
        if k % 2 == 0:  # the command answering state k carries k
            pub.publish(Float64MultiArray(data=[float(k), -float(k)]))
            sent[0] += 1

    harness.probe.create_subscription(JointState, "/joint_states", on_state, qos.inbound(qos.STATE))
    harness.spin_until(lambda: plant.loop.k >= 600 and sent[0] >= 200,
                       lambda: f"600 real-time steps, 200 commands ({plant.loop.k}, {sent[0]})")
    assert plant.loop.counters.held >= plant.loop.k - sent[0]
    assert plant.loop.counters.held >= 0.4 * plant.loop.k  # the unanswered half at least
    applied = [(k, e) for k, e in states if e != (0.0, 0.0)]
    assert len(applied) > 300
    # every step ran under a command that answered an earlier state, the newest one or one held
    assert all(e[0] <= k - 1 and e[0] % 2 == 0 and e == (e[0], -e[0]) for k, e in applied)
    fresh = sum(e[0] == k - 1 for k, e in applied)  # under the command answering the state just before
    assert fresh <= sent[0]


def test_plant_waits_for_the_named_subscriber_before_its_clock_starts(harness, tmp_path):
    """wait_for_node: recorder_node: no state, no /clock before a recorder subscribes (and
    /diagnostics says what it waits for); a recorder comes and the plant starts.  Set to ''
    at run time, the wait ends without one."""
    from afc_ros.nodes.recorder_node import RecorderNode

    plant = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[
        Parameter("wait_for_controller", value=False), Parameter("wait_for_node", value="recorder_node")]))
    waiting = "waiting for recorder_node on /joint_states, /clock (wait_for_node)"
    harness.spin_until(lambda: harness.report("/plant_node")[0] == waiting,
                       lambda: f"a plant report of the wait ({harness.report('/plant_node')})")
    assert not plant.loop.started and plant.loop.k == 0
    recorder = harness.add(RecorderNode(context=harness.ctx, parameter_overrides=[
        Parameter("output", value=str(tmp_path / "bag"))]))
    harness.spin_until(lambda: plant.loop.started, "the plant starting once recorder_node subscribed")
    recorder.close()

    other = harness.add(PlantNode(context=harness.ctx, parameter_overrides=[
        Parameter("wait_for_controller", value=False), Parameter("wait_for_node", value="/nobody/recorder_node")]))
    harness.spin(0.3)
    assert not other.loop.started  # /ns/name: that node only, and it does not exist
    assert other.set_parameters([Parameter("wait_for_node", value="")])[0].successful
    harness.spin_until(lambda: other.loop.started, "the plant starting once wait_for_node was cleared")


def test_lockstep_controller_names_a_second_joint_states_publisher(harness):
    """A stray second plant (here a probe's publisher) on the domain: the controller names both
    publishers in a warning and on /diagnostics instead of following two arms silently."""
    sim = Parameter("use_sim_time", value=True)
    harness.add(ControllerNode(context=harness.ctx, parameter_overrides=[sim]))
    harness.add(PlantNode(context=harness.ctx, parameter_overrides=[Parameter("wait_for_controller", value=False)]))
    stray = harness.probe.create_publisher(JointState, "/joint_states", qos.STATE)
    expected = "2 joint_states publishers (/plant_node, /probe): lockstep needs exactly one plant"
    harness.spin_until(lambda: harness.report("/controller_node")[0] == expected,
                       lambda: f"a controller report naming both ({harness.report('/controller_node')})")
    assert harness.report("/controller_node")[1]["joint_states publishers"] == "2"
    harness.probe.destroy_publisher(stray)
    harness.spin_until(lambda: harness.report("/controller_node")[1].get("joint_states publishers") == "1",
                       lambda: f"a report of one publisher again ({harness.report('/controller_node')})")
