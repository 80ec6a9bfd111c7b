"""Design construction: wheel scaling law and the front frame's place on the steer axis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from bikemodel.design import (
    DesignRules,
    PowerLawWheelScaling,
    WheelProperties,
    build_parameters,
    front_frame_placement,
    rotate_inertia_xz,
    steer_axis_coordinates,
)
from bikemodel.errors import ParameterError
from bikemodel.parameters import BicycleParameters

BENCH = BicycleParameters.benchmark()


def _steer_inertia(p: BicycleParameters) -> float:
    """I_H(lambda lambda) about the front frame's own mass centre (axis direction only)."""
    s, c = math.sin(p.lam), math.cos(p.lam)
    return p.IHxx * s * s + 2 * p.IHxz * s * c + p.IHzz * c * c


def test_benchmark_front_frame_axis_coordinates_by_hand():
    # x_H - w - c = 0.9 - 1.1 = -0.2, z_H = -0.7, lam = pi/10:
    # u = -0.2 cos + 0.7 sin, s = 0.2 sin + 0.7 cos.
    u, s = steer_axis_coordinates(BENCH.w, BENCH.c, BENCH.lam, BENCH.xH, BENCH.zH)
    sl, cl = math.sin(math.pi / 10), math.cos(math.pi / 10)
    assert u == pytest.approx(-0.2 * cl + 0.7 * sl, rel=1e-14)
    assert s == pytest.approx(0.2 * sl + 0.7 * cl, rel=1e-14)
    assert u == pytest.approx(0.026101, abs=1e-6)  # 2.6 cm ahead of the axis


def test_no_change_gives_the_base_bicycle():
    assert build_parameters(BENCH, {}) == BENCH
    same = {k: getattr(BENCH, k) for k in ("w", "c", "lam", "rR", "rF")}
    got = build_parameters(BENCH, same)
    assert_allclose(list(got.to_dict().values()), list(BENCH.to_dict().values()), rtol=1e-14)


@pytest.mark.parametrize(
    "change", [{"c": 0.05}, {"c": 0.11}, {"w": 0.8}, {"w": 1.24}, {"lam": math.pi / 12},
               {"lam": 7 * math.pi / 60}, {"w": 1.24, "c": 0.05, "lam": 7 * math.pi / 60}],
)
def test_front_frame_keeps_its_place_relative_to_the_steer_axis(change):
    p = build_parameters(BENCH, change)
    u0, s0 = steer_axis_coordinates(BENCH.w, BENCH.c, BENCH.lam, BENCH.xH, BENCH.zH)
    u1, s1 = steer_axis_coordinates(p.w, p.c, p.lam, p.xH, p.zH)
    assert u1 == pytest.approx(u0, abs=1e-14)
    assert s1 == pytest.approx(s0, abs=1e-14)
    # The inertia tensor turns with the axis: steer-axis inertia, trace and
    # determinant of the x-z block unchanged.
    assert _steer_inertia(p) == pytest.approx(_steer_inertia(BENCH), rel=1e-12)
    assert p.IHxx + p.IHzz == pytest.approx(BENCH.IHxx + BENCH.IHzz, rel=1e-12)
    assert p.IHxx * p.IHzz - p.IHxz**2 == pytest.approx(
        BENCH.IHxx * BENCH.IHzz - BENCH.IHxz**2, rel=1e-10
    )
    assert p.IHyy == BENCH.IHyy and p.mH == BENCH.mH


def test_trail_change_is_a_pure_translation():
    # Changing c alone slides the axis forward: x_H moves by the same amount, z_H stays.
    p = build_parameters(BENCH, {"c": 0.11})
    assert p.xH == pytest.approx(0.9 + 0.03, abs=1e-14)
    assert p.zH == pytest.approx(-0.7, abs=1e-14)
    assert (p.IHxx, p.IHzz, p.IHxz) == pytest.approx((BENCH.IHxx, BENCH.IHzz, BENCH.IHxz))


def test_without_correction_the_mass_centre_stays_and_u_H_changes():
    # Figure 12 of the paper: a trail change without the correction changes u_H.
    p = build_parameters(BENCH, {"c": 0.11}, rules=DesignRules(correct_front_frame=False))
    assert (p.xH, p.zH) == (BENCH.xH, BENCH.zH)
    u1, _ = steer_axis_coordinates(p.w, p.c, p.lam, p.xH, p.zH)
    assert u1 == pytest.approx(0.026101 - 0.03 * math.cos(math.pi / 10), abs=1e-6)


def test_lam_without_rotation_keeps_global_tensor():
    rules = DesignRules(rotate_front_inertia=False)
    p = build_parameters(BENCH, {"lam": 7 * math.pi / 60}, rules=rules)
    assert (p.IHxx, p.IHzz, p.IHxz) == (BENCH.IHxx, BENCH.IHzz, BENCH.IHxz)
    assert _steer_inertia(p) != pytest.approx(_steer_inertia(BENCH), rel=1e-3)


def test_rotate_inertia_matches_matrix_product_and_inverts():
    ixx, izz, ixz = 0.05892, 0.00708, -0.00756
    a = 0.3
    r = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    t = r @ np.array([[ixx, ixz], [ixz, izz]]) @ r.T
    got = rotate_inertia_xz(ixx, izz, ixz, a)
    assert_allclose(got, (t[0, 0], t[1, 1], t[0, 1]), rtol=1e-13)
    assert_allclose(rotate_inertia_xz(*got, -a), (ixx, izz, ixz), rtol=1e-12, atol=1e-16)


