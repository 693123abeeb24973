"""The vocabulary every node reports in, in one place for the nodes that write it and the
analysis, benchmarks and tests that read it: the /diagnostics levels, each node's status name
(``Status``), the Notify a loop calls to say something, counters dataclasses whose fields
carry their /diagnostics labels (``label`` gives a reader one by name; ``BackPressure``), and
the recorder's per-topic counters (``topic_counter``, ``topic_counters``)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Dict, Mapping, Optional

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels


class Status(enum.Enum):
    """What a node's /diagnostics status is about; the status is named ``<node's fully
    qualified name>: <value>`` (``/plant_node: plant``), so that two arms (``-r __ns:=/arm1``)
    and the status both read from the name."""

    PLANT = "plant"
    CONTROL_LOOP = "control loop"
    REFERENCE = "reference"
    RECORDER = "recorder"
    REPLAY = "replay"

    def of(self, node: str) -> str:
        """The status name of node ``node`` (fully qualified: ``/controller_node``)."""
        return f"{node}: {self.value}"

    @classmethod
    def parse(cls, name: str) -> Optional["Status"]:
        """The Status a status name reports (None: not one of this package's nodes)."""
        _, sep, what = name.rpartition(": ")
        return next((s for s in cls if s.value == what), None) if sep else None


#: The statuses of the loop itself: an ERROR from one of them ends the run (a trip, a divergence).
LOOP_STATUSES = (Status.PLANT, Status.CONTROL_LOOP)

Notify = Callable[[str, int, str], None]  # (kind, level, text): the node logs it (throttled per kind)


def counter(label: str) -> Any:
    """A counter field of a counters dataclass, carrying its /diagnostics label."""
    return field(default=0, metadata={"label": label})


def labelled(counters: Any) -> Dict[str, int]:
    """A counters dataclass as its /diagnostics key/values."""
    return {f.metadata["label"]: getattr(counters, f.name) for f in fields(counters) if "label" in f.metadata}


def label(counters_class: type, name: str) -> str:
    """The /diagnostics label of counter ``name`` of a counters dataclass, for a reader of the
    reports (the analysis, the benchmarks, the tests); a misspelt name is a KeyError."""
    labels = {f.name: f.metadata["label"] for f in fields(counters_class) if "label" in f.metadata}
    if name not in labels:
        raise KeyError(f"{counters_class.__name__} has no counter {name!r} ({', '.join(labels)})")
    return labels[name]


def quiet(kind: str, level: int, text: str) -> None:
    """The default Notify: nothing (tests that do not look at the log)."""


@dataclass
class BackPressure:
    """How often and how long a node waited for every subscriber to acknowledge what it sent
    (the lockstep back-pressure, nodes.backpressure.AckWindow)."""

    holds: int = counter("back-pressure holds")
    held_s: float = field(default=0.0, metadata={"label": "back-pressure held [s]"})


#: The recorder's counters of each topic, reported as ``<topic> <counter>``.
TOPIC_COUNTERS = ("received", "written", "lost")


def topic_counter(topic: str, counter: str) -> str:
    """The /diagnostics key of the recorder's ``counter`` (TOPIC_COUNTERS) for ``topic``."""
    if counter not in TOPIC_COUNTERS:
        raise KeyError(f"the recorder counts {', '.join(TOPIC_COUNTERS)} per topic, not {counter!r}")
    return f"{topic} {counter}"


def topic_counters(values: Mapping[str, Any]) -> Dict[str, Dict[str, int]]:
    """A recorder's report read back: per topic, its counters (those it reported)."""
    out: Dict[str, Dict[str, int]] = {}
    for key, value in values.items():
        topic, _, counter = key.rpartition(" ")
        if topic and counter in TOPIC_COUNTERS:
            out.setdefault(topic, {})[counter] = int(value)
    return out
