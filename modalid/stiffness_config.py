"""The ``modalid stiffness`` configuration and the identification it runs.

A configuration (TOML, or JSON by suffix; format in ``datasets/stiffness/README.md``)
names the modes, the fork geometry, the inertias (or trifilar-pendulum data) and the
static tests of a fork and a front wheel. :func:`load_config` resolves and validates it
into a :class:`StiffnessConfig`; :func:`compute` runs the chain of sections 2.5-2.7 --
the equivalent bar of the fork (paper eqs. 1-5), the wheel stiffness (eqs. 6-8) and the
equivalent one-degree-of-freedom front assembly (eqs. 14-15, damping eq. 32 or a
measured damping ratio) -- into a :class:`StiffnessReport` listing every intermediate
quantity with its unit and equation number; :func:`format_report` prints it. Relative
paths in a configuration are relative to the configuration file.

This is the bench-to-bicycle bridge: it imports :mod:`bikemodel.parameters` for the
``Compliance`` it produces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from bikemodel.core.config import ConfigTable, checked_float
from bikemodel.core.fileio import read_csv_rows, read_json_object, read_mapping
from bikemodel.core.units import STANDARD_GRAVITY
from bikemodel.errors import InputFileError, ParameterError
from bikemodel.parameters import Compliance, damping_from_stiffness

from . import stiffness as st
from .errors import DataError
from .fourbar import FourBarGeometry, velocity_ratios
from .tolerance import DISTRIBUTIONS, Tolerance

__all__ = [
    "TOLERABLE",
    "ModeChoice",
    "StiffnessConfig",
    "StiffnessReport",
    "compute",
    "format_report",
    "load_config",
    "read_modes_table",
]


# ---------------------------------------------------------------------------------------
# Modes tables (as written by ``modalid fit --out modes.csv``)
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModesTable:
    """Identified modes read from a CSV table.

    Attributes
    ----------
    frequency_hz : tuple of float
        Natural frequencies [Hz], in file order.
    damping_ratio : tuple of float or None
        Viscous damping ratios [-] (``None`` where the table has no such column).
    labels : tuple of str
        Description of each mode ("" where the table has none).
    source : str
        The file.
    """

    frequency_hz: tuple[float, ...]
    damping_ratio: tuple[float | None, ...]
    labels: tuple[str, ...]
    source: str


_LABEL_COLUMNS = ("label", "description", "name", "dominant_direction")


def _cell(p: Path, line: int, row: list[str], j: int, col: str) -> str:
    value = row[j].strip() if j < len(row) else ""
    if value == "":
        raise DataError(f"{p}, line {line}, column {col!r}: missing value")
    return value


def _read_modes_json(p: Path) -> ModesTable:
    if not p.exists():
        raise DataError(f"{p}: no such modes table")
    data = read_json_object(p)
    modes = data.get("modes")
    if not isinstance(modes, list) or not modes:
        raise DataError(f"{p}: expected a non-empty list under the key 'modes'")
    freqs, zetas, labels = [], [], []
    for i, m in enumerate(modes):
        where = f"{p}: modes[{i}]"
        if not isinstance(m, dict):
            raise DataError(f"{where}: must be an object")
        f = m.get("frequency_hz")
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not (
                math.isfinite(f) and f > 0):
            raise DataError(f"{where}.frequency_hz: must be a positive number, not {f!r}")
        z = m.get("damping_ratio")
        if z is not None and (isinstance(z, bool) or not isinstance(z, (int, float))
                              or not 0.0 <= z < 1.0):
            raise DataError(f"{where}.damping_ratio: must be a fraction in [0, 1), not {z!r}")
        label = next((m[k] for k in _LABEL_COLUMNS if isinstance(m.get(k), str)), "")
        freqs.append(float(f))
        zetas.append(None if z is None else float(z))
        labels.append(label)
    return ModesTable(tuple(freqs), tuple(zetas), tuple(labels), str(p))


def read_modes_table(path: str | Path) -> ModesTable:
    """Read a modes table: CSV, or the JSON summary written by ``modalid fit``.

    CSV: columns ``frequency_hz``, optional ``damping_ratio`` (a fraction) and a label
    column, the first of ``label``, ``description``, ``name``, ``dominant_direction``
    present; other columns are ignored; lines starting with ``#`` are comments.
    JSON (``.json`` suffix): an object whose ``"modes"`` is a list of objects with the
    same keys (as :meth:`modalid.fit.ModalFit.to_json_dict` writes).

    Raises
    ------
    DataError
        Missing file or column, a non-numeric or non-positive frequency, a damping ratio
        outside [0, 1): the message names file, line and column.
    """
    p = Path(path)
    if p.suffix.lower() == ".json":
        return _read_modes_json(p)
    rows = read_csv_rows(p, what="modes table", error=DataError)
    if not rows:
        raise DataError(f"{p}: empty modes table (expected a column 'frequency_hz')")
    header_line, header = rows[0]
    names = [h.strip().lower() for h in header]
    if "frequency_hz" not in names:
        raise DataError(f"{p}, line {header_line}: no column 'frequency_hz'")
    jf = names.index("frequency_hz")
    jz = names.index("damping_ratio") if "damping_ratio" in names else None
    jl = next((names.index(c) for c in _LABEL_COLUMNS if c in names), None)
    freqs, zetas, labels = [], [], []
    for line, row in rows[1:]:
        raw = _cell(p, line, row, jf, "frequency_hz")
        try:
            f = float(raw)
        except ValueError:
            raise DataError(f"{p}, line {line}, column 'frequency_hz': {raw!r} is not a "
                            "number") from None
        if not (math.isfinite(f) and f > 0):
            raise DataError(f"{p}, line {line}, column 'frequency_hz': {raw!r} is not a "
                            "positive frequency")
        zeta = None
        if jz is not None:
            raw = _cell(p, line, row, jz, "damping_ratio")
            try:
                zeta = float(raw)
            except ValueError:
                raise DataError(f"{p}, line {line}, column 'damping_ratio': {raw!r} is not a "
                                "number") from None
            if not (0.0 <= zeta < 1.0):
                raise DataError(f"{p}, line {line}, column 'damping_ratio': {raw!r} is not a "
                                "fraction in [0, 1) (write 0.0131 for 1.31 %)")
        freqs.append(f)
        zetas.append(zeta)
        labels.append(row[jl].strip() if jl is not None and jl < len(row) else "")
    if not freqs:
        raise DataError(f"{p}: the modes table has a header but no modes")
    return ModesTable(tuple(freqs), tuple(zetas), tuple(labels), str(p))


# ---------------------------------------------------------------------------------------
# Configuration
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModeChoice:
    """A mode picked for an identification, with where it came from."""

    frequency_hz: float
    damping_ratio: float | None
    origin: str


#: Scalar inputs that may carry a tolerance in a configuration, and their units.
TOLERABLE: Mapping[str, str] = MappingProxyType({
    "I1": "kg m^2", "I2": "kg m^2", "I_G4": "kg m^2", "m4": "kg", "tau21": "-",
    "tau41": "-", "tau_y41": "m/rad", "L": "m", "k_beta_f": "N m/rad", "r_F": "m",
    "I_xx": "kg m^2", "m_F": "kg", "k_beta_w": "N m/rad", "damping_ratio": "-",
    "c_beta": "N m s/rad"})


@dataclass(frozen=True)
class StiffnessConfig:
    """A resolved ``modalid stiffness`` configuration (SI units; see the README).

    Every field that the chosen identifications do not need may be ``None``.
    ``tolerances`` maps the fields of :data:`TOLERABLE` given with a tolerance
    (``I_xx = { value = 0.095, sd = 0.002 }``) to it; :func:`compute` uses the values
    only, :func:`modalid.pipeline_uncertainty.propagate` samples them.
    """

    source: str
    # fork (section 2.5)
    geometry: FourBarGeometry | None
    geometry_origin: str
    tau21: float | None
    tau41: float | None
    tau_y41: float | None
    ratios_origin: str
    I1: float | None
    I2: float | None
    I_G4: float | None
    m4: float | None
    lateral_mode: ModeChoice | None
    fork_static: st.StaticTest | None
    fork_stiffness_from: str
    k_beta_f: float | None
    L: float
    L_origin: str
    # wheel (section 2.6)
    r_F: float
    I_xx: float | None
    trifilar: st.TrifilarResult | None
    diametric_mode: ModeChoice | None
    wheel_static: st.StaticTest | None
    wheel_stiffness_from: str
    k_beta_w: float | None
    m_F: float | None
    # damping (eq. 32 or a ratio)
    damping: str  # "eq32", "ratio" or "given"
    damping_ratio: float | None
    damping_origin: str
    c_beta: float | None
    tolerances: Mapping[str, Tolerance] = field(default_factory=lambda: MappingProxyType({}))


def _parse_tolerance(name: str, key: str, spec: Mapping, *, value_required: bool
                     ) -> tuple[Any, Tolerance]:
    """``{ value = X, sd = S }`` or ``{ value = X, half_width = H }`` -> (X, Tolerance)."""
    if key not in TOLERABLE:
        raise ParameterError(f"{name}: a tolerance is not supported here (only on "
                             f"{', '.join(TOLERABLE)})")
    allowed = {"value", *DISTRIBUTIONS}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise ParameterError(f"{name}: unknown key(s) {', '.join(unknown)} (write "
                             "{ value = X, sd = S } or { value = X, half_width = H })")
    kinds = [k for k in DISTRIBUTIONS if k in spec]
    if len(kinds) != 1:
        raise ParameterError(f"{name}: give exactly one of sd (a standard deviation) and "
                             "half_width (of a uniform distribution)")
    if value_required and "value" not in spec:
        raise ParameterError(f"{name}: missing value (write {{ value = X, "
                             f"{kinds[0]} = ... }})")
    try:
        tol = Tolerance(spec[kinds[0]], DISTRIBUTIONS[kinds[0]])
    except ValueError as exc:
        raise ParameterError(f"{name}: {kinds[0]}: {exc}") from None
    return spec.get("value"), tol


class _Table(ConfigTable):
    """One table of the configuration (:class:`~bikemodel.core.config.ConfigTable`), with
    the configuration's ``{ value, sd }`` tolerances and magnitudes a fork or a wheel
    can have."""

    def __init__(self, data: Any, where: str, source: str, base: Path,
                 tolerances: dict[str, Tolerance] | None = None):
        super().__init__(data, where, source, base, error=ParameterError,
                         table_error=InputFileError)
        #: tolerances found so far, shared by every table of one configuration
        self.tolerances = {} if tolerances is None else tolerances

    def _child(self, data: Any, where: str) -> _Table:
        return _Table(data, where, self.source, self.base, self.tolerances)

    def name(self, key: str) -> str:
        return self.field(key)

    def raw(self, key: str) -> Any:
        self.used.add(key)
        return self.data[key]

    def number(self, key: str, *, required: bool = True, allow_zero: bool = False,
               positive: bool = True) -> float | None:
        if key not in self.data:
            if required:
                raise ParameterError(f"{self.name(key)}: missing")
            return None
        value = self.raw(key)
        if isinstance(value, Mapping):  # a value with its tolerance
            value, self.tolerances[key] = _parse_tolerance(self.name(key), key, value,
                                                           value_required=True)
        v = checked_float(value, f"{self.name(key)}:", ParameterError, positive=positive,
                          allow_zero=allow_zero)
        # Every number of a configuration (inertias, masses, lengths, frequencies, damping
        # ratios) lies far inside these for a fork or a wheel; 1e300 passes a sign check
        # but overflows the stiffness formulas (k = (2 pi f)^2 I ...).
        if v != 0 and not _PLAUSIBLE[0] <= abs(v) <= _PLAUSIBLE[1]:
            raise ParameterError(f"{self.source}: [{self.where}] {key}: {v!r} is beyond any "
                                 f"fork or wheel (magnitude {_PLAUSIBLE[0]:g} to "
                                 f"{_PLAUSIBLE[1]:g} SI units)")
        return v

    def string(self, key: str, allowed: tuple[str, ...] | None = None) -> str | None:
        return super().string(key, None, allowed)

    def path(self, key: str) -> Path | None:
        return self.relative_path(key)

    def derived_tolerance(self, key: str) -> bool:
        """Take ``key = { sd = S }`` (no value): a tolerance on a value derived elsewhere."""
        spec = self.data.get(key)
        if not isinstance(spec, Mapping) or "value" in spec:
            return False
        self.used.add(key)
        _, self.tolerances[key] = _parse_tolerance(self.name(key), key, spec,
                                                   value_required=False)
        return True



#: Magnitudes a number of a stiffness configuration may have [SI].
_PLAUSIBLE = (1e-9, 1e7)


def _read_config_file(path: Path) -> dict[str, Any]:
    """A TOML file, or JSON when the suffix is ``.json``, as a dict."""
    return read_mapping(path, default="toml")


def _mode(table: _Table | None, kind: str) -> ModeChoice | None:
    """A mode given either as ``frequency_hz`` or as a modes table plus a selector."""
    if table is None:
        return None
    if table.has("frequency_hz"):
        if table.has("modes"):
            raise ParameterError(f"{table.name('frequency_hz')}: give either frequency_hz "
                                 "or modes, not both")
        f = table.number("frequency_hz")
        zeta = table.number("damping_ratio", required=False, allow_zero=True)
        table.finish()
        return ModeChoice(f, zeta, f"{kind} mode given in {table.source}")
    modes_path = table.path("modes")
    if modes_path is None:
        raise ParameterError(f"{table.source}: [{table.where}] needs frequency_hz, or modes "
                             "with one of index, near_hz, label")
    selectors = [k for k in ("index", "near_hz", "label") if table.has(k)]
    if len(selectors) != 1:
        raise ParameterError(f"{table.source}: [{table.where}] needs exactly one of index, "
                             f"near_hz, label to pick the {kind} mode from {modes_path}")
    modes = read_modes_table(modes_path)
    key = selectors[0]
    if key == "index":
        idx = table.raw("index")
        if isinstance(idx, bool) or not isinstance(idx, int) or not (
                0 <= idx < len(modes.frequency_hz)):
            raise ParameterError(f"{table.name('index')}: must be an integer from 0 to "
                                 f"{len(modes.frequency_hz) - 1} (row of {modes_path}), "
                                 f"not {idx!r}")
        how = "index"
    elif key == "near_hz":
        target = table.number("near_hz")
        idx = min(range(len(modes.frequency_hz)),
                  key=lambda i: abs(modes.frequency_hz[i] - target))
        how = f"nearest to {target:g} Hz"
    else:
        text = table.string("label")
        hits = [i for i, lab in enumerate(modes.labels) if text.lower() in lab.lower()]
        if len(hits) != 1:
            raise ParameterError(f"{table.name('label')}: {text!r} matches {len(hits)} modes "
                                 f"of {modes_path} (labels: {', '.join(map(repr, modes.labels))})")
        idx = hits[0]
        how = f"label {text!r}"
    table.finish()
    label = f" {modes.labels[idx]!r}" if modes.labels[idx] else ""
    return ModeChoice(modes.frequency_hz[idx], modes.damping_ratio[idx],
                      f"{modes_path}, index {idx}{label}, by {how}")


def _static(table: _Table, key: str) -> st.StaticTest | None:
    p = table.path(key)
    return None if p is None else st.read_static_test(p)


def _choose(table: _Table, key: str, given_key: str, modal: bool, static: bool,
            component: str) -> tuple[str, float | None]:
    """Which identification feeds eqs. 14-15: ``modal``, ``static`` or ``given``."""
    given = table.number(given_key, required=False)
    choice = table.string(key, ("modal", "static", "given"))
    if choice is None:
        choice = "given" if given is not None else ("modal" if modal else "static")
    if choice == "given" and given is None:
        raise ParameterError(f"{table.name(key)}: the {component} stiffness is to be given, "
                             f"but {given_key} is missing")
    if choice != "given" and given is not None:
        raise ParameterError(f"{table.name(given_key)}: given, but {key} = {choice!r}; "
                             f"set {key} = \"given\" to use it")
    if choice == "modal" and not modal:
        raise ParameterError(f"{table.name(key)}: the {component} stiffness is to come from "
                             "its mode, but no mode is given")
    if choice == "static" and not static:
        raise ParameterError(f"{table.name(key)}: the {component} stiffness is to come from "
                             "a static test, but no static_test is given")
    return choice, given


def load_config(path: str | Path) -> StiffnessConfig:
    """Read and validate a ``modalid stiffness`` configuration (TOML, or JSON by suffix).

    Every file it names (geometry, modes tables, static tests) is read and checked here,
    so that :func:`compute` cannot fail on input.

    Raises
    ------
    BikemodelError
        ``InputFileError``, ``ParameterError`` or ``DataError`` naming the file and key.
    """
    p = Path(path)
    source = str(p)
    top = _Table(_read_config_file(p), "top level", source, p.parent)
    fork = top.sub("fork")
    wheel = top.sub("wheel")
    if fork is None or wheel is None:
        raise ParameterError(f"{source}: needs the tables [fork] and [wheel]")
    assembly = top.sub("assembly") or _Table({}, "assembly", source, p.parent)
    top.finish()

    # ---- fork -----------------------------------------------------------------------
    geometry, geometry_origin = None, ""
    if fork.has("geometry"):
        g = fork.raw("geometry")
        if isinstance(g, str):
            gpath = fork.path("geometry")
            geometry = FourBarGeometry.from_mapping(_read_config_file(gpath), source=str(gpath))
            geometry_origin = str(gpath)
        else:
            geometry = FourBarGeometry.from_mapping(g, source=f"{source}: [fork.geometry]")
            geometry_origin = f"[fork.geometry] of {source}"
    # with a geometry, tau21 = { sd = S } (no value) puts a tolerance on its ratio
    derived = {k for k in ("tau21", "tau41", "tau_y41", "L")
               if geometry is not None and fork.derived_tolerance(k)}
    given = [k for k in ("tau21", "tau41", "tau_y41") if fork.has(k) and k not in derived]
    if geometry is not None and given:
        raise ParameterError(f"{fork.name(given[0])}: give either the fork geometry or the "
                             "velocity ratios tau21, tau41, tau_y41, not both")
    if geometry is not None:
        r = velocity_ratios(geometry, 0.0)
        tau21, tau41, tau_y41 = float(r.tau21), float(r.tau41), float(r.tau_y41)
        ratios_origin = "four-bar at theta1 = 0"
    else:
        tau21 = fork.number("tau21", required=False, positive=False)
        tau41 = fork.number("tau41", required=False, positive=False)
        tau_y41 = fork.number("tau_y41", required=False, positive=False)
        ratios_origin = f"given in {source}"
    inertias = {k: fork.number(k, required=False, allow_zero=True)
                for k in ("I1", "I2", "I_G4", "m4")}
    lateral = _mode(fork.sub("lateral_mode"), "fork lateral")
    fork_static = _static(fork, "static_test")
    fork_from, k_f_given = _choose(fork, "stiffness_from", "k_beta_f", lateral is not None,
                                   fork_static is not None, "fork")
    if fork_from == "modal" or lateral is not None:
        missing = [k for k, v in inertias.items() if v is None]
        missing += [k for k, v in (("tau21", tau21), ("tau41", tau41), ("tau_y41", tau_y41))
                    if v is None and geometry is None]
        if missing:
            raise ParameterError(f"{source}: [fork] {', '.join(missing)} missing: eq. 1 needs "
                                 "I1, I2, I_G4, m4 and the velocity ratios (or a geometry)")
    if tau_y41 is None and (fork_static is not None):
        raise ParameterError(f"{source}: [fork] tau_y41 missing: eq. 5 needs it (or a "
                             "geometry)")
    if fork.has("L") and "L" not in derived:
        L = fork.number("L")
        L_origin = f"given in {source}"
    elif geometry is not None:
        L = geometry.blade_span
        L_origin = "1.5 x rocker 1 of the geometry (joint at L/3)"
    else:
        raise ParameterError(f"{fork.name('L')}: missing (blade span, needed by eqs. 14-15 "
                             "when no geometry is given)")
    fork.finish()

    # ---- wheel ----------------------------------------------------------------------
    r_F = wheel.number("r_F")
    trifilar_table = wheel.sub("trifilar")
    trifilar = None
    if trifilar_table is not None:
        if wheel.has("I_xx"):
            raise ParameterError(f"{wheel.name('I_xx')}: give either I_xx or "
                                 "[wheel.trifilar], not both")
        t = trifilar_table
        kwargs = {k: t.number(k) for k in ("period_loaded", "period_empty", "platform_mass",
                                           "object_mass", "radius", "wire_length")}
        kwargs["g"] = t.number("g", required=False) or STANDARD_GRAVITY
        t.finish()
        try:
            trifilar = st.trifilar_object_inertia(**kwargs)
        except ParameterError as exc:
            raise ParameterError(f"{source}: [wheel.trifilar] {exc}") from None
        I_xx = trifilar.inertia
    else:
        I_xx = wheel.number("I_xx", required=False)
    diametric = _mode(wheel.sub("diametric_mode"), "wheel diametric")
    wheel_static = _static(wheel, "static_test")
    wheel_from, k_w_given = _choose(wheel, "stiffness_from", "k_beta_w", diametric is not None,
                                    wheel_static is not None, "wheel")
    if (wheel_from == "modal" or diametric is not None) and I_xx is None:
        raise ParameterError(f"{wheel.name('I_xx')}: missing: eq. 7 needs the diametric "
                             "inertia (I_xx or [wheel.trifilar])")
    m_F = wheel.number("m_F", required=False)
    if m_F is None and trifilar is not None:
        m_F = kwargs["object_mass"]  # the wheel weighed for the trifilar test
    wheel.finish()

    # ---- damping --------------------------------------------------------------------
    options = [k for k in ("damping", "damping_ratio", "damping_mode", "c_beta")
               if assembly.has(k)]
    if len(options) > 1:
        raise ParameterError(f"{source}: [assembly] give only one of {', '.join(options)}")
    damping, zeta, c_beta, damping_origin = "eq32", None, None, "eq. 32"
    if options == ["damping"]:
        assembly.string("damping", ("eq32",))
    elif options == ["damping_ratio"]:
        damping, zeta = "ratio", assembly.number("damping_ratio", allow_zero=True)
        damping_origin = f"damping ratio given in {source}"
    elif options == ["damping_mode"]:
        choice = _mode(assembly.sub("damping_mode"), "damping")
        if choice.damping_ratio is None:
            raise ParameterError(f"{assembly.name('damping_mode')}: the mode has no "
                                 "damping_ratio")
        damping, zeta, damping_origin = "ratio", choice.damping_ratio, choice.origin
    elif options == ["c_beta"]:
        damping, c_beta = "given", assembly.number("c_beta", allow_zero=True)
        damping_origin = f"given in {source}"
    if damping == "ratio":
        if zeta >= 1.0:
            raise ParameterError(f"{source}: [assembly] damping ratio {zeta!r} is not a "
                                 "fraction below 1")
        if m_F is None or I_xx is None:
            raise ParameterError(f"{source}: [wheel] m_F and I_xx (or trifilar) are needed "
                                 "for c_beta from a damping ratio (I_beta = I_xx + m_F h_W^2)")
    assembly.finish()

    return StiffnessConfig(
        source=source, geometry=geometry, geometry_origin=geometry_origin, tau21=tau21,
        tau41=tau41, tau_y41=tau_y41, ratios_origin=ratios_origin, lateral_mode=lateral,
        fork_static=fork_static, fork_stiffness_from=fork_from, k_beta_f=k_f_given,
        L=L, L_origin=L_origin,
        r_F=r_F, I_xx=I_xx, trifilar=trifilar, diametric_mode=diametric,
        wheel_static=wheel_static, wheel_stiffness_from=wheel_from, k_beta_w=k_w_given,
        m_F=m_F,
        damping=damping, damping_ratio=zeta, damping_origin=damping_origin, c_beta=c_beta,
        tolerances=MappingProxyType(dict(top.tolerances)), **inertias)


# ---------------------------------------------------------------------------------------
# Computation
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Quantity:
    """One reported number: symbol, value, unit, equation and where it came from."""

    section: str
    key: str
    symbol: str
    value: float
    unit: str
    equation: str = ""
    note: str = ""


_JSON_KEYS = ("I_star", "k_beta_f", "k_beta_w", "h_W", "k_beta", "c_beta")


@dataclass(frozen=True)
class StiffnessReport:
    """Everything ``modalid stiffness`` computes, in order, and the resulting compliance.

    Attributes
    ----------
    quantities : tuple of Quantity
        Every intermediate and final quantity (keys such as ``I_star``, ``k_beta_f``).
    compliance : bikemodel.parameters.Compliance
        ``k_beta`` [N m/rad], ``c_beta`` [N m s/rad], ``h_W`` [m].
    static_fits : dict of str to StaticFit
        ``"fork"`` and/or ``"wheel"``.
    warnings : tuple of str
    """

    quantities: tuple[Quantity, ...]
    compliance: Compliance
    static_fits: dict[str, st.StaticFit] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    def value(self, key: str) -> float:
        """The value of the quantity ``key``."""
        for q in self.quantities:
            if q.key == key:
                return q.value
        raise KeyError(key)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict: every quantity by key, static fits, warnings."""
        out: dict[str, Any] = dict.fromkeys(_JSON_KEYS)  # null where not computed
        out.update({q.key: q.value for q in self.quantities})
        out["static_tests"] = {
            name: {"source": f.source, "k_y": f.stiffness, "k_y_stderr": f.stiffness_stderr,
                   "intercept": f.intercept, "r_squared": f.r_squared,
                   "n_points": f.n_points, "outliers": list(f.outliers),
                   "monotonic": f.monotonic}
            for name, f in self.static_fits.items()}
        out["compliance"] = self.compliance.to_dict()
        out["warnings"] = list(self.warnings)
        return _finite_or_none(out)


