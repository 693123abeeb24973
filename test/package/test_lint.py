"""The code base's linters, configured in setup.cfg and enforced here so that the suite fails
on a violation instead of the configuration drifting from the code: flake8 ([flake8]: 120
columns, the per-file exceptions and why) and import-linter ([importlinter]: the layers of
doc/architecture.md as contracts)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from support import REPO

#: What is linted: the package, the tests, the benchmarks and the setup script.
PATHS = ("afc_ros", "test", "benchmarks", "examples", "setup.py")


def test_flake8_finds_nothing():
    p = subprocess.run([sys.executable, "-m", "flake8", *PATHS], cwd=REPO, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, f"flake8 (setup.cfg [flake8]) exit {p.returncode}:\n{p.stdout}{p.stderr}"


def test_the_import_contracts_hold_and_every_module_is_in_a_layer():
    """setup.cfg [importlinter]: folders are layers, each importing only those below it; the
    mathematics, the configuration and the studies import no rclpy and no ROS messages; only
    the nodes import rclpy.  Every top-level module and folder of the package is in a layer,
    so a new one cannot stand outside the contract (doc/architecture.md)."""
    import configparser
    import pkgutil

    import afc_ros

    lint = Path(sys.executable).with_name("lint-imports")
    p = subprocess.run([str(lint), "--no-cache"], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"lint-imports (setup.cfg [importlinter]) exit {p.returncode}:\n{p.stdout}{p.stderr}"
    assert "3 kept, 0 broken" in p.stdout, p.stdout
    cfg = configparser.ConfigParser()
    cfg.read(REPO / "setup.cfg")
    lines = cfg["importlinter:contract:layers"]["layers"].split("\n")
    layered = {m.strip() for line in lines for m in line.split("|") if m.strip()}
    package = {f"afc_ros.{m.name}" for m in pkgutil.iter_modules(afc_ros.__path__)}
    assert package == layered, f"not in a layer: {sorted(package - layered)}; not a module: {sorted(layered - package)}"
