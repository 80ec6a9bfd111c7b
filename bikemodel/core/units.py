"""Unit tables and gravity constants shared by both packages (SI inside).

Each table maps a unit name accepted in an input file to its factor to the SI unit.
"""

import functools

__all__ = [
    "ACCELERATION_UNITS",
    "BENCHMARK_GRAVITY",
    "FORCE_UNITS",
    "LENGTH_UNITS",
    "LOAD_UNITS",
    "QUANTITY_DIMENSIONS",
    "STANDARD_GRAVITY",
    "TIME_UNITS",
    "parse_unit",
    "unit_quantity",
]

#: Gravitational acceleration of the benchmark bicycle [m/s^2] (Meijaard et al. 2007).
BENCHMARK_GRAVITY = 9.81
#: Standard gravity [m/s^2] (CGPM 1901): calibrated masses, accelerometers' ``g``.
STANDARD_GRAVITY = 9.80665

#: Newtons per pound-force (exact by definition).
_LBF = 4.4482216152605

#: Force units of a hammer channel, factor to newtons.
FORCE_UNITS: dict[str, float] = {"N": 1.0, "kN": 1e3, "lbf": _LBF}
#: Acceleration units of a response channel, factor to m/s^2 (``g`` is standard gravity).
ACCELERATION_UNITS: dict[str, float] = {
    "m/s^2": 1.0, "m/s**2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "m s^-2": 1.0,
    "g": STANDARD_GRAVITY, "mm/s^2": 1e-3, "mm/s2": 1e-3, "mm/s²": 1e-3,
}
#: Time units of a CSV time column, factor to seconds.
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3}
#: Load units of a static test, factor to newtons (``kgf`` is a mass under standard gravity).
LOAD_UNITS: dict[str, float] = {"N": 1.0, "kN": 1e3, "kgf": STANDARD_GRAVITY, "lbf": _LBF}
#: Length units of a static test's displacement, factor to metres.
LENGTH_UNITS: dict[str, float] = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "in": 0.0254}


# ---------------------------------------------------------------------------------------
# Compound unit expressions ("m/s^2/N", "(m/s**2)/N", "m/(s^2 N)", "1/kg", "g/lbf", ...)
# ---------------------------------------------------------------------------------------
#: Dimensions are exponents of (length, time, force): mechanical units need no more
#: (a mass is a force times a time squared over a length).
Dimensions = tuple[int, int, int]

#: The quantities of vibration tests and their dimensions.
QUANTITY_DIMENSIONS: dict[str, Dimensions] = {
    "displacement": (1, 0, 0), "velocity": (1, -1, 0), "acceleration": (1, -2, 0),
    "force": (0, 0, 1), "time": (0, 1, 0), "frequency": (0, -1, 0),
    "receptance": (1, 0, -1), "mobility": (1, -1, -1), "accelerance": (1, -2, -1),
}

#: Unit symbols: factor to SI and dimensions. ``g``/``G`` is standard gravity (as on every
#: accelerometer data sheet), never a gram; ``lb`` is taken as a pound-force.
_UNIT_SYMBOLS: dict[str, tuple[float, Dimensions]] = {
    **{s: (f, (1, 0, 0)) for s, f in {
        "m": 1.0, "km": 1e3, "cm": 1e-2, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "μm": 1e-6,
        "nm": 1e-9, "in": 0.0254, "inch": 0.0254, "ft": 0.3048, "mil": 2.54e-5}.items()},
    **{s: (f, (0, 1, 0)) for s, f in {
        "s": 1.0, "sec": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "μs": 1e-6}.items()},
    **{s: (f, (0, 0, 1)) for s, f in {
        "N": 1.0, "kN": 1e3, "mN": 1e-3, "lbf": _LBF, "lb": _LBF, "kgf": STANDARD_GRAVITY,
        "dyn": 1e-5}.items()},
    "kg": (1.0, (-1, 2, 1)), "g": (STANDARD_GRAVITY, (1, -2, 0)),
    "G": (STANDARD_GRAVITY, (1, -2, 0)), "Hz": (1.0, (0, -1, 0)),
    "kHz": (1e3, (0, -1, 0)),
}
_SYMBOLS_LONGEST_FIRST = sorted(_UNIT_SYMBOLS, key=len, reverse=True)
_SUPERSCRIPTS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")
_MULTIPLY = " *·.×⋅"


