"""What a recorded topic covers: its first and last time, and the gaps between its messages.

The recorder keeps one :class:`Coverage` per topic and writes them into the bag's metadata
(``custom_data["coverage"]``, JSON); ``python -m afc_ros.bag info`` prints them.

Times are the messages' own stamps where the type starts with one (``std_msgs/Header`` or
``builtin_interfaces/Time``: the states, the reference, /clock, /diagnostics), else the
receive times on the recorder's clock (the commands, ``~/state``).  Gaps are judged on
stamps only: receive times carry the recorder's scheduling, not the topic's.  A gap is an
interval longer than ``GAP_FACTOR`` times the topic's usual interval, the most common one,
provided it accounts for at least half of the intervals (a regular topic: one message per
tick, per /clock period); an irregular topic (/diagnostics from several nodes) has no usual
interval and so no gaps.  Memory stays bounded: intervals are counted by value (a regular
topic has a handful of values), at most ``MAX_DISTINCT`` of them, and only the
``KEEP_GAPS`` largest intervals are kept with their place.
"""

from __future__ import annotations

import heapq
import json
import struct
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Tuple

GAP_FACTOR = 2.0
MAX_DISTINCT = 1000
KEEP_GAPS = 20
MIXED_CLOCKS_NS = 10**9 * 86400 * 365  # a span of over a year: sim-time and wall-time stamps on one topic
STAMPED, RECEIVED = "stamp", "receive time"
_TIME = {0: struct.Struct(">iI"), 1: struct.Struct("<iI")}  # by the CDR encapsulation's endianness byte


def cdr_stamp_ns(data: bytes) -> int:
    """The stamp a serialized message starts with (after the 4-byte CDR encapsulation
    header), for a type whose first field is a Header or a Time (msgdef.starts_with_stamp)."""
    sec, nanosec = _TIME[data[1] & 1].unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


@dataclass
class Coverage:
    """The times one topic's messages cover (see the module docstring for the rules)."""

    source: str  # STAMPED or RECEIVED
    count: int = 0
    first_ns: Optional[int] = None
    last_ns: Optional[int] = None
    repeated: int = 0  # stamps only: equal to the previous one (a state re-sent while the plant waits)
    backwards: int = 0  # stamps only: before the previous one (a time jump back, another publisher)
    _prev: Optional[int] = None
    _intervals: Counter = field(default_factory=Counter)
    _uncounted: int = 0  # intervals of values beyond MAX_DISTINCT
    _largest: List[Tuple[int, int]] = field(default_factory=list)  # min-heap of (interval, its start)

    def add(self, t_ns: int) -> None:
        self.count += 1
        if self.first_ns is None:
            self.first_ns = t_ns
        self.last_ns = t_ns if self.last_ns is None else max(self.last_ns, t_ns)
        if self.source != STAMPED:
            return  # receive times: the span only
        prev, self._prev = self._prev, t_ns
        if prev is None:
            return
        d = t_ns - prev
        if d <= 0:
            if d == 0:
                self.repeated += 1
            else:
                self.backwards += 1
            return
        if d in self._intervals or len(self._intervals) < MAX_DISTINCT:
            self._intervals[d] += 1
        else:
            self._uncounted += 1
        if len(self._largest) < KEEP_GAPS:
            heapq.heappush(self._largest, (d, prev))
        elif d > self._largest[0][0]:
            heapq.heapreplace(self._largest, (d, prev))

    def usual_ns(self) -> Optional[int]:
        """The most common interval if at least half of the intervals have it, else None."""
        if self.source != STAMPED or not self._intervals:
            return None
        value, n = self._intervals.most_common(1)[0]
        return value if 2 * n >= sum(self._intervals.values()) + self._uncounted else None

    def gap_count(self) -> int:
        """Intervals longer than GAP_FACTOR usual ones (0 without a usual interval)."""
        usual = self.usual_ns()
        if usual is None:
            return 0
        return sum(n for d, n in self._intervals.items() if d > GAP_FACTOR * usual)

    def gaps(self) -> List[Tuple[int, int]]:
        """(start, end) of the largest gaps, at most KEEP_GAPS, in time order."""
        usual = self.usual_ns()
        if usual is None:
            return []
        return sorted((start, start + d) for d, start in self._largest if d > GAP_FACTOR * usual)

    def document(self) -> Dict[str, Any]:
        """The JSON form written into the bag's metadata."""
        return {"times": self.source, "messages": self.count, "first_ns": self.first_ns, "last_ns": self.last_ns,
                "usual_interval_ns": self.usual_ns(), "gaps": self.gap_count(),
                "largest_gaps_ns": [list(g) for g in self.gaps()], "repeated": self.repeated,
                "backwards": self.backwards}


def to_json(docs: Mapping[str, Mapping[str, Any]]) -> str:
    """Per-topic documents (Coverage.document(), plus what else the recorder adds) as JSON."""
    return json.dumps(dict(docs), separators=(",", ":"))


def from_json(text: str) -> Dict[str, Dict[str, Any]]:
    """The per-topic documents of :func:`to_json` (plain dicts: a reader only shows them)."""
    doc = json.loads(text)
    if not isinstance(doc, dict):
        raise ValueError("coverage: not a JSON object")
    return doc


def describe(doc: Mapping[str, Any]) -> str:
    """One line: ``0.000-20.000 s (stamps), every 1 ms, 0 gaps``."""
    first, last = doc.get("first_ns"), doc.get("last_ns")
    if first is None:
        return "no messages"
    text = f"{first / 1e9:.3f}-{last / 1e9:.3f} s ({doc['times']}s)"
    if last - first > MIXED_CLOCKS_NS:
        text += " on different clocks (sim and wall time)"
    usual = doc.get("usual_interval_ns")
    if usual:
        text += f", every {usual / 1e6:g} ms, {doc['gaps']} gap" + ("" if doc["gaps"] == 1 else "s")
        text += "".join(f" [{a / 1e9:.3f}, {b / 1e9:.3f}]" for a, b in doc.get("largest_gaps_ns", [])[:3])
    elif doc["times"] == STAMPED:
        text += ", irregular"
    for key in ("repeated", "backwards"):
        if doc.get(key):
            text += f", {doc[key]} {key}"
    return text
