"""The recorder's coverage of a topic (afc_ros.bag.coverage), without ROS: spans, the usual
interval, gaps found where they are, bounded memory, and the stamp read from serialized CDR."""

from __future__ import annotations

import json

from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from afc_ros.bag import coverage
from afc_ros.bag.msgdef import starts_with_stamp

MS = 1_000_000


def covered(stamps, source=coverage.STAMPED) -> coverage.Coverage:
    c = coverage.Coverage(source)
    for t in stamps:
        c.add(t)
    return c


def test_a_regular_topic_with_a_hole_has_one_gap_where_the_hole_is():
    stamps = [k * MS for k in range(1000) if not 300 <= k < 420]
    c = covered(stamps)
    assert c.usual_ns() == MS and (c.first_ns, c.last_ns, c.count) == (0, 999 * MS, 880)
    assert c.gap_count() == 1 and c.gaps() == [(299 * MS, 420 * MS)]
    doc = json.loads(coverage.to_json({"/joint_states": c.document()}))["/joint_states"]
    assert doc["gaps"] == 1 and doc["largest_gaps_ns"] == [[299 * MS, 420 * MS]]
    assert coverage.describe(doc) == "0.000-0.999 s (stamps), every 1 ms, 1 gap [0.299, 0.420]"


def test_a_complete_topic_has_no_gap_and_counts_repeats_and_jumps_back():
    stamps = [0, 0, 0] + [k * MS for k in range(1, 500)] + [100 * MS, 101 * MS]  # re-sent t = 0, then a jump back
    c = covered(stamps)
    assert c.gap_count() == 0 and c.gaps() == [] and c.repeated == 2 and c.backwards == 1
    assert "0 gaps, 2 repeated, 1 backwards" in coverage.describe(c.document())


def test_an_irregular_topic_has_no_usual_interval_and_no_gaps():
    c = covered([0, 3 * MS, 4 * MS, 11 * MS, 30 * MS, 31 * MS, 90 * MS])
    assert c.usual_ns() is None and c.gap_count() == 0
    assert coverage.describe(c.document()).endswith("irregular")


def test_receive_times_give_the_span_only():
    c = covered([0, 0, 10 * MS, 500 * MS], coverage.RECEIVED)
    assert (c.first_ns, c.last_ns, c.count) == (0, 500 * MS, 4)
    assert c.usual_ns() is None and c.gap_count() == 0 and c.repeated == 0
    assert coverage.describe(c.document()) == "0.000-0.500 s (receive times)"


def test_memory_stays_bounded_for_any_stream():
    c = covered([k * k for k in range(5 * coverage.MAX_DISTINCT)])  # every interval different
    assert len(c._intervals) == coverage.MAX_DISTINCT and len(c._largest) == coverage.KEEP_GAPS
    assert c.usual_ns() is None


def test_the_stamp_is_read_from_the_serialized_message():
    state = JointState()
    state.header.stamp.sec, state.header.stamp.nanosec = 12, 345_678_901
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = 3, 7
    assert coverage.cdr_stamp_ns(serialize_message(state)) == 12_345_678_901
    assert coverage.cdr_stamp_ns(serialize_message(clock)) == 3_000_000_007
    assert starts_with_stamp("sensor_msgs/msg/JointState") and starts_with_stamp("rosgraph_msgs/msg/Clock")
    assert not starts_with_stamp("std_msgs/msg/Float64MultiArray")
