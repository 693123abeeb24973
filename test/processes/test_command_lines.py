"""``python -m afc_ros.sim``: outputs, exit codes and messages, as a user runs it."""

from __future__ import annotations

import json
import subprocess
import sys

from afc_ros.protocol.status import Status

from support import REPO, SCENARIOS

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def sim(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "afc_ros.sim", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=300)


def test_run_writes_metrics_and_figures(tmp_path):
    out = tmp_path / "run"
    p = sim(str(SCENARIOS / "paper_b.yaml"), "--duration", "4", "--out", str(out))
    assert p.returncode == 0, p.stderr
    doc = json.loads((out / "metrics.json").read_text())
    for key in ("rms_error", "rms_error_last_half", "max_error_last_half", "max_effort"):
        assert len(doc[key]) == 2 and all(v >= 0 for v in doc[key])
    assert doc["controller"] == "afc" and doc["scenario"] == "paper_b" and doc["duration"] == 4.0
    assert doc["diverged"] is False and doc["wall_time_s"] > 0 and doc["samples"] == 4000
    for key in ("theta_f_norm", "theta_g_norm", "delta", "min_sigma_g_hat"):
        assert isinstance(doc[key], float)
    for name in ("positions", "velocities", "efforts", "errors", "internals"):
        data = (out / f"{name}.png").read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 20_000
    assert "RMS e, last half" in p.stdout and "afc:joint1" in p.stdout


