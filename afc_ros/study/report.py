"""What a study's results table says: ``DIR/report.md``, ``DIR/summary.json`` and figures.

* per law: how many runs tracked (max |e| over the last half within the study's
  tracking_bound on every joint), how many diverged, the spread of the worst joint's
  last-half RMS error;
* ``errors.png``: box plots of the last-half RMS error per joint and law (runs that
  diverged are counted in the labels: they have no last half); ``histograms.png``;
* the worst runs of each law with their draws, ready for ``--export``;
* a gain study (a grid): ``map_<law>.png``, the median worst-joint error over the (one or)
  two ``map`` factors (one panel per combination of the other grid factors' options, the
  first six), cells where a run diverged marked;
* margins: along each grid factor, in the order its options are listed, how far each law
  tracks in every run before the first option where one does not (a sweep to failure: the
  delay margin of a latency grid), ``margins.png`` the share tracked per option.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import matplotlib.ticker as ticker  # noqa: E402
import numpy as np  # noqa: E402

from .store import read_rows  # noqa: E402

WORST = 5  # worst runs listed per law
_PANELS = 6  # at most this many panels of a gain map


def _joints(rows: Sequence[Mapping[str, Any]]) -> List[str]:
    prefix = "rms_error_last_half:"
    return [c[len(prefix):] for c in rows[0] if c.startswith(prefix)] if rows else []


def _law_summary(rows: Sequence[Mapping[str, Any]], joints: Sequence[str]) -> Dict[str, Any]:
    worst = np.array([r["worst_rms_error_last_half"] for r in rows if r["worst_rms_error_last_half"] is not None])
    n = len(rows)
    out: Dict[str, Any] = {
        "runs": n,
        "tracked": sum(bool(r["tracked"]) for r in rows),
        "diverged": sum(bool(r["diverged"]) for r in rows),
        "refused": sum(bool(r.get("error")) for r in rows),
        "tracked_fraction": sum(bool(r["tracked"]) for r in rows) / n if n else None,
    }
    for q, name in ((50, "median"), (90, "p90")):
        out[f"worst_rms_error_last_half_{name}"] = float(np.percentile(worst, q)) if worst.size else None
    out["worst_rms_error_last_half_max"] = float(worst.max()) if worst.size else None
    for j in joints:
        v = [r[f"rms_error_last_half:{j}"] for r in rows if r[f"rms_error_last_half:{j}"] is not None]
        out[f"rms_error_last_half_median:{j}"] = float(np.median(v)) if v else None
    efforts = [r["max_effort"] for r in rows if r["max_effort"] is not None]
    out["max_effort_median"] = float(np.median(efforts)) if efforts else None
    return out


def _badness(row: Mapping[str, Any]) -> Tuple[float, float]:
    """Sort key, worst first: refused, then diverged (earliest first), then the largest error."""
    if row.get("error"):
        return (3.0, 0.0)
    if row["diverged"]:
        return (2.0, -(row["diverged_at"] or 0.0))
    return (1.0, row["worst_rms_error_last_half"] or 0.0)


def write_report(out_dir: Path) -> Path:
    """Write the report of the table in ``out_dir``; returns report.md's path."""
    facts, rows = read_rows(out_dir)
    laws = json.loads(facts.get("laws", "[]")) or sorted({r["law"] for r in rows})
    grid = json.loads(facts.get("grid", "[]"))
    axes = json.loads(facts.get("map", "[]"))
    joints = _joints(rows)
    by_law = {law: [r for r in rows if r["law"] == law] for law in laws}
    summary = {law: _law_summary(rs, joints) for law, rs in by_law.items() if rs}
    (out_dir / "summary.json").write_text(json.dumps({"study": facts.get("path"), "laws": summary}, indent=2) + "\n")
    for old in (*out_dir.glob("map_*.png"), out_dir / "errors.png", out_dir / "histograms.png",
                out_dir / "margins.png"):
        old.unlink(missing_ok=True)  # an earlier report's: this one may draw fewer
    figures = []
    if any(r["worst_rms_error_last_half"] is not None for r in rows):
        figures += [_box_plots(by_law, joints, out_dir / "errors.png", facts.get("name", "")),
                    _histograms(by_law, joints, out_dir / "histograms.png", facts.get("name", ""))]
    if axes:
        figures += [_gain_map(rs, law, grid, axes, out_dir / f"map_{law}.png") for law, rs in by_law.items() if rs]
    margins = {f["name"]: {law: margin(rs, f, grid) for law, rs in by_law.items() if rs} for f in grid
               if len(f["labels"]) > 1}
    if margins:
        figures.append(_margin_plot(by_law, grid, margins, out_dir / "margins.png"))
    lines = [f"# Study {facts.get('name', '')}", "",
             f"Study file `{facts.get('path')}`, base scenario `{facts.get('scenario')}`; "
             f"{len(rows)} runs in `{out_dir / 'results.sqlite'}`.",
             f"Tracked: not diverged and max |e| over the last half ≤ {facts.get('tracking_bound')} rad on every "
             "joint.", "",
             "| law | runs | tracked | diverged | refused | worst joint's last-half RMS: median | 90 % | max | "
             "median max \\|u\\| |", "|---|---|---|---|---|---|---|---|---|"]
    for law, s in summary.items():
        lines.append(f"| {law} | {s['runs']} | {s['tracked']} ({100 * s['tracked_fraction']:.1f} %) | "
                     f"{s['diverged']} | {s['refused']} | {_g(s['worst_rms_error_last_half_median'])} | "
                     f"{_g(s['worst_rms_error_last_half_p90'])} | {_g(s['worst_rms_error_last_half_max'])} | "
                     f"{_g(s['max_effort_median'], 4)} |")
    if margins:
        lines += ["", "## Margins", "",
                  "Along each grid factor, in its listed order: the last option at which every run of the law "
                  "tracked, with every option before it; then the first at which one did not ('all' when none "
                  "failed).  With other grid factors, each of their options counts as a run here.", "",
                  "| factor | " + " | ".join(by_law) + " |", "|---|" + "---|" * len(by_law)]
        for name, per_law in margins.items():
            lines.append(f"| {name} | " + " | ".join(_margin_cell(per_law.get(law)) for law in by_law) + " |")
        summary_doc = json.loads((out_dir / "summary.json").read_text())
        summary_doc["margins"] = margins
        (out_dir / "summary.json").write_text(json.dumps(summary_doc, indent=2) + "\n")
    lines += ["", "## Worst runs", "",
              "Reproduce one with `python -m afc_ros.study STUDY --out DIR --export RUN_ID`, then "
              "`python -m afc_ros.sim DIR/exported/RUN_ID.yaml`.", ""]
    factor_names = [c for c in (rows[0] if rows else {}) if c.startswith("factor:")]
    for law, rs in by_law.items():
        lines.append(f"{law}:")
        for r in sorted(rs, key=_badness, reverse=True)[:WORST]:
            what = (f"refused: {r['error']}" if r.get("error") else r["message"] if r["diverged"]
                    else f"worst last-half RMS {_g(r['worst_rms_error_last_half'])} rad, max |u| "
                    f"{_g(r['max_effort'], 4)} N m")
            factors = ", ".join(f"{c[len('factor:'):]} = {_cell(r[c])}" for c in factor_names)
            lines.append(f"- `{r['run_id']}` (draw {r['draw']}, seed {r['seed']}): {what}; {factors}")
        lines.append("")
    if figures:
        lines += ["## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figures]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def margin(rows: Sequence[Mapping[str, Any]], factor: Mapping[str, Any], grid: Sequence[Mapping[str, Any]]
           ) -> Dict[str, Any]:
    """A law's sweep along ``factor``: the share of its runs tracked at each option (listed
    order), the last option before the first one where a run did not track (None: it failed at
    the first), and that first failing option (None: none failed)."""
    labels = list(factor["labels"])
    shares = []
    for label in labels:
        cell = [r for r in rows if str(r[f"factor:{factor['name']}"]) == label]
        shares.append(sum(bool(r["tracked"]) for r in cell) / len(cell) if cell else None)
    failing = next((i for i, s in enumerate(shares) if s is not None and s < 1.0), None)
    return {"options": labels, "tracked_share": shares,
            "tracks_up_to": labels[failing - 1] if failing else (labels[-1] if failing is None else None),
            "first_failing": labels[failing] if failing is not None else None}


