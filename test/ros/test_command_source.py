"""Who may command the arm (plant_node's command_source, afc_ros.protocol.source).

With ``command_source: first`` the plant applies only the commands of the publisher it found
alone when the loop started.  A second, foreign process publishing large, well-formed
commands over DDS during a lockstep run changes nothing: the run equals the offline one bit
for bit, and the plant counts the refused commands and names the foreign node on
/diagnostics.  The default (any publisher, the ros2_control convention) is shown for contrast
by the lock's own logic.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from afc_ros.bag import reader
from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline
from afc_ros.protocol.source import SingleSource

from support import SCENARIOS, SCRIPTS, bag_diagnostics

HELPER = SCRIPTS / "publish_foreign_commands.py"
A, B = ("/controller_node", b"a" * 16), ("/foreign_commander", b"b" * 16)


def test_the_lock_follows_one_writers_sequence_numbers():
    source = SingleSource(window=1000)
    assert not source.accept(5) and source.refused == 1  # no lock yet: refused
    assert source.on_graph([A, B]) == "" and source.locked is None  # two publishers: no lock
    assert source.on_graph([A]) == "commands accepted from /controller_node only"
    assert source.accept(700) and source.accept(701) and source.accept(705)  # a gap: the reader's history
    source.on_graph([A, B])
    assert source.others == ("/foreign_commander",)
    assert not source.accept(3) and not source.accept(705) and not source.accept(5000)  # another writer's
    assert source.accept(706) and source.refused == 4
    assert "left" in source.on_graph([B]) and source.locked == B  # A restarted as B... re-locked
    assert source.accept(1)  # the new writer's stream starts


def test_a_foreign_commander_changes_nothing_and_is_named(paper_runs, tmp_path):
    overlay = tmp_path / "first.yaml"  # a file, as a user gives it: the nodes read their parameter files
    overlay.write_text("plant_node:\n  ros__parameters:\n    command_source: first\n")
    scenario = load_scenario(SCENARIOS / "paper_b.yaml", layers=[overlay])
    assert scenario.plant.command_source == "first"
    foreign = subprocess.Popen([sys.executable, str(HELPER), "3.0"], env=dict(os.environ), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    assert foreign.stdout.readline().strip() == "ready", foreign.stderr.read()
    try:
        result = run_pipeline(scenario, 10.0, tmp_path / "bag").result
    finally:
        out, err = foreign.communicate(timeout=120)
    assert foreign.returncode == 0, err
    sent = int(out)
    assert sent > 100

    offline = paper_runs("b", "afc", 10.0)
    assert not result.diverged, result.message
    np.testing.assert_array_equal(result.x, offline.x)  # not one foreign command applied
    np.testing.assert_array_equal(result.u, offline.u)

    plant = bag_diagnostics(tmp_path / "bag")["/plant_node"]
    assert plant["command source"] == "/controller_node"
    refused = int(plant["commands refused (other publishers)"])
    assert 0 < refused <= sent  # every one DDS delivered (a few may still be in flight at its exit)
    named = [kv.value for m in reader.BagReader(tmp_path / "bag").decoded(["/diagnostics"])
             for status in m.msg.status if status.name.startswith("/plant_node") for kv in status.values
             if kv.key == "other command publishers"]
    assert "/foreign_commander" in named  # named while it was there
