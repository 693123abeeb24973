"""Shared fixtures: the paper's scenario files and their offline runs (cached per session)."""

from __future__ import annotations

import fcntl
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Optional, Sequence, Union

import numpy as np
import pytest


def claim_domain() -> int:
    """A ROS domain no other test run on this machine holds: an exclusive lock per domain id,
    kept for the life of this process (the kernel drops it when the process ends) and passed to
    the nodes a test starts, so that a node outliving its run still holds its domain.  The pool
    is 2..101 (the ids safe from Linux's ephemeral ports) without the domain this shell uses and
    the one after it: ``make run`` runs its two cases there (0 and 1 by default), and a test that
    shared a domain with it would see its nodes (a lifecycle test's get_state answered "active")."""
    user = int(os.environ.get("ROS_DOMAIN_ID") or 0)
    ids = [d for d in range(2, 102) if d not in (user, user + 1)]
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        handle = open(os.path.join(tempfile.gettempdir(), f"afc_ros_test_domain_{domain}.lock"), "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCKS[domain] = handle
        return domain
    raise RuntimeError("no free ROS domain id for the tests (100 test runs at once?)")


_DOMAIN_LOCKS: dict = {}  # domain id -> its locked file
# DDS isolation: every test run gets its own domain, discovery stays on this host, so
# parallel runs (and anything else on the machine) never cross-talk.  Set before rclpy loads.
os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)
from afc_ros.system import dds  # noqa: E402

dds.configure()  # the package's Fast DDS profile for the in-process nodes too, before any rclpy.init

# kept below the DDS set-up above, like the dds import: no package import may load rclpy before it
from afc_ros.bag import reader as bag_reader  # noqa: E402
from afc_ros.configuration.build import run_offline  # noqa: E402
from afc_ros.configuration.files import Scenario, load_scenario  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config"
SCENARIOS = CONFIG / "scenarios"

# --- soak: only on request (make soak: pytest -m soak) ---


def pytest_configure(config):
    config.addinivalue_line("markers", "soak: long soak runs (minutes of wall time); left out of the default run, "
                                       "selected with -m soak (make soak)")


def pytest_collection_modifyitems(config, items):
    """Deselect the soak tests unless the -m expression names them (-m soak, -m "soak or ...")."""
    if "soak" in (config.option.markexpr or ""):
        return
    soak = [item for item in items if item.get_closest_marker("soak") is not None]
    if soak:
        config.hook.pytest_deselected(items=soak)
        items[:] = [item for item in items if item.get_closest_marker("soak") is None]


def fifo_allowed() -> bool:
    """May a process of this user take SCHED_FIFO here (rtprio limit, CAP_SYS_NICE)?"""
    code = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60).returncode == 0


# --- waiting on progress, not on the wall clock ---

#: Wall seconds a test waits for progress (a count reached, an event seen) before failing.  A
#: limit for a stalled or broken loop, far above what any machine needs: a test asserts what
#: happens, never how fast, so it holds on a machine several times slower or under load.
PROGRESS_TIMEOUT = 60.0


def spin_until(spin_once: Callable[[], None], done: Callable[[], bool], what: Union[str, Callable[[], str]],
               timeout: float = PROGRESS_TIMEOUT) -> None:
    """Call ``spin_once()`` until ``done()`` holds; after ``timeout`` wall seconds fail the test
    naming ``what`` did not happen (a callable is evaluated then: logs, counters)."""
    deadline = time.monotonic() + timeout
    while not done():
        if time.monotonic() > deadline:
            pytest.fail(f"not within {timeout:g} s (wall): {what() if callable(what) else what}")
        spin_once()


@pytest.fixture(scope="session", autouse=True)
def numba_cache():
    """Compile (or load) the kernels once before any test: node processes started by the
    tests then load them from the cache instead of each compiling for seconds."""
    from afc_ros.core import compiled

    return compiled.ready()


