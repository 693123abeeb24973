"""colcon builds the package as a ROS 2 user would, into a throw-away workspace (conftest's
``installed``), and fills the numba cache of what it installed."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from support import IGNORE, REPO

READY = re.compile(r"numerical kernels ready in [0-9.]+ s \((\d+) loaded from the cache\)")


def installed_prefix(env: dict) -> Path:
    return Path(env["AMENT_PREFIX_PATH"].split(os.pathsep)[0])


def first_start(env: dict, cwd: Path) -> tuple[str, str]:
    """What a node process of ``env`` imports as afc_ros.core.kernels, and what its kernels'
    readiness says (``python -m afc_ros.core.kernels`` is the same ``ready()`` a node calls).
    Not from the source tree: ``python -m`` puts the working directory first on sys.path."""
    where = subprocess.run([sys.executable, "-c", "import afc_ros.core.kernels as k; print(k.__file__)"], cwd=cwd,
                           env=env, capture_output=True, text=True, timeout=120)
    assert where.returncode == 0, where.stderr
    p = subprocess.run([sys.executable, "-m", "afc_ros.core.kernels"], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    return where.stdout.strip(), p.stdout.strip()


def assert_all_loaded(report: str, numba_cache) -> None:
    """Every kernel loaded from the cache, none compiled: as many as this session prepared."""
    m = READY.fullmatch(report)
    assert m, f"not every kernel loaded from the cache: {report!r}"
    assert int(m.group(1)) == numba_cache.loaded + numba_cache.compiled, (report, numba_cache)


def test_colcon_build_installs_an_ament_python_package(installed):
    prefix = installed_prefix(installed)
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "afc_ros").is_file()
    assert (prefix / "share" / "afc_ros" / "package.xml").is_file()
    for case in ("paper_a", "paper_b"):
        assert (prefix / "share" / "afc_ros" / "config" / "scenarios" / f"{case}.yaml").is_file()
    site = next(prefix.glob("lib/python3*/site-packages"))
    assert (site / "afc_ros" / "core" / "controller.py").is_file()


def test_the_first_start_after_colcon_build_loads_the_kernels_from_the_cache(installed, numba_cache, tmp_path):
    """setup.py's install compiled the installed copy's kernels into numba's cache (beside the
    installed files, listed in the install record so colcon removes them with the rest)."""
    site = next(installed_prefix(installed).glob("lib/python3*/site-packages"))
    module, report = first_start(installed, tmp_path)
    assert Path(module).is_relative_to(site), module
    assert_all_loaded(report, numba_cache)
    if not os.environ.get("NUMBA_CACHE_DIR"):  # else the build cached there
        cache = sorted((site / "afc_ros" / "core" / "kernels" / "__pycache__").glob("*.nbi"))
        assert cache
        record = (installed_prefix(installed).parents[1] / "build" / "afc_ros" / "install.log").read_text()
        assert all(str(f) in record.splitlines() for f in cache)


def test_a_symlink_install_builds_and_loads_the_kernels_from_the_cache(tmp_path, numba_cache):
    """colcon build --symlink-install runs setup.py develop: the cache is beside the (linked)
    source files."""
    ws = tmp_path / "ws"
    shutil.copytree(REPO, ws / "src" / "afc_ros", ignore=IGNORE)
    colcon = Path(sys.executable).with_name("colcon")
    p = subprocess.run([str(colcon), "build", "--symlink-install", "--packages-select", "afc_ros"], cwd=ws,
                       capture_output=True, text=True, timeout=600, env={**os.environ, "COLCON_HOME": str(ws)})
    assert p.returncode == 0, p.stdout + p.stderr
    prefix = ws / "install" / "afc_ros"
    site = next(prefix.glob("lib/python3*/site-packages"))
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(filter(None, [str(prefix), env.get("AMENT_PREFIX_PATH")]))
    # what install/setup.bash gives after a symlink install: the build directory (links to the
    # sources) first, then the install's site-packages
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ws / "build" / "afc_ros"), str(site),
                                                      env.get("PYTHONPATH")]))
    (tmp_path / "run").mkdir()
    module, report = first_start(env, tmp_path / "run")
    assert Path(module).is_relative_to(ws / "build" / "afc_ros"), module
    assert Path(module).resolve().is_relative_to(ws / "src" / "afc_ros"), module
    assert_all_loaded(report, numba_cache)
    assert (ws / "install" / "afc_ros" / "lib" / "afc_ros" / "plant_node").is_file()
