"""Critical speeds from the characteristic polynomial against independent references.

References the algebraic path did not produce: ``numpy.poly`` of the state matrix,
LU determinants, the published benchmark speeds (Meijaard et al. 2007), the paper's
Table 5 and section 5.2, and the eigenvalue/grid path of ``analyse_designs(...,
method="grid")`` with ``scipy.optimize.brentq`` on the eigenvalues' real parts.
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from bikemodel.charpoly import (
    CAPSIZE,
    WEAVE,
    WOBBLE,
    boundary_crossings,
    charpoly_coefficients,
    hurwitz_determinant,
    hurwitz_expanded,
    real_roots,
)
from bikemodel.compliant import model_matrices
from bikemodel.eigen import eigenvalues, state_matrices
from bikemodel.modes import classify_modes
from bikemodel.parameters import BicycleParameters, Compliance
from bikemodel.stability import analyse_designs, stability_indexes
from bikemodel.study import compliance_campaign, least_influential, rigid_campaign, run_study
from bikemodel.whipple import ModelMatrices

BENCH = BicycleParameters.benchmark()
PUBLISHED = (4.29238253634111, 6.02426201538837)  # Meijaard et al. (2007), Table 2


def random_design(rng):
    """A bicycle over (and beyond) the paper's Table 4 ranges, trail down to zero."""
    return BENCH.replace(
        w=rng.uniform(0.8, 1.24), c=rng.uniform(0.0, 0.15), lam=rng.uniform(np.pi / 12, np.pi / 5),
        xB=rng.uniform(0.2, 0.45), zB=rng.uniform(-1.1, -0.6), mH=rng.uniform(2, 6),
        rR=rng.uniform(0.25, 0.36), rF=rng.uniform(0.25, 0.37), mB=rng.uniform(60, 100))


def random_compliance(rng):
    """Stiffness from half the paper's softest wheel to twice its stiffest assembly."""
    return Compliance(rng.uniform(1000, 10000), rng.uniform(0.5, 30), rng.uniform(0, 0.3))


def stack(designs, comps=None):
    comps = comps or [None] * len(designs)
    return ModelMatrices.stack([model_matrices(d, c) for d, c in zip(designs, comps)])


def max_difference(alg, grid):
    """Largest |difference| per index between two result lists; lists of mismatches."""
    worst: dict[str, float] = {}
    bad = []
    for i, (a, g) in enumerate(zip(alg, grid)):
        for name in ("weave_speed", "capsize_speed", "weave_formation_speed", "stable_area",
                     "stable_range"):
            x, y = getattr(a, name), getattr(g, name)
            if math.isnan(x) and math.isnan(y):
                continue
            d = abs(x - y) if not (math.isnan(x) or math.isnan(y)) else math.inf
            worst[name] = max(worst.get(name, 0.0), d)
            if d > 1e-9:
                bad.append((i, name, x, y))
        if len(a.wobble_speeds) != len(g.wobble_speeds):
            bad.append((i, "wobble_speeds", a.wobble_speeds, g.wobble_speeds))
        elif a.wobble_speeds:
            d = float(np.max(np.abs(np.subtract(a.wobble_speeds, g.wobble_speeds))))
            worst["wobble_speeds"] = max(worst.get("wobble_speeds", 0.0), d)
            if d > 1e-9:
                bad.append((i, "wobble_speeds", a.wobble_speeds, g.wobble_speeds))
        if a.wobble_unstable_in_range != g.wobble_unstable_in_range:
            bad.append((i, "wobble_unstable_in_range"))
    return worst, bad


