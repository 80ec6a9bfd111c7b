"""DAQ export dialects and transducer sensitivities: what a lab's acquisition system writes.

Two things differ from one acquisition system (and one country) to the next:

- **the CSV dialect**: the field delimiter (``,``, ``;`` or a tab) and the decimal mark
  (``.`` or ``,``). A European spreadsheet or DAQ export writes ``;`` with a decimal comma
  (``0,0625;12,5``). :func:`sniff_dialect` finds both from the header and the first rows,
  or takes them as given;
- **channels in volts**: a hammer or accelerometer channel recorded as ``force [V]`` or
  ``ay [mV]`` is converted with the transducer's sensitivity (hammer mV/N, accelerometer
  mV/(m/s^2) or mV/g, from its calibration sheet): ``x_SI = v / S``, with ``v`` in volts and
  ``S`` in volts per SI unit (:func:`channel_factor`). A volt channel without a
  sensitivity is an error naming it.

Used by the CSV and HDF5 readers of :mod:`modalid.formats.hammer` (the README, "DAQ
exports", lists the accepted spellings).
"""

from __future__ import annotations

import csv
import re
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from bikemodel.core.units import (
    ACCELERATION_UNITS,
    FORCE_UNITS,
    STANDARD_GRAVITY,
    unit_quantity,
)

from ..errors import DataError

__all__ = [
    "DECIMALS",
    "DELIMITERS",
    "SENSITIVITY_UNITS",
    "VOLTAGE_UNITS",
    "Dialect",
    "channel_factor",
    "parse_numbers",
    "parse_sensitivity_unit",
    "read_table",
    "read_text",
    "sniff_dialect",
]

#: Field delimiters recognised (and accepted as an option).
DELIMITERS: tuple[str, ...] = (",", ";", "\t")
#: Decimal marks accepted.
DECIMALS: tuple[str, ...] = (".", ",")
#: Voltage units of a raw channel: factor to volts.
VOLTAGE_UNITS: dict[str, float] = {"V": 1.0, "mV": 1e-3}

_LBF = FORCE_UNITS["lbf"]
#: Sensitivity units by channel kind: the factor that turns a value in that unit into
#: volts per SI unit (V/N, V/(m/s^2)).
SENSITIVITY_UNITS: dict[str, dict[str, float]] = {
    "force": {"mV/N": 1e-3, "V/N": 1.0, "mV/kN": 1e-6, "V/kN": 1e-3, "mV/lbf": 1e-3 / _LBF,
              "V/lbf": 1.0 / _LBF},
    "acceleration": {"mV/(m/s^2)": 1e-3, "V/(m/s^2)": 1.0, "mV/g": 1e-3 / STANDARD_GRAVITY,
                     "V/g": 1.0 / STANDARD_GRAVITY},
}
_PHYSICAL = {"force": FORCE_UNITS, "acceleration": ACCELERATION_UNITS}
_NUMBER = re.compile(r"^\s*[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?\s*$")


class Dialect(NamedTuple):
    """A CSV dialect: ``delimiter`` (``","``, ``";"`` or ``"\\t"``) and ``decimal`` mark."""

    delimiter: str
    decimal: str


def read_text(path, where: str | None = None) -> str:
    """A text file as UTF-8 (a byte-order mark is dropped), else Windows-1252.

    DAQ software on Windows often writes ``m/s²`` in the ANSI code page; both readings are
    tried, in that order, so that neither is misread silently (UTF-8 decoding fails on
    such bytes).
    """
    from bikemodel.core.fileio import MAX_TEXT_BYTES, check_input_file

    check_input_file(path, what="file", error=DataError)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_TEXT_BYTES + 1)
        if len(raw) > MAX_TEXT_BYTES:
            raise DataError(f"{where or path}: more than {MAX_TEXT_BYTES} bytes")
    except FileNotFoundError:
        raise DataError(f"{where or path}: no such file") from None
    except OSError as exc:
        raise DataError(f"{where or path}: cannot be read ({exc})") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        return raw.decode("cp1252", errors="replace")


