"""Compound unit expressions (bikemodel.core.units.parse_unit) and their use on load."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from bikemodel.core.units import QUANTITY_DIMENSIONS, parse_unit, unit_quantity

G0, LBF, IN = 9.80665, 4.4482216152605, 0.0254


@pytest.mark.parametrize(("text", "quantity", "factor"), [
    ("(m/s^2)/N", "accelerance", 1.0), ("m/s^2/N", "accelerance", 1.0),
    ("m/(s^2 N)", "accelerance", 1.0), ("m/Ns^2", "accelerance", 1.0),
    ("m/N/s^2", "accelerance", 1.0), ("m s^-2 N^-1", "accelerance", 1.0),
    ("m·s⁻²·N⁻¹", "accelerance", 1.0), ("(m/s**2)/N", "accelerance", 1.0),
    ("m/s2/N", "accelerance", 1.0), ("1/kg", "accelerance", 1.0),
    ("g/N", "accelerance", G0), ("G/N", "accelerance", G0), ("g/lbf", "accelerance", G0 / LBF),
    ("in/s^2/lbf", "accelerance", IN / LBF), ("m/s^2/kN", "accelerance", 1e-3),
    ("mm/s/N", "mobility", 1e-3), ("s/kg", "mobility", 1.0), ("(in/s)/lbf", "mobility", IN / LBF),
    ("um/N", "receptance", 1e-6), ("µm/N", "receptance", 1e-6), ("m/N", "receptance", 1.0),
    ("ft/s^2", "acceleration", 0.3048), ("kgf", "force", G0), ("lbf", "force", LBF),
    ("1/s", "frequency", 1.0), ("kHz", "frequency", 1e3), ("ms", "time", 1e-3),
])
def test_spellings_of_vendors_and_textbooks(text, quantity, factor):
    assert unit_quantity(text) == (quantity, pytest.approx(factor, rel=1e-15))


@pytest.mark.parametrize("text", ["", "m/", "(m/s", "m/s)", "m^", "furlong/N", "mV/N", "m^2",
                                  "kg", "Acceleration/Force", "m/s^3", "(" * 5000 + "m" + ")" * 5000,
                                  "m*" * 5000 + "m", "m^99999999999999999999",
                                  "mm^400/mm^399"])
def test_malformed_or_foreign_units_measure_nothing(text):
    assert unit_quantity(text, ("acceleration", "accelerance", "force", "receptance",
                                "mobility", "velocity", "displacement")) is None


_SYMBOLS = {"m": (1.0, (1, 0, 0)), "mm": (1e-3, (1, 0, 0)), "in": (IN, (1, 0, 0)),
            "s": (1.0, (0, 1, 0)), "ms": (1e-3, (0, 1, 0)), "N": (1.0, (0, 0, 1)),
            "lbf": (LBF, (0, 0, 1)), "kg": (1.0, (-1, 2, 1))}


@given(st.lists(st.tuples(st.sampled_from(sorted(_SYMBOLS)), st.integers(-3, 3)
                          .filter(bool)), min_size=1, max_size=4),
       st.sampled_from([" ", "*", "·"]), st.sampled_from(["^", "**"]))
def test_a_product_written_any_way_has_the_factor_and_dimensions_of_its_parts(
        parts, sep, power):
    # the expected value from the table of parts, not from the parser
    factor, dims = 1.0, np.zeros(3, dtype=int)
    for sym, e in parts:
        f, d = _SYMBOLS[sym]
        factor *= f**e
        dims += e * np.array(d)
    text = sep.join(f"{sym}{power}{e}" if e != 1 else sym for sym, e in parts)
    got_factor, got_dims = parse_unit(text)
    assert got_dims == tuple(int(x) for x in dims)
    assert math.isclose(got_factor, factor, rel_tol=1e-12)
    # the same product as a quotient of its positive and negative parts
    num = [(s, e) for s, e in parts if e > 0]
    den = [(s, -e) for s, e in parts if e < 0]
    if num and den:
        write = (lambda ps: sep.join(f"{s}{power}{e}" if e != 1 else s for s, e in ps))
        quotient = f"({write(num)})/({write(den)})"
        q_factor, q_dims = parse_unit(quotient)
        assert q_dims == got_dims and math.isclose(q_factor, factor, rel_tol=1e-12)


def test_every_quantity_has_distinct_dimensions():
    dims = list(QUANTITY_DIMENSIONS.values())
    assert len(set(dims)) == len(dims)