def max_error_after(result, t0: float) -> str:
    """``max |e|`` of a run after ``t0`` for a report line, or why there is none: a run that
    diverged or tripped before ``t0`` ends there (a loop starved beside a busy core can)."""
    e = np.abs(result.qd - result.q)[result.t >= t0]
    if e.size:
        return f"{e.max():.4f} rad"
    end = float(result.t[-1]) if len(result.t) else 0.0
    return f"none (the run ends at t = {end:.3f} s: {result.message})"


def bag_diagnostics(bag: Path) -> dict[str, dict[str, str]]:
    """Per node (``/controller_node``, ...), the latest value of every key its /diagnostics
    reports carried in the bag."""
    out: dict[str, dict[str, str]] = {}
    for m in bag_reader.BagReader(bag).decoded(["/diagnostics"]):
        for status in m.msg.status:
            out.setdefault(status.name.split(":")[0], {}).update({kv.key: kv.value for kv in status.values})
    return out


@pytest.fixture(scope="session")
def paper() -> dict[str, Scenario]:
    return {case: load_scenario(SCENARIOS / f"paper_{case}.yaml") for case in "ab"}


@pytest.fixture(scope="session")
def paper_runs(paper):
    """Offline 20 s runs of both paper cases with every controller, computed once."""
    cache = {}

    def get(case: str, kind: str, duration: float = 20.0):
        key = (case, kind, duration)
        if key not in cache:
            cache[key] = run_offline(paper[case], kind, duration)
        return cache[key]

    return get


# --- colcon-built executables, started as ``ros2 run`` starts them (multi-process tests) ---

IGNORE = shutil.ignore_patterns(".git", ".venv", "runs", "build", "install", "log", "__pycache__", "*.egg-info")


@pytest.fixture(scope="session")
def installed(tmp_path_factory):
    """colcon build into a throw-away workspace; the environment `source install/setup.bash` gives."""
    ws = tmp_path_factory.mktemp("ws")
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
    # test_colcon.py checks that the nodes' processes load the kernels from it
    return env


def ros2_run_path(env: dict, executable: str) -> Path:
    """What `ros2 run afc_ros <executable>` executes: ament index prefix + lib/afc_ros/<executable>."""
    code = "from ament_index_python.packages import get_package_prefix; print(get_package_prefix('afc_ros'))"
    prefix = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                            timeout=60).stdout.strip()
    path = Path(prefix) / "lib" / "afc_ros" / executable
    assert path.is_file() and os.access(path, os.X_OK), path
    return path


def domain_lock(env: dict) -> tuple:
    """The file descriptor that locks ``env``'s domain, for a child to inherit (none for a domain
    this run did not claim)."""
    handle = _DOMAIN_LOCKS.get(int(env.get("ROS_DOMAIN_ID") or 0))
    return (handle.fileno(),) if handle else ()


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


@pytest.fixture
def domain(installed):
    """A fresh DDS domain per test: endpoints of the previous test's processes linger in the
    graph until their lease expires (seconds), and would count as subscribers not yet matched."""
    env = dict(installed)
    env["ROS_DOMAIN_ID"] = str(claim_domain())
    return env


@pytest.fixture
def processes(tmp_path):
    procs = Processes(tmp_path)
    yield procs
    procs.stop()
    assert all(p.poll() is not None for p in procs.procs.values())  # nothing left behind


class RosProbe:
    """A test's own node on a given DDS domain, in its own context and EventsExecutor (the
    node under test runs in other processes); subclasses add their subscriptions.
    ``message_info``: a SingleThreadedExecutor instead, the one that gives a callback taking
    two arguments the MessageInfo (the writer's publication sequence number): rclpy 7.1's
    EventsExecutor does not."""

    def __init__(self, domain_id: int, name: str, *, message_info: bool = False) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from afc_ros.nodes.upstream import events_executor

        self._rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = (SingleThreadedExecutor if message_info else events_executor)(context=self.ctx)
        self.executor.add_node(self.node)

    def wait(self, done: Callable[[], bool], what: Union[str, Callable[[], str]],
             timeout: float = PROGRESS_TIMEOUT) -> None:
        """Spin until ``done()``; fail naming ``what`` after ``timeout`` wall seconds."""
        spin_until(lambda: self.executor.spin_once(timeout_sec=0.05), done, what, timeout)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self.ctx)
