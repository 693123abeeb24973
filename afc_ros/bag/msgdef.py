"""Message definitions and type hashes, read from the installed interface packages.

rosbag2 stores with every schema the "complete message definition" in the ``ros2msg``
encoding (rosbag2 docs/message_definition_encoding.md): the type's ``.msg`` text, then every
type it uses, recursively, each once, preceded by a line of 80 ``=`` and ``MSG: pkg/Type``.
Like rosbag2, dependencies are the field types of each definition in sorted order, visited
depth first; an unqualified type belongs to the package of the definition naming it.
Readers (rosbags, Foxglove, mcap_ros2) rebuild their decoders from this text alone.
"""

from __future__ import annotations

import functools
import json
import re
from pathlib import Path
from typing import List, Set, Tuple

from ..errors import DefinitionNotFound
from ..system.share import share_roots

DELIMITER = "=" * 80 + "\n"

_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string", "wstring"}
# A field line starts with its type, optionally an array suffix, then white space.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


def split_type(type_name: str) -> Tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, "msg", Type)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise DefinitionNotFound(f"not a message type name: {type_name!r}")


@functools.lru_cache(maxsize=None)
def _interface_file(type_name: str, suffix: str) -> Path:
    pkg, kind, name = split_type(type_name)
    for root in share_roots():
        path = root / pkg / kind / f"{name}{suffix}"
        if path.is_file():
            return path
    raise DefinitionNotFound(f"{pkg}/{kind}/{name}{suffix} not found under "
                             + ", ".join(str(r) for r in share_roots()))


def dependencies(text: str, package: str) -> List[str]:
    """Field types of one ``.msg`` text that are messages, sorted, as ``pkg/Type``."""
    deps = set()
    for match in _FIELD_TYPE.finditer(text):
        name = match.group(1)
        if name in _PRIMITIVES:
            continue
        deps.add(name if "/" in name else f"{package}/{name}")
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def full_text(type_name: str) -> str:
    """The complete ``ros2msg`` definition of ``type_name`` (``sensor_msgs/msg/JointState``)."""
    return complete(_interface_file(type_name, ".msg").read_text(), split_type(type_name)[0])


def complete(text: str, package: str) -> str:
    """A ``.msg`` text of ``package`` followed by every type it uses, recursively, each once:
    the complete definition of a type whose own file is not installed (tf2_msgs/TFMessage has
    no wheel here) but whose fields' types are."""
    seen: Set[str] = set()

    def append(body: str, pkg: str) -> str:
        out = body
        for dep in dependencies(body, pkg):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + DELIMITER + f"MSG: {dep}\n" + append(_interface_file(dep, ".msg").read_text(),
                                                                   split_type(dep)[0])
        return out

    return append(text, package)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash ROS 2 computed at build time (``<Type>.json``)."""
    pkg, kind, name = split_type(type_name)
    doc = json.loads(_interface_file(type_name, ".json").read_text())
    wanted = f"{pkg}/{kind}/{name}"
    for entry in doc.get("type_hashes", []):
        if entry.get("type_name") == wanted:
            return entry["hash_string"]
    raise DefinitionNotFound(f"no type hash for {wanted} in its .json description")


_STAMP_TYPES = {"std_msgs/Header", "Header", "builtin_interfaces/Time"}


@functools.lru_cache(maxsize=None)
def starts_with_stamp(type_name: str) -> bool:
    """Does the type's first field hold its time (``std_msgs/Header`` or ``builtin_interfaces/Time``)?
    Then the CDR of every message starts with that stamp (sec int32, nanosec uint32)."""
    try:
        text = _interface_file(type_name, ".msg").read_text()
    except DefinitionNotFound:
        return False
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        kind = line.split()[0]
        if "=" in line:  # a constant
            continue
        return kind in _STAMP_TYPES
    return False
