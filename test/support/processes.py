"""The colcon-built executables, started as ``ros2 run`` starts them (multi-process tests)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path
from typing import Optional, Sequence

from support.domains import domain_lock
from support.paths import REPO, SCENARIOS

IGNORE = shutil.ignore_patterns(".git", ".venv", "runs", "build", "install", "log", "__pycache__", "*.egg-info")


def fifo_allowed() -> bool:
    """May a process of this user take SCHED_FIFO here (rtprio limit, CAP_SYS_NICE)?"""
    code = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60).returncode == 0


def colcon_install(ws: Path) -> dict:
    """``colcon build`` of this repository in workspace ``ws``; the environment
    ``source install/setup.bash`` gives."""
    shutil.copytree(REPO, ws / "src" / "afc_ros", ignore=IGNORE)
    colcon = Path(sys.executable).with_name("colcon")
    p = subprocess.run([str(colcon), "build", "--packages-select", "afc_ros"], cwd=ws, capture_output=True,
                       text=True, timeout=300, env={**os.environ, "COLCON_HOME": str(ws)})
    assert p.returncode == 0, p.stdout + p.stderr
    prefix = ws / "install" / "afc_ros"
    site = next(prefix.glob("lib/python3*/site-packages"))
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(filter(None, [str(prefix), env.get("AMENT_PREFIX_PATH")]))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(site), env.get("PYTHONPATH")]))
    # no kernel preparation here: the build fills the installed copy's numba cache (setup.py),
    # package/test_colcon.py checks that the nodes' processes load the kernels from it
    return env


def ros2_run_path(env: dict, executable: str) -> Path:
    """What `ros2 run afc_ros <executable>` executes: ament index prefix + lib/afc_ros/<executable>."""
    code = "from ament_index_python.packages import get_package_prefix; print(get_package_prefix('afc_ros'))"
    prefix = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                            timeout=60).stdout.strip()
    path = Path(prefix) / "lib" / "afc_ros" / executable
    assert path.is_file() and os.access(path, os.X_OK), path
    return path


class Processes:
    """The started nodes; stopped with SIGINT (then SIGKILL) whatever happens in the test."""

    def __init__(self, log_dir: Path) -> None:
        self.procs: dict[str, subprocess.Popen] = {}
        self.log_dir = log_dir

    def start(self, env: dict, name: str, *ros_args: str, scenario: Optional[str] = "paper_b",
              argv: Sequence[str] = (), executable: Optional[str] = None) -> subprocess.Popen:
        """``ros2 run afc_ros <executable or name> [argv] --ros-args [--params-file scenario] ros_args``."""
        log = open(self.log_dir / f"{name}.log", "w")  # a file, not a pipe: a chatty node never blocks
        params = ["--params-file", str(SCENARIOS / f"{scenario}.yaml")] if scenario else []
        self.procs[name] = subprocess.Popen(
            [str(ros2_run_path(env, executable or name)), *argv, "--ros-args", *params, *ros_args],
            env=env, stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True,
            pass_fds=domain_lock(env))
        log.close()
        return self.procs[name]

    def stop(self) -> dict[str, int]:
        codes = {}
        for name, p in self.procs.items():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        for name, p in self.procs.items():
            try:
                codes[name] = p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                codes[name] = p.wait(timeout=10)
        return codes

    def stop_one(self, name: str, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
        """Send ``sig`` to one process and wait for it (SIGKILL after ``timeout``)."""
        p = self.procs[name]
        if p.poll() is None:
            os.killpg(p.pid, sig)
        try:
            return p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            return p.wait(timeout=10)

    def output(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text()
