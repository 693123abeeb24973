"""The loop protocols of the nodes, without rclpy: plain classes that take the decoded inputs
(a state, a reference, a command, a tick of a timer, a time jump) with the times they need
passed in, and return what to send; and the messages read (``messages``) and built
(``outgoing``) by attribute access on the ROS message types.  The nodes convert messages and
own timers and publishers; every rule of the protocol (lockstep handshake, duplicates, grids,
timeouts, trips, the command grace) lives here and is tested by direct calls with a fake clock
(test/unit/test_protocol_*.py).  What only DDS can tell stays in the nodes: whether a subscriber is
matched (the first command waits for the plant's), whether a named node subscribed
(wait_for_node).  doc/architecture.md shows how a state flows through them.

``status`` (levels, Notify, labelled counters), ``plant`` (PlantLoop), ``controller``
(ControllerLoop and its paces), ``reference`` (which points the reference node sends when),
``source`` (the plant's command_source lock), ``messages`` and ``outgoing``.
"""

__all__ = ["controller", "messages", "outgoing", "plant", "reference", "source", "status"]
