"""How a parameter is declared: once, as a field of the typed configuration that holds it.

A node's configuration is a frozen dataclass (afc_ros.configuration.schema).  Each field is

* a parameter, ``param(default, description, **rule)``: its ROS type follows from the field's
  annotation (``float`` is a double, ``Tuple[float, ...]`` a double array, ...), its name is
  the attribute's unless ``name=`` says otherwise, relative to the enclosing group;
* a group, ``group(cls, ...)``: the parameters of another dataclass under a prefix (``arm.``,
  ``disturbance.torque.``; ``""`` for none).  ``cls`` is a schema dataclass of ``param`` fields,
  or a core dataclass (ArmParams, AfcParams, ...) with ``rules`` for its fields, so the core
  keeps its plain types and the meaning of each value is still written in one place.  A group
  with ``enabled`` has a ``<prefix>.enabled`` switch and is None when it is off.

From those fields come the flat :class:`ParamSpec` list (the ROS declarations with their
descriptors, the offline checks, doc/parameters.md) and the configuration itself
(:func:`build`, from the checked ``{dotted_name: value}`` mapping).  Anything else a node
needs is a property of its configuration, computed from the parameters, never declared twice.

Types follow ROS 2 parameter types strictly, as ``--params-file`` does: ``3`` is an integer
and is refused where a double is declared.  No rclpy import: the offline tools and the unit
tests run without ROS.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import difflib
import math
import typing
from dataclasses import dataclass, field, fields
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

from ..errors import ParameterError

DOUBLE, INTEGER, BOOL, STRING = "double", "integer", "bool", "string"
DOUBLE_ARRAY, STRING_ARRAY = "double_array", "string_array"

_PARAM, _GROUP = "afc_ros.param", "afc_ros.group"


@dataclass(frozen=True)
class Rule:
    """What a value may be, beyond its type.  Ranges apply to each element of an array."""

    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False  # range excludes ``low`` (e.g. a mass must be > 0)
    length: Optional[int] = None  # required array length
    choices: Optional[Tuple[str, ...]] = None
    unique: bool = False  # array elements must differ (names)
    empty: bool = False  # a string may be '' (meaning none)
    per_joint: int = 0  # an array of m (1) or m² (2) entries, m = len(joint_names) (check_joint_sizes)
    broadcast: bool = False  # a per-joint array may also be one value, the same for every entry
    read_only: bool = True
    name: Optional[str] = None  # the parameter's name in its group, when not the attribute's
    default: Any = None  # for a core dataclass's field: instead of the class's default (None: the class's)


def rule(description: str, **constraints: Any) -> Rule:
    """The rule of one field of a core dataclass (``group(..., rules={field: rule(...)})``)."""
    return Rule(description, **constraints)


def positive(description: str, high: Optional[float] = None, **kw: Any) -> Rule:
    """A double > 0 (masses, lengths, periods, gains that divide)."""
    return Rule(description, low=0.0, high=high, low_open=True, **kw)


def param(default: Any, description: str, **constraints: Any) -> Any:
    """A parameter field: its default, its description and its rule (see :class:`Rule`)."""
    return field(default=default, metadata={_PARAM: Rule(description, **constraints)})


@dataclass(frozen=True)
class _Group:
    cls: type
    prefix: Optional[str]  # None: the attribute's name
    enabled: Optional[str]  # description of the <prefix>.enabled switch; None: always on
    rules: Optional[Mapping[str, Rule]]  # a core dataclass's field rules; None: cls has param() fields
    given: Mapping[str, str]  # core field <- a parameter of the enclosing group (AfcParams.lam <- lambda_gains)
    whose: str  # written before each description ("plant", "controller's model")


def group(cls: type, *, prefix: Optional[str] = None, enabled: Optional[str] = None,
          rules: Optional[Mapping[str, Rule]] = None, given: Optional[Mapping[str, str]] = None,
          whose: str = "") -> Any:
    """A field holding ``cls``, built from the parameters under ``prefix`` (see the module's
    docstring).  A core dataclass's ``rules`` must name each of its fields but the ``given``
    ones, exactly: a misspelt or forgotten one is an error at import."""
    g = _Group(cls, prefix, enabled, rules, dict(given or {}), whose)
    if rules is not None:
        names = {f.name for f in fields(cls)} - set(g.given)
        if set(rules) != names:
            raise TypeError(f"rules for {cls.__name__}: missing {sorted(names - set(rules))}, "
                            f"unknown {sorted(set(rules) - names)}")
    return field(metadata={_GROUP: g})


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter, by its full dotted name."""

    name: str
    type: str
    default: Any
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    low_open: bool = False
    length: Optional[int] = None
    choices: Optional[Tuple[str, ...]] = None
    unique: bool = False
    empty: bool = False
    per_joint: int = 0
    broadcast: bool = False
    read_only: bool = True

    def rule(self) -> str:
        """Human-readable statement of what values are allowed, e.g. 'a double in (0, 0.1]'."""
        article = "an " if self.type == INTEGER else "a "
        return " ".join(filter(None, (article + self.type, self.allowed())))

    def allowed(self) -> str:
        """The constraint beyond the type: length, range, choices ('' if none)."""
        parts = []
        if self.length is not None:
            parts.append(f"of {self.length} elements")
        if self.per_joint:
            parts.append("one per joint" if self.per_joint == 1 else "of m x m elements (m joints)")
            if self.broadcast:
                parts.append("(or one for all)")
        if self.low is not None or self.high is not None:
            lo = "(-inf" if self.low is None else ("(" if self.low_open else "[") + f"{self.low:g}"
            hi = "inf)" if self.high is None else f"{self.high:g}]"
            each = "each " if self.type.endswith("_array") else ""
            parts.append(f"{each}in {lo}, {hi}")
        if self.choices:
            parts.append(("each " if self.type.endswith("_array") else "") + "one of " + ", ".join(self.choices))
        if self.unique:
            parts.append("all different")
        if self.empty:
            parts.append("or ''")
        return " ".join(parts)

    def check(self, value: Any) -> Any:
        """Return ``value`` normalised (arrays as tuples), or raise ParameterError(rule)."""
        if self.type in (DOUBLE_ARRAY, STRING_ARRAY):
            if not isinstance(value, (list, tuple)):
                raise ParameterError(self._bad(value))
            scalar = DOUBLE if self.type == DOUBLE_ARRAY else STRING
            items = tuple(_check_scalar(scalar, v) for v in value)
            if any(v is None for v in items) or not items:
                raise ParameterError(self._bad(value))
            if self.length is not None and len(items) != self.length:
                raise ParameterError(self._bad(value))
            if scalar == DOUBLE and not all(self._in_range(v) for v in items):
                raise ParameterError(self._bad(value))
            if self.unique and len(set(items)) != len(items):
                raise ParameterError(self._bad(value))
            if self.choices and not all(v in self.choices for v in items):
                raise ParameterError(self._bad(value))
            return items
        if self.empty and value == "":
            return value
        checked = _check_scalar(self.type, value)
        if checked is None:
            raise ParameterError(self._bad(value))
        if self.type in (DOUBLE, INTEGER) and not self._in_range(checked):
            raise ParameterError(self._bad(value))
        if self.choices and checked not in self.choices:
            raise ParameterError(self._bad(value))
        return checked

    def _in_range(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        if self.low is not None and (v < self.low or (self.low_open and v == self.low)):
            return False
        return self.high is None or v <= self.high

    def _bad(self, value: Any) -> str:
        return f"must be {self.rule()}, got {value!r} ({_yaml_type(value)})"


def _check_scalar(kind: str, v: Any) -> Any:
    """The value if it has ROS type ``kind`` exactly (bool is not an integer), else None."""
    if kind == DOUBLE:
        return float(v) if isinstance(v, float) else None
    if kind == INTEGER:
        return v if isinstance(v, int) and not isinstance(v, bool) else None
    if kind == BOOL:
        return v if isinstance(v, bool) else None
    if kind == STRING:
        return v if isinstance(v, str) and v else None
    raise AssertionError(kind)


def _yaml_type(v: Any) -> str:
    for t, name in ((bool, BOOL), (int, INTEGER), (float, DOUBLE), (str, STRING), (list, "array"), (dict, "mapping")):
        if isinstance(v, t):
            return name
    return type(v).__name__


_SCALARS = {float: DOUBLE, int: INTEGER, bool: BOOL, str: STRING}
_ARRAYS = {float: DOUBLE_ARRAY, str: STRING_ARRAY}


def ros_type(annotation: Any, where: str) -> str:
    """The ROS parameter type of a field's annotation: float, int, bool, str, or a tuple or
    sequence of float or str; anything else is an error at import."""
    if annotation in _SCALARS:
        return _SCALARS[annotation]
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin in (tuple, collections.abc.Sequence) and args and args[0] in _ARRAYS \
            and all(a in (args[0], Ellipsis) for a in args):
        return _ARRAYS[args[0]]
    raise TypeError(f"{where}: {annotation!r} is no ROS parameter type")


# ------------------------------------------------------------------ the declarations' walk
@dataclass(frozen=True)
class _Member:
    attr: str
    name: str  # relative to the enclosing prefix
    spec: Optional[ParamSpec] = None  # a parameter ...
    group: Optional[_Group] = None  # ... or a group


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix and name else prefix or name


def _members(cls: type, g: Optional[_Group] = None) -> List[_Member]:
    """The parameters and groups of ``cls``, in declaration order, names relative to it."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in fields(cls):
        if not f.init:
            continue
        if g is not None and g.rules is not None:  # a core dataclass, ruled from outside
            if f.name in g.given:
                continue
            r = g.rules[f.name]
            default = f.default if r.default is None else r.default
            if default is dataclasses.MISSING:
                raise TypeError(f"{cls.__name__}.{f.name}: no default, and its rule gives none")
        elif _PARAM in f.metadata:
            r, default = f.metadata[_PARAM], f.default
        elif _GROUP in f.metadata:
            sub = f.metadata[_GROUP]
            out.append(_Member(f.name, f.name if sub.prefix is None else sub.prefix, group=sub))
            continue
        else:
            raise TypeError(f"{cls.__name__}.{f.name}: neither a param() nor a group() field")
        whose = f"{g.whose}: " if g is not None and g.whose else ""
        desc = whose + (r.description[0].lower() + r.description[1:] if whose else r.description)
        name = r.name or f.name
        spec = ParamSpec(name, ros_type(hints[f.name], f"{cls.__name__}.{f.name}"),
                         tuple(default) if isinstance(default, (list, tuple)) else default, desc,
                         **{k: getattr(r, k) for k in ("low", "high", "low_open", "length", "choices", "unique",
                                                       "empty", "per_joint", "broadcast",
                                                       "read_only")})
        out.append(_Member(f.name, name, spec=spec))
    return out


def specs(cls: type) -> Tuple[ParamSpec, ...]:
    """Every parameter of configuration ``cls``, by full dotted name, in declaration order; a
    name declared twice is an error at import."""
    out = _specs(cls, "", None)
    names = [s.name for s in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise TypeError(f"{cls.__name__}: parameters declared twice: {', '.join(twice)}")
    return out


def _specs(cls: type, prefix: str, g: Optional[_Group]) -> Tuple[ParamSpec, ...]:
    out: List[ParamSpec] = []
    for m in _members(cls, g):
        full = _join(prefix, m.name)
        if m.spec is not None:
            out.append(dataclasses.replace(m.spec, name=full))
            continue
        if m.group.enabled is not None:
            out.append(ParamSpec(_join(full, "enabled"), BOOL, False, m.group.enabled))
        out.extend(_specs(m.group.cls, full, m.group))
    return tuple(out)


def build(cls: type, values: Mapping[str, Any], node: str) -> Any:
    """The configuration ``cls`` of ``node`` from checked values (every declared name present),
    a per-joint array given as one value for all (``broadcast``) as one entry per joint
    (check_joint_sizes has allowed it): every reader sees m entries.  A rule across
    parameters that a dataclass checks (its ValueError) becomes ParameterError
    "<node>: <prefix>.<message>"."""
    if "joint_names" in values:
        m = len(values["joint_names"])
        values = {**values, **{spec.name: tuple(values[spec.name]) * m ** spec.per_joint for spec in specs(cls)
                               if spec.per_joint and spec.broadcast and len(values[spec.name]) == 1 and m > 1}}
    return _build(cls, values, node, "", None, "")


def _build(cls: type, values: Mapping[str, Any], node: str, prefix: str, g: Optional[_Group], outer: str) -> Any:
    """``cls`` under ``prefix``; ``outer`` is the enclosing group's prefix, where ``given`` names are."""
    kwargs: Dict[str, Any] = {}
    for m in _members(cls, g):
        full = _join(prefix, m.name)
        if m.spec is not None:
            kwargs[m.attr] = values[full]
        elif m.group.enabled is not None and not values[_join(full, "enabled")]:
            kwargs[m.attr] = None
        else:
            kwargs[m.attr] = _build(m.group.cls, values, node, full, m.group, prefix)
    if g is not None:
        kwargs.update({attr: values[_join(outer, name)]
                       for attr, name in g.given.items()})
    try:
        return cls(**kwargs)
    except ValueError as exc:  # a rule across parameters (__post_init__), ParameterError included
        raise ParameterError(f"{node}: {_join(prefix, str(exc))}") from None


def read_section(cls: type, doc: Mapping[str, Any], where: str, structured: Sequence[str] = ()) -> Any:
    """A section of a file that is not a node's (a study's ``study:``, a tuning's ``tune:``),
    declared like a node's parameters: ``cls`` a dataclass of ``param`` fields.  Every key known
    (or one of ``structured``, the mappings the caller reads itself), every value within its
    rule, the rest their defaults; ParameterError "<where>.<key>: must be ..." otherwise, the
    message a node's parameter gets."""
    declared = {s.name: s for s in specs(cls)}
    known = list(declared) + list(structured)
    for key in doc:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ParameterError(f"{where}: unknown key '{key}'{hint}; known: {', '.join(sorted(known))}")
    values = {name: spec.default for name, spec in declared.items()}
    for key, spec in declared.items():
        if key in doc:
            try:
                values[key] = spec.check(doc[key])
            except ParameterError as exc:
                raise ParameterError(f"{where}.{key}: {exc}") from None
    return build(cls, values, where)


def _switched_off(name: str, values: Mapping[str, Any]) -> bool:
    """Whether ``name`` lies in a group whose ``enabled`` switch is false."""
    parts = name.split(".")
    return any(values.get(".".join(parts[:i] + ["enabled"])) is False for i in range(1, len(parts)))


def check_joint_sizes(specs_: Sequence[ParamSpec], values: Mapping[str, Any], where: str) -> None:
    """The per-joint rule, one for every node: each array declared ``per_joint`` has one entry
    per joint_names (m² for a matrix); ParameterError ``<where>.<name>: needs ...`` otherwise.
    The arrays of a group switched off (``<prefix>.enabled`` false) are not read, and not checked:
    a six-joint arm without a torque disturbance keeps its two-entry defaults."""
    m = len(values["joint_names"])
    for spec in specs_:
        if spec.per_joint and not _switched_off(spec.name, values):
            want, got = m ** spec.per_joint, len(values[spec.name])
            if got != want and not (spec.broadcast and got == 1):
                one = " (or one for all)" if spec.broadcast else ""
                raise ParameterError(f"{where}.{spec.name}: needs {want} entries{one} for the {m} joint_names "
                                     f"({', '.join(values['joint_names'])}), got {got}")
