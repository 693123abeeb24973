"""A recorded bag read by Foxglove's TypeScript libraries (@mcap/core, @foxglove/rosmsg2-serialization).

The reader Foxglove Studio itself uses, run with Node.js on the MCAP file of a real pipeline
run: topics, types, encodings, counts and decoded values must agree with what the bag holds.
The npm packages are pinned by ``test/foxglove/package-lock.json`` and installed once into
the virtual environment (``<venv>/foxglove``) with ``npm ci``.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from afc_ros.bag import reader
from afc_ros.run import run_pipeline

HERE = Path(__file__).with_name("foxglove")
FILES = ("package.json", "package-lock.json", "read_bag.mjs")


@pytest.fixture(scope="session")
def foxglove() -> Path:
    node, npm = shutil.which("node"), shutil.which("npm")
    if not node or not npm:
        pytest.skip("Node.js/npm not installed: the Foxglove reader check needs them (rosbags covers the bag)")
    target = Path(sys.prefix) / "foxglove"
    target.mkdir(exist_ok=True)
    stale = any(not (target / f).exists() or (target / f).read_bytes() != (HERE / f).read_bytes() for f in FILES)
    if stale or not (target / "node_modules").is_dir():
        for f in FILES:
            shutil.copy(HERE / f, target / f)
        p = subprocess.run([npm, "ci", "--no-audit", "--no-fund"], cwd=target, capture_output=True, text=True,
                           timeout=600)
        assert p.returncode == 0, p.stdout + p.stderr
    return target


def test_foxglove_reads_a_recorded_run(foxglove, paper, tmp_path):
    bag = tmp_path / "run"
    result = run_pipeline(paper["b"], 0.5, bag).result
    assert not result.diverged
    p = subprocess.run(["node", str(foxglove / "read_bag.mjs"), str(reader.mcap_file(bag))], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    seen = json.loads(p.stdout)
    assert seen["profile"] == "ros2" and seen["chunk_compression"] == ["zstd"]
    recorded = reader.BagReader(bag).topics
    assert set(seen["topics"]) == set(recorded)
    assert seen["message_count"] == sum(t.message_count for t in recorded.values())
    for name, t in recorded.items():
        got = seen["topics"][name]
        assert (got["type"], got["schema_encoding"], got["message_encoding"]) == (t.type, "ros2msg", "cdr"), name
        assert got["metadata_keys"] == ["offered_qos_profiles", "topic_type_hash"]
        assert got["count"] == t.message_count, name
    # decoded values: Foxglove's decoder against mcap_ros2's, message by message at both ends
    ours = {}
    for m in reader.BagReader(bag).decoded(["/joint_states", "/controller_node/state", "/clock"]):
        ours.setdefault(m.topic, []).append(m.msg)
    js = seen["topics"]["/joint_states"]
    for got, msg in ((js["first"], ours["/joint_states"][0]), (js["last"], ours["/joint_states"][-1])):
        assert got["name"] == list(msg.name) == ["joint1", "joint2"]
        assert got["position"] == list(msg.position) and got["velocity"] == list(msg.velocity)
        assert got["effort"] == list(msg.effort)
        assert got["header"]["stamp"] == {"sec": msg.header.stamp.sec, "nanosec": msg.header.stamp.nanosec}
    assert js["last"]["header"]["stamp"]["nanosec"] == 500_000_000  # the state that closes the 0.5 s run
    state = seen["topics"]["/controller_node/state"]["last"]
    assert state["data"] == list(ours["/controller_node/state"][-1].data)
    assert state["layout"]["dim"][0]["label"].startswith("t,kappa.0,kappa.1")
    clock = seen["topics"]["/clock"]["last"]["clock"]
    assert clock == {"sec": ours["/clock"][-1].clock.sec, "nanosec": ours["/clock"][-1].clock.nanosec}
