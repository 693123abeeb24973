"""Parameters of the real nodes: refusal to start on bad files, validated runtime changes."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest
import rclpy
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from afc_ros.errors import ParameterError
from afc_ros.nodes.controller_node import ControllerNode
from afc_ros.nodes.plant_node import PlantNode
from afc_ros.nodes.reference_node import ReferenceNode
from afc_ros.nodes.upstream import events_executor

from support import PROGRESS_TIMEOUT, REPO, SCENARIOS


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(SCENARIOS / "paper_b.yaml")])
    yield ctx
    rclpy.try_shutdown(context=ctx)


def bad_file(tmp_path, body: str):
    path = tmp_path / "bad.yaml"
    path.write_text(body)
    return path


@pytest.mark.parametrize("node_cls,body,match", [
    (PlantNode, "plant_node:\n  ros__parameters:\n    step_size: 1\n",
     r"step_size: must be a double in \(0, 0.1\], got 1"),
    (PlantNode, "plant_node:\n  ros__parameters:\n    substeps: 0\n", r"substeps: must be an integer in \[1, 1000\]"),
    (ControllerNode, "controller_node:\n  ros__parameters:\n    afc: {eps0: -0.1}\n",
     r"afc.eps0: must be a double in \(0, 10\]"),
    (ControllerNode, "controller_node:\n  ros__parameters:\n    lambda_gains: [30.0, 30.0, 30.0]\n",
     r"controller_node.lambda_gains: needs 2 entries \(or one for all\) for the 2 joint_names \(joint1, joint2\), "
     r"got 3"),
    (ControllerNode, "controller_node:\n  ros__parameters:\n    joint_names: [a, b, c]\n",
     r"controller_node.lambda_gains: needs 3 entries \(or one for all\) for the 3 joint_names \(a, b, c\), got 2"),
    (ControllerNode, "controller_node:\n  ros__parameters:\n    controller_type: lqr\n", r"one of afc, pd, ct"),
    (ReferenceNode, "reference_node:\n  ros__parameters:\n    horizon_points: 3\n",
     r"must cover at least two publish periods"),
    (ControllerNode, "controller_node:\n  ros__parameters:\n    contro_rate: 500.0\n",
     r"unknown parameter 'contro_rate' \(did you mean 'control_rate'\?\)"),
    (PlantNode, "/**:\n  ros__parameters:\n    joint_names: [a, a]\n",
     r"joint_names: must be a string_array all different"),
])
def test_bad_parameter_file_refuses_to_start(tmp_path, node_cls, body, match):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(bad_file(tmp_path, body))])
    try:
        with pytest.raises(ParameterError, match=match):
            node_cls(context=ctx)
    finally:
        rclpy.try_shutdown(context=ctx)


def test_executable_exits_with_one_clear_line(tmp_path):
    path = bad_file(tmp_path, "controller_node:\n  ros__parameters:\n    control_rate: 1000\n")
    p = subprocess.run([sys.executable, "-m", "afc_ros.nodes.controller_node",
                        "--ros-args", "--params-file", str(path)],
                       cwd=REPO, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "refusing to start: controller_node.control_rate: must be a double in [1, 10000], got 1000" in p.stderr
    assert "Traceback" not in p.stderr


def set_remote(ctx, executor, target: str, params) -> list:
    """Set parameters through the node's real /set_parameters service, from another node."""
    client_node = rclpy.create_node("param_client", context=ctx)
    executor.add_node(client_node)
    try:
        client = client_node.create_client(SetParameters, f"/{target}/set_parameters")
        deadline = time.monotonic() + PROGRESS_TIMEOUT
        while not client.service_is_ready() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        future = client.call_async(SetParameters.Request(parameters=[p.to_parameter_msg() for p in params]))
        while not future.done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert future.done(), "no answer from the parameter service"
        return future.result().results
    finally:
        executor.remove_node(client_node)
        client_node.destroy_node()


def test_runtime_changes_are_validated_and_applied(context):
    node = ControllerNode(context=context)
    executor = events_executor(context=context)
    executor.add_node(node)
    try:
        bad = set_remote(context, executor, "controller_node", [Parameter("afc.eta_f", value=-1.0)])
        assert not bad[0].successful and "afc.eta_f" in bad[0].reason
        assert node.law.params.eta_f == 0.5
        wrong_type = set_remote(context, executor, "controller_node", [Parameter("afc.eta_g", value=1)])
        assert not wrong_type[0].successful
        frozen = set_remote(context, executor, "controller_node", [Parameter("control_rate", value=500.0)])
        assert not frozen[0].successful and "read-only" in frozen[0].reason
        good = set_remote(context, executor, "controller_node", [Parameter("afc.eta_f", value=0.2)])
        assert good[0].successful
        assert node.law.params.eta_f == 0.2 and node.get_parameter("afc.eta_f").value == 0.2
        assert node.params.config.afc.eta_f == 0.2  # committed after rclpy stored it (post-set callback)
        trip = set_remote(context, executor, "controller_node", [Parameter("trip.max_error", value=0.7)])
        assert trip[0].successful and node.loop.config.trip_max_error == 0.7
    finally:
        executor.shutdown()
        node.destroy_node()


def test_descriptors_carry_description_range_and_read_only(context):
    node = PlantNode(context=context)
    try:
        d = node.describe_parameter("step_size")
        assert d.read_only and "Plant step" in d.description
        assert d.floating_point_range[0].to_value == pytest.approx(0.1)
        assert not node.describe_parameter("real_time_factor").read_only
        assert "one per joint" in node.describe_parameter("initial_positions").additional_constraints
    finally:
        node.destroy_node()


