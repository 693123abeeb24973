"""Soak: case (b) through the recorded ROS pipeline for 600 s of simulated time.

``python -m afc_ros.run`` in a subprocess (lockstep, afc, recorder in the loop); the test
samples the process's resident memory while the loop runs, then checks the recording lost
nothing, the errors and the learned parameters stayed bounded (trend per 100 s printed), and
memory stayed flat.

Minutes of wall time: marked ``soak``, left out of the default run (conftest), run with
``pytest -m soak`` (``make soak``).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from afc_ros.results.analysis import BagRun

from support import REPO, SCENARIOS

DURATION = 600.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


@pytest.mark.soak
def test_soak_600_s_bounded_flat_and_lossless(tmp_path, capsys):
    out = tmp_path / "soak"
    p = subprocess.Popen([sys.executable, "-m", "afc_ros.run", str(SCENARIOS / "paper_b.yaml"), "--controller", "afc",
                          "--duration", str(DURATION), "--out", str(out)], cwd=REPO, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    progress = []  # (sim time, RSS MB) while the loop runs
    stderr_lines = []

    def read_stderr() -> None:
        for line in p.stderr:
            stderr_lines.append(line)
            m = re.match(r"\s+t =\s+([\d.]+) /", line)
            if m:
                progress.append((float(m.group(1)), rss_mb(p.pid)))

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    stdout = p.stdout.read()
    assert p.wait(timeout=3600) == 0, "".join(stderr_lines[-30:])
    reader.join(timeout=10)
    log = "".join(stderr_lines)

    # the recorder: every topic received == written, nothing lost upstream
    counts = re.findall(r"^\s+(/\S+)\s+received\s+(\d+)\s+written\s+(\d+)(.*)$", log, re.M)
    assert len(counts) == 6, log[-2000:]
    assert all(rec == wr and "LOST" not in rest for _, rec, wr, rest in counts), counts
    assert dict((t, int(r)) for t, r, _, _ in counts)["/joint_states"] >= int(DURATION * 1000) + 1

    doc = json.loads((out / "metrics.json").read_text())
    assert not doc["diverged"] and doc["samples"] == int(DURATION * 1000)
    r = BagRun(out / "paper_b_afc").result()
    e = np.abs(r.qd - r.q).max(axis=1)
    windows = [(k * 100.0, (k + 1) * 100.0) for k in range(int(DURATION // 100))]
    trend = []
    for lo, hi in windows:
        sel = (r.t >= lo) & (r.t < hi)
        trend.append((lo, e[sel].max(), r.internals["theta_f_norm"][sel].max(), r.internals["theta_g_norm"][sel].max()))
    late, early = trend[-1], trend[1]
    assert late[1] <= 1.2 * early[1] and late[1] < 0.025  # errors: no growth after the transient
    assert late[2] <= 2.0 * early[2] and late[3] <= 1.2 * early[3]  # parameters: bounded, no drift to speak of

    running = [m for t, m in progress if 60.0 <= t < DURATION]
    assert len(running) > 10
    start, end = running[0], running[-1]
    assert end - start < 50.0, (start, end)  # flat: no per-tick accumulation
    with capsys.disabled():
        print(f"\n  soak {DURATION:g} s: RSS {start:.0f} MB at 60 s -> {end:.0f} MB at {progress[-1][0]:.0f} s; "
              f"recorder {sum(int(c[1]) for c in counts)} received = written; trend (max |e| rad, ‖θ_f‖, ‖θ_g‖):")
        for lo, emax, tf, tg in trend:
            print(f"    {lo:5.0f}-{lo + 100:4.0f} s  {emax:.4f}  {tf:.3f}  {tg:.3f}")
        print("  " + next(line for line in stdout.splitlines() if line.startswith("RMS e, last half")))
