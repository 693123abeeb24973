"""Time on the control grid, in integer nanoseconds.

ROS stamps are integer nanoseconds (sec, nanosec).  Tick k of a loop with period P is at
``k * P_ns`` ns, and every component converts that integer to seconds the same way, with
:func:`ns_to_seconds`, so the offline simulation and the ROS nodes evaluate the reference,
the disturbance and the integrator at bit-identical times.
"""

from __future__ import annotations

NS_PER_S = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    """Nearest integer nanosecond (periods such as 1/1000 s are not exact in binary)."""
    return int(round(seconds * NS_PER_S))


def ns_to_seconds(ns: int) -> float:
    """The one conversion used everywhere: correctly rounded ``ns / 1e9``."""
    return ns / NS_PER_S
