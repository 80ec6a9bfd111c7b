"""The Levenberg-Marquardt solver behind the circle fit, against lmfit and scipy.

The circle fit's two least-squares problems were solved with :func:`lmfit.minimize` until
its import (1.5 s) was found to cost more than the whole pipeline's fits. These tests
solve the same problems, from other starting points, with lmfit (MINPACK's ``lmdif``)
and with :func:`scipy.optimize.least_squares` (trust region reflective), and require
the same minimum: a cost no higher than theirs to 1e-12 relative, and the same
parameters to what a flat minimum determines. Near a minimum the cost changes by the
square of a parameter change, so parameters whose costs agree to machine precision
(1e-16) may still differ by ~1e-8 relative along the valley of a short, noisy arc.
"""

import lmfit
import numpy as np
import pytest
from scipy.optimize import least_squares

from modalid.circlefit import circle_fit, fit_circle
from modalid.lsq import levenberg_marquardt


def _rosenbrock(p):
    a, b = p[:, :1], p[:, 1:2]
    r = np.concatenate([10 * (b - a**2), 1 - a], axis=1)
    J = np.stack([np.concatenate([-20 * a, -np.ones_like(a)], axis=1),
                  np.concatenate([10 * np.ones_like(a), np.zeros_like(a)], axis=1)], axis=2)
    return r, J


def test_a_batch_of_rosenbrock_problems_reaches_the_known_minimum():
    starts = np.array([[-1.2, 1.0], [2.0, -1.0], [0.0, 0.0], [1.0, 1.0]])
    p = levenberg_marquardt(_rosenbrock, starts, iterations=500)
    np.testing.assert_allclose(p, 1.0, rtol=0, atol=1e-10)   # minimum (1, 1), cost 0


def test_a_bound_that_holds_the_minimum_is_reached_and_kept():
    # minimise (p - 3)^2 with p <= 2: the constrained minimum is the bound itself
    def f(p):
        return p - 3.0, np.ones((p.shape[0], 1, 1))
    p = levenberg_marquardt(f, np.array([[0.0], [1.9]]), upper=np.array([2.0]))
    np.testing.assert_array_equal(p, 2.0)


@pytest.mark.parametrize("seed", range(5))
def test_fit_circle_equals_lmfit_on_noisy_arcs(seed):
    rng = np.random.default_rng(seed)
    c, R = complex(*rng.normal(0, 3, 2)), rng.uniform(0.5, 4)
    t = np.sort(rng.uniform(0, rng.uniform(1.5, 6.0), 12))
    z = c + R * np.exp(1j * t) + 0.05 * R * (rng.standard_normal(12)
                                             + 1j * rng.standard_normal(12))
    centre, radius, res = fit_circle(z)

    params = lmfit.Parameters()
    params.add("xc", value=centre.real + 0.1 * R)   # lmfit from a different start
    params.add("yc", value=centre.imag - 0.1 * R)
    params.add("r", value=1.2 * radius, min=0)

    def resid(p):
        return np.abs(z - (p["xc"].value + 1j * p["yc"].value)) - p["r"].value
    out = lmfit.minimize(resid, params, method="leastsq", xtol=1e-14, ftol=1e-14)
    ref = complex(out.params["xc"].value, out.params["yc"].value)

    def cost(c, r):
        return np.sum((np.abs(z - c) - r) ** 2)
    assert cost(centre, radius) <= cost(ref, out.params["r"].value) * (1 + 1e-12)
    assert abs(centre - ref) <= 1e-6 * R
    assert radius == pytest.approx(out.params["r"].value, rel=1e-6)
    assert res == pytest.approx(np.sqrt(cost(centre, radius) / z.size) / radius, rel=1e-12)


def _sdof(f, fn, zeta, A, R, noise, rng):
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    Y = 1j * w * A / (wn**2 - w**2 + 2j * zeta * wn * w) + R
    scale = noise * np.abs(Y).max()
    return Y + scale * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))


@pytest.mark.parametrize("seed", range(4))
def test_circle_fit_equals_the_same_two_fits_done_by_scipy(seed):
    # one noisy mode with a neighbour's residual; the circle, the angles and the start
    # are those of circle_fit, then scipy solves both problems independently
    rng = np.random.default_rng(100 + seed)
    f = np.arange(60.0, 90.0, 0.25)
    Y = _sdof(f, 73.9, 0.013, 0.4 - 0.2j, 2e-4 + 1e-4j, 0.01, rng)
    fit = circle_fit(f, Y)
    zp = fit.points
    u0 = zp.mean()
    sc = np.abs(zp - u0).max()

    def circ(p):                                   # on the same conditioned coordinates
        return np.abs((zp - u0) / sc - (p[0] + 1j * p[1])) - p[2]
    c0 = (fit.centre - u0) / sc
    sol = least_squares(circ, [c0.real * 1.05, c0.imag * 0.95, fit.radius / sc * 1.1],
                        bounds=([-np.inf, -np.inf, 0], np.inf), xtol=1e-15, ftol=1e-15,
                        gtol=1e-15)
    mine = np.r_[c0.real, c0.imag, fit.radius / sc]
    assert np.sum(circ(mine) ** 2) <= np.sum(circ(sol.x) ** 2) * (1 + 1e-12)
    assert abs(u0 + sc * (sol.x[0] + 1j * sol.x[1]) - fit.centre) <= 1e-6 * fit.radius
    assert sol.x[2] * sc == pytest.approx(fit.radius, rel=1e-6)

    w = 2 * np.pi * fit.frequency_points_hz
    theta = np.unwrap(np.angle(zp - fit.centre))

    def law(q):
        return q[0] - 2 * np.arctan((w**2 - q[1] ** 2) / (2 * q[2] * q[1] * w)) - theta
    start = [fit.theta_n + 0.05, 2 * np.pi * fit.frequency_hz * 1.001, fit.damping_ratio * 1.3]
    sol = least_squares(law, start, bounds=([-np.inf, 0, 1e-7], [np.inf, np.inf, 0.5]),
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    from modalid.circlefit import angle_law_residuals
    from modalid.lsq import levenberg_marquardt as lm
    # our own solver from the same start: same cost as scipy's, and the same f
    mine = lm(angle_law_residuals(w, theta[None]), np.array([start]),
              lower=np.array([-np.inf, 0, 1e-7]), upper=np.array([np.inf, np.inf, 0.5]))[0]
    assert np.sum(law(mine) ** 2) <= np.sum(law(sol.x) ** 2) * (1 + 1e-12)
    assert sol.x[1] / (2 * np.pi) == pytest.approx(fit.frequency_hz, rel=1e-10)
    assert mine[1] / (2 * np.pi) == pytest.approx(fit.frequency_hz, rel=1e-10)
    assert sol.x[0] == pytest.approx(fit.theta_n, abs=1e-7)
    # and the fit itself is sound: with 1 % noise the mode is found within 4 % of its
    # half-power bandwidth (1.9 Hz); the reported damping is the mean of the pairwise
    # estimates (Ewins eq. 4.23), not the fitted zeta, within 5 %
    assert fit.frequency_hz == pytest.approx(73.9, abs=0.04 * 2 * 0.013 * 73.9)
    assert fit.damping_ratio == pytest.approx(0.013, rel=0.05)
