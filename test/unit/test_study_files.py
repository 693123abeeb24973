"""What a study file and its tuning section may say, without running anything: every key
declared like a node's parameter (afc_ros.study.sections: the same types, rules and
messages), one syntax for a random and a searched value (afc_ros.study.draws), every factor
and both ends of every draw checked against the scenario's own rules before any run, and the
plan's draws independent of how many runs there are."""

from __future__ import annotations

import pytest

from afc_ros.errors import StudyError
from afc_ros.study.__main__ import main as study_main
from afc_ros.study.spec import RunKey, load_study
from afc_ros.study.tune import load_tuning, main as tune_main
from support.studies import small_study as _study


def test_draws_do_not_depend_on_the_run_count(tmp_path):
    study = load_study(_study(tmp_path, runs=5))
    grown = load_study(_study(tmp_path, name="grown", runs=50))
    assert study.fingerprint == grown.fingerprint  # the same runs: the count is not part of the plan
    for d in range(5):
        key = RunKey("pd", 1, d)
        assert study.factor_values(key) == grown.factor_values(key)
    amplitude = [study.changes(RunKey("afc", 0, d))["plant_node"]["disturbance.torque.amplitude"] for d in range(5)]
    for a1, a2 in amplitude:  # relative: the base [5, 2.5] times one draw in [0.5, 1.5]
        assert 2.5 <= a1 <= 7.5 and a1 == pytest.approx(2.0 * a2)


@pytest.mark.parametrize("extra, message", [
    ("  colour: blue\n", "study: unknown key 'colour'"),
    ("  duration: 20\n", "study.duration: must be a double in \\[0.001, 100000\\], got 20 \\(integer\\)"),
    ("  laws: [afc, lqr]\n", "study.laws: must be a string_array each one of afc"),
    ("  map: [controller_node.afc.eta_f, nothing]\n", "map: one or two grid factors"),
    ("  seed: 8\n", "given twice: seed"),
    ("  laws: afc\n", r"study.laws: must be a string_array .*, got 'afc' \(string\)"),
])
def test_bad_study_files_are_refused(tmp_path, extra, message):
    text = _study(tmp_path).read_text()
    for key in ("duration", "laws"):  # replaced, not given twice
        if extra.startswith(f"  {key}:"):
            text = "\n".join(line for line in text.splitlines() if not line.startswith(f"  {key}:")) + "\n"
    path = tmp_path / "bad.yaml"
    path.write_text(text + extra)
    with pytest.raises(StudyError, match=message):
        load_study(path)


@pytest.mark.parametrize("factor, message", [
    ("    controller_node.afc.eta_g: {uniform: [0.5, 5000.0]}\n", r"eta_g at 5000.*must be a double in \[0, 1000\]"),
    ("    controller_node.afc.eta_f: {uniform: [1.0, 5.0]}\n", r"afc.eta_f is also given by .*grid"),
    ("    controller_node.controller_type: {choice: [pd]}\n", "set by the study's laws"),
    ("    plant_node.disturbance.torque.omega: {uniform: [1.0, 2.0], per_joint: true}\n", "per_joint is for"),
    ("    plant_node.no_such: {uniform: [0.0, 1.0]}\n", "plant_node has no parameter 'no_such'"),
    ("    plant_node.step_size: {gaussian: [0.0, 1.0]}\n", "exactly one of uniform"),
])
def test_a_bad_factor_is_refused_before_any_run(tmp_path, capsys, factor, message):
    path = _study(tmp_path)
    path.write_text(path.read_text() + factor)
    with pytest.raises(StudyError, match=message):
        load_study(path)
    assert study_main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert "error:" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_tuning_objective_judges_what_its_section_says():
    """judge(): the plain value is the worst joint over every run; runs: nominal takes the
    first run alone; relative_to divides by the reference run's joints; tracked counts the runs
    that did not track as a constraint, diverged ones too."""
    import math

    from afc_ros.study.tune import Tuning, judge

    def row(a, b, tracked=1, diverged=0):
        return {"rms_error_last_half:j1": a, "rms_error_last_half:j2": b, "worst_rms_error_last_half": max(a, b),
                "max_effort": 100.0, "tracked": tracked, "diverged": diverged}

    rows = [row(1e-3, 4e-3), row(2e-3, 1e-3, tracked=0), row(5e-3, 1e-3)]
    plain = Tuning(1, 0, True, (), 0.0, math.inf)
    assert judge(rows, plain)["value"] == 5e-3 and judge(rows, plain)["constraint"] == (0.0, -1.0, -1.0)
    nominal = Tuning(1, 0, True, (), 1e-4, 150.0, "nominal", "ct", True)
    result = judge(rows, nominal, [row(2e-3, 2e-3)])
    assert result["value"] == pytest.approx(2.0 + 1e-4 * 100.0)  # joint 2: 4e-3 over ct's 2e-3
    assert result["worst_rms"] == 5e-3 and result["constraint"] == (0.0, -50.0, 1.0)
    rows[2] = {**row(1e-3, 1e-3), "worst_rms_error_last_half": None, "diverged": 1, "tracked": 0}
    assert judge(rows, nominal, [row(2e-3, 2e-3)])["constraint"] == (1.0, -50.0, 2.0)