def _finite_or_none(obj: Any) -> Any:
    """Replace NaN/inf by None so the JSON output is standard JSON."""
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite_or_none(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj



def _modal_stiffness(q: list[Quantity], section: str, mode: ModeChoice, inertia: float,
                     mode_name: str, suffix: str, equation: str) -> float:
    """Eq. 3 or 7, ``k = (2 pi f)^2 I``, with the mode's frequency and the stiffness listed
    (``f_fork_lateral``/``k_beta_f_modal`` or ``f_wheel_diametric``/``k_beta_w_modal``)."""
    q.append(Quantity(section, f"f_{mode_name.replace(' ', '_')}", f"f ({mode_name})",
                      mode.frequency_hz, "Hz", "", mode.origin))
    k = st.stiffness_from_frequency(mode.frequency_hz, inertia)
    q.append(Quantity(section, f"k_beta_{suffix}_modal", f"k_beta_{suffix} (modal)", k,
                      "N m/rad", equation))
    return k


def _static_stiffness(q, fits, warnings, section, part, sub, test, convert, eq):
    """Fit a static test of ``part`` ("fork"/"wheel"), report it, return k_beta or None.

    ``convert`` turns the fitted linear stiffness k_y [N/m] into the rotational one
    [N m/rad] (eq. 5 for the fork, eq. 8 for the wheel); a non-positive fit gives None.
    """
    fit = test.fit()
    fits[part] = fit
    warnings.extend(fit.warnings)
    q.append(Quantity(section, f"k_y_{part}", f"k_y ({part}, static)", fit.stiffness, "N/m",
                      "", f"{fit.source}: +/- {fit.stiffness_stderr:.4g} N/m, "
                      f"R^2 = {fit.r_squared:.5f}, {fit.n_points} points"))
    if fit.stiffness <= 0:
        return None
    k = convert(fit.stiffness)
    q.append(Quantity(section, f"k_beta_{sub}_static", f"k_beta_{sub} (static)", k, "N m/rad",
                      eq))
    return k


def _chosen_stiffness(q, section, source, part, sub, choice, candidates):
    """The stiffness of ``part`` from the source chosen in the config, reported."""
    value, eq = candidates[choice]
    if value is None:
        raise ParameterError(f"{source}: [{part}] the static test gives a negative stiffness; "
                             "it cannot be used (stiffness_from = \"static\")")
    q.append(Quantity(section, f"k_beta_{sub}", f"k_beta_{sub}", value, "N m/rad", eq,
                      f"{choice}, used in eqs. 14-15"))
    return value

def compute(config: StiffnessConfig) -> StiffnessReport:
    """Run the identification chain of sections 2.5-2.7 on a resolved configuration."""
    c = config
    q: list[Quantity] = []
    fits: dict[str, st.StaticFit] = {}
    warnings: list[str] = []

    # ---- fork (section 2.5) ----------------------------------------------------------
    S = "Fork (section 2.5: four-bar and equivalent bar)"
    for key, sym, unit in (("tau21", "tau21", "-"), ("tau41", "tau41", "-"),
                           ("tau_y41", "tau_y41", "m/rad")):
        value = getattr(c, key)
        if value is not None:
            q.append(Quantity(S, key, sym, value, unit, "", c.ratios_origin))
    k_f_modal = k_f_static = None
    have_inertia = None not in (c.I1, c.I2, c.I_G4, c.m4, c.tau21, c.tau41, c.tau_y41)
    if have_inertia:
        I_star = st.equivalent_inertia(I1=c.I1, I2=c.I2, I_G4=c.I_G4, m4=c.m4, tau21=c.tau21,
                                       tau41=c.tau41, tau_y41=c.tau_y41)
        q.append(Quantity(S, "I_star", "I*", I_star, "kg m^2", "eq. 1"))
    if c.lateral_mode is not None and have_inertia:
        k_f_modal = _modal_stiffness(q, S, c.lateral_mode, I_star, "fork lateral", "f",
                                     "eq. 3")
    if c.fork_static is not None:
        k_f_static = _static_stiffness(
            q, fits, warnings, S, "fork", "f", c.fork_static,
            lambda k_y: st.fork_stiffness_from_static(k_y, c.tau_y41), "eq. 5")
    k_f = _chosen_stiffness(q, S, c.source, "fork", "f", c.fork_stiffness_from,
                            {"modal": (k_f_modal, "eq. 3"), "static": (k_f_static, "eq. 5"),
                             "given": (c.k_beta_f, "")})
    q.append(Quantity(S, "k_theta", "k_theta", k_f / (1.0 + (c.tau21 or 1.0) ** 2), "N m/rad",
                      "eq. 2", "each blade's lumped spring"))

    # ---- wheel (section 2.6) ---------------------------------------------------------
    S = "Wheel (section 2.6)"
    k_w_modal = k_w_static = None
    if c.trifilar is not None:
        q.append(Quantity(S, "I_platform", "I (empty platform)", c.trifilar.inertia_platform,
                          "kg m^2", "", "trifilar pendulum"))
        q.append(Quantity(S, "I_total", "I (platform + wheel)", c.trifilar.inertia_total,
                          "kg m^2", "", "trifilar pendulum"))
    if c.I_xx is not None:
        q.append(Quantity(S, "I_xx", "I_xx", c.I_xx, "kg m^2", "",
                          "trifilar pendulum" if c.trifilar is not None else
                          f"given in {c.source}"))
    if c.diametric_mode is not None and c.I_xx is not None:
        k_w_modal = _modal_stiffness(q, S, c.diametric_mode, c.I_xx, "wheel diametric", "w",
                                     "eq. 7")
    q.append(Quantity(S, "r_F", "r_F", c.r_F, "m"))
    if c.wheel_static is not None:
        k_w_static = _static_stiffness(
            q, fits, warnings, S, "wheel", "w", c.wheel_static,
            lambda k_y: st.wheel_stiffness_from_static(k_y, c.r_F), "eq. 8")
    k_w = _chosen_stiffness(q, S, c.source, "wheel", "w", c.wheel_stiffness_from,
                            {"modal": (k_w_modal, "eq. 7"), "static": (k_w_static, "eq. 8"),
                             "given": (c.k_beta_w, "")})

    # ---- front assembly (section 2.7) -------------------------------------------------
    S = "Front assembly (section 2.7: equivalent 1-DOF joint)"
    fa = st.front_assembly(k_beta_w=k_w, k_beta_f=k_f, L=c.L, r_F=c.r_F)
    q.append(Quantity(S, "L", "L", c.L, "m", "", c.L_origin))
    q.append(Quantity(S, "lever", "(2/3) L", 2.0 * c.L / 3.0, "m"))
    q.append(Quantity(S, "h_W", "h_W", fa.h_W, "m", "eq. 14"))
    q.append(Quantity(S, "k_beta", "k_beta", fa.k_beta, "N m/rad", "eq. 15"))
    if c.damping == "eq32":
        c_beta = damping_from_stiffness(fa.k_beta)
        q.append(Quantity(S, "c_beta", "c_beta", c_beta, "N m s/rad", "eq. 32",
                          "20 sqrt(k_beta / 2000)"))
        if c.m_F is not None and c.I_xx is not None:
            # What eq. 32 means as a damping ratio of the wheel turning about the joint.
            I_beta = st.deformation_axis_inertia(c.I_xx, c.m_F, fa.h_W)
            q.append(Quantity(S, "I_beta", "I_beta", I_beta, "kg m^2", "",
                              "I_xx + m_F h_W^2, wheel about the equivalent joint"))
            q.append(Quantity(S, "damping_ratio", "zeta (implied)",
                              c_beta / (2.0 * math.sqrt(fa.k_beta * I_beta)), "-", "",
                              "c_beta / (2 sqrt(k_beta I_beta))"))
    elif c.damping == "ratio":
        I_beta = st.deformation_axis_inertia(c.I_xx, c.m_F, fa.h_W)
        q.append(Quantity(S, "m_F", "m_F", c.m_F, "kg"))
        q.append(Quantity(S, "I_beta", "I_beta", I_beta, "kg m^2", "",
                          "I_xx + m_F h_W^2, wheel about the equivalent joint"))
        q.append(Quantity(S, "damping_ratio", "zeta", c.damping_ratio, "-", "", c.damping_origin))
        c_beta = st.damping_from_ratio(c.damping_ratio, k_beta=fa.k_beta, inertia=I_beta)
        q.append(Quantity(S, "c_beta", "c_beta", c_beta, "N m s/rad", "",
                          "2 zeta sqrt(k_beta I_beta)"))
    else:
        c_beta = c.c_beta
        q.append(Quantity(S, "c_beta", "c_beta", c_beta, "N m s/rad", "", c.damping_origin))
    return StiffnessReport(quantities=tuple(q), compliance=fa.compliance(c_beta),
                           static_fits=fits, warnings=tuple(warnings))


def format_report(report: StiffnessReport) -> str:
    """The report as aligned text: symbol, value, unit, equation number, origin."""
    lines: list[str] = []
    section = None
    for qty in report.quantities:
        if qty.section != section:
            section = qty.section
            lines.append(section)
        text = f"  {qty.symbol:<22} = {qty.value:>12.6g}  {qty.unit:<10}"
        if qty.equation:
            text += f" {qty.equation:<7}"
        if qty.note:
            text += f" ({qty.note})"
        lines.append(text.rstrip())
    lines.append("Compliance for bikemodel: " + ", ".join(
        f"{k} = {v:.6g}" for k, v in report.compliance.to_dict().items()))
    return "\n".join(lines)
