"""The study file: a base scenario, the laws to compare, the factors, and the run plan.

A study file (config/studies/*.yaml, layout in doc/studies.md)::

    study:
      scenario: ../scenarios/paper_b.yaml    # relative to the study file
      laws: [afc, pd, ct]
      duration: 20.0
      seed: 2026                              # the one seed of every draw
      runs: 1000                              # draws; every law and grid point runs each draw
      set: {plant_node.disturbance.noise.enabled: true}
      grid:                                   # every combination of the values
        controller_node.afc.eta_f: [0.5, 100.0]
        membership:                           # named options, each a set of parameters
          3 sets: {controller_node.fuzzy.centers: [-1.25, 0.0, 1.25]}
      draws:                                  # one value per draw, in this order
        controller_node.model_mass_scale: {uniform: [0.8, 1.2]}
        plant_node.disturbance.torque.amplitude: {uniform: [0.5, 1.5], relative: scale}

A run is (law, grid point, draw).  Draw d's values come from its own generator,
``numpy.random.default_rng([seed, d])``, so they do not depend on how many runs there are,
on which worker runs them or in which order: every law and grid point sees the same draws,
and ``--runs`` can grow a study without changing the runs it has.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import yaml

from ..configuration.files import NODES, Scenario, load_scenario, node_parameters, read_params_file
from ..core.laws import LAW_NAMES
from ..errors import ParameterError, StudyError

DISTRIBUTIONS = ("uniform", "loguniform", "normal", "integers", "choice")
RELATIVE = ("", "scale", "shift")  # the drawn value is the parameter's, or times / plus the base's
DEFAULT_TRACKING_BOUND = 0.05  # rad: max |e| over the last half of a run that tracked
DEFAULT_SETTLING_TOLERANCE = 0.01  # rad: the band |e| stays in from the settling time on

Changes = Dict[str, Dict[str, Any]]  # node -> {dotted parameter: value}


@dataclass(frozen=True)
class GridFactor:
    """One grid axis: options (label, changes), every run takes one."""

    name: str
    options: Tuple[Tuple[str, Tuple[Tuple[str, str, Any], ...]], ...]  # (label, ((node, param, value), ...))

    @property
    def labels(self) -> Tuple[str, ...]:
        return tuple(label for label, _ in self.options)


@dataclass(frozen=True)
class DrawFactor:
    """One random factor: ``node.param`` drawn from ``distribution(*args)``."""

    name: str
    node: str
    param: str
    distribution: str
    args: Tuple[Any, ...]
    relative: str = ""
    per_joint: bool = False

    def draw(self, rng: np.random.Generator, base: Any) -> Any:
        """The value of one draw (the base value: the scenario's, for ``relative``)."""
        size = len(base) if self.per_joint and isinstance(base, (tuple, list)) else None
        value = _sample(rng, self.distribution, self.args, size)
        if self.relative:
            if isinstance(base, (tuple, list)):
                vs = value if size is not None else [value] * len(base)
                return tuple(float(b * v if self.relative == "scale" else b + v) for b, v in zip(base, vs))
            value = base * value if self.relative == "scale" else base + value
        if isinstance(base, (tuple, list)) and not isinstance(value, (tuple, list, np.ndarray)):
            return tuple([_plain(value)] * len(base))  # one draw for every joint
        return tuple(_plain(v) for v in value) if isinstance(value, (tuple, list, np.ndarray)) else _plain(value)


def _sample(rng: np.random.Generator, distribution: str, args: Sequence[Any], size: Optional[int]) -> Any:
    if distribution == "uniform":
        return rng.uniform(args[0], args[1], size)
    if distribution == "loguniform":
        return np.exp(rng.uniform(math.log(args[0]), math.log(args[1]), size))
    if distribution == "normal":
        return rng.normal(args[0], args[1], size)
    if distribution == "integers":
        return rng.integers(args[0], args[1], size=size, endpoint=True)
    index = rng.integers(0, len(args), size=size)
    return [args[i] for i in index] if size is not None else args[int(index)]


def _plain(v: Any) -> Any:
    """A numpy scalar as the Python value a parameter takes."""
    if isinstance(v, (np.integer, int)) and not isinstance(v, bool):
        return int(v)
    if isinstance(v, (np.floating, float)):
        return float(v)
    return v


@dataclass(frozen=True)
class RunKey:
    """One run of the plan: its law, grid point and draw."""

    law: str
    grid: int
    draw: int

    @property
    def run_id(self) -> str:
        return f"{self.law}-g{self.grid}-d{self.draw}"

    @staticmethod
    def parse(run_id: str) -> "RunKey":
        try:
            law, g, d = run_id.rsplit("-", 2)
            if not (g.startswith("g") and d.startswith("d")):
                raise ValueError
            return RunKey(law, int(g[1:]), int(d[1:]))
        except ValueError:
            raise StudyError(f"run id {run_id!r}: expected LAW-gN-dN, e.g. afc-g0-d42") from None


@dataclass(frozen=True)
class Study:
    """A validated study file."""

    name: str
    path: str
    scenario: str  # the base scenario file, absolute
    laws: Tuple[str, ...]
    duration: float
    seed: int
    runs: int
    fixed: Tuple[Tuple[str, str, Any], ...]  # (node, param, value) for every run
    grid: Tuple[GridFactor, ...]
    draws: Tuple[DrawFactor, ...]
    tracking_bound: float = DEFAULT_TRACKING_BOUND
    settling_tolerance: float = DEFAULT_SETTLING_TOLERANCE
    map: Tuple[str, ...] = ()  # the (one or) two grid factors of the report's heat map
    text: str = field(default="", repr=False)  # the study file as read
    scenario_text: str = field(default="", repr=False)
    params_files: Tuple[str, ...] = ()  # read over the scenario as --params-file (absolute): part of the base
    params_files_text: str = field(default="", repr=False)

    @cached_property
    def grid_points(self) -> List[Tuple[int, ...]]:
        """Each grid point as its option index per factor (itertools.product order)."""
        return list(itertools.product(*(range(len(f.options)) for f in self.grid)))

    def keys(self, runs: Optional[int] = None) -> List[RunKey]:
        """The plan: every law x grid point x draw (law first, draws innermost)."""
        n = self.runs if runs is None else runs
        return [RunKey(law, g, d) for law in self.laws for g in range(len(self.grid_points)) for d in range(n)]

    @property
    def fingerprint(self) -> str:
        """What makes two plans the same runs: the study without its run count, and the
        scenario's text. A results table of another fingerprint is another study's."""
        plan = (self.laws, self.duration, self.seed, self.fixed, self.grid, self.draws, self.tracking_bound,
                self.settling_tolerance)
        blob = repr(plan) + "\n" + self.scenario_text + self.params_files_text
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def factor_values(self, key: RunKey) -> Dict[str, Any]:
        """The run's factor values by column name: a grid factor's option label, a draw's value."""
        return self.run(key)[0]

    def changes(self, key: RunKey) -> Changes:
        """What the run changes in the base scenario, per node."""
        return self.run(key)[1]

    def run(self, key: RunKey) -> Tuple[Dict[str, Any], Changes]:
        """The run's factor values (by column name: a grid option's label, a draw's value) and
        what it changes in the base scenario, per node: the fixed values, the grid point's,
        the draw's, and controller_type = the law (each parameter is in one place only)."""
        point = self.grid_points[key.grid]
        drawn = self._draw(key.draw)
        values: Dict[str, Any] = {f.name: f.options[i][0] for f, i in zip(self.grid, point)}
        values.update(drawn)
        out: Changes = {node: {} for node in NODES}
        for node, param, value in self.fixed:
            out[node][param] = value
        for f, i in zip(self.grid, point):
            for node, param, value in f.options[i][1]:
                out[node][param] = value
        for f in self.draws:
            out[f.node][f.param] = drawn[f.name]
        out["controller_node"]["controller_type"] = key.law
        return values, out

    def _draw(self, draw: int) -> Dict[str, Any]:
        """Draw ``draw``'s values by factor name, from its own generator."""
        rng = np.random.default_rng([self.seed, draw])
        base = _base_values(self)
        return {f.name: f.draw(rng, base[f.node][f.param]) for f in self.draws}


_SCENARIOS: Dict[str, Tuple[str, Scenario]] = {}  # path -> (its text, the scenario), per process
_BASES: Dict[Tuple[str, str, Tuple], Dict[str, Dict[str, Any]]] = {}


def base_scenario(study: "Study") -> Scenario:
    """The study's base scenario (its params_files read over it), read once per process. A
    process (a worker) that reads another text than the study was read with (a file changed
    since) refuses to run."""
    key = "\n".join((study.scenario, *study.params_files))
    expected = study.scenario_text + study.params_files_text
    cached = _SCENARIOS.get(key)
    if cached is None or cached[0] != expected:
        text = "".join(Path(p).read_text() for p in (study.scenario, *study.params_files))
        if text != expected:
            raise RuntimeError(f"{study.scenario} or its params_files changed since the study was read; start it "
                               "again")
        cached = _SCENARIOS[key] = (text, load_scenario(study.scenario, layers=study.params_files))
    return cached[1]


def _base_values(study: "Study") -> Dict[str, Dict[str, Any]]:
    """The validated values of the base scenario with the fixed changes (once per process)."""
    key = (study.scenario, study.scenario_text + study.params_files_text, study.fixed)
    if key not in _BASES:
        values = {node: dict(base_scenario(study).values[node]) for node in NODES}
        for node, param, value in study.fixed:
            values[node][param] = value
        _BASES[key] = values
    return _BASES[key]


_TOP = {"scenario", "params_files", "laws", "duration", "seed", "runs", "set", "grid", "draws", "tracking_bound",
        "settling_tolerance", "map", "name"}


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice in one mapping (PyYAML keeps the last)."""


def _mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> Dict[Any, Any]:
    keys = [loader.construct_object(k, deep=deep) for k, _ in node.value]
    twice = sorted({str(k) for k in keys if keys.count(k) > 1})
    if twice:
        raise yaml.constructor.ConstructorError(None, None, f"key(s) given twice: {', '.join(twice)}",
                                                node.start_mark)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def read_study_file(path: Path) -> Tuple[str, Dict[str, Any]]:
    """The text and the document of a study file; StudyError naming the file."""
    try:
        text = path.read_text()
        doc = yaml.load(text, Loader=_UniqueKeyLoader)
    except OSError as exc:
        raise StudyError(f"{path}: cannot read the study: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise StudyError(f"{path}:{where}: not a valid study file: {getattr(exc, 'problem', None) or exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("study"), dict):
        raise StudyError(f"{path}: expected a mapping 'study:' (doc/studies.md)")
    if set(doc) - {"study", "tune"}:
        raise StudyError(f"{path}: unknown top-level key(s) {sorted(set(doc) - {'study', 'tune'})}: a study file has "
                         "study: (and tune: for afc_ros.tune)")
    return text, doc


def load_study(path: str | Path, scenario: Optional[str | Path] = None, laws: Optional[Sequence[str]] = None) -> Study:
    """Read and check a study file: every key known, every factor naming a parameter of a
    node, every grid option and both ends of every draw accepted by the scenario's rules
    (so that a bad factor is refused now, not in run 4 711).  ``scenario`` and ``laws``
    replace the file's (the same draws over other settings, or for fewer laws)."""
    path = Path(path)
    text, doc = read_study_file(path)
    s = doc["study"]
    where = f"{path}: study"
    unknown = set(s) - _TOP
    if unknown:
        raise StudyError(f"{where}: unknown key(s) {sorted(unknown)}; known: {sorted(_TOP)}")
    if "scenario" not in s and scenario is None:
        raise StudyError(f"{where}.scenario: name the base scenario file")
    scenario = Path(scenario).resolve() if scenario is not None else (path.parent / str(s["scenario"])).resolve()
    try:
        scenario_text = scenario.read_text()
        read_params_file(scenario)
    except (OSError, ParameterError) as exc:
        raise StudyError(f"{where}.scenario: {exc}") from None
    given = laws if laws is not None else s.get("laws", ["afc"])
    laws_key = "--laws" if laws is not None else f"{where}.laws"
    if not isinstance(given, (list, tuple)):
        raise StudyError(f"{laws_key}: a list of laws, e.g. [afc, pd, ct], got {given!r}")
    laws = tuple(given)
    bad = [law for law in laws if law not in LAW_NAMES]
    if not laws or bad or len(set(laws)) != len(laws):
        raise StudyError(f"{laws_key}: distinct laws of {', '.join(LAW_NAMES)}, got {list(laws)}")
    for key in ("set", "grid", "draws"):
        if not isinstance(s.get(key) or {}, dict):
            raise StudyError(f"{where}.{key}: a mapping of NODE.PARAMETER (or a grid's name) to its values, "
                             f"got {s[key]!r}")
    duration = _number(s.get("duration", 20.0), f"{where}.duration", low=1e-3, high=1e5)
    seed = _integer(s.get("seed", 0), f"{where}.seed", 0, 2**63 - 1)
    runs = _integer(s.get("runs", 1), f"{where}.runs", 1, 10**7)
    files = s.get("params_files") or []
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise StudyError(f"{where}.params_files: a list of parameter files (a robot interface profile), relative "
                         f"to the study file, got {files!r}")
    # a profile read over the scenario, as a --params-file: part of the base scenario, so that set, a grid
    # factor or a draw may give one of its parameters another value (a latency swept past it)
    params_files = tuple(str((path.parent / f).resolve()) for f in files)
    for f in params_files:
        file_settings(Path(f), f"{where}.params_files")  # readable, and every key known
    fixed = tuple(setting(k, v, f"{where}.set") for k, v in (s.get("set") or {}).items())
    grid = tuple(_grid_factor(k, v, f"{where}.grid.{k}", path.parent) for k, v in (s.get("grid") or {}).items())
    draws = tuple(_draw_factor(k, v, f"{where}.draws.{k}") for k, v in (s.get("draws") or {}).items())
    _check_each_parameter_once(fixed, grid, draws, where)
    axes = s.get("map", [f.name for f in grid[:2]])
    if not isinstance(axes, list):
        raise StudyError(f"{where}.map: a list of one or two grid factors, got {axes!r}")
    axes = tuple(axes)
    if len(axes) > 2 or len(set(axes)) != len(axes) or any(a not in [f.name for f in grid] for a in axes):
        raise StudyError(f"{where}.map: one or two grid factors, got {list(axes)}")
    study = Study(
        name=str(s.get("name", path.stem)), path=str(path.resolve()), scenario=str(scenario), laws=laws,
        duration=duration, seed=seed, runs=runs, fixed=fixed, grid=grid, draws=draws,
        tracking_bound=_number(s.get("tracking_bound", DEFAULT_TRACKING_BOUND), f"{where}.tracking_bound",
                               low=0.0, high=100.0),
        settling_tolerance=_number(s.get("settling_tolerance", DEFAULT_SETTLING_TOLERANCE),
                                   f"{where}.settling_tolerance", low=0.0, high=100.0),
        map=axes, text=text, scenario_text=scenario_text, params_files=params_files,
        params_files_text="".join(Path(f).read_text() for f in params_files))
    _check_against_the_scenario(study, where)
    return study


def _number(v: Any, where: str, low: float, high: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not low <= v <= high:
        raise StudyError(f"{where}: a number in [{low:g}, {high:g}], got {v!r}")
    return float(v)


def _integer(v: Any, where: str, low: int, high: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise StudyError(f"{where}: an integer in [{low}, {high}], got {v!r}")
    return v


def parse_parameter(name: str, where: str) -> Tuple[str, str]:
    node, _, param = str(name).partition(".")
    if node not in NODES or not param:
        raise StudyError(f"{where}: name a parameter as NODE.PARAMETER with NODE one of {', '.join(NODES)}, "
                         f"got {name!r}")
    return node, param


def _value(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def setting(name: str, value: Any, where: str) -> Tuple[str, str, Any]:
    """(node, parameter, value) of ``NODE.PARAMETER: value`` (a list as a tuple)."""
    node, param = parse_parameter(name, f"{where}.{name}")
    return node, param, _value(value)


def _grid_factor(name: str, spec: Any, where: str, here: Path) -> GridFactor:
    """``node.param: [values]``, or ``label: {option: {node.param: value, ...}}``, or ``label:
    {option: FILE}``, FILE a parameter file (a robot interface profile, config/interfaces/)
    relative to the study file (``here``): its settings, each reaching the nodes it would
    reach as a --params-file over the scenario."""
    if isinstance(spec, list) and spec:
        node, param = parse_parameter(name, where)
        labels = [_label(v) for v in spec]
        if len(set(labels)) != len(labels):
            raise StudyError(f"{where}: a value given twice: {labels}")
        return GridFactor(str(name), tuple((label, ((node, param, _value(v)),)) for label, v in zip(labels, spec)))
    if isinstance(spec, dict) and spec and all((isinstance(o, dict) and o) or isinstance(o, str)
                                               for o in spec.values()):
        options = tuple((str(label), file_settings(here / option, f"{where}.{label}") if isinstance(option, str)
                         else tuple(setting(k, v, f"{where}.{label}") for k, v in option.items()))
                        for label, option in spec.items())
        return GridFactor(str(name), options)
    raise StudyError(f"{where}: a list of values of a parameter, or named options each a mapping of parameters "
                     "or a parameter file")


def file_settings(path: Path, where: str) -> Tuple[Tuple[str, str, Any], ...]:
    """A parameter file's settings as (node, parameter, value), per loop node: its own section
    over its ``/**`` keys that node declares (as ROS and files.node_parameters read it)."""
    try:
        doc = read_params_file(path)
        return tuple((node, param, _value(value)) for node in NODES
                     for param, value in node_parameters(doc, node, str(path)).items())
    except (OSError, ParameterError) as exc:
        raise StudyError(f"{where}: {exc}") from None


def _label(v: Any) -> str:
    return json.dumps(v) if isinstance(v, (list, tuple)) else f"{v:g}" if isinstance(v, float) else str(v)


def _draw_factor(name: str, spec: Any, where: str) -> DrawFactor:
    """``node.param: {DISTRIBUTION: args, relative: scale|shift, per_joint: bool}``."""
    node, param = parse_parameter(name, where)
    if not isinstance(spec, dict):
        raise StudyError(f"{where}: a mapping {{one of {', '.join(DISTRIBUTIONS)}: arguments}}")
    kinds = [k for k in spec if k in DISTRIBUTIONS]
    extra = set(spec) - set(DISTRIBUTIONS) - {"relative", "per_joint"}
    if len(kinds) != 1 or extra:
        raise StudyError(f"{where}: exactly one of {', '.join(DISTRIBUTIONS)} (and relative, per_joint), "
                         f"got {sorted(spec)}")
    kind, args = kinds[0], spec[kinds[0]]
    if not isinstance(args, list) or not args:
        raise StudyError(f"{where}.{kind}: a list of arguments")
    if kind != "choice":
        if len(args) != 2 or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in args):
            raise StudyError(f"{where}.{kind}: two numbers, got {args!r}")
        if kind in ("uniform", "loguniform", "integers") and not args[0] <= args[1]:
            raise StudyError(f"{where}.{kind}: [low, high] with low <= high, got {args!r}")
        if kind == "loguniform" and args[0] <= 0:
            raise StudyError(f"{where}.{kind}: positive bounds, got {args!r}")
        if kind == "normal" and args[1] < 0:
            raise StudyError(f"{where}.{kind}: [mean, standard deviation >= 0], got {args!r}")
        if kind == "integers" and not all(isinstance(a, int) for a in args):
            raise StudyError(f"{where}.{kind}: two integers, got {args!r}")
    relative = str(spec.get("relative", ""))
    if relative not in RELATIVE:
        raise StudyError(f"{where}.relative: scale or shift, got {relative!r}")
    per_joint = spec.get("per_joint", False)
    if not isinstance(per_joint, bool):
        raise StudyError(f"{where}.per_joint: true or false, got {per_joint!r}")
    return DrawFactor(str(name), node, param, kind, tuple(_value(a) for a in args), relative, per_joint)


def _check_each_parameter_once(fixed: Tuple[Tuple[str, str, Any], ...], grid: Tuple[GridFactor, ...],
                               draws: Tuple[DrawFactor, ...], where: str) -> None:
    """Each parameter in one place only (set, one grid factor, or one draw): a second place
    would silently win over the first. controller_type is the study's laws."""
    owner: Dict[Tuple[str, str], str] = {}

    def claim(node: str, param: str, what: str) -> None:
        if param == "controller_type":
            raise StudyError(f"{what}: {node}.controller_type is set by the study's laws")
        if (node, param) in owner and owner[(node, param)] != what:
            raise StudyError(f"{what}: {node}.{param} is also given by {owner[(node, param)]}; give it in one place")
        owner[(node, param)] = what

    for node, param, _ in fixed:
        claim(node, param, f"{where}.set")
    for f in grid:
        for _, settings in f.options:
            for node, param, _ in settings:
                claim(node, param, f"{where}.grid.{f.name}")
    for f in draws:
        claim(f.node, f.param, f"{where}.draws.{f.name}")
    names = [f.name for f in grid] + [f.name for f in draws]
    if len(set(names)) != len(names):
        raise StudyError(f"{where}: a factor appears twice: {names}")


def _check_against_the_scenario(study: Study, where: str) -> None:
    """Every fixed value, grid option and the extremes of each draw, through the scenario's
    own validation (Scenario.with_params), with the laws' builders' rules."""
    try:
        base = base_scenario(study)
    except ParameterError as exc:
        raise StudyError(f"{where}.scenario: {exc}") from None
    trials: List[Tuple[str, Changes]] = []
    fixed: Changes = {node: {} for node in NODES}
    for node, param, value in study.fixed:
        fixed[node][param] = value
    trials.append((f"{where}.set", fixed))
    for f in study.grid:
        for label, settings in f.options:
            changes = {node: dict(v) for node, v in fixed.items()}
            for node, param, value in settings:
                changes[node][param] = value
            trials.append((f"{where}.grid.{f.name}: {label}", changes))
    values = _base_values(study)
    for f in study.draws:
        if f.param not in values[f.node]:
            raise StudyError(f"{where}.draws.{f.name}: {f.node} has no parameter '{f.param}'")
        if f.per_joint and not isinstance(values[f.node][f.param], (tuple, list)):
            raise StudyError(f"{where}.draws.{f.name}: per_joint is for a per-joint parameter; {f.node}.{f.param} "
                             "is one value")
        for end in _extremes(f):
            changes = {node: dict(v) for node, v in fixed.items()}
            changes[f.node][f.param] = _at(f, end, values[f.node][f.param])
            trials.append((f"{where}.draws.{f.name} at {end!r}", changes))
    for what, changes in trials:
        try:
            with_changes(base, changes)
        except ParameterError as exc:
            raise StudyError(f"{what}: {exc}") from None


def with_changes(scenario: Scenario, changes: Mapping[str, Mapping[str, Any]]) -> Scenario:
    """``scenario`` with ``changes`` (node -> {dotted parameter: value}), validated as a file's
    values are (Scenario.with_params): ParameterError naming the parameter."""
    for node, params in changes.items():
        if params:
            scenario = scenario.with_params(node, params)
    return scenario


def _extremes(f: DrawFactor) -> Sequence[Any]:
    """The values a draw reaches at its ends, of the type it draws (integers: int, else float)."""
    if f.distribution == "choice":
        return f.args
    if f.distribution == "integers":
        return tuple(int(a) for a in f.args)
    if f.distribution == "normal":
        return (f.args[0] - 4.0 * f.args[1], f.args[0] + 4.0 * f.args[1])  # ±4σ: 1 in 15 787 draws beyond
    return tuple(float(a) for a in f.args)


def _at(f: DrawFactor, value: Any, base: Any) -> Any:
    """The parameter's value when the draw is ``value``."""
    if f.relative and isinstance(base, (tuple, list)):
        return tuple(b * value if f.relative == "scale" else b + value for b in base)
    if f.relative:
        return base * value if f.relative == "scale" else base + value
    if isinstance(base, (tuple, list)) and not isinstance(value, (tuple, list)):
        return tuple([value] * len(base))
    return value
