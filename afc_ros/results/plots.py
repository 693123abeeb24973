"""PNG figures like the seed's Figs 1-6, for one run or several overlaid (afc vs pd vs ct).

* ``positions.png`` / ``velocities.png``: q, q' against the reference, one row per joint
  (seed Figs 1-2 and 4-5);
* ``efforts.png``: control inputs (seed Figs 3 and 6);
* ``errors.png``: tracking errors;
* ``internals.png``: the adaptive controller's δ, ‖θ_f‖, ‖θ_g‖, σ_min(Ĝ), Φ and ‖u_r‖.

Efforts and errors get a second column that starts after the initial transient, where
the curves the paper is about are visible at all; the first column shows the whole run.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from functools import partial
from pathlib import Path
from typing import Callable, List, Sequence, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from ..core.internals import known  # noqa: E402
from ..core.simulate import SimResult  # noqa: E402

Run = Tuple[str, SimResult]  # (label, samples)
Job = Callable[[], Path]  # draws and writes one figure

_TRANSIENT_S = 2.0


def write_figures(runs: Sequence[Run], out_dir: Path, title: str, joint_names: Sequence[str],
                  cpus: int = 1) -> List[Path]:
    """Write every figure for ``runs`` into ``out_dir`` (on ``cpus``: render); returns the paths."""
    return render(figure_jobs(runs, out_dir, title, joint_names), cpus)


def figure_jobs(runs: Sequence[Run], out_dir: Path, title: str, joint_names: Sequence[str]) -> List[Job]:
    """The figures of ``runs``, each a job that draws and writes it (``render`` runs them)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = [
        partial(_tracking, runs, out_dir / "positions.png", f"{title}: position tracking", joint_names, "q", "rad"),
        partial(_tracking, runs, out_dir / "velocities.png", f"{title}: velocity tracking", joint_names, "dq",
                "rad/s"),
        partial(_two_column, runs, out_dir / "efforts.png", f"{title}: control inputs", joint_names, _effort,
                "u [N m]"),
        partial(_two_column, runs, out_dir / "errors.png", f"{title}: tracking errors", joint_names, _error,
                "e = q_d − q [rad]"),
    ]
    adaptive = [(label, r) for label, r in runs if any(name in r.internals for name in ADAPTIVE)]
    if adaptive:
        labels = ", ".join(label for label, _ in adaptive)
        jobs.append(partial(_internals, adaptive, out_dir / "internals.png", f"{title}: internals of {labels}"))
    return jobs


_JOBS: List[Job] = []  # what the forked workers of render draw (inherited, nothing pickled but an index)


def render(jobs: Sequence[Job], cpus: int = 1) -> List[Path]:
    """Run the figure jobs (their results in order), on up to ``cpus`` of this process's CPUs.
    Matplotlib draws on one core, a tick label at a time: a 6-joint run's five figures take
    3-4 s, most of ``afc_ros.sim``'s start-up.  The workers are forks (the data and matplotlib
    already in memory), so only a caller that knows its process has no threads of its own
    (``own_cpus``: the offline tools; never one that has run ROS, whose DDS threads a fork would
    copy mid-lock) asks for more than one; with threads of Python's running it draws here."""
    global _JOBS
    workers = min(len(jobs), cpus)
    if workers < 2 or threading.active_count() > 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [job() for job in jobs]
    _JOBS = list(jobs)
    try:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            return pool.map(_draw, range(len(jobs)), chunksize=1)
    finally:
        _JOBS = []


