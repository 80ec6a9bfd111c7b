"""Exactly known structures for the FRF and modal-fit tests (helper module, not tests).

- :func:`three_dof`: a 3-DOF chain of masses and springs with Rayleigh damping
  ``C = a M + b K`` (classically damped, so the modes are real and each has a proper
  viscous damping ratio ``zeta_r = a / (2 omega_r) + b omega_r / 2``). Its FRFs are
  computed exactly as ``(K - omega^2 M + i omega C)^-1``.
- :func:`circular_hits`: hits whose response is the *circular* convolution of the force
  with the analytic FRF, so that the DFT ratio equals the analytic FRF exactly on every
  line: the reference for estimator bias tests.
- :func:`impulse_hits`: physically simulated hits (causal convolution of a half-sine
  pulse with the sampled impulse response of the modes), for the time-domain chain.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.linalg

from modalid.frf import FRFData
from modalid.records import HammerTest, Hit, Measurement


@dataclass(frozen=True)
class System:
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    frequency_hz: np.ndarray      # undamped natural frequencies [Hz]
    damping_ratio: np.ndarray     # [-]
    shapes: np.ndarray            # mass-normalised, (n_dof, n_modes)

    def receptance(self, frequency_hz: np.ndarray) -> np.ndarray:
        """Exact receptance, shape (n_dof, n_dof, n_freq)."""
        w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
        Z = self.K[None] - w[:, None, None] ** 2 * self.M[None] + 1j * w[:, None, None] \
            * self.C[None]
        return np.moveaxis(np.linalg.inv(Z), 0, -1)

    def accelerance(self, frequency_hz: np.ndarray) -> np.ndarray:
        w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
        return -(w**2) * self.receptance(frequency_hz)


def three_dof(a: float = 2.0, b: float = 4e-5) -> System:
    """Ground - k1 - m1 - k2 - m2 - k3 - m3, with C = a M + b K."""
    m = np.array([1.0, 1.5, 0.8])
    k1, k2, k3 = 4.0e5, 3.0e5, 2.0e5
    M = np.diag(m)
    K = np.array([[k1 + k2, -k2, 0.0], [-k2, k2 + k3, -k3], [0.0, -k3, k3]])
    C = a * M + b * K
    lam, phi = scipy.linalg.eigh(K, M)           # phi^T M phi = I
    w = np.sqrt(lam)
    zeta = a / (2 * w) + b * w / 2
    return System(M, K, C, w / (2 * np.pi), zeta, phi)


def frfdata(system: System, frequency_hz: np.ndarray, *, form: str = "receptance",
            exp_window_tau: float | None = None) -> FRFData:
    """FRFData of the exact FRFs of ``system`` (outputs DOF 0..n-1 along x, all inputs)."""
    H = system.receptance(frequency_hz)
    w = 2 * np.pi * frequency_hz
    H = H * {"receptance": 1, "mobility": 1j * w, "accelerance": -(w**2)}[form]
    n = H.shape[0]
    return FRFData(frequency_hz=frequency_hz, H=H, coherence=np.ones(H.shape, float),
                   form=form, output_labels=tuple(f"P{j}:+x" for j in range(n)),
                   input_labels=tuple(f"P{j}+x" for j in range(n)),
                   output_points=tuple(f"P{j}" for j in range(n)),
                   output_coordinates=np.c_[np.arange(n), np.zeros(n), np.zeros(n)],
                   output_directions=np.tile([1.0, 0.0, 0.0], (n, 1)),
                   exp_window_tau=exp_window_tau, name="3dof")


def half_sine(n: int, fs: float, *, start: int, width_s: float, amplitude: float
              ) -> np.ndarray:
    """A half-sine hammer pulse of ``width_s`` [s] starting at sample ``start``."""
    t = (np.arange(n) - start) / fs
    return np.where((t >= 0) & (t <= width_s), amplitude * np.sin(np.pi * t / width_s), 0.0)


def circular_hits(H_acc_col: np.ndarray, n: int, fs: float, *, n_hits: int,
                  rng: np.random.Generator, force_noise: float = 0.0,
                  response_noise: float = 0.0, pre: int = 0, width_s: float = 2e-3
                  ) -> list[tuple[np.ndarray, np.ndarray]]:
    """(force, response) records with response = circular convolution with H exactly.

    ``H_acc_col`` has shape (n_channels, n // 2 + 1): accelerance on the rfft lines.
    Noise standard deviations are absolute [N], [m/s^2].
    """
    out = []
    for _ in range(n_hits):
        amp = rng.uniform(50.0, 150.0)
        f = half_sine(n, fs, start=pre, width_s=width_s, amplitude=amp)
        x = np.fft.irfft(H_acc_col * np.fft.rfft(f)[None, :], n, axis=-1)
        out.append((f + force_noise * rng.standard_normal(n),
                    x + response_noise * rng.standard_normal(x.shape)))
    return out


def impulse_response_acc(fn: np.ndarray, zeta: np.ndarray, residues: np.ndarray,
                         n: int, fs: float) -> np.ndarray:
    """Sampled acceleration impulse response of modes (without the direct term).

    ``residues`` (n_channels, n_modes) are ``phi_j phi_k``; returns (n_channels, n).
    For ``g(t) = exp(-sigma t) sin(omega_d t) / omega_d``,
    ``g'' = exp(-sigma t) ((sigma^2 - omega_d^2) sin(omega_d t) / omega_d
    - 2 sigma cos(omega_d t))``.
    """
    t = np.arange(n) / fs
    w = 2 * np.pi * np.asarray(fn)
    s = np.asarray(zeta) * w
    wd = w * np.sqrt(1 - np.asarray(zeta) ** 2)
    g2 = np.exp(-s[:, None] * t) * ((s**2 - wd**2)[:, None] * np.sin(wd[:, None] * t)
                                    / wd[:, None] - 2 * s[:, None] * np.cos(wd[:, None] * t))
    return np.asarray(residues) @ g2


def impulse_hits(fn, zeta, residues, *, n: int, fs: float, pre: int, n_hits: int,
                 rng: np.random.Generator, response_noise: float = 0.0,
                 width_s: float = 1.5e-3) -> list[tuple[np.ndarray, np.ndarray]]:
    """Causal simulation of hits: a(t) = sum_r A_r (f + g_r'' * f), sampled at ``fs``."""
    from scipy.signal import fftconvolve

    g = impulse_response_acc(fn, zeta, residues, n, fs)
    direct = np.asarray(residues).sum(axis=1)[:, None]
    out = []
    for _ in range(n_hits):
        f = half_sine(n, fs, start=pre, width_s=width_s, amplitude=rng.uniform(50, 150))
        x = fftconvolve(g, f[None, :], axes=-1)[:, :n] / fs + direct * f[None, :]
        out.append((f, x + response_noise * rng.standard_normal(x.shape)))
    return out


def make_test(records_by_point: dict[str, list[tuple[np.ndarray, np.ndarray]]], fs: float,
              *, pre: int = 0, excitation: str = "P0+x", name: str = "synthetic",
              force_range: float | None = None, response_range: float | None = None,
              axes: str = "x") -> HammerTest:
    """A HammerTest: one measurement per point, channels along ``axes`` (e.g. "x" or "xyz")."""
    unit = {"x": [1.0, 0, 0], "y": [0, 1.0, 0], "z": [0, 0, 1.0]}
    points = {pid: (float(i), 0.0, 0.0) for i, pid in enumerate(records_by_point)}
    exc_point = excitation.split("+")[0].split("-")[0]
    points.setdefault(exc_point, (0.0, 0.0, 0.0))
    meas = []
    for pid, recs in records_by_point.items():
        hits = tuple(Hit(fs=fs, force=f, response=x, t0=-pre / fs, hit_id=f"h{k + 1}",
                         source=f"{name}/{pid}", force_range=force_range,
                         response_range=response_range)
                     for k, (f, x) in enumerate(recs))
        meas.append(Measurement(point_id=pid, coordinates=points[pid],
                                channel_names=tuple(f"a{c}" for c in axes),
                                response_directions=np.array([unit[c] for c in axes]),
                                excitation_id=excitation, excitation_point=exc_point,
                                excitation_direction=np.array([1.0, 0, 0]), hits=hits))
    return HammerTest(name=name, measurements=tuple(meas),
                      points=pd.DataFrame.from_dict(points, orient="index",
                                                    columns=["x", "y", "z"]))


def modal_receptance(frequency_hz: np.ndarray, fn, zeta, phi_out, phi_in) -> np.ndarray:
    """Receptance of viscous modes with real shapes, written from the physics.

    ``H_jk(omega) = sum_r phi_jr phi_kr / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega)``
    (Ewins 2000, eq. 2.83), shape (n_out, n_in, n_freq), for exp(+i omega t).
    """
    w = 2 * np.pi * np.asarray(frequency_hz, dtype=float)
    wr = 2 * np.pi * np.asarray(fn, dtype=float)
    z = np.asarray(zeta, dtype=float)
    den = wr[:, None] ** 2 - w[None, :] ** 2 + 2j * (z * wr)[:, None] * w[None, :]
    return np.einsum("or,ir,rf->oif", np.asarray(phi_out), np.asarray(phi_in), 1.0 / den)


def h1_with_noise(H: np.ndarray, rng: np.random.Generator, *, n_avg: int = 4,
                  response_snr_db: float = 40.0, force_snr_db: float = 40.0) -> np.ndarray:
    """H1 estimate of ``H`` from ``n_avg`` random-phase excitations, noise on both channels.

    Each average drives every input with a unit-RMS random-phase spectrum ``F``; the
    measured spectra are ``X = H F + n_x`` and ``F + n_f`` with complex white noise whose
    RMS is the given SNR below the RMS of the clean channel (per output, per input).
    Multi-input H1: ``H1 = G_xf G_ff^-1`` with the averaged cross-spectral matrices.
    """
    n_out, n_in, n_f = H.shape
    Gxf = np.zeros((n_f, n_out, n_in), complex)
    Gff = np.zeros((n_f, n_in, n_in), complex)
    for _ in range(n_avg):
        F = np.exp(2j * np.pi * rng.random((n_in, n_f)))
        X = np.einsum("oif,if->of", H, F)
        sx = np.sqrt(np.mean(np.abs(X) ** 2, axis=1, keepdims=True)) * 10 ** (-response_snr_db / 20)
        sf = 10 ** (-force_snr_db / 20)
        Xm = X + sx / np.sqrt(2) * (rng.standard_normal(X.shape) + 1j * rng.standard_normal(X.shape))
        Fm = F + sf / np.sqrt(2) * (rng.standard_normal(F.shape) + 1j * rng.standard_normal(F.shape))
        Gxf += np.einsum("of,if->foi", Xm, Fm.conj())
        Gff += np.einsum("if,jf->fij", Fm, Fm.conj())
    return np.moveaxis(np.linalg.solve(Gff.transpose(0, 2, 1), Gxf.transpose(0, 2, 1))
                       .transpose(0, 2, 1), 0, -1)


def frfdata_from(H: np.ndarray, frequency_hz: np.ndarray, *, form: str = "receptance",
                 name: str = "analytic") -> FRFData:
    """FRFData of an (n_out, n_in, n_freq) array, outputs P0..P{n-1} along x."""
    n_o, n_i, _ = H.shape
    return FRFData(frequency_hz=frequency_hz, H=H, coherence=None, form=form,
                   output_labels=tuple(f"P{j}:+x" for j in range(n_o)),
                   input_labels=tuple(f"P{j}+x" for j in range(n_i)),
                   output_points=tuple(f"P{j}" for j in range(n_o)),
                   output_coordinates=np.c_[np.arange(n_o), np.zeros(n_o), np.zeros(n_o)],
                   output_directions=np.tile([1.0, 0.0, 0.0], (n_o, 1)), name=name)


def string_shapes(n_out: int, n_modes: int, seed: int) -> np.ndarray:
    """Smooth, distinct real shapes (sine modes of a string, sampled unevenly)."""
    x = np.sort(np.random.default_rng(seed).uniform(0.05, 0.95, n_out))
    return np.sin(np.pi * np.outer(x, np.arange(1, n_modes + 1)))


def resolution_case(zeta: float, lines: float):
    """Three modes 3 % and 5 % apart, all of damping ``zeta``, on lines spaced so that
    ``lines`` lines fall in the lowest mode's half-power band ``2 zeta f_1``; H1 with
    40 dB noise on both channels, two references.

    Returns ``(fn, zeta_r, phi, frequency_hz, H)``.
    """
    rng = np.random.default_rng(int(1e5 * zeta + 10 * lines))
    fn = np.array([50.0, 51.5, 54.0])
    z = np.full(3, zeta)
    df = 2 * zeta * fn[0] / lines
    span = max(40 * zeta * fn[0], 30 * df)
    f = np.arange(fn[0] - span, fn[-1] + span, df)
    f = f[f > 0]
    phi = string_shapes(8, 3, 4)
    H = h1_with_noise(modal_receptance(f, fn, z, phi, phi[[1, 5]]), rng, n_avg=6)
    return fn, z, phi, f, H


#: pyuff's measured accelerances (MIT licence, origin in tests/data/pyuff_measured/README.md)
PYUFF_MEASURED = Path(__file__).resolve().parent / "data" / "pyuff_measured"


def pyuff_measured(name: str = "") -> FRFData:
    """pyuff's measured accelerances: one accelerometer, hammer at three points; the
    axis of pyuff's showcase (1 line = 1 Hz)."""
    H = np.array([np.genfromtxt(PYUFF_MEASURED / f"meas_point_{i}.txt", dtype=complex)
                  for i in (1, 2, 3)])[None]
    f = np.arange(H.shape[-1], dtype=float)
    return FRFData(frequency_hz=f, H=H, coherence=None, form="accelerance",
                   output_labels=("1:+z",), input_labels=("1+z", "2+z", "3+z"),
                   output_points=("1",), output_coordinates=np.zeros((1, 3)),
                   output_directions=np.array([[0.0, 0.0, 1.0]]), name=name)
