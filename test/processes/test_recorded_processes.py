"""The README's multi-process recipe with recording, the way a user runs it: recorder_node as
its own process, then plant, reference and controller as three more (case b, with
config/record.yaml), stopped with SIGINT; every bag read back with rosbags (a reader we did
not write).  Each bag must hold the run from t = 0: every state, one command per state, a
reference sample for every state, nothing lost.

* five short starts in a row on one domain (start-up and shutdown, each time);
* a user's length of run beside a busy core (a process spinning on CPU 0): 60 s of simulated
  time in lockstep (the recorder holds the loop back, never loses), and 60 s in real time
  with config/realtime.yaml and the real-time priority it sets; 20 s without it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Sequence

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock

from afc_ros.bag import coverage, reader
from afc_ros.nodes import qos
from afc_ros.protocol.plant import PlantCounters
from afc_ros.protocol.status import BackPressure, label
from afc_ros.results.analysis import BagRun

from support import CONFIG, PROGRESS_TIMEOUT, RosProbe, bag_diagnostics, max_error_after

STORE = get_typestore(Stores.ROS2_JAZZY)
RECORD = str(CONFIG / "record.yaml")
REALTIME = str(CONFIG / "realtime.yaml")
SIM_S = 1.0  # simulated seconds per short start
LONG_S = 60.0  # simulated seconds of a user's run: one such recipe per mode
VARIANT_S = 20.0  # a variant of a recipe (another priority): as long as what it shows needs
MS = 1_000_000
HELD = label(PlantCounters, "held")  # the plant's /diagnostics key of held commands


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


def one_start(domain, processes, bag, recorder_first: bool = True, sim_s: float = SIM_S,
              files: Sequence[str] = (), recorder_args: Sequence[str] = (), loop_args: Sequence[str] = ()) -> None:
    """The recipe: the recorder, then the three loop nodes with the scenario, ``files`` and
    config/record.yaml (and ``loop_args``), until /clock passed ``sim_s``; then SIGINT to each,
    the recorder last."""
    def recorder():
        processes.start(domain, "recorder_node", "-p", f"output:={bag}", "-p", "use_sim_time:=true", *recorder_args,
                        scenario=None)

    params = [a for f in (*files, RECORD) for a in ("--params-file", f)] + list(loop_args)
    if recorder_first:
        recorder()
        time.sleep(2.0)  # as in the recipe: the recorder first, the loop a moment later
    processes.start(domain, "plant_node", *params)
    processes.start(domain, "reference_node", *params, "-p", "use_sim_time:=true")
    processes.start(domain, "controller_node", *params, "-p", "use_sim_time:=true")
    if not recorder_first:  # the loop is up and waits (a slow machine takes seconds to start three processes)
        deadline = time.monotonic() + PROGRESS_TIMEOUT
        while "waiting for recorder_node" not in processes.output("plant_node"):
            assert time.monotonic() < deadline, "plant_node never said it waits for the recorder:\n" + \
                processes.output("plant_node")[-2000:]
            time.sleep(0.1)
        recorder()
    probe = ClockProbe(int(domain["ROS_DOMAIN_ID"]))
    try:
        # progress, not a window: /clock must keep moving (a stalled loop fails after PROGRESS_TIMEOUT)
        mark = [probe.t_ns, time.monotonic()]

        def progressed() -> bool:
            if probe.t_ns != mark[0]:
                mark[:] = [probe.t_ns, time.monotonic()]
            if time.monotonic() - mark[1] > 30.0:
                pytest.fail(f"the loop stopped at t = {probe.t_ns / 1e9:.3f} s\n"
                            + "\n".join(processes.output(n)[-3000:] for n in ("plant_node", "recorder_node")))
            return probe.t_ns >= sim_s * 1e9

        probe.wait(progressed, lambda: f"the loop running {sim_s:g} s of sim time\n"
                   + "\n".join(processes.output(n) for n in ("plant_node", "recorder_node")),
                   timeout=max(60.0, 20.0 * sim_s))
    finally:
        probe.close()
    codes = {name: processes.stop_one(name) for name in ("plant_node", "reference_node", "controller_node")}
    codes["recorder_node"] = processes.stop_one("recorder_node")
    assert codes == dict.fromkeys(codes, 0), codes  # the recorder's 0: nothing lost


def assert_complete(bag, sim_s: float = SIM_S, lockstep: bool = True, answered: float = 0.9) -> int:
    """Every state from t = 0, one command per state (lockstep; real time: at most one, and at
    least the fraction ``answered``: the controller skips a state a newer one overtook), a
    reference sample for each, nothing lost."""
    states, commands, points = read_back(bag)
    ticks = np.unique(np.array(states)) // MS
    assert ticks[0] == 0, f"the bag starts at t = {ticks[0]} ms"
    assert np.array_equal(ticks, np.arange(len(ticks))) and len(ticks) >= sim_s * 1000, "states missing"
    assert commands[-1] == (0.0, 0.0)  # the stopped controller's zero torque (SIGINT)
    answers = len(commands) - 1
    if lockstep:
        assert answers in (len(ticks) - 1, len(ticks)), (answers, len(ticks))  # one per state (the last: maybe)
    else:  # the plant holds the previous command for a state the controller skipped
        assert answered * len(ticks) <= answers <= len(ticks) + 1, (answers, len(ticks))
    assert not [t for t in ticks if t * MS not in points], "states without a reference sample"
    docs = coverage.from_json(reader.BagReader(bag).custom_data["coverage"])
    assert all(d["lost"] == 0 and d["received"] == d["written"] for d in docs.values()), docs
    assert docs["/joint_states"]["first_ns"] == 0 and docs["/joint_states"]["gaps"] == 0
    assert BagRun(bag).completeness().complete
    # each loop node's last report is its final one (run_node reports at the stop), so the
    # bag's counters are the run's: the plant stepped once per state after the first
    steps = int(bag_diagnostics(bag)["/plant_node"]["steps"])
    assert len(ticks) - 2 <= steps <= len(ticks), (steps, len(ticks))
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


@pytest.fixture
def busy_core():
    """A process spinning on one of this process's CPUs for the test (the shared machine a
    user runs on); it must still spin at the end, or the test ran without its load."""
    cpu = min(os.sched_getaffinity(0))
    hog = subprocess.Popen(["taskset", "-c", str(cpu), sys.executable, "-c", "while True:\n    pass\n"])
    yield
    alive = hog.poll() is None
    hog.kill()
    hog.wait(timeout=10)
    assert alive, f"the busy process on CPU {cpu} ended early (exit {hog.returncode})"


def test_sixty_seconds_of_lockstep_beside_a_busy_core_lose_nothing(domain, processes, tmp_path, busy_core, capsys):
    """The recorder, slower than the loop could run, holds it back (AckWindow) instead of losing."""
    bag = tmp_path / "lockstep_60"
    start = time.monotonic()
    one_start(domain, processes, bag, sim_s=LONG_S)
    wall = time.monotonic() - start
    n = assert_complete(bag, LONG_S)
    plant = bag_diagnostics(bag)["/plant_node"]
    with capsys.disabled():
        print(f"\n  lockstep, recorded, 4 processes beside a busy core: {n} states complete in {wall:.0f} s wall "
              f"(with start-up); the recorder held the plant {plant[label(BackPressure, 'holds')]} times, "
              f"{float(plant[label(BackPressure, 'held_s')]):.2f} s in all")


def test_a_frozen_recorder_holds_the_lockstep_loop_and_loses_nothing(domain, processes, tmp_path):
    """The back-pressure itself: a recorder stopped (SIGSTOP) for 3 s acknowledges nothing, so
    the loop stops within a window (ACK_EVERY ticks, plus what is in flight) instead of running
    on and overwriting what the recorder lacks; continued, the run is recorded whole."""
    bag = tmp_path / "frozen_recorder"
    params = ["--params-file", RECORD]
    processes.start(domain, "recorder_node", "-p", f"output:={bag}", "-p", "use_sim_time:=true", scenario=None)
    time.sleep(2.0)
    processes.start(domain, "plant_node", *params)
    processes.start(domain, "reference_node", *params, "-p", "use_sim_time:=true")
    processes.start(domain, "controller_node", *params, "-p", "use_sim_time:=true")
    probe = ClockProbe(int(domain["ROS_DOMAIN_ID"]))
    recorder = processes.procs["recorder_node"]
    try:
        probe.wait(lambda: probe.t_ns >= 1e9, "the loop running 1 s of sim time")
        recorder.send_signal(signal.SIGSTOP)
        frozen_at = probe.t_ns
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            probe.executor.spin_once(timeout_sec=0.05)
        advance = (probe.t_ns - frozen_at) / 1e9
        recorder.send_signal(signal.SIGCONT)
        names = ("plant_node", "controller_node", "reference_node", "recorder_node")
        logs = lambda: "\n".join(f"--- {n}\n" + processes.output(n)[-2000:] for n in names)  # noqa: E731
        probe.wait(lambda: probe.t_ns >= frozen_at + 2e9,
                   lambda: f"the loop going on after the recorder continued (at t = {probe.t_ns / 1e9:.3f} s)\n"
                   + logs())
        # the nodes report at 1 Hz (wall): let each report the hold it counted before the stop
        end = time.monotonic() + 2.5
        while time.monotonic() < end:
            probe.executor.spin_once(timeout_sec=0.05)
    finally:
        probe.close()
    # at most one window of ticks and what was in flight: the loop stopped, it did not run 3 s on
    assert advance <= 2 * qos.ACK_EVERY * 1e-3, f"the loop ran {advance:.3f} s of sim time on a frozen recorder"
    for name in ("plant_node", "reference_node", "controller_node", "recorder_node"):
        assert processes.stop_one(name) == 0, processes.output(name)[-2000:]
    assert_complete(bag, (frozen_at + 2e9) / 1e9)
    # whichever node reached its window first held the loop (the reference node's comes every 5
    # messages); the others waited for it
    diagnostics, loop = bag_diagnostics(bag), ("/plant_node", "/controller_node", "/reference_node")
    held = sum(float(diagnostics[n][label(BackPressure, "held_s")]) for n in loop)
    assert held >= 2.0, {n: diagnostics[n] for n in loop}


@pytest.mark.parametrize("priority, sim_s", [(50, LONG_S), (0, VARIANT_S)], ids=["priority", "no_priority"])
def test_real_time_beside_a_busy_core_loses_nothing(domain, processes, tmp_path, busy_core, capsys, priority, sim_s):
    """config/realtime.yaml (thread_priority 50 for the loop, 45 for its reference, 40 for the
    recorder) for a user's 60 s, and the same with the loop and its reference at normal
    scheduling for 20 s (a variant: what it shows, a starved loop and a complete bag, shows in
    20 s): the bag is complete either way; with the priority the arm tracks.  (The recorder
    keeps its 40 in both: what is compared is the loop.)"""
    bag = tmp_path / f"realtime_{sim_s:g}_{priority}"
    off = [] if priority else ["-p", "thread_priority:=0"]  # after the files: over them
    one_start(domain, processes, bag, sim_s=sim_s, files=[REALTIME], loop_args=off,
              recorder_args=["--params-file", REALTIME])
    granted = []
    for name in ("plant_node", "controller_node", "reference_node"):
        log = processes.output(name)
        if priority:  # on, or refused by this machine with the warning saying how to allow it
            assert "process scheduling: SCHED_FIFO priority" in log or "SCHED_FIFO refused" in log, log[-2000:]
            granted.append("SCHED_FIFO refused" not in log)
        else:
            assert "SCHED_FIFO" not in log, log[-2000:]
    realtime = bool(priority) and all(granted)
    # with priority nearly every state is answered; without it, beside a busy core, what the
    # loop keeps is reported (the bag is complete either way)
    n = assert_complete(bag, sim_s, lockstep=False, answered=0.9 if realtime else 0.0)
    answers = len(read_back(bag)[1]) - 1
    analysis = BagRun(bag).analysis()
    e = np.abs(analysis.result.qd - analysis.result.q)[analysis.result.t >= 2.0]
    diagnostics = bag_diagnostics(bag)
    if realtime:  # it tracks (the bench holds the 0.02 rad target; a loaded slow machine keeps 0.1)
        assert not analysis.result.diverged, analysis.result.message
        assert e.max() < 0.1, e.max()
    # without priority a busy core may starve the loop: then the trip (config/realtime.yaml) lets the
    # arm go, which the bag shows; the record stays complete (above) and the figures are reported
    plant = diagnostics["/plant_node"]
    held = int(plant[HELD]) / max(int(plant["steps"]), 1)
    worst = max_error_after(analysis.result, 2.0)  # a run that tripped before 2 s ends there
    with capsys.disabled():
        print(f"\n  real time, recorded, 4 processes beside a busy core, thread_priority {priority}: {n} states "
              f"complete; {answers} answered ({100 * answers / n:.1f} %); "
              f"held {100 * held:.1f} % of the plant's steps; "
              f"max |e| after 2 s {worst}; trips {diagnostics['/controller_node']['trips']}")