def _margin_cell(m: Any) -> str:
    if not m:
        return "–"
    if m["first_failing"] is None:
        return f"all (to {m['tracks_up_to']})"
    return f"{m['tracks_up_to'] if m['tracks_up_to'] is not None else 'none'} (fails at {m['first_failing']})"


def _margin_plot(by_law: Mapping[str, list], grid: Sequence[Mapping[str, Any]], margins: Mapping[str, Any],
                 path: Path) -> Path:
    """The share of each law's runs tracked per option, one panel per swept factor."""
    names = list(margins)
    fig, panels = plt.subplots(1, len(names), figsize=(5.5 * len(names), 3.8), squeeze=False)
    for ax, name in zip(panels[0], names):
        for law, m in margins[name].items():
            shares = [np.nan if s is None else 100.0 * s for s in m["tracked_share"]]
            ax.plot(range(len(shares)), shares, marker="o", label=law)
        labels = next(f["labels"] for f in grid if f["name"] == name)
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=8)
        ax.set_ylim(-5, 105)
        ax.set_ylabel("runs tracked [%]")
        ax.set_xlabel(name)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Sweeps to failure: the share of runs that tracked")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _g(v: Any, digits: int = 3) -> str:
    if v is None:
        return "-"
    return f"{v:.{digits}g}" if isinstance(v, float) else str(v)