def test_all_controllers_side_by_side(tmp_path):
    p = sim(str(SCENARIOS / "paper_a.yaml"), "--duration", "2", "--controller", "all", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [d["controller"] for d in summary] == ["afc", "pd", "ct"]
    assert json.loads((tmp_path / "pd" / "metrics.json").read_text())["theta_f_norm"] is None
    assert (tmp_path / "positions.png").exists() and (tmp_path / "ct" / "efforts.png").exists()


def test_diverging_run_ends_cleanly(tmp_path):
    p = sim(str(SCENARIOS / "paper_b.yaml"), "--paper-literal", "--out", str(tmp_path))
    assert p.returncode == 1
    assert "Traceback" not in p.stderr and "diverged at t =" in p.stderr
    doc = json.loads((tmp_path / "metrics.json").read_text())  # strict JSON: no NaN
    assert doc["diverged"] is True and doc["scenario"] == "paper_b_paper_literal"
    assert "nan" not in p.stdout.lower()


def test_invalid_input_is_one_clear_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller_node:\n  ros__parameters:\n    control_rate: 1000\n")
    p = sim(str(bad))
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert "controller_node.control_rate: must be a double" in p.stderr and str(bad) in p.stderr
    p = sim(str(SCENARIOS / "paper_a.yaml"), "--duration", "-1")
    assert p.returncode == 2 and "--duration" in p.stderr


def test_ros_run_tool_writes_the_same_metrics_as_the_simulation(tmp_path):
    """python -m afc_ros.run: the ROS pipeline in one process, same outputs and keys as afc_ros.sim."""
    ros_out, sim_out = tmp_path / "ros", tmp_path / "sim"
    p = subprocess.run([sys.executable, "-m", "afc_ros.run", str(SCENARIOS / "paper_b.yaml"), "--duration", "1.5",
                        "--controller", "afc", "pd", "--out", str(ros_out)], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert sim(str(SCENARIOS / "paper_b.yaml"), "--duration", "1.5", "--controller", "afc", "pd",
               "--out", str(sim_out)).returncode == 0
    for kind in ("afc", "pd"):
        ros = json.loads((ros_out / kind / "metrics.json").read_text())
        offline = json.loads((sim_out / kind / "metrics.json").read_text())
        assert ros["mode"] == "lockstep" and set(offline) <= set(ros)
        for key in ("rms_error", "max_error_last_half", "max_effort", "rms_velocity_error"):
            assert ros[key] == offline[key], key  # lockstep: identical samples, identical metrics
    assert (ros_out / "positions.png").exists() and "pd:joint2" in p.stdout

    # each run's bag sits next to its metrics; analysing the bags again gives the same numbers
    bags = [ros_out / kind / f"paper_b_{kind}" for kind in ("afc", "pd")]
    assert all((b / "metadata.yaml").is_file() and (b / f"{b.name}_0.mcap").is_file() for b in bags)
    again = tmp_path / "again"
    a = subprocess.run([sys.executable, "-m", "afc_ros.analyze", *map(str, bags), "--out", str(again)], cwd=REPO,
                       capture_output=True, text=True, timeout=300)
    assert a.returncode == 0, a.stderr
    assert "afc:joint1" in a.stdout and "pd:joint2" in a.stdout
    for kind in ("afc", "pd"):
        doc = json.loads((again / kind / "metrics.json").read_text())
        ros = json.loads((ros_out / kind / "metrics.json").read_text())
        assert {k: v for k, v in doc.items() if k != "bag"} == {k: v for k, v in ros.items() if k != "bag"}
    for figure in ("positions", "velocities", "efforts", "errors", "internals"):
        assert (again / f"{figure}.png").stat().st_size > 10_000, figure
    bad = subprocess.run([sys.executable, "-m", "afc_ros.analyze", str(tmp_path / "nope"), "--out", str(again)],
                         cwd=REPO, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no such bag" in bad.stderr and "Traceback" not in bad.stderr


def test_ros_run_tool_reports_a_tripped_controller_as_a_failed_run(tmp_path):
    """A second --params-file sets trip.max_error 0.3 rad against the initial error of 0.5 rad:
    the controller trips at once and says so on /diagnostics.  The samples alone look like a
    slowly falling arm; the run tool reads the report from the bag and fails the run."""
    layer = tmp_path / "trip.yaml"
    layer.write_text("controller_node:\n  ros__parameters:\n    trip: {max_error: 0.3}\n")
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "afc_ros.run", str(SCENARIOS / "paper_b.yaml"), "--params-file",
                        str(layer), "--duration", "1.5", "--out", str(out)], cwd=REPO, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 1, p.stderr
    doc = json.loads((out / "metrics.json").read_text())
    assert doc["diverged"] and "/controller_node: control loop: tripped at t = 0.000 s" in doc["message"]
    assert doc["errors_reported"] == [doc["message"].removeprefix("ERROR on /diagnostics: ")]
    final = doc["final_diagnostics"]
    assert final[Status.CONTROL_LOOP.of("/controller_node")]["level"] == "ERROR"
    assert final[Status.PLANT.of("/plant_node")]["level"] == "OK" and doc["samples"] == 1500
    assert "tripped at t = 0.000 s" in p.stderr and "Traceback" not in p.stderr


def test_a_run_that_fails_is_reported_and_the_finished_runs_are_kept(tmp_path, monkeypatch, capsys):
    """A failure inside a run (here a ValueError raised by the second pipeline) is not "an
    invalid argument": exit status 1, the failure named with its traceback, the first run's
    results written."""
    from afc_ros import run as run_tool
    from afc_ros.nodes import pipeline

    real = pipeline.run_pipeline

    def second_fails(scenario, duration, bag, mode, rtf, kind, progress):
        if kind == "pd":
            raise ValueError("boom inside the run")
        return real(scenario, duration, bag, mode, rtf, kind, progress=progress)

    monkeypatch.setattr(pipeline, "run_pipeline", second_fails)  # where the tool takes it from
    code = run_tool.main([str(SCENARIOS / "paper_a.yaml"), "--controller", "afc", "pd", "--duration", "0.3",
                          "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 1
    assert "error: paper_a / pd: the run failed" in err and "ValueError: boom inside the run" in err
    doc = json.loads((tmp_path / "out" / "afc" / "metrics.json").read_text())  # beside its bag
    assert doc["controller"] == "afc" and doc["samples"] == 300
