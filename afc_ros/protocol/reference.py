"""The reference node's protocol: which points of the reference's grid to publish, and when.

* Each point of the grid k * sample_period goes out once and ahead of time: at node time t,
  the points not yet published up to ``horizon_points`` past the grid point at or after t
  (half the traffic of overlapping horizons).  A controller that starts late gets the points
  it missed from the topic's transient-local history.
* While the node's clock stands still no point falls due: with sim time, a lockstep plant
  waiting for a command (a controller killed and restarted, or not there yet) stops /clock.
  The restarted controller then depends on one delivery, the history, and DDS does not always
  complete it: on a loaded machine a late-joining reader can be matched and never receive the
  history (seen with Fast DDS beside a busy core: the restarted controller's subscription
  matched, nothing in its queue).  Nothing would come after it, and the loop would wait for
  ever.  So the horizon from now on (the points already published, the same values: a
  running controller takes them without effect) is re-sent while the clock stands still, once
  ``RESEND_S`` of wall time has passed, when a reader joined since the last message (the
  publisher's matched count rose): the restarted controller gets it live.  Once per joining
  reader, not every ``RESEND_S``: every copy stays in the transient-local history, and a
  controller that joins after a long standstill had to take each (a 5000-point horizon is
  440 kB and about 90 ms to deserialise and read): ten copies held a real-time controller's
  first second of control, and the arm fell.  A moving clock (wall time, or the loop
  running) re-sends nothing.
* After a time jump back or a change of the reference's shape (``restart``) the grid is
  published again from now.
No rclpy import: the times are arguments, so each rule is a direct call in a test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Optional

from .status import counter, labelled

RESEND_S = 0.5  # wall seconds of a standing clock, and since the last message, before the horizon is re-sent
#                 (to a reader that joined since)


class Horizon(NamedTuple):
    """What to publish: the grid points ``first`` to ``last`` (excluded), by index;
    ``resent``: a copy of points published before (the clock stands still)."""

    first: int
    last: int
    resent: bool = False


@dataclass
class ReferenceCounters:
    """What the protocol counts; each field's label is its /diagnostics key."""

    messages: int = counter("messages")
    resent: int = counter("horizons re-sent (clock standing still)")


class ReferenceLoop:
    """The protocol around one reference (see the module docstring).  ``step_ns``: the grid's
    sample period; ``horizon_points``: how far ahead of now the published points reach."""

    def __init__(self, step_ns: int, horizon_points: int) -> None:
        self.step_ns, self.horizon_points = step_ns, horizon_points
        self.counters = ReferenceCounters()
        self.next_index = 0  # first grid point not published yet
        self._clock_ns: Optional[int] = None  # the node time seen last
        self._clock_since = -math.inf  # wall time the node time took that value
        self._sent = -math.inf  # wall time of the last message
        self._readers = 0  # the publisher's matched readers at the last message (or fewer since)

    def due(self, now_ns: int, now: float, readers: int = 0) -> Optional[Horizon]:
        """At node time ``now_ns`` and wall time ``now`` (monotonic seconds), with ``readers``
        matched to the publisher: the points to publish, or None.  Idempotent: call it as often
        as convenient (a timer on each clock)."""
        if now_ns != self._clock_ns:
            self._clock_ns, self._clock_since = now_ns, now
        self._readers = min(self._readers, readers)  # one left: its return is a new reader
        current = -(-now_ns // self.step_ns)  # ceil: the grid point at or after now
        first, last = max(current, self.next_index), current + self.horizon_points
        if last > first:
            self.next_index = last
            return self._sent_at(now, readers, Horizon(first, last))
        if (self.next_index > current and readers > self._readers
                and now - max(self._clock_since, self._sent) >= RESEND_S):
            # a reader that joined (and may have missed the history) gets the horizon it needs from
            # now on, which would otherwise never come while the clock stands still
            self.counters.resent += 1
            return self._sent_at(now, readers, Horizon(current, self.next_index, resent=True))
        return None

    def _sent_at(self, now: float, readers: int, horizon: Horizon) -> Horizon:
        self._sent, self._readers = now, readers
        self.counters.messages += 1
        return horizon

    def restart(self) -> None:
        """The clock went back, or the shape changed: publish the grid again from now on."""
        self.next_index = 0

    def values(self) -> dict:
        """The counters under their /diagnostics labels."""
        return labelled(self.counters)
