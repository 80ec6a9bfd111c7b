"""Kennedy-Pancu circle fit of one mode on the Nyquist plot of a mobility FRF.

Near a lightly damped mode with viscous damping the **mobility**

    Y(omega) = i omega A / (omega_n^2 - omega^2 + 2 i zeta omega_n omega) + R

(``A`` the complex modal constant, ``R`` the nearly constant contribution of the other
modes) is an exact circle of diameter ``D = |A| / (2 zeta omega_n)``, traversed
clockwise as frequency rises. Measured from the centre, the angle of each point obeys

    tan((theta_n - theta) / 2) = (omega^2 - omega_n^2) / (2 zeta omega_n omega),    (1)

where ``theta_n = arg A`` is the angle of the resonance point (Ewins 2000, section 4.3).
The fit proceeds as Kennedy and Pancu (1947) did:

1. a circle is fitted to the points around the peak (algebraic fit, then geometric
   least squares by Levenberg-Marquardt, :mod:`modalid.lsq`);
2. the natural frequency is where the sweep rate ``d theta / d omega`` is largest: the
   largest angle spacing between adjacent lines brackets it, and (1) fitted to the angles
   of the selected points locates it between lines;
3. the damping comes from every pair of points ``a`` above and ``b`` below resonance,
   ``zeta = (omega_a^2 - omega_b^2) / (2 omega_n (omega_a tan(theta_a/2) + omega_b
   tan(theta_b/2)))`` with ``theta_a, theta_b`` their angles from the resonance point;
   the mean is reported and the relative scatter is a quality figure;
4. the modal constant is ``A = 2 zeta omega_n D exp(i theta_n)``.

Every step is exact for a single mode plus a constant, so the fit is exact on analytic
data whatever the frequency resolution.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .errors import FitError
from .lsq import levenberg_marquardt

__all__ = ["CircleFit", "CircleSteps", "circle_fit", "circle_steps", "fit_circle"]


class CircleFit(NamedTuple):
    """Result of :func:`circle_fit`.

    Attributes
    ----------
    frequency_hz : float
        Natural frequency [Hz] (of the data as given, i.e. windowed).
    damping_ratio : float
        Viscous damping ratio [-] (windowed).
    modal_constant : complex
        ``A`` of the module's equation, [1/kg] for acceleration-per-force data
        converted to mobility (``A = phi_j phi_k`` for mass-normalised shapes).
    centre : complex
        Circle centre [(m/s)/N].
    radius : float
        Circle radius [(m/s)/N].
    residual : float
        RMS distance of the points from the circle over the radius [-].
    damping_scatter : float
        Standard deviation over mean of the pairwise damping estimates [-].
    frequency_points_hz : ndarray
        Frequencies of the points fitted [Hz].
    points : ndarray, complex
        Mobility values fitted.
    theta_n : float
        Angle of the resonance point seen from the centre [rad].
    """

    frequency_hz: float
    damping_ratio: float
    modal_constant: complex
    centre: complex
    radius: float
    residual: float
    damping_scatter: float
    frequency_points_hz: np.ndarray
    points: np.ndarray
    theta_n: float

    def circle(self, n: int = 181) -> np.ndarray:
        """``n`` points of the fitted circle (complex), for plotting."""
        t = np.linspace(0.0, 2 * np.pi, n)
        return self.centre + self.radius * np.exp(1j * t)

    def model(self, frequency_hz: np.ndarray) -> np.ndarray:
        """Mobility of the fitted mode plus the circle's offset at ``frequency_hz``."""
        w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
        wn = 2 * np.pi * self.frequency_hz
        sdof = 1j * w * self.modal_constant / (wn**2 - w**2 + 2j * self.damping_ratio * wn * w)
        offset = self.centre - self.modal_constant / (4 * self.damping_ratio * wn)
        return sdof + offset


