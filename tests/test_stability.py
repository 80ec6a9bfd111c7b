"""Eigen sweeps, mode tracking, critical speeds and the self-stability area."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.integrate import quad
from scipy.optimize import brentq

from bikemodel.compliant import model_matrices
from bikemodel.eigen import eigen_sweep, eigenvalues, state_matrices
from bikemodel.modes import classify_modes
from bikemodel.parameters import BicycleParameters, Compliance
from bikemodel.stability import analyse_designs, stability_indexes
from bikemodel.whipple import ModelMatrices


@pytest.fixture(scope="module")
def bench():
    return BicycleParameters.benchmark()


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(0.0, 15.0), min_size=1, max_size=12),
       st.sampled_from([None, Compliance.wheel(), Compliance.assembly()]))
def test_batched_state_matrices_equal_one_at_a_time(speeds, comp):
    p = BicycleParameters.benchmark()
    mats = model_matrices(p, comp)
    batch = state_matrices(mats, speeds)
    for v, A in zip(speeds, batch):
        n = mats.n_dof
        Minv = np.linalg.inv(mats.M)
        ref = np.block([
            [np.zeros((n, n)), np.eye(n)],
            [-Minv @ (9.81 * mats.K0 + v**2 * mats.K2 + mats.K), -Minv @ (v * mats.C1 + mats.C)],
        ])
        assert_allclose(A, ref, rtol=1e-12, atol=1e-10)
        lam_one = np.sort_complex(np.linalg.eigvals(state_matrices(mats, v)[0]))
        assert_allclose(np.sort_complex(np.linalg.eigvals(A)), lam_one, atol=1e-9)


def test_stacked_designs_equal_single_designs(bench):
    designs = [bench, bench.replace(c=0.1), bench.replace(w=1.2, xB=0.4)]
    stacked = ModelMatrices.stack([model_matrices(d) for d in designs])
    A = state_matrices(stacked, [1.0, 5.0])
    assert A.shape == (3, 2, 4, 4)
    for i, d in enumerate(designs):
        assert_allclose(A[i], state_matrices(model_matrices(d), [1.0, 5.0]), atol=0)
    batch = analyse_designs(designs)
    single = [stability_indexes(d) for d in designs]
    for b, s in zip(batch, single):
        for name in ("weave_speed", "capsize_speed", "stable_area"):
            assert getattr(b, name) == pytest.approx(getattr(s, name), abs=1e-11, nan_ok=True)


def test_tracking_is_continuous_and_agrees_with_classification(bench):
    for comp in (None, Compliance.assembly()):
        s = eigen_sweep(bench, np.linspace(0, 10, 1001), compliance=comp)
        steps = np.abs(np.diff(s.eigenvalues, axis=0))
        assert steps.max() < 0.6  # no root jumps between tracks on a 0.01 m/s grid
        byclass = classify_modes(eigenvalues(bench, s.speeds, compliance=comp),
                                 compliant=comp is not None)
        assert_allclose(byclass, s.eigenvalues, atol=1e-9)


def test_sweep_order_and_labels(bench):
    s = eigen_sweep(bench, [5.0, 0.0, 2.0], compliance=Compliance.wheel())
    assert_allclose(s.speeds, [0.0, 2.0, 5.0])
    assert s.labels == ("weave", "weave", "capsize", "castering", "wobble", "wobble")
    assert s.coordinates == ("phi", "delta", "beta")
    with pytest.raises(KeyError, match="no mode 'shimmy'"):
        s.mode("shimmy")


def _scalar_mode_re(p, comp, v, col):
    lam = eigenvalues(p, v, compliance=comp)
    return classify_modes(lam, compliant=comp is not None)[0, col].real


@pytest.mark.parametrize("comp", [None, Compliance.assembly()])
def test_area_against_independent_quadrature(bench, comp):
    r = stability_indexes(bench, compliance=comp)

    def top(v):
        return max(_scalar_mode_re(bench, comp, v, 0), _scalar_mode_re(bench, comp, v, 2))

    # crossover of the two curves, found independently with brentq
    vx = brentq(lambda v: _scalar_mode_re(bench, comp, v, 0) - _scalar_mode_re(bench, comp, v, 2),
                r.weave_speed + 1e-6, r.capsize_speed - 1e-6, xtol=1e-13)
    ref, err = quad(lambda v: -top(v), r.weave_speed, r.capsize_speed, points=[vx],
                    epsabs=1e-13, epsrel=1e-12, limit=200)
    assert err < 1e-10
    assert r.stable_area == pytest.approx(ref, abs=1e-10)
    assert r.stable_area > 0


def test_critical_speeds_with_brentq_on_a_different_grid(bench):
    comp = Compliance(4018.0, 14.2, 0.137)
    coarse = stability_indexes(bench, compliance=comp, dv=0.25)
    fine = stability_indexes(bench, compliance=comp, dv=0.003)
    for a, b in ((coarse.weave_speed, fine.weave_speed),
                 (coarse.capsize_speed, fine.capsize_speed),
                 (coarse.wobble_speeds[0], fine.wobble_speeds[0])):
        assert abs(a - b) < 1e-9
    ref = brentq(lambda v: _scalar_mode_re(bench, comp, v, 4), 7.0, 8.0, xtol=1e-14)
    assert abs(fine.wobble_speeds[0] - ref) < 1e-9


def test_no_crossing_gives_nan_not_an_exception(bench):
    r = stability_indexes(bench, v_max=3.0)
    assert math.isnan(r.weave_speed) and math.isnan(r.capsize_speed)
    assert math.isnan(r.stable_range) and math.isnan(r.stable_area)
    assert r.wobble_speeds == () and not r.self_stable
    d = r.to_dict()
    assert d["weave_speed"] is None and d["wobble_speeds"] == []


def test_never_self_stable_design_has_no_range_and_zero_area(bench):
    # No trail and the rider over the rear axle: capsize goes unstable (3.141 m/s)
    # just before weave stabilises (3.153 m/s), so some root is unstable at every speed.
    p = bench.replace(c=0.0, xB=0.0, zB=-0.6)
    r = stability_indexes(p, v_max=15.0)
    assert r.capsize_speed < r.weave_speed
    assert r.stable_range < 0 and r.stable_area == 0.0 and not r.self_stable
    lam = eigenvalues(p, np.linspace(0.0, 15.0, 3001))
    assert np.all(lam.real.max(axis=1) > 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"v_max": -1.0}, "speed range"), ({"dv": 0.0}, "dv must be positive"),
     ({"v_max": float("inf")}, "finite"), ({"chunk": 0}, "chunk")],
)
def test_bad_options(bench, kwargs, match):
    with pytest.raises(ValueError, match=match):
        analyse_designs([bench], **kwargs)


def test_mismatched_compliance_list(bench):
    with pytest.raises(ValueError, match="one per design"):
        analyse_designs([bench, bench], [None])


def test_speeds_beyond_any_bicycle_are_refused_everywhere():
    # a v_max of 1e12 m/s used to run and give meaningless speeds on the algebraic path
    from dataclasses import replace

    from bikemodel.errors import ParameterError
    from bikemodel.sensitivity import SobolStudy
    from bikemodel.stability import MAX_SPEED, analyse_designs
    from bikemodel.study import rigid_campaign

    bike = BicycleParameters.benchmark()
    for method in ("algebraic", "grid"):
        with pytest.raises(ValueError, match=r"v_max = 1e\+12 m/s is beyond any bicycle"):
            analyse_designs([bike], v_max=1e12, method=method)
    assert analyse_designs([bike], v_max=MAX_SPEED, dv=1.0)[0].capsize_speed == pytest.approx(
        6.024262015388, abs=1e-9)
    with pytest.raises(ParameterError, match="v_max = 1e\\+12 m/s is beyond any bicycle"):
        SobolStudy(n_base=8, v_max=1e12)
    with pytest.raises(ParameterError, match="v_extend = 5000 m/s is beyond any bicycle"):
        replace(rigid_campaign(), v_extend=5000.0)
