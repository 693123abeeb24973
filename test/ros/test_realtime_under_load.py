"""Real time under CPU load: two busy processes share the machine with the pipeline.

The in-process real-time pipeline (recorded, ``python -m afc_ros.run --params-file
config/realtime.yaml``) runs case (b) for 10 s while two other processes spin at 100 % (this
machine has 2 cores).  With the real-time priority config/realtime.yaml sets, the loop keeps
its pace and tracks.  Without it (thread_priority 0), the loop must degrade gracefully: count
what it could not do on time (plant: late steps, steps that waited for their command and held
commands; controller: overruns and periods skipped between updates), never command a NaN or
more than the effort limit, and stay bounded (tracking may be lost: errors up to 1 rad were
seen) or trip (zero torque) instead of diverging.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline

from support import CONFIG, SCENARIOS, bag_diagnostics, fifo_allowed, max_error_after

BUSY = "import time\nend = time.monotonic() + 120\nwhile time.monotonic() < end:\n    pass\n"
NORMAL = ("plant_node:\n  ros__parameters:\n    thread_priority: 0\n"
          "controller_node:\n  ros__parameters:\n    thread_priority: 0\n")
SIM_S = 10.0


@pytest.mark.parametrize("priority", [True, False], ids=["priority", "no_priority"])
def test_realtime_under_cpu_load(tmp_path, capsys, priority):
    layers = [str(CONFIG / "realtime.yaml")]
    if not priority:
        (tmp_path / "normal.yaml").write_text(NORMAL)
        layers.append(str(tmp_path / "normal.yaml"))
    scenario = load_scenario(SCENARIOS / "paper_b.yaml", layers=layers)
    limit = np.array(scenario.plant.effort_limit)
    hogs = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(2)]
    try:
        result = run_pipeline(scenario, SIM_S, tmp_path / "loaded", mode="realtime").result
    finally:
        for h in hogs:
            h.kill()
            h.wait(timeout=10)
    diag = bag_diagnostics(tmp_path / "loaded")
    plant, controller = diag["/plant_node"], diag["/controller_node"]
    assert np.all(np.isfinite(result.u)) and np.all(np.abs(result.u) <= limit + 1e-9)
    e = np.abs(result.qd - result.q)[result.t >= 2.0]
    late, held = int(plant["late steps (overruns)"]), int(plant["held commands"])
    waited = int(plant["steps that waited for their command"])
    overruns, skipped = int(controller["overruns"]), int(controller["periods skipped between updates"])
    trips, let_go = int(controller["trips"]), int(plant["command timeout steps"])
    if priority and fifo_allowed():
        assert len(result.t) > 0.9 * SIM_S * 1000  # nearly every tick has its state, next state and reference
        assert not result.diverged, result.message
        assert e.max() < 0.1, e.max()
    else:  # (priority refused by the OS: the same case) bounded (errors up to 1 rad seen), or a safety
        # stop acted: the controller's trip or the plant's command timeout (zero torque: the arm falls,
        # which the run tool then stops as diverged); the load visible, counted
        assert not result.diverged or trips >= 1 or let_go > 0, (trips, let_go, result.message, e.max())
        assert late + waited + held + overruns + skipped > 0
    with capsys.disabled():
        print(f"\n  realtime in one process beside 2 busy processes, {SIM_S:g} s, priority {priority}: "
              f"max |e| after 2 s {max_error_after(result, 2.0)}; trips {trips}; zero-torque steps {let_go}; "
              f"plant late steps {late}, waited {waited}, held commands {held} "
              f"({100 * held / max(int(plant['steps']), 1):.1f} %); controller overruns {overruns}, periods skipped "
              f"{skipped}; wall {result.wall_time_s:.1f} s")