def own_cpus() -> int:
    """The CPUs this process may run on (its affinity): what an offline tool draws on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _draw(index: int) -> Path:
    return _JOBS[index]()


def _effort(r: SimResult) -> np.ndarray:
    return r.u


def _error(r: SimResult) -> np.ndarray:
    return r.qd - r.q


#: Beyond this many joints the tracking figures are a grid of small plots, two per row.
_ONE_COLUMN = 3


def _tracking(runs: Sequence[Run], path: Path, title: str, joints: Sequence[str], which: str, unit: str) -> Path:
    """One panel per joint: a column for the paper's arm, a grid of two columns for more joints
    (seven joints read at a glance)."""
    cols = 1 if len(joints) <= _ONE_COLUMN else 2
    rows = -(-len(joints) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(9 if cols == 1 else 13, (3.0 if cols == 1 else 2.4) * rows),
                             sharex=True, squeeze=False)
    ref_t, ref = runs[0][1].t, (runs[0][1].qd if which == "q" else runs[0][1].dqd)
    for j, (ax, name) in enumerate(zip(axes.ravel(), joints)):
        ax.plot(ref_t, ref[:, j], "k--", lw=1.2, label="reference")
        for label, r in runs:
            ax.plot(r.t, (r.q if which == "q" else r.dq)[:, j], lw=1.0, label=label)
        ax.set_ylabel(f"{name} [{unit}]", fontsize=9 if cols > 1 else None)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(joints):]:
        ax.set_visible(False)  # an odd number of joints: the last cell stays empty
    _legend_above(axes[0, -1], 1 + len(runs))
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    if len(joints) % cols:
        axes[-2, -1].xaxis.set_tick_params(labelbottom=True)
        axes[-2, -1].set_xlabel("t [s]")
    return _save(fig, path, title)


def _legend_above(ax, n: int) -> None:
    """One row of entries just above the top panel, where it hides no curve."""
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=n, fontsize=8, frameon=False)


def _two_column(runs: Sequence[Run], path: Path, title: str, joints: Sequence[str], series, ylabel: str) -> Path:
    # each column one time axis (the whole run, after the transient): its ticks labelled once,
    # at the bottom (half the figure's drawing time is tick labels)
    fig, axes = plt.subplots(len(joints), 2, figsize=(12, 3.0 * len(joints)), squeeze=False, sharex="col")
    for j, name in enumerate(joints):
        for label, r in runs:
            y = series(r)[:, j]
            late = r.t >= _TRANSIENT_S
            axes[j, 0].plot(r.t, y, lw=0.9, label=label)
            axes[j, 1].plot(r.t[late], y[late], lw=0.9, label=label)
        axes[j, 0].set_ylabel(f"{name}: {ylabel}")
        axes[j, 0].set_title("whole run" if j == 0 else "", fontsize=9, loc="left")
        axes[j, 1].set_title(f"after t = {_TRANSIENT_S:g} s" if j == 0 else "", fontsize=9, loc="left")
        for ax in axes[j]:
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    _legend_above(axes[0, 1], len(runs))
    return _save(fig, path, title)


#: The internals figure's panels: the adaptive law's internal (core.internals), its label, log scale.
PANELS = tuple(zip(known(("delta", "phi", "theta_f_norm", "theta_g_norm", "min_sigma_g_hat", "u_r")),
                   ("δ", "Φ", "‖θ_f‖", "‖θ_g‖", "σ_min(Ĝ)", "‖u_r‖ [N m]"), (True, True, False, False, False, True)))
#: The same for afc's per-joint rule base (core.residual): norms over the joints where per joint.
RESIDUAL_PANELS = tuple(zip(known(("theta_w_norm", "rho", "u_w", "u_r", "u_model", "kappa")),
                            ("‖θ‖ [N m]", "‖ρ‖ [N m]", "‖ŵ‖, learned [N m]", "‖u_r‖ [N m]",
                             "‖u_model‖, nominal [N m]", "‖κ‖ [rad/s]"), (False, False, False, True, False, True)))
ADAPTIVE = known(("theta_f_norm", "theta_w_norm"))  # a run that has one is an adaptive law's (full grid, per joint)


def _internals(runs: Sequence[Run], path: Path, title: str) -> Path:
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    panels = PANELS if ADAPTIVE[0] in runs[0][1].internals else RESIDUAL_PANELS
    for ax, (key, label, log) in zip(axes.ravel(), panels):
        for run_label, r in runs:
            y = r.internals[key]
            y = np.linalg.norm(y, axis=1) if y.ndim == 2 else y
            if log:
                y = np.where(y > 0, y, np.nan)
            shown = np.isfinite(y)  # ~/state may come at a lower rate than the states (state_publish_rate)
            ax.plot(r.t[shown], y[shown], lw=0.9, label=run_label)
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    return _save(fig, path, title)


#: The margins of every figure [inches]: the y labels and tick labels on the left, the title and
#: the legend above; fixed rather than tight_layout's, which draws the whole figure once more to
#: measure it (half of a figure's time, seconds per run).
_MARGINS = {"left": 1.0, "right": 0.25, "top": 0.75, "bottom": 0.55}


def _save(fig, path: Path, title: str) -> Path:
    fig.suptitle(title)
    width, height = fig.get_size_inches()
    fig.subplots_adjust(left=_MARGINS["left"] / width, right=1.0 - _MARGINS["right"] / width,
                        top=1.0 - _MARGINS["top"] / height, bottom=_MARGINS["bottom"] / height,
                        hspace=0.3, wspace=0.2)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
