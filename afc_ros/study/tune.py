"""``python -m afc_ros.tune STUDY.yaml --out DIR``: tune a law's parameters with Optuna over a
study's conditions, on the study's engine (Dask), with Optuna's storage in a file.

The study file's ``study:`` section says the base scenario, the law (its first), the draws a
trial is judged on (``runs`` of them, the same draws for every trial) and the fixed values;
its ``tune:`` section says what to tune and how to judge (doc/studies.md, "Tuning")::

    tune:
      trials: 60
      seed: 0                                 # the sampler's
      nominal: true                           # also judge on the base scenario itself
      space:
        controller_node.afc.eta_f: {loguniform: [1.0, 500.0]}
        controller_node.lambda_gains: {uniform: [15.0, 60.0]}     # one value for every joint
        membership: {choice: {3 sets: {...}, 5 sets: {...}}}       # named options
      objective: {torque_penalty: 1.0e-6}     # + per N m of the largest max |u|
      constraints: {max_effort: 1118.0}       # N m; and no run may diverge
      start: [{controller_node.afc.eta_f: 30.0, ...}]   # points tried first (every dimension)

A trial's value is the worst joint's last-half RMS error, the largest over its runs, plus
``torque_penalty`` times the largest max |u|; a trial is feasible when no run diverged and
max |u| stayed within ``max_effort`` (Optuna's constrained TPE).  ``objective: {runs:
nominal}`` scores the nominal run alone (the draws then only constrain: a margin, not a
mean); ``relative_to: ct`` scores each joint's error over that law's on the same run of the
untuned base scenario (the value is the largest ratio: below 1 beats it on every joint);
``constraints: {tracked: true}`` also requires every run to track (max |e| over its last half
within the study's ``tracking_bound``, as the margin studies count it).  Trials run in parallel, one
per worker; the journal file ``DIR/optuna.journal`` keeps every finished trial, so running
the command again continues (a trial cut off by Ctrl-C is marked failed; the sampler
proposes a new one in its place).
``DIR/tuned.yaml`` is the base scenario with the best feasible trial's values.

Exit status: 0 done, 1 no feasible trial, 2 a bad file or argument, 130 interrupted.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import yaml

from ..core.simulate import ERROR_BOUND
from ..errors import ParameterError, StudyError
from . import sections
from .draws import Distribution, Setting, Settings, label, parse_distribution, parse_parameter, plain
from .spec import RunKey, Study, load_study, read_study_file, with_changes

JOURNAL = "optuna.journal"
SEARCHED = ("uniform", "loguniform", "integers", "choice")  # the draws' distributions that have bounds


@dataclass(frozen=True)
class Dimension:
    """One tuned parameter (``node.param``), or named options (each a set of parameters)."""

    name: str
    kind: str  # uniform, loguniform, integers, choice
    args: Tuple[Any, ...]  # bounds, or the option labels
    options: Dict[str, Settings]  # choice: label -> settings

    def suggest(self, trial) -> Any:
        if self.kind == "choice":
            return trial.suggest_categorical(self.name, list(self.args))
        if self.kind == "integers":
            return trial.suggest_int(self.name, int(self.args[0]), int(self.args[1]))
        return trial.suggest_float(self.name, float(self.args[0]), float(self.args[1]),
                                   log=self.kind == "loguniform")

    def point(self, value: Any) -> Any:
        """A ``start:`` point's value as the trial's (an option's label, for a choice of values
        also the value itself; a number within the bounds), or None if it is not this dimension's."""
        if self.kind == "choice":
            if isinstance(value, str) and value in self.options:
                return value
            chosen = label(plain(value))
            values_choice = all(len(o) == 1 and label(o[0].value) == lbl for lbl, o in self.options.items())
            return chosen if values_choice and chosen in self.options else None
        return value if Distribution(self.kind, self.args).holds(value) else None


