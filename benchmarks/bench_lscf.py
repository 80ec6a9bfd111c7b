"""modalid's global fit (poly-reference LSCF + LSFD) side by side with sdypy-EMA's LSCF.

Both estimators get the very same FRFs in each case; errors are against the true modes
(or, for the measured FRFs, between bands and between estimators) and wall times are
taken in this process. Cases:

1. analytic close modes: three modes, two of them 2, 3 or 5 % apart (zeta 1 %), 10
   outputs x 2 references, H1 from noisy force and response spectra (40 dB);
2. the resolution sweep: modes 3 % and 5 % apart, zeta 0.05 %, 1 % and 5 %, 10 to 0.5
   lines per half-power band;
3. the band's lower edge: the same FRFs fitted on [0, f_max] and on [f_1, f_max];
4. the bundled simulated hammer tests (``modalid.synth``: fork, wheel, fork + wheel);
5. REAL measured accelerances (pyuff's example data, tests/data/pyuff_measured);
6. speed: 30 outputs x 2 references x 4000 lines, model orders up to 60.

sdypy-EMA 0.31 is single-reference (a common-denominator LSCF on all FRFs); it is given
every FRF as a "location", the same band, ``pol_order_high`` equal to our highest order,
and its poles are chosen by ``select_closest_poles`` from the TRUE frequencies (an oracle
it needs; ours chooses automatically). Its stabilization thresholds are its defaults.

BLAS threads: set to 1 for both (OPENBLAS_NUM_THREADS, before numpy is imported) since
the machine is shared; small eigenproblems are slower with threads under load.

Run: ``python benchmarks/bench_lscf.py`` (a few minutes).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))        # the physics-written FRFs of the tests

from modalfit_systems import (
    frfdata_from,
    h1_with_noise,
    modal_receptance,
    pyuff_measured,
    resolution_case,
    string_shapes,
)

from modalid.fit import fit_modes
from modalid.frf import FRFData
from modalid.lscf import lscf_poles
from modalid.windows import correct_exponential_window


def ours(frf: FRFData, band, orders):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        fit = fit_modes(frf, method="lscf", band=band, orders=orders)
        return fit.frequency_hz, fit.damping_ratio, time.perf_counter() - t, fit.damping_flag


def sdypy(frf: FRFData, band, p_max, truth_f):
    """sdypy-EMA's LSCF: (f, zeta) of its own ``select_closest_poles`` from the true
    frequencies, (f, zeta) of the ORACLE choice (its pole of the highest order nearest
    each true frequency), and its time (model, poles and selection)."""
    from sdypy import EMA

    H = frf.H.reshape(-1, frf.H.shape[-1])
    f = frf.frequency_hz
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        m = EMA.Model(frf=H, freq=f, lower=band[0], upper=band[1], pol_order_high=p_max,
                      frf_form=frf.form)
        m.get_poles(show_progress=False)
        try:
            m.select_closest_poles(list(truth_f), f_window=10)
            own = (np.asarray(m.nat_freq), np.asarray(m.nat_xi))
        except Exception:  # noqa: BLE001 - its selector's failure is a result
            own = (np.full(len(truth_f), np.nan), np.full(len(truth_f), np.nan))
        dt = time.perf_counter() - t
    lam = np.asarray(m.all_poles[-1])
    lam = lam[(lam.imag > 0) & (lam.real < 0)]
    fo, zo = np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam)
    k = [int(np.argmin(np.abs(fo - F))) for F in truth_f]
    tau = frf.exp_window_tau
    return (correct_exponential_window(*own, tau), correct_exponential_window(fo[k], zo[k], tau),
            dt)


def errors(f, z, f_true, z_true):
    f, z = np.asarray(f), np.asarray(z)
    k = [int(np.argmin(np.abs(f - F))) for F in f_true]
    missing = len(set(k)) < len(f_true)
    ef = np.max(np.abs(f[k] / f_true - 1))
    ez = np.max(np.abs(z[k] / z_true - 1))
    return ef, ez, missing


def row(name, f_true, z_true, frf, band, p_max, results):
    fo, zo, to, flags = ours(frf, band, range(2, p_max + 1))
    try:
        own, oracle, ts = sdypy(frf, band, p_max, f_true)
        es, eso = errors(*own, f_true, z_true), errors(*oracle, f_true, z_true)
    except Exception as exc:  # noqa: BLE001 - a benchmark reports a peer's failure
        es = eso = (np.nan, np.nan, True)
        ts = np.nan
        print(f"  sdypy failed on {name}: {exc}", file=sys.stderr)
    eo = errors(fo, zo, f_true, z_true)
    extra = "" if len(fo) == len(f_true) else f" (ours: {len(fo)} modes)"
    bad = [fl for fl in flags if fl != "ok"]
    results.append((name, eo, to, eso, es, ts,
                    extra + (f" ours flags: {','.join(bad)}" if bad else "")))


def fmt(e, t=None):
    ef, ez, miss = e
    tail = "" if t is None else f" {t:7.2f}"
    if miss or not np.isfinite(ef):
        return f"{'missed/merged a mode':>21}{tail}"
    return f"{100 * ef:11.4f} {100 * ez:9.3f}{tail}"


def analytic_cases(results):
    for sep in (0.02, 0.03, 0.05):
        rng = np.random.default_rng(int(1000 * sep))
        fn = np.array([40.0, 40.0 * (1 + sep), 70.0])
        z = np.array([0.01, 0.01, 0.02])
        phi = string_shapes(10, 3, 3)
        f = np.arange(0, 100, 0.08)
        H = h1_with_noise(modal_receptance(f, fn, z, phi, phi[[0, 7]]), rng, n_avg=8)
        row(f"close pair {100 * sep:g} % apart, zeta 1 %", fn, z, frfdata_from(H, f),
            (20.0, 95.0), 40, results)
    for zeta in (5e-4, 0.01, 0.05):
        for lines in (10.0, 2.0, 1.0, 0.5):
            if zeta == 0.05 and lines < 2:
                continue
            fn, z, _, f, H = resolution_case(zeta, lines)  # the test's cases
            p = min(40, f.size // 2 - 1)
            row(f"zeta {100 * zeta:g} %, {lines:g} lines/band", fn, z, frfdata_from(H, f),
                (float(f[0]), float(f[-1])), p, results)


def band_edge_case():
    """Frequency shift between bands [0, f_max] and [f_1, f_max] on the same FRFs."""
    rng = np.random.default_rng(11)
    fn, z = np.array([31.0, 32.0, 47.0]), np.array([0.01, 0.008, 0.02])
    phi = string_shapes(8, 3, 2)
    f = np.arange(0, 80, 0.04)
    frf = frfdata_from(h1_with_noise(modal_receptance(f, fn, z, phi, phi[[1, 6]]), rng), f)
    out = []
    for band in ((0.0, 80.0), (20.0, 80.0), (28.0, 60.0)):
        fo, zo, _, _ = ours(frf, band, range(2, 41))
        _, oracle, _ = sdypy(frf, (max(band[0], 0.04), band[1]), 40, fn)
        out.append((band, errors(fo, zo, fn, z), errors(*oracle, fn, z), fo, oracle[0]))
    return out


def bundled_cases(results):
    from modalid.formats.hammer import load_test
    from modalid.frf import estimate_frf
    from modalid.synth import true_modes
    from modalid.windows import WindowSettings

    for name, band in (("fork", (40.0, 250.0)), ("wheel", (14.0, 190.0)),
                       ("fork_wheel", (9.0, 75.0))):
        frf = estimate_frf(load_test(ROOT / "datasets" / name / f"{name}.h5"),
                           window=WindowSettings(exp_final=0.01))
        tm = true_modes(name)
        row(f"bundled {name} ({frf.H.shape[0]}x{frf.H.shape[1]})", tm.frequency_hz,
            tm.damping_ratio, frf, band, 40, results)


def measured_case():
    frf = pyuff_measured()
    fa, za, ta, flags = ours(frf, (10.0, 1000.0), range(2, 41))
    fb, zb, _, _ = ours(frf, (100.0, 1000.0), range(2, 41))
    _own, oracle, ts = sdypy(frf, (10.0, 1000.0), 40, fa)
    fs, zs = oracle
    _, (fs2, _), _ = sdypy(frf, (100.0, 1000.0), 40, fa[1:])
    return fa, za, ta, fb, zb, fs, zs, ts, fs2, flags


def speed():
    rng = np.random.default_rng(0)
    fn = np.linspace(80, 900, 12)
    z = rng.uniform(0.005, 0.03, fn.size)
    phi = string_shapes(30, fn.size, 9)
    f = np.linspace(0.25, 1000, 4000)
    H = modal_receptance(f, fn, z, phi, phi[[3, 17]]) * -(2 * np.pi * f) ** 2
    H = H + 1e-3 * np.abs(H).mean() * (rng.standard_normal(H.shape)
                                       + 1j * rng.standard_normal(H.shape))
    frf = frfdata_from(H, f, form="accelerance")
    t = time.perf_counter()
    lscf_poles(f, H, band=(20.0, 1000.0), orders=range(1, 61))
    t_poles = time.perf_counter() - t
    _, _, t_all, _ = ours(frf, (20.0, 1000.0), range(1, 61))
    from sdypy import EMA

    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        m = EMA.Model(frf=H.reshape(-1, f.size), freq=f, lower=20.0, upper=1000.0,
                      pol_order_high=60, frf_form="accelerance")
        m.get_poles(show_progress=False)
        t_peer = time.perf_counter() - t
    return t_poles, t_all, t_peer


def main() -> None:
    print(f"BLAS threads: OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    results: list = []
    analytic_cases(results)
    bundled_cases(results)
    print("\nWorst relative error over the true modes [%] and wall time [s]. Ours: automatic "
          "selection. sdypy: its pole of the highest order nearest each TRUE frequency "
          "(oracle), and its own select_closest_poles given the true frequencies")
    print(f"{'case':<36} {'ours df %':>11} {'dzeta %':>9} {'t [s]':>7} | "
          f"{'oracle df %':>11} {'dzeta %':>9} | {'own df %':>11} {'dzeta %':>9} {'t [s]':>7}")
    for name, eo, to, eso, es, ts, note in results:
        print(f"{name:<36} {fmt(eo, to)} | {fmt(eso)} | {fmt(es, ts)}{note}")
    print("\nBand lower edge (close pair 31/32 Hz, 47 Hz; same FRFs):")
    cases = band_edge_case()
    for band, eo, es, fo, fs in cases:
        print(f"  band {band[0]:g}-{band[1]:g} Hz: ours df {100 * eo[0]:.4f} % dzeta "
              f"{100 * eo[1]:.2f} % | sdypy (oracle) df {100 * es[0]:.4f} % dzeta "
              f"{100 * es[1]:.2f} %; f ours {np.round(fo, 4)}, sdypy {np.round(fs, 4)}")
    fa, za, ta, fb, _zb, fs, zs, ts, fs2, flags = measured_case()
    print("\nMeasured accelerances (pyuff example data; no published truth):")
    print(f"  ours  10-1000: f {np.round(fa, 3)}  zeta % {np.round(100 * za, 4)} "
          f"({ta:.2f} s; flags {set(flags)})")
    print(f"  ours 100-1000: max |f shift| vs 10-1000: "
          f"{100 * np.max(np.abs(fb / fa[1:] - 1)):.4f} %")
    print(f"  sdypy 10-1000: f {np.round(fs, 3)}  zeta % {np.round(100 * zs, 4)} ({ts:.2f} s)")
    print(f"  sdypy 100-1000: max |f shift| vs its 10-1000: "
          f"{100 * np.max(np.abs(fs2 / fs[1:] - 1)):.4f} %; ours vs sdypy: "
          f"{100 * np.max(np.abs(fs / fa - 1)):.4f} %")
    t_poles, t_all, t_peer = speed()
    print(f"\n30 outputs x 2 references x 4000 lines, orders 1-60: ours poles {t_poles:.2f} s, "
          f"whole fit (poles, stabilization, selection, LSFD, quality) {t_all:.2f} s; "
          f"sdypy get_poles (60 single-reference FRFs) {t_peer:.2f} s")


if __name__ == "__main__":
    main()
