"""Declare a node's parameters from its schema (afc_ros.configuration), and validate every change.

One validation path serves start-up and run time: a set-parameters callback, registered
before the declarations, checks each value against its ParamSpec; after the declarations a
value that no declared parameter uses (a misspelt name) refuses the start too.  A value from
``--params-file`` that breaks its rule therefore fails the declaration, and the node refuses
to start with a message naming the parameter and the rule; a runtime ``ros2 param set`` that
breaks it is rejected with the same reason.  Each set request (one parameter for
``set_parameters``, all of them for ``set_parameters_atomically``) is validated whole before
the node applies any of it, so a node never holds a half-applied change.  The values become
the node's typed configuration (afc_ros.configuration.schema) in the same step, so a rule between several
parameters refuses a start and a runtime change alike.
"""

from __future__ import annotations

import array
import math
from typing import Any, Callable, Dict, Generic, List, Mapping, Optional, Sequence, Tuple, Type, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..configuration.checks import check_known, make_config
from ..configuration.files import node_parameters, read_params_file
from ..configuration.schema import ALL_NODES
from ..configuration.spec import BOOL, DOUBLE, DOUBLE_ARRAY, INTEGER, STRING, STRING_ARRAY, ParamSpec, check_joint_sizes
from ..errors import ParameterError
from .upstream import parameter_overrides

_ROS_TYPE = {
    DOUBLE: ParameterType.PARAMETER_DOUBLE,
    INTEGER: ParameterType.PARAMETER_INTEGER,
    BOOL: ParameterType.PARAMETER_BOOL,
    STRING: ParameterType.PARAMETER_STRING,
    DOUBLE_ARRAY: ParameterType.PARAMETER_DOUBLE_ARRAY,
    STRING_ARRAY: ParameterType.PARAMETER_STRING_ARRAY,
}

Config = TypeVar("Config")
Commit = Callable[[], None]
Prepare = Callable[[Any], Optional[Commit]]  # (the new configuration) -> commit


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """ROS descriptor: description, type, read-only flag, and the range where ROS can say it."""
    d = ParameterDescriptor(
        name=spec.name,
        type=_ROS_TYPE[spec.type],
        description=spec.description,
        additional_constraints=spec.allowed(),
        read_only=spec.read_only,
    )
    if spec.type == DOUBLE and (spec.low is not None or spec.high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if spec.low is None else float(spec.low),
            to_value=math.inf if spec.high is None else float(spec.high), step=0.0)]
    if spec.type == INTEGER and spec.low is not None and spec.high is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
    return d


def params_files(argv: Sequence[str]) -> List[str]:
    """The ``--params-file`` files of a command line (run_node gives them to the node)."""
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, array.array) else value


class NodeParameters(Generic[Config]):
    """The validated parameters of one node as its typed ``config``, kept in sync with ROS.

    The configuration is ``config_class`` built from the values (configuration.checks.make_config;
    its ParameterError refuses).  A runtime change goes in two steps.  rclpy's on-set callback
    validates it: each value against its ParamSpec, then the build, then the node's
    ``prepare(new_config)`` (``config`` is still the old one) makes whatever the change needs
    and returns the commit, a function without arguments that only swaps (or None); raising
    ParameterError rejects the change and leaves the node as it was.  Once rclpy has stored
    the values, its post-set callback makes ``config`` the new one and runs the commit: the
    node then sees the new values everywhere, ``get_parameter`` included.  Which parameters
    may change at all is the table's ``read_only`` flag, which the descriptors make rclpy
    enforce before this class is asked.
    """

    def __init__(self, node: Node, config_class: Type[Config], params_files: Sequence[str] = ()) -> None:
        schema = config_class.NODE  # type: ignore[attr-defined]
        self._node, self._schema = node, schema
        self._params_files = tuple(params_files)  # the executable's --params-file files, checked for misplaced keys
        self._specs = {s.name: s for s in ALL_NODES[schema]}
        self._build: Callable[[Mapping[str, Any]], Config] = lambda values: make_config(schema, values)
        self._prepare: Optional[Prepare] = None
        self._pending: Optional[Tuple[Dict[str, Any], Config, Optional[Commit]]] = None  # validated, not yet stored
        self.values: Dict[str, Any] = {}
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_stored)
        for spec in self._specs.values():
            try:
                node.declare_parameter(spec.name, spec.default, descriptor(spec))
            except (InvalidParameterTypeException, InvalidParameterValueException):
                # rclpy's own type or range check, or ours: one message form either way
                given = parameter_overrides(node).get(spec.name)
                value = _plain(given.value) if given is not None else "?"
                raise ParameterError(f"{node.get_name()}.{spec.name}: must be {spec.rule()}, got {value!r}") from None
            self.values[spec.name] = spec.check(_plain(node.get_parameter(spec.name).value))
        self._refuse_misplaced()  # the files, as offline (names the file)
        self._refuse_unknown()  # what reached rclpy otherwise (nodes built in-process)
        if "joint_names" in self.values:
            check_joint_sizes(self._specs.values(), self.values, node.get_name())
        self.config: Config = self._build(self.values)

    def _refuse_unknown(self) -> None:
        """A value in the node's --params-file section that no parameter uses is a typo: refuse.

        rclpy would silently ignore it; the offline loader refuses the same file the same way.
        """
        # A /** wildcard reaches every node: a name that some afc_ros node declares is fine.
        check_known(self._schema, sorted(parameter_overrides(self._node)), any_node=True, name=self._node.get_name())

    def _refuse_misplaced(self) -> None:
        """A key in this node's own section of a --params-file that this node does not declare
        (another node's parameter, e.g. lambda_gains under plant_node) is refused, with the
        offline loader's rule and message (scenario.node_parameters, params.check_known): rclpy
        would take it as an override nobody reads.  Keys only, file by file; the values are
        the declarations' to check, on the merged files, as rcl merges them."""
        name, fqn = self._node.get_name(), self._node.get_fully_qualified_name().strip("/")
        for path in self._params_files:
            doc = read_params_file(path)
            mine = {k: v for k, v in doc.items() if str(k).strip("/") in ("**", name, fqn)}
            check_known(self._schema, node_parameters(mine, name, path, schema=self._schema), path)

    def on_change(self, prepare: Prepare) -> None:
        """Start accepting runtime changes of the non-read-only parameters through ``prepare``."""
        self._prepare = prepare

    def _on_set(self, params: List[Parameter]) -> SetParametersResult:
        self._pending = None  # a change another callback refused after ours never reaches _on_stored
        new: Dict[str, Any] = {}
        for p in params:
            spec = self._specs.get(p.name)
            if spec is None:
                continue  # use_sim_time and other rclpy-owned parameters
            try:
                new[p.name] = spec.check(_plain(p.value))
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=f"{self._node.get_name()}.{p.name}: {exc}")
        if self._prepare is None or not new:  # still declaring: validation only
            return SetParametersResult(successful=True)
        merged = {**self.values, **new}
        changed = {k: v for k, v in new.items() if v != self.values.get(k)}
        if not changed:
            return SetParametersResult(successful=True)
        try:
            if "joint_names" in merged:
                check_joint_sizes(self._specs.values(), merged, self._node.get_name())
            config = self._build(merged)
            commit = self._prepare(config)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending = (merged, config, commit)
        return SetParametersResult(successful=True)

    def _on_stored(self, params: List[Parameter]) -> None:
        """rclpy stored a change that _on_set accepted: make it the node's."""
        if self._pending is None or not {p.name for p in params} & set(self._specs):
            return
        (self.values, self.config, commit), self._pending = self._pending, None
        if commit is not None:
            commit()
