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
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import yaml

from ..configuration.files import NODES, Scenario, load_scenario, node_parameters, read_params_file
from ..errors import ParameterError, StudyError
from . import sections
from .draws import (Distribution, Options, Setting, Settings, label, named_options, parse_distribution,
                    parse_parameter, plain, setting)
from .sections import DEFAULT_SETTLING_TOLERANCE, DEFAULT_TRACKING_BOUND

RELATIVE = ("", "scale", "shift")  # the drawn value is the parameter's, or times / plus the base's

Changes = Dict[str, Dict[str, Any]]  # node -> {dotted parameter: value}


@dataclass(frozen=True)
class GridFactor:
    """One grid axis: options (label, changes), every run takes one."""

    name: str
    options: Options  # (label, settings), in the file's order

    @property
    def labels(self) -> Tuple[str, ...]:
        return tuple(label for label, _ in self.options)


@dataclass(frozen=True)
class DrawFactor:
    """One random factor: ``node.param`` drawn from ``distribution(*args)``, or (``node`` '')
    one of named options, ``args`` then their (label, settings)."""

    name: str
    node: str
    param: str
    distribution: str
    args: Tuple[Any, ...]
    relative: str = ""
    per_joint: bool = False

    @property
    def law(self) -> Distribution:
        """The distribution drawn from (draws.py): named options draw their label."""
        if self.node:
            return Distribution(self.distribution, self.args)
        return Distribution("choice", tuple(lbl for lbl, _ in self.args), self.args)

    @property
    def parameters(self) -> Tuple[Tuple[str, str], ...]:
        """The (node, parameter) pairs it sets, in one draw or another."""
        if self.node:
            return ((self.node, self.param),)
        return tuple(dict.fromkeys((s.node, s.param) for _, option in self.args for s in option))

    def settings(self, value: Any) -> Settings:
        """What a drawn value sets: the parameter, or the chosen option's parameters."""
        return dict(self.args)[value] if not self.node else (Setting(self.node, self.param, value),)

    def draw(self, rng: np.random.Generator, base: Any) -> Any:
        """The value of one draw (the base value: the scenario's, for ``relative``)."""
        size = len(base) if self.per_joint and isinstance(base, (tuple, list)) else None
        value = self.law.sample(rng, size)
        if self.relative:
            if isinstance(base, (tuple, list)):
                vs = value if size is not None else [value] * len(base)
                return tuple(float(b * v if self.relative == "scale" else b + v) for b, v in zip(base, vs))
            value = base * value if self.relative == "scale" else base + value
        if isinstance(base, (tuple, list)) and not isinstance(value, (tuple, list, np.ndarray)):
            return tuple([_plain(value)] * len(base))  # one draw for every joint
        return tuple(_plain(v) for v in value) if isinstance(value, (tuple, list, np.ndarray)) else _plain(value)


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
    fixed: Settings  # for every run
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
            for node, param, value in f.settings(drawn[f.name]):
                out[node][param] = value
        out["controller_node"]["controller_type"] = key.law
        return values, out

    def _draw(self, draw: int) -> Dict[str, Any]:
        """Draw ``draw``'s values by factor name, from its own generator."""
        rng = np.random.default_rng([self.seed, draw])
        base = _base_values(self)
        return {f.name: f.draw(rng, base[f.node][f.param] if f.node else None) for f in self.draws}


class _Recent(OrderedDict):
    """A per-process cache of the last ``size`` entries: a worker runs one study's batches after
    another (and a tuning's trials, each with its own fixed values), so a cache that kept every
    entry would grow for as long as the worker lives."""

    def __init__(self, size: int) -> None:
        super().__init__()
        self.size = size

    def __setitem__(self, key: Any, value: Any) -> None:
        super().__setitem__(key, value)
        self.move_to_end(key)
        while len(self) > self.size:
            self.popitem(last=False)


_SCENARIOS: Dict[str, Tuple[str, Scenario]] = _Recent(8)  # path -> (its text, the scenario), per process
_BASES: Dict[Tuple[str, str, Tuple], Dict[str, Dict[str, Any]]] = _Recent(32)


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
    """Read and check a study file: every key known and within its rule (sections.py), every
    factor naming a parameter of a node, every grid option and both ends of every draw
    accepted by the scenario's rules (so that a bad factor is refused now, not in run 4 711).
    ``scenario`` and ``laws`` replace the file's (the same draws over other settings, or for
    fewer laws)."""
    path = Path(path)
    text, doc = read_study_file(path)
    where = f"{path}: study"
    s = sections.read(sections.StudySection, doc["study"], where, sections.STUDY_MAPPINGS)
    if laws is not None:
        laws = sections.read(sections.StudySection, {"laws": list(laws)}, "--").laws
    if not s.scenario and scenario is None:
        raise StudyError(f"{where}.scenario: name the base scenario file")
    scenario = Path(scenario).resolve() if scenario is not None else (path.parent / s.scenario).resolve()
    try:
        scenario_text = scenario.read_text()
        read_params_file(scenario)
    except (OSError, ParameterError) as exc:
        raise StudyError(f"{where}.scenario: {exc}") from None
    mappings = {key: doc["study"].get(key) or {} for key in sections.STUDY_MAPPINGS}
    for key, value in mappings.items():
        if not isinstance(value, dict):
            raise StudyError(f"{where}.{key}: a mapping of NODE.PARAMETER (or a factor's name) to its values, "
                             f"got {value!r}")
    # a profile read over the scenario, as a --params-file: part of the base scenario, so that set, a grid
    # factor or a draw may give one of its parameters another value (a latency swept past it)
    params_files = tuple(str((path.parent / f).resolve()) for f in s.params_files)
    for f in params_files:
        file_settings(Path(f), f"{where}.params_files")  # readable, and every key known
    fixed = tuple(setting(k, v, f"{where}.set") for k, v in mappings["set"].items())
    grid = tuple(_grid_factor(k, v, f"{where}.grid.{k}", path.parent) for k, v in mappings["grid"].items())
    draws = tuple(_draw_factor(k, v, f"{where}.draws.{k}") for k, v in mappings["draws"].items())
    _check_each_parameter_once(fixed, grid, draws, where)
    axes = s.map or tuple(f.name for f in grid[:2])
    if len(axes) > 2 or any(a not in [f.name for f in grid] for a in axes):
        raise StudyError(f"{where}.map: one or two grid factors, got {list(axes)}")
    study = Study(
        name=s.name or path.stem, path=str(path.resolve()), scenario=str(scenario), laws=laws or s.laws,
        duration=s.duration, seed=s.seed, runs=s.runs, fixed=fixed, grid=grid, draws=draws,
        tracking_bound=s.tracking_bound, settling_tolerance=s.settling_tolerance, map=axes, text=text,
        scenario_text=scenario_text, params_files=params_files,
        params_files_text="".join(Path(f).read_text() for f in params_files))
    _check_against_the_scenario(study, where)
    return study


