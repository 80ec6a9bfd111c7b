"""Peak picking, circle fit, exponential-window correction and the bundled datasets."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from modalfit_systems import frfdata, impulse_hits, make_test, three_dof
from numpy.testing import assert_allclose

from modalid.circlefit import circle_fit, fit_circle
from modalid.errors import FitError
from modalid.fit import fit_modes
from modalid.frf import estimate_frf
from modalid.peakpick import ResolutionWarning, find_mode_peaks, half_power, mode_indicator
from modalid.shapes import mac
from modalid.windows import WindowSettings

DATASETS = Path(__file__).resolve().parent.parent / "datasets"
#: The paper's Tables 1-3: (f [Hz], zeta [-]).
TABLES = {
    "fork": [(73.94, 0.0131), (87.38, 0.0267), (196.3, 0.00391)],
    "wheel": [(27.75, 0.01607), (99.66, 0.008707), (148.8, 0.01292)],
    "fork_wheel": [(17.7, 0.00181), (24.99, 0.00552), (26.86, 0.00586), (53.38, 0.01041)],
}


def sdof_mobility(f, fn, zeta, A, offset=0.0):
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    return 1j * w * A / (wn**2 - w**2 + 2j * zeta * wn * w) + offset


@pytest.mark.parametrize("lines_in_band", [3, 10])
@pytest.mark.parametrize("offset", [0.0, 0.01 + 0.02j])
def test_circle_fit_is_exact_on_a_single_mode(lines_in_band, offset):
    # a viscous single mode in mobility plus a constant is an exact circle and eq. (1) of
    # circlefit is exact, so only round-off remains, whatever the resolution
    fn, zeta, A = 50.0, 0.01, 0.3 - 0.2j
    df = 2 * zeta * fn / lines_in_band
    f = np.arange(df / 3, 100, df)
    c = circle_fit(f, sdof_mobility(f, fn, zeta, A, offset))
    assert c.frequency_hz == pytest.approx(fn, rel=1e-10)
    assert c.damping_ratio == pytest.approx(zeta, rel=1e-8)
    assert abs(c.modal_constant / A - 1) < 1e-8
    assert c.residual < 1e-10 and c.damping_scatter < 1e-8
    exact = sdof_mobility(f, fn, zeta, A, offset)
    assert_allclose(c.model(f), exact, rtol=0, atol=1e-8 * np.abs(exact).max())
    ring = c.circle()
    assert_allclose(np.abs(ring - c.centre), c.radius)


def test_circle_fit_of_the_mirrored_convention():
    # data written with exp(-i omega t) are the complex conjugate: same pole, conjugate A
    f = np.arange(0.1, 100, 0.2)
    c = circle_fit(f, np.conj(sdof_mobility(f, 40.0, 0.02, 1.0 + 0.5j)))
    assert c.frequency_hz == pytest.approx(40.0, rel=1e-10)
    assert c.damping_ratio == pytest.approx(0.02, rel=1e-8)
    assert abs(c.modal_constant - (1.0 - 0.5j)) < 1e-8


def test_fit_circle_least_squares_and_errors():
    t = np.linspace(0, 5, 12)
    centre, r, res = fit_circle(2 + 1j + 0.5 * np.exp(1j * t))
    assert abs(centre - (2 + 1j)) < 1e-12 and r == pytest.approx(0.5) and res < 1e-12
    with pytest.raises(FitError, match="at least 3 points"):
        fit_circle(np.array([1, 2j]))
    with pytest.raises(FitError, match="coincide"):
        fit_circle(np.ones(5, complex))


@pytest.mark.parametrize(("lines_in_band", "rel_zeta"), [(5, 3e-4), (10, 5e-5), (20, 1e-5)])
def test_half_power_recovers_a_single_mode(lines_in_band, rel_zeta):
    # in mobility the half-power points are exact (omega_2 - omega_1 = 2 zeta omega_n);
    # what remains is the quadratic interpolation of 1/|Y|^2 between lines, O(df^3)
    fn, zeta = 50.0, 0.01
    df = 2 * zeta * fn / lines_in_band
    f = np.arange(df / 3, 100, df)
    p = half_power(f, sdof_mobility(f, fn, zeta, 0.3 - 0.2j))
    assert p.reliable
    assert p.frequency_hz == pytest.approx(fn, rel=1e-5)
    assert p.damping_ratio == pytest.approx(zeta, rel=rel_zeta)
    assert p.n_lines in (lines_in_band, lines_in_band + 1)


def test_half_power_warns_with_too_few_lines():
    f = np.arange(0.3, 100, 0.5)           # half-power band 1 Hz wide: about 2 lines
    with pytest.warns(ResolutionWarning, match="only 2 spectral line.*unreliable"):
        p = half_power(f, sdof_mobility(f, 50.0, 0.01, 1.0), min_lines=4)
    assert not p.reliable
    f = np.linspace(10, 50.0, 300)
    with pytest.raises(FitError, match="edge of the frequency range"):
        half_power(f, sdof_mobility(f, 50.0, 0.01, 1.0))


@pytest.mark.parametrize("form", ["receptance", "accelerance"])
def test_fit_modes_on_the_exact_three_dof_system(form):
    s = three_dof()
    f = np.arange(0.1, 250, 0.1)
    frf = frfdata(s, f, form=form)
    circ = fit_modes(frf, method="circle")
    assert circ.n_modes == 3
    # the other two modes are not a constant across a band: that is the only error left,
    # 3e-6 in f and 2.6e-4 in zeta here; the bounds leave a factor of 5-10
    assert_allclose(circ.frequency_hz, s.frequency_hz, rtol=3e-5)
    assert_allclose(circ.damping_ratio, s.damping_ratio, rtol=2e-3)
    assert np.all(np.diag(mac(circ.shapes, s.shapes)) > 0.9999)
    # modal constants A_j0 = phi_j phi_0: measured within 1.5 % (mode 3, the widest band,
    # where mode 2's contribution is least constant), asserted at 2 %
    assert_allclose(np.abs(circ.modal_constants[:, 0, :]) / np.abs(s.shapes[0] * s.shapes),
                    1.0, rtol=0.02)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ResolutionWarning)   # 18+ lines in each band
        peak = fit_modes(frf, method="peak")
    # peak picking reads |Y|, which the neighbouring modes bend: 4e-5 in f, 0.3 % in zeta
    assert_allclose(peak.frequency_hz, s.frequency_hz, rtol=2e-4)
    assert_allclose(peak.damping_ratio, s.damping_ratio, rtol=1e-2)
    assert np.all(np.diag(mac(peak.shapes, s.shapes)) > 0.998)
    assert list(circ.table.columns[:12]) == [
        "mode", "frequency_hz", "damping_ratio", "method", "damping_method", "damping_flag",
        "coherence", "circle_residual", "damping_scatter", "mpc", "dominant_direction",
        "dominant_fraction"]
    assert list(circ.table["damping_method"]) == ["circle"] * 3
    assert list(peak.table["damping_method"]) == ["half-power"] * 3
    assert list(circ.table["damping_flag"]) == ["ok"] * 3
    assert circ.table["shape:P0:+x"].notna().all()
    assert_allclose(circ.table["mpc"], 1.0, atol=1e-5)        # classical damping: real modes


def test_fit_modes_band_and_given_peaks():
    s = three_dof()
    frf = frfdata(s, np.arange(0.1, 250, 0.1))
    fit = fit_modes(frf, band=(60.0, 200.0))
    assert_allclose(fit.frequency_hz, s.frequency_hz[1:], rtol=3e-5)
    fit = fit_modes(frf, peaks=(99.5,))                # snapped to the peak within 1 %
    assert_allclose(fit.frequency_hz, s.frequency_hz[1:2], rtol=3e-5)
    with pytest.raises(FitError, match="outside the band"):
        fit_modes(frf, band=(60.0, 200.0), peaks=(30.0,))
    with pytest.raises(FitError, match="FMIN < FMAX"):
        fit_modes(frf, band=(200.0, 60.0))
    with pytest.raises(ValueError, match="method must be one of circle, peak, lscf"):
        fit_modes(frf, method="polymax")
    with pytest.raises(FitError, match="no peak stands 10 dB"):
        fit_modes(frf, band=(160.0, 240.0))          # a band without a mode


def test_window_heavier_than_the_fitted_damping_is_flagged():
    # an FRF file claiming a window of tau = 10 ms (1/tau = 100 1/s) on modes whose decay
    # rates are 2-18 1/s: the corrected damping would be negative, and the fit says so
    s = three_dof()
    frf = frfdata(s, np.arange(0.1, 250, 0.1), exp_window_tau=0.01)
    with pytest.warns(UserWarning, match="adds more damping than was fitted"):
        fit = fit_modes(frf)
    assert np.all(fit.damping_ratio < 0)
    assert any("meaningless" in w for w in fit.warnings)


def test_mode_indicator_finds_a_mode_hidden_under_a_neighbour():
    # input 0 excites mode A strongly; input 1 excites only a weaker mode B nearby.
    # In the per-reference curves B has its own clear peak.
    f = np.arange(0.1, 200, 0.25)
    YA = sdof_mobility(f, 74.0, 0.013, 1.0)
    YB = sdof_mobility(f, 87.0, 0.027, 0.1)
    H = np.zeros((2, 2, f.size), complex)
    H[0, 0], H[1, 0], H[0, 1], H[1, 1] = YA, 0.5 * YA, YB, 0.8 * YB
    lines = find_mode_peaks(f, mode_indicator(H))
    assert_allclose(f[lines], [74.0, 87.0], atol=0.25)


def test_exponential_window_correction_recovers_the_true_damping():
    # a lightly damped mode (decay time constant 4 s) in a 2 s record: without a window
    # the truncation ruins the damping; the window makes the response decay inside the
    # record and adds exactly 1/tau to the decay rate, which the fit removes
    rng = np.random.default_rng(7)
    fs, n, pre = 1024.0, 2048, 64
    fn, zeta = np.array([20.0, 55.0]), np.array([0.002, 0.01])
    phi = 0.5 * np.array([[1.0, 0.5], [0.6, -0.8], [0.3, 1.0]])
    recs = {f"P{j}": impulse_hits(fn, zeta, (phi[j] * phi[0])[None, :], n=n, fs=fs, pre=pre,
                                  n_hits=3, rng=rng) for j in range(3)}
    test = make_test(recs, fs, pre=pre)
    raw = fit_modes(estimate_frf(test), peaks=(20.0, 55.0))
    win_frf = estimate_frf(test, window=WindowSettings(exp_final=0.01))
    assert win_frf.exp_window_tau == pytest.approx((n - pre - 1) / fs / np.log(100))
    win = fit_modes(win_frf, peaks=(20.0, 55.0))
    assert abs(raw.damping_ratio[0] / zeta[0] - 1) > 0.05          # truncation bias
    # the window adds 1/tau to the decay rate: sigma' = zeta omega + 1/tau
    sigma_w = win.windowed_damping_ratio * 2 * np.pi * win.windowed_frequency_hz
    assert_allclose(sigma_w, zeta * 2 * np.pi * fn + 1 / win_frf.exp_window_tau, rtol=1e-3)
    # the rest is the sampled response's departure from the continuous one, O((w dt)^2),
    # measured at 0.3 % and 0.07 %
    assert_allclose(win.damping_ratio, zeta, rtol=0.01)
    assert_allclose(win.frequency_hz, fn, rtol=1e-4)
    assert np.all(np.diag(mac(win.shapes, phi)) > 0.999)


def _match(fit, table):
    idx = [int(np.argmin(np.abs(fit.frequency_hz - f))) for f, _ in table]
    return np.array(idx)


@pytest.fixture(scope="module")
def bundled():
    from modalid.formats.hammer import load_test

    out = {}
    for name in TABLES:
        path = DATASETS / name / f"{name}.h5"
        if path.is_file():
            out[name] = estimate_frf(load_test(path), window=WindowSettings(exp_final=0.01))
    return out


@pytest.mark.parametrize("name", sorted(TABLES))
@pytest.mark.parametrize("method", ["circle", "peak"])
def test_bundled_datasets_recover_tables_1_to_3(bundled, name, method):
    from modalid.synth import true_modes

    assert name in bundled, f"datasets/{name}/{name}.h5 is missing"
    frf = bundled[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResolutionWarning)
        fit = fit_modes(frf, method=method)
    table = TABLES[name]
    idx = _match(fit, table)
    assert len(set(idx.tolist())) == len(table)
    f_paper = np.array([f for f, _ in table])
    z_paper = np.array([z for _, z in table])
    # the acceptance bounds: frequency within 0.1 %, damping within 10 %
    assert_allclose(fit.frequency_hz[idx], f_paper, rtol=1e-3)
    assert_allclose(fit.damping_ratio[idx], z_paper, rtol=0.10)
    # what both methods achieve on these files, with a margin of about 2 (frequency,
    # worst 2.6e-4: peak picking, fork_wheel's 53.38 Hz mode) and 4 (damping, worst 0.5 %),
    # so that a 5 % damping bias fails
    assert_allclose(fit.frequency_hz[idx], f_paper, rtol=5e-4)
    assert_allclose(fit.damping_ratio[idx], z_paper, rtol=0.02)
    truth = true_modes(name)
    rows = [fit.output_labels.index(lab) for lab in truth.dof_labels]
    assert np.all(np.diag(mac(fit.shapes[rows][:, idx], truth.shapes)) > 0.95)


# ----------------------------------------------------------------- limits of single-mode fits

def _close_pair(rng_seed=3, weak=0.15):
    """Modes 3 % apart, zeta 1 %, the second weak; two references; 40 dB noise on both
    channels (H1 of modalfit_systems)."""
    from modalfit_systems import frfdata_from, h1_with_noise, modal_receptance

    rng = np.random.default_rng(rng_seed)
    fn, z = np.array([40.0, 41.2, 70.0]), np.array([0.01, 0.01, 0.02])
    x = np.linspace(0.1, 0.9, 8)
    phi = np.sin(np.pi * np.outer(x, [1, 2, 3]))
    f = np.arange(0, 100, 0.05)
    H = h1_with_noise(modal_receptance(f, fn, z, phi * [1.0, weak, 1.0], phi[[0, 6]]), rng,
                      n_avg=8)
    return frfdata_from(H, f), fn, z


def test_cmif_finds_the_weak_neighbour_and_the_overlap_is_flagged():
    from modalid.fit import OverlapWarning
    from modalid.indicators import cmif

    frf, _, _ = _close_pair()
    data = frf.band(20, 95).to_form("mobility")
    f = data.frequency_hz
    ind = mode_indicator(data.H)
    # the per-reference indicator alone misses the weak mode at 41.2 Hz ...
    assert not np.any(np.abs(f[find_mode_peaks(f, ind)] - 41.2) < 0.3)
    # ... the second singular value shows it
    both = find_mode_peaks(f, np.vstack([ind, cmif(data.H)[1:]]))
    assert np.any(np.abs(f[both] - 41.2) < 0.3)
    for method in ("peak", "circle"):
        with pytest.warns(OverlapWarning, match="fit them together: --method lscf"):
            fit = fit_modes(frf, method=method, band=(20, 95))
        assert fit.n_modes == 3
        assert list(fit.damping_flag[:2]) == ["overlapping", "overlapping"]
        assert fit.damping_flag[2] == "ok"
        assert list(fit.table["damping_flag"]) == list(fit.damping_flag)


@pytest.mark.parametrize("lines_in_band", [0.5, 0.2, 0.05])
def test_circle_fit_at_coarse_resolution_falls_back_to_the_local_model(lines_in_band):
    # exact single mode + constant: the circle needs points either side of resonance,
    # which do not exist below ~1 line per half-power band; the local least-squares
    # fit of the same model is exact there
    fn, zeta, A = 50.0, 0.001, 0.3 - 0.2j
    df = 2 * zeta * fn / lines_in_band
    f = np.arange(df / 3, 100, df)
    s = three_dof()
    frf = frfdata(s, f, form="mobility")
    frf = type(frf)(**{**frf.__dict__, "H": np.broadcast_to(
        sdof_mobility(f, fn, zeta, A, 0.01), frf.H.shape).copy(), "coherence": None})
    with pytest.warns(ResolutionWarning, match="mode 1 near 50 Hz.*local single-mode fit"):
        fit = fit_modes(frf, method="circle", peaks=(50.0,))
    assert fit.frequency_hz[0] == pytest.approx(fn, rel=1e-9)
    assert fit.damping_ratio[0] == pytest.approx(zeta, rel=1e-6)
    assert fit.damping_method == ("local-sdof",) and fit.damping_flag == ("ok",)


def test_local_model_says_when_the_damping_is_not_determined():
    from modalid.localfit import local_sdof_fit

    f = np.array([49.0, 50.0, 51.0])
    with pytest.raises(FitError, match=r"mode 2 near 50 Hz: only 3 line.*not determined"):
        local_sdof_fit(f, sdof_mobility(f, 50.2, 0.001, 1.0), 1, label="mode 2 near 50 Hz")
    # noise swamping a sub-line half-power band: flagged, never a confident number
    rng = np.random.default_rng(0)
    f = np.arange(40.0, 60.0, 1.0)
    Y = sdof_mobility(f, 50.3, 1e-4, 1.0)
    Y = Y + 0.2 * np.abs(Y).max() * (rng.standard_normal(f.size)
                                     + 1j * rng.standard_normal(f.size))
    with pytest.raises(FitError, match="near 50 Hz.*not determined"):
        local_sdof_fit(f, Y, 10)


def test_peak_picking_warns_for_every_unresolved_mode_on_measured_frfs():
    # pyuff's measured accelerances (tests/data/pyuff_measured): six modes whose half-power
    # bands hold 0.05-0.25 lines. Every mode is warned about and none keeps an unflagged
    # half-power damping; the local fit's values agree with the global fit's
    from modalfit_systems import pyuff_measured  # the same files as test_lscf

    frf = pyuff_measured()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fit = fit_modes(frf, method="peak", band=(10, 1000))
    assert fit.n_modes == 6
    res = [str(w.message) for w in caught if issubclass(w.category, ResolutionWarning)]
    for r in range(6):
        assert any(m.startswith(f"mode {r + 1} near") for m in res), r
    for meth, flag in zip(fit.damping_method, fit.damping_flag, strict=True):
        assert meth == "local-sdof" or flag != "ok"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        circ = fit_modes(frf, method="circle", band=(10, 1000))   # no longer fails
        glob = fit_modes(frf, method="lscf", band=(10, 1000))
    assert circ.n_modes == 6 and set(circ.damping_method) == {"local-sdof"}
    assert_allclose(circ.frequency_hz, glob.frequency_hz, rtol=2e-4)   # 1e-4 found
    assert_allclose(circ.damping_ratio[1:5], glob.damping_ratio[1:5], rtol=0.1)


# -- figures of the bundled tests: what a reader relies on ---------------------------------


def test_indicator_labels_of_close_modes_do_not_overlap(bundled):
    """Table 3's 24.99 and 26.86 Hz modes, 1.9 Hz apart on a 0-128 Hz axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from figure_checks import annotation_texts, has_unit, inside_figure, overlaps

    from modalid import plots

    fit = fit_modes(bundled["fork_wheel"], method="peak")
    ax = plots.plot_indicator(fit)
    fig = ax.figure
    labels = [t for t in ax.texts if t.get_text().isdigit()]
    assert [t.get_text() for t in labels] == ["1", "2", "3", "4"]
    # each number points at its peak
    assert_allclose([t.xy[0] for t in labels], fit.peak_lines_hz)
    table = [t for t in ax.texts if t.get_text().startswith("mode")]
    assert "24.99" in table[0].get_text() and "26.86" in table[0].get_text()
    texts = annotation_texts(fig)
    assert not overlaps(fig, texts + [ax.get_legend()])
    assert not inside_figure(fig, texts + [ax.get_legend()])
    # the labels sit above every curve and marker: inside the axes, above the top peak
    renderer = fig.canvas.get_renderer()
    top_peak = ax.transData.transform((0, max(ln.get_ydata().max() for ln in ax.lines)))[1]
    box = ax.get_window_extent(renderer)
    for t in labels:
        ext = t.get_bbox_patch().get_window_extent(renderer)  # the number's box, not its line
        assert ext.y0 > top_peak and ext.y1 <= box.y1
    assert has_unit(ax.get_xlabel()) and has_unit(ax.get_ylabel())
    plt.close(fig)


