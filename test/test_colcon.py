"""colcon builds the package as a ROS 2 user would, into a throw-away workspace."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from conftest import IGNORE, REPO


def test_colcon_build_installs_an_ament_python_package(tmp_path):
    shutil.copytree(REPO, tmp_path / "src" / "afc_ros", ignore=IGNORE)
    colcon = Path(sys.executable).with_name("colcon")
    p = subprocess.run([str(colcon), "build", "--packages-select", "afc_ros"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300, env={**os.environ, "COLCON_HOME": str(tmp_path)})
    assert p.returncode == 0, p.stdout + p.stderr
    prefix = tmp_path / "install" / "afc_ros"
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "afc_ros").is_file()
    assert (prefix / "share" / "afc_ros" / "package.xml").is_file()
    for case in ("paper_a", "paper_b"):
        assert (prefix / "share" / "afc_ros" / "config" / "scenarios" / f"{case}.yaml").is_file()
    site = next(prefix.glob("lib/python3*/site-packages"))
    assert (site / "afc_ros" / "core" / "controller.py").is_file()
