"""The one syntax of a random or searched value, for a study's ``draws:`` and a tuning's ``space:``.

A factor is ``NODE.PARAMETER: {DISTRIBUTION: ARGUMENTS}``, or ``LABEL: {choice: OPTIONS}`` for
named options, each a set of parameters::

    controller_node.model_mass_scale: {uniform: [0.8, 1.2]}          # low < high
    controller_node.afc.eta_f: {loguniform: [1.0, 500.0]}            # 0 < low < high
    plant_node.disturbance.torque.amplitude: {normal: [1.0, 0.1]}    # mean, standard deviation > 0
    plant_node.disturbance.noise.seed: {integers: [0, 1000]}         # integers, low < high, both included
    controller_node.fuzzy.width: {choice: [0.4, 0.5, 0.6]}           # values of the parameter
    membership: {choice: {3 sets: {controller_node.fuzzy.centers: [-1.25, 0.0, 1.25]}, 5 sets: {...}}}

Both sections read it here, with the same rules and the same messages; only what a section
can use differs (a search needs bounds, so a tuning has no ``normal``), and a draw may add
``relative: scale|shift`` and ``per_joint: true``.
"""

from __future__ import annotations

import json
import math
from typing import Any, Dict, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from ..configuration.files import NODES
from ..errors import StudyError

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "integers", "choice")


class Setting(NamedTuple):
    """One parameter's value in a run: ``node``'s parameter ``param`` (dotted) = ``value``.
    Its repr is the plain tuple's: a study's fingerprint is the repr of what it sets, and
    results tables written before this type existed stay the same study's."""

    node: str
    param: str
    value: Any

    def __repr__(self) -> str:
        return tuple.__repr__(self)


Settings = Tuple[Setting, ...]
Options = Tuple[Tuple[str, Settings], ...]  # named options: (label, settings), in the file's order


class Distribution(NamedTuple):
    """A parsed ``{DISTRIBUTION: ARGUMENTS}``: ``args`` are the numbers, the values of a choice
    of values, or, for named options, their labels (and ``options`` their settings)."""

    kind: str
    args: Tuple[Any, ...]
    options: Optional[Options] = None  # named options (the factor's key is a label, not a parameter)

    def sample(self, rng: np.random.Generator, size: Optional[int] = None) -> Any:
        """One value (``size`` values) of this distribution; a choice's value (or label)."""
        a = self.args
        if self.kind == "uniform":
            return rng.uniform(a[0], a[1], size)
        if self.kind == "loguniform":
            return np.exp(rng.uniform(math.log(a[0]), math.log(a[1]), size))
        if self.kind == "normal":
            return rng.normal(a[0], a[1], size)
        if self.kind == "integers":
            return rng.integers(a[0], a[1], size=size, endpoint=True)
        index = rng.integers(0, len(a), size=size)
        return [a[i] for i in index] if size is not None else a[int(index)]

    def extremes(self) -> Sequence[Any]:
        """The values it reaches at its ends (every one of a choice), of the type it yields:
        what the scenario's rules must accept before any run."""
        if self.kind == "choice":
            return self.args
        if self.kind == "integers":
            return tuple(int(v) for v in self.args)
        if self.kind == "normal":
            return (self.args[0] - 4.0 * self.args[1], self.args[0] + 4.0 * self.args[1])  # ±4σ: 1 in 15 787 beyond
        return tuple(float(v) for v in self.args)

    def holds(self, value: Any) -> bool:
        """Whether ``value`` is one this distribution yields (a choice's value or label, a
        number within the bounds)."""
        if self.kind == "choice":
            return any(_same(value, v) for v in self.args)
        integer = isinstance(value, int) and not isinstance(value, bool)
        if not (integer or (isinstance(value, float) and self.kind != "integers")):
            return False
        return self.kind == "normal" or self.args[0] <= value <= self.args[1]


def _same(given: Any, value: Any) -> bool:
    """A file's value is one of a choice's: equal and of the same type (1 is not 1.0, as in ROS)."""
    given = plain(given)
    return type(given) is type(value) and given == value