def test_shape_views_per_structure(bundled):
    """The wheel in its rim plane, the fork from the front and the side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from figure_checks import has_unit, overlaps

    from modalid import plots

    wheel, fork, fw = bundled["wheel"], bundled["fork"], bundled["fork_wheel"]
    assert plots.shape_views(wheel.points)[0] == "xz"          # the rim plane
    assert set(plots.shape_views(fork.points)) == {"xz", "yz"}  # side and front
    assert set(plots.shape_views(fw.points)) == {"xz", "yz"}
    fit = fit_modes(fw, method="peak")
    axes = plots.plot_shape_views(fit, 2, points=fw.points, output_points=fw.output_points,
                                  edges=fw.edges)
    fig = axes[0].figure
    assert [a.get_title() for a in axes] == ["side view (x–z)", "front view (y–z)"]
    # in the rim-plane view all 8 rim points are apart (edge-on, 8 fall on 5)
    fig.canvas.draw()
    rim = np.array([fw.points[f"W0{k}"] for k in range(1, 9)])
    px = axes[0].transData.transform(rim[:, [0, 2]])
    gaps = np.linalg.norm(px[:, None] - px[None, :], axis=-1)[np.triu_indices(8, 1)]
    assert gaps.min() > 20   # pixels
    for a in axes:
        assert has_unit(a.get_xlabel()) and has_unit(a.get_ylabel())
        assert a.yaxis_inverted()    # z down, as in the bicycle frame
        ticks = [t for t in a.get_xticklabels() + a.get_yticklabels() if t.get_text()]
        assert not overlaps(fig, ticks)
        assert min(t.get_fontsize() for t in ticks) >= 8
    plt.close(fig)
