"""Commands from one publisher only (plant_node's ``command_source: first``).

Any participant of a DDS domain may publish on the command topic, and the plant applies what
it receives (the ros2_control convention: a forward command controller takes every message).
For a user's own arm the plant can instead lock onto the command publisher it found when the
loop started, and refuse the others' messages.

rclpy 7.1 does not say which writer sent a message (its MessageInfo carries no publisher GID),
but it gives the writer's **publication sequence number**, which each DDS writer counts up by
one per sample.  So the plant locks at a moment the graph shows exactly one publisher, takes
that writer's next sample as the start of the stream, and then accepts a sample only if its
number continues the stream: above the last one accepted, by at most ``window`` (samples the
reader's history dropped in real time leave a gap; the writer's history is 1000; in lockstep
nothing is dropped, and plant_node's window is 1).  A foreign
writer's numbers start at 1 and run on their own, so its samples fall outside; it is named
from the graph.  When the locked publisher leaves the graph (a controller restarted), the lock
is released and taken again once exactly one publisher remains.

An accident guard (a second controller, a teleop, a replayed bag), not security: a participant
that wants to can publish numbers that fit.  doc/security.md says how to close the domain.
No rclpy import.
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

Endpoint = Tuple[str, bytes]  # (node name, endpoint GID) of a publisher in the graph


class SingleSource:
    """The lock onto one command publisher, and its counts (see the module docstring)."""

    def __init__(self, window: int) -> None:
        self.window = window
        self.locked: Optional[Endpoint] = None
        self.last: Optional[int] = None  # sequence number of the last sample accepted
        self.refused = 0
        self.others: Tuple[str, ...] = ()  # the other publishers' names, from the latest graph

    def on_graph(self, publishers: Sequence[Endpoint]) -> Optional[str]:
        """The command topic's publishers now; what changed, for the log ('' if nothing)."""
        gids = [gid for _, gid in publishers]
        if self.locked is not None and self.locked[1] not in gids:
            gone, self.locked, self.last = self.locked[0], None, None
            note = f"command publisher {gone} left"
        else:
            note = ""
        if self.locked is None and len(publishers) == 1:
            self.locked, self.last = publishers[0], None
            note = (note + "; " if note else "") + f"commands accepted from {publishers[0][0]} only"
        self.others = tuple(name for name, gid in publishers if self.locked is None or gid != self.locked[1])
        return note

    def accept(self, sequence: Optional[int]) -> bool:
        """Whether a sample numbered ``sequence`` (None: the middleware gave none) continues the
        locked publisher's stream; counted when refused."""
        if self.locked is None or sequence is None or (self.last is None and self.others):
            self.refused += 1  # no lock, or a stream to start while another publisher is there
            return False
        if self.last is None or self.last < sequence <= self.last + self.window:
            self.last = sequence
            return True
        self.refused += 1
        return False