@pytest.mark.parametrize("section, message", [
    ("  objective: {runs: some}\n", "objective.runs: must be a string one of all, nominal, got 'some'"),
    ("  objective: {relative_to: afc}\n", "another law than afc"),
    ("  objective: {relative_to: lqr}\n", "objective.relative_to: must be a string one of afc, "),
    ("  nominal: false\n  objective: {runs: nominal}\n", "nominal needs tune.nominal: true"),
    ("  constraints: {tracked: 1}\n", "constraints.tracked: must be a bool, got 1 (integer)"),
    ("  objective: {mean: true}\n", "objective: unknown key 'mean'; known: relative_to, runs, torque_penalty"),
])
def test_a_bad_objective_is_refused(tmp_path, capsys, section, message):
    from afc_ros.study.tune import main as tune_main

    path = _study(tmp_path, laws=("afc",), grid=False,
                  extra="tune:\n  space:\n    controller_node.afc.eta_f: {loguniform: [1.0, 50.0]}\n" + section)
    assert tune_main([str(path), "--out", str(tmp_path / "t")]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("space, grid, message", [
    ("    controller_node.afc.eta_f: {loguniform: [1.0, 5000.0]}\n", False, "eta_f at 5000"),
    ("    controller_node.afc.eta_f: {loguniform: [1.0, 50.0]}\n", True, "a tuning has no grid"),
    ("    controller_node.model_mass_scale: {uniform: [0.9, 1.1]}\n", False, "also given by study.draws"),
    ("    controller_node.afc.eta_f: 3\n", False, "exactly one of uniform, loguniform, integers, choice"),
    ("    controller_node.afc.eta_f: {normal: [10.0, 1.0]}\n", False,
     "not here: one of uniform, loguniform, integers"),
])
def test_a_bad_tuning_section_is_refused(tmp_path, capsys, space, grid, message):
    from afc_ros.study.tune import main as tune_main

    path = _study(tmp_path, grid=grid, extra="tune:\n  space:\n" + space)
    assert tune_main([str(path), "--out", str(tmp_path / "t")]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("spec, rule", [
    ("{uniform: [2.0, 1.0]}", "uniform: [low, high] with low < high"),
    ("{loguniform: [0.0, 1.0]}", "loguniform: positive bounds"),
    ("{uniform: [1.0]}", "uniform: two numbers, got [1.0]"),
    ("{integers: [1.5, 3.0]}", "integers: two integers"),
    ("{choice: []}", "choice: a list of values, or named options"),
    ("{uniform: [1.0, 2.0], colour: red}", "a mapping with exactly one of"),
])
def test_a_draw_and_a_searched_value_share_one_syntax_and_its_messages(tmp_path, capsys, spec, rule):
    """The same bad value of afc.eta_g is refused with the same rule in study.draws and in
    tune.space (the tuning's own list of distributions aside)."""
    drawn = _study(tmp_path, name="drawn", extra=f"    controller_node.afc.eta_g: {spec}\n")
    with pytest.raises(StudyError, match="study.draws.controller_node.afc.eta_g.*") as refused:
        load_study(drawn)
    assert rule in str(refused.value)
    searched = _study(tmp_path, name="searched", laws=("afc",), grid=False,
                      extra=f"tune:\n  space:\n    controller_node.afc.eta_g: {spec}\n")
    assert tune_main([str(searched), "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert "tune.space.controller_node.afc.eta_g" in err and rule.replace("a mapping with exactly one of", "") in err


def test_a_draw_of_named_options_sets_one_option_per_run_and_checks_each(tmp_path):
    options = ("  draws:\n    membership:\n      choice:\n"
               "        narrow: {controller_node.fuzzy.width: 0.4}\n"
               "        wide: {controller_node.fuzzy.width: 0.7, controller_node.afc.eta_f: 2.0}\n")
    text = _study(tmp_path, grid=False).read_text().split("  draws:\n")[0] + options
    path = tmp_path / "named.yaml"
    path.write_text(text)
    study = load_study(path)
    seen = set()
    for d in range(12):
        label = study.factor_values(RunKey("afc", 0, d))["membership"]
        changes = study.changes(RunKey("afc", 0, d))["controller_node"]
        assert changes["fuzzy.width"] == {"narrow": 0.4, "wide": 0.7}[label]
        assert ("afc.eta_f" in changes) == (label == "wide")
        seen.add(label)
    assert seen == {"narrow", "wide"}  # both drawn in 12 draws
    path.write_text(text.replace("width: 0.7", "width: -1.0"))
    with pytest.raises(StudyError, match=r"draws.membership: wide: .*fuzzy.width: must be a double"):
        load_study(path)  # every option through the scenario's rules before any run


def test_a_tuning_searches_a_choice_of_values_and_starts_from_one_of_them(tmp_path):
    path = _study(tmp_path, laws=("afc",), grid=False, extra=(
        "tune:\n  space:\n    controller_node.fuzzy.width: {choice: [0.4, 0.5, 0.6]}\n"
        "  start: [{controller_node.fuzzy.width: 0.5}]\n"))
    tuning = load_tuning(path, load_study(path))
    (width,) = tuning.space
    assert width.args == ("0.4", "0.5", "0.6") and tuning.start == ((("controller_node.fuzzy.width", "0.5"),),)
    assert width.options["0.6"] == (("controller_node", "fuzzy.width", 0.6),)
    path.write_text(path.read_text().replace("width: 0.5}", "width: 0.55}"))
    with pytest.raises(StudyError, match=r"start\[0\].controller_node.fuzzy.width: 0.55 is outside the space"):
        load_tuning(path, load_study(path))


def test_a_worker_s_caches_stay_bounded_over_many_trials(tmp_path):
    """Each tuning trial is the study with its own fixed values: a worker that ran thousands of
    them keeps the last few bases, not all."""
    from dataclasses import replace

    from afc_ros.study import spec

    study = load_study(_study(tmp_path, grid=False))
    for i in range(100):
        trial = replace(study, fixed=study.fixed + (("controller_node", "afc.eta_f", 1.0 + i),))
        assert spec._base_values(trial)["controller_node"]["afc.eta_f"] == 1.0 + i
    assert len(spec._BASES) <= spec._BASES.size < 100
