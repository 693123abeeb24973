"""Where rclpy 7.1 (Jazzy) falls short of what the nodes need: each name outside rclpy's
public API that the package uses, behind one function here, with what it waits for upstream.
test/ros/test_upstream.py checks every one against the installed rclpy and fails naming it, so
an rclpy update that moves one breaks that test, not a node at a user's start.

* ``parameter_overrides``: the values a node was given (``--params-file``, ``-p``,
  ``parameter_overrides``), declared or not, for the unknown-key check and the "got ..." of a
  refused value.  rclcpp has ``NodeOptions::parameter_overrides()``; rclpy has no public
  accessor (no upstream issue found, 2026-12-22), so this reads ``Node._parameter_overrides``.
  Read strictly: a renamed attribute fails every node's start instead of switching the check
  off in silence.
* ``refuse_unoffered_transitions``: a lifecycle node's change_state service refuses a
  transition its current state does not offer (activate while unconfigured) with success =
  false, as rclcpp does.  rclpy 7.1 lets rcl's error escape the service callback and the node
  dies (ros2/rclpy#1209, fixed after Jazzy's release); this replaces the mixin's private,
  name-mangled handler, which its constructor binds to the service, and hands every valid
  request to it.  Remove with an rclpy that has the fix.
* ``lifecycle_state``: a lifecycle node's current state, by label, for what the node reports
  (diagnostics, a refused transition).  rclcpp has ``LifecycleNode::get_current_state()``;
  rclpy 7.1 has the ``~/get_state`` service only, so this reads ``_state_machine.current_state``
  (about 2 µs a call: the 1 kHz loop keeps its own "commanding" flag instead).
* ``events_executor``: rclpy's EventsExecutor, about 6x faster than the
  SingleThreadedExecutor for this loop, is ``rclpy.experimental`` in Jazzy.
"""

from __future__ import annotations

import contextlib
import sys
from typing import Dict, Mapping

from lifecycle_msgs.srv import ChangeState
from rclpy.lifecycle import LifecycleNodeMixin
from rclpy.node import Node
from rclpy.parameter import Parameter

#: LifecycleNodeMixin's change_state handler, as Python mangles its ``__on_change_state``.
CHANGE_STATE_HANDLER = "_LifecycleNodeMixin__on_change_state"


def parameter_overrides(node: Node) -> Mapping[str, Parameter]:
    """The parameter values given to ``node``, declared or not (rclpy: ``_parameter_overrides``)."""
    return node._parameter_overrides


def available_transitions(node: LifecycleNodeMixin) -> Dict[int, str]:
    """The transitions (id -> label) the lifecycle node's current state offers (rclpy:
    ``_state_machine.available_transitions``)."""
    return {t[0]: t[1] for t in node._state_machine.available_transitions}


def lifecycle_state(node: LifecycleNodeMixin) -> str:
    """The lifecycle node's current state, by label: unconfigured, inactive, active, finalized
    or a transition state (configuring, ...) while a transition runs (rclpy:
    ``_state_machine.current_state``)."""
    return node._state_machine.current_state[1]


def refuse_unoffered_transitions(cls: type) -> type:
    """A class decorator for a lifecycle node class: its change_state service answers a
    transition the current state does not offer with success = false, after the node's
    ``transition_refused(wanted, offered)`` says why, and hands every other request to the
    mixin's own handler (ros2/rclpy#1209)."""
    mixin = getattr(LifecycleNodeMixin, CHANGE_STATE_HANDLER)
    if not callable(getattr(cls, "transition_refused", None)):
        raise TypeError(f"{cls.__name__}: refuse_unoffered_transitions needs a transition_refused(wanted, offered)")

    def on_change_state(self, request: ChangeState.Request, response: ChangeState.Response) -> ChangeState.Response:
        offered = available_transitions(self)
        wanted = request.transition.label or request.transition.id
        if wanted not in offered and wanted not in offered.values():
            self.transition_refused(wanted, offered)
            response.success = False
            return response
        return mixin(self, request, response)

    setattr(cls, CHANGE_STATE_HANDLER, on_change_state)
    return cls


def events_executor(context=None):
    """rclpy's EventsExecutor (``rclpy.experimental`` in Jazzy).

    It enables faulthandler on sys.stderr, which fails when stderr is not a real file (pytest
    capture, notebooks); the process's original stderr is used then.
    """
    from rclpy.experimental.events_executor import EventsExecutor

    try:
        sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        with contextlib.redirect_stderr(sys.__stderr__):
            return EventsExecutor(context=context)
    return EventsExecutor(context=context)