def _fields(line: str, delimiter: str) -> list[str]:
    return next(csv.reader([line], delimiter=delimiter)) if line.strip() else []


def sniff_dialect(lines: Sequence[str], where: str, *, delimiter: str | None = None,
                  decimal: str | None = None) -> Dialect:
    """The delimiter and decimal mark of a CSV table (header then rows), found or checked.

    Parameters
    ----------
    lines : sequence of str
        The header line and a few data rows (about 20 are enough).
    where : str
        File, for messages.
    delimiter, decimal : str, optional
        Given by the user (option or manifest field); validated, not guessed.

    Returns
    -------
    Dialect

    Raises
    ------
    DataError
        An unknown delimiter or decimal mark, the same character for both, or a table whose
        rows do not split into the header's number of fields with any delimiter.

    Notes
    -----
    The delimiter is the one of ``, ; \\t`` that splits the header into the most fields
    (at least two) and every sampled row into the same number. With ``,`` as delimiter the
    decimal mark is ``.``; otherwise it is ``,`` if the numbers of the sampled rows use a
    comma and none a point, else ``.``.
    """
    if delimiter is not None and delimiter not in DELIMITERS:
        raise DataError(f"{where}: delimiter {delimiter!r} is not one of "
                        f"{', '.join(map(repr, DELIMITERS))}")
    if decimal is not None and decimal not in DECIMALS:
        raise DataError(f"{where}: decimal mark {decimal!r} is not '.' or ','")
    rows = [ln for ln in lines if ln.strip()]
    if not rows:
        raise DataError(f"{where}: empty file")
    if delimiter is None:
        best = None
        for cand in DELIMITERS:
            n = len(_fields(rows[0], cand))
            if n < 2 or any(len(_fields(r, cand)) != n for r in rows[1:]):
                continue
            if best is None or n > best[1]:
                best = (cand, n)
        if best is None:
            raise DataError(f"{where}: cannot tell the field delimiter: no one of comma, "
                            "semicolon or tab splits every row into the header's number of "
                            "fields")
        delimiter = best[0]
    if decimal is None:
        if delimiter == ",":
            decimal = "."
        else:
            tokens = [t for r in rows[1:] for t in _fields(r, delimiter) if _NUMBER.match(t)]
            comma = any("," in t for t in tokens)
            point = any("." in t for t in tokens)
            decimal = "," if comma and not point else "."
    if decimal == delimiter:
        raise DataError(f"{where}: the decimal mark and the delimiter are both {decimal!r}")
    return Dialect(delimiter, decimal)


def parse_numbers(text: Sequence[str], decimal: str, where: str) -> np.ndarray:
    """Strings -> floats with the given decimal mark; ``nan``/``inf`` spelled out are kept.

    Raises
    ------
    DataError
        A cell that is empty or not a number (0-based sample index), or a decimal point in
        a file with decimal commas (``1.5`` where ``1,5`` is expected).
    """
    import pandas as pd

    raw = np.asarray(text, dtype=str)
    if decimal == ",":
        has_point = np.char.find(raw, ".") >= 0
        if has_point.any():
            k = int(np.argmax(has_point))
            raise DataError(f"{where}: value at sample {k} is {str(raw[k])!r}: a decimal point in "
                            "a file with decimal commas")
        raw = np.char.replace(raw, ",", ".")
    vals = pd.to_numeric(pd.Series(raw), errors="coerce").to_numpy(dtype=float)
    stripped = np.char.lstrip(np.char.lower(np.char.strip(raw)), "+-")
    literal = np.isin(stripped, ["nan", "inf", "infinity"])
    bad = np.isnan(vals) & ~literal
    if bad.any():
        k = int(np.argmax(bad))
        what = "empty (a shorter column?)" if raw[k].strip() == "" else repr(str(text[k]))
        raise DataError(f"{where}: value at sample {k} is {what}, not a number")
    return vals


