"""A recorded bag read by Foxglove's TypeScript libraries (@mcap/core, @foxglove/rosmsg2-serialization).

The reader Foxglove Studio itself uses, run with Node.js on the MCAP file of a real pipeline
run: topics, types, encodings, counts and decoded values must agree with what the bag holds.
The npm packages are pinned by ``test/foxglove/package-lock.json`` and installed once into
the virtual environment (``<venv>/foxglove``) with ``npm ci``.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from afc_ros.bag import reader
from afc_ros.nodes.pipeline import run_pipeline
from support import FOXGLOVE

FILES = ("package.json", "package-lock.json", "read_bag.mjs")


@pytest.fixture(scope="session")
def foxglove() -> Path:
    node, npm = shutil.which("node"), shutil.which("npm")
    if not node or not npm:
        pytest.skip("Node.js/npm not installed: the Foxglove reader check needs them (rosbags covers the bag)")
    target = Path(sys.prefix) / "foxglove"
    target.mkdir(exist_ok=True)
    stale = any(not (target / f).exists() or (target / f).read_bytes() != (FOXGLOVE / f).read_bytes() for f in FILES)
    if stale or not (target / "node_modules").is_dir():
        for f in FILES:
            shutil.copy(FOXGLOVE / f, target / f)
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


def test_foxglove_reads_the_arms_frames(foxglove, paper, tmp_path):
    """The run tool's ``frames.mcap`` (afc_ros.bag.frames) as Foxglove reads it: the URDF on
    /robot_description and /tf every 10 ms of the states' time, each joint's parent-to-child
    transform, against the closed form of the paper's arm at the last state (q1 about z at the
    base; joint 2 at (l1, 0, 0) of link 1, q2 about z)."""
    bag = tmp_path / "run"
    assert not run_pipeline(paper["b"], 0.5, bag).result.diverged
    p = subprocess.run(["node", str(foxglove / "read_bag.mjs"), str(bag / "frames.mcap")], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    seen = json.loads(p.stdout)["topics"]
    assert seen["/tf"]["type"] == "tf2_msgs/msg/TFMessage" and seen["/tf"]["count"] == 51  # t = 0, 0.01, ..., 0.5
    assert seen["/tf_static"]["count"] == 0  # the paper's arm has no fixed joint
    description = [m.msg.data for m in reader.BagReader(bag).decoded(["/robot_description"])]
    assert seen["/robot_description"]["first"]["data"] == description[0]
    last = [m.msg for m in reader.BagReader(bag).decoded(["/joint_states"])][-1]
    q1, q2 = last.position
    by_child = {t["child_frame_id"]: t for t in seen["/tf"]["last"]["transforms"]}
    assert set(by_child) == {"link1", "link2"}
    for child, parent, q, x in (("link1", "base_link", q1, 0.0), ("link2", "link1", q2, paper["b"].plant.arm.l1)):
        t = by_child[child]
        assert t["header"]["frame_id"] == parent
        assert t["header"]["stamp"] == {"sec": last.header.stamp.sec, "nanosec": last.header.stamp.nanosec}
        translation, rotation = t["transform"]["translation"], t["transform"]["rotation"]
        assert [translation[k] for k in "xyz"] == pytest.approx([x, 0.0, 0.0], abs=1e-12)
        assert [rotation[k] for k in "xyzw"] == pytest.approx([0.0, 0.0, math.sin(q / 2), math.cos(q / 2)], abs=1e-12)
