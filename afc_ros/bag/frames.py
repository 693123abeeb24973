"""The arm's link frames over time, for Foxglove's 3D panel: ``<bag>/frames.mcap``.

A bag holds the arm's URDF (``robot_description``, latched by plant_node) and its joint states;
a viewer needs the transforms between the links, which robot_state_publisher computes on a ROS
install and publishes on /tf and /tf_static (tf2_msgs/TFMessage; global, as tf's convention).
There is no tf2_msgs wheel here, and nothing in the 1 kHz loop needs the frames, so they are
computed after the run, from
the bag, as robot_state_publisher would have: for each URDF joint the transform from its parent
link to its child link (Pinocchio's forward kinematics), the fixed joints once on /tf_static,
the others on /tf every ``period`` of the states' time (10 ms: a viewer's rate).

They go into a file of their own beside the bag's MCAP, with /robot_description again, so that
``frames.mcap`` alone shows the moving arm and the bag itself stays as recorded (its metadata,
its coverage, its checks).  Open both files together in Foxglove for the arm and every plot.
The file is a plain MCAP (profile ros2, ros2msg schemas: TFMessage's text composed from the
installed geometry_msgs definitions, CDR by mcap_ros2's serialiser from that text).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Tuple

import numpy as np
import pinocchio as pin
from mcap.writer import CompressionType, IndexType, Writer
from mcap_ros2._dynamic import serialize_dynamic

from ..core.urdf import joint_coordinates
from . import msgdef
from ..errors import BagError
from .reader import FRAMES_FILE, BagReader, pick_states, pick_topic

TF_TYPE, STRING_TYPE = "tf2_msgs/msg/TFMessage", "std_msgs/msg/String"
TF_TEXT = "geometry_msgs/TransformStamped[] transforms\n"  # tf2_msgs/msg/TFMessage.msg
STATE_TYPE = "sensor_msgs/msg/JointState"
PERIOD_NS = 10_000_000


class Joint:
    """One URDF joint: its name, its parent and child links, and whether it moves."""

    def __init__(self, element: ET.Element) -> None:
        self.name = element.get("name")
        self.parent = element.find("parent").get("link")
        self.child = element.find("child").get("link")
        self.fixed = element.get("type") == "fixed"


class Kinematics:
    """Forward kinematics of a URDF, link to link, for joint positions by name."""

    def __init__(self, urdf: str, held: Optional[Mapping[str, float]] = None) -> None:
        self.model = pin.buildModelFromXML(urdf)
        self.data = self.model.createData()
        self.joints = [Joint(e) for e in ET.fromstring(urdf).iter("joint") if e.find("parent") is not None]
        self.held = dict(held or {})

    def configuration(self, positions: Mapping[str, float]) -> np.ndarray:
        q = pin.neutral(self.model)
        for name, value in {**self.held, **positions}.items():
            if self.model.existJointName(name):
                j = self.model.joints[self.model.getJointId(name)]
                if j.nv == 1:  # a revolute, prismatic or continuous joint, [P7]
                    q[j.idx_q:j.idx_q + j.nq] = joint_coordinates(j.nq, value)
        return q

    def transforms(self, positions: Mapping[str, float], fixed: bool) -> List[Tuple[Joint, pin.SE3]]:
        """Parent-to-child transform of every fixed (``fixed``) or moving joint."""
        pin.framesForwardKinematics(self.model, self.data, self.configuration(positions))
        out = []
        for joint in self.joints:
            if joint.fixed == fixed:
                parent = self.data.oMf[self.model.getFrameId(joint.parent)]
                child = self.data.oMf[self.model.getFrameId(joint.child)]
                out.append((joint, parent.actInv(child)))
        return out


def _message(pairs: List[Tuple[Joint, pin.SE3]], t_ns: int) -> dict:
    stamp = {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}
    transforms = []
    for joint, placement in pairs:
        x, y, z, w = pin.Quaternion(placement.rotation).coeffs()  # Eigen's order: x, y, z, w
        tx, ty, tz = placement.translation
        transforms.append({
            "header": {"stamp": stamp, "frame_id": joint.parent}, "child_frame_id": joint.child,
            "transform": {"translation": {"x": float(tx), "y": float(ty), "z": float(tz)},
                          "rotation": {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}}})
    return {"transforms": transforms}


def write_frames(bag: Path, held: Optional[Mapping[str, float]] = None, period_ns: int = PERIOD_NS) -> Path:
    """``<bag>/frames.mcap`` from the bag's robot_description and joint states; ``held``: the
    positions of joints the states do not carry (the plant's held_joints).  Returns its path."""
    bag = Path(bag)
    with BagReader(bag) as r:
        topics = {name: t.type for name, t in r.topics.items()}
        description_topic = pick_topic(topics, STRING_TYPE, "robot_description", bag)  # /arm1/... in a namespace
        state_topic, _ = pick_states(topics, STATE_TYPE, bag)  # what the robot measured: what a viewer shows live
        descriptions = [m.msg.data for m in r.decoded([description_topic])]
        if not descriptions:
            raise BagError(f"{bag}: no message on {description_topic}: no URDF to draw")
        kinematics = Kinematics(descriptions[0], held)
        states: List[Tuple[int, int, Dict[str, float]]] = []  # (log time, the state's stamp, positions)
        next_ns = None
        for m in r.decoded([state_topic]):
            t_ns = m.msg.header.stamp.sec * 10**9 + m.msg.header.stamp.nanosec
            if next_ns is not None and t_ns < next_ns:
                continue
            states.append((m.log_time_ns, t_ns, dict(zip(m.msg.name, m.msg.position))))
            next_ns = t_ns + period_ns
    tf_text = msgdef.complete(TF_TEXT, "tf2_msgs")
    encode_tf = serialize_dynamic(TF_TYPE, tf_text)[TF_TYPE]
    encode_string = serialize_dynamic(STRING_TYPE, msgdef.full_text(STRING_TYPE))[STRING_TYPE]
    path = bag / FRAMES_FILE
    with open(path, "wb") as f:
        out = Writer(f, compression=CompressionType.ZSTD, index_types=IndexType.ALL)
        out.start(profile="ros2", library="afc_ros frames")
        tf_schema = out.register_schema(TF_TYPE, "ros2msg", tf_text.encode())
        string_schema = out.register_schema(STRING_TYPE, "ros2msg", msgdef.full_text(STRING_TYPE).encode())
        channels = {topic: out.register_channel(topic, "cdr", schema) for topic, schema in (
            (description_topic, string_schema), ("/tf_static", tf_schema), ("/tf", tf_schema))}
        start = states[0][0] if states else 0
        out.add_message(channels[description_topic], start, encode_string({"data": descriptions[0]}), start)
        if states:
            static = kinematics.transforms(states[0][2], fixed=True)
            if static:
                out.add_message(channels["/tf_static"], start, encode_tf(_message(static, states[0][1])), start)
        for log_ns, t_ns, positions in states:  # logged when the state was; stamped with its time
            message = _message(kinematics.transforms(positions, fixed=False), t_ns)
            out.add_message(channels["/tf"], log_ns, encode_tf(message), log_ns)
        out.finish()
    return path
