"""Recording and replay with real nodes, real DDS, real processes and real files.

The recorder and replay executables are the colcon-built ones, resolved as ``ros2 run``
resolves them; bags are checked with rosbags (Ternaris), a reader we did not write.
"""

from __future__ import annotations

import os
import selectors
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from afc_ros.bag import reader
from afc_ros.configuration.files import load_scenario
from afc_ros.nodes.pipeline import run_pipeline

from support import PROGRESS_TIMEOUT, SCENARIOS, SCRIPTS

HELPER = SCRIPTS / "publish_numbered.py"
STORE = get_typestore(Stores.ROS2_JAZZY)
NUMBERED = ("/joint_states", "/effort_controller/commands", "/clock")


def numbers(bag: Path) -> dict:
    """Per topic, the number each recorded message carries, in recorded order; and the times."""
    out = {t: [] for t in NUMBERED}
    times = {t: [] for t in NUMBERED}
    with AnyReader([bag], default_typestore=STORE) as r:
        for conn, t, raw in r.messages():
            msg = r.deserialize(raw, conn.msgtype)
            value = {"/joint_states": lambda m: m.position[0], "/effort_controller/commands": lambda m: m.data[0],
                     "/clock": lambda m: (m.clock.sec * 10**9 + m.clock.nanosec) // 1_000_000}[conn.topic](msg)
            out[conn.topic].append(int(value))
            times[conn.topic].append(t)
    return out, times


def start_recorder(processes, env, bag: Path, *extra: str, name: str = "recorder_node"):
    topics = "[" + ", ".join(NUMBERED) + "]"
    return processes.start(env, name, "-p", f"output:={bag}", "-p", f"topics:={topics}", *extra,
                           scenario=None, executable="recorder_node")


def publish(env, n: int, rate: float = 1000.0, wait: bool = True, depth: int = 0,
            subscribers: int = 1) -> subprocess.Popen:
    extra = [str(depth), str(subscribers)]
    p = subprocess.Popen([sys.executable, str(HELPER), str(n), str(rate), *extra], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    if wait:
        out, _ = p.communicate(timeout=120)
        assert p.returncode == 0, out
    return p


def wait_for_line(p: subprocess.Popen, text: str, timeout: float = PROGRESS_TIMEOUT) -> None:
    """Wait for the helper to print the line ``text`` (``publishing``: its subscribers are matched,
    the numbers go out; ``sent K``: K ticks published).  Reads the pipe's bytes itself, one at a
    time from the raw descriptor, so that no line waits unseen in a Python buffer and
    ``communicate`` later gets the rest."""
    deadline = time.monotonic() + timeout
    fd, line = p.stdout.fileno(), b""
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while time.monotonic() < deadline:
            if not sel.select(timeout=max(0.0, deadline - time.monotonic())):
                continue
            byte = os.read(fd, 1)
            if not byte:  # the helper ended without printing it
                break
            if byte != b"\n":
                line += byte
            elif line.decode().strip() == text:
                return
            else:
                line = b""
    pytest.fail(f"the publisher did not print {text!r} within {timeout:g} s (exit status {p.poll()})")


def wait_for_output(processes, name: str, text: str, timeout: float = PROGRESS_TIMEOUT) -> None:
    """Wait until the log of process ``name`` says ``text``."""
    deadline = time.monotonic() + timeout
    while text not in processes.output(name):
        if time.monotonic() > deadline or processes.procs[name].poll() is not None:
            pytest.fail(f"{name} did not log {text!r} within {timeout:g} s:\n{processes.output(name)}")
        time.sleep(0.05)


def survivors(bag: Path, scratch: Path) -> dict:
    """Messages per topic a recorder killed now would leave in ``bag``: what it has written to the
    file so far (a copy, recovered; the file only grows, so this is a lower bound)."""
    if scratch.exists():
        shutil.rmtree(scratch)
    try:
        shutil.copytree(bag, scratch)
        return reader.recover(scratch).topics
    except (OSError, reader.BagError, ValueError):  # not created yet, or no complete record yet
        return {}


def test_recorder_loses_nothing_at_1khz_for_10_s(domain, processes, tmp_path, capsys):
    """10 000 messages on each of three topics at 1 kHz from another process: all in the bag, in order.
    The publishers keep 2 s of history: on a loaded machine the recorder may be starved for a
    tenth of a second, and what a shorter history overwrites then is lost upstream (counted and
    reported: test_messages_lost_upstream...), not by the recorder this test is about."""
    bag = tmp_path / "numbered"
    start_recorder(processes, domain, bag)
    n = 10_000
    publish(domain, n, depth=2000)
    assert processes.stop_one("recorder_node", signal.SIGINT) == 0  # Ctrl-C: a clean, finalised bag
    got, times = numbers(bag)
    for topic in NUMBERED:
        assert got[topic] == list(range(n)), f"{topic}: {len(got[topic])} of {n}"
    log = processes.output("recorder_node")
    for topic in NUMBERED:
        assert f"{topic}" in log and f"received    {n}  written    {n}" in log, log
    with open(reader.mcap_file(bag), "rb") as f:
        msgs = [m for _, _, m in make_reader(f).iter_messages(topics=["/joint_states"])]
    early = sum(m.publish_time < m.log_time for m in msgs)
    assert early > 0.99 * n  # publish_time is the DDS source timestamp, before the receive time
    with capsys.disabled():
        span = (times["/joint_states"][-1] - times["/joint_states"][0]) / 1e9
        print(f"\n  recorder: {3 * n} of {3 * n} messages at 1 kHz per topic over {span:.1f} s")


def test_messages_lost_upstream_are_counted_and_reported(domain, processes, tmp_path):
    """A recorder frozen (SIGSTOP) for 1500 ticks of publishers that keep a history of one: DDS
    drops what they overwrite, and the recorder must say how many, per topic, not just go on."""
    bag = tmp_path / "frozen"
    recorder = start_recorder(processes, domain, bag)
    publisher = publish(domain, 3000, wait=False, depth=1)
    wait_for_line(publisher, "publishing")  # matched: 3000 per topic at 1 kHz from now on
    wait_for_line(publisher, "sent 500")  # recording
    recorder.send_signal(signal.SIGSTOP)
    # frozen while 1500 ticks (4500 messages) go out: more than the transports buffer for a
    # stopped reader, however fast or starved the publisher is (a fresh-clone CI run froze the
    # recorder for 1 s of wall time, and the publisher, starved too, sent what the buffers held)
    wait_for_line(publisher, "sent 2000")
    recorder.send_signal(signal.SIGCONT)
    out, _ = publisher.communicate(timeout=60)
    assert publisher.returncode == 0, out
    assert processes.stop_one("recorder_node") == 1  # finalised, but the exit status says data was lost
    got, _ = numbers(bag)
    log = processes.output("recorder_node")
    for topic in NUMBERED:
        seq = got[topic]
        assert seq == sorted(set(seq)) and len(seq) < 3000  # in order, no duplicates, some missing
        line = next(line for line in log.splitlines() if line.strip().startswith(topic + " "))
        lost = int(line.split("LOST")[1].split()[0])
        assert len(seq) + lost == 3000, line  # every missing message is accounted for
        # said as it happened, by whichever saw it first (one error a second per topic): DDS's
        # loss event, or the gap in the publisher's sequence numbers
        assert any(f"{topic}: " in said and ("lost before reaching the recorder" in said
                                             or "missing from its publisher's sequence" in said)
                   for said in log.splitlines() if "[ERROR]" in said), log


def test_sigterm_finalises_and_sigkill_leaves_a_recoverable_bag(domain, processes, tmp_path):
    env = domain
    clean, killed = tmp_path / "terminated", tmp_path / "killed"
    start_recorder(processes, env, clean, name="terminated")
    start_recorder(processes, env, killed, "-p", "flush_interval:=0.5", name="killed")
    # both recorders from the first message; 2 s of history, so that the surviving recorder,
    # starved of CPU when the other is killed on a loaded machine, still loses nothing
    publisher = publish(env, 4000, wait=False, subscribers=2, depth=2000)
    # killed once its file holds 1000 messages per topic (1 s at 1 kHz; the publisher normally
    # still running): waiting for what is written, not for a time
    deadline = time.monotonic() + PROGRESS_TIMEOUT
    written = {}
    while min((written.get(t, 0) for t in NUMBERED)) < 1000:
        assert time.monotonic() < deadline, f"the killed recorder's file never held 1000 messages per topic: {written}"
        time.sleep(0.2)
        written = survivors(killed, tmp_path / "scratch")
    assert processes.stop_one("killed", signal.SIGKILL) == -signal.SIGKILL
    out, _ = publisher.communicate(timeout=60)
    assert publisher.returncode == 0, out
    assert processes.stop_one("terminated", signal.SIGTERM) == 0
    got, _ = numbers(clean)
    assert all(got[t] == list(range(4000)) for t in NUMBERED)  # SIGTERM: complete and finalised

    assert not (killed / "metadata.yaml").exists()
    with pytest.raises(reader.BagError):
        reader.BagReader(killed)
    p = subprocess.run([sys.executable, "-m", "afc_ros.bag", "recover", str(killed)], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0 and "recovered" in p.stdout, p.stdout + p.stderr
    got, _ = numbers(killed)
    for topic in NUMBERED:
        k = len(got[topic])
        assert got[topic] == list(range(k)), topic  # a gap-free prefix: nothing lost before the last chunk
        assert k >= 1000, f"{topic}: only {k} messages survived (flush_interval 0.5 s)"


def test_replay_reproduces_a_recorded_run_message_for_message(domain, processes, tmp_path, paper):
    """Record a lockstep run, replay it with replay_node, record the replay, compare."""
    original = tmp_path / "original"
    result = run_pipeline(paper["a"], 1.0, original).result
    assert not result.diverged
    topics = ["/joint_states", "/reference", "/effort_controller/commands", "/controller_node/state", "/clock"]
    listed = "[" + ", ".join(topics) + "]"
    replayed = tmp_path / "replayed"
    processes.start(domain, "recorder_node", "-p", f"output:={replayed}", "-p", f"topics:={listed}", scenario=None)
    wait_for_output(processes, "recorder_node", "recording")  # subscribed; the replay waits for the match
    play = processes.start(domain, "replay_node", "-p", "rate:=1.0", "-p", "wait_for_subscribers:=1",
                           "-p", "delay:=0.2", "-p", f"topics:={listed}",
                           scenario=None, argv=[str(original)])
    assert play.wait(timeout=2 * PROGRESS_TIMEOUT) == 0, processes.output("replay_node")  # exits at the end of the bag
    assert processes.stop_one("recorder_node") == 0
    recorded = {t: [] for t in topics}
    played = {t: [] for t in topics}
    times = []
    for m in reader.BagReader(original).messages(topics):
        recorded[m.topic].append(m.data)
    for m in reader.BagReader(replayed).messages(topics):
        played[m.topic].append(m.data)
        if m.topic == "/joint_states":
            times.append(m.log_time_ns)
    for topic in topics:
        assert len(played[topic]) == len(recorded[topic]) > 0, topic
        assert played[topic] == recorded[topic], topic  # byte for byte, in order
    span = (times[-1] - times[0]) / 1e9  # the bag spans 1 s of sim time; played at rate 1: not faster
    assert span > 0.8, span


def test_replay_clock_offset_rate_filter_and_loop(tmp_path):
    """In one process: clock:=true publishes /clock from the recorded times (and replaces the
    recorded /clock), start_offset skips the beginning, topics filters, loop jumps back.

    The bag's plant publishes /clock every step (clock_publish_rate 1000 Hz, not the default
    100 Hz): a recorded /clock played as well would outnumber the replay's 200 Hz one tenfold."""
    import rclpy
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from afc_ros.nodes.upstream import events_executor
    from afc_ros.nodes.replay_node import ReplayNode

    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    keep_all = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    bag = tmp_path / "original"
    text = (SCENARIOS / "paper_a.yaml").read_text().replace(
        "plant_node:\n  ros__parameters:\n", "plant_node:\n  ros__parameters:\n    clock_publish_rate: 1000.0\n")
    scenario = tmp_path / "clock_every_step.yaml"
    scenario.write_text(text)
    run_pipeline(load_scenario(scenario), 1.0, bag)
    recorded_clocks = sum(1 for _ in reader.BagReader(bag).messages(["/clock"]))
    assert recorded_clocks >= 1000, recorded_clocks  # one per step
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    listener = rclpy.create_node("listener", context=ctx)
    clocks, stamps, other = [], [], []
    listener.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                 keep_all)
    listener.create_subscription(JointState, "/joint_states",
                                 lambda m: stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec), keep_all)
    listener.create_subscription(Float64MultiArray, "/effort_controller/commands", other.append, keep_all)
    started = time.monotonic()  # the playback thread starts with the node: no /clock before this
    replay = ReplayNode(bag, context=ctx, parameter_overrides=[
        Parameter("clock", value=True), Parameter("clock_rate", value=200.0), Parameter("rate", value=2.0),
        Parameter("start_offset", value=0.5), Parameter("topics", value=["/joint_*", "/clock"]),
        Parameter("loop", value=True), Parameter("wait_for_subscribers", value=1)])
    executor = events_executor(context=ctx)
    executor.add_node(listener)
    executor.add_node(replay)
    try:
        deadline = time.monotonic() + PROGRESS_TIMEOUT
        while replay.loops < 2 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        wall = time.monotonic() - started
    finally:
        executor.shutdown()
        replay.destroy_node()
        listener.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert replay.loops >= 2, f"the replay did not loop twice within {PROGRESS_TIMEOUT:g} s: {replay.loops} loops"
    assert stamps and min(stamps) >= 500_000_000  # the first half second skipped
    jumps = [i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1]]
    assert len(jumps) >= 1 and stamps[jumps[0]] == 500_000_000  # the loop starts over at the offset
    first_pass = stamps[:jumps[0]]
    assert first_pass == list(range(500_000_000, 500_000_000 + 1_000_000 * len(first_pass), 1_000_000))
    assert len(first_pass) >= 500  # every state from 0.5 s to the end
    assert not other  # filtered out
    # /clock comes from the replay only (the recorded 1 kHz /clock is not played): each pass is
    # 0.5 s of bag at rate 2, at least 0.25 s of wall time, about 50 clocks at 200 Hz (500 more
    # if the recorded ones were played); the replay publishes at most clock_rate (twice that
    # after falling behind) over the wall time it ran, however long a slow machine makes it
    clock_jumps = [i for i in range(1, len(clocks)) if clocks[i] < clocks[i - 1]]
    assert 1 <= len(clock_jumps) <= replay.loops + 1  # monotonic within a pass, one jump back per loop
    assert clock_jumps[0] >= 10, clock_jumps[0]  # the first pass had its /clock
    assert len(clocks) <= 2 * 200.0 * wall + 10, (len(clocks), wall)
    assert all(500_000_000 <= c <= 1_001_000_000 for c in clocks)


