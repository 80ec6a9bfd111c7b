"""The global fit (poly-reference LSCF + stabilization + LSFD) against known modes.

Ground truth the code did not produce:

- analytic FRFs written from the physics (:func:`modalfit_systems.modal_receptance`,
  the modal sum of Ewins eq. 2.83) with two references, estimated as H1 from noisy force
  AND response spectra (:func:`modalfit_systems.h1_with_noise`);
- the bundled, seeded multi-reference hammer simulations of ``modalid.synth``
  (time-domain hits, anti-alias filtering, 16-bit quantisation, exponential window),
  compared with their true modes;
- REAL measured accelerances from pyuff's example data (``tests/data/pyuff_measured``,
  see its README): no published modal parameters exist for them, so the checks are the
  ones a lab makes — every mode once, the same poles whatever the band, a synthesis that
  reproduces the measurement, and a flag on the damping the resolution cannot give.

Tolerances are the issue's: f within 0.05 %, zeta within 5 % where the data resolve it,
MAC > 0.99, and a ``damping_flag`` other than ``"ok"`` where they don't.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from modalfit_systems import (
    frfdata_from,
    h1_with_noise,
    modal_receptance,
    pyuff_measured,
    resolution_case,
    string_shapes,
)
from numpy.testing import assert_allclose

from modalid.errors import FitError
from modalid.fit import fit_modes
from modalid.frf import FRFData
from modalid.lscf import lscf_poles
from modalid.lsfd import frac, lsfd, mpd
from modalid.shapes import mac
from modalid.stabilization import StabilityThresholds, select_poles, stabilize

DATASETS = Path(__file__).resolve().parent.parent / "datasets"


def quiet_fit(frf, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fit_modes(frf, method="lscf", **kw)


def match(fit, fn):
    idx = np.array([int(np.argmin(np.abs(fit.frequency_hz - F))) for F in fn])
    assert len(set(idx.tolist())) == len(fn), "two true modes matched one identified mode"
    return idx


# --------------------------------------------------------------------------- estimator

def test_lscf_is_exact_on_noise_free_modal_frfs():
    fn, zeta = np.array([20.0, 20.5, 55.0, 56.5, 120.0]), np.array([0.01, 0.005, 5e-4, 0.02, 0.05])
    phi = string_shapes(12, 5, 1)
    f = np.arange(0, 200, 0.05)
    H = modal_receptance(f, fn, zeta, phi, phi[[2, 9]]) * -(2 * np.pi * f) ** 2
    t = lscf_poles(f, H, band=(0, 200), orders=[20])
    for F, Z in zip(fn, zeta, strict=True):
        k = int(np.argmin(np.abs(t.frequency_hz - F)))
        assert t.frequency_hz[k] == pytest.approx(F, rel=1e-8)
        assert t.damping_ratio[k] == pytest.approx(Z, rel=1e-6)


def test_band_above_zero_gives_the_same_poles():
    # the real-coefficient constraint mirrors poles about 0 Hz; the band [f_1, f_max] keeps
    # the z-mapping referred to 0 Hz, so nothing is biased by cutting the low lines away
    rng = np.random.default_rng(11)
    fn, zeta = np.array([31.0, 32.0, 47.0]), np.array([0.01, 0.008, 0.02])
    phi = string_shapes(8, 3, 2)
    f = np.arange(0, 80, 0.04)
    H = h1_with_noise(modal_receptance(f, fn, zeta, phi, phi[[1, 6]]), rng)
    frf = frfdata_from(H, f)
    fits = [quiet_fit(frf, band=b) for b in ((0.0, 80.0), (20.0, 80.0), (28.0, 60.0))]
    for fit in fits:
        idx = match(fit, fn)
        assert fit.n_modes == 3
        assert_allclose(fit.frequency_hz[idx], fn, rtol=5e-4)
        assert_allclose(fit.damping_ratio[idx], zeta, rtol=0.05)
    # the same data, three bands: the same poles to well inside the tolerance
    assert_allclose(fits[1].frequency_hz, fits[0].frequency_hz, rtol=1e-4)
    assert_allclose(fits[2].frequency_hz, fits[0].frequency_hz, rtol=1e-4)
    assert_allclose(fits[1].damping_ratio, fits[0].damping_ratio, rtol=0.02)


@pytest.mark.parametrize("separation", [0.02, 0.03, 0.05])
def test_close_modes_with_noise_on_both_channels(separation):
    # two modes 2-5 % apart, zeta 1 %: half-power bands overlap (2 zeta = 2 %)
    rng = np.random.default_rng(int(1000 * separation))
    fn = np.array([40.0, 40.0 * (1 + separation), 70.0])
    zeta = np.array([0.01, 0.01, 0.02])
    phi = string_shapes(10, 3, 3)
    f = np.arange(0, 100, 0.08)            # 10 lines in the narrowest half-power band
    H = h1_with_noise(modal_receptance(f, fn, zeta, phi, phi[[0, 7]]), rng, n_avg=8)
    fit = quiet_fit(frfdata_from(H, f), band=(20, 95))
    assert fit.n_modes == 3
    idx = match(fit, fn)
    assert_allclose(fit.frequency_hz[idx], fn, rtol=5e-4)
    assert_allclose(fit.damping_ratio[idx], zeta, rtol=0.05)
    assert np.all(np.diag(mac(fit.shapes[:, idx], phi)) > 0.99)
    assert list(fit.damping_flag) == ["ok"] * 3
    assert list(fit.damping_method) == ["lscf"] * 3
    g = fit.global_fit
    assert np.all(g.mode_correlation > 0.99)
    assert np.all(g.frf_correlation > 0.99)
    assert np.all(g.mpc > 0.99) and np.all(g.mpd < 3.0)      # real modes
    off = g.automac[~np.eye(3, dtype=bool)]
    assert np.all(off < 0.9)


@pytest.mark.parametrize(("zeta", "lines"), [
    (5e-4, 10.0), (5e-4, 2.0), (5e-4, 1.0), (5e-4, 0.5),
    (0.01, 10.0), (0.01, 1.0), (0.01, 0.5),
    (0.05, 10.0), (0.05, 2.0),
])
def test_damping_and_resolution_sweep(zeta, lines):
    # three modes 3 % and 5 % apart, all of damping zeta; the line spacing puts `lines`
    # lines inside the lowest mode's half-power band 2 zeta f_1
    fn, z, phi, f, H = resolution_case(zeta, lines)
    fit = quiet_fit(frfdata_from(H, f))
    idx = match(fit, fn)
    assert fit.n_modes == 3
    assert_allclose(fit.frequency_hz[idx], fn, rtol=5e-4)
    assert np.all(np.diag(mac(fit.shapes[:, idx], phi)) > 0.99)
    flags = np.array(fit.damping_flag)[idx]
    good = flags == "ok"
    # a damping value presented as good IS good ...
    assert_allclose(fit.damping_ratio[idx][good], z[good], rtol=0.05)
    # ... a half-power band under half a line is flagged, whatever the number
    assert np.all(flags[fit.global_fit.band_lines_per_mode[idx] < 0.5] != "ok")
    if lines >= 1.0:
        assert good.all(), "resolved modes must not be flagged"


def test_selection_never_merges_close_modes_even_with_loose_thresholds():
    # freq_tol 5 % reaches from one mode to the other: the order-to-order assignment keeps
    # them apart (one pole per order per chain)
    rng = np.random.default_rng(5)
    fn, zeta = np.array([60.0, 61.2]), np.array([0.004, 0.004])
    phi = string_shapes(6, 2, 5)
    f = np.arange(40, 80, 0.05)
    H = h1_with_noise(modal_receptance(f, fn, zeta, phi, phi[[0, 4]]), rng)
    t = lscf_poles(f, H, band=(40, 80), orders=range(2, 31))
    stab = stabilize(t, StabilityThresholds(freq_tol=0.05))
    sel = select_poles(t, stab)
    assert_allclose(np.sort(t.frequency_hz[sel.index]), fn, rtol=5e-4)
    assert len(sel.reason) == 2 and all("stable over" in r for r in sel.reason)


def test_user_choice_by_peaks_and_by_order():
    rng = np.random.default_rng(6)
    fn, zeta = np.array([25.0, 26.0, 40.0]), np.array([0.01, 0.01, 0.01])
    phi = string_shapes(6, 3, 6)
    f = np.arange(0.5, 60, 0.05)
    frf = frfdata_from(h1_with_noise(modal_receptance(f, fn, zeta, phi, phi[[0, 3]]), rng), f)
    by_peaks = quiet_fit(frf, peaks=(26.1, 39.5))
    assert_allclose(by_peaks.frequency_hz, fn[1:], rtol=5e-4)
    assert by_peaks.global_fit.selection.mode == "peaks"
    by_order = quiet_fit(frf, order=20)
    assert by_order.global_fit.selection.mode == "order"
    assert all("order 20" in r for r in by_order.global_fit.selection.reason)
    match(by_order, fn)
    with pytest.raises(FitError, match="no pole within 2 % of the given peak 33 Hz"):
        quiet_fit(frf, peaks=(33.0,))
    with pytest.raises(FitError, match="not evaluated"):
        quiet_fit(frf, order=99)
    with pytest.raises(FitError, match="too few"):
        quiet_fit(frf, band=(24, 27), orders=range(2, 200))


def test_lsfd_recovers_residues_and_residual_terms():
    # two modes in band, one far below and one far above: the residual terms take those
    fn, zeta = np.array([2.0, 30.0, 33.0, 400.0]), np.array([0.02, 0.01, 0.01, 0.02])
    phi = string_shapes(5, 4, 7)
    f = np.arange(20, 45, 0.02)
    H = modal_receptance(f, fn, zeta, phi, phi[[2]])
    wn = 2 * np.pi * fn
    lam = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    res = lsfd(f, H, lam[1:3], form="receptance")
    # exact residue of a real mode: phi_j phi_k / (2 i omega_d)
    expect = (phi[:, 1:3] * phi[2, 1:3])[:, None, :] / (2j * lam[1:3].imag)
    assert_allclose(res.residues, expect, rtol=0.02, atol=1e-3 * np.abs(expect).max())
    assert np.all(frac(H, res.synthesised) > 0.9999)
    no_res = lsfd(f, H, lam[1:3], form="receptance", lower_residual=False,
                  upper_residual=False)
    assert np.min(frac(H, no_res.synthesised)) < np.min(frac(H, res.synthesised))
    # mpd: 0 for a real shape, the phase of a rotated component otherwise
    assert mpd(np.array([1.0, -2.0, 0.5]))[0] == pytest.approx(0.0, abs=1e-12)
    assert mpd(np.array([1.0, 1j]))[0] == pytest.approx(45.0)


def test_json_holds_poles_per_order_marks_choice_and_quality():
    rng = np.random.default_rng(8)
    fn, zeta = np.array([25.0, 40.0]), np.array([0.01, 0.02])
    phi = string_shapes(4, 2, 8)
    f = np.arange(0.5, 60, 0.05)
    frf = frfdata_from(h1_with_noise(modal_receptance(f, fn, zeta, phi, phi[[0]]), rng), f)
    doc = quiet_fit(frf, orders=range(2, 21)).to_json_dict()
    lscf = doc["lscf"]
    assert [o["order"] for o in lscf["poles_per_order"]] == list(range(2, 21))
    assert set(lscf["poles_per_order"][-1]["stability"]) <= set("ofdvsx")
    assert len(lscf["selection"]["chosen"]) == 2
    assert all("stable over" in c["why"] for c in lscf["selection"]["chosen"])
    assert {"mpc", "mpd_deg", "frf_correlation"} <= set(lscf["quality"][0])
    assert np.array(lscf["automac"]).shape == (2, 2)
    assert [m["damping_flag"] for m in doc["modes"]] == ["ok", "ok"]
    assert [m["damping_method"] for m in doc["modes"]] == ["lscf", "lscf"]


# --------------------------------------------------------------------------- hammer tests

@pytest.fixture(scope="module")
def bundled_fork_wheel():
    from modalid.formats.hammer import load_test
    from modalid.frf import estimate_frf
    from modalid.windows import WindowSettings

    return estimate_frf(load_test(DATASETS / "fork_wheel" / "fork_wheel.h5"),
                        window=WindowSettings(exp_final=0.01))


def test_simulated_multi_reference_hammer_test(bundled_fork_wheel):
    # modalid.synth's seeded fork + wheel test: two references (W08+y, F05+x), 22 tri-axial
    # points, time-domain hits, exponential window; true modes from Table 3 with the
    # 24.99 / 26.86 Hz pair
    from modalid.synth import true_modes

    truth = true_modes("fork_wheel")
    fit = quiet_fit(bundled_fork_wheel, band=(9.0, 75.0))
    assert fit.n_modes == truth.frequency_hz.size
    idx = match(fit, truth.frequency_hz)
    assert_allclose(fit.frequency_hz[idx], truth.frequency_hz, rtol=5e-4)
    assert_allclose(fit.damping_ratio[idx], truth.damping_ratio, rtol=0.05)
    rows = [truth.dof_labels.index(lab) for lab in fit.output_labels]
    assert np.all(np.diag(mac(fit.shapes[:, idx], truth.shapes[rows])) > 0.99)
    assert list(fit.damping_flag) == ["ok"] * 4


# --------------------------------------------------------------------------- real data

@pytest.fixture(scope="module")
def measured() -> FRFData:
    """pyuff's measured accelerances: one accelerometer, hammer at three points."""
    return pyuff_measured(name="pyuff measured")