def explain(bad, designs, comps):
    """Sort mismatches with the grid path into understood categories (or "unexplained").

    * ``jump``: the grid path's "crossing" is a jump of :func:`classify_modes`'
      labels (weave and capsize swap where the weave pair forms, say): no
      eigenvalue has a zero real part there, so nothing crosses;
    * ``label``: a root does cross zero there, but ``classify_modes`` calls it weave
      where the polynomial path calls it capsize (its merged case: two real roots
      above the pair's real part);
    * ``sqrt``: the weave formation speed differs by less than 1e-7 m/s, the grid
      root-finding a square-root singularity there; the fold found by Newton is
      confirmed by the eigenvalues 1e-9 m/s either side;
    * ``derived``: area, range or wobble flag of a design with one of the above.
    """
    kinds = {}
    for item in bad:
        i, name = item[0], item[1]
        p, c = designs[i], comps[i] if comps else None
        kind = "unexplained"
        if name in ("weave_speed", "capsize_speed"):
            x, y = item[2], item[3]
            if not math.isnan(y):
                lam = eigenvalues(p, y, compliance=c)[0]
                if np.min(np.abs(lam.real)) > 1e-6:
                    kind = "jump"
            if kind == "unexplained" and not math.isnan(x):
                lam = eigenvalues(p, x, compliance=c)[0]
                col = 0 if name == "capsize_speed" else 2
                near = classify_modes(eigenvalues(p, x + 1e-6, compliance=c),
                                      compliant=c is not None)[0]
                if np.min(np.abs(lam.real)) < 1e-8 and abs(near[col].real) < 1e-4:
                    kind = "label"
        elif name == "weave_formation_speed":
            x, y = item[2], item[3]
            if abs(x - y) < 1e-7:
                lo = eigenvalues(p, x - 1e-9, compliance=c)[0]
                hi = eigenvalues(p, x + 1e-9, compliance=c)[0]
                if np.count_nonzero(lo.imag) + 2 == np.count_nonzero(hi.imag):
                    kind = "sqrt"
        kinds.setdefault(i, set()).add(kind)
    out: dict[str, int] = {}
    for i, ks in kinds.items():
        if ks <= {"unexplained"} or ("unexplained" in ks and not ks & {"jump", "label"}):
            key = "unexplained"
        else:
            key = "+".join(sorted(ks - {"unexplained"}))
        out[key] = out.get(key, 0) + 1
    return out


@pytest.mark.parametrize("comp", [None, Compliance.wheel(), Compliance(400.0, 3.0, 0.3)])
def test_coefficients_equal_numpy_poly_of_the_state_matrix(comp):
    rng = np.random.default_rng(7)
    designs = [random_design(rng) for _ in range(8)]
    coef = charpoly_coefficients(stack(designs, [comp] * 8))
    for i, d in enumerate(designs):
        mats = model_matrices(d, comp)
        for v in rng.uniform(0.0, 20.0, 6):
            ref = np.poly(state_matrices(mats, v)[0])  # monic, from the eigenvalues
            ours = coef[i] @ v ** np.arange(coef.shape[-1])
            assert ours[0] == pytest.approx(np.linalg.det(mats.M), rel=1e-14)
            assert_allclose(ours / ours[0], ref, rtol=1e-11, atol=1e-12 * np.abs(ref).max())


def test_hurwitz_by_routh_and_by_expansion_equal_lu_determinants():
    coef = charpoly_coefficients(stack([BENCH] * 4, [
        Compliance(k, 28.3, 0.137) for k in (2e3, 4018.0, 1e5, 1e10)]))
    v = np.linspace(0.0, 10.0, 11)
    a = np.einsum("dkj,jm->kdm", coef, v[None, :] ** np.arange(7)[:, None])  # (7, 4, 11)
    H = np.zeros((4, 11, 5, 5))
    for i in range(5):
        for j in range(5):
            k = 2 * j - i + 1
            if 0 <= k <= 6:
                H[..., i, j] = a[k]
    lu = np.linalg.det(H)
    scale = np.abs(lu).max(axis=1, keepdims=True)
    assert (np.abs(hurwitz_determinant(a) - lu) / scale).max() < 1e-13
    assert (np.abs(hurwitz_expanded(a) - lu) / scale).max() < 1e-12


