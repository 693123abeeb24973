"""Analysis never reports a partial run as a whole one.

A complete bag from the run tool (real nodes, real DDS, 1.5 s of case b), then copies of it
with part of the run taken out, as a recorder that joined late, missed a stretch or lost
reference messages would leave them: ``python -m afc_ros.analyze`` refuses each with one
line saying what is missing (exit status 1), and with ``--allow-partial`` computes the
metrics of the part that is there, labelled with its span.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Callable, Optional

import pytest

from afc_ros.bag import coverage, reader
from afc_ros.bag.writer import BagWriter
from afc_ros.nodes.pipeline import run_pipeline
from afc_ros.results.analysis import BagRun, RunFacts

from support import REPO

S = 1_000_000_000


@pytest.fixture(scope="module")
def full_bag(paper, tmp_path_factory) -> Path:
    bag = tmp_path_factory.mktemp("partial") / "full"
    run_pipeline(paper["b"], 1.5, bag)
    return bag


def copy_bag(source: Path, target: Path, drop: Callable[[str, bytes], bool],
             custom: Optional[dict] = None) -> Path:
    """``source`` without the messages ``drop(topic, data)`` selects (custom data replaced by ``custom``)."""
    with reader.BagReader(source) as recorded, BagWriter(
            target, custom_data=custom if custom is not None else recorded.custom_data) as writer:
        topics = {name: writer.add_topic(name, t.type, t.offered_qos_profiles) for name, t in recorded.topics.items()}
        for m in recorded.messages():
            if not drop(m.topic, m.data):
                writer.write(topics[m.topic], m.data, m.log_time_ns, m.publish_time_ns)
    return target


def stamp_in(topic: str, lo: float, hi: float) -> Callable[[str, bytes], bool]:
    return lambda name, data: name == topic and lo * S <= coverage.cdr_stamp_ns(data) < hi * S


def analyze(bag: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "afc_ros.analyze", str(bag), "--out", str(out), *extra],
                          cwd=REPO, capture_output=True, text=True, timeout=300)


def bag_info(bag: Path) -> str:
    done = subprocess.run([sys.executable, "-m", "afc_ros.bag", "info", str(bag)], cwd=REPO, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_a_complete_bag_is_analysed_whole(full_bag, tmp_path):
    checked = BagRun(full_bag).completeness()
    assert checked.complete and (checked.first_s, checked.last_s) == (0.0, 1.5)
    done = analyze(full_bag, tmp_path / "whole")
    assert done.returncode == 0, done.stderr
    doc = json.loads((tmp_path / "whole" / "metrics.json").read_text())
    assert doc["partial"] == [] and doc["span_s"] == [0.0, 1.5] and doc["samples"] == 1500
    assert "PARTIAL" not in done.stdout
    info = bag_info(full_bag)
    assert "Coverage:          /joint_states " in info, info
    assert "0.000-1.500 s (stamps), every 1 ms, 0 gaps" in info and "LOST" not in info


@pytest.mark.parametrize("case, drop, expected", [
    ("late start", stamp_in("/joint_states", 0.0, 0.257),
     "the record starts at t = 0.257 s: the first 257 states are missing"),
    ("gap", stamp_in("/joint_states", 0.5, 0.6), "100 states missing in 1 gaps (0.500-0.599 s)"),
    ("no reference", stamp_in("/reference", 0.3, 0.4), "states without a reference sample (the first at t = 0.3"),
    ("missing end", stamp_in("/joint_states", 1.2, 2.0),
     "the record ends at t = 1.199 s, before the end of the 1.5 s run"),
])
def test_a_partial_bag_is_refused_in_one_line_unless_asked_for_the_part_there(full_bag, tmp_path, case, drop,
                                                                              expected):
    bag = copy_bag(full_bag, tmp_path / "cut", drop)
    refused = analyze(bag, tmp_path / "refused")
    assert refused.returncode == 1
    assert refused.stderr.count("\n") == 1 and expected in refused.stderr, refused.stderr
    assert "--allow-partial" in refused.stderr and not (tmp_path / "refused" / "metrics.json").exists()

    allowed = analyze(bag, tmp_path / "allowed", "--allow-partial")
    assert allowed.returncode == 0, allowed.stderr
    doc = json.loads((tmp_path / "allowed" / "metrics.json").read_text())
    assert any(expected in p for p in doc["partial"]), doc["partial"]
    assert doc["span_s"][0] == (0.257 if case == "late start" else 0.0)
    assert "PARTIAL record, metrics of" in allowed.stdout
    assert 0 < doc["samples"] < 1500  # the ticks that are there, not the whole run


def test_messages_the_recorder_lost_make_a_partial_record(full_bag, tmp_path):
    facts = reader.BagReader(full_bag).custom_data
    docs = coverage.from_json(facts["coverage"])
    docs["/reference"]["lost"] = 2  # as a recorder reports a publisher that overwrote unacknowledged samples
    bag = copy_bag(full_bag, tmp_path / "lost", lambda name, data: False, {**facts, "coverage": coverage.to_json(docs)})
    refused = analyze(bag, tmp_path / "out")
    assert refused.returncode == 1
    assert "2 messages lost on the way to the recorder or not written (/reference 2)" in refused.stderr
    assert next(line for line in bag_info(bag).splitlines() if "/reference " in line and "stamps" in line).endswith(
        "; LOST 2")


def test_without_a_wall_time_nothing_is_said_about_speed(full_bag, tmp_path):
    # recorded outside the run tool
    facts = {k: v for k, v in reader.BagReader(full_bag).custom_data.items() if k != "wall_time_s"}
    bag = copy_bag(full_bag, tmp_path / "untimed", lambda name, data: False, facts)
    done = analyze(bag, tmp_path / "out")
    assert done.returncode == 0, done.stderr
    summary = next(line for line in done.stdout.splitlines() if line.startswith("  afc:"))
    assert "wall" not in summary and "real time" not in summary and "nan" not in done.stdout, summary
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["wall_time_s"] is None


def test_the_run_facts_round_trip_and_malformed_ones_are_refused(full_bag, tmp_path):
    """The run tool's facts go through metadata.yaml as strings and come back typed; facts
    that are there but malformed are an error naming the bag, not a NaN in metrics.json."""
    facts = RunFacts.from_custom_data(reader.BagReader(full_bag).custom_data, full_bag)
    assert facts is not None and facts.joint_names == ("joint1", "joint2") and facts.mode == "lockstep"
    assert RunFacts.from_custom_data(facts.to_custom_data(), full_bag) == facts
    assert RunFacts.from_custom_data({"coverage": "{}"}, full_bag) is None  # not recorded by the run tool
    broken = {**reader.BagReader(full_bag).custom_data, "step_size": "1 ms"}
    bag = copy_bag(full_bag, tmp_path / "broken", lambda name, data: False, broken)
    refused = analyze(bag, tmp_path / "out")
    assert refused.returncode == 2
    assert "the run facts in metadata.yaml are incomplete or malformed" in refused.stderr