def test_rotation_maps_the_old_axis_onto_the_new_one():
    # The rotation used for the tensor is the one turning axis lam into lam + a.
    lam, a = math.pi / 10, math.pi / 60
    ca, sa = math.cos(a), math.sin(a)
    s_old = np.array([-math.sin(lam), -math.cos(lam)])
    r = np.array([[ca, sa], [-sa, ca]])
    assert_allclose(r @ s_old, [-math.sin(lam + a), -math.cos(lam + a)], atol=1e-15)


def test_front_frame_placement_returns_inertia_only_when_rotating():
    out = front_frame_placement(BENCH, w=1.0, c=0.1, lam=0.3, rotate_inertia=False)
    assert set(out) == {"xH", "zH"}


def test_wheel_scaling_default_law_and_anchor():
    # m ∝ r, I ∝ m r^2: rear wheel 0.3 -> 0.356 m.
    p = build_parameters(BENCH, {"rR": 0.356, "rF": 0.305})
    f_r, f_f = 0.356 / 0.3, 0.305 / 0.35
    assert p.mR == pytest.approx(2.0 * f_r, rel=1e-14)
    assert p.IRxx == pytest.approx(0.0603 * f_r**3, rel=1e-14)
    assert p.IRyy == pytest.approx(0.12 * f_r**3, rel=1e-14)
    assert p.mF == pytest.approx(3.0 * f_f, rel=1e-14)
    assert p.IFyy == pytest.approx(0.28 * f_f**3, rel=1e-14)
    # A wheel change does not move the front frame.
    assert (p.xH, p.zH) == (BENCH.xH, BENCH.zH)


def test_wheel_scaling_is_replaceable_and_explicit_values_win():
    def constant(radius, anchor):
        return WheelProperties(radius, anchor.mass, anchor.Ixx, anchor.Iyy)

    p = build_parameters(BENCH, {"rF": 0.368}, rules=DesignRules(wheel_scaling=constant))
    assert (p.mF, p.IFxx, p.IFyy) == (BENCH.mF, BENCH.IFxx, BENCH.IFyy)
    p = build_parameters(BENCH, {"rF": 0.368}, rules=DesignRules(wheel_scaling=None))
    assert p.mF == BENCH.mF
    p = build_parameters(BENCH, {"rF": 0.368, "mF": 2.5})
    assert p.mF == 2.5 and p.IFyy == pytest.approx(0.28 * (0.368 / 0.35) ** 3)
    p = build_parameters(BENCH, {"c": 0.11, "xH": 0.95})
    assert p.xH == 0.95


def test_custom_power_law():
    law = PowerLawWheelScaling(mass_exponent=2.0, inertia_exponent=4.0)
    w = law(0.6, WheelProperties(0.3, 2.0, 0.06, 0.12))
    assert (w.mass, w.Ixx, w.Iyy) == pytest.approx((8.0, 0.96, 1.92))


def test_errors_name_the_parameter():
    with pytest.raises(ParameterError, match="unknown bicycle parameter.*wheelbase"):
        build_parameters(BENCH, {"wheelbase": 1.0})
    with pytest.raises(ParameterError, match="'mH'"):
        build_parameters(BENCH, {"mH": -1.0})
    with pytest.raises(ParameterError, match="mass_exponent"):
        PowerLawWheelScaling(mass_exponent=float("nan"))
    with pytest.raises(ParameterError, match="radius"):
        PowerLawWheelScaling()(-0.3, WheelProperties(0.3, 2.0, 0.06, 0.12))
    with pytest.raises(ParameterError, match="correct_front_frame"):
        DesignRules(correct_front_frame="yes")


@pytest.mark.parametrize("name, value, word", [("mB", 1e300, "beyond"), ("xB", -1e6, "beyond"),
                                               ("w", 1e-300, "below"), ("mH", 2e5, "beyond"),
                                               ("IBxx", 1e300, "positive definite")])
def test_columns_apply_the_records_bounds(name, value, word):
    # the vectorised build refuses what BicycleParameters refuses, with its message
    # and the first such design (a 1e300 kg level used to reach the solver)
    from bikemodel.design import build_parameter_columns

    base = BicycleParameters.benchmark()
    with pytest.raises(ParameterError) as record:
        base.replace(**{name: value})
    col = np.array([getattr(base, name), value, value])
    with pytest.raises(ParameterError, match=word) as columns:
        build_parameter_columns(base, {name: col}, first_index=10, item="run",
                                rules=DesignRules(correct_front_frame=False))
    text = str(columns.value)
    assert repr(name) in text and text.endswith(" in run 11 (and 1 more)")
    if name != "IBxx":  # the record also prints the principal moments of a frame
        assert text == f"{record.value} in run 11 (and 1 more)"
    else:
        assert word in str(record.value)


def test_compliance_columns_apply_the_records_bounds():
    from bikemodel.design import check_compliance_columns
    from bikemodel.parameters import Compliance

    check_compliance_columns(np.array([2000.0, 5000.0]), 20.0, 0.1)
    for k, c, h, name in ((1e300, 20.0, 0.1, "k_beta"), (2000.0, -1.0, 0.1, "c_beta"),
                          (2000.0, 20.0, 11.0, "h_W"), (0.0, 20.0, 0.1, "k_beta"),
                          (np.nan, 20.0, 0.1, "k_beta")):
        with pytest.raises(ParameterError) as record:
            Compliance(k, c, h)
        with pytest.raises(ParameterError, match=f"'{name}'.*in design 1$"):
            check_compliance_columns(np.array([2000.0, k]), np.array([20.0, c]), np.array([0.1, h]))
        assert str(record.value).split(" ")[:3] == ["compliance", "parameter", f"'{name}'"]
