"""Any fixed-base arm of example-robot-data on ur5.yaml's settings, as a user copies the file.

    .venv/bin/python examples/any_arm.py ROBOT_PATH RATING_KG [HELD] [SECONDS]

    .venv/bin/python examples/any_arm.py xarm_description/urdf/xarm7.urdf 3.5
    .venv/bin/python examples/any_arm.py z1_description/urdf/z1.urdf 2.0 jointGripper=0.0

What a user changes in a copy of config/scenarios/ur5.yaml (doc/urdf_arms.md): the URDF, its
movable joints (a gripper held: HELD, ``name=position, ...``), the work pose (here the middle
of each joint's limits, 0 for a continuous joint: the memberships' centres, the reference's
offsets, each joint swinging 0.3 rad about it, the arm starting on the reference at its
speed), and the arm's datasheet payload (``residual.payload_rating``, doc/theory.md [R9]);
half of it is picked up at the arm's tip at half time.  Everything else (the gains, the
effort limits, the rates, the memberships' spans, the 20 % model error) stays ur5.yaml's, one
value for every joint.
"""

import math
import sys
from pathlib import Path

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics
from afc_ros.core.urdf import UrdfArm
from afc_ros.system.share import resolve

robot = "package://example-robot-data/robots/" + sys.argv[1]
rating = float(sys.argv[2])
held = {name: float(value) for name, _, value in
        (item.partition("=") for item in (sys.argv[3].split(",") if len(sys.argv) > 3 and sys.argv[3] else []))}
seconds = float(sys.argv[4]) if len(sys.argv) > 4 else 20.0

arm = UrdfArm.from_file(resolve(robot), held=held)
m, (low, high) = arm.n_joints, arm.position_limits
pose = [0.5 * (a + b) if math.isfinite(a + b) else 0.0 for a, b in zip(low, high)]
phase = [(i + math.pi) % (2.0 * math.pi) - math.pi for i in range(m)]  # i rad, as in ur5.yaml
described = {"urdf_file": robot, "joint_names": list(arm.joint_names),
             "held_joints": ", ".join(f"{name}={value}" for name, value in held.items())}
plant = {**described, "initial_positions": [c + 0.3 * math.sin(p) for c, p in zip(pose, phase)],
         "initial_velocities": [0.3 * math.cos(p) for p in phase],
         "disturbance.payload.mass": rating / 2, "disturbance.payload.time": seconds / 2,
         "disturbance.payload.frame": arm.tip_frame}
controller = {**described, "residual.position_center": pose, "residual.payload_rating": rating}
reference = {"joint_names": list(arm.joint_names), "amplitude": [0.3] * m, "omega": [1.0] * m, "phase": phase,
             "offset": pose}
ur5 = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "ur5.yaml"
scenario = load_scenario(ur5, overrides={"plant_node": plant, "controller_node": controller,
                                         "reference_node": reference})
print(f"{sys.argv[1]}: {m} joints ({', '.join(arm.joint_names)}); {rating / 2:g} kg picked up at "
      f"{arm.tip_frame} at {seconds / 2:g} s")
for law in ("afc", "pd", "ct"):
    r = run_offline(scenario, law, seconds)
    if r.diverged:  # the arm stopped it at a limit, or it diverged
        print(f"  {law:4s} {r.message}")
        continue
    rms = tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)["rms_error_last_half"]
    print(f"  {law:4s} worst joint's RMS error over the last half {max(rms):.2e} rad "
          f"({arm.joint_names[rms.index(max(rms))]})")