def label(value: Any) -> str:
    """A value as a grid option's or a choice's label (a list as JSON, a float as %g)."""
    return json.dumps(list(value)) if isinstance(value, (list, tuple)) else \
        f"{value:g}" if isinstance(value, float) else str(value)


def plain(value: Any) -> Any:
    """A YAML list as a tuple (a parameter's array); anything else as it is."""
    return tuple(value) if isinstance(value, list) else value


def parse_parameter(name: Any, where: str) -> Tuple[str, str]:
    """``NODE.PARAMETER`` as (node, dotted parameter)."""
    node, _, param = str(name).partition(".")
    if node not in NODES or not param:
        raise StudyError(f"{where}: name a parameter as NODE.PARAMETER with NODE one of {', '.join(NODES)}, "
                         f"got {name!r}")
    return node, param


def setting(name: Any, value: Any, where: str) -> Setting:
    """The setting ``NODE.PARAMETER: value`` (a list as a tuple)."""
    node, param = parse_parameter(name, f"{where}.{name}")
    return Setting(node, param, plain(value))


def named_options(spec: Any, where: str) -> Optional[Options]:
    """``{label: {NODE.PARAMETER: value, ...}, ...}`` as options, or None if ``spec`` is not a
    mapping of mappings."""
    if not (isinstance(spec, dict) and spec and all(isinstance(o, dict) and o for o in spec.values())):
        return None
    return tuple((str(lbl), tuple(setting(k, v, f"{where}.{lbl}") for k, v in option.items()))
                 for lbl, option in spec.items())


def parse_distribution(spec: Any, where: str, allowed: Sequence[str] = DISTRIBUTIONS,
                       extra: Sequence[str] = ()) -> Tuple[Distribution, Dict[str, Any]]:
    """``{DISTRIBUTION: ARGUMENTS[, extra keys]}`` checked (see the module's docstring), and the
    ``extra`` keys given beside it.  StudyError naming ``where`` and the rule otherwise."""
    kinds = [k for k in spec if k in DISTRIBUTIONS] if isinstance(spec, dict) else []
    if len(kinds) != 1 or set(spec) - set(DISTRIBUTIONS) - set(extra):
        also = f" (and {', '.join(extra)})" if extra else ""
        raise StudyError(f"{where}: a mapping with exactly one of {', '.join(allowed)}{also}, got {spec!r}")
    kind, args = kinds[0], spec[kinds[0]]
    if kind not in allowed:
        raise StudyError(f"{where}.{kind}: not here: one of {', '.join(allowed)} (a search needs bounds)")
    at = f"{where}.{kind}"
    if kind == "choice":
        options = named_options(args, at)
        if options is not None:
            return Distribution(kind, tuple(lbl for lbl, _ in options), options), _extra(spec, extra)
        if not isinstance(args, list) or not args:
            raise StudyError(f"{at}: a list of values, or named options each a mapping of NODE.PARAMETER: value")
        values = tuple(plain(v) for v in args)
        if len({label(v) for v in values}) != len(values):
            raise StudyError(f"{at}: a value given twice: {args!r}")
        return Distribution(kind, values), _extra(spec, extra)
    numbers = isinstance(args, list) and len(args) == 2 and all(
        isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in args)
    if not numbers:
        raise StudyError(f"{at}: two numbers, got {args!r}")
    low, high = args
    if kind == "normal":
        if not high > 0:
            raise StudyError(f"{at}: [mean, standard deviation > 0], got {args!r}")
    elif not low < high:
        raise StudyError(f"{at}: [low, high] with low < high (one value is a fixed one: give it in set), got {args!r}")
    if kind == "loguniform" and low <= 0:
        raise StudyError(f"{at}: positive bounds, got {args!r}")
    if kind == "integers" and not all(isinstance(a, int) for a in args):
        raise StudyError(f"{at}: two integers, got {args!r}")
    return Distribution(kind, (low, high)), _extra(spec, extra)


def _extra(spec: Dict[str, Any], extra: Sequence[str]) -> Dict[str, Any]:
    return {k: spec[k] for k in extra if k in spec}