@dataclass(frozen=True)
class Tuning:
    """A validated ``tune:`` section."""

    trials: int
    seed: int
    nominal: bool
    space: Tuple[Dimension, ...]
    torque_penalty: float
    max_effort: float  # N m; inf: unconstrained
    scored: str = "all"  # the runs the value is over: "all", or "nominal" (the draws only constrain)
    relative_to: Optional[str] = None  # a law: the value is over its errors on the untuned base scenario
    tracked: bool = False  # every run must track (the study's tracking_bound)
    start: Tuple[Tuple[Tuple[str, Any], ...], ...] = ()  # points the first trials try, in order

    @property
    def fingerprint(self) -> str:
        """What makes two tunings the same search (the number of trials aside)."""
        plan: Tuple[Any, ...] = (self.seed, self.nominal, self.space, self.torque_penalty, self.max_effort)
        if (self.scored, self.relative_to, self.tracked, self.start) != ("all", None, False, ()):
            plan += (self.scored, self.relative_to, self.tracked, self.start)  # older journals stay valid
        return hashlib.sha256(repr(plan).encode()).hexdigest()[:12]

    def scored_runs(self, rows: Sequence[Any]) -> Sequence[Any]:
        """The runs (in trial_runs' order) the value is over."""
        return rows[:1] if self.scored == "nominal" else rows


def load_tuning(path: Path, study: Study) -> Tuning:
    """The ``tune:`` section of the study file, checked: every key known and within its rule
    (sections.py), every dimension naming a parameter (draws.py: the draws' syntax), and both
    ends of each (every option) passing the scenario's rules."""
    doc = read_study_file(path)[1].get("tune")
    where = f"{path}: tune"
    if not isinstance(doc, dict):
        raise StudyError(f"{where}: expected a 'tune:' mapping (doc/studies.md, Tuning)")
    t = sections.read(sections.TuneSection, doc, where, sections.TUNE_MAPPINGS)
    objective = sections.read(sections.Objective, doc.get("objective"), f"{where}.objective")
    constraints = sections.read(sections.Constraints, doc.get("constraints"), f"{where}.constraints")
    if study.grid:
        raise StudyError(f"{path}: study.grid: a tuning has no grid (the tuner chooses the values); use tune.space")
    if not isinstance(doc.get("space"), dict) or not doc["space"]:
        raise StudyError(f"{where}.space: a mapping of the parameters to tune to their ranges")
    space = tuple(_dimension(str(name), spec, f"{where}.space.{name}") for name, spec in doc["space"].items())
    given = {(node, param): "study.set" for node, param, _ in study.fixed}
    for f in study.draws:
        given.update({pair: f"study.draws.{f.name}" for pair in f.parameters})
    for d in space:
        for option in d.options.values():
            for node, param, _ in option:
                if (node, param) in given:
                    raise StudyError(f"{where}.space.{d.name}: {node}.{param} is also given by {given[(node, param)]}"
                                     "; give it in one place")
    if objective.runs == "nominal" and not t.nominal:
        raise StudyError(f"{where}.objective.runs: nominal needs tune.nominal: true")
    if objective.relative_to == study.laws[0]:
        raise StudyError(f"{where}.objective.relative_to: another law than {study.laws[0]}, the tuned one")
    tuning = Tuning(t.trials, t.seed, t.nominal, space, objective.torque_penalty,
                    constraints.max_effort or math.inf, objective.runs, objective.relative_to or None,
                    constraints.tracked, _start(doc.get("start"), space, where))
    for d in tuning.space:  # each end (option) through the study's own checks
        for end in (d.args if d.kind == "choice" else d.args[:2]):
            try:
                load_checked(study, _settings(d, end))
            except StudyError as exc:
                raise StudyError(f"{where}.space.{d.name} at {end!r}: {exc}") from None
    return tuning


