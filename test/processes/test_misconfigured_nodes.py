"""Set-up slips, as a user makes them with ``ros2 run``: either the files set what the mode
needs, or the node says, in one line, what to change.  The colcon-built executables, real
DDS; parameter files checked the same way offline and by the nodes."""

from __future__ import annotations

import subprocess

import pytest
from sensor_msgs.msg import JointState

from afc_ros.configuration.files import load_scenario
from afc_ros.errors import ParameterError, Rejected
from afc_ros.nodes import qos
from afc_ros.protocol.messages import joint_state_to_x

from support import SCENARIOS, RosProbe, ros2_run_path


class States(RosProbe):
    def __init__(self, domain_id: int) -> None:
        super().__init__(domain_id, "slip_watcher")
        self.latest = -1
        self.node.create_subscription(JointState, "/joint_states", self._on_state, qos.inbound(qos.STATE))

    def _on_state(self, msg: JointState) -> None:
        try:
            self.latest = max(self.latest, joint_state_to_x(msg, ["joint1", "joint2"])[0])
        except Rejected:
            pass


@pytest.fixture
def states(domain):
    probe = States(int(domain["ROS_DOMAIN_ID"]))
    yield probe
    probe.close()


def test_the_scenario_file_alone_runs_the_loop(domain, processes, states):
    """The issue's slip: the three nodes with the scenario file and nothing else (no
    ``-p use_sim_time:=true``).  The file sets it, so the loop runs."""
    for name in ("plant_node", "controller_node", "reference_node"):
        processes.start(domain, name)
    states.wait(lambda: states.latest >= 500_000_000,
                lambda: "0.5 s of loop\n" + processes.output("controller_node") + processes.output("reference_node"))


def test_a_reference_node_on_wall_time_is_named(domain, processes, states):
    processes.start(domain, "plant_node")
    processes.start(domain, "controller_node")
    processes.start(domain, "reference_node", "-p", "use_sim_time:=false")  # overrides the file
    states.wait(lambda: "different clocks" in processes.output("controller_node")
                and "on wall time while /clock is published" in processes.output("reference_node"),
                lambda: "both nodes naming the slip\n" + processes.output("controller_node")
                + processes.output("reference_node"))
    line = next(logged for logged in processes.output("controller_node").splitlines() if "different clocks" in logged)
    assert "[WARN]" in line and "use_sim_time:=true" in line
    assert states.latest <= 0  # nothing commanded: the plant waits at t = 0


@pytest.mark.parametrize("section,key,message", [
    ("plant_node", "lambda_gains: [30.0, 30.0]", r"plant_node: unknown parameter 'lambda_gains'"),
    ("controller_node", "contro_rate: 500.0",
     r"controller_node: unknown parameter 'contro_rate' \(did you mean 'control_rate'\?\)"),
])
def test_a_misplaced_key_is_refused_offline_and_by_the_node_alike(domain, tmp_path, section, key, message):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"{section}:\n  ros__parameters:\n    {key}\n")
    with pytest.raises(ParameterError, match=message) as offline:
        load_scenario(SCENARIOS / "paper_b.yaml", layers=[bad])
    node = subprocess.run([str(ros2_run_path(domain, section)), "--ros-args", "--params-file", str(bad)],
                          env=domain, capture_output=True, text=True, timeout=120)
    assert node.returncode == 2, node.stdout + node.stderr
    assert f"refusing to start: {offline.value}" in node.stdout + node.stderr


def test_a_recorder_section_in_a_scenario_file_is_read_by_both(domain, tmp_path):
    """A file may configure the recorder beside the loop: offline it is checked against the
    recorder's parameters (a bad value is refused there too), and the loop's nodes ignore it."""
    shared = tmp_path / "shared.yaml"
    shared.write_text((SCENARIOS / "paper_b.yaml").read_text()
                      + "\nrecorder_node:\n  ros__parameters:\n    storage: {compression: lz4}\n")
    assert load_scenario(shared).controller.afc.robust is True
    bad = tmp_path / "bad.yaml"
    bad.write_text("recorder_node:\n  ros__parameters:\n    storage: {compression: gzip}\n")
    with pytest.raises(ParameterError, match=r"bad\.yaml: recorder_node\.storage\.compression: must be a string"):
        load_scenario(shared, layers=[bad])
    node = subprocess.run([str(ros2_run_path(domain, "recorder_node")), "--ros-args", "--params-file", str(bad),
                           "-p", f"output:={tmp_path / 'bag'}"], env=domain, capture_output=True, text=True,
                          timeout=120)
    assert node.returncode == 2 and "recorder_node.storage.compression: must be a string" in node.stdout + node.stderr


def test_files_that_only_make_sense_together_are_checked_together(domain, processes, tmp_path):
    """A 3-joint robot file and a gains file beside it: each alone has arrays of the wrong
    size for its joint_names, merged (as rcl merges them) they fit.  Offline and the node
    accept them alike; only keys are checked file by file."""
    robot = tmp_path / "robot.yaml"
    robot.write_text("controller_node:\n  ros__parameters:\n    joint_names: [a, b, c]\n"
                     "    k0_gains: [5.0, 5.0, 5.0]\n    effort_limit: [0.0, 0.0, 0.0]\n"
                     "    afc: {xi_f_bar: [0.2, 0.2, 0.2], xi_g_bar: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]}\n"
                     "    qos_overrides:\n      /parameter_events:\n        publisher: {depth: 1000}\n")
    gains = tmp_path / "gains.yaml"
    gains.write_text("controller_node:\n  ros__parameters:\n    lambda_gains: [20.0, 20.0, 20.0]\n")
    assert load_scenario(SCENARIOS / "paper_b.yaml", layers=[robot, gains]).controller.afc.lam == (20.0,) * 3
    processes.start(domain, "controller_node", "--params-file", str(robot), "--params-file", str(gains), scenario=None)
    probe = States(int(domain["ROS_DOMAIN_ID"]))
    try:
        probe.wait(lambda: "afc law" in processes.output("controller_node"),
                   lambda: "the controller starting\n" + processes.output("controller_node"))
    finally:
        probe.close()
    assert processes.stop_one("controller_node") == 0
