"""Bring your own arm: the UR5 scenario with another URDF (here the UR10 of example-robot-data).

    .venv/bin/python examples/your_own_arm.py [URDF] [RATING_KG] [SECONDS]

A scenario file names the URDF and the joints under ``/**`` (the plant and the controller
read both); the same keys can be changed in code, validated as a file's are.  The UR10 has the
UR5's joint names, so only the URDF changes, and the load it is rated for (its datasheet's
10 kg: afc's gain and rates are sized for it, doc/theory.md [R9]); it picks up half of that
at 5 s.  Another arm needs its ``joint_names`` and one entry per joint in every per-joint
array (doc/urdf_arms.md).
"""

import sys
from pathlib import Path

from afc_ros.configuration.build import run_offline
from afc_ros.configuration.files import load_scenario
from afc_ros.core.metrics import tracking_metrics

urdf = sys.argv[1] if len(sys.argv) > 1 else "package://example-robot-data/robots/ur_description/urdf/ur10_robot.urdf"
rating = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
ur5 = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "ur5.yaml"
arm = {"urdf_file": urdf, "disturbance.payload.mass": rating / 2, "disturbance.payload.time": seconds / 2}
scenario = load_scenario(ur5, overrides={"plant_node": arm,
                                         "controller_node": {"urdf_file": urdf, "residual.payload_rating": rating}})
print(f"{urdf}: joints {', '.join(scenario.plant.joint_names)}; {rating / 2:g} kg picked up at {seconds / 2:g} s")
for law in ("afc", "pd", "ct"):
    r = run_offline(scenario, law, seconds)
    if r.diverged:  # the arm stopped it at a limit, or it diverged
        print(f"  {law:4s} {r.message}")
        continue
    rms = tracking_metrics(r.t, r.q, r.dq, r.qd, r.dqd, r.u)["rms_error_last_half"]
    print(f"  {law:4s} worst joint's RMS error over the last half {max(rms):.2e} rad")