def test_real_measured_frfs(measured):
    full = quiet_fit(measured, band=(10, 1000))
    cut = quiet_fit(measured, band=(100, 1000))
    # six modes, each once, at the peaks of the measured FRFs
    assert full.n_modes == 6
    peaks = np.array([52, 142, 279, 460, 687, 959])
    assert np.all(np.abs(full.frequency_hz - peaks) < 1.0)
    # the same poles whatever the band's lower edge (the 52 Hz mode is outside the cut)
    assert cut.n_modes == 5
    assert_allclose(cut.frequency_hz, full.frequency_hz[1:], rtol=5e-5)
    # the synthesis reproduces every measured FRF
    assert np.all(full.global_fit.frf_correlation > 0.99)
    assert np.all(full.global_fit.mode_correlation > 0.95)
    # half-power bands of 0.06-0.25 lines: the damping cannot be resolved and says so
    assert np.all(full.global_fit.band_lines_per_mode < 0.5)
    assert list(full.damping_flag) == ["resolution-limited"] * 6


def test_incomplete_frf_matrix_is_fitted_from_its_best_reference():
    # each output measured from one of the two references only (NaN elsewhere)
    rng = np.random.default_rng(12)
    fn, zeta = np.array([25.0, 40.0]), np.array([0.01, 0.02])
    phi = string_shapes(6, 2, 9)
    f = np.arange(0.5, 60, 0.05)
    H = h1_with_noise(modal_receptance(f, fn, zeta, phi, phi[[0, 3]]), rng)
    H[:4, 1] = np.nan
    H[4:, 0] = np.nan
    fit = quiet_fit(frfdata_from(H, f))
    assert_allclose(fit.frequency_hz, fn, rtol=5e-4)
    assert_allclose(fit.damping_ratio, zeta, rtol=0.05)
    assert np.isnan(fit.modal_constants[0, 1]).all() and np.isfinite(fit.modal_constants[0, 0]).all()
