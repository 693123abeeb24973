"""Studies end to end (afc_ros.study): real Dask clusters (the embedded LocalCluster, and a
scheduler and two workers started as separate processes), real SQLite files, the real tool.

A small study runs, reports and exports a run that afc_ros.sim reproduces; an interrupted
study and one whose worker is killed lose no finished run and finish when run again; the
local and the external cluster give the same results run for run.  What a study file may say
is tested without a cluster, in unit/test_study_files.py.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from distributed import Client

from afc_ros.errors import StudyError
from afc_ros.sim import main as sim_main
from afc_ros.study.__main__ import main as study_main
from afc_ros.study.spec import RunKey, load_study
from afc_ros.study.store import read_rows

from support import SCENARIOS
from support.studies import small_study as _study

PYTHON = sys.executable
DASK = str(Path(sys.executable).parent / "dask")


def _rows(out: Path) -> dict:
    return {r["run_id"]: r for r in read_rows(out)[1]}


_VOLATILE = ("wall_time_s", "worker")


def _results(rows: dict) -> dict:
    return {k: {c: v for c, v in r.items() if c not in _VOLATILE} for k, r in rows.items()}


def test_a_small_study_end_to_end(tmp_path, capsys):
    study = _study(tmp_path)
    out = tmp_path / "out"
    assert study_main([str(study), "--out", str(out), "--workers", "2"]) == 0
    rows = _rows(out)
    assert len(rows) == 3 * 2 * 3  # laws x grid points x draws
    for r in rows.values():
        assert r["error"] is None and r["diverged"] == 0
        for j in ("joint1", "joint2"):
            assert 0.0 < r[f"rms_error_last_half:{j}"] < 0.1 and r[f"max_effort:{j}"] > 0.0
        assert r["worst_rms_error_last_half"] == max(r["rms_error_last_half:joint1"], r["rms_error_last_half:joint2"])
    # every law and grid point sees the same draws
    for d in range(3):
        drawn = {json.dumps([r[c] for c in r if c.startswith("factor:") and "eta_f" not in c])
                 for r in rows.values() if r["draw"] == d}
        assert len(drawn) == 1
    assert len({r["factor:controller_node.model_mass_scale"] for r in rows.values()}) == 3
    # the report: a line per law, the figures, the map of the grid
    report = (out / "report.md").read_text()
    for law in ("afc", "pd", "ct"):
        assert f"| {law} | 6 |" in report
    for figure in ("errors.png", "histograms.png", "map_afc.png"):
        assert (out / figure).stat().st_size > 10_000
    summary = json.loads((out / "summary.json").read_text())["laws"]
    assert summary["afc"]["tracked"] == sum(r["tracked"] for r in rows.values() if r["law"] == "afc")

    # export: the scenario file of one run, which afc_ros.sim runs to the same metrics
    run_id = "afc-g1-d2"
    assert study_main([str(study), "--out", str(out), "--export", run_id]) == 0
    exported = out / "exported" / f"{run_id}.yaml"
    assert exported.exists()
    assert sim_main([str(exported), "--duration", "4", "--out", str(tmp_path / "sim")]) == 0
    metrics = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    assert metrics["controller"] == "afc"
    for i, j in enumerate(("joint1", "joint2")):
        assert metrics["rms_error_last_half"][i] == pytest.approx(rows[run_id][f"rms_error_last_half:{j}"], rel=1e-9)
        assert metrics["max_effort"][i] == pytest.approx(rows[run_id][f"max_effort:{j}"], rel=1e-9)
    capsys.readouterr()


def _default_sigint() -> None:
    """In the child: Ctrl-C as in a terminal's foreground.  A suite started in the background by
    a shell (`make test &`, a CI runner) inherits SIGINT ignored, and Python then installs no
    KeyboardInterrupt handler: the tool would rightly ignore the test's Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _study_process(study: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([PYTHON, "-m", "afc_ros.study", str(study), "--out", str(out), "--batch", "1", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)