def _start(doc: Any, space: Sequence[Dimension], where: str) -> Tuple[Tuple[Tuple[str, Any], ...], ...]:
    """``start:``, a list of points (a value of every dimension: a known good set, so that a
    constrained search has a feasible trial to go on from)."""
    if doc is None:
        return ()
    if not isinstance(doc, list) or not all(isinstance(p, dict) for p in doc):
        raise StudyError(f"{where}.start: a list of points, each a mapping of every space dimension to its value")
    names = [d.name for d in space]
    points = []
    for i, point in enumerate(doc):
        if set(point) != set(names):
            raise StudyError(f"{where}.start[{i}]: give exactly the dimensions of space ({', '.join(names)}); "
                             f"got {', '.join(map(str, point))}")
        values = {d.name: d.point(point[d.name]) for d in space}
        for d in space:
            if values[d.name] is None:
                raise StudyError(f"{where}.start[{i}].{d.name}: {point[d.name]!r} is outside the space "
                                 f"({d.kind} {list(d.args)})")
        points.append(tuple((name, values[name]) for name in names))
    return tuple(points)


def _dimension(name: str, spec: Any, where: str) -> Dimension:
    """``NODE.PARAMETER: {uniform|loguniform|integers: [low, high]}``, ``NODE.PARAMETER: {choice:
    [values]}`` or ``LABEL: {choice: {option: {NODE.PARAMETER: value, ...}}}``: a study's draw
    syntax (draws.py), without ``normal`` (a search needs bounds)."""
    law, _ = parse_distribution(spec, where, allowed=SEARCHED)
    if law.options is not None:
        return Dimension(name, law.kind, law.args, dict(law.options))
    node, param = parse_parameter(name, where)
    if law.kind == "choice":  # values of one parameter, searched by their labels (Optuna's categories)
        options = {label(v): (Setting(node, param, v),) for v in law.args}
        return Dimension(name, law.kind, tuple(options), options)
    return Dimension(name, law.kind, law.args, {"": (Setting(node, param, None),)})


def _settings(d: Dimension, value: Any) -> Settings:
    """The parameter values a dimension's value stands for (a scalar for a per-joint
    parameter: the same for every joint)."""
    if d.kind == "choice":
        return d.options[value]
    ((node, param, _),) = d.options[""]
    return (Setting(node, param, value),)


def load_checked(study: Study, settings: Settings) -> Study:
    """The study with ``settings`` added to its fixed values, validated as the study's are."""
    from .spec import base_scenario

    base = base_scenario(study)
    fixed = _broadcast(study.fixed + tuple(settings), base)
    changes: Dict[str, Dict[str, Any]] = {}
    for node, param, value in fixed:
        changes.setdefault(node, {})[param] = value
    try:
        with_changes(base, changes)
    except ParameterError as exc:
        raise StudyError(str(exc)) from None
    return replace(study, fixed=fixed)


def _broadcast(fixed: Settings, base) -> Settings:
    """A scalar given to a per-joint array parameter: the same value for every joint."""
    out = []
    for node, param, value in fixed:
        current = base.values[node].get(param)
        if isinstance(current, (tuple, list)) and not isinstance(value, (tuple, list)):
            value = tuple([float(value)] * len(current))
        out.append(Setting(node, param, value))
    return tuple(out)


def trial_settings(tuning: Tuning, params: Dict[str, Any]) -> Settings:
    """The (node, parameter, value) a trial's values stand for."""
    return tuple(s for d in tuning.space for s in _settings(d, params[d.name]))


def nominal_study(study: Study, tuning: Tuning, params: Optional[Dict[str, Any]]) -> Study:
    """The base scenario itself with a trial's values (None: untuned; no fixed values, grid or
    draws): the run ``nominal`` judges, and what tuned.yaml holds."""
    settings = trial_settings(tuning, params) if params is not None else ()
    return replace(load_checked(replace(study, fixed=()), settings), grid=(), draws=())


