"""Bags without ROS: the writer's layout, read back by independent readers, and recovery.

Messages are serialized by rosbags (Ternaris) and read back by rosbags and by Foxglove's
mcap libraries, so the only code of ours in a round trip is the writer under test.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from afc_ros.bag import msgdef, reader
from afc_ros.bag.writer import BagWriter, qos_profile

STORE = get_typestore(Stores.ROS2_JAZZY)
JS, ARRAY = "sensor_msgs/msg/JointState", "std_msgs/msg/Float64MultiArray"


def joint_state(i: int) -> bytes:
    T = STORE.types
    msg = T[JS](header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=i, nanosec=7), frame_id=""),
                name=["joint1", "joint2"], position=np.array([float(i), -1.5]), velocity=np.array([0.25, 0.5]),
                effort=np.array([1.0, 2.0]))
    return bytes(STORE.serialize_cdr(msg, JS))


def array(i: int) -> bytes:
    T = STORE.types
    layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    return bytes(STORE.serialize_cdr(T[ARRAY](layout=layout, data=np.array([float(i), 2.0 * i])), ARRAY))


def write_bag(path, n: int, chunk_size: int = 768 * 1024):
    w = BagWriter(path, chunk_size=chunk_size, custom_data={"scenario": "unit"})
    js = w.add_topic("/joint_states", JS, [qos_profile("reliable", "volatile", depth=100)])
    cmd = w.add_topic("/effort_controller/commands", ARRAY, [qos_profile("reliable", "volatile", depth=10)])
    for i in range(n):
        w.write(js, joint_state(i), 1_000_000 * i, 1_000_000 * i + 5)
        w.write(cmd, array(i), 1_000_000 * i + 1, 1_000_000 * i + 1)
    return w.close()


def test_definitions_are_in_rosbag2_form():
    text = msgdef.full_text(JS)
    assert text.startswith((Path(sys.prefix) / "share" / "sensor_msgs" / "msg" / "JointState.msg").read_text())
    parts = text.split("\n" + DELIM)
    assert [p.splitlines()[0] for p in parts[1:]] == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert msgdef.type_hash(JS).startswith("RIHS01_") and len(msgdef.type_hash(JS)) == 7 + 64
    with pytest.raises(msgdef.DefinitionNotFound):
        msgdef.full_text("no_such_msgs/msg/Nothing")


DELIM = "=" * 80 + "\n"


def test_rosbags_reads_topics_counts_and_values(tmp_path):
    bag = write_bag(tmp_path / "b", 500)
    with AnyReader([bag], default_typestore=STORE) as r:
        assert {c.topic: (c.msgtype, c.msgcount) for c in r.connections} == {
            "/joint_states": (JS, 500), "/effort_controller/commands": (ARRAY, 500)}
        positions, data = [], []
        for conn, t, raw in r.messages():
            msg = r.deserialize(raw, conn.msgtype)
            if conn.topic == "/joint_states":
                positions.append(msg.position[0])
                assert msg.header.stamp.sec == len(positions) - 1 and list(msg.name) == ["joint1", "joint2"]
            else:
                data.append(list(msg.data))
        assert positions == [float(i) for i in range(500)]
        assert data == [[float(i), 2.0 * i] for i in range(500)]


def test_metadata_yaml_is_what_jazzy_writes(tmp_path):
    bag = write_bag(tmp_path / "b", 10)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap" and info["ros_distro"] == "jazzy"
    assert info["message_count"] == 20 and info["relative_file_paths"] == ["b_0.mcap"]
    assert info["starting_time"]["nanoseconds_since_epoch"] == 0 and info["duration"]["nanoseconds"] == 9_000_001
    assert info["files"][0]["path"] == "b_0.mcap" and info["files"][0]["message_count"] == 20
    assert info["custom_data"] == {"scenario": "unit"}
    topic = info["topics_with_message_count"][0]
    meta = topic["topic_metadata"]
    assert meta["serialization_format"] == "cdr" and meta["type_description_hash"] == msgdef.type_hash(JS)
    assert meta["offered_qos_profiles"][0]["reliability"] == "reliable"
    assert meta["offered_qos_profiles"][0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}


def test_mcap_has_ros2_profile_schemas_indexes_and_compressed_chunks(tmp_path):
    bag = write_bag(tmp_path / "b", 3000, chunk_size=16 * 1024)
    with open(bag / "b_0.mcap", "rb") as f:
        r = make_reader(f)
        assert r.get_header().profile == "ros2"
        s = r.get_summary()
        assert {x.name: x.encoding for x in s.schemas.values()} == {JS: "ros2msg", ARRAY: "ros2msg"}
        for c in s.channels.values():
            assert c.message_encoding == "cdr"
            assert set(c.metadata) == {"offered_qos_profiles", "topic_type_hash"}
            assert yaml.safe_load(c.metadata["offered_qos_profiles"])[0]["history"] == "keep_last"
        assert s.statistics.message_count == 6000 and s.statistics.chunk_count == len(s.chunk_indexes) > 5
        assert all(ci.compression == "zstd" and ci.compressed_size < ci.uncompressed_size for ci in s.chunk_indexes)
        assert all(len(ci.message_index_offsets) >= 1 for ci in s.chunk_indexes)
        records = {m.name: m.metadata for m in r.iter_metadata()}
        assert "serialized_metadata" in records["rosbag2"]  # the closing record (the opening one has ROS_DISTRO)
        times = [(m.log_time, m.publish_time) for _, _, m in r.iter_messages(topics=["/joint_states"])]
        assert times[1] == (1_000_000, 1_000_005)  # log and publish time kept apart


def test_writer_refuses_to_overwrite_and_bad_compression(tmp_path):
    (tmp_path / "exists").mkdir()
    with pytest.raises(FileExistsError):
        BagWriter(tmp_path / "exists")
    with pytest.raises(ValueError, match="compression"):
        BagWriter(tmp_path / "new", compression="bz2")


def truncated_copy(bag, tmp_path, fraction: float):
    """A bag dir holding the first ``fraction`` of the file and no metadata.yaml (a killed recorder)."""
    data = (bag / f"{bag.name}_0.mcap").read_bytes()
    cut = int(len(data) * fraction)
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "broken_0.mcap").write_bytes(data[:cut])
    with open(bag / f"{bag.name}_0.mcap", "rb") as f:
        s = make_reader(f).get_summary()
    whole = [ci for ci in s.chunk_indexes if ci.chunk_start_offset + ci.chunk_length <= cut]
    return broken, whole


@pytest.mark.parametrize("fraction", [0.37, 0.81])
def test_recover_keeps_every_complete_chunk_in_order(tmp_path, fraction):
    bag = write_bag(tmp_path / "full", 4000, chunk_size=8 * 1024)
    broken, whole = truncated_copy(bag, tmp_path, fraction)
    with pytest.raises(reader.BagError, match="recover"):
        reader.BagReader(broken)
    r = reader.recover(broken)
    assert not r.complete and r.original.exists() and r.stopped_at
    # every message of every chunk that was wholly on disk, none invented, in order
    end = max(ci.message_end_time for ci in whole)
    expected = 2 * sum(1 for i in range(4000) if 1_000_000 * i + 1 <= end)
    assert r.messages >= expected - 1 and r.messages > 0
    with AnyReader([broken], default_typestore=STORE) as rb:
        positions = [rb.deserialize(raw, c.msgtype).position[0] for c, _, raw in rb.messages()
                     if c.topic == "/joint_states"]
    assert positions == [float(i) for i in range(len(positions))] and len(positions) >= expected // 2 - 1
    assert reader.BagReader(broken).custom_data == {"scenario": "unit"}  # kept through the crash


@pytest.mark.slow
def test_recover_command_line(tmp_path):
    bag = write_bag(tmp_path / "ok", 50)
    run = lambda *a: subprocess.run([sys.executable, "-m", "afc_ros.bag", *a], capture_output=True, text=True,
                                    timeout=60)
    p = run("recover", str(bag))
    assert p.returncode == 0 and "nothing to recover" in p.stdout
    broken, _ = truncated_copy(bag, tmp_path, 0.5)
    p = run("recover", str(broken))
    assert p.returncode == 0 and "recovered" in p.stdout, p.stderr
    p = run("info", str(broken))
    assert p.returncode == 0 and "Topic: /joint_states" in p.stdout
    p = run("info", str(tmp_path / "missing"))
    assert p.returncode == 2 and "no such bag" in p.stderr and "Traceback" not in p.stderr


def test_a_bag_is_read_through_one_open_reader_and_written_in_a_with_block(tmp_path):
    """BagReader opens the file once (summary, metadata, custom data at open) and iterates as
    often as asked; leaving the block closes it.  A BagWriter left by an exception is still
    finalised: a readable bag of what was written."""
    bag = write_bag(tmp_path / "b", 30)
    with reader.BagReader(bag) as recorded:
        assert set(recorded.topics) == {"/joint_states", "/effort_controller/commands"}
        assert (recorded.start_ns, recorded.end_ns) == (0, 29_000_001) and recorded.custom_data == {"scenario": "unit"}
        assert sum(1 for _ in recorded.messages()) == 60 == sum(1 for _ in recorded.messages())  # twice, one file
        positions = [m.msg.position[0] for m in recorded.decoded(["/joint_states"])]
        assert positions == [float(i) for i in range(30)]
    assert recorded._file.closed
    with pytest.raises(RuntimeError, match="stop"):
        with BagWriter(tmp_path / "interrupted") as w:
            js = w.add_topic("/joint_states", JS, [qos_profile("reliable", "volatile", depth=100)])
            w.write(js, joint_state(0), 0, 0)
            raise RuntimeError("stop")
    with reader.BagReader(tmp_path / "interrupted") as kept:
        assert kept.topics["/joint_states"].message_count == 1