def test_a_best_effort_clock_is_recorded_with_its_qos(domain, processes, tmp_path):
    """/clock as simulators and ``ros2 bag play`` publish it (best effort, rclpy's ClockQoS)
    after the recorder subscribed the package's reliable /clock: the recorder adapts to the
    publisher it finds, records its messages, and metadata.yaml says what was offered."""
    import yaml
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from support import RosProbe

    bag = tmp_path / "best_effort_clock"
    processes.start(domain, "recorder_node", "-p", f"output:={bag}", "-p", "topics:=[/clock]", scenario=None)
    probe = RosProbe(int(domain["ROS_DOMAIN_ID"]), "simulator")
    try:
        pub = probe.node.create_publisher(Clock, "/clock",
                                          QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
        probe.wait(lambda: pub.get_subscription_count() >= 1,
                   lambda: "the recorder matching a best-effort /clock\n" + processes.output("recorder_node"))
        for k in range(1, 201):
            msg = Clock()
            msg.clock.nanosec = k * 1_000_000
            pub.publish(msg)
            time.sleep(0.002)  # a pace, so that best effort has no reason to drop
        time.sleep(0.5)
    finally:
        probe.close()
    assert processes.stop_one("recorder_node") == 0
    assert "/clock: its publishers offer best_effort/volatile: recording with that" in processes.output("recorder_node")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    (clock,) = meta["topics_with_message_count"]
    assert clock["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "best_effort"
    assert 190 <= clock["message_count"] <= 200  # best effort on one host: all, or nearly


def test_a_gap_in_the_publishers_sequence_is_counted_as_lost_even_without_a_loss_event():
    """With both cores saturated a recorder once received 5-6 of 10 000 messages per topic and
    DDS reported no loss: the publisher's sequence numbers (MessageInfo) say what never came."""
    from afc_ros.nodes.recorder_node import TopicCounts

    c = TopicCounts()
    c.follow(True)  # reliable, one publisher matched
    skipped = [c.sequence(s) for s in (7, 8, 9, 12, 13, 20)]  # a late match at 7 is no loss
    assert skipped == [0, 0, 0, 2, 0, 6] and c.missing == 8
    c.lost = 5  # DDS's event counted some of them: the larger count stands, nothing twice
    assert c.missing == 8
    assert c.sequence(1) == 0 and c.sequence(2) == 0 and c.gaps == 8  # a restarted publisher starts over
    c.follow(False)  # two publishers interleave their numbers (or best effort): not followed
    assert c.sequence(50) == 0 and c.sequence(3) == 0 and c.gaps == 8
    c.follow(True)  # one again: its next number is where it starts, not a gap
    assert c.sequence(40) == 0 and c.sequence(42) == 1 and c.missing == 9