def _cell(v: Any) -> str:
    """A factor's cell: a JSON array (a per-joint value) with each number to 3 digits."""
    if isinstance(v, str) and v.startswith("["):
        try:
            return "[" + ", ".join(_g(float(x)) for x in json.loads(v)) + "]"
        except (ValueError, TypeError):
            return v
    return _g(v)


def _finite_column(rows: Sequence[Mapping[str, Any]], column: str) -> np.ndarray:
    return np.array([r[column] for r in rows if r[column] is not None and r[column] > 0.0])


def _panels(n: int, height: float):
    """A figure of ``n`` panels, at most three per row (six joints stay readable)."""
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols + 0.8, height * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes.flat[:n]


def _box_plots(by_law: Mapping[str, list], joints: Sequence[str], path: Path, title: str) -> Path:
    fig, axes = _panels(len(joints), 4.2)
    for ax, joint in zip(axes, joints):
        data, labels = [], []
        for law, rows in by_law.items():
            values = _finite_column(rows, f"rms_error_last_half:{joint}")
            lost = sum(bool(r["diverged"]) for r in rows)
            data.append(values if values.size else np.array([np.nan]))
            labels.append(f"{law}\n{lost} diverged" if lost else law)
        ax.boxplot(data, showfliers=True)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.set_yscale("log")
        ax.set_title(joint)
        ax.set_ylabel("RMS e over the last half [rad]")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{title}: tracking error per run")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _histograms(by_law: Mapping[str, list], joints: Sequence[str], path: Path, title: str) -> Path:
    fig, axes = _panels(len(joints), 3.8)
    for ax, joint in zip(axes, joints):
        columns = {law: _finite_column(rows, f"rms_error_last_half:{joint}") for law, rows in by_law.items()}
        every = np.concatenate([v for v in columns.values() if v.size]) if any(v.size for v in columns.values()) \
            else np.array([1e-3])
        bins = np.logspace(math.log10(every.min()), math.log10(every.max()) + 1e-9, 30)
        for law, values in columns.items():
            if values.size:
                ax.hist(values, bins=bins, alpha=0.5, label=law)
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(ticker.NullFormatter())  # the decades only: minor labels overlap
        ax.yaxis.set_major_locator(ticker.MaxNLocator(integer=True))
        ax.set_xlabel("RMS e over the last half [rad]")
        ax.set_ylabel("runs")
        ax.set_title(joint)
        ax.legend()
    fig.suptitle(f"{title}: distribution of the tracking error")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _ink(image, value: float) -> str:
    """Black on the colour map's light half (and on grey), white on its dark half."""
    if not math.isfinite(value):
        return "black"
    r, g, b, _ = image.cmap(image.norm(math.log10(value)))
    return "black" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "white"


