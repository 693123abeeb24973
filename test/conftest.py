"""Shared fixtures: the paper's scenario files and their offline runs (cached per session)."""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from pathlib import Path

import pytest



def claim_domain() -> int:
    """A ROS domain no other test run on this machine holds: an exclusive lock per domain id,
    kept for the life of this process (the kernel drops it when the process ends)."""
    ids = list(range(1, 101))
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        handle = open(os.path.join(tempfile.gettempdir(), f"afc_ros_test_domain_{domain}.lock"), "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCKS.append(handle)
        return domain
    raise RuntimeError("no free ROS domain id for the tests (100 test runs at once?)")


_DOMAIN_LOCKS: list = []
# DDS isolation: every test run gets its own domain, discovery stays on this host, so
# parallel runs (and anything else on the machine) never cross-talk.  Set before rclpy loads.
os.environ["ROS_DOMAIN_ID"] = str(claim_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_STATIC_PEERS", None)

from afc_ros.scenario import Scenario, load_scenario
from afc_ros.sim import run_offline

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "config" / "scenarios"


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
