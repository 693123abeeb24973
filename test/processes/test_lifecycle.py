"""controller_node as a managed node, driven from another process through the standard
lifecycle services, the way ``ros2 lifecycle set`` (or a launch file, or a manager) drives it.

The plant, reference and controller run as the colcon-built executables; the test's own node
calls /controller_node/change_state and get_state and watches the commands, the states and
the law's internals.  Lockstep, so every assertion is about which messages come, not when.
"""

from __future__ import annotations

import signal
import time

import pytest
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from afc_ros.errors import Rejected
from afc_ros.nodes import qos
from afc_ros.protocol.messages import LabelledArray, joint_state_to_x

from support import PROGRESS_TIMEOUT, RosProbe

SIM = ("-p", "use_sim_time:=true")
ZERO = (0.0, 0.0)
RESEND_S = 2.0  # wall seconds before a request that changes nothing is sent again


class Lifecycle(RosProbe):
    """The test's node: a lifecycle client of controller_node, and a listener of what it commands."""

    def __init__(self, domain_id: int, log) -> None:
        super().__init__(domain_id, "lifecycle_client")
        self.log = log  # () -> the controller process's output so far, for a failure's message
        self.commands: list = []
        self.stamps: list = []  # state stamps, in arrival order
        self.theta_f: list = []  # ‖θ_f‖ of each update, from ~/state
        self.node.create_subscription(Float64MultiArray, "/effort_controller/commands",
                                      lambda m: self.commands.append(tuple(m.data)), qos.inbound(qos.COMMAND))
        self.node.create_subscription(JointState, "/joint_states", self._on_state, qos.inbound(qos.STATE))
        self.node.create_subscription(Float64MultiArray, "/controller_node/state",
                                      lambda m: self.theta_f.append(LabelledArray.parse(m)["theta_f_norm"]),
                                      qos.inbound(qos.STATE))
        self.change = self.node.create_client(ChangeState, "/controller_node/change_state")
        self.get = self.node.create_client(GetState, "/controller_node/get_state")
        self.answered: set = set()  # clients whose first contact was answered

    def _on_state(self, msg: JointState) -> None:
        try:
            self.stamps.append(joint_state_to_x(msg, ["joint1", "joint2"])[0])
        except Rejected:
            pass

    def call(self, client, request):
        if client not in self.answered:
            self._first_contact(client)
        if client is self.get:  # changes nothing: sent again while unanswered
            return self._until_answered(client, request)
        future = client.call_async(request)
        self.wait(future.done, lambda: f"an answer from {client.srv_name}; controller_node said:\n{self.log()}")
        return future.result()

    def _until_answered(self, client, request):
        """Send ``request`` (one that changes nothing) every RESEND_S until one is answered."""
        for _ in range(int(PROGRESS_TIMEOUT / RESEND_S)):
            future = client.call_async(request)
            resend_at = time.monotonic() + RESEND_S
            self.wait(lambda: future.done() or time.monotonic() > resend_at, "")
            if future.done():
                return future.result()
        pytest.fail(f"no answer from {client.srv_name} within {PROGRESS_TIMEOUT:g} s (wall); controller_node "
                    f"said:\n{self.log()}")

    def _first_contact(self, client) -> None:
        """Send a request that changes nothing until one is answered.  A server that has not yet
        matched the client's response reader drops its answer: rmw_fastrtps waits 100 ms for the
        match, then warns "failed to send response (timeout)", and the client waits for ever (a
        fresh-clone CI run beside a busy core).  ``service_is_ready`` only says the request side
        matched.  A get_state, or a change_state to a transition no state has, may be sent again."""
        harmless = (GetState.Request() if client is self.get
                    else ChangeState.Request(transition=Transition(label="first_contact")))
        self.wait(client.service_is_ready, f"{client.srv_name} available")
        self._until_answered(client, harmless)
        self.answered.add(client)

    def state(self) -> str:
        return self.call(self.get, GetState.Request()).current_state.label

    def transition(self, transition_id: int) -> bool:
        return self.call(self.change, ChangeState.Request(transition=Transition(id=transition_id))).success

    def spin_for(self, seconds: float) -> None:
        """A window in which something must NOT happen."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)


@pytest.fixture
def lifecycle(domain, processes):
    probe = Lifecycle(int(domain["ROS_DOMAIN_ID"]), lambda: processes.output("controller_node")[-3000:])
    yield probe
    probe.close()


def test_the_lifecycle_services_start_stop_and_resume_the_loop(domain, processes, lifecycle):
    processes.start(domain, "plant_node")
    processes.start(domain, "reference_node", *SIM)
    processes.start(domain, "controller_node", *SIM, "-p", "autostart:=false")
    assert lifecycle.state() == "unconfigured"
    lifecycle.spin_for(1.0)
    assert lifecycle.commands == [] and set(lifecycle.stamps) <= {0}  # nothing commands: the plant waits at t = 0

    assert lifecycle.transition(Transition.TRANSITION_CONFIGURE) and lifecycle.state() == "inactive"
    lifecycle.spin_for(1.0)
    assert lifecycle.commands == [] and set(lifecycle.stamps) <= {0}  # configured, not commanding

    assert lifecycle.transition(Transition.TRANSITION_ACTIVATE) and lifecycle.state() == "active"
    lifecycle.wait(lambda: max(lifecycle.stamps, default=0) >= 500_000_000,
                   lambda: "0.5 s of loop once active\n" + processes.output("controller_node"))
    learned = lifecycle.theta_f[-1]

    assert lifecycle.transition(Transition.TRANSITION_DEACTIVATE) and lifecycle.state() == "inactive"
    lifecycle.wait(lambda: ZERO in lifecycle.commands, "the zero command of deactivate")
    lifecycle.spin_for(1.0)  # the plant waits (lockstep): its re-sent states are not answered
    sent, stopped_at = len(lifecycle.commands), max(lifecycle.stamps)
    assert lifecycle.commands[-1] == ZERO and lifecycle.commands.count(ZERO) == 1  # one zero, the last command
    lifecycle.spin_for(1.0)
    assert len(lifecycle.commands) == sent and max(lifecycle.stamps) == stopped_at  # then silence

    updates = len(lifecycle.theta_f)
    assert lifecycle.transition(Transition.TRANSITION_ACTIVATE)
    lifecycle.wait(lambda: max(lifecycle.stamps) >= stopped_at + 200_000_000, "the loop resuming")
    # the law kept what it learned: ‖θ_f‖ goes on from where it was, not from its initial value
    assert lifecycle.theta_f[updates] == pytest.approx(learned, rel=0.05)
    assert lifecycle.theta_f[0] != pytest.approx(learned, rel=0.05)

    before_stop = len(lifecycle.commands)
    assert processes.stop_one("controller_node", signal.SIGINT) == 0
    lifecycle.spin_for(0.5)
    assert lifecycle.commands[-1] == ZERO and len(lifecycle.commands) > before_stop  # SIGINT: zero once
    assert "shutting down: zero torque commanded once" in processes.output("controller_node")


def test_cleanup_forgets_and_an_invalid_transition_is_refused(domain, processes, lifecycle):
    processes.start(domain, "plant_node")
    processes.start(domain, "reference_node", *SIM)
    processes.start(domain, "controller_node", *SIM, "-p", "autostart:=false")
    assert not lifecycle.transition(Transition.TRANSITION_ACTIVATE)  # unconfigured cannot activate
    assert lifecycle.state() == "unconfigured"
    assert lifecycle.transition(Transition.TRANSITION_CONFIGURE)
    assert lifecycle.transition(Transition.TRANSITION_ACTIVATE)
    lifecycle.wait(lambda: max(lifecycle.stamps, default=0) >= 300_000_000, "0.3 s of loop")
    assert lifecycle.transition(Transition.TRANSITION_DEACTIVATE)
    assert lifecycle.transition(Transition.TRANSITION_CLEANUP) and lifecycle.state() == "unconfigured"
    assert "cleaned up: unconfigured" in processes.output("controller_node")
    assert lifecycle.transition(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
    get = lifecycle.call(lifecycle.get, GetState.Request()).current_state
    assert (get.id, get.label) == (State.PRIMARY_STATE_FINALIZED, "finalized")
    assert "transition 3 refused: from unconfigured only configure, shutdown" in processes.output("controller_node")