def parse_unit(text: str) -> tuple[float, Dimensions]:
    """Factor to SI and dimensions of a unit expression.

    Products are written with ``*``, ``·``, ``.``, a space or nothing (``Ns^2``);
    each ``/`` divides by the product that follows it (``m/s^2/N`` and ``m/Ns^2`` are
    both m s^-2 N^-1); parentheses group; exponents are ``^2``, ``**2``, ``²``, ``^-1``
    or a digit right after a symbol (``m/s2``). ``1/kg`` is an accelerance.

    Parameters
    ----------
    text : str
        E.g. ``"(m/s^2)/N"``, ``"g/lbf"``, ``"mm/s/N"``, ``"m s^-2 N^-1"``.

    Returns
    -------
    factor : float
        Multiply a value in these units by it to get SI.
    dimensions : tuple of int
        Exponents of (length, time, force).

    Raises
    ------
    ValueError
        The expression is empty, malformed, or names a symbol outside the table.

    Examples
    --------
    >>> parse_unit("g/lbf")[1] == QUANTITY_DIMENSIONS["accelerance"]
    True
    """
    s = str(text).strip().translate(_SUPERSCRIPTS)
    if not s:
        raise ValueError("empty unit")
    if len(s) > 80 or s.count("(") > 8:  # a units field, not a program (and no deep recursion)
        raise ValueError(f"unit {s[:20]!r}... is too long or too deeply nested to be a unit")
    pos = 0

    def peek() -> str:
        return s[pos] if pos < len(s) else ""

    def skip_spaces() -> None:
        nonlocal pos
        while peek() == " ":
            pos += 1

    def exponent() -> int:
        nonlocal pos
        if s.startswith("**", pos):
            pos += 2
        elif peek() == "^":
            pos += 1
        elif not (peek().isdigit() or (peek() == "-" and s[pos + 1:pos + 2].isdigit()
                                       and s[pos - 1:pos] != " ")):
            return 1
        start = pos
        if peek() in "+-":
            pos += 1
        while peek().isdigit():
            pos += 1
        if start == pos or not s[start:pos].lstrip("+-"):
            raise ValueError(f"no exponent after position {start} in {text!r}")
        e = int(s[start:pos])
        if abs(e) > 9:
            raise ValueError(f"exponent {e} in {text!r} is not a unit's")
        return e

    def factor() -> tuple[float, list[int]]:
        nonlocal pos
        skip_spaces()
        if peek() == "(":
            pos += 1
            f, d = expression()
            skip_spaces()
            if peek() != ")":
                raise ValueError(f"unbalanced parentheses in {text!r}")
            pos += 1
        elif peek() == "1" and not s[pos + 1:pos + 2].isdigit():
            pos += 1
            f, d = 1.0, [0, 0, 0]
        else:
            for sym in _SYMBOLS_LONGEST_FIRST:
                if s.startswith(sym, pos):
                    pos += len(sym)
                    f, dims = _UNIT_SYMBOLS[sym]
                    d = list(dims)
                    break
            else:
                raise ValueError(f"unknown unit symbol at {s[pos:pos + 8]!r} in {text!r}")
        e = exponent()
        return f**e, [x * e for x in d]

    def product() -> tuple[float, list[int]]:
        nonlocal pos
        f, d = factor()
        while True:
            skip_spaces()
            c = peek()
            if c and c in _MULTIPLY:
                pos += 1
            elif not c or c in "/)":
                return f, d
            g, e = factor()
            f, d = f * g, [a + b for a, b in zip(d, e, strict=True)]

    def expression() -> tuple[float, list[int]]:
        nonlocal pos
        f, d = product()
        while peek() == "/":
            pos += 1
            g, e = product()
            f, d = f / g, [a - b for a, b in zip(d, e, strict=True)]
        return f, d

    f, d = expression()
    skip_spaces()
    if pos != len(s):
        raise ValueError(f"unexpected {s[pos:pos + 8]!r} in unit {text!r}")
    return f, (d[0], d[1], d[2])


def unit_quantity(text: str, quantities=tuple(QUANTITY_DIMENSIONS)) -> tuple[str, float] | None:
    """The quantity (of ``quantities``) a unit expression measures and its factor to SI.

    None if the expression cannot be parsed or measures none of them (see
    :func:`parse_unit`).

    Examples
    --------
    >>> unit_quantity("m/(s^2 N)")
    ('accelerance', 1.0)
    """
    return _unit_quantity(str(text), tuple(quantities))


@functools.lru_cache(maxsize=512)  # a test file names the same few units on every channel
def _unit_quantity(text: str, quantities: tuple[str, ...]) -> tuple[str, float] | None:
    try:
        factor, dims = parse_unit(text)
    except ValueError:
        return None
    for q in quantities:
        if QUANTITY_DIMENSIONS[q] == dims:
            return q, factor
    return None
