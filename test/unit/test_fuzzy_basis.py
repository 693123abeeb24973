"""Fuzzy basis ξ(x), THEORY [F1]."""

from __future__ import annotations

import numpy as np
import pytest

from afc_ros.core.fuzzy import FuzzyBasis

PAPER = FuzzyBasis.uniform(4, [-1.25, 0.0, 1.25], 0.5)


def test_paper_rule_base_has_81_rules():
    assert PAPER.n_rules == 81 and PAPER.n_inputs == 4


def direct_eq20(x, centers, sigma):
    """Seed eq. (20) by brute force: product of memberships per rule over the sum of all products."""
    import itertools

    fire = [np.prod([np.exp(-0.5 * ((xi - centers[j]) / sigma) ** 2) for xi, j in zip(x, js)])
            for js in itertools.product(range(len(centers)), repeat=len(x))]
    return np.array(fire) / np.sum(fire)


@pytest.mark.parametrize("seed", range(5))
def test_basis_is_the_normalised_product_inference_of_eq20(seed):
    x = np.random.default_rng(seed).uniform(-3, 3, 4)
    xi = PAPER(x)
    assert xi.shape == (81,) and np.all(xi >= 0.0)
    np.testing.assert_allclose(xi, direct_eq20(x, [-1.25, 0.0, 1.25], 0.5), rtol=1e-12)


def test_kronecker_structure_and_gaussian_memberships():
    x = np.array([0.3, -0.9, 1.6, 0.05])
    factors = PAPER.memberships(x)
    for xi_i, m in zip(x, factors):
        g = np.exp(-0.5 * ((xi_i - np.array([-1.25, 0.0, 1.25])) / 0.5) ** 2)
        np.testing.assert_allclose(m, g / g.sum(), rtol=1e-13)
    expected = factors[0]
    for f in factors[1:]:
        expected = np.kron(expected, f)
    np.testing.assert_allclose(PAPER(x), expected, rtol=1e-12, atol=1e-300)
    # Rule order is row-major: input 1 most significant (rule 0 = all lowest centres).
    low = PAPER(np.full(4, -1.25))
    assert np.argmax(low) == 0 and np.argmax(PAPER(np.full(4, 1.25))) == 80


@pytest.mark.parametrize("x", [[1e3, -1e3, 1e3, -1e3], [1e3, 0.0, 0.0, 0.0], [-50.0, 60.0, 0.1, 1e3]])
def test_no_underflow_far_outside_the_centres(x):
    xi = PAPER(np.array(x))
    assert np.all(np.isfinite(xi))
    assert xi.sum() == pytest.approx(1.0, abs=1e-14)
    # The winning rule is the product of each input's nearest centre (no underflow to uniform).
    nearest = [int(np.argmin(np.abs(v - np.array([-1.25, 0.0, 1.25])))) for v in x]
    assert np.argmax(xi) == np.ravel_multi_index(nearest, (3, 3, 3, 3))


def test_far_outside_the_outer_centre_takes_all_the_weight():
    xi = PAPER(np.array([1e3, -1e3, 1e3, -1e3]))
    corner = np.ravel_multi_index((2, 0, 2, 0), (3, 3, 3, 3))
    assert xi[corner] == pytest.approx(1.0, abs=1e-14)


def test_general_inputs_and_membership_counts():
    basis = FuzzyBasis([[-1.0, 1.0], [-1.0, 0.0, 1.0], [0.0]], [[0.5, 0.5], [0.3, 0.4, 0.5], [1.0]])
    assert basis.n_rules == 6
    xi = basis([0.2, -0.4, 7.0])
    assert xi.shape == (6,) and xi.sum() == pytest.approx(1.0)
    f = basis.memberships([0.2, -0.4, 7.0])
    np.testing.assert_allclose(xi, np.kron(np.kron(f[0], f[1]), f[2]))


@pytest.mark.parametrize("centers,widths", [([], []), ([[0.0]], [[0.0]]), ([[0.0, 1.0]], [[1.0]]),
                                            ([[np.nan]], [[1.0]])])
def test_invalid_memberships_are_refused(centers, widths):
    with pytest.raises(ValueError):
        FuzzyBasis(centers, widths)
