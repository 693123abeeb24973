"""``metrics.json`` and the printed tables: one format for the simulation, the ROS run and bag analysis."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..core.internals import SATURATED, known
from ..core.metrics import tracking_metrics
from ..core.simulate import SimResult
from .plots import figure_jobs, render

#: Controller internals whose value at the end of the run is reported (NaN-free: None if absent).
FINAL_INTERNALS = known(("theta_f_norm", "theta_g_norm", "delta", "min_sigma_g_hat", "theta_w_norm"))

_ROWS = (
    ("rms_error", "RMS e [rad]"),
    ("rms_error_last_half", "RMS e, last half [rad]"),
    ("max_error_last_half", "max |e|, last half [rad]"),
    ("rms_velocity_error", "RMS e' [rad/s]"),
    ("max_effort", "max |u| [N m]"),
)


def run_metrics(
    result: SimResult, *, controller: str, scenario: str, duration: float, joint_names: Sequence[str]
) -> Dict[str, Any]:
    """The metrics.json document of one run (THEORY §7 metrics plus run facts)."""
    doc: Dict[str, Any] = {
        "scenario": scenario,
        "controller": controller,
        "duration": duration,
        "simulated_time": float(result.t[-1] + (result.t[1] - result.t[0])) if len(result.t) > 1 else 0.0,
        "samples": int(len(result.t)),
        "joint_names": list(joint_names),
        "diverged": bool(result.diverged),
        "message": result.message,
        "wall_time_s": result.wall_time_s,
    }
    per_joint = tracking_metrics(result.t, result.q, result.dq, result.qd, result.dqd, result.u)
    doc.update({k: [v if math.isfinite(v) else None for v in vs] for k, vs in per_joint.items()})
    saturated = result.internals.get(SATURATED)
    # ~/state may come at a lower rate than the states (state_publish_rate): counts are over the
    # ticks that carry internals (internals_ticks), finals are the last value published
    doc["internals_ticks"] = int(np.isfinite(saturated).sum()) if saturated is not None else 0
    doc["saturated_ticks"] = int(np.nansum(saturated)) if saturated is not None else None  # effort_limit hits
    for name in FINAL_INTERNALS:
        series = result.internals.get(name)
        finite = series[np.isfinite(series)] if series is not None and series.ndim == 1 else np.empty(0)
        doc[name] = float(finite[-1]) if finite.size else None
    return doc


def write_runs(out: Optional[Path], name: str, joints: Sequence[str], runs: Sequence[Tuple[str, SimResult, Dict]],
               title_suffix: str = "", per_kind: Optional[bool] = None, cpus: int = 1) -> None:
    """One run: ``out/metrics.json`` + figures; several (or ``per_kind``: the run tool when it
    planned several and fewer finished): ``out/<controller>/`` each, overlays and
    ``out/summary.json`` in ``out``; the figures on ``cpus`` (plots.render).  Prints the table
    (and where the results are)."""
    per_kind = len(runs) > 1 if per_kind is None else per_kind
    if out is not None:
        jobs = []  # every run's figures, then the overlays, drawn together (plots.render)
        for kind, result, doc in runs:
            run_dir = out / kind if per_kind else out
            write_metrics(doc, run_dir)
            jobs += figure_jobs([(kind, result)], run_dir, f"{name} / {kind}{title_suffix}", joints)
        if len(runs) > 1:
            jobs += figure_jobs([(k, r) for k, r, _ in runs], out, f"{name}: " + " vs ".join(k for k, _, _ in runs)
                                + title_suffix, joints)
        render(jobs, cpus)
        if len(runs) > 1:
            (out / "summary.json").write_text(json.dumps([d for _, _, d in runs], indent=2, allow_nan=False) + "\n")
    print(format_table([d for _, _, d in runs]))
    for kind, result, _ in runs:
        if result.diverged:
            print(f"{name} / {kind}: {result.message}", file=sys.stderr)
    if out is not None:
        print(f"results in {out}/")


def write_metrics(doc: Mapping[str, Any], out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "metrics.json"
    path.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    return path


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


#: The side-by-side table has at most this many columns (controller × joint: the paper's arm
#: with its three laws); beyond, each law gets a block with one row per joint.
_SIDE_BY_SIDE = 6
_SHORT = ("RMS e", "RMS e, 2nd half", "max|e|, 2nd half", "RMS e'", "max |u|")  # the _ROWS, as column heads


def format_table(docs: Sequence[Mapping[str, Any]]) -> str:
    """The runs of one scenario side by side (columns: controller × joint), or for an arm of
    many joints one block per controller (rows: joints; columns: the metrics, units as in
    the side-by-side rows)."""
    if not docs:
        return ""
    joints = docs[0]["joint_names"]
    lines = [f"scenario {docs[0]['scenario']}, {docs[0]['duration']:g} s simulated"]
    if len(docs) * len(joints) <= _SIDE_BY_SIDE:
        headers = [f"{d['controller']}:{j}" for d in docs for j in joints]
        width = max(12, *(len(h) + 2 for h in headers))
        lines.append(f"{'':<28}" + "".join(f"{h:>{width}}" for h in headers))
        for key, label in _ROWS:
            cells = [_fmt(d[key][i]) if d[key] else "-" for d in docs for i in range(len(joints))]  # None -> "-"
            lines.append(f"{label:<28}" + "".join(f"{c:>{width}}" for c in cells))
    else:
        name_width = max(len(j) for j in joints) + 2
        for d in docs:
            lines.append(f"{d['controller']:<{name_width}}" + "".join(f"{h:>18}" for h in _SHORT)
                         + "   [rad, rad/s, N m]")
            for i, joint in enumerate(joints):
                cells = [_fmt(d[key][i]) if d[key] else "-" for key, _ in _ROWS]
                lines.append(f"  {joint:<{name_width - 2}}" + "".join(f"{c:>18}" for c in cells))
    for d in docs:
        state = "DIVERGED: " + d["message"] if d["diverged"] else "ok"
        if d.get("partial"):
            state += f"; PARTIAL record, metrics of {d['span_s'][0]:.3f}-{d['span_s'][1]:.3f} s only: " + "; ".join(
                d["partial"])
        finals = ", ".join(f"{n}={_fmt(d[n])}" for n in FINAL_INTERNALS if d.get(n) is not None)
        wall = d.get("wall_time_s")
        # the wall time unknown: say nothing about speed
        timing = f"; wall {wall:.2f} s ({d['simulated_time'] / wall:.1f}x real time)" if wall else ""
        lines.append(f"  {d['controller']}: {state}{timing}" + (f"; final {finals}" if finals else ""))
        lines += [f"    ERROR reported: {e}" for e in d.get("errors_reported", ()) if e not in d["message"]]
    return "\n".join(lines)
