"""Scenario files: ROS 2 parameter files read without ROS.

A scenario (``config/scenarios/*.yaml``) has one section per node, ``plant_node:``,
``controller_node:``, ``reference_node:``, each with ``ros__parameters:``; the very same
file is given to ``ros2 run ... --ros-args --params-file`` and to ``python -m afc_ros.sim``.
Sections are matched as ROS matches them: the wildcard ``/**`` first, then the node's own
section (``plant_node``, ``/plant_node`` or ``/<namespace>/plant_node``).  Nested mappings
flatten to dotted names (``arm: {m1: 2.0}`` is ``arm.m1``).

``load_scenario`` validates each file and builds the typed configurations of the schema;
afc_ros.configuration.build makes the core objects from those.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import yaml

from ..core.controller import PAPER_LITERAL
from ..errors import ParameterError
from .checks import check_known, make_config, validate
from .schema import ALL_NODES, LOOP_CONFIGS, ROS_BUILTIN, TOOL_CONFIGS, ControllerConfig, PlantConfig, ReferenceConfig

NODES = tuple(LOOP_CONFIGS)

#: Controller parameters that reproduce the seed as printed (THEORY §6), for --paper-literal.
DEFAULT_DURATION = 20.0  # s, of a run the tools make when not told: THEORY §7 (not in the seed)
PAPER_LITERAL_OVERRIDES: Dict[str, Any] = {f"afc.{k}": v for k, v in PAPER_LITERAL.items()}


class _RosYamlLoader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-3`` as a float (YAML 1.1 wants ``1.0e-3``), as ROS does."""


_RosYamlLoader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_RosYamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$"), list("-+0123456789.")
)


def read_params_file(path: str | Path) -> Dict[str, Any]:
    """Parse a ROS 2 parameter file; errors name the file (and the line for YAML syntax)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        doc = yaml.load(text, Loader=_RosYamlLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark else ""
        raise ParameterError(f"{path}:{where}: not valid YAML: {getattr(exc, 'problem', exc)}") from None
    if not isinstance(doc, dict):
        raise ParameterError(f"{path}: expected a mapping of node names to 'ros__parameters' sections")
    return doc


def node_parameters(doc: Mapping[str, Any], node: str, source: str, schema: Optional[str] = None,
                    foreign_sections: bool = False) -> Dict[str, Any]:
    """Flat ``{dotted_name: value}`` for ``node``: the ``/**`` section overlaid by the node's own.

    ``node`` is the name sections are matched by, ``schema`` the package node whose
    parameters it has (default: the same; a node renamed with ``-r __node:=...`` differs).
    As in ROS, a wildcard parameter reaches only the nodes that declare it; one that no node
    declares is reported as unknown (it is almost certainly a typo).  A key of the node's own
    section is checked by ``validate``.  A section naming no node of the package is refused
    (a typo, in a file meant for these nodes) unless ``foreign_sections``: a node under ROS
    cannot tell another node's section from a typo and ignores it, as rcl does.
    """
    schema = schema or node
    wildcard, own = {}, []
    for key, section in doc.items():
        name = str(key).strip("/")
        if name == "**":
            wildcard = _section(section, key, source)
        elif name.split("/")[-1] == node:
            own.append((key, _section(section, key, source)))
        elif name.split("/")[-1] not in ALL_NODES and not foreign_sections:
            raise ParameterError(f"{source}: section '{key}' names no node of afc_ros ({', '.join(ALL_NODES)})")
    if len(own) > 1:
        raise ParameterError(f"{source}: several sections for {node}: {', '.join(str(k) for k, _ in own)}")
    declared = {s.name for s in ALL_NODES[schema]} | set(ROS_BUILTIN)
    check_known(schema, wildcard, source, any_node=True)
    return {**{k: v for k, v in wildcard.items() if k in declared}, **(own[0][1] if own else {})}


def _section(section: Any, key: Any, source: str) -> Dict[str, Any]:
    if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
        raise ParameterError(f"{source}: {key}: expected a 'ros__parameters:' mapping")
    extra = set(section) - {"ros__parameters"}
    if extra:
        raise ParameterError(f"{source}: {key}: unexpected keys {sorted(extra)} beside 'ros__parameters'")
    return _flatten(section["ros__parameters"])


def _flatten(d: Mapping[str, Any], prefix: str = "") -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, name + "."))
        else:
            out[name] = v
    return out


@dataclass(frozen=True)
class Scenario:
    """The three nodes' configurations, as read from one file (and its layers)."""

    name: str
    source: str
    plant: PlantConfig
    controller: ControllerConfig
    reference: ReferenceConfig
    layers: Tuple[str, ...] = ()  # parameter files read over ``source``, in order
    values: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, repr=False)  # validated, by node

    def with_params(self, node: str, changes: Mapping[str, Any]) -> "Scenario":
        """This scenario with ``changes`` (dotted names) to ``node``'s parameters, validated
        and built as a file's would be."""
        values = dict(self.values)
        values[node] = validate(node, {**values[node], **changes}, f"{self.source} + changes")
        configs = _configs(values, f"{self.source} + changes")
        return replace(self, plant=configs[0], controller=configs[1], reference=configs[2], values=values)

    @property
    def params_files(self) -> Tuple[str, ...]:
        """The files in the order a node reads them (``--params-file`` each)."""
        return (self.source, *self.layers)

    @property
    def control_period(self) -> float:
        return self.controller.control_period


def load_scenario(path: str | Path, overrides: Optional[Mapping[str, Mapping[str, Any]]] = None,
                  layers: Sequence[str | Path] = ()) -> Scenario:
    """Read and validate a scenario file, then each of ``layers`` over it (later files win, as
    several ``--params-file`` do in ROS), then ``overrides[node][key]``.  An error names the
    file that holds the bad value."""
    path = Path(path)
    files = [path, *(Path(p) for p in layers)]
    docs = [(f, read_params_file(f)) for f in files]
    for node in TOOL_CONFIGS:  # not part of the scenario, but refused here as the tool would refuse them
        for f, doc in docs:
            validate(node, node_parameters(doc, node, str(f)), str(f), sizes=False)
    sections = {}
    for node in NODES:
        values: Dict[str, Any] = {}
        for f, doc in docs:
            own = node_parameters(doc, node, str(f))
            validate(node, own, str(f), sizes=False)  # each file's values against the rules, naming that file
            values.update(own)  # file by file, as rcl does: a later file's /** beats an earlier node section
        values.update((overrides or {}).get(node, {}))
        sections[node] = validate(node, values, " + ".join(str(f) for f in files))
    configs = _configs(sections, " + ".join(str(f) for f in files))
    return Scenario(path.stem, str(path), *configs, tuple(str(f) for f in files[1:]), sections)


def _configs(values: Mapping[str, Mapping[str, Any]], source: str) -> list:
    """The typed configuration of each node (in NODES order); a rule across parameters that
    fails raises ParameterError naming ``source``."""
    try:
        return [make_config(node, values[node]) for node in NODES]
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
