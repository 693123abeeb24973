"""The checks of parameter values against the declarations, one implementation for all.

``check_known`` is the one unknown-key rule (scenario files offline, a node's own
--params-file sections, whatever else reached rclpy); ``validate`` checks a node's values,
each against its rule and the per-joint arrays against joint_names (spec.check_joint_sizes).
The message is the same wherever a value comes from: source, node, key, rule.
"""

from __future__ import annotations

import difflib
from typing import Any, Dict, Iterable, Mapping, Optional

from ..errors import ParameterError
from .schema import ALL_NODES, CONFIGS, ROS_BUILTIN
from .spec import build, check_joint_sizes

QOS_OVERRIDES = "qos_overrides."  # rclpy's own (e.g. of /parameter_events): accepted, not ours to check


def check_known(node: str, keys: Iterable[str], source: Optional[str] = None, *, any_node: bool = False,
                name: Optional[str] = None) -> None:
    """Every key is a parameter ``node`` declares or, with ``any_node``, one that some node of
    the package declares (the rule for a /** section, which reaches every node); rclpy's own
    are always allowed.  Otherwise ParameterError "[source: ]name: unknown parameter 'key'"
    (``name`` defaults to ``node``) with the closest of ``node``'s names (and rclpy's) as a hint."""
    own = [s.name for s in ALL_NODES[node]]
    known = {s.name for specs in ALL_NODES.values() for s in specs} if any_node else set(own)
    for key in keys:
        if key not in known and key not in ROS_BUILTIN and not key.startswith(QOS_OVERRIDES):
            close = difflib.get_close_matches(key, own + list(ROS_BUILTIN), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            prefix = f"{source}: " if source else ""
            raise ParameterError(f"{prefix}{name or node}: unknown parameter '{key}'{hint}")


def validate(node: str, values: Mapping[str, Any], source: str, sizes: bool = True) -> Dict[str, Any]:
    """Defaults overlaid with ``values``, every key known and every value within its rule,
    and (``sizes``) every per-joint array one entry per joint_names: false for one of several
    files, whose arrays fit only the joint_names of the merged files.

    Raises ParameterError naming ``source``, the node, the key and the rule.
    """
    check_known(node, values, source)
    specs = {s.name: s for s in ALL_NODES[node]}
    out = {name: spec.default for name, spec in specs.items()}
    for key, value in values.items():
        spec = specs.get(key) or ROS_BUILTIN.get(key)
        if spec is None:
            continue  # qos_overrides.*
        try:
            out[key] = spec.check(value)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {node}.{key}: {exc}") from None
    if sizes and "joint_names" in out:
        check_joint_sizes(ALL_NODES[node], out, f"{source}: {node}")
    return out


def make_config(node: str, values: Mapping[str, Any]) -> Any:
    """``node``'s typed configuration from its validated values; a rule across parameters that
    fails raises ParameterError naming the node."""
    return build(CONFIGS[node], values, node)
