"""Formulas checked against values the code under test did not produce.

- the compliant model's matrices, entry by entry, against an independent Kane derivation
  (``tests/data/compliant_kane.json``, three cases, one of them not the benchmark);
- the assembly's critical speeds printed by ``bikemodel stability`` against the same
  derivation (eigenvalues of its matrices by plain numpy, crossings by ``brentq``);
- the power-law wheel scaling with an inertia exponent that is not the mass exponent + 2;
- the peak method's modal constants on an analytic three-mode system written here from
  modal superposition (not from ``modalid.synth`` or the tests' helper systems).
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from bikemodel.compliant import compliant_matrices
from bikemodel.design import DesignRules, PowerLawWheelScaling, WheelProperties, build_parameters
from bikemodel.parameters import BicycleParameters, Compliance

DATA = Path(__file__).resolve().parent / "data"
KANE = json.loads((DATA / "compliant_kane.json").read_text())
CASES = {c["name"]: c for c in KANE["cases"]}


# ---------------------------------------------------------------------------------------
# The compliant model against an independent Kane derivation
# ---------------------------------------------------------------------------------------
def test_reference_holds_three_cases_one_not_the_benchmark():
    assert len(CASES) == 3
    bench = BicycleParameters.benchmark().to_dict()
    others = [c for c in KANE["cases"] if c["parameters"] != bench]
    assert len(others) == 1 and others[0]["h_W"] > 0


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("matrix", ["M", "C1", "K0", "K2"])
def test_compliant_matrices_entry_by_entry(name, matrix):
    case = CASES[name]
    p = BicycleParameters(**case["parameters"])
    # k_beta and c_beta enter only C and K (eqs. A27-A28), not the four matrices here
    got = getattr(compliant_matrices(p, Compliance(k_beta=3000.0, c_beta=20.0,
                                                   h_W=case["h_W"])), matrix)
    ref = np.array(case[matrix])
    assert got.shape == (3, 3)
    # The reference is exact to ~1e-13 absolute (its own round-off, see its "agreement");
    # 1e-12 absolute is ten times that and far below any transcription slip.
    for i in range(3):
        for j in range(3):
            assert abs(got[i, j] - ref[i, j]) <= 1e-12, (matrix, i, j, got[i, j], ref[i, j])


def _kane_critical_speeds(case: dict, k_beta: float, c_beta: float, g: float = 9.81):
    """Weave and capsize speeds [m/s] from the Kane matrices, eigenvalues by numpy."""
    M, C1, K0, K2 = (np.array(case[k]) for k in ("M", "C1", "K0", "K2"))
    C = np.zeros((3, 3))
    C[2, 2] = c_beta
    K = np.zeros((3, 3))
    K[2, 2] = k_beta

    def max_real(v: float) -> float:
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((3, 3)), np.eye(3)],
                      [-Minv @ (g * K0 + v**2 * K2 + K), -Minv @ (v * C1 + C)]])
        return float(np.linalg.eigvals(A).real.max())

    grid = np.arange(0.5, 10.0, 0.05)
    vals = np.array([max_real(v) for v in grid])
    idx = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    roots = [brentq(max_real, grid[i], grid[i + 1], xtol=1e-13) for i in idx]
    assert len(roots) == 2, roots  # stable between weave and capsize, unstable outside
    return roots[0], roots[1]


def test_stability_command_prints_the_kane_critical_speeds(capsys):
    from bikemodel.cli import main

    v_w, v_c = _kane_critical_speeds(CASES["benchmark, h_W = 0.137 m"], 4018.0, 28.3)
    # Doria et al., Table 5 row 3: 4.358 and 6.114 m/s (printed digits)
    assert abs(v_w - 4.358) < 5e-4 and abs(v_c - 6.114) < 1e-3
    assert main(["stability", "--compliance", "assembly", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert_allclose([data["weave_speed"], data["capsize_speed"]], [v_w, v_c], atol=1e-9)
    assert main(["stability", "--compliance", "assembly"]) == 0
    out = capsys.readouterr().out
    assert f"weave speed v_w:     {v_w:.6f}" in out and f"capsize speed v_c:   {v_c:.6f}" in out


# ---------------------------------------------------------------------------------------
# Wheel scaling
# ---------------------------------------------------------------------------------------
def test_power_law_with_inertia_exponent_not_mass_plus_two():
    # m = m0 (r/r0)^a, I = I0 (r/r0)^b with b = 2.5 != a + 2 = 3.5: written out by hand.
    law = PowerLawWheelScaling(mass_exponent=1.5, inertia_exponent=2.5)
    anchor = WheelProperties(radius=0.35, mass=3.0, Ixx=0.1405, Iyy=0.28)
    w = law(0.40, anchor)
    ratio = 0.40 / 0.35
    assert w.radius == 0.40
    assert_allclose(w.mass, 3.0 * ratio * math.sqrt(ratio), rtol=1e-14)
    assert_allclose(w.Ixx, 0.1405 * ratio**2 * math.sqrt(ratio), rtol=1e-14)
    assert_allclose(w.Iyy, 0.28 * ratio**2 * math.sqrt(ratio), rtol=1e-14)
    # the same in 30-digit decimal arithmetic: (8/7)^1.5 = 1.2217656773..., so
    assert_allclose([w.mass, w.Ixx], [3.66529703194182, 0.196180660185838], rtol=1e-13)


def test_design_rules_apply_the_law_to_the_changed_wheel_only():
    law = PowerLawWheelScaling(mass_exponent=0.5, inertia_exponent=4.0)
    bench = BicycleParameters.benchmark()
    p = build_parameters(bench, {"rR": 0.6}, rules=DesignRules(wheel_scaling=law))
    # rear wheel: 0.3 -> 0.6, ratio 2: m = 2 * 2^0.5, I = I0 * 2^4
    assert_allclose([p.mR, p.IRxx, p.IRyy], [2.0 * math.sqrt(2.0), 0.0603 * 16, 0.12 * 16],
                    rtol=1e-14)
    assert (p.rF, p.mF, p.IFxx, p.IFyy) == (0.35, 3.0, 0.1405, 0.28)


# ---------------------------------------------------------------------------------------
# The peak method's modal constants on an analytic three-mode system
# ---------------------------------------------------------------------------------------
FR = np.array([31.0, 57.0, 93.0])            # natural frequencies [Hz]
ZR = np.array([0.012, 0.008, 0.015])         # viscous damping ratios [-]
PHI = np.array([[0.9, 0.5, 0.3],             # mass-normalised real shapes (4 DOFs x 3 modes)
                [0.6, -0.4, -0.7],
                [0.3, -0.8, 0.6],
                [0.1, 0.45, -0.9]])
INPUTS = (0, 2)                              # hammer at DOFs 0 and 2


def _analytic_accelerance():
    """``a_jk(omega) = -omega^2 sum_r phi_jr phi_kr / (omega_r^2 - omega^2 + 2 i zeta_r omega_r omega)``."""
    from modalid.frf import FRFData

    f = np.arange(0.0, 200.0 + 1e-9, 0.0625)
    w, wr = 2 * np.pi * f, 2 * np.pi * FR
    A_true = np.stack([np.outer(PHI[:, r], PHI[list(INPUTS), r]) for r in range(3)], axis=-1)
    H = np.zeros((4, 2, f.size), complex)
    for r in range(3):
        H += A_true[:, :, r, None] / (wr[r] ** 2 - w**2 + 2j * ZR[r] * wr[r] * w)
    H *= -(w**2)
    n = 4
    frf = FRFData(frequency_hz=f, H=H, coherence=None, form="accelerance",
                  output_labels=tuple(f"P{j}:+x" for j in range(n)),
                  input_labels=tuple(f"P{k}+x" for k in INPUTS),
                  output_points=tuple(f"P{j}" for j in range(n)),
                  output_coordinates=np.c_[np.arange(n), np.zeros(n), np.zeros(n)],
                  output_directions=np.tile([1.0, 0.0, 0.0], (n, 1)), name="analytic")
    return frf, A_true


def test_peak_method_modal_constants_of_an_analytic_system():
    from modalid.fit import fit_modes

    frf, A_true = _analytic_accelerance()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_modes(frf, method="peak")
    assert_allclose(fit.frequency_hz, FR, rtol=1e-4)
    assert_allclose(fit.damping_ratio, ZR, rtol=0.01)
    A = fit.modal_constants
    assert A.shape == A_true.shape
    # Quadrature picking: the picked line over mode r's own kernel, real part. What is left
    # is the damping error (A_r scales with zeta_r; < 0.6 % here) and the other modes'
    # small in-phase (damping) part at omega_r.
    assert_allclose(A.real, A_true, rtol=0.01, atol=2e-3)
    for r in range(3):
        dz = abs(fit.damping_ratio[r] / ZR[r] - 1)
        err = np.abs(A.real[:, :, r] - A_true[:, :, r])
        assert np.all(err <= dz * np.abs(A_true[:, :, r]) + 2.5e-3), r
    # real normal modes: the other modes' mobility, in quadrature at omega_r, is dropped
    assert np.all(A.imag == 0)