def trial_runs(study: Study, tuning: Tuning, params: Optional[Dict[str, Any]],
               law: Optional[str] = None) -> List[Tuple[Study, RunKey]]:
    """The runs a trial is judged on, with the study's first law (or ``law``): the base
    scenario itself (``nominal``) and the study's draws (its fixed values, then the trial's;
    params None: the untuned runs)."""
    law = law or study.laws[0]
    runs = [(nominal_study(study, tuning, params), RunKey(law, 0, 0))] if tuning.nominal else []
    if study.draws or not tuning.nominal:
        settings = trial_settings(tuning, params) if params is not None else ()
        drawn = replace(load_checked(study, settings), grid=())
        runs += [(drawn, RunKey(law, 0, d)) for d in range(study.runs)]
    return runs


def reference_rows(study: Study, tuning: Tuning) -> List[Dict[str, Any]]:
    """``relative_to``'s runs (on a worker): the scored runs of trial_runs, with that law on the
    untuned base scenario (its gains as the scenario gives them: every law reads Λ and K0)."""
    from .runs import execute

    rows = []
    for run_study, key in tuning.scored_runs(trial_runs(study, tuning, None, tuning.relative_to)):
        rows += execute(run_study, [key])
    for r in rows:
        if r.get("diverged") or r.get("error"):
            raise StudyError(f"relative_to: {tuning.relative_to} does not track run {r['run_id']} of the base "
                             f"scenario ({r.get('message') or r.get('error')}): nothing to score against")
    return rows


def evaluate(study: Study, tuning: Tuning, params: Dict[str, Any],
             reference: Optional[Sequence[Dict[str, Any]]] = None) -> Dict[str, Any]:
    """Run one trial (on a worker): its value and constraints, and the nominal run's errors."""
    from .runs import execute

    rows = []
    for run_study, key in trial_runs(study, tuning, params):
        rows += execute(run_study, [key])
    result = judge(rows, tuning, reference)
    if tuning.nominal:
        result["nominal"] = {k: v for k, v in rows[0].items() if k.startswith(("rms_error_last_half:", "max_effort"))}
    return result


def _score(row: Dict[str, Any], reference: Optional[Dict[str, Any]]) -> float:
    """A run's worst-joint last-half RMS (a diverged or refused run: ERROR_BOUND on every joint),
    or with a reference run the largest ratio of a joint's to the reference's."""
    if reference is None:
        return row.get("worst_rms_error_last_half") or ERROR_BOUND
    prefix = "rms_error_last_half:"
    return max((row.get(k) or ERROR_BOUND) / v for k, v in reference.items() if k.startswith(prefix))