def test_real_roots_finds_close_and_double_roots():
    # (t - 0.3)(t - 0.3 - 1e-6)(t - 0.7)^2 in Bernstein form on [0, 1]
    t = 0.5 - 0.5 * np.cos(np.arange(5) * np.pi / 4)
    vals = (t - 0.3) * (t - 0.3 - 1e-6) * (t - 0.7) ** 2
    k = np.arange(5)
    V = np.array([math.comb(4, i) for i in k]) * t[:, None] ** k * (1 - t[:, None]) ** (4 - k)
    _owner, lo, hi, cluster = real_roots(np.linalg.solve(V, vals)[None, :], tol=1e-12)
    singles = [(a, b) for a, b, c in zip(lo, hi, cluster) if not c]
    assert len(singles) == 2 and all(a <= 0.3 + 1e-6 and b >= 0.3 for a, b in singles)
    # the tangency at 0.7 is no crossing: at most a cluster, never a simple root
    assert not any(a <= 0.7 <= b for a, b, c in zip(lo, hi, cluster) if not c)


def test_benchmark_to_the_published_digits():
    cs = boundary_crossings(stack([BENCH]), v_min=0.0, v_max=10.0)
    assert list(cs.mode) == [WEAVE, CAPSIZE] and list(cs.direction) == [-1, 1]
    assert abs(cs.speed[0] - PUBLISHED[0]) < 1e-12
    assert abs(cs.speed[1] - PUBLISHED[1]) < 1e-12
    assert cs.omega[0] == pytest.approx(3.4350, abs=1e-4)  # weave frequency at v_w
    alg = stability_indexes(BENCH)
    grid = stability_indexes(BENCH, method="grid")
    worst, bad = max_difference([alg], [grid])
    assert not bad and max(worst.values()) < 1e-9


@pytest.mark.parametrize(("comp", "expect"), [
    (Compliance.wheel(), (4.344, 6.061, ())),
    (Compliance.assembly(), (4.358, 6.114, ())),
    (Compliance(4018.0, 14.2, 0.137), (4.359, 6.114, (7.5,))),
    (Compliance(4018.0, 2.83, 0.137), (4.360, 6.114, (1.3,))),
])
def test_table5_and_section_5_2_agree_with_the_grid(comp, expect):
    alg = stability_indexes(BENCH, compliance=comp)
    assert (round(alg.weave_speed, 3), round(alg.capsize_speed, 3)) == expect[:2]
    assert tuple(round(x, 1) for x in alg.wobble_speeds) == expect[2]
    grid = stability_indexes(BENCH, compliance=comp, method="grid")
    worst, bad = max_difference([alg], [grid])
    assert not bad, bad
    assert max(worst.values()) < 1e-9


def test_the_768_campaign_designs_agree_with_the_grid():
    rigid = rigid_campaign()
    drop = least_influential(run_study(rigid))
    for defn in (rigid, compliance_campaign("wheel", rigid, drop),
                 compliance_campaign("assembly", rigid, drop)):
        inputs = [defn.run_inputs(row) for row in defn.design_matrix()]
        params = [p for p, _ in inputs]
        comps = [c for _, c in inputs]
        alg = analyse_designs(params, comps)
        grid = analyse_designs(params, comps, method="grid", dv=0.02)
        worst, bad = max_difference(alg, grid)
        assert not bad, (defn.name, bad[:5])
        assert max(worst.values()) < 1e-9


def test_random_physical_designs_agree_with_the_grid():
    rng = np.random.default_rng(2024)
    designs = [random_design(rng) for _ in range(1000)]
    comps = [random_compliance(rng) for _ in range(300)]
    for ds, cs in ((designs, None), (designs[:300], comps)):
        alg = analyse_designs(ds, cs)
        grid = analyse_designs(ds, cs, method="grid", dv=0.02)
        worst, bad = max_difference(alg, grid)
        kinds = explain(bad, ds, cs)
        assert "unexplained" not in kinds, [b for b in bad][:5]
        # the understood differences are rare
        assert sum(kinds.values()) <= 0.03 * len(ds), kinds
        bad_designs = {b[0] for b in bad}
        agree = [(a, g) for k, (a, g) in enumerate(zip(alg, grid)) if k not in bad_designs]
        worst, bad = max_difference(*zip(*agree))
        assert not bad and max(worst.values()) < 1e-9
        # the sample holds the cases that matter
        assert any(not r.self_stable for r in alg)
        assert any(math.isnan(r.weave_speed) for r in alg)
        assert any(r.self_stable for r in alg)
    assert sum(len(r.wobble_speeds) >= 1 for r in alg) > 30


