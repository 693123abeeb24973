"""The controller internals' declaration (afc_ros.core.internals): the names every reader uses."""

from __future__ import annotations

import pytest

from afc_ros.core import internals
from afc_ros.core.laws import LAWS


def test_a_misspelt_internal_is_an_error_where_it_is_named():
    assert internals.known(("delta", "kappa")) == ("delta", "kappa")
    with pytest.raises(KeyError, match="'theta_f_nrom' is no declared controller internal"):
        internals.known(("theta_f_nrom",))


def test_every_law_declares_only_known_internals_and_reports_saturation():
    for law in LAWS.values():
        for declared in (law.internals, *((law.per_joint.internals,) if law.per_joint else ())):
            assert internals.known(declared) == declared
            assert set(internals.ALWAYS) <= set(declared)


def test_labels_must_have_the_declared_shape():
    assert internals.label_problem("kappa.1") == "" and internals.label_problem("delta") == ""
    assert "undeclared" in internals.label_problem("kapa.0")
    assert "shape" in internals.label_problem("kappa")  # per joint: kappa.j
    assert "shape" in internals.label_problem("delta.0")  # a scalar
    assert "shape" in internals.label_problem("kappa.x")


def test_a_layout_unpacks_in_declared_order():
    layout = internals.Layout(("kappa", "delta", "u_r", "saturated"), 3)
    assert layout.size == 3 + 1 + 3 + 1
    values = [float(i) for i in range(layout.size)]
    assert layout.unpack(values) == {"kappa": (0.0, 1.0, 2.0), "delta": 3.0, "u_r": (4.0, 5.0, 6.0),
                                     "saturated": 7.0}