def judge(rows: Sequence[Dict[str, Any]], tuning: Tuning,
          reference: Optional[Sequence[Dict[str, Any]]] = None) -> Dict[str, Any]:
    """value = the largest score over the scored runs (_score) + torque_penalty * the largest
    max |u| of every run; constraints <= 0 when feasible: none diverged, max |u| within
    max_effort, and (``tracked``) every run tracked."""
    scored = tuning.scored_runs(rows)
    refs: Sequence[Optional[Dict[str, Any]]] = reference if reference is not None else [None] * len(scored)
    score = max(_score(r, ref) for r, ref in zip(scored, refs))
    worst = max((r.get("worst_rms_error_last_half") or ERROR_BOUND) for r in rows)
    effort = max((r.get("max_effort") or 0.0) for r in rows)
    diverged = sum(bool(r.get("diverged")) or bool(r.get("error")) for r in rows)
    over = effort - tuning.max_effort if math.isfinite(tuning.max_effort) else -1.0
    untracked = float(sum(not r.get("tracked") for r in rows)) if tuning.tracked else -1.0
    return {"value": score + tuning.torque_penalty * effort, "worst_rms": worst, "max_effort": effort,
            "diverged": diverged, "untracked": max(untracked, 0.0),
            "constraint": (float(diverged), over, untracked), "rows": len(rows)}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m afc_ros.tune", description=__doc__.split("\n\n")[0])
    p.add_argument("study", type=Path, help="study file with a tune: section (config/studies/paper_b_tune.yaml)")
    p.add_argument("--out", type=Path, required=True, help="directory: optuna.journal, tuned.yaml, trials.csv")
    p.add_argument("--trials", type=int, help="total trials (default: the file's)")
    p.add_argument("--workers", type=int, help="worker processes of the embedded cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler instead")
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = _parser().parse_args(argv)
    try:
        study = load_study(args.study)
        tuning = load_tuning(args.study, study)
        for name in ("trials", "workers"):
            value = getattr(args, name)
            if value is not None and value < 1:
                raise StudyError(f"--{name} must be at least 1, got {value}")
        if args.trials is not None:
            tuning = replace(tuning, trials=args.trials)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from . import engine

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        storage = JournalStorage(JournalFileBackend(str(args.out / JOURNAL)))
    except OSError as exc:
        print(f"error: --out {args.out}: {exc}", file=sys.stderr)
        return 2
    name = f"{study.name}:{study.fingerprint}:{tuning.fingerprint}"
    summaries = optuna.get_all_study_summaries(storage)
    others = [s.study_name for s in summaries if s.study_name != name]
    if others:
        print(f"error: {args.out / JOURNAL} holds another tuning ({others[0]}: the study or its tune: section "
              "changed since): use another --out", file=sys.stderr)
        return 2
    known = next((s.n_trials for s in summaries if s.study_name == name), 0)
    # constrained by each trial's set_constraint; seeded past the trials a resumed run has, or
    # its first random draws would repeat theirs
    sampler = optuna.samplers.TPESampler(seed=tuning.seed + known)
    tuner = optuna.create_study(study_name=name, storage=storage, sampler=sampler, direction="minimize",
                                load_if_exists=True)
    for point in tuning.start:  # once: a resumed tuning has them (or their results) already
        tuner.enqueue_trial(dict(point), skip_if_exists=True)
    for stale in tuner.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        tuner.tell(stale.number, state=optuna.trial.TrialState.FAIL)  # cut off by an interruption
    finished = (optuna.trial.TrialState.COMPLETE,)
    done = len(tuner.get_trials(deepcopy=False, states=finished))
    print(f"{study.name}: tuning {', '.join(d.name for d in tuning.space)} for {study.laws[0]}; {done} of "
          f"{tuning.trials} trials done; journal {args.out / JOURNAL}", file=sys.stderr)
    try:
        with engine.connect(args.workers, args.scheduler) as client:
            parallel = max(len(client.scheduler_info()["workers"]), 1)
            reference = None
            if tuning.relative_to:
                reference = client.submit(reference_rows, study, tuning, pure=False).result()
                print(f"scored against {tuning.relative_to} on the base scenario: " + "; ".join(
                    ", ".join(f"{k.split(':', 1)[1]} {v:.3g}" for k, v in r.items()
                              if k.startswith("rms_error_last_half:")) + f" rad ({r['run_id']})"
                    for r in reference), file=sys.stderr)
            _optimise(client, tuner, study, tuning, done, parallel, reference)
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (OSError, TimeoutError) as exc:
        print(f"error: cannot reach the cluster{f' at {args.scheduler}' if args.scheduler else ''}: {exc}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted: the finished trials are in {args.out / JOURNAL}; run again to go on", file=sys.stderr)
        return 130
    return _write_best(tuner, study, tuning, args.out)


