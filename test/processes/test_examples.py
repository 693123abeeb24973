"""examples/: each script run as a user runs it (``python examples/x.py``, from the repository
root, in its own process), and what it prints holds what the docs say of it."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from support import REPO


def run(script: str, *args: str, timeout: float = 900) -> str:
    p = subprocess.run([sys.executable, str(REPO / "examples" / script), *args], cwd=REPO, capture_output=True,
                       text=True, timeout=timeout)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Traceback" not in p.stderr, p.stderr
    return p.stdout


def numbers(line: str) -> list:
    return [float(v) for v in re.findall(r"\d+\.\d+e[-+]\d+", line)]


def rms_or_lost(line: str) -> float:
    """A law's line of the arm examples: its worst RMS, or inf for a run the arm stopped (or
    that diverged), whatever numbers its message holds."""
    return numbers(line)[0] if "worst joint's RMS" in line else float("inf")


def test_simulate_compares_the_laws_on_the_paper_case():
    out = run("simulate.py", "config/scenarios/paper_b.yaml", "20")
    rows = {line.split()[0]: numbers(line) for line in out.splitlines()[1:]}
    assert set(rows) == {"afc", "pd", "ct"} and all(len(v) == 2 for v in rows.values()), out
    assert all(a < p for a, p in zip(rows["afc"], rows["pd"])), out  # afc beats PD on both joints
    assert rows["afc"][1] < rows["ct"][1], out  # and ct on joint 2, under the disturbance (README)
    assert "diverged" not in out


def test_analyse_bag_records_a_run_and_reads_it_back_complete():
    out = run("analyse_bag.py")
    assert "states from 0 to 3 s, complete" in out and "afc on paper_b, 3000 states" in out, out
    errors = [numbers(line)[0] for line in out.splitlines() if "RMS error over the last half" in line]
    assert len(errors) == 2 and max(errors) < 0.01, out


def test_your_own_arm_runs_the_ur5_scenario_on_the_ur10():
    """The UR5's file on the UR10 with its rating, half of it picked up: afc tracks to 2 cm
    and below pd and ct (a law the arm stops at a limit counts as lost)."""
    out = run("your_own_arm.py")
    assert "ur10_robot.urdf: joints shoulder_pan_joint" in out and "5 kg picked up at 5 s" in out, out
    worst = {line.split()[0]: rms_or_lost(line) for line in out.splitlines()[1:]}
    assert set(worst) == {"afc", "pd", "ct"}, out
    assert worst["afc"] < 2e-2 and worst["afc"] < min(worst["pd"], worst["ct"]), out


@pytest.mark.parametrize("robot, rating, held", [("xarm_description/urdf/xarm7.urdf", "3.5", ""),
                                                 ("z1_description/urdf/z1.urdf", "2.0", "jointGripper=0.0")])
def test_any_arm_runs_on_the_ur5_settings(robot, rating, held):
    """The UFactory xArm7 (7 joints, its URDF's damping up to 10 N m s and friction 1 N m) and
    the Unitree Z1 (gripper held) on ur5.yaml's gains and rates, with their datasheet payloads,
    half of it picked up: afc tracks every joint to 1 cm RMS over the last half, below pd and ct."""
    out = run("any_arm.py", robot, rating, held)
    worst = {line.split()[0]: rms_or_lost(line) for line in out.splitlines()[1:]}
    assert set(worst) == {"afc", "pd", "ct"}, out
    assert worst["afc"] < 1e-2 and worst["afc"] < min(worst["pd"], worst["ct"]), out


def test_small_study_runs_every_law_on_a_local_cluster():
    out = run("small_study.py", "config/studies/paper_b_robustness.yaml", "4")
    tracked = dict(re.findall(r"^(\w+): (\d) of 4 runs tracked$", out, re.M))
    assert set(tracked) == {"afc", "pd", "ct"} and tracked["afc"] == "4", out
    report = re.search(r"^report: (.+)$", out, re.M)
    assert report and (REPO / report.group(1)).is_file(), out
