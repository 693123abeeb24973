"""A recorded run read back: the per-tick samples of a bag rebuilt from its topics, checked
for completeness, and its metrics (what ``python -m afc_ros.analyze`` writes, and what
afc_ros.run and the tests read).

Samples, per control tick k (t_k = k * step):
* state x_k: the first well-formed JointState stamped t_k on ``joint_states``, by the rules
  the nodes apply live (afc_ros.protocol.messages; what they refuse is counted in
  ``rejected_messages``); a later, different one with the same stamp is counted in
  ``conflicting_states``, not used;
* reference: the /reference point at t_k (points are header stamp + time_from_start);
* effort u_k: the effort the plant reports with state k+1, the torque it applied over
  [t_k, t_k+1) (the command topic carries no stamp, so this is the exact pairing);
* internals: the controller's ``controller_node/state`` entries stamped t_k.
A run that diverged is cut where the offline rule (``core.simulate.divergence``) cuts it.
Every ERROR a node reported on /diagnostics is listed in ``errors_reported`` (a controller
trip, a plant whose simulation diverged, a recorder that lost messages); one from the loop
itself (controller or plant) also flags the run as diverged, samples kept.  ``metrics.json``
carries every node's last /diagnostics report (``final_diagnostics``).

Before computing, each bag is checked (``BagRun.completeness``): a record that starts after
t = 0, ends before its recorded duration (without a fault that ended the run), misses states
in between, has states without a reference sample or lost messages is
refused with one line saying what is missing, unless ``--allow-partial``; then the metrics
cover the part that is there and say so (``span_s``, ``partial``), as does the table.
"""


from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from ..bag import coverage, reader
from ..core.internals import label_problem
from ..core.simulate import SimResult, divergence
from ..core.timing import NS_PER_S, seconds_to_ns
from ..errors import PartialRecord, Rejected
from ..protocol.messages import LabelledArray, joint_state_sample, trajectory_to_sampled
from ..protocol.status import LOOP_STATUSES, Status, topic_counters
from .report import run_metrics, write_runs

STATE_TYPE = "sensor_msgs/msg/JointState"
REFERENCE_TYPE = "trajectory_msgs/msg/JointTrajectory"
ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
DIAGNOSTICS_TYPE = "diagnostic_msgs/msg/DiagnosticArray"
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


@dataclass(frozen=True)
class RunFacts:
    """What the run tool knows of a run, recorded in the bag's custom data (metadata.yaml).

    Typed here, strings there (rosbag2's custom_data maps str to str), written and read only
    through this class, so a field read under a wrong name fails at import, not as a NaN in
    metrics.json.  A bag recorded without the run tool (recorder_node alone, ros2 bag record)
    has none: the analysis then infers the joints and the step from the messages.
    """

    scenario: str
    controller: str
    mode: str
    duration: float  # simulated seconds the run was to last
    step_size: float  # the plant's step [s]
    joint_names: Tuple[str, ...]
    scenario_file: str = ""
    params_files: Tuple[str, ...] = ()
    wall_time_s: Optional[float] = None  # how long the run took, written when it ended

    def to_custom_data(self) -> Dict[str, str]:
        data = {"scenario": self.scenario, "controller": self.controller, "mode": self.mode,
                "duration": repr(self.duration), "step_size": repr(self.step_size),
                "joint_names": ",".join(self.joint_names), "scenario_file": self.scenario_file,
                "params_files": ",".join(self.params_files)}
        if self.wall_time_s is not None:
            data["wall_time_s"] = repr(self.wall_time_s)
        return data

    @classmethod
    def from_custom_data(cls, data: Mapping[str, str], bag: Path) -> Optional["RunFacts"]:
        """None for a bag without the run tool's facts; BagError for facts that are there but
        incomplete or malformed (a bag written by another version, or edited)."""
        if "duration" not in data:
            return None
        try:
            wall = data.get("wall_time_s")
            return cls(scenario=data["scenario"], controller=data["controller"], mode=data["mode"],
                       duration=float(data["duration"]), step_size=float(data["step_size"]),
                       joint_names=tuple(j for j in data["joint_names"].split(",") if j),
                       scenario_file=data.get("scenario_file", ""),
                       params_files=tuple(f for f in data.get("params_files", "").split(",") if f),
                       wall_time_s=None if wall is None else float(wall))
        except (KeyError, ValueError) as exc:
            raise reader.BagError(f"{bag}: the run facts in metadata.yaml are incomplete or malformed: {exc}") from None


