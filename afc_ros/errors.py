"""Every exception the package raises on purpose, in one place: the bottom layer, importing
nothing, so that any layer can raise or catch any of them (doc/architecture.md).

Each says what went wrong in its text, naming the file, parameter, message or key at fault:
the tools print it as one line and exit 2, the nodes log it and refuse to start, and a reader
of messages counts it under that text.
"""

from __future__ import annotations

__all__ = ["BagError", "DefinitionNotFound", "NotFound", "ParameterError", "PartialRecord", "Rejected",
           "SimulationDiverged", "StaleState", "StudyError", "UrdfError"]


class ParameterError(ValueError):
    """A parameter value that breaks its declared rule; the message names source, key and rule."""


class StudyError(ValueError):
    """A study file that cannot be run; the message names the file and the key."""


class UrdfError(ValueError):
    """A URDF this plant cannot use; the message says which part and why."""


class SimulationDiverged(ArithmeticError):
    """The integration left the finite numbers (an unbounded torque, or a law gone unstable):
    the simulated arm has no state any more, and nothing downstream may be fed one."""


class Rejected(ValueError):
    """An input message that the reader refuses; the text is the counter's key."""


class StaleState(ValueError):
    """A state the loop refuses (the text is the rejection counter's key)."""


class NotFound(LookupError):
    """A ``package://`` URI or a file that none of the searched places has."""


class DefinitionNotFound(LookupError):
    """No ``share/<pkg>/msg/<Type>.msg`` on the search path."""


class BagError(RuntimeError):
    """Not a bag, or not one this reader can open; the text says which file and why."""


class PartialRecord(Exception):
    """A bag that does not hold its whole run (analyze refuses it unless allow_partial)."""
