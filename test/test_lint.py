"""The code base's one linter configuration: flake8, configured in setup.cfg ([flake8]: 120
columns, the per-file exceptions and why), enforced here so that the suite fails on a
violation instead of the configuration drifting from the code."""

from __future__ import annotations

import subprocess
import sys

from conftest import REPO

#: What is linted: the package, the tests, the benchmarks and the setup script.
PATHS = ("afc_ros", "test", "benchmarks", "setup.py")


def test_flake8_finds_nothing():
    p = subprocess.run([sys.executable, "-m", "flake8", *PATHS], cwd=REPO, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, f"flake8 (setup.cfg [flake8]) exit {p.returncode}:\n{p.stdout}{p.stderr}"