def _gain_map(rows: Sequence[Mapping[str, Any]], law: str, grid: Sequence[Mapping[str, Any]],
              axes: Sequence[str], path: Path) -> Path:
    """Median worst-joint last-half RMS per cell of the two ``axes`` factors, one panel per
    combination of the other grid factors' options; a cell where a run diverged shows how
    many, a cell where every run did is grey."""
    labels = {f["name"]: f["labels"] for f in grid}
    x_name, y_name = axes[0], axes[1] if len(axes) > 1 else None
    others = [f["name"] for f in grid if f["name"] not in axes]
    combos = sorted({tuple(r[f"factor:{o}"] for o in others) for r in rows}, key=lambda c: [
        labels[o].index(v) if v in labels[o] else 0 for o, v in zip(others, c)])[:_PANELS]
    fig, panels = plt.subplots(1, max(len(combos), 1), figsize=(5.2 * max(len(combos), 1), 4.4), squeeze=False)
    xs, ys = labels[x_name], labels[y_name] if y_name else ["all"]
    every = [r["worst_rms_error_last_half"] for r in rows if r["worst_rms_error_last_half"]]
    scale = dict(vmin=math.log10(min(every)), vmax=math.log10(max(every))) if every else {}  # one for every panel
    for ax, combo in zip(panels[0], combos):
        value = np.full((len(ys), len(xs)), np.nan)
        lost = np.zeros((len(ys), len(xs)), dtype=int)
        count = np.zeros((len(ys), len(xs)), dtype=int)
        for iy, y in enumerate(ys):
            for ix, x in enumerate(xs):
                cell = [r for r in rows if str(r[f"factor:{x_name}"]) == x
                        and (y_name is None or str(r[f"factor:{y_name}"]) == y)
                        and tuple(r[f"factor:{o}"] for o in others) == combo]
                count[iy, ix] = len(cell)
                lost[iy, ix] = sum(bool(r["diverged"]) or bool(r.get("error")) for r in cell)
                good = [r["worst_rms_error_last_half"] for r in cell if r["worst_rms_error_last_half"] is not None]
                if good:
                    value[iy, ix] = float(np.median(good))
        shown = np.ma.masked_invalid(np.log10(value))
        cmap = plt.get_cmap("viridis").with_extremes(bad="0.75")
        image = ax.imshow(shown, cmap=cmap, origin="lower", aspect="auto", **scale)
        for iy in range(len(ys)):
            for ix in range(len(xs)):
                text = "diverged" if count[iy, ix] and lost[iy, ix] == count[iy, ix] else (
                    f"{value[iy, ix]:.2g}" if math.isfinite(value[iy, ix]) else "")
                if 0 < lost[iy, ix] < count[iy, ix]:
                    text += f"\n× {lost[iy, ix]}/{count[iy, ix]} diverged"
                ax.text(ix, iy, text, ha="center", va="center", fontsize=7, color=_ink(image, value[iy, ix]))
        ax.set_xticks(range(len(xs)), xs, rotation=30, ha="right", fontsize=8)
        ax.set_yticks(range(len(ys)), ys, fontsize=8)
        ax.set_xlabel(x_name)
        ax.set_ylabel(y_name or "")
        ax.set_title(", ".join(f"{o} = {v}" for o, v in zip(others, combo)) or law, fontsize=9)
        fig.colorbar(image, ax=ax, label="log10 median worst-joint RMS e, last half [rad]")
    fig.suptitle(f"{law}: tracking error over {x_name}" + (f" and {y_name}" if y_name else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