def _wobble_re(params, comp, v):
    return classify_modes(eigenvalues(params, v, compliance=comp), compliant=True)[0, 4].real


def test_wobble_crossing_twice_within_a_grid_step_is_found():
    # A soft, lightly damped front assembly whose wobble is unstable over a speed
    # window; c_beta is tuned so the window is 0.004 m/s wide, inside one 0.01 m/s
    # grid step, where the grid path sees no sign change at all.
    bike = BENCH.replace(c=0.07826, lam=0.29612)

    def crossings(c_beta):
        cs = boundary_crossings(stack([bike], [Compliance(400.357, c_beta, 0.33144)]),
                                v_min=0.0, v_max=10.0)
        return cs.speed[cs.mode == WOBBLE]

    def width(c_beta):
        s = crossings(c_beta)
        return (s[1] - s[0] if s.size == 2 else 0.0) - 0.004

    c_beta = brentq(width, 11.0, 11.9, xtol=1e-12)
    comp = Compliance(400.357, c_beta, 0.33144)
    v1, v2 = crossings(c_beta)
    assert v2 - v1 == pytest.approx(0.004, abs=1e-6)
    # independent check: brentq on the eigenvalues' real part either side of the middle
    mid = 0.5 * (v1 + v2)
    assert _wobble_re(bike, comp, mid) > 0
    r1 = brentq(lambda v: _wobble_re(bike, comp, v), v1 - 0.002, mid, xtol=1e-14)
    r2 = brentq(lambda v: _wobble_re(bike, comp, v), mid, v2 + 0.002, xtol=1e-14)
    assert abs(r1 - v1) < 1e-9 and abs(r2 - v2) < 1e-9
    alg = stability_indexes(bike, compliance=comp)
    assert alg.wobble_speeds == pytest.approx((v1, v2), abs=1e-12)
    grid = stability_indexes(bike, compliance=comp, method="grid")
    if math.floor(v1 / 0.01) == math.floor(v2 / 0.01):
        assert grid.wobble_speeds == ()  # both crossings inside one grid step: missed
    fine = stability_indexes(bike, compliance=comp, method="grid", dv=0.001,
                             v_min=v1 - 0.05, v_max=v2 + 0.05)
    assert fine.wobble_speeds == pytest.approx((v1, v2), abs=1e-9)


def test_wobble_crossing_twice_and_weave_crossing_twice_against_brentq():
    # a soft front assembly: wobble unstable from 3.81 to 8.83 m/s
    bike = BENCH.replace(c=0.07826033361286512, lam=0.2961217924833431)
    comp = Compliance(400.3570114651211, 10.086017054097503, 0.3314396236250203)
    cs = boundary_crossings(stack([bike], [comp]), v_min=0.0, v_max=10.0)
    wob = cs.speed[cs.mode == WOBBLE]
    assert list(cs.direction[cs.mode == WOBBLE]) == [1, -1]
    for v in wob:
        ref = brentq(lambda x: _wobble_re(bike, comp, x), v - 0.05, v + 0.05, xtol=1e-14)
        assert abs(ref - v) < 1e-9
    # a nearly trail-less rigid bicycle: weave goes unstable at 1.95 m/s and
    # stable again at 9.48 m/s
    p = BENCH.replace(w=1.1759316697350608, c=0.004869869407721655, lam=0.303868803122219,
                      rR=0.2903497432888114, xB=0.36920880418780405, zB=-0.7528751629578636,
                      mB=91.54887636265592, mH=4.234465126062589, rF=0.3387123710410206)
    cs = boundary_crossings(stack([p]), v_min=0.0, v_max=10.0)
    weave = cs.speed[cs.mode == WEAVE]
    assert weave.size == 2 and list(cs.direction[cs.mode == WEAVE]) == [1, -1]

    def weave_re(x):
        return classify_modes(eigenvalues(p, x), compliant=False)[0, 0].real

    for v in weave:
        assert abs(brentq(weave_re, v - 0.05, v + 0.05, xtol=1e-14) - v) < 1e-9