def test_wildcard_parameters_reach_only_the_nodes_that_declare_them(tmp_path):
    """`/**: {mode: realtime}` sets the plant's and the controller's mode; the reference node ignores it."""
    path = bad_file(tmp_path, "/**:\n  ros__parameters:\n    mode: realtime\n")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["--ros-args", "--params-file", str(path)])
    try:
        nodes = [PlantNode(context=ctx), ReferenceNode(context=ctx)]
        assert nodes[0].params.config.mode == "realtime"
        for node in nodes:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize("overrides,match", [
    ({"topics": ["joint_states", "/joint_states"]}, r"recorder_node.topics: /joint_states named twice"),
    ({"topics": ["no spaces allowed"]}, r"recorder_node.topics: not a valid topic name"),
    ({"storage.compression": "bz2"}, r"storage.compression: must be a string one of zstd, lz4, none"),
    ({"storage.chunk_size": 10}, r"storage.chunk_size: must be an integer in \[4096"),
    ({"output": "EXISTS"}, r"recorder_node.output: cannot create the bag: .*exists already"),
])
def test_recorder_refuses_bad_parameters_and_creates_nothing(tmp_path, overrides, match):
    from afc_ros.nodes.recorder_node import RecorderNode

    (tmp_path / "EXISTS").mkdir()
    values = {"output": str(tmp_path / "bag"), **overrides}
    if values["output"] == "EXISTS":
        values["output"] = str(tmp_path / "EXISTS")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(ParameterError, match=match):
            RecorderNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    finally:
        rclpy.try_shutdown(context=ctx)
    assert not (tmp_path / "bag").exists()  # a refused start leaves no half-made bag


def test_replay_refuses_a_missing_bag_and_unmatched_topics(tmp_path):
    from afc_ros.nodes.replay_node import ReplayNode

    p = subprocess.run([sys.executable, "-m", "afc_ros.nodes.replay_node", str(tmp_path / "nope")], cwd=REPO,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "no such bag" in p.stderr and "Traceback" not in p.stderr
    p = subprocess.run([sys.executable, "-m", "afc_ros.nodes.replay_node"], cwd=REPO, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2 and "usage: replay_node BAG" in p.stderr
    from afc_ros.bag.writer import BagWriter, qos_profile

    w = BagWriter(tmp_path / "tiny")
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", [qos_profile("reliable", "volatile")])
    bag = w.close()
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        with pytest.raises(ParameterError, match=r"replay_node.topics: \['/nothing\*'\] matches none of \['/clock'\]"):
            ReplayNode(bag, context=ctx, parameter_overrides=[Parameter("topics", value=["/nothing*"])])
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_controller_for_three_joints(context):
    """The ROS layer is as general in m as the core: joint_names of three joints and every
    per-joint array of three (Ξ̄_g of nine) make a 3-joint afc controller (729 rules) that
    answers 3-joint states with 3-joint commands."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory

    from afc_ros.core.reference import ReferenceSample
    from afc_ros.nodes import qos
    from afc_ros.protocol.outgoing import ns_to_stamp, sampled_to_trajectory

    from support import spin_until

    joints = ["a", "b", "c"]
    three = [Parameter("joint_names", value=joints), Parameter("lambda_gains", value=[30.0] * 3),
             Parameter("k0_gains", value=[5.0] * 3), Parameter("effort_limit", value=[0.0] * 3),
             Parameter("afc.xi_f_bar", value=[0.2] * 3), Parameter("afc.xi_g_bar", value=[0.2] * 9)]
    node = ControllerNode(context=context, parameter_overrides=three)
    probe = rclpy.create_node("probe", context=context)
    executor = events_executor(context=context)
    for n in (node, probe):
        executor.add_node(n)
    commands = []
    probe.create_subscription(Float64MultiArray, "/effort_controller/commands",
                              lambda m: commands.append(tuple(m.data)), qos.inbound(qos.COMMAND))
    states = probe.create_publisher(JointState, "/joint_states", qos.STATE)
    reference = probe.create_publisher(JointTrajectory, "/reference", qos.REFERENCE)
    try:
        spin_until(lambda: executor.spin_once(timeout_sec=0.01),
                   lambda: node.configured.cmd_pub.get_subscription_count() >= 1
                   and states.get_subscription_count() >= 1 and reference.get_subscription_count() >= 1,
                   "the probe matched", PROGRESS_TIMEOUT)
        flat = ReferenceSample((0.0,) * 3, (1.0,) * 3, (0.0,) * 3)
        reference.publish(sampled_to_trajectory(0, 1_000_000, joints, [flat] * 20))
        for k in range(10):
            msg = JointState(name=joints, position=[0.1, 0.2, 0.3], velocity=[0.0] * 3)
            msg.header.stamp = ns_to_stamp(k * 1_000_000)
            states.publish(msg)
            spin_until(lambda: executor.spin_once(timeout_sec=0.01), lambda: len(commands) > k,
                       f"the command answering state {k}", PROGRESS_TIMEOUT)
        assert len(commands) == 10 and all(len(c) == 3 for c in commands)
        assert node.law.basis.n_rules == 729 and node.loop.counters.updates == 10
    finally:
        executor.shutdown()
        for n in (node, probe):
            n.destroy_node()
