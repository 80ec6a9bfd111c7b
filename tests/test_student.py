"""Student's t quantiles (modalid.student) against scipy.special on the same inputs."""

import math

import numpy as np
import pytest
from scipy import special

from modalid.student import t_cdf, t_quantile

DOFS = [0.5, 1.0, 1.5, 2.0, 2.7, 3.0, 5.0, 7.3, 10.0, 19.6, 30.0, 100.0, 399.0, 401.0, 5e3,
        9999.0, 1e4, 2e4, 1e7]
PROBS = [0.5, 0.6, 0.75, 0.9, 0.95, 0.975, 0.99, 0.995, 0.9995, 0.025, 0.1]


@pytest.mark.parametrize("dof", DOFS)
def test_quantiles_equal_scipy(dof):
    for p in PROBS:
        ours, ref = t_quantile(p, dof), float(special.stdtrit(dof, p))
        assert ours == pytest.approx(ref, rel=1e-12, abs=1e-14), (p, dof)


@pytest.mark.parametrize("dof", [d for d in DOFS if d <= 1e4])
def test_cdf_equals_scipy_and_inverts_the_quantile(dof):
    for t in (-40.0, -3.0, -1.0, -0.1, 0.0, 0.3, 1.0, 2.5, 12.7, 300.0):
        assert t_cdf(t, dof) == pytest.approx(float(special.stdtr(dof, t)), rel=1e-12,
                                              abs=1e-300)
    for p in PROBS:
        assert t_cdf(t_quantile(p, dof), dof) == pytest.approx(p, rel=1e-13)


def test_known_values_and_limits():
    # t_{0.975} for 1, 6 and 20 degrees of freedom (any statistics table): 12.706, 2.447, 2.086
    assert round(t_quantile(0.975, 1), 3) == 12.706
    assert round(t_quantile(0.975, 6), 3) == 2.447
    assert round(t_quantile(0.975, 20), 3) == 2.086
    assert t_quantile(0.975, math.inf) == pytest.approx(1.959963984540054, rel=1e-15)
    assert t_quantile(0.975, 1) == pytest.approx(math.tan(math.pi * 0.475), rel=1e-13)  # Cauchy
    for bad in (0.0, 1.0, -0.1, float("nan")):
        with pytest.raises(ValueError, match="p must lie"):
            t_quantile(bad, 5)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="degrees of freedom"):
            t_quantile(0.9, bad)
    assert np.isfinite(t_quantile(1 - 1e-12, 0.5))
