"""Universal File Format (UFF): FRFs, time records, geometry and mode shapes, through pyuff.

The UFF is what modal analysers export (Simcenter Testlab, ME'scope, B&K Connect,
Dewesoft, m+p, ARTeMIS, OROS, HBM catman ...). A file is a sequence of *records*
(datasets) between ``    -1`` delimiter lines; this module reads and writes:

- **58 / 58b** (function at nodal DOF, ASCII or binary): frequency response functions
  (function type 4), auto and cross spectra (2, 3: turned into H1 = G_xf / G_ff), coherence
  (6, attached to the FRF of the same DOF pair) and time responses (1: force and
  acceleration records of a hammer test);
- **15 / 2411** (nodes), **18 / 2420** (coordinate systems), **82** (trace lines), **164**
  (units): the geometry, the local coordinate systems the node directions refer to, the
  mesh lines and the unit system;
- **55** (data at nodes) for mode shapes, written with the geometry so that the shapes open
  in the tools engineers view them in.

Parsing is pyuff's (imported lazily, on first use). pyuff is permissive: it reports every
failure as a bare ``Exception`` without the record number (``read_sets`` of the whole
file), silently returns fewer values than a truncated record declares, pairs delimiter
lines blindly (a record whose closing ``-1`` is lost swallows the next one), and its
writer replaces NaN by 0 in the caller's dictionary. So this module

1. scans the delimiters itself and refuses unpaired ones or text outside records;
2. reads one record at a time, so that any pyuff failure becomes a
   :class:`~modalid.errors.DataError` naming the file and the record (1-based, in file
   order) and its dataset number;
3. checks what pyuff returns: the declared number of values (truncation), the byte count
   of binary records, finite values, an abscissa spacing, increasing abscissae, the DOF
   fields, units it can interpret;
4. never hands NaN to the writer (unmeasured DOF pairs are simply not written), and
   corrects the byte count pyuff writes in the identifier line of complex 58b records.

No way to make pyuff hang was found in its source (2.5): its loops are bounded by the
file's length and it reads the whole file into memory once; a huge file is slow, not
stuck.

Conventions
-----------
- **Frame.** The UFF global frame is taken as the test's frame (no axis is renamed). Node
  coordinates defined in a local system (15/2411 ``def_cs``) and directions measured in a
  local displacement system (``disp_cs``) are transformed to the global frame with the
  cartesian systems of dataset 18, or of dataset 2420 when their rotation is symmetric
  (identity, 180-degree turns: the dataset does not say whether its matrix rows or
  columns are the local axes, and readers differ); other systems are refused.
- **Units.** SI on load. The units label of an axis (records 8-10 of a 58) takes
  precedence (``m/s^2``, ``g``, ``mm/s^2``, ``in/s^2``, ``m/s``, ``mm``, ``N``, ``lbf``,
  ``kN``, ``Hz``, ``rad/s``, ``s``, ``ms``; FRF labels such as ``(m/s^2)/N``, ``g/N`` or
  ``(1/N)*(m/s^2)``); without a label the specific data type (8 displacement,
  11 velocity, 12 acceleration, 13 excitation force) and the factors of dataset 164
  (SI = file value / factor) are used; without a 164 record the file is taken as SI.
  FRFs of different kinds in one file (e.g. accelerance and mobility), different frequency
  axes or two different unit systems (164) are refused as mixed units.
- **Labels.** A node ``12`` becomes point ``"12"``; outputs ``"12:+y"``, inputs
  ``"12+y"``. Files written here keep the original point names (``F03:+y``) in ID line 4
  of each record (``modalid F03:+y/F05+y``), so that a round trip changes no label.

The other modules use :func:`uff_kind`, :func:`load_uff_frf`, :func:`load_uff_test`,
:func:`save_uff_frf`, :func:`save_uff_test`, :func:`save_uff_modes` and
:func:`load_uff_modes`.

References
----------
SDRC / Siemens I-DEAS universal file datasets 15, 18, 55, 58, 82, 164, 2411 (the
University of Cincinnati SDRL copy); pyuff, https://github.com/ladisk/pyuff.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np

from bikemodel.core.fileio import atomic_path
from bikemodel.core.units import unit_quantity

from ..errors import DataError
from ..frf import FRFData, h1
from ..records import AXIS_NAMES, HammerTest, Hit, Measurement, dof_label

__all__ = [
    "UFF_SUFFIXES",
    "UFF_WRITE_SUFFIXES",
    "UFFGeometry",
    "UFFModes",
    "is_uff_path",
    "load_uff_frf",
    "load_uff_geometry",
    "load_uff_modes",
    "load_uff_test",
    "save_uff_frf",
    "save_uff_modes",
    "save_uff_test",
    "uff_kind",
]

#: File suffixes read as UFF (``.unv`` is I-DEAS' name for the same format; ``.ufb`` the
#: name some systems give files of binary 58b records).
UFF_SUFFIXES: tuple[str, ...] = (".uff", ".unv", ".ufb")
#: File suffixes written (ASCII or binary records alike).
UFF_WRITE_SUFFIXES: tuple[str, ...] = (".uff", ".unv")

#: 58 function types and what they are called in messages.
FUNCTION_TYPES: dict[int, str] = {
    0: "general", 1: "time response", 2: "auto spectrum", 3: "cross spectrum",
    4: "frequency response function", 5: "transmissibility", 6: "coherence",
    7: "auto correlation", 8: "cross correlation", 9: "power spectral density",
    10: "energy spectral density", 11: "probability density function", 12: "spectrum",
    13: "cumulative frequency distribution", 14: "peaks valley", 15: "stress/cycles",
    16: "strain/cycles", 17: "orbit", 18: "mode indicator function", 19: "force pattern",
    20: "partial power", 21: "partial coherence", 22: "eigenvalue", 23: "eigenvector",
    24: "shock response spectrum", 25: "finite impulse response filter",
    26: "multiple coherence", 27: "order function",
}
_FRF, _TIME, _AUTO, _CROSS, _COH = 4, 1, 2, 3, 6

#: Specific data types (records 8-11 of a 58) used here.
_DISPLACEMENT, _VELOCITY, _ACCELERATION, _FORCE, _TIME_T, _FREQ_T = 8, 11, 12, 13, 17, 18
_QUANTITY_OF_TYPE = {_DISPLACEMENT: "displacement", _VELOCITY: "velocity",
                     _ACCELERATION: "acceleration", _FORCE: "force"}
_FORM_OF_QUANTITY = {"displacement": "receptance", "velocity": "mobility",
                     "acceleration": "accelerance"}
_QUANTITY_OF_FORM = {form: q for q, form in _FORM_OF_QUANTITY.items()}
_TYPE_OF_FORM = {"receptance": _DISPLACEMENT, "mobility": _VELOCITY,
                 "accelerance": _ACCELERATION}
_SI_LABEL = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "force": "N"}

#: A unit of each quantity, for messages (any spelling is read, see :func:`_unit_of`).
_UNIT_EXAMPLES = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m",
                  "force": "N"}
_ABSCISSA_UNITS = {"frequency": {"Hz": 1.0, "1/s": 1.0, "kHz": 1e3, "rad/s": 1 / (2 * math.pi)},
                   "time": {"s": 1.0, "ms": 1e-3, "sec": 1.0}}
_NONE_LABELS = {"", "NONE", "none", "None"}
_MODALID_TAG = "modalid"
_INPUT_RE = re.compile(r"^(?P<point>.+?)(?P<dir>[+-][xyz])$")
_SPACE_LINE = b" " * 74


def is_uff_path(path: str | os.PathLike, *, writing: bool = False) -> bool:
    """True if ``path`` ends in ``.uff``, ``.unv`` or (read only) ``.ufb``, any case."""
    return Path(path).suffix.lower() in (UFF_WRITE_SUFFIXES if writing else UFF_SUFFIXES)


def _pyuff():
    try:
        import pyuff
    except ImportError:  # pragma: no cover - pyuff is a declared dependency
        raise DataError("reading or writing UFF files needs the 'pyuff' package "
                        "(pip install pyuff)") from None
    return pyuff


# --------------------------------------------------------------------------- scanning

@dataclass(frozen=True)
class _Record:
    """One dataset of a file as pyuff returned it, with where it came from."""

    number: int           # 1-based, in file order
    dataset: int          # 58, 15, ...
    binary: bool
    data: dict[str, Any]

    def where(self, path: Path) -> str:
        kind = f"dataset {self.dataset}{'b' if self.binary else ''}"
        return f"{path}: record {self.number} ({kind})"


def _delimiters(data: bytes) -> list[int]:
    """Offsets of the ``    -1`` delimiter lines, by the rule pyuff uses to pair them."""
    out, n, i = [], len(data), -1
    while True:
        i = data.find(b"    -1", i + 1)
        if i == -1:
            return out
        end = i + 6
        if end == n or data[end] in (10, 13) or (end + 74 <= n and data[end:end + 74]
                                                  == _SPACE_LINE):
            out.append(i)


def _scan(path: Path, data: bytes) -> list[tuple[int, int, bytes]]:
    """The records of a file: (start, end, header line) of each, checked for pairing."""
    tags = _delimiters(data)
    if not tags:
        raise DataError(f"{path}: not a UFF file (no '    -1' delimiter line)")
    if len(tags) % 2:
        start = tags[-1]
        raise DataError(f"{path}: truncated or malformed: the record starting at byte "
                        f"{start} (record {len(tags) // 2 + 1}) has no closing '    -1'")
    blocks = []
    prev_end = 0
    for k in range(0, len(tags), 2):
        s, e = tags[k], tags[k + 1]
        if data[prev_end:s].strip():
            raise DataError(f"{path}: text outside a record before byte {s} (record "
                            f"{k // 2 + 1}): a delimiter is missing or the file is damaged")
        body = data[s:e]
        lines = body.split(b"\n", 2)
        header = lines[1].strip(b"\r") if len(lines) > 1 else b""
        blocks.append((s, e, header))
        prev_end = e + 6
    if data[prev_end:].strip():
        raise DataError(f"{path}: text after the last record (byte {prev_end}): the file is "
                        "truncated or damaged")
    return blocks


def _read_records(path: Path, *, types: Sequence[int] | None = None,
                  header_only: bool = False) -> list[_Record]:
    """Every record of ``path`` (or those of the dataset ``types``), read one at a time;
    ``header_only``: the 58 records without their values (pyuff's option)."""
    p = Path(path)
    from bikemodel.core.fileio import check_input_file

    check_input_file(p, what="UFF file", error=DataError, max_bytes=2**31)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise DataError(f"{p}: cannot be read ({exc})") from None
    blocks = _scan(p, raw)
    dataset_numbers = []
    for k, (_s, _e, header) in enumerate(blocks, start=1):
        m = re.match(rb"^\s*(\d+)(b?)", header)
        if not m:
            raise DataError(f"{p}: record {k}: its second line {header[:20]!r} is not a "
                            "dataset number")
        dataset_numbers.append((int(m.group(1)), bool(m.group(2))))
    pyuff = _pyuff()
    try:
        uff = pyuff.UFF(str(p))
        n_sets = uff.get_n_sets()
    except Exception as exc:  # pyuff raises bare Exceptions  # noqa: BLE001 - pyuff raises bare Exception
        raise DataError(f"{p}: pyuff cannot index the file ({exc})") from None
    if n_sets != len(blocks):
        raise DataError(f"{p}: pyuff finds {n_sets} records where the delimiters give "
                        f"{len(blocks)}; the file is damaged")
    out = []
    for k, (dataset, binary) in enumerate(dataset_numbers, start=1):
        if types is not None and dataset not in types:
            out.append(_Record(k, dataset, binary, {}))
            continue
        where = f"{p}: record {k} (dataset {dataset}{'b' if binary else ''})"
        if dataset not in (15, 18, 55, 58, 82, 151, 164, 2411, 2420):
            out.append(_Record(k, dataset, binary, {}))
            continue
        try:
            d = uff.read_sets(k - 1, header_only=header_only and dataset == 58)
        except Exception as exc:  # noqa: BLE001 - pyuff raises bare Exception
            msg = str(exc) or type(exc).__name__
            raise DataError(f"{where}: cannot be parsed ({msg})") from None
        if not isinstance(d, dict):
            raise DataError(f"{where}: pyuff returned no record")
        out.append(_Record(k, dataset, binary, d))
    return out


# --------------------------------------------------------------------------- units

def _norm_label(label: Any) -> str:
    """An abscissa label or ``NONE`` without blanks (units labels go to the parser)."""
    return str(label if label is not None else "").strip().replace(" ", "")


def _is_none(label: Any) -> bool:
    return _norm_label(label) in _NONE_LABELS


def _unit_of(label: str, quantities: Sequence[str]) -> tuple[str, float] | None:
    """Quantity (of ``quantities``) and SI factor of a units label, any spelling
    (:func:`bikemodel.core.units.unit_quantity`: ``m/s^2``, ``g``, ``in/s**2``, ...)."""
    return unit_quantity(str(label), quantities)


def _frf_label(label: str) -> tuple[str, float, float] | None:
    """``"(m/s^2)/N"`` -> ("acceleration", 1.0, 1.0): the response quantity and the
    numerator and force factors to SI (here one factor for the whole ratio), for any
    spelling of an accelerance, mobility or receptance (``g/lbf``, ``(1/N)*(m/s²)``,
    ``m/(s^2 N)``, ``1/kg``, ...)."""
    found = unit_quantity(str(label), tuple(_FORM_OF_QUANTITY.values()))
    if found is None:
        return None
    form, factor = found
    return _QUANTITY_OF_FORM[form], factor, 1.0


@dataclass(frozen=True)
class _Units:
    """Factors of dataset 164: SI = file value / factor."""

    length: float = 1.0
    force: float = 1.0
    source: str = "no dataset 164: SI assumed"

    def factor(self, quantity: str) -> float:
        """File units -> SI for a quantity with no units label."""
        if quantity == "force":
            return 1.0 / self.force
        return 1.0 / self.length    # displacement, velocity, acceleration: time is in s


def _units(path: Path, records: list[_Record]) -> _Units:
    found = [r for r in records if r.dataset == 164]
    if not found:
        return _Units()
    vals = []
    for r in found:
        d = r.data
        try:
            length, force = float(d["length"]), float(d["force"])
        except (KeyError, TypeError, ValueError):
            raise DataError(f"{r.where(path)}: no length and force factors") from None
        if not (math.isfinite(length) and length > 0 and math.isfinite(force) and force > 0):
            raise DataError(f"{r.where(path)}: unit factors must be positive, got length "
                            f"{length:g}, force {force:g}")
        vals.append((length, force, r))
    l0, f0, r0 = vals[0]
    for length, force, r in vals[1:]:
        if not (math.isclose(length, l0, rel_tol=1e-9) and math.isclose(force, f0, rel_tol=1e-9)):
            raise DataError(f"{r.where(path)}: mixed units: unit system (length factor "
                            f"{length:g}, force factor {force:g}) differs from record "
                            f"{r0.number}'s ({l0:g}, {f0:g})")
    return _Units(l0, f0, f"dataset 164, record {r0.number}: "
                          f"{str(r0.data.get('units_description', '')).strip() or 'units'}")


def _axis_quantity(d: dict, prefix: str, units: _Units, allowed: Sequence[str],
                   where: str, what: str) -> tuple[str, float]:
    """Quantity and SI factor of ordinate record ``prefix`` ("ordinate", "orddenom")."""
    label = d.get(f"{prefix}_axis_units_lab", "NONE")
    spec = int(d.get(f"{prefix}_spec_data_type", 0) or 0)
    if not _is_none(label):
        u = _unit_of(label, allowed)
        if u is None:
            raise DataError(f"{where}: {what} units {str(label).strip()!r} are not supported "
                            f"(a {' or '.join(allowed)} unit such as "
                            f"{', '.join(_UNIT_EXAMPLES[a] for a in allowed)})")
        return u
    q = _QUANTITY_OF_TYPE.get(spec)
    if q is None or q not in allowed:
        raise DataError(f"{where}: {what} has no units label and specific data type {spec} "
                        f"(needs {' or '.join(allowed)})")
    return q, units.factor(q)


def _abscissa(d: dict, where: str, kind: Literal["frequency", "time"]) -> np.ndarray:
    """The abscissa in Hz or s, checked: spacing, finite, increasing, declared length."""
    label = d.get("abscissa_axis_units_lab", "NONE")
    spec = int(d.get("abscissa_spec_data_type", 0) or 0)
    if _is_none(label):
        expect = _FREQ_T if kind == "frequency" else _TIME_T
        if spec not in (expect, 0, 1):
            raise DataError(f"{where}: abscissa of specific data type {spec}, not "
                            f"{kind} ({expect})")
        factor = 1.0
    else:
        s = _norm_label(label)
        table = _ABSCISSA_UNITS[kind]
        if s not in table:
            raise DataError(f"{where}: abscissa units {str(label).strip()!r} are not a "
                            f"{kind} unit ({', '.join(table)})")
        factor = table[s]
    x = np.asarray(d.get("x"), dtype=float)
    if int(d.get("abscissa_spacing", -1)) == 1:
        inc = float(d.get("abscissa_inc", 0.0))
        if not (math.isfinite(inc) and inc > 0):
            raise DataError(f"{where}: even abscissa spacing with increment {inc:g}: the "
                            "record gives no abscissa spacing")
        x = _even_axis(float(d.get("abscissa_min", 0.0)), inc, x.size)
    elif int(d.get("abscissa_spacing", -1)) != 0:
        raise DataError(f"{where}: abscissa spacing field is "
                        f"{d.get('abscissa_spacing')!r}, not 0 (uneven) or 1 (even)")
    if x.ndim != 1 or x.size < 2:
        raise DataError(f"{where}: fewer than 2 abscissa values")
    if not np.all(np.isfinite(x)):
        raise DataError(f"{where}: non-finite abscissa value at line "
                        f"{int(np.argmax(~np.isfinite(x)))}")
    if np.any(np.diff(x) <= 0):
        k = int(np.argmax(np.diff(x) <= 0)) + 1
        raise DataError(f"{where}: abscissa does not increase at value {k} "
                        f"({x[k - 1]:g} -> {x[k]:g})")
    return x * factor


def _ordinate(d: dict, where: str) -> np.ndarray:
    y = np.asarray(d.get("data"))
    n = int(d.get("num_pts", -1))
    x = d.get("x")
    if y.ndim != 1 or x is None or len(x) != y.size:
        raise DataError(f"{where}: abscissa and ordinate lengths differ; the record is damaged")
    if y.size != n:
        # pyuff returns whatever the record holds: fewer values when it is truncated, more
        # when it is damaged; the declared count is the record's own check
        what = "truncated" if y.size < n else "malformed"
        raise DataError(f"{where}: {what}: declares {n} values, holds {y.size}")
    bad = ~np.isfinite(y)
    if bad.any():
        raise DataError(f"{where}: non-finite value at line {int(np.argmax(bad))}")
    return y


# --------------------------------------------------------------------------- geometry

@dataclass(frozen=True)
class _Geometry:
    nodes: dict[int, np.ndarray]          # node -> global coordinates [m]
    disp_cs: dict[int, int]               # node -> displacement coordinate system
    systems: dict[int, tuple[np.ndarray, np.ndarray]]   # cs -> (origin [m], R columns)
    edges: tuple[tuple[int, int], ...]
    present: bool

    def rotation(self, node: int, where: str) -> np.ndarray:
        cs = self.disp_cs.get(node, 0)
        if cs == 0:
            return np.eye(3)
        if cs not in self.systems:
            raise DataError(f"{where}: node {node} measures in coordinate system {cs}, "
                            "which no dataset 18 or 2420 defines")
        return self.systems[cs][1]


def _systems_2420(path: Path, r: _Record, units: _Units) -> dict:
    """The cartesian systems of a dataset 2420 record whose rotation is unambiguous.

    Its 4 x 3 "transformation matrix" (rows 1-3 a rotation, row 4 the origin) is not
    defined further by the dataset's description, and readers disagree: sdynpy takes the
    rows as the local axes in global coordinates, while the LMS Test.Lab export found
    (tests/data/vendor_uff/README.md) only makes sense with the columns. So a system is
    read only when both readings agree, i.e. when its rotation is symmetric (the identity,
    or the 180-degree turns such as x -> -x, z -> -z that test systems often use).
    """
    d = r.data
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    labels = [int(x) for x in d.get("CS_sys_labels", [])]
    types = [int(x) for x in d.get("CS_types", [])]
    mats = list(d.get("CS_matrices", []))
    if not (len(labels) == len(types) == len(mats)):
        raise DataError(f"{r.where(path)}: truncated coordinate system table")
    for cs, ctype, m in zip(labels, types, mats, strict=True):
        m = np.asarray(m, dtype=float)
        if ctype != 0:
            raise DataError(f"{r.where(path)}: coordinate system {cs} is of type {ctype}; "
                            "only cartesian (0) systems are supported")
        if m.shape != (4, 3) or not np.all(np.isfinite(m)):
            raise DataError(f"{r.where(path)}: coordinate system {cs}: its transformation "
                            "matrix is not 4 x 3 finite numbers")
        R = m[:3]
        if not (np.allclose(R.T @ R, np.eye(3), rtol=0, atol=1e-5)
                and np.linalg.det(R) > 0):
            raise DataError(f"{r.where(path)}: coordinate system {cs}: rows 1-3 of its "
                            "transformation matrix are not a rotation")
        if not np.allclose(R, R.T, rtol=0, atol=1e-6):
            raise DataError(f"{r.where(path)}: coordinate system {cs} rotates the axes in a "
                            "way its matrix does not define unambiguously (readers take its "
                            "rows or its columns as the local axes); not supported: use "
                            "dataset 18 or global coordinates")
        if cs in out:
            raise DataError(f"{r.where(path)}: coordinate system {cs} is also defined by "
                            f"record {r.number}")
        out[cs] = (m[3] / units.length, (R + R.T) / 2)
    return out


def _systems(path: Path, records: list[_Record], units: _Units) -> dict:
    systems: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    first: dict[int, int] = {}
    for r in records:
        if r.dataset == 2420:
            for cs, sys_ in _systems_2420(path, r, units).items():
                if cs in systems:
                    raise DataError(f"{r.where(path)}: coordinate system {cs} is also "
                                    f"defined by record {first[cs]}")
                systems[cs], first[cs] = sys_, r.number
            continue
        if r.dataset != 18:
            continue
        d = r.data
        for k, cs in enumerate(np.asarray(d.get("cs_num", []), dtype=float).astype(int)):
            ctype = int(np.asarray(d["cs_type"])[k])
            ref = int(np.asarray(d["ref_cs_num"])[k])
            if ctype != 0:
                raise DataError(f"{r.where(path)}: coordinate system {cs} is of type {ctype}; "
                                "only cartesian (0) systems are supported")
            if ref != 0:
                raise DataError(f"{r.where(path)}: coordinate system {cs} is defined in "
                                f"system {ref}; only systems defined in the global one are "
                                "supported")
            o = np.asarray(d["ref_o"][k], dtype=float)
            ex = np.asarray(d["x_point"][k], dtype=float) - o
            exz = np.asarray(d["xz_point"][k], dtype=float) - o
            ey = np.cross(exz, ex)
            if not (np.linalg.norm(ex) > 0 and np.linalg.norm(ey) > 0):
                raise DataError(f"{r.where(path)}: coordinate system {cs} is degenerate "
                                "(its x point or xz-plane point lies on its origin or x axis)")
            ex, ey = ex / np.linalg.norm(ex), ey / np.linalg.norm(ey)
            if cs in systems:
                raise DataError(f"{r.where(path)}: coordinate system {cs} is also defined by "
                                f"record {first[cs]}")
            systems[cs] = (o / units.length, np.column_stack([ex, ey, np.cross(ex, ey)]))
            first[cs] = r.number
    return systems


def _geometry(path: Path, records: list[_Record], units: _Units) -> _Geometry:
    systems = _systems(path, records, units)
    nodes: dict[int, np.ndarray] = {}
    disp: dict[int, int] = {}
    first: dict[int, int] = {}
    present = False
    for r in records:
        if r.dataset not in (15, 2411):
            continue
        present = True
        d = r.data
        cols = [np.asarray(d.get(k, []), dtype=float)
                for k in ("node_nums", "def_cs", "disp_cs", "x", "y", "z")]
        if len({c.size for c in cols}) != 1:
            raise DataError(f"{r.where(path)}: truncated node table (columns of "
                            f"{sorted({c.size for c in cols})} entries)")
        num, dcs, pcs, x, y, z = cols
        if not np.all(np.isfinite(np.column_stack(cols))):
            raise DataError(f"{r.where(path)}: non-finite node data")
        for k in range(num.size):
            n = int(num[k])
            p = np.array([x[k], y[k], z[k]]) / units.length
            cs = int(dcs[k])
            if cs:
                if cs not in systems:
                    raise DataError(f"{r.where(path)}: node {n} is defined in coordinate "
                                    f"system {cs}, which no dataset 18 or 2420 defines")
                o, R = systems[cs]
                p = o + R @ p
            if n in nodes and not np.allclose(nodes[n], p, rtol=0, atol=1e-9):
                raise DataError(f"{r.where(path)}: node {n} is also defined by record "
                                f"{first[n]} at another position")
            nodes[n] = p
            disp[n] = int(pcs[k])
            first.setdefault(n, r.number)
    edges: list[tuple[int, int]] = []
    for r in records:
        if r.dataset != 82:
            continue
        seq = np.asarray(r.data.get("nodes", []), dtype=float).astype(int)
        for a, b in itertools.pairwise(seq):
            if a > 0 and b > 0 and a != b:
                for n in (a, b):
                    if present and n not in nodes:
                        raise DataError(f"{r.where(path)}: trace line names node {n}, which "
                                        "is not in the geometry")
                edges.append((int(a), int(b)))
    return _Geometry(nodes, disp, systems, tuple(dict.fromkeys(edges)), present)


def _direction(code: int, node: int, geo: _Geometry, where: str, what: str) -> np.ndarray:
    if code == 0:
        raise DataError(f"{where}: {what} direction is 0 (scalar): an FRF needs a "
                        "translational DOF (+-1, +-2, +-3)")
    if abs(code) > 3:
        raise DataError(f"{where}: {what} direction {code} is a rotation; rotational DOFs "
                        "are not supported")
    e = np.zeros(3)
    e[abs(code) - 1] = 1.0 if code > 0 else -1.0
    return geo.rotation(node, where) @ e


def _axis_text(d: np.ndarray) -> str | None:
    k = int(np.argmax(np.abs(d)))
    if abs(abs(d[k]) - 1.0) < 1e-9:
        return ("+" if d[k] > 0 else "-") + AXIS_NAMES[k]
    return None


class _DOF(NamedTuple):
    point: str
    node: int
    direction: np.ndarray
    label: str


def _dof(node: int, code: int, geo: _Geometry, where: str, what: str,
         names: dict[int, str], *, is_input: bool, entity: Any = None) -> _DOF:
    if node <= 0:
        ent = "" if _is_none(entity) else str(entity).strip()
        # some exporters leave the node at 0 and spell the DOF in the entity name
        # (".1.Z-"); no convention for that text is documented, so it is not guessed at
        hint = f" (only the entity name {ent!r}, which is not read as a DOF)" if ent else ""
        raise DataError(f"{where}: {what} node is {node}: the record names no DOF{hint}")
    if geo.present and node not in geo.nodes:
        raise DataError(f"{where}: {what} node {node} is not in the geometry "
                        "(datasets 15/2411)")
    d = _direction(code, node, geo, where, what)
    point = names.get(node, str(node))
    ax = _axis_text(d)
    if ax is None:
        ax = f"{'+' if code > 0 else '-'}{AXIS_NAMES[abs(code) - 1].upper()}cs{geo.disp_cs[node]}"
    if is_input:
        label = f"{point}{ax}"
    else:
        label = dof_label(point, d, ax)
    return _DOF(point, node, d, label)


def _names_from_ids(records: list[_Record]) -> dict[int, str]:
    """Point names stored by :func:`save_uff_frf` in ID line 4 (``modalid OUT/IN``)."""
    names: dict[int, str] = {}
    bad: set[int] = set()
    for r in records:
        if r.dataset != 58:
            continue
        d = r.data
        id4 = str(d.get("id4", "")).strip().split()
        if len(id4) != 2 or id4[0] != _MODALID_TAG or "/" not in id4[1]:
            continue
        out, inp = id4[1].split("/", 1)
        mi = _INPUT_RE.match(inp)
        pairs = [(int(d.get("rsp_node", 0)), out.rsplit(":", 1)[0])]
        if mi:
            pairs.append((int(d.get("ref_node", 0)), mi.group("point")))
        for node, name in pairs:
            if node in names and names[node] != name:
                bad.add(node)
            names.setdefault(node, name)
    if bad or len(set(names.values())) != len(names):
        return {}      # inconsistent: fall back to node numbers everywhere
    return names


class UFFGeometry(NamedTuple):
    """The geometry of a UFF file (datasets 15/2411, 18, 82, 164).

    Attributes
    ----------
    points : dict
        Node number as text -> global (x, y, z) [m].
    edges : tuple of (str, str)
        Mesh lines of the trace lines (82).
    directions : dict
        Node -> 3x3 rotation whose columns are the node's displacement axes in the global
        frame (identity for nodes measured in global axes).
    units : str
        Where the length unit came from (dataset 164, or "SI assumed").
    """

    points: dict[str, tuple[float, float, float]]
    edges: tuple[tuple[str, str], ...]
    directions: dict[str, np.ndarray]
    units: str


def load_uff_geometry(path: str | os.PathLike) -> UFFGeometry:
    """Nodes, displacement axes and mesh lines of a UFF file, in the global frame, SI.

    Raises
    ------
    DataError
        No nodes (15/2411), a local system that is not cartesian, not defined in the
        global one or (2420) not a symmetric rotation, a system no dataset 18 or 2420
        defines or two define, a node defined twice at two places, a trace line naming
        an unknown node.
    """
    p = Path(path)
    records = _read_records(p, types=(15, 18, 82, 164, 2411, 2420))
    units = _units(p, records)
    geo = _geometry(p, records, units)
    if not geo.present:
        raise DataError(f"{p}: holds no nodes (datasets 15/2411)")
    return UFFGeometry({str(n): tuple(map(float, xyz)) for n, xyz in geo.nodes.items()},
                       tuple((str(a), str(b)) for a, b in geo.edges),
                       {str(n): geo.rotation(n, str(p)) for n in geo.nodes}, units.source)


# --------------------------------------------------------------------------- reading FRFs

def _function_types(records: list[_Record]) -> dict[int, list[_Record]]:
    out: dict[int, list[_Record]] = {}
    for r in records:
        if r.dataset == 58:
            out.setdefault(int(r.data.get("func_type", 0)), []).append(r)
    return out


def uff_kind(path: str | os.PathLike) -> Literal["frf", "time"]:
    """What a UFF file holds for :mod:`modalid`: FRFs (or spectra) or time records.

    Raises
    ------
    DataError
        The file is unreadable, or holds neither FRFs, spectra nor time responses (the
        message lists the datasets and function types it does hold).
    """
    p = Path(path)
    records = _read_records(p, types=(58,), header_only=True)
    return _kind(p, records)


def _kind(p: Path, records: list[_Record]) -> Literal["frf", "time"]:
    ft = _function_types(records)
    if _FRF in ft or _CROSS in ft:
        return "frf"
    if _TIME in ft:
        return "time"
    if ft:
        found = ", ".join(f"{FUNCTION_TYPES.get(k, '?')} ({k}) x{len(v)}"
                          for k, v in sorted(ft.items()))
        raise DataError(f"{p}: holds no FRF, cross spectrum or time response (dataset 58 "
                        f"function types: {found}); not supported")
    kinds = sorted({r.dataset for r in records})
    raise DataError(f"{p}: holds no dataset 58 (no measured functions; datasets found: "
                    f"{', '.join(map(str, kinds))})")


def load_uff_frf(path: str | os.PathLike) -> FRFData:
    """FRFs of a UFF file: its 58 FRF records, or H1 from its cross and auto spectra.

    Parameters
    ----------
    path : path-like
        ``.uff`` / ``.unv`` file, ASCII or binary records in any mix.

    Returns
    -------
    FRFData
        Outputs are the response DOFs, inputs the reference DOFs (labels in the module
        docstring), in the order of first appearance; ``H`` in SI (receptance m/N,
        mobility (m/s)/N or accelerance (m/s^2)/N after the file's numerator quantity);
        ``coherence`` from the function-type 6 records when every FRF has one (or from the
        spectra); output coordinates and the mesh from datasets 15/2411 (NaN without
        geometry) and the mesh lines from 82. ``estimator`` is ``"external"``, or ``"H1"``
        when computed from spectra (``H1 = G_xf / G_ff``, Bendat & Piersol 2010, eq. 9.7).

    Raises
    ------
    DataError
        One line naming the file and the record: unreadable or truncated records, a 58
        without abscissa spacing, mixed units or frequency axes, units that cannot be
        interpreted, a DOF that is scalar, rotational or absent from the geometry, a DOF
        pair given twice, or no FRFs at all.
    """
    p = Path(path)
    records = _read_records(p)
    _kind(p, records)
    units = _units(p, records)
    geo = _geometry(p, records, units)
    names = _names_from_ids(records)
    ft = _function_types(records)
    if _FRF in ft:
        pairs, coh_pairs, form, freq, estimator = _frf_records(p, ft, geo, names, units)
    else:
        pairs, coh_pairs, form, freq, estimator = _spectra_records(p, ft, geo, names, units)
    return _assemble(p, records, pairs, coh_pairs, form, freq, estimator, geo, names)


def _dof_pair(d: dict, geo, where: str, names) -> tuple[_DOF, _DOF]:
    """The response and reference DOFs of a 58 record."""
    out = _dof(int(d.get("rsp_node", 0)), int(d.get("rsp_dir", 0)), geo, where, "response",
               names, is_input=False, entity=d.get("rsp_ent_name"))
    inp = _dof(int(d.get("ref_node", 0)), int(d.get("ref_dir", 0)), geo, where, "reference",
               names, is_input=True, entity=d.get("ref_ent_name"))
    return out, inp


def _frf_records(p, ft, geo, names, units):
    pairs: dict[tuple[str, str], tuple[_DOF, _DOF, np.ndarray, _Record]] = {}
    form = freq = None
    first = None
    for r in ft[_FRF]:
        d, where = r.data, r.where(p)
        out, inp = _dof_pair(d, geo, where, names)
        f = _abscissa(d, where, "frequency")
        y = _ordinate(d, where)
        if int(d.get("ord_data_type", 6)) in (2, 4) or not np.iscomplexobj(y):
            # a measured FRF is complex; real ordinates are a magnitude, a real part, or
            # complex pairs stored as reals: none of which can be fitted as an FRF
            raise DataError(f"{where}: FRF with real ordinates (ordinate data type "
                            f"{d.get('ord_data_type')}): only complex FRFs (types 5, 6) are "
                            "supported")
        f = f[:y.size]
        label = d.get("ordinate_axis_units_lab", "NONE")
        compound = None if _is_none(label) else _frf_label(label)
        if compound is not None:
            quantity, fnum, fden = compound
        else:
            quantity, fnum = _axis_quantity(d, "ordinate", units,
                                            ("acceleration", "velocity", "displacement"),
                                            where, "FRF numerator (ordinate)")
            _, fden = _axis_quantity(d, "orddenom", units, ("force",), where,
                                     "FRF denominator (reference)")
        rform = _FORM_OF_QUANTITY[quantity]
        if form is None:
            form, freq, first = rform, f, r
        elif rform != form:
            raise DataError(f"{where}: mixed units: a {rform} FRF ({quantity} over force), "
                            f"but record {first.number} is a {form}")
        elif f.size != freq.size or not np.allclose(f, freq, rtol=1e-9, atol=1e-12):
            raise DataError(f"{where}: mixed units: frequency axis ({f.size} lines, "
                            f"{f[0]:g}-{f[-1]:g} Hz) differs from record {first.number}'s "
                            f"({freq.size} lines, {freq[0]:g}-{freq[-1]:g} Hz)")
        key = (out.label, inp.label)
        if key in pairs:
            raise DataError(f"{where}: FRF {out.label}/{inp.label} is also record "
                            f"{pairs[key][3].number}")
        pairs[key] = (out, inp, np.asarray(y, dtype=complex) * fnum / fden, r)
    coh_pairs: dict[tuple[str, str], np.ndarray] = {}
    for r in ft.get(_COH, []):
        d, where = r.data, r.where(p)
        try:
            out, inp = _dof_pair(d, geo, where, names)
        except DataError:
            continue      # a coherence of something we do not read (e.g. multiple coherence)
        y = np.real(_ordinate(d, where))
        f = _abscissa(d, where, "frequency")[:y.size]
        if f.size != freq.size or not np.allclose(f, freq, rtol=1e-9, atol=1e-12):
            raise DataError(f"{where}: coherence on another frequency axis than the FRFs")
        if np.any((y < -1e-6) | (y > 1 + 1e-6)):
            raise DataError(f"{where}: coherence outside [0, 1]")
        coh_pairs[(out.label, inp.label)] = np.clip(y, 0.0, 1.0)
    return pairs, coh_pairs, form, freq, "external"


def _spectra_records(p, ft, geo, names, units):
    autos: dict[str, tuple[_DOF, np.ndarray, _Record]] = {}
    freq = first = None
    for r in ft.get(_AUTO, []):
        d, where = r.data, r.where(p)
        node, code = int(d.get("rsp_node", 0)), int(d.get("rsp_dir", 0))
        dof = _dof(node, code, geo, where, "response", names, is_input=False,
                   entity=d.get("rsp_ent_name"))
        y = np.real(_ordinate(d, where))
        autos[dof.label] = (dof, y, r)
    pairs = {}
    coh_pairs = {}
    for r in ft[_CROSS]:
        d, where = r.data, r.where(p)
        out, inp = _dof_pair(d, geo, where, names)
        f = _abscissa(d, where, "frequency")
        y = np.asarray(_ordinate(d, where), dtype=complex)
        f = f[:y.size]
        quantity, fnum = _axis_quantity(d, "ordinate", units,
                                        ("acceleration", "velocity", "displacement"),
                                        where, "cross spectrum (response)")
        _, fden = _axis_quantity(d, "orddenom", units, ("force",), where,
                                 "cross spectrum (reference)")
        if freq is None:
            freq, first, form = f, r, _FORM_OF_QUANTITY[quantity]
        elif _FORM_OF_QUANTITY[quantity] != form:
            raise DataError(f"{where}: mixed units: a {quantity} cross spectrum, but record "
                            f"{first.number} is of another quantity")
        elif f.size != freq.size or not np.allclose(f, freq, rtol=1e-9, atol=1e-12):
            raise DataError(f"{where}: mixed units: frequency axis differs from record "
                            f"{first.number}'s")
        ref_key = dof_label(inp.point, inp.direction, None)
        if ref_key not in autos:
            raise DataError(f"{where}: cross spectrum {out.label}/{inp.label} has no auto "
                            f"spectrum of its reference {inp.label} (function type 2) to form "
                            "H1 = G_xf / G_ff")
        G_ff = autos[ref_key][1]
        if G_ff.size != y.size:
            raise DataError(f"{autos[ref_key][2].where(p)}: auto spectrum length differs from "
                            f"record {r.number}'s")
        H = h1(G_ff, y) * fnum / fden
        if not np.all(np.isfinite(H)):
            k = int(np.argmax(~np.isfinite(H)))
            raise DataError(f"{autos[ref_key][2].where(p)}: auto spectrum is zero at line "
                            f"{k}; H1 is undefined there")
        key = (out.label, inp.label)
        if key in pairs:
            raise DataError(f"{where}: cross spectrum {out.label}/{inp.label} is also record "
                            f"{pairs[key][3].number}")
        pairs[key] = (out, inp, H, r)
        if out.label in autos:
            G_xx = autos[out.label][1]
            with np.errstate(divide="ignore", invalid="ignore"):
                g = np.abs(y) ** 2 / (G_ff * G_xx)
            coh_pairs[key] = np.clip(np.nan_to_num(g, nan=0.0), 0.0, 1.0)
    return pairs, coh_pairs, form, freq, "H1"


def _processing_from_ids(records: list[_Record]) -> tuple[float | None, str | None]:
    """Estimator and exponential-window time constant that :func:`save_uff_frf` put in ID
    line 5, when every FRF record carries the same ones (the UFF has no field for them; a
    vendor's FRFs are taken as they are, without window correction)."""
    found = set()
    for r in records:
        d = r.data
        if not str(d.get("id4", "")).startswith(_MODALID_TAG + " "):
            return None, None
        kv = dict(item.split("=", 1) for item in str(d.get("id5", "")).split() if "=" in item)
        found.add((kv.get("estimator"), kv.get("exp_window_tau_s")))
    if len(found) != 1:
        return None, None
    est, tau = found.pop()
    try:
        t = None if tau in (None, "none") else float(tau)
    except ValueError:
        t = None
    return (t if t is not None and math.isfinite(t) and t > 0 else None), est


def _assemble(p, records, pairs, coh_pairs, form, freq, estimator, geo, names) -> FRFData:
    outs: dict[str, _DOF] = {}
    ins: dict[str, _DOF] = {}
    for out, inp, _H, _r in pairs.values():
        outs.setdefault(out.label, out)
        ins.setdefault(inp.label, inp)
    out_l, in_l = tuple(outs), tuple(ins)
    H = np.full((len(out_l), len(in_l), freq.size), np.nan + 0j)
    have_coh = bool(coh_pairs) and all(k in coh_pairs for k in pairs)
    coh = np.full(H.shape, np.nan) if have_coh else None
    for (o, i), (_out, _inp, h, _r) in pairs.items():
        H[out_l.index(o), in_l.index(i)] = h
        if have_coh:
            coh[out_l.index(o), in_l.index(i)] = coh_pairs[(o, i)]
    coords = np.array([geo.nodes.get(outs[o].node, np.full(3, np.nan)) for o in out_l])
    points = {names.get(n, str(n)): tuple(map(float, xyz)) for n, xyz in geo.nodes.items()}
    edges = tuple((names.get(a, str(a)), names.get(b, str(b))) for a, b in geo.edges)
    if not geo.present:
        edges = ()
    name = p.stem
    for r in records:
        if r.dataset == 151 and str(r.data.get("model_name", "")).strip() not in _NONE_LABELS:
            name = str(r.data["model_name"]).strip()
            break
    tau, est = _processing_from_ids([r for *_x, r in pairs.values()])
    estimator = est or estimator
    try:
        return FRFData(frequency_hz=freq, H=H, coherence=coh, form=form,
                       output_labels=out_l, input_labels=in_l,
                       output_points=tuple(outs[o].point for o in out_l),
                       output_coordinates=coords,
                       output_directions=np.array([outs[o].direction for o in out_l]),
                       exp_window_tau=tau, estimator=estimator, points=points, edges=edges,
                       name=name)
    except DataError as exc:
        raise DataError(f"{p}: {exc}") from None


# --------------------------------------------------------------------------- time records

def load_uff_test(path: str | os.PathLike) -> HammerTest:
    """A raw hammer test from the time-response 58 records of a UFF file.

    A *hit* is a force record (specific data type 13, or a force units label) followed by
    the acceleration records sampled with it (same length, start and step), up to the next
    force record. The force record's response DOF is the hammer DOF; the accelerations are
    grouped by node into measurements (one per node and hammer DOF, hits numbered ``h1``,
    ``h2``... in file order). Every node must be in the geometry (15/2411): the test records
    need coordinates.

    Returns
    -------
    HammerTest
        Force [N] and accelerations [m/s^2]; no full-scale ranges (the UFF has none).

    Raises
    ------
    DataError
        As :func:`load_uff_frf`, and: time records that are neither force nor
        acceleration (e.g. sound pressure), no force record, a response before the first
        force record or sampled differently from its force, no geometry.
    """
    p = Path(path)
    records = _read_records(p)
    if _kind(p, records) != "time":
        raise DataError(f"{p}: holds FRFs, not time records; 'modalid fit' reads it as is")
    units = _units(p, records)
    geo = _geometry(p, records, units)
    names = _names_from_ids(records)
    time_records = _function_types(records)[_TIME]

    def is_force(d: dict) -> bool:
        label = d.get("ordinate_axis_units_lab", "NONE")
        if _is_none(label):
            return int(d.get("ordinate_spec_data_type", 0) or 0) == _FORCE
        return _unit_of(label, ("force",)) is not None

    # the reasons that concern the whole file first: what is not supported, then why
    for r in time_records:
        d = r.data
        if not is_force(d):
            try:
                _axis_quantity(d, "ordinate", units, ("acceleration",), r.where(p), "")
            except DataError:
                what = str(d.get("ordinate_axis_lab", "")).strip() or "response"
                unit = str(d.get("ordinate_axis_units_lab", "")).strip()
                raise DataError(f"{r.where(p)}: time response of {what!r} [{unit}]: only "
                                "force and acceleration records make a hammer test; not "
                                "supported") from None
    if not any(is_force(r.data) for r in time_records):
        raise DataError(f"{p}: {len(time_records)} acceleration time record(s) but no force "
                        "record (specific data type 13 or a force unit): not a hammer test; "
                        "not supported")
    if not geo.present:
        raise DataError(f"{p}: time records without geometry (datasets 15/2411): a hammer "
                        "test needs the coordinates of its points")
    hits: list[dict] = []
    for r in time_records:
        d, where = r.data, r.where(p)
        t = _abscissa(d, where, "time")
        y = np.real(_ordinate(d, where)).astype(float)
        t = t[:y.size]
        node, code = int(d.get("rsp_node", 0)), int(d.get("rsp_dir", 0))
        dt = (t[-1] - t[0]) / (t.size - 1)
        if np.any(np.abs(np.diff(t) - dt) > 1e-6 * dt):
            raise DataError(f"{where}: time record not uniformly sampled")
        if is_force(d):
            _, fac = _axis_quantity(d, "ordinate", units, ("force",), where, "force record")
            exc = _dof(node, code, geo, where, "hammer (response)", names, is_input=True,
                       entity=d.get("rsp_ent_name"))
            hits.append({"exc": exc, "force": y * fac, "t0": float(t[0]), "dt": dt,
                         "n": y.size, "rec": r, "resp": []})
            continue
        _, fac = _axis_quantity(d, "ordinate", units, ("acceleration",), where,
                                "time response")
        if not hits:
            raise DataError(f"{where}: acceleration record before any force record: no "
                            "hammer force to pair it with")
        h = hits[-1]
        if y.size != h["n"] or not math.isclose(dt, h["dt"], rel_tol=1e-9) or \
                not math.isclose(t[0], h["t0"], rel_tol=0, abs_tol=1e-9 * max(1.0, dt)):
            raise DataError(f"{where}: sampled differently from its force record "
                            f"{h['rec'].number} ({y.size} samples every {dt:g} s from "
                            f"{t[0]:g} s, against {h['n']} every {h['dt']:g} s from "
                            f"{h['t0']:g} s)")
        dof = _dof(node, code, geo, where, "response", names, is_input=False,
                   entity=d.get("rsp_ent_name"))
        chan = str(d.get("rsp_ent_name", "")).strip()
        h["resp"].append((dof, chan, y * fac, r))
    groups: dict[tuple[str, str], dict] = {}
    for h in hits:
        if not h["resp"]:
            raise DataError(f"{h['rec'].where(p)}: force record with no acceleration record "
                            "after it")
        by_point: dict[str, list] = {}
        for item in h["resp"]:
            by_point.setdefault(item[0].point, []).append(item)
        for point, items in by_point.items():
            key = (point, h["exc"].label)
            chans = []
            for dof, chan, _y, _r in items:
                ax = _axis_text(dof.direction) or dof.label.split(":", 1)[1]
                chans.append(chan if chan and chan not in _NONE_LABELS else f"a{ax}")
            if len(set(chans)) != len(chans) or {"force", "time"} & set(chans):
                chans = [f"a{k}" for k in range(len(items))]
            g = groups.setdefault(key, {"node": items[0][0].node, "chans": chans,
                                        "dirs": np.array([it[0].direction for it in items]),
                                        "exc": h["exc"], "hits": []})
            if chans != g["chans"] or not np.allclose(g["dirs"], [it[0].direction
                                                                  for it in items]):
                raise DataError(f"{items[0][3].where(p)}: channels at point {point} differ "
                                "from an earlier hit at the same point and hammer DOF")
            hid = f"h{len(g['hits']) + 1}"
            g["hits"].append(Hit(fs=1.0 / h["dt"], force=h["force"],
                                 response=np.array([it[2] for it in items]), t0=h["t0"],
                                 hit_id=hid, source=f"{p} record {h['rec'].number}"))
    measurements = tuple(
        Measurement(point_id=point, coordinates=geo.nodes[g["node"]],
                    channel_names=tuple(g["chans"]), response_directions=g["dirs"],
                    excitation_id=exc_label, excitation_point=g["exc"].point,
                    excitation_direction=g["exc"].direction, hits=tuple(g["hits"]))
        for (point, exc_label), g in groups.items())
    points = {names.get(n, str(n)): xyz for n, xyz in geo.nodes.items()}
    edges = tuple((names.get(a, str(a)), names.get(b, str(b))) for a, b in geo.edges)
    name = p.stem
    for r in records:
        if r.dataset == 151 and str(r.data.get("model_name", "")).strip() not in _NONE_LABELS:
            name = str(r.data["model_name"]).strip()
    return HammerTest(name=name, measurements=measurements, points=points, source=str(p),
                      metadata={"format": "UFF 58 time responses"}, edges=edges)


# --------------------------------------------------------------------------- writing

def _node_numbers(point_ids: Sequence[str]) -> dict[str, int]:
    """Node number of each point: its own number if every id is one, else 1, 2, ..."""
    ids = list(dict.fromkeys(point_ids))
    if ids and all(re.fullmatch(r"[1-9]\d{0,9}", s) for s in ids):
        return {s: int(s) for s in ids}
    return {s: k for k, s in enumerate(ids, start=1)}


def _code(direction: np.ndarray, what: str) -> int:
    ax = _axis_text(np.asarray(direction, dtype=float))
    if ax is None:
        raise DataError(f"{what}: direction {np.round(direction, 4).tolist()} is not along a "
                        "global axis; UFF 58/55 records here are written in global axes only")
    return (AXIS_NAMES.index(ax[1]) + 1) * (1 if ax[0] == "+" else -1)


def _id_line(text: str) -> str:
    text = " ".join(str(text).split())
    return (text or "NONE")[:80]


def _header_sets(name: str, points: dict, edges, numbers: dict[str, int]) -> list[dict]:
    # no dates: the same input writes the same bytes
    sets = [{"type": 151, "model_name": _id_line(name), "description": "NONE",
             "db_app": "modalid", "date_db_created": "NONE", "time_db_created": "NONE",
             "version_db1": "0", "version_db2": "0", "file_type": "0",
             "date_db_saved": "NONE", "time_db_saved": "NONE",
             "program": "modalid (fork2bike)", "date_file_written": "NONE",
             "time_file_written": "NONE"},
            {"type": 164, "units_code": 1, "units_description": "SI", "temp_mode": 2,
             "length": 1.0, "force": 1.0, "temp": 1.0, "temp_offset": 273.15}]
    pts = {pid: xyz for pid, xyz in points.items() if pid in numbers}
    if pts and all(np.all(np.isfinite(v)) for v in pts.values()):
        ids = list(pts)
        sets.append({
            "type": 2411, "node_nums": np.array([numbers[s] for s in ids]),
            "def_cs": np.zeros(len(ids), dtype=int), "disp_cs": np.zeros(len(ids), dtype=int),
            "color": np.ones(len(ids), dtype=int),
            "x": np.array([float(pts[s][0]) for s in ids]),
            "y": np.array([float(pts[s][1]) for s in ids]),
            "z": np.array([float(pts[s][2]) for s in ids])})
        seq: list[int] = []
        trace = 1
        for a, b in edges:
            if a in numbers and b in numbers:
                seq += [0, numbers[a], numbers[b]]
            if len(seq) >= 240:
                sets.append({"type": 82, "trace_num": trace, "color": 1, "id": "mesh",
                             "nodes": np.array(seq)})
                seq, trace = [], trace + 1
        if seq:
            sets.append({"type": 82, "trace_num": trace, "color": 1, "id": "mesh",
                         "nodes": np.array(seq)})
    return sets


def _snap(inc: float) -> float:
    """The abscissa increment an E13.5 field meant: ``1/N`` if it is within the field's
    rounding (6 significant digits) of ``1/N`` for an integer ``N``, else as read.

    Sampling intervals ``1/fs`` and frequency steps ``1/T`` are usually reciprocals of
    integers (1/1024 s, 1/48 Hz) that six digits cannot hold; without this the axis of a
    long record drifts by up to 5e-6 of its span.
    """
    n = round(1.0 / inc)
    if n >= 1 and abs(inc * n - 1.0) <= 6e-6:
        return 1.0 / n
    return inc


def _even_axis(minimum: float, inc: float, n: int) -> np.ndarray:
    """The abscissae of an evenly spaced record: ``min + k snap(inc)``."""
    return minimum + np.arange(n) * _snap(inc)


def _abscissa_fields(x: np.ndarray, *, even_only: bool = False) -> dict:
    """Even spacing when the E13.5 header fields, read back, reproduce every abscissa
    (relative 1e-12), else uneven (each abscissa stored: E13.5 in ASCII, double in binary).
    ``even_only`` writes even spacing regardless (time records: uniform by construction)."""
    x = np.asarray(x, dtype=float)
    mn, inc = float(f"{x[0]:13.5e}"), float(f"{(x[-1] - x[0]) / (x.size - 1):13.5e}")
    back = _even_axis(mn, inc, x.size) if inc > 0 else np.zeros_like(x)
    span = float(np.max(np.abs(x))) or 1.0
    even = even_only or (inc > 0 and np.allclose(back, x, rtol=0, atol=1e-12 * span))
    return {"abscissa_spacing": 1 if even else 0, "abscissa_min": mn,
            "abscissa_inc": inc if even else 0.0}


def _set58(**fields) -> dict:
    """A dataset-58 dictionary for pyuff's writer (which fills no field we rely on)."""
    return {"type": 58, **fields}


def _write_sets(path: Path, sets: list[dict]) -> Path:
    pyuff = _pyuff()
    path = Path(path)
    if path.suffix.lower() not in UFF_WRITE_SUFFIXES:
        raise DataError(f"{path}: UFF files are written as .uff or .unv, not {path.suffix!r}")
    with atomic_path(path) as tmp:
        tmp.unlink()      # pyuff appends
        try:
            pyuff.UFF(str(tmp)).write_sets(sets, mode="overwrite")
        except Exception as exc:  # noqa: BLE001 - pyuff raises bare Exception
            raise DataError(f"{path}: pyuff could not write the file ({exc})") from None
        _fix_58b_byte_counts(tmp)
    return path


def _fix_58b_byte_counts(path: Path) -> None:
    """Correct the byte count of pyuff's complex 58b records in place.

    pyuff (2.5) writes ``n_bytes = 8 num_pts`` in the 58b identifier line even for complex
    or unevenly spaced data, which hold 2 or 3 doubles per point; a reader trusting the
    field would read half the record. The field is a fixed-width I12, so the patch keeps
    every offset.
    """
    data = bytearray(path.read_bytes())
    pos = 0
    changed = False
    while True:
        k = data.find(b"\n    58b", pos)
        if k == -1:
            break
        line_start = k + 1
        line_end = data.index(b"\n", line_start)
        line = bytes(data[line_start:line_end])
        start = line_end + 1
        for _ in range(11):           # the 11 ASCII header lines of a 58b
            start = data.index(b"\n", start) + 1
        rec7 = bytes(data[_nth_line_start(data, line_end + 1, 6):       # record 7
                          _nth_line_start(data, line_end + 1, 7)]).decode("ascii")
        ord_type, num_pts, even = int(rec7[0:10]), int(rec7[10:20]), int(rec7[20:30])
        per_point = (2 if ord_type in (5, 6) else 1) + (0 if even else 1)
        size = 8 if ord_type in (4, 6) else 4
        n_bytes = num_pts * per_point * size
        if data[start + n_bytes:start + n_bytes + 6] != b"    -1":
            raise DataError(f"{path}: pyuff wrote a 58b record whose data do not end where "
                            "its header says")
        field = f"{n_bytes:12d}".encode()
        if line[31:43] != field:
            data[line_start + 31:line_start + 43] = field
            changed = True
        pos = start + n_bytes
    if changed:
        path.write_bytes(bytes(data))


def _nth_line_start(data: bytearray, start: int, n: int) -> int:
    """Offset of the start of the ``n``-th line (0-based) from offset ``start``."""
    for _ in range(n):
        start = data.index(b"\n", start) + 1
    return start


def save_uff_frf(frf: FRFData, path: str | os.PathLike, *, binary: bool = False) -> Path:
    """Write FRFs as UFF 58 records (with units 164, nodes 2411 and trace lines 82), atomically.

    One function-type 4 record per measured (output, input) pair, followed by its
    coherence (function type 6) when ``frf.coherence`` is known; unmeasured pairs are left
    out. Values are SI (dataset 164 code 1) with units labels (``m/s^2``, ``m/s`` or ``m``
    over ``N``, ``Hz``). Nodes are numbered by the point ids when these are all numbers,
    else 1, 2, ... in mesh order; the point names are kept in ID line 4.

    Parameters
    ----------
    frf : FRFData
        Output and input directions must be along the global axes.
    path : path-like
        ``.uff`` or ``.unv``.
    binary : bool
        58b records (IEEE doubles, little-endian on this machine) instead of ASCII
        (E20.12 ordinates, 12 significant digits).

    Returns
    -------
    Path

    Raises
    ------
    DataError
        Another suffix, a direction off the global axes, an input label that does not read
        ``<point><+-axis>``, or an FRF with NaN on some lines only.

    Notes
    -----
    The frequency axis is written evenly spaced when the E13.5 header fields reproduce
    it exactly (e.g. 0.25 Hz steps); otherwise every frequency is stored (exact in binary,
    6 significant digits in ASCII).
    """
    finite = np.isfinite(frf.H)
    partial = finite.any(axis=-1) & ~finite.all(axis=-1)
    if partial.any():
        o, i = (int(x) for x in np.argwhere(partial)[0])
        raise DataError(f"FRF {frf.output_labels[o]}/{frf.input_labels[i]} is not finite on "
                        "every line; leave such lines out (FRFData.band) before writing UFF")
    inputs = []
    for lab in frf.input_labels:
        m = _INPUT_RE.match(lab)
        if not m:
            raise DataError(f"input {lab!r} does not read <point><+-axis> (e.g. F05+y); it "
                            "cannot be a UFF reference DOF")
        d = np.zeros(3)
        d[AXIS_NAMES.index(m.group("dir")[1])] = 1.0 if m.group("dir")[0] == "+" else -1.0
        inputs.append((m.group("point"), d))
    numbers = _node_numbers([*frf.points, *frf.output_points, *(pt for pt, _ in inputs)])
    points = dict(frf.points)
    for pt, c in zip(frf.output_points, frf.output_coordinates, strict=True):
        points.setdefault(pt, tuple(c))
    sets = _header_sets(frf.name or "FRF", points, frf.edges, numbers)
    spec = _TYPE_OF_FORM[frf.form]
    quantity = {v: k for k, v in _FORM_OF_QUANTITY.items()}[frf.form]
    ax = _abscissa_fields(frf.frequency_hz)
    tau = "none" if frf.exp_window_tau is None else f"{frf.exp_window_tau!r}"
    for o, out in enumerate(frf.output_labels):
        rsp_dir = _code(frf.output_directions[o], f"output {out}")
        for i, inp in enumerate(frf.input_labels):
            if not finite[o, i].all():
                continue
            common = dict(
                binary=int(binary), id2=_id_line(frf.name), id3="NONE",
                id4=_id_line(f"{_MODALID_TAG} {out}/{inp}"),
                id5=_id_line(f"estimator={frf.estimator} exp_window_tau_s={tau}"),
                func_id=o * len(frf.input_labels) + i + 1, ver_num=0, load_case_id=0,
                rsp_ent_name=_id_line(frf.output_points[o])[:10],
                rsp_node=numbers[frf.output_points[o]], rsp_dir=rsp_dir,
                ref_ent_name=_id_line(inputs[i][0])[:10], ref_node=numbers[inputs[i][0]],
                ref_dir=_code(inputs[i][1], f"input {inp}"),
                num_pts=frf.frequency_hz.size, z_axis_value=0.0,
                abscissa_spec_data_type=_FREQ_T, abscissa_len_unit_exp=0,
                abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0,
                abscissa_axis_lab="Frequency", abscissa_axis_units_lab="Hz",
                x=np.asarray(frf.frequency_hz, dtype=float), **ax)
            sets.append(_set58(
                id1=_id_line(f"FRF {out}/{inp}"), func_type=_FRF, ord_data_type=6,
                ordinate_spec_data_type=spec, ordinate_len_unit_exp=1,
                ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0,
                ordinate_axis_lab=quantity.capitalize(),
                ordinate_axis_units_lab=_SI_LABEL[quantity],
                orddenom_spec_data_type=_FORCE, orddenom_len_unit_exp=0,
                orddenom_force_unit_exp=1, orddenom_temp_unit_exp=0,
                orddenom_axis_lab="Force", orddenom_axis_units_lab="N",
                z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0,
                z_axis_temp_unit_exp=0, z_axis_axis_lab="NONE", z_axis_axis_units_lab="NONE",
                data=np.array(frf.H[o, i], dtype=complex), **common))
            if frf.coherence is not None and np.all(np.isfinite(frf.coherence[o, i])):
                sets.append(_set58(
                    id1=_id_line(f"Coherence {out}/{inp}"), func_type=_COH, ord_data_type=4,
                    ordinate_spec_data_type=0, ordinate_len_unit_exp=0,
                    ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0,
                    ordinate_axis_lab="Coherence", ordinate_axis_units_lab="NONE",
                    orddenom_spec_data_type=0, orddenom_len_unit_exp=0,
                    orddenom_force_unit_exp=0, orddenom_temp_unit_exp=0,
                    orddenom_axis_lab="NONE", orddenom_axis_units_lab="NONE",
                    z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0,
                    z_axis_temp_unit_exp=0, z_axis_axis_lab="NONE",
                    z_axis_axis_units_lab="NONE",
                    data=np.array(frf.coherence[o, i], dtype=float), **common))
    return _write_sets(Path(path), sets)


def save_uff_test(test: HammerTest, path: str | os.PathLike, *, binary: bool = False) -> Path:
    """Write a raw hammer test as UFF 58 time responses (force, then accelerations, per hit).

    The layout :func:`load_uff_test` reads: per hit one force record (specific data type
    13, ``N``, response DOF = hammer DOF) followed by one acceleration record per channel
    (type 12, ``m/s^2``, reference DOF = hammer DOF), plus units 164, nodes 2411 and trace
    lines 82. Channel names go into the response entity name (10 characters), point names
    into ID line 4. Full-scale ranges are not written (the UFF has no field for them).

    Raises
    ------
    DataError
        Another suffix, directions off the global axes, an excitation id that does not read
        ``<point><+-axis>``, or hits of one measurement sampled differently.
    """
    numbers = _node_numbers([*test.points.index])
    points = {pid: tuple(row) for pid, row in zip(test.points.index,
                                                   test.points.to_numpy(), strict=True)}
    sets = _header_sets(test.name, points, test.edges, numbers)
    func = 0
    for m in test.measurements:
        if not _INPUT_RE.match(m.excitation_id):
            raise DataError(f"excitation {m.excitation_id!r} does not read <point><+-axis>; "
                            "it cannot be written as a UFF DOF")
        ref_dir = _code(m.excitation_direction, f"excitation {m.excitation_id}")
        ref_node = numbers[m.excitation_point]
        for h in m.hits:
            ax = _abscissa_fields(h.time, even_only=True)
            channels = [("force", "Force", _FORCE, "N", ref_node, ref_dir, h.force,
                         f"{m.excitation_point}:{m.excitation_id[len(m.excitation_point):]}")]
            for k, (ch, lab) in enumerate(zip(m.channel_names, m.output_labels, strict=True)):
                channels.append((ch, "Acceleration", _ACCELERATION, "m/s^2",
                                 numbers[m.point_id],
                                 _code(m.response_directions[k], f"channel {ch}"),
                                 h.response[k], lab))
            for ch, qlab, spec, unit, node, code, y, lab in channels:
                func += 1
                sets.append(_set58(
                    binary=int(binary), id1=_id_line(f"{qlab} {m.point_id} {m.excitation_id} "
                                                     f"{h.hit_id}"),
                    id2=_id_line(test.name), id3="NONE",
                    id4=_id_line(f"{_MODALID_TAG} {lab}/{m.excitation_id}"),
                    id5=_id_line(f"hit={h.hit_id}"), func_type=_TIME, func_id=func,
                    ver_num=0, load_case_id=0, rsp_ent_name=ch[:10], rsp_node=node,
                    rsp_dir=code, ref_ent_name=m.excitation_point[:10], ref_node=ref_node,
                    ref_dir=ref_dir, ord_data_type=4, num_pts=y.size, z_axis_value=0.0,
                    abscissa_spec_data_type=_TIME_T, abscissa_len_unit_exp=0,
                    abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0,
                    abscissa_axis_lab="Time", abscissa_axis_units_lab="s",
                    ordinate_spec_data_type=spec, ordinate_len_unit_exp=0,
                    ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0,
                    ordinate_axis_lab=qlab, ordinate_axis_units_lab=unit,
                    orddenom_spec_data_type=0, orddenom_len_unit_exp=0,
                    orddenom_force_unit_exp=0, orddenom_temp_unit_exp=0,
                    orddenom_axis_lab="NONE", orddenom_axis_units_lab="NONE",
                    z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0,
                    z_axis_temp_unit_exp=0, z_axis_axis_lab="NONE",
                    z_axis_axis_units_lab="NONE", x=h.time, data=np.array(y, dtype=float),
                    **ax))
    return _write_sets(Path(path), sets)


# --------------------------------------------------------------------------- mode shapes

class UFFModes(NamedTuple):
    """Mode shapes read from UFF 55 (normal-mode) records.

    Attributes
    ----------
    frequency_hz, damping_ratio : ndarray, shape (n_modes,)
        [Hz], viscous damping ratio [-].
    nodes : tuple of int
        Node numbers, in the order of the first record.
    shapes : ndarray, shape (n_nodes, 3, n_modes)
        Global x, y, z components of each node's motion.
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    nodes: tuple[int, ...]
    shapes: np.ndarray


def save_uff_modes(fit, frf: FRFData, path: str | os.PathLike) -> Path:
    """Write identified mode shapes as UFF 55 normal-mode records, with the geometry.

    Each mode is one dataset 55 (analysis type 2 normal mode, 3-DOF global translation,
    real data): its frequency [Hz] and viscous damping ratio in record 8 and, per node, the
    x, y, z components of the real normalised shape (:func:`modalid.shapes.real_shapes`,
    largest component 1): the shape value of each output DOF times its direction, summed
    per node. Preceded by units 164 (SI), nodes 2411 and trace lines 82 numbered as
    :func:`save_uff_frf` numbers them, so shapes and FRFs written from the same FRFs agree.

    Parameters
    ----------
    fit : ModalFit
        The modes (``output_labels`` must be those of ``frf``).
    frf : FRFData
        The FRFs they were fitted to: points, coordinates and mesh.
    path : path-like
        ``.uff`` or ``.unv``.

    Notes
    -----
    Dataset 55 stores values in E13.5 (6 significant digits), so frequencies, damping
    ratios and shapes round-trip to a relative 5e-6.
    """
    from ..shapes import real_shapes

    if tuple(fit.output_labels) != tuple(frf.output_labels):
        raise DataError("the modal fit and the FRFs have different outputs")
    numbers = _node_numbers([*frf.points, *frf.output_points])
    points = dict(frf.points)
    for pt, c in zip(frf.output_points, frf.output_coordinates, strict=True):
        points.setdefault(pt, tuple(c))
    sets = _header_sets(frf.name or "modes", points, frf.edges, numbers)
    nodes = list(dict.fromkeys(frf.output_points))
    real = real_shapes(fit.shapes)
    dirs = np.asarray(frf.output_directions, dtype=float)
    for r in range(fit.n_modes):
        xyz = np.zeros((len(nodes), 3))
        for j, pt in enumerate(frf.output_points):
            if np.all(np.isfinite(dirs[j])):
                xyz[nodes.index(pt)] += real[j, r] * dirs[j]
        f, z = float(fit.frequency_hz[r]), float(fit.damping_ratio[r])
        sets.append({
            "type": 55, "id1": _id_line(f"{frf.name} mode {r + 1}"),
            "id2": _id_line(f"method={fit.method}"), "id3": "NONE", "id4": "NONE",
            "id5": _id_line(f"mode {r + 1} frequency {f:.6g} Hz"), "model_type": 1,
            "analysis_type": 2, "data_ch": 2, "spec_data_type": 8, "data_type": 2,
            "n_data_per_node": 3, "load_case": 1, "mode_n": r + 1, "freq": f,
            "modal_m": 0.0, "modal_damp_vis": z, "modal_damp_his": 0.0,
            "node_nums": np.array([numbers[pt] for pt in nodes]),
            "r1": xyz[:, 0], "r2": xyz[:, 1], "r3": xyz[:, 2]})
    return _write_sets(Path(path), sets)


def load_uff_modes(path: str | os.PathLike) -> UFFModes:
    """Read the normal-mode 55 records of a UFF file (e.g. one :func:`save_uff_modes` wrote).

    Raises
    ------
    DataError
        No 55 normal-mode records, records on different node sets, or complex/6-DOF data.
    """
    p = Path(path)
    recs = [r for r in _read_records(p, types=(55,)) if r.dataset == 55]
    if not recs:
        raise DataError(f"{p}: holds no dataset 55 (mode shapes)")
    freqs, damps, shapes = [], [], []
    nodes = None
    for r in recs:
        d = r.data
        if int(d.get("analysis_type", 0)) != 2:
            raise DataError(f"{r.where(p)}: analysis type {d.get('analysis_type')} is not a "
                            "normal mode (2); not supported")
        n = tuple(int(x) for x in np.asarray(d["node_nums"]))
        if nodes is None:
            nodes = n
        elif n != nodes:
            raise DataError(f"{r.where(p)}: other nodes than record {recs[0].number}")
        vals = np.column_stack([np.asarray(d[k], dtype=float) for k in ("r1", "r2", "r3")])
        if vals.shape[0] != len(n) or not np.all(np.isfinite(vals)):
            raise DataError(f"{r.where(p)}: truncated or non-finite node values")
        freqs.append(float(d["freq"]))
        damps.append(float(d.get("modal_damp_vis", math.nan)))
        shapes.append(vals)
    return UFFModes(np.array(freqs), np.array(damps), nodes, np.stack(shapes, axis=-1))
