"""The vocabulary every loop protocol reports in: the /diagnostics levels, the Notify a loop
calls to say something, and counters dataclasses whose fields carry their /diagnostics
labels (``label`` gives a reader one by name)."""

from __future__ import annotations

from dataclasses import field, fields
from typing import Any, Callable, Dict

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels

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
