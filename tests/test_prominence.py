"""Peaks and prominences against scipy.signal.find_peaks on the same curves."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.signal import find_peaks

from modalid.prominence import prominent_peaks


def _scipy(x, p):
    idx, props = find_peaks(x, prominence=p)
    return idx, props["prominences"]


# small integers make plateaus, equal peaks and ties between valleys common
curves = arrays(np.float64, st.integers(0, 60),
                elements=st.integers(-4, 4).map(float))


@settings(max_examples=400, deadline=None)
@given(curves, st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.0, 7.0]))
def test_same_peaks_and_prominences_as_scipy(x, p):
    idx, prom = prominent_peaks(x, p)
    ref_idx, ref_prom = _scipy(x, p)
    np.testing.assert_array_equal(idx, ref_idx)
    np.testing.assert_array_equal(prom, ref_prom)


@pytest.mark.parametrize("seed", range(3))
def test_noisy_hammer_pulses_agree_with_scipy(seed):
    # a half-sine impact, a rebound, and noise: the case find_double_hit meets
    rng = np.random.default_rng(seed)
    t = np.arange(4096) / 4096.0
    x = np.where((t > 0.01) & (t < 0.012), np.sin(np.pi * (t - 0.01) / 0.002), 0.0)
    x += 0.35 * np.where((t > 0.016) & (t < 0.018), np.sin(np.pi * (t - 0.016) / 0.002), 0)
    x = np.abs(x + 0.003 * rng.standard_normal(t.size))
    for p in (0.0, 0.01, 0.2):
        idx, prom = prominent_peaks(x, p)
        ref_idx, ref_prom = _scipy(x, p)
        np.testing.assert_array_equal(idx, ref_idx)
        np.testing.assert_array_equal(prom, ref_prom)
    idx, _ = prominent_peaks(x, 0.2)
    assert idx.size == 2 and idx[0] == np.argmax(x)            # impact and rebound


def test_worked_example():
    #        0  1  2  3  4  5  6  7  8  9
    x = [0, 3, 1, 5, 5, 5, 2, 4, 0, 1]
    idx, prom = prominent_peaks(x)
    # 3 (index 1): left to the start (min 0), right to the 5s (min 1): 3 - max(0, 1)
    # plateau 5 at 3..5 -> index 4: nothing higher, bases 0 and 0: 5
    # 4 at index 7: left to the 5s (min 2), right to the end (min 0): 4 - 2
    np.testing.assert_array_equal(idx, [1, 4, 7])
    np.testing.assert_array_equal(prom, [2.0, 5.0, 2.0])
    assert prominent_peaks(x, 2.5)[0].tolist() == [4]


def test_refuses_non_finite_and_multidimensional_input():
    with pytest.raises(ValueError, match="finite"):
        prominent_peaks([0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="one-dimensional"):
        prominent_peaks(np.zeros((3, 3)))
    assert prominent_peaks([1.0, 2.0])[0].size == 0
