"""The names outside rclpy's public API that afc_ros.nodes.upstream uses, checked against the
installed rclpy: an rclpy update that moves one fails here, naming it, before a user's node
fails at start (or, worse, a check switches off)."""

from __future__ import annotations

import pytest
import rclpy
from lifecycle_msgs.srv import ChangeState
from rclpy.lifecycle import LifecycleNode, LifecycleNodeMixin
from rclpy.node import Node
from rclpy.parameter import Parameter

from afc_ros.nodes import upstream


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "-p", "given_on_the_command_line:=7"])
    yield ctx
    rclpy.try_shutdown(context=ctx)


def test_a_node_s_given_values_are_read_declared_or_not(context):
    node = Node("upstream_check", context=context, parameter_overrides=[Parameter("given_in_code", value=1.5)])
    try:
        given = upstream.parameter_overrides(node)
        assert given["given_in_code"].value == 1.5, "rclpy changed Node._parameter_overrides"
        assert given["given_on_the_command_line"].value == 7, "rclpy changed Node._parameter_overrides"
    finally:
        node.destroy_node()


class _Refusing(LifecycleNode):
    def __init__(self, context) -> None:
        self.refused = []
        super().__init__("upstream_lifecycle_check", context=context)

    def transition_refused(self, wanted, offered) -> None:
        self.refused.append((wanted, sorted(offered.values())))


def test_a_transition_the_state_does_not_offer_is_refused_and_a_valid_one_goes_through(context):
    """ros2/rclpy#1209's workaround: the mixin's private change_state handler is there to be
    replaced, the state machine lists what it offers, and the replacement hands a valid
    request to the original."""
    assert callable(getattr(LifecycleNodeMixin, upstream.CHANGE_STATE_HANDLER, None)), \
        f"rclpy's LifecycleNodeMixin has no {upstream.CHANGE_STATE_HANDLER} any more"
    cls = upstream.refuse_unoffered_transitions(type("RefusingNode", (_Refusing,), {}))
    node = cls(context)
    try:
        assert sorted(upstream.available_transitions(node).values()) == ["configure", "shutdown"]
        assert upstream.lifecycle_state(node) == "unconfigured"
        request = ChangeState.Request()
        request.transition.label = "activate"
        assert not node._LifecycleNodeMixin__on_change_state(request, ChangeState.Response()).success
        assert node.refused == [("activate", ["configure", "shutdown"])]
        request.transition.label = "configure"
        assert node._LifecycleNodeMixin__on_change_state(request, ChangeState.Response()).success
        assert "activate" in upstream.available_transitions(node).values()  # now inactive
        assert upstream.lifecycle_state(node) == "inactive", "rclpy changed _state_machine.current_state"
    finally:
        node.destroy_node()
    with pytest.raises(TypeError, match="needs a transition_refused"):
        upstream.refuse_unoffered_transitions(type("Silent", (LifecycleNode,), {}))


def test_the_events_executor_is_where_jazzy_has_it_and_runs_a_timer(context):
    executor = upstream.events_executor(context=context)
    node = Node("upstream_executor_check", context=context)
    fired = []
    node.create_timer(0.001, lambda: fired.append(True))
    try:
        assert type(executor).__name__ == "EventsExecutor", type(executor)
        executor.add_node(node)
        for _ in range(200):
            executor.spin_once(timeout_sec=0.05)
            if fired:
                break
        assert fired, "the EventsExecutor ran no timer callback in 200 spins"
    finally:
        executor.shutdown()
        node.destroy_node()