def _stored(out: Path) -> int:
    try:
        db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True)
        try:
            return db.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def _wait_for_rows(out: Path, proc: subprocess.Popen, at_least: int, timeout: float = 300.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        n = _stored(out)
        if n >= at_least:
            return n
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    raise AssertionError(f"fewer than {at_least} rows after {timeout} s")


def test_an_interrupted_study_keeps_its_runs_and_finishes_when_run_again(tmp_path):
    study = _study(tmp_path, runs=20, laws=("afc",))  # 40 runs
    out = tmp_path / "out"
    proc = _study_process(study, out, "--workers", "2")
    _wait_for_rows(out, proc, 3)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the tool and its workers
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    before = _rows(out)
    assert 3 <= len(before) < 40 and "interrupted:" in err
    again = subprocess.run([PYTHON, "-m", "afc_ros.study", str(study), "--out", str(out)],
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"{len(before)} stored, {40 - len(before)} to run" in again.stderr
    after = _rows(out)
    assert len(after) == 40
    assert all(after[k] == v for k, v in before.items())  # what was stored stays as it was


def test_a_killed_worker_loses_no_run(tmp_path):
    study = _study(tmp_path, runs=20, laws=("afc",))
    out = tmp_path / "out"
    proc = _study_process(study, out, "--workers", "2")
    _wait_for_rows(out, proc, 2)
    workers = [p for p in psutil.Process(proc.pid).children(recursive=True)
               if "afc_ros.study" not in " ".join(p.cmdline())]
    assert workers
    max(workers, key=lambda p: p.cpu_times().user).kill()
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    rows = _rows(out)
    assert len(rows) == 40 and all(r["error"] is None for r in rows.values())


def test_the_local_and_an_external_cluster_give_the_same_results(tmp_path):
    """A scheduler and two worker processes started as a user starts them (`dask scheduler`,
    `dask worker`), against the embedded LocalCluster: every row equal."""
    study = _study(tmp_path, runs=2)
    assert study_main([str(study), "--out", str(tmp_path / "local"), "--workers", "2"]) == 0
    info = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(info)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        procs += [subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--no-dashboard"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for _ in range(2)]
        with Client(address, timeout="30s") as probe:  # both workers joined, as a user would check first
            probe.wait_for_workers(2, timeout=120)
        assert study_main([str(study), "--out", str(tmp_path / "external"), "--scheduler", address]) == 0
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    local, external = _rows(tmp_path / "local"), _rows(tmp_path / "external")
    assert len(local) == 12 and _results(local) == _results(external)
    assert len({r["worker"] for r in external.values()}) == 2  # both workers ran some


def test_another_study_in_the_same_directory_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert study_main([str(_study(tmp_path, runs=1, laws=("ct",))), "--out", str(out)]) == 0
    other = _study(tmp_path, name="other", runs=1, laws=("ct",), extra="  tracking_bound: 0.02\n")
    assert study_main([str(other), "--out", str(out)]) == 2
    assert "holds the results of another study" in capsys.readouterr().err


def test_tuning_finds_a_feasible_trial_and_resumes(tmp_path, capsys):
    """afc_ros.tune on a small study: Optuna's journal in a file, trials on the embedded cluster;
    run again with more trials, it continues from the journal; the tuned file runs in
    afc_ros.sim and equals the best trial's nominal run."""
    from afc_ros.study.tune import main as tune_main

    path = _study(tmp_path, runs=1, laws=("afc",), grid=False, extra="""tune:
  trials: 3
  seed: 1
  space:
    controller_node.afc.eta_f: {loguniform: [1.0, 100.0]}
    controller_node.lambda_gains: {uniform: [20.0, 40.0]}
  objective: {torque_penalty: 1.0e-7}
  constraints: {max_effort: 5000.0}
""")
    out = tmp_path / "tune"
    assert tune_main([str(path), "--out", str(out), "--workers", "2"]) == 0
    assert "0 of 3 trials done" in capsys.readouterr().err
    assert tune_main([str(path), "--out", str(out), "--workers", "2", "--trials", "5"]) == 0
    err = capsys.readouterr().err
    assert "3 of 5 trials done" in err and err.count("trial ") >= 2
    trials = (out / "trials.csv").read_text().splitlines()
    assert len(trials) == 1 + 5
    params = [tuple(line.split(",")[7:]) for line in trials[1:]]
    assert len(set(params)) == 5  # the resumed trials are new points, not the first ones again
    tuned = out / "tuned.yaml"
    text = tuned.read_text()
    assert "eta_f" in text and "lambda_gains" in text
    assert sim_main([str(tuned), "--duration", "4", "--out", str(tmp_path / "sim")]) == 0
    best = min((line.split(",") for line in trials[1:]), key=lambda f: float(f[1]))
    metrics = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    # the trial's worst RMS is over its nominal run and its draw: the nominal run is no worse
    assert max(metrics["rms_error_last_half"]) <= float(best[3]) * (1 + 1e-9)


def test_a_tuning_scored_on_its_nominal_run_against_another_law(tmp_path, capsys):
    """objective {runs: nominal, relative_to: ct}: the value is the largest ratio of a joint's
    last-half RMS on the nominal run to ct's on the untuned base scenario, which afc_ros.sim
    of tuned.yaml and of the base scenario under ct reproduce; the draws only constrain."""
    from afc_ros.study.tune import main as tune_main

    path = _study(tmp_path, runs=1, laws=("afc",), grid=False, extra="""tune:
  trials: 2
  seed: 3
  space:
    controller_node.afc.eta_f: {loguniform: [5.0, 50.0]}
  objective: {runs: nominal, relative_to: ct}
  constraints: {tracked: true}
""")
    out = tmp_path / "tune"
    assert tune_main([str(path), "--out", str(out), "--workers", "1"]) == 0
    assert "scored against ct on the base scenario: joint1 " in capsys.readouterr().err
    tuned = out / "tuned.yaml"
    assert "largest ratio of a joint's last-half RMS to ct's on the nominal run" in tuned.read_text()
    best = min((line.split(",") for line in (out / "trials.csv").read_text().splitlines()[1:]),
               key=lambda f: float(f[1]))
    assert float(best[6]) == 0.0  # its draw tracked (or it would not be feasible)
    assert sim_main([str(tuned), "--duration", "4", "--out", str(tmp_path / "afc")]) == 0
    assert sim_main([str(SCENARIOS / "paper_b.yaml"), "--controller", "ct", "--duration", "4",
                     "--out", str(tmp_path / "ct")]) == 0
    afc, ct = (json.loads((tmp_path / k / "metrics.json").read_text())["rms_error_last_half"] for k in ("afc", "ct"))
    assert float(best[1]) == pytest.approx(max(a / c for a, c in zip(afc, ct)), rel=1e-6)


def test_the_tool_refuses_what_it_cannot_do_in_one_line(tmp_path, capsys):
    study = _study(tmp_path, runs=1, laws=("ct",))
    assert study_main([str(study), "--out", str(tmp_path / "empty"), "--report"]) == 2  # nothing to report
    assert study_main([str(study), "--out", str(tmp_path / "x"), "--runs", "0"]) == 2
    assert study_main([str(study), "--out", str(tmp_path / "x"), "--export", "afc-0-1"]) == 2  # not an id
    assert study_main([str(study), "--out", str(tmp_path / "x"), "--export", "afc-g0-d0"]) == 2  # not a law of it
    err = capsys.readouterr().err
    assert err.count("error:") == 4 and "Traceback" not in err
    out = tmp_path / "out"
    assert study_main([str(study), "--out", str(out)]) == 0
    other = _study(tmp_path, name="other", runs=1, laws=("ct",), extra="  tracking_bound: 0.02\n")
    assert study_main([str(other), "--out", str(out), "--export", "ct-g0-d0"]) == 2  # its figures are not this run's
    assert "holds the results of another study" in capsys.readouterr().err
    assert study_main([str(study), "--out", str(out), "--export", "ct-g1-d7"]) == 0  # planned, not run yet
    assert "is not in" in capsys.readouterr().err


def test_a_sweep_behind_a_profile_reports_the_margin_and_exports_the_profiled_run(tmp_path):
    """params_files reads a robot interface profile over the scenario for every run; a grid
    factor may sweep one of its parameters past it (the latency to failure) and name profiles as
    its options; the report's Margins table gives, per law, the last option tracked; an exported
    run is the profiled run (afc_ros.sim reproduces it)."""
    profiles = SCENARIOS.parent / "interfaces"
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"""study:
  scenario: {SCENARIOS / 'paper_b.yaml'}
  params_files: [{profiles / 'encoder_1khz.yaml'}]
  laws: [afc, ct]
  duration: 20.0
  seed: 1
  runs: 1
  grid:
    plant_node.interface.latency: [0.001, 0.002, 0.05]
""")
    out = tmp_path / "sweep"
    assert study_main([str(sweep), "--out", str(out), "--workers", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())["margins"]["plant_node.interface.latency"]
    assert summary["afc"]["tracks_up_to"] == "0.002" and summary["afc"]["first_failing"] == "0.05"
    assert summary["ct"]["tracked_share"][:2] == [1.0, 1.0]
    report = (out / "report.md").read_text()
    assert "## Margins" in report and "0.002 (fails at 0.05)" in report and (out / "margins.png").is_file()
    rows = _rows(out)
    assert rows["afc-g0-d0"]["tracked"] == 1
    # the exported run behind the profile: afc_ros.sim gives the study's numbers
    assert study_main([str(sweep), "--out", str(out), "--export", "afc-g0-d0"]) == 0
    exported = out / "exported" / "afc-g0-d0.yaml"
    assert sim_main([str(exported), "--out", str(tmp_path / "sim")]) == 0
    sim = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    assert sim["rms_error_last_half"][0] == pytest.approx(rows["afc-g0-d0"]["rms_error_last_half:joint1"], rel=1e-9)

    grid = tmp_path / "profiles.yaml"
    grid.write_text(f"""study:
  scenario: {SCENARIOS / 'paper_b.yaml'}
  laws: [afc]
  duration: 20.0
  runs: 1
  grid:
    interface: {{ideal: {profiles / 'ideal.yaml'}, encoder_500hz: {profiles / 'encoder_500hz.yaml'}}}
""")
    study = load_study(grid)
    slow = study.changes(RunKey("afc", 1, 0))
    assert slow["controller_node"]["control_rate"] == 500.0 and slow["plant_node"]["interface.enabled"] is True
    assert study.changes(RunKey("afc", 0, 0))["plant_node"]["interface.enabled"] is False
    bad = tmp_path / "bad.yaml"
    bad.write_text(sweep.read_text().replace("encoder_1khz.yaml", "no_such_profile.yaml"))
    with pytest.raises(StudyError, match="params_files"):
        load_study(bad)


def test_the_ur5_study_runs_in_the_urdf_kernel_and_its_runs_reproduce(tmp_path, capsys):
    """config/studies/ur5_robustness.yaml, two draws: each run one call of the URDF arms'
    whole-loop kernel; an exported run, run by afc_ros.sim tick by tick, has its metrics."""
    study = SCENARIOS.parent / "studies" / "ur5_robustness.yaml"
    out = tmp_path / "out"
    assert study_main([str(study), "--out", str(out), "--runs", "2", "--workers", "2"]) == 0
    rows = _rows(out)
    assert len(rows) == 3 * 2
    joints = [c.split(":", 1)[1] for c in rows["afc-g0-d1"] if c.startswith("rms_error_last_half:")]
    assert len(joints) == 6
    for r in rows.values():
        assert r["error"] is None and r["diverged"] == 0
        worst = max(r[f"max_error_last_half:{j}"] for j in joints)
        assert worst < (0.05 if r["law"] == "afc" else 0.5), r["run_id"]
    run_id = "afc-g0-d1"
    assert study_main([str(study), "--out", str(out), "--export", run_id]) == 0
    assert sim_main([str(out / "exported" / f"{run_id}.yaml"), "--out", str(tmp_path / "sim")]) == 0
    metrics = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    for i, j in enumerate(joints):
        assert metrics["rms_error_last_half"][i] == pytest.approx(rows[run_id][f"rms_error_last_half:{j}"], rel=1e-9)
        assert metrics["max_effort"][i] == pytest.approx(rows[run_id][f"max_effort:{j}"], rel=1e-9)
    capsys.readouterr()
