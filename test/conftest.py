"""The suite's set-up and fixtures; shared helpers are in ``test/support/``.

Tests are grouped by what they need, one folder per kind, each folder also a marker
(``pytest -m unit`` ...):

* ``unit/``: the library by direct calls: core, protocol, configuration, bags; no node runs;
* ``ros/``: nodes in the test's own process on real rclpy and DDS (the pipeline), with
  foreign processes where a test needs them;
* ``processes/``: the colcon-built executables and the command-line tools as separate
  processes, the way a user starts them;
* ``package/``: the install, the manifest and the linters;
* ``soak/``: minutes-long runs, only on request (``make soak``: ``-m soak``).

``slow`` marks a test of ``unit/`` that runs whole simulations (seconds each); ``make check``
runs ``unit`` without them, the edit-test loop's tier.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from support import SCENARIOS, Processes, claim_domain, colcon_install, isolate_dds

KINDS = ("unit", "ros", "processes", "package", "soak")


def pytest_configure(config):
    # DDS isolation first: every test run gets its own domain, discovery stays on this host, so
    # parallel runs (and anything else on the machine) never cross-talk.  Before any rclpy.init,
    # which is why no module imported at this file's top loads rclpy.
    isolate_dds()
    for kind in KINDS:
        config.addinivalue_line("markers", f"{kind}: the tests in test/{kind}/ (see test/conftest.py)")
    config.addinivalue_line("markers", "slow: whole simulations in unit/ (seconds each); make check leaves them out")


@pytest.hookimpl(tryfirst=True)  # before -m selects by the markers this adds
def pytest_collection_modifyitems(config, items):
    """Mark each test with its folder's kind; deselect the soak tests unless the -m expression
    names them (-m soak, -m "soak or ...")."""
    root = Path(__file__).parent
    for item in items:
        kind = Path(item.fspath).relative_to(root).parts[0]
        assert kind in KINDS, f"{item.nodeid}: a test belongs in one of the folders {KINDS}"
        item.add_marker(kind)
    if "soak" in (config.option.markexpr or ""):
        return
    soak = [item for item in items if item.get_closest_marker("soak") is not None]
    if soak:
        config.hook.pytest_deselected(items=soak)
        items[:] = [item for item in items if item.get_closest_marker("soak") is None]


@pytest.fixture(scope="session", autouse=True)
def numba_cache():
    """Compile (or load) the kernels once before any test: node processes started by the
    tests then load them from the cache instead of each compiling for seconds."""
    from afc_ros.core import compiled

    return compiled.ready()


@pytest.fixture(scope="session")
def paper() -> dict:
    """The paper's two scenario files, loaded."""
    from afc_ros.configuration.files import load_scenario

    return {case: load_scenario(SCENARIOS / f"paper_{case}.yaml") for case in "ab"}


@pytest.fixture(scope="session")
def paper_runs(paper):
    """Offline 20 s runs of both paper cases with every controller, computed once."""
    from afc_ros.configuration.build import run_offline

    cache = {}

    def get(case: str, kind: str, duration: float = 20.0):
        key = (case, kind, duration)
        if key not in cache:
            cache[key] = run_offline(paper[case], kind, duration)
        return cache[key]

    return get


@pytest.fixture(scope="session")
def installed(tmp_path_factory):
    """colcon build into a throw-away workspace; the environment `source install/setup.bash` gives."""
    return colcon_install(tmp_path_factory.mktemp("ws"))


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
