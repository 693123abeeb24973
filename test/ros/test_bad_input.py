"""Malformed input thrown at a running pipeline from another process changes nothing.

The in-process lockstep pipeline (recorded) runs case (b) while a separate process publishes
every malformed kind of message on /joint_states, /reference and the command topic, plus
well-formed states from the past.  Each is refused and counted by reason on /diagnostics,
and the loop's samples stay those of the offline simulation, bit for bit: no malformed
message ever became a torque.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from afc_ros.bag import reader
from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline

from support import CONFIG, SCENARIOS, SCRIPTS, bag_diagnostics

HELPER = SCRIPTS / "inject_bad_input.py"


def test_malformed_messages_are_refused_counted_and_change_nothing(paper, paper_runs, tmp_path, capsys):
    injector = subprocess.Popen([sys.executable, str(HELPER), "60"], env=dict(os.environ), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    assert injector.stdout.readline().strip() == "ready", injector.stderr.read()
    try:
        analysis = run_pipeline(paper["b"], 10.0, tmp_path / "attacked")
        result, analysed = analysis.result, analysis.run
    finally:
        out, err = injector.communicate(timeout=120)
    assert injector.returncode == 0, err
    sent = json.loads(out)
    assert sent["joint_states"] > 0 and sent["reference"] > 0 and sent["command"] > 0

    offline = paper_runs("b", "afc", 10.0)
    assert not result.diverged, result.message
    assert len(result.t) == len(offline.t) == 10_000
    np.testing.assert_array_equal(result.x, offline.x)  # not one sample changed
    np.testing.assert_array_equal(result.u, offline.u)
    assert np.all(np.isfinite(result.u))
    # the well-formed states from the past are in the bag too (as many as DDS delivered: the
    # injector's bursts may overrun its own history); the analysis keeps the first state of
    # each stamp (the plant's) and counts the others
    recorded_backwards = sum(1 for m in reader.BagReader(tmp_path / "attacked").decoded(["/joint_states"])
                             if m.msg.header.stamp.sec == 0 and m.msg.header.stamp.nanosec == 0
                             and list(m.msg.position) == [9.0, 9.0])
    assert 0 < recorded_backwards <= sent["backwards"]
    assert analysed.conflicts == recorded_backwards

    diag = bag_diagnostics(tmp_path / "attacked")
    controller, plant = diag["/controller_node"], diag["/plant_node"]
    for reason in ("non-finite state", "array lengths differ from the names", "missing velocity",
                   "missing joint joint2", "duplicate joint names", "oversized message", "stamp going backwards"):
        assert int(controller.get(f"rejected joint_states: {reason}", 0)) > 0, reason
    for reason in ("non-finite reference", "wrong number of joints", "no points",
                   "accelerations without velocities"):
        assert int(controller.get(f"rejected reference: {reason}", 0)) > 0, reason
    for reason in ("non-finite command", "wrong command length"):
        assert int(plant.get(f"rejected command: {reason}", 0)) > 0, reason
    assert int(controller["time jumps back"]) == 0  # old stamps alone are not a time jump
    rejected = sum(int(v) for k, v in controller.items() if k.startswith("rejected"))
    with capsys.disabled():
        print(f"\n  bad input: sent {sent}; controller refused {rejected} (last report), "
              f"samples identical to offline")


def test_a_flood_in_real_time_costs_none_of_the_loops_messages(tmp_path, capsys):
    """The same flood at a real-time run (config/realtime.yaml, in one process, recorded): the
    malformed messages share the loop's topics and the recorder's queues, yet the bag holds every
    state from t = 0, a reference for each, and nothing lost; no bad message became a torque."""
    injector = subprocess.Popen([sys.executable, str(HELPER), "60"], env=dict(os.environ), stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    assert injector.stdout.readline().strip() == "ready", injector.stderr.read()
    scenario = load_scenario(SCENARIOS / "paper_b.yaml", layers=[str(CONFIG / "realtime.yaml")])
    try:
        analysis = run_pipeline(scenario, 5.0, tmp_path / "flooded", mode="realtime")
    finally:
        out, err = injector.communicate(timeout=120)
    assert injector.returncode == 0, err
    sent = json.loads(out)
    checked = analysis.completeness
    assert checked.complete, checked.describe()
    assert analysis.result.t[-1] >= 4.9 and np.all(np.isfinite(analysis.result.u))
    controller = bag_diagnostics(tmp_path / "flooded")["/controller_node"]
    rejected = sum(int(v) for k, v in controller.items() if k.startswith("rejected"))
    assert rejected > 0
    with capsys.disabled():
        print(f"\n  bad input in real time: sent {sent}; controller refused {rejected}; bag complete "
              f"{checked.first_s:.3f}-{checked.last_s:.3f} s, nothing lost")
