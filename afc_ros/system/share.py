"""Where installed packages keep their files: the ``share/`` directories and ``package://`` URIs.

A ROS install finds ``share/<package>`` through AMENT_PREFIX_PATH; a virtual environment with
the ROS wheels from PyPI has none, so this interpreter's prefix is searched too, and the
``cmeel.prefix/share`` of its site-packages, where the cmeel wheels (Pinocchio,
example-robot-data) install theirs.  ``package://afc_ros/...`` also resolves in a source
checkout (an editable install), whose top directory is laid out as the package's share.
No rclpy import: the offline tools resolve the same URIs as the nodes.
"""

from __future__ import annotations

import os
import site
import sys
from pathlib import Path
from typing import Iterator, List, Set

from ..errors import NotFound

PACKAGE = "afc_ros"
SOURCE_TREE = Path(__file__).resolve().parents[2]  # a checkout's top: package.xml, config/, launch/


def share_roots() -> Iterator[Path]:
    """``share/`` of every ament prefix, of this interpreter's prefix, and of the cmeel
    packages in its site-packages, each once, in that order."""
    seen: Set[Path] = set()
    prefixes: List[Path] = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(Path(sys.prefix) / "share")
    prefixes += [Path(p) / "cmeel.prefix" / "share" for p in site.getsitepackages()]
    for root in prefixes:
        if root not in seen:
            seen.add(root)
            yield root


def resolve(uri: str) -> Path:
    """The file a ``package://<package>/<path>`` or ``file://`` URI or a plain path names."""
    if uri.startswith("file://"):
        uri = uri[len("file://"):]
    if not uri.startswith("package://"):
        path = Path(uri).expanduser()
        if not path.is_file():
            raise NotFound(f"{uri}: no such file")
        return path
    package, _, rest = uri[len("package://"):].partition("/")
    candidates = [root / package / rest for root in share_roots()]
    if package == PACKAGE and (SOURCE_TREE / "package.xml").is_file():
        candidates.append(SOURCE_TREE / rest)
    for path in candidates:
        if path.is_file():
            return path
    raise NotFound(f"{uri}: not found in the share directory of {package} under "
                   + ", ".join(str(r) for r in share_roots()))