def _grid_factor(name: str, spec: Any, where: str, here: Path) -> GridFactor:
    """``node.param: [values]``, or ``label: {option: {node.param: value, ...}}``, or ``label:
    {option: FILE}``, FILE a parameter file (a robot interface profile, config/interfaces/)
    relative to the study file (``here``): its settings, each reaching the nodes it would
    reach as a --params-file over the scenario."""
    if isinstance(spec, list) and spec:
        node, param = parse_parameter(name, where)
        labels = [label(v) for v in spec]
        if len(set(labels)) != len(labels):
            raise StudyError(f"{where}: a value given twice: {labels}")
        return GridFactor(str(name), tuple((lbl, (Setting(node, param, plain(v)),)) for lbl, v in zip(labels, spec)))
    if isinstance(spec, dict) and spec:
        files = {str(k): v for k, v in spec.items() if isinstance(v, str)}
        rest = {k: v for k, v in spec.items() if str(k) not in files}
        given = dict(named_options(rest, where) or ()) if rest else {}
        if len(files) + len(given) == len(spec):
            return GridFactor(str(name), tuple(
                (str(lbl), file_settings(here / files[str(lbl)], f"{where}.{lbl}") if str(lbl) in files
                 else given[str(lbl)]) for lbl in spec))
    raise StudyError(f"{where}: a list of values of a parameter, or named options each a mapping of parameters "
                     "or a parameter file")


def file_settings(path: Path, where: str) -> Settings:
    """A parameter file's settings, per loop node: its own section over its ``/**`` keys that
    node declares (as ROS and files.node_parameters read it)."""
    try:
        doc = read_params_file(path)
        return tuple(Setting(node, param, plain(value)) for node in NODES
                     for param, value in node_parameters(doc, node, str(path)).items())
    except (OSError, ParameterError) as exc:
        raise StudyError(f"{where}: {exc}") from None


def _draw_factor(name: str, spec: Any, where: str) -> DrawFactor:
    """``node.param: {DISTRIBUTION: args, relative: scale|shift, per_joint: bool}``, or ``label:
    {choice: {option: {node.param: value, ...}, ...}}`` (draws.py: the one syntax)."""
    law, extra = parse_distribution(spec, where, extra=("relative", "per_joint"))
    relative, per_joint = extra.get("relative", ""), extra.get("per_joint", False)
    if relative not in RELATIVE:
        raise StudyError(f"{where}.relative: scale or shift, got {relative!r}")
    if not isinstance(per_joint, bool):
        raise StudyError(f"{where}.per_joint: true or false, got {per_joint!r}")
    if law.options is not None:
        if relative or per_joint:
            raise StudyError(f"{where}: relative and per_joint are for a parameter's values, not named options")
        return DrawFactor(str(name), "", "", "choice", law.options)
    node, param = parse_parameter(name, where)
    return DrawFactor(str(name), node, param, law.kind, law.args, relative, per_joint)


def _check_each_parameter_once(fixed: Settings, grid: Tuple[GridFactor, ...],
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
        for node, param in f.parameters:
            claim(node, param, f"{where}.draws.{f.name}")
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
        for lbl, settings in f.options:
            changes = {node: dict(v) for node, v in fixed.items()}
            for node, param, value in settings:
                changes[node][param] = value
            trials.append((f"{where}.grid.{f.name}: {lbl}", changes))
    values = _base_values(study)
    for f in study.draws:
        if not f.node:  # named options: each one's settings, as a grid option's
            for lbl, settings in f.args:
                changes = {node: dict(v) for node, v in fixed.items()}
                for node, param, value in settings:
                    changes[node][param] = value
                trials.append((f"{where}.draws.{f.name}: {lbl}", changes))
            continue
        if f.param not in values[f.node]:
            raise StudyError(f"{where}.draws.{f.name}: {f.node} has no parameter '{f.param}'")
        if f.per_joint and not isinstance(values[f.node][f.param], (tuple, list)):
            raise StudyError(f"{where}.draws.{f.name}: per_joint is for a per-joint parameter; {f.node}.{f.param} "
                             "is one value")
        for end in f.law.extremes():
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


def _at(f: DrawFactor, value: Any, base: Any) -> Any:
    """The parameter's value when the draw is ``value``."""
    if f.relative and isinstance(base, (tuple, list)):
        return tuple(b * value if f.relative == "scale" else b + value for b in base)
    if f.relative:
        return base * value if f.relative == "scale" else base + value
    if isinstance(base, (tuple, list)) and not isinstance(value, (tuple, list)):
        return tuple([value] * len(base))
    return value
