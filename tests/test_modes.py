"""The mode-labelling contract (:mod:`bikemodel.modes`): the intrinsic rule and tracking by
continuity name every root the same way on the benchmark, the paper's compliance presets
and the 768 designs of its three campaigns (Table 4), at every speed of the sweep."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from bikemodel import BicycleParameters, Compliance
from bikemodel.compliant import model_matrices
from bikemodel.eigen import eigen_sweep, state_matrices
from bikemodel.modes import (
    CAPSIZE_COLUMN,
    CASTERING_COLUMN,
    MODE_NAMES,
    WEAVE_COLUMN,
    WOBBLE_COLUMN,
    classify_modes,
    columns,
)
from bikemodel.study import compliance_campaign, least_influential, rigid_campaign, run_study

#: Speeds of the comparison [m/s]: the campaigns' range, on a grid fine enough to track.
SPEEDS = np.linspace(0.0, 10.0, 201)


def _by_mode(lam: np.ndarray, compliant: bool) -> np.ndarray:
    """Each mode's roots as a set: sorted within the mode's columns (see the module notes
    of :mod:`bikemodel.modes`: the two real weave roots below the speed where the pair
    forms have no intrinsic order)."""
    names = MODE_NAMES if compliant else MODE_NAMES[:4]
    return np.concatenate([np.sort_complex(lam[:, columns(m, compliant=compliant)])
                           for m in dict.fromkeys(names)], axis=1)


def _disagreements(params, comp, speeds=SPEEDS) -> int:
    """Speeds at which tracking and the intrinsic rule name a root differently."""
    s = eigen_sweep(params, speeds, compliance=comp)
    lam = np.linalg.eigvals(state_matrices(model_matrices(params, comp), s.speeds))
    compliant = comp is not None
    byclass = _by_mode(classify_modes(lam, compliant=compliant), compliant)
    tracked = _by_mode(s.eigenvalues, compliant)
    assert s.labels == MODE_NAMES[: lam.shape[1]]
    scale = np.maximum(np.abs(tracked), 1.0)
    return int(np.any(np.abs(byclass - tracked) > 1e-8 * scale, axis=1).sum())


def test_named_columns():
    assert [MODE_NAMES[j] for j in (WEAVE_COLUMN, CAPSIZE_COLUMN, CASTERING_COLUMN, WOBBLE_COLUMN)] == [
        "weave", "capsize", "castering", "wobble"]
    assert columns("weave") == [0, 1] and columns("wobble") == [4, 5]
    assert columns("castering", compliant=False) == [CASTERING_COLUMN]
    with pytest.raises(KeyError, match="no mode 'wobble'"):
        columns("wobble", compliant=False)


@pytest.mark.parametrize("comp", [None, "wheel", "assembly"])
def test_rules_agree_on_the_benchmark_and_the_presets(comp):
    compliance = None if comp is None else getattr(Compliance, comp)()
    assert _disagreements(BicycleParameters.benchmark(), compliance,
                          np.linspace(0.0, 10.0, 1001)) == 0


def test_rules_agree_on_the_768_designs_of_the_three_campaigns():
    rigid = rigid_campaign()
    replaced = least_influential(run_study(rigid, workers=1))
    campaigns = [rigid, compliance_campaign("wheel", rigid, replaced),
                 compliance_campaign("assembly", rigid, replaced)]
    bad = []
    n = 0
    for defn in campaigns:
        for row in defn.design_matrix():
            params, comp = defn.run_inputs(row)
            n += 1
            if (k := _disagreements(params, comp)) > 0:
                bad.append((defn.name, tuple(row), k))
    assert n == 768
    assert bad == []


def test_classification_is_vectorised_over_designs_and_speeds():
    bench = BicycleParameters.benchmark()
    comps = [Compliance.wheel(), Compliance.assembly()]
    lam = np.stack([np.linalg.eigvals(state_matrices(model_matrices(bench, c), SPEEDS))
                    for c in comps])
    together = classify_modes(lam, compliant=True)
    for i in range(2):
        assert_allclose(together[i], classify_modes(lam[i], compliant=True), atol=0)


@pytest.mark.parametrize("m", range(1, 10))
def test_min_cost_assignment_equals_scipy(m):
    from scipy.optimize import linear_sum_assignment

    from bikemodel.modes import min_cost_assignment

    rng = np.random.default_rng(m)
    for _ in range(40):
        cost = rng.exponential(size=(m, m))
        cols = min_cost_assignment(cost)
        ref = linear_sum_assignment(cost)[1]
        # random costs have one optimum: the same assignment, not only the same total
        np.testing.assert_array_equal(cols, ref)
    # and a permuted identity is undone: row perm[j] of eye[:, perm] is free at column j
    perm = rng.permutation(m)
    np.testing.assert_array_equal(min_cost_assignment(1.0 - np.eye(m)[:, perm]),
                                  np.argsort(perm))


def test_min_cost_assignment_when_rows_share_their_cheapest_column():
    from bikemodel.modes import min_cost_assignment

    # rows 0 and 1 both prefer column 0: the greedy choice is not an assignment
    cost = np.array([[0.0, 1.0, 5.0],
                     [0.1, 3.0, 5.0],
                     [5.0, 5.0, 0.0]])
    np.testing.assert_array_equal(min_cost_assignment(cost), [1, 0, 2])   # 1 + 0.1 + 0
