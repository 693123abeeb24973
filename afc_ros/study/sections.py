"""The keys of a study file, declared as the node parameters are (afc_ros.configuration.spec).

``study:`` and ``tune:`` (with its ``objective:`` and ``constraints:``) are frozen dataclasses
of ``param`` fields: their types are ROS 2 parameter types, as strict as a ``--params-file``
(``20`` is an integer and is refused where a double is declared), their ranges and choices
are rules, and a bad value gets the message a node's parameter gets.  The mappings that name
parameters (``set``, ``grid``, ``draws``, ``space``, ``start``) are read by spec.py and
tune.py, their values checked by the base scenario's own rules; the random values by
draws.py, one syntax for both sections.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Tuple

from ..configuration.spec import param, read_section
from ..core.laws import LAW_NAMES
from ..errors import ParameterError, StudyError

_section = dataclass(frozen=True, kw_only=True)

DEFAULT_TRACKING_BOUND = 0.05  # rad: max |e| over the last half of a run that tracked
DEFAULT_SETTLING_TOLERANCE = 0.01  # rad: the band |e| stays in from the settling time on
INT64 = 2**63 - 1


@_section
class StudySection:
    """``study:``: the base scenario, the laws, the run plan, what counts as tracking."""

    name: str = param("", "The study's name (results, report); '' = the file's name", empty=True)
    scenario: str = param("", "The base scenario file, relative to the study file (or --scenario)", empty=True)
    params_files: Tuple[str, ...] = param((), "Parameter files read over the scenario, as --params-file "
                                          "(a robot interface profile), relative to the study file")
    laws: Tuple[str, ...] = param(("afc",), "The laws to compare; each runs every grid point and draw",
                                  choices=LAW_NAMES, unique=True)
    duration: float = param(20.0, "Simulated seconds of each run", low=1e-3, high=1e5)
    seed: int = param(0, "The one seed of every draw (draw d: numpy.random.default_rng([seed, d]))", low=0,
                      high=INT64)
    runs: int = param(1, "Draws; every law and grid point runs each (--runs overrides)", low=1, high=10**7)
    tracking_bound: float = param(DEFAULT_TRACKING_BOUND, "A run tracked if max |e| over its last half stays "
                                  "within this on every joint [rad]", low=0.0, high=100.0)
    settling_tolerance: float = param(DEFAULT_SETTLING_TOLERANCE, "The band |e| stays in from a run's settling "
                                      "time on [rad]", low=0.0, high=100.0)
    map: Tuple[str, ...] = param((), "The one or two grid factors of the report's heat map (default: the "
                                 "first two)", unique=True)


STUDY_MAPPINGS = ("set", "grid", "draws")


@_section
class TuneSection:
    """``tune:``: how many trials, from which seed, judged on what."""

    trials: int = param(50, "Trials in all (--trials overrides)", low=1, high=100000)
    seed: int = param(0, "The sampler's seed", low=0, high=INT64)
    nominal: bool = param(True, "Also judge each trial on the base scenario itself (the draws' run 0)")


TUNE_MAPPINGS = ("space", "objective", "constraints", "start")


@_section
class Objective:
    """``tune.objective:``: a trial's value."""

    torque_penalty: float = param(0.0, "Added to the value per N m of the largest max |u| over the runs",
                                  low=0.0, high=1e6)
    runs: str = param("all", "The runs the value is over: all, or nominal (the draws then only constrain)",
                      choices=("all", "nominal"))
    relative_to: str = param("", "A law: each joint's error over that law's on the same run of the untuned base "
                             "scenario (the value is the largest ratio); '' = absolute errors", empty=True,
                             choices=LAW_NAMES)


@_section
class Constraints:
    """``tune.constraints:``: what a feasible trial keeps to (and no run may diverge)."""

    max_effort: float = param(0.0, "Largest max |u| over the runs [N m]; 0 = no limit", low=0.0, high=1e9)
    tracked: bool = param(False, "Every run must track (max |e| over its last half within the study's "
                          "tracking_bound)")


def read(cls: type, doc: Any, where: str, structured: Tuple[str, ...] = ()) -> Any:
    """``doc`` (a mapping, or nothing: every default) read as section ``cls``; StudyError naming
    ``where`` and the key."""
    if doc is None:
        doc = {}
    if not isinstance(doc, Mapping):
        raise StudyError(f"{where}: a mapping of its keys, got {doc!r}")
    try:
        return read_section(cls, doc, where, structured)
    except ParameterError as exc:
        raise StudyError(str(exc)) from None