def circle_residuals(x: np.ndarray, y: np.ndarray):
    """Residuals ``|z - c| - R`` and Jacobian of circles ``p = (x_c, y_c, R)`` through
    points ``x + i y`` of shape ``(B, n)``, for :func:`~modalid.lsq.levenberg_marquardt`."""
    def resid_jac(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dx, dy = x - p[:, :1], y - p[:, 1:2]
        d = np.hypot(dx, dy)
        dd = np.where(d > 0, d, 1.0)
        J = np.stack([-dx / dd, -dy / dd, -np.ones_like(d)], axis=2)
        return d - p[:, 2:3], J
    return resid_jac


def algebraic_circle(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Kasa's algebraic circles ``(x_c, y_c, R)`` through points of shape ``(B, n)``:
    least squares of ``[2x, 2y, 1] s = x^2 + y^2``, ``R^2 = s_3 + x_c^2 + y_c^2``."""
    D = np.stack([2 * x, 2 * y, np.ones_like(x)], axis=2)
    Dt = np.swapaxes(D, 1, 2)
    s = np.linalg.solve(Dt @ D, Dt @ (x**2 + y**2)[..., None])[..., 0]
    r0 = np.sqrt(np.maximum(s[:, 2] + s[:, 0] ** 2 + s[:, 1] ** 2, 1e-30))
    return np.column_stack([s[:, 0], s[:, 1], r0])


def angle_law_residuals(w: np.ndarray, theta: np.ndarray):
    """Residuals of equation (1) and Jacobian for ``q = (theta_n, omega_n, zeta)`` given
    the angles ``theta`` (shape ``(B, n)``) of the points at ``w`` [rad/s] (shape ``(n,)``),
    for :func:`~modalid.lsq.levenberg_marquardt`."""
    def resid_jac(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        th_n, wn, zeta = q[:, :1], q[:, 1:2], q[:, 2:3]
        u = (w**2 - wn**2) / (2 * zeta * wn * w)
        k = -2.0 / (1.0 + u**2)
        du_dwn = -w / (2 * zeta * wn**2) - 1.0 / (2 * zeta * w)
        J = np.stack([np.ones_like(u), k * du_dwn, k * (-u / zeta)], axis=2)
        return th_n - 2 * np.arctan(u) - theta, J
    return resid_jac


#: bounds of ``(theta_n, omega_n, zeta)`` in the fit of equation (1)
ANGLE_LAW_LOWER = np.array([-np.inf, 0.0, 1e-7])
ANGLE_LAW_UPPER = np.array([np.inf, np.inf, 0.5])
CIRCLE_LOWER = np.array([-np.inf, -np.inf, 0.0])


def fit_circle(z: np.ndarray) -> tuple[complex, float, float]:
    """Least-squares circle through complex points.

    Parameters
    ----------
    z : ndarray, complex, shape (n,)
        At least three points, not collinear.

    Returns
    -------
    centre : complex
    radius : float
    residual : float
        RMS of ``|z - centre| - radius`` over ``radius``.

    Notes
    -----
    The algebraic (Kasa) fit, linear in ``(2 x_c, 2 y_c, R^2 - |c|^2)``, starts a
    geometric fit minimising ``sum (|z - c| - R)^2`` by Levenberg-Marquardt
    (:func:`modalid.lsq.levenberg_marquardt`), on coordinates centred on the points'
    mean and scaled by their largest distance from it.
    """
    z = np.asarray(z, dtype=complex)
    if z.size < 3:
        raise FitError(f"a circle needs at least 3 points, got {z.size}")
    scale = float(np.max(np.abs(z - z.mean())))
    if not np.isfinite(scale) or scale == 0:
        raise FitError("the points to fit a circle to coincide or are not finite")
    u = (z - z.mean()) / scale            # conditioned coordinates
    x, y = u.real[None], u.imag[None]
    try:
        p0 = algebraic_circle(x, y)
    except np.linalg.LinAlgError:
        raise FitError("the points to fit a circle to are collinear") from None
    resid_jac = circle_residuals(x, y)
    p = levenberg_marquardt(resid_jac, p0, lower=CIRCLE_LOWER)
    xc, yc, r = p[0]
    if not (np.isfinite(r) and r > 0):
        raise FitError("the circle fit did not converge")
    res = float(np.sqrt(np.mean(resid_jac(p)[0] ** 2)) / r)
    return complex(z.mean() + scale * (xc + 1j * yc)), float(r * scale), res


def _select(f: np.ndarray, a2: np.ndarray, k: int, n_min_side: int) -> tuple[int, int]:
    """Lines [lo, hi) around peak k: down to ~1/5 of the peak power, >= n_min_side a side."""
    level = a2[k] / 5.0                    # |u| <= 2, i.e. theta within +-127 deg
    lo = k
    while lo > 0 and a2[lo - 1] < a2[lo] and (a2[lo - 1] >= level or k - lo < n_min_side):
        lo -= 1
    hi = k
    while hi < a2.size - 1 and a2[hi + 1] < a2[hi] and (a2[hi + 1] >= level
                                                        or hi - k < n_min_side):
        hi += 1
    return lo, hi + 1


class CircleSteps(NamedTuple):
    """Steps 1-3 of the module's fit for rows of FRF points (:func:`circle_steps`).

    Arrays of shape ``(B,)``, one entry per row; ``failure`` is 0 where the row was
    fitted, else the first check that failed: 1 the points coincide or are not finite,
    2 the geometric circle did not converge, 3 the points do not sweep monotonically
    round it, 4 the natural frequency falls outside them, 5 no points on both sides of
    the resonance, 6 a mean pairwise damping that is not positive.
    """

    centre: np.ndarray
    radius: np.ndarray
    residual: np.ndarray
    flip: np.ndarray
    wn: np.ndarray
    theta_n: np.ndarray
    zeta: np.ndarray
    scatter: np.ndarray
    failure: np.ndarray


def circle_steps(frequency_hz: np.ndarray, Y: np.ndarray) -> CircleSteps:
    """Steps 1-3 of the circle fit on fixed lines, for every row of ``Y`` at once.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n,)
        Lines fitted [Hz] (at least 3).
    Y : ndarray, complex, shape (B, n)
        Mobility on those lines, one FRF per row.

    Returns
    -------
    CircleSteps
        Circle (step 1, in each row's own sweep direction: ``flip`` where the data run
        anticlockwise, whose angles are mirrored), ``theta_n``, ``omega_n`` [rad/s] of
        the angle law with ``1e-7 <= zeta <= 0.5`` (step 2), and the mean and relative
        standard deviation of the pairwise damping estimates (step 3). The two
        least-squares problems of every row are iterated together
        (:func:`modalid.lsq.levenberg_marquardt`).

    Raises
    ------
    numpy.linalg.LinAlgError
        A row's points are collinear (no algebraic circle).
    """
    w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    Z = np.asarray(Y, dtype=complex)
    B, n = Z.shape
    failure = np.zeros(B, dtype=int)

    def fail(bad: np.ndarray, code: int) -> None:
        failure[(failure == 0) & bad] = code

    finite = np.all(np.isfinite(Z), axis=1)
    Z = np.where(finite[:, None], Z, 1.0 + np.arange(n)[None, :] * 1j)  # placeholder rows
    zm = Z.mean(axis=1, keepdims=True)
    scale = np.max(np.abs(Z - zm), axis=1, keepdims=True)
    fail(~finite | ~(scale[:, 0] > 0), 1)
    U = (Z - zm) / np.where(scale > 0, scale, 1.0)     # conditioned coordinates
    x, y = U.real, U.imag
    resid_jac = circle_residuals(x, y)
    p = levenberg_marquardt(resid_jac, algebraic_circle(x, y), lower=CIRCLE_LOWER)
    fail(~(np.isfinite(p[:, 2]) & (p[:, 2] > 0)), 2)
    r = np.where(p[:, 2] > 0, p[:, 2], 1.0)
    residual = np.sqrt(np.mean(resid_jac(p)[0] ** 2, axis=1)) / r
    centre = zm[:, 0] + scale[:, 0] * (p[:, 0] + 1j * p[:, 1])
    # a clockwise sweep is the e^{+i omega t} convention; mirror data swept the other way
    theta = np.unwrap(np.angle(Z - centre[:, None]), axis=1)
    flip = np.mean(np.diff(theta, axis=1), axis=1) > 0
    theta = np.where(flip[:, None], -theta, theta)
    spacing = -np.diff(theta, axis=1) / np.diff(w)[None, :]   # sweep rate between lines
    fail(~np.all(spacing > 0, axis=1), 3)
    j = np.argmax(spacing, axis=1)
    rows = np.arange(B)
    wn0 = 0.5 * (w[j] + w[j + 1])
    th0 = 0.5 * (theta[rows, j] + theta[rows, j + 1])
    # d theta / d omega = 1 / (zeta omega_n) at omega_n
    z0 = np.clip(1.0 / (wn0 * np.where(spacing[rows, j] > 0, spacing[rows, j], 1.0)),
                 1e-7, 0.5)
    # rows that failed above are iterated too (flagged already): their trials at the
    # omega_n = 0 bound divide by zero, and are refused as non-finite
    with np.errstate(divide="ignore", invalid="ignore"):
        q = levenberg_marquardt(angle_law_residuals(w, theta),
                                np.column_stack([th0, wn0, z0]),
                                lower=ANGLE_LAW_LOWER, upper=ANGLE_LAW_UPPER)
    th_n, wn = q[:, 0], q[:, 1]
    fail(~((wn > w[0]) & (wn < w[-1])), 4)
    # damping from every pair of points either side of resonance (Ewins eq. 4.23)
    dth = th_n[:, None] - theta                               # > 0 above resonance
    above, below = dth > 1e-9, dth < -1e-9
    fail(~(above.any(axis=1) & below.any(axis=1)), 5)
    ta = np.tan(dth / 2)                                      # (B, n)
    wa, wb = w[None, :, None], w[None, None, :]
    num = wa**2 - wb**2
    den = 2 * wn[:, None, None] * (wa * ta[:, :, None] + wb * (-ta)[:, None, :])
    pair = above[:, :, None] & below[:, None, :]
    count = np.maximum(pair.sum(axis=(1, 2)), 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        zetas = np.where(pair, num / np.where(pair, den, 1.0), 0.0)
        zeta = zetas.sum(axis=(1, 2)) / count
        spread = np.sqrt(np.where(pair, (zetas - zeta[:, None, None]) ** 2, 0.0)
                         .sum(axis=(1, 2)) / count)
    fail(~(zeta > 0), 6)   # a damping ratio must be positive: the points are not one mode's
    scatter = np.where(zeta > 0, spread / np.where(zeta > 0, zeta, 1.0), np.nan)
    return CircleSteps(centre, r * scale[:, 0], residual, flip, wn, th_n, zeta, scatter,
                       failure)


def circle_fit(frequency_hz: np.ndarray, Y: np.ndarray, peak_index: int | None = None, *,
               n_min_side: int = 2) -> CircleFit:
    """Kennedy-Pancu circle fit of the mode nearest ``peak_index`` of a mobility FRF.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Frequencies [Hz].
    Y : ndarray, complex, shape (n_freq,)
        Mobility [(m/s)/N] (use :func:`modalid.frf.convert_form`): only mobility gives an
        exact circle for viscous damping.
    peak_index : int, optional
        A line near the peak; the local maximum of ``|Y|`` reached by climbing from it is
        used. Default: the global maximum.
    n_min_side : int
        Minimum number of points either side of the peak (2 or more).

    Returns
    -------
    CircleFit

    Raises
    ------
    FitError
        Peak on the edge of the data, too few points around it, a degenerate circle,
        angles that do not sweep through the resonance, or a mean damping from the pairs
        of points that is not positive.
    """
    f = np.asarray(frequency_hz, dtype=float)
    Y = np.asarray(Y, dtype=complex)
    if not np.all(np.isfinite(Y)):
        raise FitError("FRF contains NaN or inf values")
    if n_min_side < 2:
        raise ValueError(f"n_min_side must be at least 2, not {n_min_side}")
    a2 = np.abs(Y) ** 2
    k = int(np.argmax(a2)) if peak_index is None else int(peak_index)
    while 0 < k < a2.size - 1 and (a2[k - 1] > a2[k] or a2[k + 1] > a2[k]):
        k = k - 1 if a2[k - 1] > a2[k + 1] else k + 1
    lo, hi = _select(f, a2, k, n_min_side)
    if k - lo < n_min_side or hi - 1 - k < n_min_side:
        raise FitError(f"fewer than {n_min_side} lines either side of the peak at "
                       f"{f[k]:g} Hz to fit a circle to")
    fp, zp = f[lo:hi], Y[lo:hi]
    try:
        c = circle_steps(fp, zp[None])
    except np.linalg.LinAlgError:
        raise FitError("the points to fit a circle to are collinear") from None
    wn, zeta, radius = float(c.wn[0]), float(c.zeta[0]), float(c.radius[0])
    fn = wn / 2 / np.pi
    failed = {
        1: "the points to fit a circle to coincide or are not finite",
        2: "the circle fit did not converge",
        3: f"the points around {f[k]:g} Hz do not sweep monotonically round the circle "
           "(noise or a neighbouring mode)",
        4: f"the circle fit near {f[k]:g} Hz put the natural frequency outside the points "
           "fitted",
        5: f"no points on both sides of the resonance at {fn:g} Hz",
        6: f"the circle near {fn:g} Hz gives a damping ratio of {zeta:.2g} from its pairs "
           "of points (noise or a neighbouring mode)",
    }.get(int(c.failure[0]))
    if failed is not None:
        raise FitError(failed)
    theta_n = -float(c.theta_n[0]) if c.flip[0] else float(c.theta_n[0])
    # back to the data's own convention (a mirrored sweep's residue is the conjugate)
    A = 2 * zeta * wn * 2 * radius * np.exp(1j * theta_n)
    centre, res, scatter = complex(c.centre[0]), float(c.residual[0]), float(c.scatter[0])
    return CircleFit(float(wn / (2 * np.pi)), zeta, complex(A), centre, radius, res, scatter,
                     fp, zp, float(theta_n))