def _optimise(client, tuner, study: Study, tuning: Tuning, done: int, parallel: int,
              reference: Optional[Sequence[Dict[str, Any]]]) -> None:
    """Keep ``parallel`` trials running (ask), tell each as it finishes, until ``trials``."""
    import optuna
    from distributed import as_completed

    running: Dict[Any, Any] = {}
    pending = as_completed()

    def ask() -> None:
        trial = tuner.ask()
        params = {d.name: d.suggest(trial) for d in tuning.space}
        future = client.submit(evaluate, study, tuning, params, reference, pure=False)
        running[future] = trial
        pending.add(future)

    asked = done
    while asked < tuning.trials and len(running) < parallel:
        ask()
        asked += 1
    for future in pending:
        trial = running.pop(future)
        try:
            result = future.result()
        except Exception as exc:  # the cluster gave up on it (KilledWorker), or a bug: a failed trial
            tuner.tell(trial, state=optuna.trial.TrialState.FAIL)
            print(f"trial {trial.number}: failed: {type(exc).__name__}: {exc}", file=sys.stderr)
            if asked < tuning.trials:
                ask()
                asked += 1
            continue
        for k in ("worst_rms", "max_effort", "diverged", "untracked", "nominal"):
            if k in result:
                trial.set_user_attr(k, result[k])
        trial.set_user_attr("constraint", list(result["constraint"]))
        for name, value in zip(("diverged", "max_effort", "untracked"), result["constraint"]):
            trial.set_constraint(name, value)
        tuner.tell(trial, result["value"])
        done += 1
        best = _best(tuner)
        untracked = f", {result['untracked']:.0f} did not track" if tuning.tracked else ""
        print(f"trial {trial.number}: {result['value']:.4g} (worst RMS {result['worst_rms']:.3g} rad, max |u| "
              f"{result['max_effort']:.0f} N m, {result['diverged']} diverged{untracked}); {done}/{tuning.trials}; "
              + (f"best {best.value:.4g} (trial {best.number})" if best else "none feasible yet"),
              file=sys.stderr)
        if asked < tuning.trials:
            ask()
            asked += 1


def _best(tuner):
    """The best feasible finished trial, or None."""
    import optuna

    feasible = [t for t in tuner.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
                if all(c <= 0.0 for c in t.user_attrs.get("constraint", (1.0,)))]
    return min(feasible, key=lambda t: t.value) if feasible else None


def _write_best(tuner, study: Study, tuning: Tuning, out: Path) -> int:
    from .export import exported_document

    best = _best(tuner)
    if best is None:
        print("no feasible trial: every trial diverged, exceeded max_effort"
              + (" or had a run that did not track" if tuning.tracked else ""), file=sys.stderr)
        return 1
    doc = exported_document(nominal_study(study, tuning, best.params), RunKey(study.laws[0], 0, 0))
    scored = (f"largest ratio of a joint's last-half RMS to {tuning.relative_to}'s" if tuning.relative_to
              else "worst joint's last-half RMS") + (" on the nominal run" if tuning.scored == "nominal" else "")
    if tuning.torque_penalty:
        scored += f" + {tuning.torque_penalty:g} per N m of max |u|"
    header = [f"# Tuned by python -m afc_ros.tune {study.path} (trial {best.number} of {len(tuner.trials)}):",
              f"# value {best.value:.4g} ({scored}); worst joint's last-half RMS {best.user_attrs['worst_rms']:.4g} "
              f"rad over its runs, max |u| {best.user_attrs['max_effort']:.0f} N m."]
    header += [f"#   {k}: {v}" for k, v in best.params.items()]
    nominal = best.user_attrs.get("nominal")
    if nominal:
        header.append("# this file's own run (" + f"{study.duration:g} s): " + ", ".join(
            f"{k} {v:.4g}" for k, v in nominal.items() if v is not None))
    path = out / "tuned.yaml"
    path.write_text("\n".join(header) + "\n" + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    columns = ["number", "value", "feasible", "worst_rms", "max_effort", "diverged", "untracked"]
    rows = [",".join(columns + [d.name for d in tuning.space])]
    for t in tuner.get_trials(deepcopy=False):
        if t.value is not None:
            feasible = all(c <= 0.0 for c in t.user_attrs.get("constraint", (1.0,)))
            rows.append(",".join(str(v) for v in (t.number, t.value, int(feasible), t.user_attrs.get("worst_rms"),
                                                  t.user_attrs.get("max_effort"), t.user_attrs.get("diverged"),
                                                  t.user_attrs.get("untracked"),
                                                  *(t.params.get(d.name) for d in tuning.space))))
    (out / "trials.csv").write_text("\n".join(rows) + "\n")
    print(f"best: trial {best.number}, value {best.value:.4g}: {best.params}\n{path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
