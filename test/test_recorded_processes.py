"""The README's multi-process recipe with recording, the way a user runs it: recorder_node as
its own process, then plant, reference and controller as three more (lockstep, case b, with
config/record.yaml), stopped with SIGINT; five starts in a row on one domain, every bag read
back with rosbags (a reader we did not write).  Each bag must hold the run from t = 0: every
state, one command per state, a reference sample for every state, nothing lost.
"""

from __future__ import annotations

import time

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock

from afc_ros.analyze import BagRun
from afc_ros.bag import coverage, reader
from afc_ros.nodes import qos

from conftest import CONFIG, RosProbe

STORE = get_typestore(Stores.ROS2_JAZZY)
RECORD = str(CONFIG / "record.yaml")
SIM_S = 1.0  # simulated seconds per start
MS = 1_000_000


class ClockProbe(RosProbe):
    """Follows /clock, to stop a start once the loop has run SIM_S (a progress wait, not a window)."""

    def __init__(self, domain_id: int) -> None:
        super().__init__(domain_id, "test_clock_probe")
        self.t_ns = -1
        self.node.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK)

    def _on_clock(self, msg: Clock) -> None:
        self.t_ns = max(self.t_ns, msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)


def read_back(bag):
    """(state stamps, commands, reference point times) of a bag, read with rosbags."""
    states, commands, points = [], [], set()
    with AnyReader([bag], default_typestore=STORE) as r:
        for conn, _, raw in r.messages():
            if conn.topic == "/effort_controller/commands":
                commands.append(tuple(r.deserialize(raw, conn.msgtype).data))
            elif conn.topic == "/joint_states":
                m = r.deserialize(raw, conn.msgtype)
                states.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
            elif conn.topic == "/reference":
                m = r.deserialize(raw, conn.msgtype)
                t0 = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                points.update(t0 + p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in m.points)
    return states, commands, points


def one_start(domain, processes, bag, recorder_first: bool = True) -> None:
    def recorder():
        processes.start(domain, "recorder_node", "-p", f"output:={bag}", "-p", "use_sim_time:=true", scenario=None)

    if recorder_first:
        recorder()
        time.sleep(2.0)  # as in the recipe: the recorder first, the loop a moment later
    processes.start(domain, "plant_node", "--params-file", RECORD)
    processes.start(domain, "reference_node", "--params-file", RECORD, "-p", "use_sim_time:=true")
    processes.start(domain, "controller_node", "--params-file", RECORD, "-p", "use_sim_time:=true")
    if not recorder_first:
        time.sleep(2.0)  # the loop is up and must wait
        recorder()
    probe = ClockProbe(int(domain["ROS_DOMAIN_ID"]))
    try:
        probe.wait(lambda: probe.t_ns >= SIM_S * 1e9, lambda: "the loop running 1 s of sim time\n"
                   + "\n".join(processes.output(n) for n in ("plant_node", "recorder_node")))
    finally:
        probe.close()
    codes = {name: processes.stop_one(name) for name in ("plant_node", "reference_node", "controller_node")}
    codes["recorder_node"] = processes.stop_one("recorder_node")
    assert codes == dict.fromkeys(codes, 0), codes  # the recorder's 0: nothing lost


def assert_complete(bag) -> int:
    states, commands, points = read_back(bag)
    ticks = np.unique(np.array(states)) // MS
    assert ticks[0] == 0, f"the bag starts at t = {ticks[0]} ms"
    assert np.array_equal(ticks, np.arange(len(ticks))) and len(ticks) >= SIM_S * 1000, "states missing"
    assert commands[-1] == (0.0, 0.0)  # the stopped controller's zero torque (SIGINT)
    answers = len(commands) - 1
    assert answers in (len(ticks) - 1, len(ticks)), (answers, len(ticks))  # one per state (the last: maybe)
    assert not [t for t in ticks if t * MS not in points], "states without a reference sample"
    docs = coverage.from_json(reader.BagReader(bag).custom_data["coverage"])
    assert all(d["lost"] == 0 and d["received"] == d["written"] for d in docs.values()), docs
    assert docs["/joint_states"]["first_ns"] == 0 and docs["/joint_states"]["gaps"] == 0
    assert BagRun(bag).completeness().complete
    return len(ticks)


def test_five_starts_in_a_row_give_five_complete_bags(domain, processes, tmp_path, capsys):
    counts = []
    for i in range(5):
        bag = tmp_path / f"start_{i}"
        one_start(domain, processes, bag)
        counts.append(assert_complete(bag))
    with capsys.disabled():
        print(f"\n  5 recorded multi-process starts, complete from t = 0: {counts} states")


def test_a_loop_started_before_the_recorder_waits_for_it(domain, processes, tmp_path):
    bag = tmp_path / "late_recorder"
    one_start(domain, processes, bag, recorder_first=False)
    assert_complete(bag)
    assert "waiting for recorder_node on /joint_states, /clock (wait_for_node)" in processes.output("plant_node")