@dataclass(frozen=True)
class Completeness:
    """What a bag holds of its run, checked before any metric: a bag that silently lacks the
    transient would report the calm part as the whole run."""

    first_s: float  # stamp of the first and the last state on the control grid
    last_s: float
    problems: Tuple[str, ...]  # empty: complete from t = 0, no gap, a reference for every state, nothing lost

    @property
    def complete(self) -> bool:
        return not self.problems

    def describe(self) -> str:
        return "; ".join(self.problems)


def _spans(holes: Sequence[Tuple[int, int]], step_ns: int) -> str:
    """``0.257-0.300 s`` for the (first, last) missing ticks of each hole, the first three."""
    return ", ".join(f"{a * step_ns / NS_PER_S:.3f}-{b * step_ns / NS_PER_S:.3f} s" for a, b in holes[:3]) + (
        ", ..." if len(holes) > 3 else "")


class BagRun:
    """The samples of one recorded run, and what its recorder said about it."""

    def __init__(self, bag: Path) -> None:
        self.bag = Path(bag)
        with reader.BagReader(self.bag) as recorded:
            self.facts = RunFacts.from_custom_data(recorded.custom_data, self.bag)
            self._coverage = recorded.custom_data.get("coverage")  # the recorder's, written at close
            topics = {name: t.type for name, t in recorded.topics.items()}
            # behind a robot interface the states are what the robot measured; the plant's truth, if
            # recorded, is what the metrics are of
            self.state_topic, self.truth_topic = reader.pick_states(topics, STATE_TYPE, self.bag)
            self.reference_topic = reader.pick_topic(topics, REFERENCE_TYPE, "/reference", self.bag)
            self.internals_topic = reader.pick_topic(topics, ARRAY_TYPE, "controller_node/state", self.bag,
                                                     required=False)
            self.diagnostics_topic = reader.pick_topic(topics, DIAGNOSTICS_TYPE, "/diagnostics", self.bag,
                                                       required=False)
            self.joints: List[str] = list(self.facts.joint_names) if self.facts else []
            self.states: Dict[int, Tuple[Tuple[float, ...], Tuple[float, ...]]] = {}  # t_ns -> (x, effort)
            self.truths: Dict[int, Tuple[float, ...]] = {}  # t_ns -> the simulated x (a robot interface's run)
            self.references: Dict[int, Tuple[Tuple[float, ...], Tuple[float, ...]]] = {}  # t_ns -> (q, dq)
            self.internals: Dict[int, Dict[str, float]] = {}
            self.conflicts = 0  # states whose stamp an earlier, different state had
            self.rejected: Counter = Counter()  # messages the nodes' rules refuse, per topic and reason
            self.health: Dict[str, Dict[str, str]] = {}  # status name -> its last level, message, values
            self.errors: List[Tuple[str, str]] = []  # (status name, message) each time a status entered ERROR
            read = {self.state_topic: self._state, self.truth_topic: self._truth, self.reference_topic: self._reference,
                    self.internals_topic: self._internal, self.diagnostics_topic: self._diagnostics}
            for m in recorded.decoded([t for t in read if t]):
                read[m.topic](m.msg)
        if not self.states:
            raise reader.BagError(f"{self.bag}: {self.state_topic} has no usable message")

    def _joints(self, names: Sequence[str]) -> List[str]:
        """The arm's joints: from the recorder's facts, else the first message's names."""
        if not self.joints:
            self.joints = list(names)
        return self.joints

    def _state(self, msg: Any) -> None:
        try:  # the nodes' rules (afc_ros.protocol.messages): what the controller refuses live is not a sample here
            s = joint_state_sample(msg, self._joints(msg.name))
        except Rejected as exc:
            self.rejected[f"joint_states: {exc}"] += 1
            return
        if s.t_ns in self.states:
            # The plant re-sends a state unchanged while it waits; anything else with a known stamp
            # is another publisher (or a bad replay): the first state of a stamp stands, and counts.
            self.conflicts += self.states[s.t_ns] != (s.x, s.effort)
            return
        self.states[s.t_ns] = (s.x, s.effort)

    def _truth(self, msg: Any) -> None:
        try:
            s = joint_state_sample(msg, self._joints(msg.name))
        except Rejected as exc:
            self.rejected[f"ground_truth: {exc}"] += 1
            return
        self.truths.setdefault(s.t_ns, s.x)

    def _reference(self, msg: Any) -> None:
        try:
            trajectory = trajectory_to_sampled(msg, self._joints(msg.joint_names))
        except Rejected as exc:
            self.rejected[f"reference: {exc}"] += 1
            return
        for t_ns, sample in trajectory.points():  # a newer message overrides a point, as the controller's buffer does
            self.references[t_ns] = (sample.q, sample.dq)

    def _internal(self, msg: Any) -> None:
        try:
            values = LabelledArray.parse(msg)
            problem = next(filter(None, (label_problem(k) for k in values if k != "t")), "")
            if problem:  # a misspelt or foreign label would become a NaN series: refused, counted
                raise Rejected(problem)
        except Rejected as exc:
            self.rejected[f"internals: {exc}"] += 1
            return
        self.internals[seconds_to_ns(values.pop("t"))] = values

    def _diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            level = status.level if isinstance(status.level, int) else int.from_bytes(status.level, "little")
            name = LEVELS.get(level, str(level))
            if name == "ERROR" and (status.name not in self.health or self.health[status.name]["level"] != "ERROR"):
                self.errors.append((status.name, status.message))
            self.health[status.name] = {"level": name, "message": status.message,
                                        **{kv.key: kv.value for kv in status.values}}

    def step_ns(self) -> int:
        """The control period: from the recorder's facts, else the most common stamp spacing."""
        if self.facts:
            return seconds_to_ns(self.facts.step_size)
        stamps = np.array(sorted(self.states), dtype=np.int64)
        if len(stamps) < 2:
            raise reader.BagError(f"{self.bag}: fewer than two states, no step to infer")
        values, counts = np.unique(np.diff(stamps), return_counts=True)
        return int(values[np.argmax(counts)])

    def result(self, wall_time_s: Optional[float] = None) -> SimResult:
        """Per-tick samples; ticks whose state, next state (the effort) or reference is missing
        are left out, a divergence cuts the run as offline.  ``wall_time_s``: how long the
        run took, if known (the run tool records it)."""
        step = self.step_ns()
        n = int(round(self.facts.duration * NS_PER_S / step)) if self.facts else None
        ticks = sorted(t // step for t in self.states if t % step == 0)
        ticks = [k for k in ticks if (k + 1) * step in self.states and k * step in self.references
                 and (n is None or k < n) and (not self.truths or k * step in self.truths)]
        m = len(self.joints)
        measured = np.array([self.states[k * step][0] for k in ticks], dtype=float).reshape(len(ticks), 2 * m)
        x = (np.array([self.truths[k * step] for k in ticks], dtype=float).reshape(len(ticks), 2 * m)
             if self.truths else measured)
        u = np.array([self.states[(k + 1) * step][1] for k in ticks], dtype=float).reshape(len(ticks), m)
        qd = np.array([self.references[k * step][0] for k in ticks], dtype=float).reshape(len(ticks), m)
        dqd = np.array([self.references[k * step][1] for k in ticks], dtype=float).reshape(len(ticks), m)
        diverged, message, keep = False, "", len(ticks)
        for i in range(len(ticks)):
            reason, finite = divergence(x[i], u[i], qd[i])
            if reason:
                diverged, message = True, f"diverged at t = {ticks[i] * step / NS_PER_S:.3f} s: {reason}"
                keep = i + 1 if finite else i
                break
        ticks = ticks[:keep]
        loop_errors = self._loop_errors()
        if loop_errors and not diverged:  # the nodes saw what the samples may not show (yet)
            diverged, message = True, "ERROR on /diagnostics: " + "; ".join(loop_errors)
        return SimResult(t=np.array([k * step / NS_PER_S for k in ticks]), x=x[:keep], qd=qd[:keep], dqd=dqd[:keep],
                         u=u[:keep], internals=self._internal_series([k * step for k in ticks]),
                         seen=measured[:keep] if self.truths else None,
                         diverged=diverged, message=message, wall_time_s=wall_time_s)

    def _internal_series(self, stamps: Sequence[int]) -> Dict[str, np.ndarray]:
        """``{"kappa.0": ..., "kappa.1": ...}`` per tick -> ``{"kappa": (N, 2)}``; NaN where missing."""
        names = sorted({name for v in self.internals.values() for name in v})
        flat = {name: np.array([self.internals.get(t, {}).get(name, math.nan) for t in stamps]) for name in names}
        out: Dict[str, np.ndarray] = {}
        for base in sorted({name.split(".")[0] for name in names}):
            parts = sorted((n for n in names if n.split(".")[0] == base),
                           key=lambda n: int(n.split(".")[1]) if "." in n else -1)
            out[base] = flat[base] if parts == [base] else np.stack([flat[p] for p in parts], axis=1)
        return out

    def completeness(self) -> Completeness:
        """Missing start (the first state after t = 0), a missing end (the last state before
        the recorded duration, unless the loop reported a fault), states missing in between,
        states without a reference sample, and messages the recorder lost or did not write."""
        step = self.step_ns()
        ticks = sorted(t // step for t in self.states if t % step == 0)
        if not ticks:
            raise reader.BagError(f"{self.bag}: no state on the control grid ({step / 1e6:g} ms)")
        problems = []
        if ticks[0] > 0:
            problems.append(f"the record starts at t = {ticks[0] * step / NS_PER_S:.3f} s: the first {ticks[0]} "
                            "states are missing")
        holes = [(a + 1, b - 1) for a, b in zip(ticks, ticks[1:]) if b - a > 1]
        if holes:
            missing = sum(b - a + 1 for a, b in holes)
            problems.append(f"{missing} states missing in {len(holes)} gaps ({_spans(holes, step)})")
        if self.facts and not self._loop_errors():
            end = int(round(self.facts.duration * NS_PER_S / step))
            if ticks[-1] < end:  # a run that stopped early on a fault says so on /diagnostics: not this
                problems.append(f"the record ends at t = {ticks[-1] * step / NS_PER_S:.3f} s, before the end of the "
                                f"{self.facts.duration:g} s run")
        unreferenced = [k for k in ticks if k * step not in self.references]
        if unreferenced:
            problems.append(f"{len(unreferenced)} states without a reference sample (the first at t = "
                            f"{unreferenced[0] * step / NS_PER_S:.3f} s)")
        lost = self.lost_messages()
        if lost:
            problems.append(f"{sum(lost.values())} messages lost on the way to the recorder or not written ("
                            + ", ".join(f"{name} {n}" for name, n in lost.items()) + ")")
        return Completeness(ticks[0] * step / NS_PER_S, ticks[-1] * step / NS_PER_S, tuple(problems))

    def _loop_errors(self) -> List[str]:
        """The ERRORs the loop's own nodes (controller, plant) reported."""
        return [f"{name}: {text}" for name, text in self.errors if Status.parse(name) in LOOP_STATUSES]

    def lost_messages(self) -> Dict[str, int]:
        """Per topic, messages the recorder counted as lost upstream or as received but not
        written: from the coverage it wrote at close, else from its last /diagnostics report."""
        if self._coverage is not None:
            docs = coverage.from_json(self._coverage)
            counts = {name: int(d.get("lost", 0)) + int(d.get("received", 0)) - int(d.get("written", 0))
                      for name, d in docs.items()}
        else:
            report = next((v for name, v in self.health.items() if Status.parse(name) is Status.RECORDER), {})
            counts = {name: c.get("lost", 0) + c["received"] - c.get("written", c["received"])
                      for name, c in topic_counters(report).items() if "received" in c}
        return {name: n for name, n in counts.items() if n}

    def label(self) -> str:
        return self.facts.controller if self.facts else self.bag.name

    def analysis(self, stopped: Optional[str] = None) -> "Analysis":
        """The run as every reader of a bag reports it: what the bag covers, the per-tick
        result (timed when the recorder wrote the run's wall time), and the metrics of both.
        ``stopped``: why the run tool ended a run that the bag cannot explain (stalled)."""
        checked = self.completeness()
        result = self.result(self.facts.wall_time_s if self.facts else None)
        if stopped and not result.diverged:
            result.diverged, result.message = True, stopped
        return Analysis(result, self.metrics(result, checked), checked, self)

    def metrics(self, result: SimResult, completeness: Optional[Completeness] = None) -> Dict[str, Any]:
        """metrics.json; with ``completeness``, the span the states cover and what is missing
        (``partial``: the problems, empty for a complete record)."""
        duration = self.facts.duration if self.facts else (float(result.t[-1]) if len(result.t) else 0.0)
        scenario = self.facts.scenario if self.facts else self.bag.name
        doc = run_metrics(result, controller=self.label(), scenario=scenario, duration=duration,
                          joint_names=self.joints)
        doc["mode"] = self.facts.mode if self.facts else "unknown"
        doc["bag"] = str(self.bag)
        doc["conflicting_states"] = self.conflicts
        doc["rejected_messages"] = dict(self.rejected)
        doc["errors_reported"] = [f"{name}: {text}" for name, text in self.errors]
        doc["final_diagnostics"] = self.health
        if completeness is not None:
            doc["span_s"] = [completeness.first_s, completeness.last_s]
            doc["partial"] = list(completeness.problems)
        return doc


class Analysis(NamedTuple):
    """A bag's run analysed (BagRun.analysis)."""

    result: SimResult
    metrics: Dict[str, Any]
    completeness: Completeness
    run: BagRun


def analyze(bags: Sequence[Path], out: Optional[Path], allow_partial: bool = False, cpus: int = 1
            ) -> List[Tuple[str, SimResult, Dict[str, Any]]]:
    """Analyse ``bags`` (one scenario, e.g. afc vs pd vs ct) and write the results to ``out``
    (the figures on ``cpus``: plots.render).
    A partial record (BagRun.completeness) raises PartialRecord unless ``allow_partial``: then
    its metrics cover the part that is there and say which (``span_s``, ``partial``)."""
    runs = []
    for bag in bags:
        analysis = BagRun(bag).analysis()
        if not analysis.completeness.complete and not allow_partial:
            raise PartialRecord(f"{bag}: partial record: {analysis.completeness.describe()} "
                                "(--allow-partial analyses the part that is there)")
        runs.append((analysis.run.label(), analysis.result, analysis.metrics))
    labels = [label for label, _, _ in runs]
    if len(set(labels)) != len(labels):  # e.g. two afc bags: tell them apart by bag name
        runs = [(Path(b).name, r, {**d, "controller": Path(b).name}) for b, (_, r, d) in zip(bags, runs)]
    first = runs[0][2]
    partial = any(d["partial"] for _, _, d in runs)
    write_runs(out, first["scenario"], first["joint_names"], runs, " (bag, partial)" if partial else " (bag)",
               cpus=cpus)
    return runs
