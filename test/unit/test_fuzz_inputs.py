"""Fuzzing-style: batches of malformed scenario files and messages at the parsers.

Every malformed input must end as one clear refusal (ParameterError naming the file, or a
Rejected reason) or as a valid value; never a traceback of another kind, never a NaN.
Seeded, so a failure reproduces.
"""

from __future__ import annotations

import math
import random

import pytest
import yaml
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from afc_ros.configuration.files import load_scenario
from afc_ros.configuration.schema import SCHEMAS
from afc_ros.errors import ParameterError, Rejected
from afc_ros.protocol.messages import command_to_effort, joint_state_to_x, trajectory_to_sampled
from afc_ros.protocol.outgoing import ns_to_stamp

from support import SCENARIOS

NASTY = [None, 0, 1, -1, 3, 2**63, 1e308, -1e308, math.inf, -math.inf, math.nan, True, False, "", "x", "3.0",
         [], [1], [1.0], [1.0, 2.0, 3.0], ["a", "a"], {"k": 1}, [[1.0]], "joint1", 1e-320]


def mutations(rng: random.Random, base: dict, n: int):
    """``n`` copies of the scenario document, each broken in one or two places."""
    keys = [(node, key) for node, section in base.items() for key in section["ros__parameters"]]
    for _ in range(n):
        doc = yaml.safe_load(yaml.safe_dump(base))
        for _ in range(rng.choice((1, 2))):
            kind = rng.random()
            node, key = rng.choice(keys)
            section = doc.get(node)
            if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
                continue  # broken by the previous mutation already
            params = section["ros__parameters"]
            if kind < 0.6:
                params[key] = rng.choice(NASTY)  # wrong type or value
            elif kind < 0.75:
                params.pop(key, None)  # missing (the default applies: must still be valid)
            elif kind < 0.85:
                params[key + rng.choice(("_", "x", ".y"))] = 1.0  # unknown key
            elif kind < 0.95:
                doc[node] = rng.choice(NASTY)  # a broken section
            else:
                doc[rng.choice(("plant", "ros__parameters", "controller_node/extra"))] = {"ros__parameters": {}}
        yield doc


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_a", "paper_b", "paper_b_harsh"])
def test_malformed_scenario_files_fail_fast_with_one_clear_message(tmp_path, name):
    base = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
    rng = random.Random(name)
    refused = 0
    for i, doc in enumerate(mutations(rng, base, 150)):
        path = tmp_path / f"m{i}.yaml"
        path.write_text(yaml.safe_dump(doc))
        try:
            s = load_scenario(path)
        except ParameterError as exc:
            refused += 1
            text = str(exc)
            assert str(path) in text and "\n" not in text, text  # names the file, one line
            continue
        # accepted: every value respects its rule (a missing key took its default)
        for node, section in s.values.items():
            specs = {spec.name: spec for spec in SCHEMAS[node]}
            for key, value in section.items():
                if key in specs:
                    assert specs[key].check(value) == value
    assert refused > 100  # most mutations break a rule


def random_state(rng: random.Random) -> JointState:
    n = rng.choice((0, 1, 2, 2, 2, 3))
    names = rng.choice([["joint1", "joint2"], ["joint2", "joint1"], ["joint1"], ["a", "b"], ["joint1", "joint1"], []])
    msg = JointState(name=names[:n] if rng.random() < 0.3 else names)
    pick = lambda: rng.choice((0.1, -2.0, math.nan, math.inf, -math.inf, 1e308, 0.0))
    msg.position = [pick() for _ in range(rng.choice((0, 1, 2, 2, 3)))]
    msg.velocity = [pick() for _ in range(rng.choice((0, 1, 2, 2, 3)))]
    msg.header.stamp = ns_to_stamp(rng.randrange(0, 10**12))
    return msg


def accepted_count(n: int, parse, check) -> int:
    """Call ``parse()`` ``n`` times; a Rejected is a refusal, anything else must pass ``check``."""
    accepted = 0
    for _ in range(n):
        try:
            out = parse()
        except Rejected:
            continue
        accepted += 1
        check(out)
    return accepted


def test_random_joint_states_are_refused_or_finite():
    rng = random.Random(7)

    def check(parsed):
        _, x = parsed
        assert len(x) == 4 and all(math.isfinite(v) for v in x)

    assert 0 < accepted_count(5000, lambda: joint_state_to_x(random_state(rng), ["joint1", "joint2"]), check) < 5000


def test_random_commands_are_refused_or_finite():
    rng = random.Random(8)

    def parse():
        data = [rng.choice((1.0, -1e300, math.nan, math.inf, 0.0)) for _ in range(rng.choice((0, 1, 2, 2, 3)))]
        return command_to_effort(Float64MultiArray(data=data), 2)

    def check(u):
        assert len(u) == 2 and all(math.isfinite(v) for v in u)

    assert 0 < accepted_count(5000, parse, check) < 5000


def test_random_references_are_refused_or_finite():
    rng = random.Random(9)

    def parse():
        msg = JointTrajectory(joint_names=rng.choice([["joint1", "joint2"], ["joint2", "joint1"], ["joint1"],
                                                      ["x", "y"]]))
        msg.header.stamp = ns_to_stamp(rng.randrange(0, 10**12))
        for k in range(rng.choice((0, 1, 3))):
            v = lambda: [rng.choice((0.5, math.nan, -math.inf, 2.0)) for _ in range(rng.choice((0, 2, 2, 2, 3)))]
            p = JointTrajectoryPoint(positions=v(), velocities=v(), accelerations=v())
            p.time_from_start.nanosec = rng.choice((k, 0, 5)) * 1_000_000
            msg.points.append(p)
        return trajectory_to_sampled(msg, ["joint1", "joint2"])

    def check(traj):
        for t in traj.times_ns:
            s = traj.sample(t)
            assert all(math.isfinite(v) for v in (*s.q, *s.dq, *s.ddq))

    assert 0 < accepted_count(2000, parse, check) < 2000
