"""Seeded, physical simulation of roving-accelerometer impact-hammer tests.

The structures are the paper's (section 2, Tables 1-3): the fork alone, the wheel alone and
the fork with the wheel. Each is a modal model with the paper's natural frequencies and
damping ratios and invented, plausible, mass-normalised 3-D mode shapes on the measurement
meshes (14 fork points, 8 rim points, 22 points for the assembly). A test is simulated the
way it is run in the laboratory (section 2.1):

* a half-sine hammer pulse of width ``T`` and peak ``F`` (both jittered from hit to hit)
  at a fixed excitation DOF, three hits per response point;
* the response of every mode to the continuous pulse in closed form (no time stepping, no
  FFT, so nothing wraps around), summed at the tri-axial accelerometer's three DOFs;
* the acquisition of a modern analyser: the continuous force and accelerations are sampled
  at ``oversample * fs``, low-pass filtered by a linear-phase FIR (alias-free band
  ``fs / 2.56``, stopband attenuation 90 dB) and decimated to ``fs``; then white sensor
  noise, 16-bit quantisation over each channel's full-scale range and saturation at it;
* a pretrigger: the trigger (t = 0) is near the start of the pulse.

The module also gives the ground truth: :func:`true_modes` and :func:`analytic_frf`.
``python -m modalid.synth --regenerate`` rewrites the bundled datasets bit for bit.

References
----------
Doria, Favaron, Taraborrelli, Roa, "Parametric analysis of the stability of a bicycle taking
into account geometrical, mass and compliance properties", section 2 and Tables 1-3.
Ewins, D. J. (2000), *Modal Testing: Theory, Practice and Application*, 2nd ed., ch. 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd

from .errors import DataError
from .records import AXIS_NAMES, HammerTest, Hit, Measurement, dof_label

__all__ = [
    "BUNDLED",
    "SimulationSpec",
    "TrueModes",
    "analytic_frf",
    "bundled_spec",
    "half_sine_modal_response",
    "half_sine_spectrum",
    "mesh",
    "regenerate",
    "simulate_test",
    "true_modes",
]

STRUCTURES = ("fork", "wheel", "fork_wheel")

# --------------------------------------------------------------------------- meshes

#: Blade span from crown to fork end [m], blade spacing at crown and at the fork ends [m],
#: fork offset (rake) of the fork ends [m], rim radius of the measured points [m].
FORK_SPAN, CROWN_SPACING, AXLE_LENGTH, FORK_OFFSET, RIM_RADIUS = 0.40, 0.12, 0.10, 0.045, 0.31
_BLADE_S = (0.2, 0.4, 0.6, 0.8, 1.0)   # stations along each blade, fraction of the span


def _fork_points() -> dict[str, tuple[float, float, float]]:
    """14 fork points: F01-F05 left blade, F06-F10 right blade (top to fork end), F11/F12
    crown left/right, F13 crown centre, F14 axle centre (the fake axle / the wheel hub)."""
    pts = {}
    for side, first in ((-1.0, 1), (1.0, 6)):
        for k, s in enumerate(_BLADE_S):
            half = 0.5 * (CROWN_SPACING + (AXLE_LENGTH - CROWN_SPACING) * s)
            pts[f"F{first + k:02d}"] = (FORK_OFFSET * s**2, side * half, FORK_SPAN * s)
    pts["F11"] = (0.0, -0.5 * CROWN_SPACING, 0.0)
    pts["F12"] = (0.0, 0.5 * CROWN_SPACING, 0.0)
    pts["F13"] = (0.0, 0.0, 0.0)
    pts["F14"] = (FORK_OFFSET, 0.0, FORK_SPAN)
    return pts


def _rim_angles() -> np.ndarray:
    """Angles of W01-W08 [rad] in the wheel plane, from forward (+x) towards up (-z)."""
    return np.deg2rad(45.0 * np.arange(8))


def _wheel_points(hub: tuple[float, float, float]) -> dict[str, tuple[float, float, float]]:
    th = _rim_angles()
    return {f"W{k + 1:02d}": (hub[0] + RIM_RADIUS * np.cos(t), hub[1],
                              hub[2] - RIM_RADIUS * np.sin(t)) for k, t in enumerate(th)}


def _edges(structure: str) -> tuple[tuple[str, str], ...]:
    e: list[tuple[str, str]] = []
    if structure in ("fork", "fork_wheel"):
        e += [("F11", "F01"), ("F12", "F06"), ("F11", "F13"), ("F13", "F12")]
        e += [(f"F{k:02d}", f"F{k + 1:02d}") for k in (1, 2, 3, 4, 6, 7, 8, 9)]
        e += [("F05", "F14"), ("F14", "F10")]
    if structure in ("wheel", "fork_wheel"):
        e += [(f"W{k:02d}", f"W{k % 8 + 1:02d}") for k in range(1, 9)]
    return tuple(e)


def mesh(structure: Literal["fork", "wheel", "fork_wheel"]) -> pd.DataFrame:
    """Measurement mesh of a structure.

    Frame of the bench tests: x forward, y to the right, z down along the steer axis, origin
    at the crown (fork) or the hub (wheel alone). For the assembly the hub is the fork's
    axle centre F14.

    Returns
    -------
    pandas.DataFrame
        Index ``point_id``, columns ``x, y, z`` [m].
    """
    _check_structure(structure)
    pts: dict[str, tuple[float, float, float]] = {}
    if structure in ("fork", "fork_wheel"):
        pts.update(_fork_points())
    if structure == "wheel":
        pts.update(_wheel_points((0.0, 0.0, 0.0)))
    if structure == "fork_wheel":
        pts.update(_wheel_points(_fork_points()["F14"]))
    df = pd.DataFrame.from_dict(pts, orient="index", columns=list(AXIS_NAMES))
    df = df.round(12) + 0.0        # print cos(90 deg) as 0, not 1.9e-17 (and no -0.0)
    df.index.name = "point_id"
    return df


def _check_structure(name: str) -> None:
    if name not in STRUCTURES:
        raise ValueError(f"structure must be one of {STRUCTURES}, not {name!r}")


# --------------------------------------------------------------------------- true modes

@dataclass(frozen=True)
class TrueModes:
    """Ground-truth modal model of a simulated structure.

    Attributes
    ----------
    name : str
        ``"fork"``, ``"wheel"`` or ``"fork_wheel"``.
    frequency_hz : ndarray, shape (n_modes,)
        Undamped natural frequencies f_r [Hz] (the paper's tables).
    damping_ratio : ndarray, shape (n_modes,)
        Viscous damping ratios zeta_r [-].
    shapes : ndarray, shape (n_dof, n_modes)
        Mass-normalised mode shapes phi_r [kg^-1/2] at ``dof_labels``; the largest entry of
        column r is ``1 / sqrt(modal_mass[r])``.
    dof_labels : tuple of str
        ``"F03:+x"`` style, three per mesh point (x, y, z), in mesh order.
    description : tuple of str
        The tables' descriptions.
    modal_mass : ndarray, shape (n_modes,)
        Modal mass referred to the DOF of largest motion [kg].
    input_labels : tuple of str
        Excitation ids of the bundled test, e.g. ``("F05+y", "F05+x")``.
    """

    name: str
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    dof_labels: tuple[str, ...]
    description: tuple[str, ...]
    modal_mass: np.ndarray
    input_labels: tuple[str, ...]

    def dof_index(self, label: str) -> int:
        """Row of ``shapes`` for a DOF label (``"F05:+y"``) or an excitation id (``"F05+y"``)."""
        lab = label if ":" in label else _exc_to_dof(label)
        try:
            return self.dof_labels.index(lab)
        except ValueError:
            raise KeyError(f"{self.name}: no DOF {label!r}") from None

    def to_metadata(self) -> dict:
        """JSON-serialisable summary (frequencies, damping, descriptions, modal masses)."""
        return {"frequency_hz": [float(f) for f in self.frequency_hz],
                "damping_ratio": [float(z) for z in self.damping_ratio],
                "description": list(self.description),
                "modal_mass_kg": [float(m) for m in self.modal_mass]}


def _exc_to_dof(exc_id: str) -> str:
    """``"F05+y"`` -> ``"F05:+y"``."""
    return f"{exc_id[:-2]}:{exc_id[-2:]}"


#: Tables 1-3 of the paper: (f [Hz], zeta [-], description, modal mass [kg]). The modal
#: masses are not in the paper; they are plausible values for a ~0.8 kg steel fork and a
#: ~1 kg rim with tyre (referred to the point of largest motion).
_TABLES = {
    "fork": (
        (73.94, 0.0131, "Lateral bending", 0.6),
        (87.38, 0.0267, "Longitudinal bending", 0.7),
        (196.3, 0.00391, "Torsion", 0.5),
    ),
    "wheel": (
        (27.75, 0.01607, "Diametric", 0.8),
        (99.66, 0.008707, "C-shaped", 0.6),
        (148.8, 0.01292, "S-shaped", 0.6),
    ),
    "fork_wheel": (
        (17.7, 0.00181, "Torsional", 0.8),
        (24.99, 0.00552, "Lateral bending", 1.2),
        (26.86, 0.00586, "Longitudinal bending", 1.8),
        (53.38, 0.01041, "Wheel diametric with fork in opposition", 0.7),
    ),
}

_INPUTS = {"fork": ("F05+y", "F05+x"), "wheel": ("W01+y",), "fork_wheel": ("W08+y", "F05+x")}


def _fork_shapes(pts: pd.DataFrame) -> dict[str, np.ndarray]:
    """Unscaled fork shapes, (n_points, 3) each: lateral, longitudinal, torsion."""
    ids = list(pts.index)
    s = np.zeros(len(ids))
    side = np.zeros(len(ids))
    for i, pid in enumerate(ids):
        n = int(pid[1:]) if pid.startswith("F") else 0
        if 1 <= n <= 10:
            s[i] = _BLADE_S[(n - 1) % 5]
            side[i] = -1.0 if n <= 5 else 1.0
        elif n == 14:
            s[i] = 1.0
    is_fork = np.array([p.startswith("F") for p in ids])
    crown = np.isin(ids, ["F11", "F12", "F13"])
    # clamped-guided blend: the blades bend like cantilevers whose tips the axle keeps
    # almost parallel (portal behaviour, section 2.2)
    psi_lat = (3 * s**2 - 1.5 * s**3) / 1.5
    psi_lon = (3 * s**2 - s**3) / 2.0          # cantilever deflection shape
    lat = np.zeros((len(ids), 3))
    lat[:, 1] = np.where(is_fork, psi_lat, 0.0) + 0.03 * crown
    lat[:, 2] = -0.03 * side * s**2            # the axle barely rotates about x
    lon = np.zeros((len(ids), 3))
    lon[:, 0] = np.where(is_fork, psi_lon, 0.0) + 0.03 * crown
    lon[:, 2] = -0.05 * psi_lon * is_fork      # the raked blades rise slightly
    # torsion: the axle turns about a line parallel to the steer axis (z) but ahead of it,
    # at 70 % of the fork offset, the blades bending fore-aft in opposition; the axle centre
    # therefore moves a little sideways
    tor = np.zeros((len(ids), 3))
    xyz = pts.to_numpy()
    g = np.where(is_fork, psi_lon, 0.0)
    tor[:, 0] = -g * xyz[:, 1]
    tor[:, 1] = g * (xyz[:, 0] - 0.7 * FORK_OFFSET * s**2)
    tor /= 0.5 * AXLE_LENGTH
    return {"lat": lat, "lon": lon, "tor": tor}


def _wheel_shapes(pts: pd.DataFrame) -> dict[str, np.ndarray]:
    """Unscaled rim shapes (n_points, 3): rotations about the vertical and horizontal
    diameters, fore-aft translation with pitch, cos 2theta and cos 3theta out of plane."""
    ids = list(pts.index)
    rim = np.array([p.startswith("W") for p in ids])
    th = np.zeros(len(ids))
    th[rim] = _rim_angles()[[int(p[1:]) - 1 for p in np.array(ids)[rim]]]
    out = {}
    for key, uy in (("rot_z", np.cos(th)), ("rot_x", np.sin(th)), ("c2", np.cos(2 * th)),
                    ("c3", np.cos(3 * th))):
        u = np.zeros((len(ids), 3))
        u[:, 1] = np.where(rim, uy, 0.0)
        out[key] = u
    trans = np.zeros((len(ids), 3))
    trans[:, 0] = np.where(rim, 1.0 - 0.2 * np.sin(th), 0.0)
    trans[:, 2] = np.where(rim, -0.2 * np.cos(th), 0.0)
    out["trans_x"] = trans
    return out


def true_modes(name: Literal["fork", "wheel", "fork_wheel"]) -> TrueModes:
    """Ground-truth modes of a simulated structure (paper Tables 1, 2 and 3).

    Parameters
    ----------
    name : {"fork", "wheel", "fork_wheel"}
        Fork alone (Table 1), wheel alone (Table 2), fork with wheel (Table 3).

    Returns
    -------
    TrueModes
        Frequencies and damping ratios as printed in the tables; the invented mode shapes
        follow the paper's descriptions (sections 2.2-2.4):

        * fork: lateral (blades bend laterally in parallel, the axle translates: a portal),
          longitudinal (blades bend fore-aft), torsion (the axle rotates about the steer
          axis);
        * wheel: diametric (rigid rotation of the rim about the vertical diameter),
          C-shaped (out-of-plane cos 2 theta: 4 nodes, opposite anti-nodes in phase),
          S-shaped (cos 3 theta: 6 nodes);
        * fork with wheel: torsional (wheel rotates about the diameter parallel to the steer
          axis, a little fork torsion), lateral (fork lateral bending in phase with wheel
          rotation about the horizontal diameter), longitudinal (fork fore-aft bending, the
          wheel translating), wheel diametric with the fork in opposition.
    """
    _check_structure(name)
    pts = mesh(name)
    if name == "fork":
        f = _fork_shapes(pts)
        raw = [f["lat"], f["lon"], f["tor"]]
    elif name == "wheel":
        w = _wheel_shapes(pts)
        raw = [w["rot_z"], w["c2"], w["c3"]]
    else:
        f = _fork_shapes(pts)
        w = _wheel_shapes(pts)
        # axle (F14) lateral motion a, wheel rotation about the horizontal diameter b:
        # rim u_y = a - b sin(theta) (bottom of the rim moves with the axle: "in phase")
        lateral = 0.5 * f["lat"] + 0.5 * _rim_offset(pts, f["lat"]) - 1.0 * w["rot_x"]
        # ... and the wheel turning the same way while the fork moves against it
        opposed = -0.3 * f["lat"] - 0.3 * _rim_offset(pts, f["lat"]) - 1.0 * w["rot_x"]
        raw = [w["rot_z"] + 0.08 * f["tor"],
               lateral,
               f["lon"] + w["trans_x"],
               opposed]
    table = _TABLES[name]
    masses = np.array([row[3] for row in table])
    cols = []
    for u, m in zip(raw, masses, strict=True):
        v = u.reshape(-1)
        v = v / np.max(np.abs(v)) / np.sqrt(m)
        cols.append(v)
    labels = tuple(dof_label(pid, np.eye(3)[k]) for pid in pts.index for k in range(3))
    shapes = np.array(cols).T
    shapes.setflags(write=False)
    return TrueModes(name=name,
                     frequency_hz=np.array([row[0] for row in table]),
                     damping_ratio=np.array([row[1] for row in table]),
                     shapes=shapes, dof_labels=labels,
                     description=tuple(row[2] for row in table),
                     modal_mass=masses, input_labels=_INPUTS[name])


def _rim_offset(pts: pd.DataFrame, fork_shape: np.ndarray) -> np.ndarray:
    """The rim moving rigidly with the axle (F14): copy F14's y motion to every rim point."""
    ids = list(pts.index)
    out = np.zeros_like(fork_shape)
    hub = fork_shape[ids.index("F14")]
    rim = np.array([p.startswith("W") for p in ids])
    out[rim, 1] = hub[1]
    return out


# --------------------------------------------------------------------------- analytic FRF

def analytic_frf(modes: TrueModes, frequency_hz, *,
                 form: Literal["receptance", "mobility", "accelerance"] = "accelerance",
                 inputs: Sequence[str] | None = None) -> np.ndarray:
    """Exact FRFs of the modal model, at every DOF, for the given inputs.

    Parameters
    ----------
    modes : TrueModes
        The model.
    frequency_hz : array_like, shape (n_freq,)
        Frequencies [Hz].
    form : {"receptance", "mobility", "accelerance"}
        m/N, (m/s)/N or (m/s^2)/N.
    inputs : sequence of str, optional
        Excitation ids (``"F05+y"``) or DOF labels; default ``modes.input_labels``.

    Returns
    -------
    ndarray, complex, shape (n_dof, n_inputs, n_freq)
        Rows follow ``modes.dof_labels``.

    Notes
    -----
    Receptance of viscously damped modes with real, mass-normalised shapes (Ewins 2000,
    eq. 2.83 in the proportional-damping form), for the time dependence exp(+i omega t)
    used by ``numpy.fft``::

        H_jk(omega) = sum_r phi_jr phi_kr / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega)

    mobility = i omega H, accelerance = -omega^2 H.
    """
    if form not in ("receptance", "mobility", "accelerance"):
        raise ValueError(f"form must be 'receptance', 'mobility' or 'accelerance', not {form!r}")
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    w = 2 * np.pi * f
    wr = 2 * np.pi * modes.frequency_hz
    z = modes.damping_ratio
    ins = tuple(modes.input_labels if inputs is None else inputs)
    idx = [modes.dof_index(lab) for lab in ins]
    den = wr[:, None] ** 2 - w[None, :] ** 2 + 2j * (z * wr)[:, None] * w[None, :]  # (r, f)
    phi_in = modes.shapes[idx, :]                                                  # (i, r)
    H = np.einsum("or,ir,rf->oif", modes.shapes, phi_in, 1.0 / den)
    if form == "mobility":
        H = H * (1j * w)
    elif form == "accelerance":
        H = H * (-(w**2))
    return H


# --------------------------------------------------------------------------- pulse physics

def half_sine_spectrum(frequency_hz, *, width: float, peak: float = 1.0) -> np.ndarray:
    """Fourier transform of a half-sine pulse starting at t = 0 [N s].

    ``p(t) = peak sin(pi t / T)`` for ``0 <= t <= T``; returns
    ``P(f) = integral p(t) exp(-2 pi i f t) dt`` (complex, shape of ``frequency_hz``)::

        P(f) = peak (2 T / pi) cos(pi f T) / (1 - 4 f^2 T^2) exp(-i pi f T)

    (the removable singularity at f T = 1/2 takes the limit ``peak T / 2``).
    """
    f = np.asarray(frequency_hz, dtype=float)
    x = f * width
    den = 1.0 - 4.0 * x**2
    near = np.abs(den) < 1e-8
    mag = np.where(near, np.pi / 4.0, np.cos(np.pi * x) / np.where(near, 1.0, den))
    return peak * (2.0 * width / np.pi) * mag * np.exp(-1j * np.pi * x)


def half_sine_modal_response(t, *, frequency_hz, damping_ratio, width: float,
                             start: float = 0.0, peak: float = 1.0):
    """Exact response of unit-mass SDOF oscillators to a half-sine force pulse.

    Solves ``q'' + 2 zeta omega q' + omega^2 q = p(t)`` from rest, with
    ``p(t) = peak sin(pi (t - start) / T)`` for ``start <= t <= start + T``, zero otherwise.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Times [s].
    frequency_hz, damping_ratio : array_like, shape (n_modes,)
        f_r [Hz] and zeta_r (0 < zeta < 1).
    width : float
        Pulse width T [s].
    start : float
        Pulse start [s].
    peak : float
        Peak of the modal force.

    Returns
    -------
    q, qdot, qddot : ndarray, shape (n_modes, n_t)
        Displacement, velocity, acceleration of each modal coordinate.

    Notes
    -----
    With the pole ``lambda = -zeta omega + i omega_d`` the impulse response is
    ``h(t) = Im(exp(lambda t)) / omega_d``, so by Duhamel's integral, ``u = min(tau, T)``,
    ``tau = t - start``::

        q(tau)  = peak / omega_d Im[exp(lambda tau) I(u)]
        q'(tau) = peak / omega_d Im[lambda exp(lambda tau) I(u)]
        q''(tau) = peak / omega_d Im[lambda^2 exp(lambda tau) I(u)] + p(tau)

    with ``I(u) = integral_0^u sin(Omega s) exp(-lambda s) ds``
    ``= [(e^{(i Omega - lambda) u} - 1)/(i Omega - lambda)
    - (e^{(-i Omega - lambda) u} - 1)/(-i Omega - lambda)] / (2 i)``, ``Omega = pi / T``.
    The terms from d I/d tau are real and drop out of the imaginary parts.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    fr = np.atleast_1d(np.asarray(frequency_hz, dtype=float))[:, None]
    zr = np.atleast_1d(np.asarray(damping_ratio, dtype=float))[:, None]
    if not (np.all(zr > 0) and np.all(zr < 1)):
        raise ValueError("damping ratios must lie in (0, 1)")
    if not width > 0:
        raise ValueError(f"pulse width must be positive, not {width}")
    w = 2 * np.pi * fr
    wd = w * np.sqrt(1 - zr**2)
    lam = -zr * w + 1j * wd
    big = np.pi / width
    tau = (t - start)[None, :]
    u = np.clip(tau, 0.0, width)
    a, b = 1j * big - lam, -1j * big - lam
    integral = ((np.exp(a * u) - 1) / a - (np.exp(b * u) - 1) / b) / 2j
    e = np.where(tau >= 0, np.exp(lam * np.maximum(tau, 0.0)) * integral, 0.0)
    p = np.where((tau >= 0) & (tau <= width), peak * np.sin(big * u), 0.0)
    k = peak / wd
    q = k * e.imag
    qd = k * (lam * e).imag
    qdd = k * (lam**2 * e).imag + p
    return q, qd, qdd


# --------------------------------------------------------------------------- test spec

@dataclass(frozen=True)
class SimulationSpec:
    """What to simulate: structure, acquisition settings, hammer, noise, quality traps.

    Attributes
    ----------
    structure : {"fork", "wheel", "fork_wheel"}
        Which modal model (Tables 1-3).
    fs : float
        Sampling rate of the records [Hz]. The alias-free band is ``fs / 2.56``.
    n_samples : int
        Samples per record.
    pretrigger : int
        Samples before the trigger (t = 0 at sample ``pretrigger``).
    excitations : tuple of str
        Hammer DOFs, e.g. ``("F05+y", "F05+x")``.
    points : tuple of str or None
        Response points the accelerometer visits (default: the whole mesh, in mesh order).
    n_hits : int
        Hits per point and excitation (the paper averages three).
    pulse_width : float
        Nominal half-sine width T [s] (hammer tip).
    pulse_width_jitter, peak_force_jitter : float
        Relative half-ranges of the uniform hit-to-hit variation of T and of the peak.
    peak_force : float
        Nominal peak force [N].
    response_snr_db, force_snr_db : float or None
        Sensor noise: white, standard deviation ``10^(-snr/20)`` times the largest noise-free
        |acceleration| of the test (respectively the nominal peak force). None: no noise.
    force_range, response_range : float
        Full-scale ranges [N], [m/s^2]; channels saturate there.
    adc_bits : int or None
        Quantisation over +-range (None: none). With power-of-two ranges the step is a power
        of two, exact in float32.
    oversample : int
        Rate of the internal continuous-signal sampling, in multiples of ``fs``.
    double_impact : (point, excitation, hit index) or None
        The hit with a second impact (a rebound).
    clipped : (point, excitation, hit index) or None
        The hit struck too hard: its force is scaled so that the noise-free peak
        acceleration is ``clip_overdrive`` times ``response_range``, and the response
        channels saturate.
    clip_overdrive : float
        See ``clipped``.
    """

    structure: Literal["fork", "wheel", "fork_wheel"]
    fs: float
    n_samples: int
    pretrigger: int
    excitations: tuple[str, ...]
    points: tuple[str, ...] | None = None
    n_hits: int = 3
    pulse_width: float = 2e-3
    pulse_width_jitter: float = 0.1
    peak_force: float = 100.0
    peak_force_jitter: float = 0.15
    response_snr_db: float | None = 60.0
    force_snr_db: float | None = 60.0
    force_range: float = 512.0
    response_range: float = 1024.0
    adc_bits: int | None = 16
    oversample: int = 16
    double_impact: tuple[str, str, int] | None = None
    clipped: tuple[str, str, int] | None = None
    clip_overdrive: float = 2.0

    def __post_init__(self) -> None:
        _check_structure(self.structure)
        # accept lists (e.g. a spec read back from a file's JSON metadata): the traps are
        # matched against tuples, so store tuples
        for name in ("excitations", "points", "double_impact", "clipped"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, tuple(v))
        if not (self.fs > 0 and self.n_samples >= 16 and 0 <= self.pretrigger < self.n_samples):
            raise ValueError("need fs > 0, n_samples >= 16 and 0 <= pretrigger < n_samples")
        if self.n_hits < 1 or self.oversample < 2:
            raise ValueError("need n_hits >= 1 and oversample >= 2")
        if not self.excitations:
            raise ValueError("at least one excitation is needed")
        if self.pulse_width * (1 + self.pulse_width_jitter) * self.fs > 0.25 * self.n_samples:
            raise ValueError("pulse width is not small against the record")
        for name, v in (("force_range", self.force_range),
                        ("response_range", self.response_range),
                        ("peak_force", self.peak_force)):
            if not v > 0:
                raise ValueError(f"{name} must be positive, not {v}")

    def to_metadata(self) -> dict:
        """JSON-serialisable copy of the fields."""
        d = dataclasses.asdict(self)
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}


def _antialias_filter(spec: SimulationSpec) -> tuple[np.ndarray, int]:
    """Linear-phase low-pass FIR at ``oversample * fs``: pass to 0.4 fs, stop from 0.6 fs.

    Returns the taps (odd length ``2 D + 1``, unit DC gain) and the half-length D, a
    multiple of ``oversample`` so the centre tap falls on an output sample.
    """
    from scipy import signal  # lazy: 1 s to import, and true_modes() needs none of it

    q = spec.oversample
    n, beta = signal.kaiserord(90.0, 0.2 * spec.fs / (0.5 * q * spec.fs))
    half = int(np.ceil((n // 2) / q)) * q
    taps = signal.firwin(2 * half + 1, 0.5 * spec.fs, fs=q * spec.fs, window=("kaiser", beta))
    return taps / taps.sum(), half


def _acquire(x_hi: np.ndarray, taps: np.ndarray, half: int, q: int, n: int) -> np.ndarray:
    """Filter and decimate continuous samples; output j is centred on hi-rate sample
    ``j q + half`` (zero phase)."""
    from scipy import signal

    y = signal.upfirdn(taps, x_hi, down=q, axis=-1)
    start = 2 * half // q
    return y[..., start:start + n]


# --------------------------------------------------------------------------- simulation

def simulate_test(spec: SimulationSpec, *, rng: np.random.Generator | int) -> HammerTest:
    """Simulate a roving-accelerometer hammer test.

    Parameters
    ----------
    spec : SimulationSpec
        Structure, acquisition, hammer, noise and quality traps.
    rng : numpy.random.Generator or int
        Source of the hit-to-hit jitter and the noise; an int seeds a new generator.
        The same seed gives the same test, bit for bit.

    Returns
    -------
    HammerTest
        Tri-axial measurements (channels ``ax, ay, az`` along +x, +y, +z) at every point for
        every excitation; ``metadata`` holds the spec, the true modes
        (:meth:`TrueModes.to_metadata`) and the quality traps.

    Notes
    -----
    Acceleration at output DOF j for a pulse of peak F at input DOF k (modal superposition,
    Ewins 2000 ch. 2): ``a_j(t) = sum_r phi_jr phi_kr q''_r(t)`` with q_r the unit-mass
    response of :func:`half_sine_modal_response` to the modal force ``F phi_kr``.
    The continuous signals are sampled at ``oversample * fs``, passed through the anti-alias
    FIR and decimated (the same filter on every channel, so the FRF in the alias-free band
    is the structure's).
    """
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    modes = true_modes(spec.structure)
    pts = mesh(spec.structure)
    points = tuple(pts.index) if spec.points is None else tuple(spec.points)
    for p in points:
        if p not in pts.index:
            raise ValueError(f"point {p!r} is not in the {spec.structure} mesh")
    for e in spec.excitations:
        if not re.fullmatch(r".+[+-][xyz]", e) or _exc_to_dof(e) not in modes.dof_labels:
            raise ValueError(f"excitation {e!r} is not a DOF of the {spec.structure} mesh "
                             "(write point id, sign, axis, e.g. 'F05+y')")
    q, fs, n = spec.oversample, spec.fs, spec.n_samples
    taps, half = _antialias_filter(spec)
    t0 = -spec.pretrigger / fs
    t_hi = t0 + (np.arange((n - 1) * q + 2 * half + 1) - half) / (q * fs)
    # hit parameters, drawn in a fixed order (excitation, point, hit) for reproducibility
    plan = []
    for e in spec.excitations:
        for p in points:
            for h in range(spec.n_hits):
                width = spec.pulse_width * (1 + spec.pulse_width_jitter * gen.uniform(-1, 1))
                peak = spec.peak_force * (1 + spec.peak_force_jitter * gen.uniform(-1, 1))
                # trigger (t = 0) when the rising force passes 10 % of its peak, give or
                # take a random fraction of a sample: sin(pi t / T) = 0.1
                start = -np.arcsin(0.1) / np.pi * width + gen.uniform(-0.5, 0.5) / fs
                pulses = [(start, width, 1.0)]
                if spec.double_impact == (p, e, h):
                    delay = width * gen.uniform(2.5, 3.5)
                    pulses.append((start + delay, width * gen.uniform(0.8, 1.0),
                                   gen.uniform(0.3, 0.5)))
                plan.append((e, p, h, peak, pulses))
    out_idx = {p: [modes.dof_index(f"{p}:+{a}") for a in AXIS_NAMES] for p in points}
    clean = {}
    for e, p, h, peak, pulses in plan:
        k = modes.dof_index(e)
        modal_acc = np.zeros((modes.frequency_hz.size, t_hi.size))
        force_hi = np.zeros(t_hi.size)
        for start, width, amp in pulses:
            _, _, qdd = half_sine_modal_response(
                t_hi, frequency_hz=modes.frequency_hz, damping_ratio=modes.damping_ratio,
                width=width, start=start, peak=amp)
            modal_acc += qdd * modes.shapes[k][:, None]
            tau = t_hi - start
            force_hi += np.where((tau >= 0) & (tau <= width),
                                 amp * np.sin(np.pi * np.clip(tau, 0, width) / width), 0.0)
        rec = _acquire(np.vstack([force_hi, modal_acc]), taps, half, q, n)
        f_unit, modal_unit = rec[0], rec[1:]
        acc_unit = modes.shapes[out_idx[p]] @ modal_unit
        scale = peak
        if spec.clipped == (p, e, h):
            scale = spec.clip_overdrive * spec.response_range / np.max(np.abs(acc_unit))
        clean[(p, e, h)] = (scale * f_unit, scale * acc_unit)
    if spec.clipped is not None and tuple(spec.clipped) not in clean:
        raise ValueError(f"clipped hit {spec.clipped} is not in the test")
    if spec.double_impact is not None and tuple(spec.double_impact) not in clean:
        raise ValueError(f"double-impact hit {spec.double_impact} is not in the test")
    ref_acc = max(float(np.max(np.abs(a))) for key, (_, a) in clean.items()
                  if key != spec.clipped)
    sig_r = 0.0 if spec.response_snr_db is None else ref_acc * 10 ** (-spec.response_snr_db / 20)
    sig_f = 0.0 if spec.force_snr_db is None else spec.peak_force * 10 ** (-spec.force_snr_db / 20)

    def digitise(x: np.ndarray, full: float) -> np.ndarray:
        if spec.adc_bits is None:
            return np.clip(x, -full, full)
        lsb = 2.0 * full / 2**spec.adc_bits
        codes = np.clip(np.round(x / lsb), -(2 ** (spec.adc_bits - 1)),
                        2 ** (spec.adc_bits - 1) - 1)
        return codes * lsb

    measurements = []
    for e in spec.excitations:
        exc_point = e[:-2]
        exc_dir = np.eye(3)[AXIS_NAMES.index(e[-1])] * (-1.0 if e[-2] == "-" else 1.0)
        for p in points:
            hits = []
            for h in range(spec.n_hits):
                f, a = clean[(p, e, h)]
                f = f + sig_f * gen.standard_normal(f.shape)
                a = a + sig_r * gen.standard_normal(a.shape)
                hits.append(Hit(fs=fs, force=digitise(f, spec.force_range),
                                response=digitise(a, spec.response_range), t0=t0,
                                hit_id=f"h{h + 1}", source=f"<simulated {spec.structure}>",
                                force_range=spec.force_range,
                                response_range=spec.response_range))
            measurements.append(Measurement(
                point_id=p, coordinates=pts.loc[p].to_numpy(), channel_names=("ax", "ay", "az"),
                response_directions=np.eye(3), excitation_id=e, excitation_point=exc_point,
                excitation_direction=exc_dir, hits=tuple(hits)))
    traps = []
    if spec.double_impact is not None:
        p, e, h = spec.double_impact
        traps.append({"kind": "double_impact", "point_id": p, "excitation_id": e,
                      "hit_id": f"h{h + 1}"})
    if spec.clipped is not None:
        p, e, h = spec.clipped
        traps.append({"kind": "clipped_response", "point_id": p, "excitation_id": e,
                      "hit_id": f"h{h + 1}", "response_range": spec.response_range})
    metadata = {
        "generator": "modalid.synth.simulate_test",
        "seed": rng if isinstance(rng, int) else None,
        "spec": spec.to_metadata(),
        "true_modes": modes.to_metadata(),
        "quality_traps": traps,
        "response_noise_std": sig_r,
        "force_noise_std": sig_f,
        "alias_free_band_hz": fs / 2.56,
    }
    return HammerTest(name=spec.structure, measurements=tuple(measurements), points=pts,
                      source=f"<simulated {spec.structure}>", metadata=metadata,
                      edges=_edges(spec.structure))


# --------------------------------------------------------------------------- bundled data

#: Bundled datasets: name -> (spec, seed). See datasets/<name>/README.md.
BUNDLED: dict[str, tuple[SimulationSpec, int]] = {
    "fork": (SimulationSpec(structure="fork", fs=1024.0, n_samples=4096, pretrigger=64,
                      excitations=("F05+y", "F05+x"), pulse_width=2e-3, peak_force=100.0,
                      force_range=1024.0, response_range=1024.0,
                      double_impact=("F03", "F05+y", 1), clipped=("F05", "F05+x", 0)),
             20260001),
    "wheel": (SimulationSpec(structure="wheel", fs=1024.0, n_samples=4096, pretrigger=64,
                       excitations=("W01+y",), pulse_width=2e-3, peak_force=100.0,
                       force_range=512.0, response_range=512.0,
                       double_impact=("W03", "W01+y", 1), clipped=("W01", "W01+y", 2)),
              20260002),
    "fork_wheel": (SimulationSpec(structure="fork_wheel", fs=256.0, n_samples=12288, pretrigger=32,
                            excitations=("W08+y", "F05+x"), pulse_width=8e-3,
                            peak_force=150.0, force_range=1024.0, response_range=256.0,
                            double_impact=("W05", "W08+y", 1),
                            clipped=("W08", "W08+y", 0)),
                   20260003),
}

#: Datasets also bundled in the CSV layout.
BUNDLED_CSV = ("wheel",)


def bundled_spec(name: str) -> tuple[SimulationSpec, int]:
    """(spec, seed) of a bundled dataset."""
    if name not in BUNDLED:
        raise ValueError(f"no bundled dataset {name!r}; choose from {tuple(BUNDLED)}")
    return BUNDLED[name]


def datasets_dir() -> Path:
    """The repository's ``datasets/`` folder (editable install)."""
    return Path(__file__).resolve().parent.parent / "datasets"


def regenerate(out_dir: str | Path | None = None,
               names: Sequence[str] = tuple(BUNDLED)) -> list[Path]:
    """Recreate the bundled datasets: ``<out_dir>/<name>/<name>.h5`` (+ ``csv/`` folders).

    Without ``out_dir`` the copies shipped in the package (:mod:`modalid.data`, the
    pipeline example) are rewritten too. Returns the paths written.
    """
    from .data import EXAMPLE_DIR
    from .formats.hammer import save_test  # imports records only; here to keep synth light

    root = datasets_dir() if out_dir is None else Path(out_dir)
    written = []
    for name in names:
        spec, seed = bundled_spec(name)
        test = simulate_test(spec, rng=seed)
        written.append(save_test(test, root / name / f"{name}.h5", fmt="hdf5"))
        if name in BUNDLED_CSV:
            written.append(save_test(test, root / name / "csv", fmt="csv"))
        if out_dir is None and (EXAMPLE_DIR / f"{name}.h5").exists():
            written.append(save_test(test, EXAMPLE_DIR / f"{name}.h5", fmt="hdf5"))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m modalid.synth --regenerate [--out DIR] [NAME ...]``."""
    ap = argparse.ArgumentParser(prog="python -m modalid.synth",
                                 description="Regenerate the bundled synthetic hammer tests.")
    ap.add_argument("--regenerate", action="store_true", required=True,
                    help="write the bundled datasets")
    ap.add_argument("--out", type=Path, default=None, help="datasets folder (default: bundled)")
    ap.add_argument("names", nargs="*", default=list(BUNDLED), help="datasets to write")
    args = ap.parse_args(argv)
    try:
        for p in regenerate(args.out, args.names):
            print(p)
    except (ValueError, DataError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
