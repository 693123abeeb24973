"""The figures afc_ros.sim and afc_ros.analyze write: drawn on the process's CPUs in forked
workers when the tool asks (plots.render), the same bytes as drawn in the process itself,
and in the process by default (afc_ros.run, whose process has run ROS) and whenever a
thread runs."""

import os
import threading

import pytest

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.results.plots import figure_jobs, render
from support import SCENARIOS

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def runs():
    scenario = load_scenario(SCENARIOS / "paper_b.yaml")
    return [(kind, run_offline(scenario, kind, 3.0)) for kind in ("afc", "pd")]


def test_the_forked_workers_write_the_figures_the_process_would(runs, tmp_path):
    parallel = render(figure_jobs(runs, tmp_path / "forked", "paper_b", ("joint1", "joint2")), cpus=2)
    serial = render(figure_jobs(runs, tmp_path / "here", "paper_b", ("joint1", "joint2")), cpus=1)
    names = ["positions.png", "velocities.png", "efforts.png", "errors.png", "internals.png"]
    assert [p.name for p in parallel] == [p.name for p in serial] == names
    for a, b in zip(parallel, serial):
        assert a.parent == tmp_path / "forked" and a.stat().st_size > 20_000
        assert a.read_bytes() == b.read_bytes(), a.name


def _where() -> int:
    return os.getpid()


def test_a_process_with_a_thread_draws_itself(runs):
    stop = threading.Event()
    others = threading.active_count() > 1  # the test runner's own (a timeout's watchdog) count too
    forked = render([_where] * 3, cpus=2)
    assert all(pid == os.getpid() for pid in forked) == others
    assert render([_where] * 3) == [os.getpid()] * 3  # by default: here
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert render([_where] * 3, cpus=2) == [os.getpid()] * 3
    finally:
        stop.set()
        thread.join()
    assert render([_where] * 3, cpus=1) == [os.getpid()] * 3