def read_table(path, *, delimiter: str | None = None, decimal: str | None = None,
               what: str = "CSV file"):
    """A CSV table as strings with its dialect: ``(pandas.DataFrame of str, Dialect)``.

    The delimiter and decimal mark are found by :func:`sniff_dialect` on the first rows
    unless given. Column names are stripped.

    Raises
    ------
    DataError
        Missing file, undecidable delimiter, or rows the CSV parser cannot split.
    """
    import io

    import pandas as pd

    text = read_text(path)
    lines = text.splitlines()
    dialect = sniff_dialect(lines[:21], str(path), delimiter=delimiter, decimal=decimal)
    try:
        df = pd.read_csv(io.StringIO(text), sep=dialect.delimiter, dtype=str,
                         keep_default_na=False, skipinitialspace=True)
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        msg = " ".join(str(exc).split())
        raise DataError(f"{path}: not a readable {what} ({msg})") from None
    df.columns = [str(c).strip() for c in df.columns]
    return df, dialect


def parse_sensitivity_unit(unit: str, kind: str, where: str) -> float:
    """Factor from a sensitivity unit (``"mV/N"``, ``"mV/g"``, ...) to volts per SI unit.

    Raises
    ------
    DataError
        A unit not in :data:`SENSITIVITY_UNITS` for ``kind`` (the message lists them).
    """
    u = unit.strip().replace("²", "^2").replace(" ", "")
    u = u.replace("m/s2", "m/s^2").replace("ms^-2", "(m/s^2)")
    if u == "mV/m/s^2":
        u = "mV/(m/s^2)"
    if u == "V/m/s^2":
        u = "V/(m/s^2)"
    table = SENSITIVITY_UNITS[kind]
    if u not in table:
        raise DataError(f"{where}: unknown {kind} sensitivity unit {unit!r}; accepted: "
                        f"{', '.join(table)}")
    return table[u]


def channel_factor(unit: str, kind: str, where: str, *, sensitivity: float | None = None,
                   sensitivity_unit: str | None = None) -> float:
    """Factor from a channel's values to SI (N or m/s^2).

    Parameters
    ----------
    unit : str
        The channel's unit: a physical one (``N``, ``kN``, ``lbf``; ``m/s^2``, ``g``, ...) or
        a voltage (``V``, ``mV``).
    kind : {"force", "acceleration"}
    where : str
        File and channel, for messages.
    sensitivity : float, optional
        Transducer sensitivity in ``sensitivity_unit``; required for a voltage channel.
    sensitivity_unit : str, optional
        E.g. ``"mV/N"`` (hammer), ``"mV/(m/s^2)"`` or ``"mV/g"`` (accelerometer).

    Returns
    -------
    float
        Multiply the channel by it: ``volt_factor / (sensitivity * unit_factor)`` for a
        voltage channel, the unit's factor otherwise.

    Raises
    ------
    DataError
        Unknown unit; a voltage channel without a (positive, finite) sensitivity.
    """
    u = unit.strip()
    physical = _PHYSICAL[kind]
    found = unit_quantity(u, (kind,))  # any spelling (m/s^2, ft/s^2, m s^-2, G, ...)
    if found is not None:
        return found[1]
    if u in VOLTAGE_UNITS:
        if sensitivity is None:
            raise DataError(f"{where}: {kind} channel in {u} has no sensitivity: give the "
                            f"transducer's sensitivity ({' or '.join(SENSITIVITY_UNITS[kind])})"
                            " in the manifest or as an HDF5 attribute")
        if not (np.isfinite(sensitivity) and sensitivity > 0):
            raise DataError(f"{where}: sensitivity must be positive and finite, not "
                            f"{sensitivity!r}")
        if sensitivity_unit is None:
            raise DataError(f"{where}: the sensitivity of a {u} channel needs its unit "
                            f"({', '.join(SENSITIVITY_UNITS[kind])})")
        s_si = sensitivity * parse_sensitivity_unit(sensitivity_unit, kind, where)
        return VOLTAGE_UNITS[u] / s_si
    raise DataError(f"{where}: unknown {kind} unit {unit!r}; accepted: "
                    f"{', '.join([*physical, *VOLTAGE_UNITS])} (volts with a sensitivity), "
                    "or any product of m, mm, in, ft, s, N, kN, lbf, g with exponents")
