"""The one config-table reader and number validator (bikemodel.core.config)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bikemodel.core.config import ConfigTable, checked_float, finite_float
from bikemodel.errors import ParameterError

_REFUSED = [
    (True, "must be a number, not True"), ("0.35", "must be a number, not '0.35'"),
    ([1, 2], "must be a number, not [1, 2]"), (None, "must be a number, not None"),
    (float("nan"), "must be finite, not nan"), (float("inf"), "must be finite, not inf"),
    (10**400, "must be finite, not an integer too large for a float"),
    ("9" * 5000, "must be a number, not '9999999999999999999...(5002 characters)"),
]


@pytest.mark.parametrize(("value", "words"), _REFUSED)
def test_one_validator_refuses_alike_everywhere(value, words):
    with pytest.raises(ParameterError) as e:
        finite_float(value, "x.toml: [fork] L:", ParameterError)
    assert str(e.value) == f"x.toml: [fork] L: {words}"
    # the readers that use it: a bicycle parameter, a stiffness-chain input, a config key
    from bikemodel.parameters import BicycleParameters
    from modalid.stiffness import _number

    with pytest.raises(ParameterError) as e:
        BicycleParameters.benchmark().replace(w=value)
    assert str(e.value).endswith(f"parameter 'w' {words}")
    with pytest.raises(ParameterError) as e:
        _number("I_xx", value)
    assert str(e.value) == f"I_xx: {words}"


def test_sign_checks():
    assert checked_float(0, "a:", ParameterError, allow_zero=True) == 0.0
    with pytest.raises(ParameterError, match="^a: must be positive, not 0$"):
        checked_float(0, "a:", ParameterError)
    with pytest.raises(ParameterError, match="^a: must be non-negative, not -1.5$"):
        checked_float(-1.5, "a:", ParameterError, allow_zero=True)
    assert checked_float(-2, "a:", ParameterError, positive=False) == -2.0


def test_table_reads_typed_values_and_refuses_unknown_keys(tmp_path):
    t = ConfigTable({"a": 2, "s": "x", "sub": {"b": 1.5}, "typo": 0}, "top level", "c.toml",
                    tmp_path, error=ParameterError)
    assert t.number("a") == 2.0 and isinstance(t.number("a"), float)
    assert t.number("missing", 7.0) == 7.0
    with pytest.raises(ParameterError, match=r"^c\.toml: \[top level\] nope: missing$"):
        t.number("nope", required=True)
    assert t.string("s", allowed=("x", "y")) == "x"
    with pytest.raises(ParameterError, match=r"\[top level\] s: must be one of y, z, not 'x'"):
        t.string("s", allowed=("y", "z"))
    sub = t.sub("sub")
    assert sub.where == "sub" and sub.number("b") == 1.5
    sub.finish()
    with pytest.raises(ParameterError, match=r"^c\.toml: \[top level\] unknown key\(s\) typo$"):
        t.finish()
    with pytest.raises(ParameterError, match=r"^c\.toml: \[sub\] must be a table$"):
        ConfigTable([1], "sub", "c.toml", Path("."), error=ParameterError)