def test_no_self_stable_range_agrees_with_the_grid():
    p = BENCH.replace(c=0.0, xB=0.0, zB=-0.6)
    alg = stability_indexes(p, v_max=15.0)
    grid = stability_indexes(p, v_max=15.0, method="grid")
    assert alg.capsize_speed < alg.weave_speed and alg.stable_area == 0.0
    worst, bad = max_difference([alg], [grid])
    assert not bad and max(worst.values()) < 1e-9


def test_speed_range_not_from_zero_and_method_checked():
    alg = stability_indexes(BENCH, v_min=4.0, v_max=7.0)
    assert alg.weave_speed == pytest.approx(PUBLISHED[0], abs=1e-12)
    assert math.isnan(stability_indexes(BENCH, v_min=5.0).weave_speed)
    with pytest.raises(ValueError, match="method"):
        analyse_designs([BENCH], method="eigen")
    with pytest.raises(ValueError, match="speed range"):
        boundary_crossings(stack([BENCH]), v_min=3.0, v_max=1.0)


def test_stability_command_method_option(capsys):
    import json

    from bikemodel.cli import main

    out = {}
    for method in ("algebraic", "grid"):
        assert main(["stability", "--compliance", "assembly", "--json", "--method", method]) == 0
        out[method] = json.loads(capsys.readouterr().out)
    for key in ("weave_speed", "capsize_speed", "stable_area", "weave_formation_speed"):
        assert abs(out["algebraic"][key] - out["grid"][key]) < 1e-9
    assert main(["stability", "--method", "eigen"]) == 2
    assert "--method" in capsys.readouterr().err


def _with_bad_design(factor, index=3, n=6):
    """Stacked compliant benchmark matrices, design ``index``'s mass matrix times ``factor``."""
    mats = stack([BENCH] * n, [Compliance.assembly()] * n)
    M = mats.M.copy()
    M[index] = M[index] * factor if np.isfinite(factor) else factor
    return ModelMatrices(M, mats.C1, mats.K0, mats.K2, mats.C, mats.K)


@pytest.mark.parametrize("factor", [np.nan, np.inf, 1e300])
def test_non_finite_coefficients_are_refused_naming_the_design(factor):
    # a nan has no sign: the root isolation once split its intervals at every level
    # (a 1e300 kg level filled 24 GB); now a ParameterError names the design
    import resource

    from bikemodel.errors import ParameterError

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(ParameterError, match=r"^design 3: .*coefficients are not all finite"):
        boundary_crossings(_with_bad_design(factor), v_min=0.0, v_max=10.0)
    # the index is the design's in the caller's list, also across chunks
    with pytest.raises(ParameterError, match=r"^design 3: "):
        analyse_designs(_with_bad_design(factor), chunk=2)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # kB


def test_overflowing_boundary_polynomial_is_refused():
    # finite coefficients (det M ~ 1e180) whose Hurwitz determinant (degree 5 in
    # them) overflows on the range
    from bikemodel.errors import ParameterError

    with pytest.raises(ParameterError, match=r"^design 3: .*boundary polynomial values"):
        boundary_crossings(_with_bad_design(1e60), v_min=0.0, v_max=10.0)


def test_real_roots_refuses_nan_coefficients():
    with pytest.raises(ValueError, match="row 1"):
        real_roots(np.array([[1.0, -1.0, 1.0], [1.0, np.nan, -1.0]]))
