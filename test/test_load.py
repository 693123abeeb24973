"""Real time under CPU load: two busy processes share the machine with the pipeline.

The in-process real-time pipeline (recorded) runs case (b) for 4 s while two other processes
spin at 100 % (this machine has 2 cores). The loop must keep running, count what it could not
do on time (plant: late steps, steps that waited for their command and held commands;
controller: overruns and periods skipped between updates), and
track gracefully: no divergence, bounded errors.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from afc_ros.run import run_pipeline

from conftest import bag_diagnostics

BUSY = "import time\nend = time.monotonic() + 60\nwhile time.monotonic() < end:\n    pass\n"


def test_realtime_under_cpu_load_degrades_gracefully(paper, tmp_path, capsys):
    hogs = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(2)]
    try:
        result = run_pipeline(paper["b"], 4.0, tmp_path / "loaded", mode="realtime", real_time_factor=1.0).result
    finally:
        for h in hogs:
            h.kill()
            h.wait(timeout=10)
    assert not result.diverged, result.message
    assert len(result.t) > 0.9 * 4000  # nearly every tick still has its state, next state and reference
    e = np.abs(result.qd - result.q)[result.t >= 2.0]
    assert np.all(np.isfinite(result.u)) and e.max() < 0.1
    diag = bag_diagnostics(tmp_path / "loaded")
    plant, controller = diag["/plant_node"], diag["/controller_node"]
    late, held = int(plant["late steps (overruns)"]), int(plant["held commands"])
    waited = int(plant["steps that waited for their command"])
    overruns, skipped = int(controller["overruns"]), int(controller["periods skipped between updates"])
    assert late + waited + held + overruns + skipped > 0  # the load is visible, counted
    with capsys.disabled():
        print(f"\n  realtime under 2 busy processes, 4 s: max |e| after 2 s {e.max():.4f} rad; plant late steps {late}, "
              f"waited {waited}, held commands {held}; controller overruns {overruns}, periods skipped {skipped}; "
              f"wall {result.wall_time_s:.1f} s")
