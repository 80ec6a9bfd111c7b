"""Parametric stability studies: the paper's 2^8 campaigns and user-defined designs.

A study is a :class:`StudyDefinition` (factors and levels, base bicycle, design
rules, optional compliance); :func:`run_study` builds every run's bicycle
(:func:`bikemodel.design.build_parameters`), computes its stability indexes with
:func:`bikemodel.stability.analyse_designs` in chunks, and returns a
:class:`StudyResult` whose ``table`` is a :class:`pandas.DataFrame` with one row per
run. :func:`correlation_table`, :func:`effects_table` and :func:`ranking` analyse
it; :func:`bikemodel.studyio.save_study` / :func:`~bikemodel.studyio.load_study` write
and reload it (CSV and HDF5, with the study definition and the package version as
metadata).

The paper's campaigns (Doria et al., section 4 and Table 4)
-----------------------------------------------------------
``rigid``
    the eight factors r_R, r_F, m_H, x_B, z_B, w, c, lambda at Table 4's levels,
    everything else at the benchmark's values (:func:`rigid_campaign`).
``wheel``
    wheel compliance k_beta_w in {2166, 3610} N m/rad (h_W = 0, c_beta by eq. 32)
    replacing the least influential factor of the rigid campaign
    (:func:`least_influential`, :func:`compliance_campaign`).
``assembly``
    front-assembly compliance k_beta in {3013, 5022} N m/rad (h_W = 0.137 m,
    c_beta by eq. 32) in the same place.

Indexes and flags of a run
--------------------------
``weave_speed``, ``capsize_speed`` [m/s], ``stable_range`` = v_c - v_w [m/s] and
``stable_area`` [m/s^2] (area between the speed axis and the real parts of the
weave and capsize eigenvalues from v_w to v_c; see :mod:`bikemodel.stability`).
A run whose weave or capsize speed is not found below ``v_max`` is swept again up
to ``v_extend`` (column ``extended_range``): three rigid runs of the paper's design
have capsize speeds of 10.2-10.9 m/s and would otherwise look never self-stable.
Two flags:

``no_stable_range``
    the run has no self-stable speed below ``v_max`` (weave never stabilises,
    or capsize goes unstable before weave stabilises).
``wobble_unstable``
    with compliance, the wobble mode is unstable somewhere inside the self-stable
    range [v_w, v_c], so the range is not truly self-stable (paper, Figure 22).

How flagged runs enter the statistics
-------------------------------------
With ``flagged="include"`` (the default) every run counts, so the full factorial
stays orthogonal and the effects stay exact: a run with no self-stable range has
``stable_range = stable_area = 0`` (no self-stable speed is the true value of the
index, not a missing one), and a weave or capsize speed not found below ``v_max``
is NaN and is left out of that index's statistics only. A wobble-flagged run keeps
its weave-capsize indexes. With ``flagged="exclude"`` flagged runs are dropped from
every index's statistics; the design is then no longer orthogonal and effects are
least-squares estimates. Flag counts are reported with every ranking.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .core.fileio import read_mapping
from .core.version import __version__
from .design import DesignRules, PowerLawWheelScaling, build_parameters
from .errors import InputFileError, ParameterError
from .factorial import (
    EffectsResult,
    correlation,
    effects,
    fractional_factorial,
    full_factorial,
    random_design,
)
from .parameters import BicycleParameters, Compliance, damping_from_stiffness, load_parameters

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "CAMPAIGNS",
    "CRITERIA",
    "FACTOR_NAMES",
    "FLAGS",
    "INDEXES",
    "TABLE4_RIGID",
    "Factor",
    "StudyDefinition",
    "StudyResult",
    "compliance_campaign",
    "correlation_table",
    "effects_table",
    "least_influential",
    "load_study_file",
    "ranking",
    "rigid_campaign",
    "run_campaigns",
    "run_study",
    "study_from_dict",
    "unit_of",
]

#: Stability indexes of a run, in the order of Figures 19-21.
INDEXES: tuple[str, ...] = ("weave_speed", "capsize_speed", "stable_range", "stable_area")
#: Flags of a run (see module notes).
FLAGS: tuple[str, ...] = ("no_stable_range", "wobble_unstable")
_BOOLS = (*FLAGS, "extended_range")
#: Built-in campaign names; ``all`` runs the three in order.
CAMPAIGNS: tuple[str, ...] = ("rigid", "wheel", "assembly")

INDEX_UNITS = {
    "weave_speed": "m/s", "capsize_speed": "m/s", "stable_range": "m/s", "stable_area": "m/s^2",
}
_LENGTHS = {"w", "c", "rR", "rF", "xB", "zB", "xH", "zH"}
_MASSES = {"mR", "mF", "mB", "mH"}
_PARAM_NAMES = tuple(BicycleParameters.__dataclass_fields__)
#: Names a factor may have: the 25 benchmark parameters and the compliance stiffness.
FACTOR_NAMES: tuple[str, ...] = (*_PARAM_NAMES, "k_beta")

#: Table 4 of the paper: (name, the paper's symbol, low, high). The symbol is only for
#: reading this table against the paper: files, console and figures name a factor by its
#: name (figures typeset it, e.g. ``lam`` as λ).
TABLE4_RIGID: tuple[tuple[str, str, float, float], ...] = (
    ("rR", "r_R", 0.254, 0.356),
    ("rF", "r_F", 0.305, 0.368),
    ("mH", "m_H", 3.0, 5.0),
    ("xB", "x_B", 0.2, 0.4),
    ("zB", "z_B", -0.75, -1.05),
    ("w", "w", 0.80, 1.24),
    ("c", "c", 0.05, 0.11),
    ("lam", "lambda", math.pi / 12, 7 * math.pi / 60),
)
#: Table 4's compliance factors: (the paper's symbol, low, high, h_W [m]); the factor is
#: named ``k_beta`` in both campaigns (the wheel's k_beta_w is a k_beta with h_W = 0).
TABLE4_COMPLIANCE = {
    "wheel": ("k_beta_w", 2166.0, 3610.0, 0.0),
    "assembly": ("k_beta", 3013.0, 5022.0, 0.137),
}


def unit_of(name: str) -> str:
    """SI unit of a factor or index name."""
    if name in INDEX_UNITS:
        return INDEX_UNITS[name]
    if name in _LENGTHS:
        return "m"
    if name == "lam":
        return "rad"
    if name in _MASSES:
        return "kg"
    if name.startswith("I"):
        return "kg m^2"
    if name == "k_beta":
        return "N m/rad"
    return "-"


@dataclass(frozen=True)
class Factor:
    """One factor of a study.

    Parameters
    ----------
    name : str
        A benchmark parameter (``w, c, lam, rR, ...``) or ``"k_beta"`` (the
        compliance stiffness; needs the study's ``compliance``).
    levels : tuple of float
        Two or more distinct levels, SI units (angles in rad).
    label : str
        Display name (default: ``name``).
    """

    name: str
    levels: tuple[float, ...]
    label: str = ""

    def __post_init__(self) -> None:
        if self.name not in FACTOR_NAMES:
            raise ParameterError(
                f"unknown factor {self.name!r}; factors are benchmark parameters "
                f"({', '.join(_PARAM_NAMES)}) or 'k_beta'"
            )
        try:
            lv = tuple(float(x) for x in self.levels)
        except (TypeError, ValueError):
            raise ParameterError(
                f"factor {self.name!r}: levels must be numbers, not {self.levels!r}"
            ) from None
        if len(lv) < 2 or len(set(lv)) != len(lv) or not all(math.isfinite(x) for x in lv):
            raise ParameterError(
                f"factor {self.name!r} needs two or more distinct finite levels, not {lv!r}"
            )
        object.__setattr__(self, "levels", lv)
        if not self.label:
            object.__setattr__(self, "label", self.name)


@dataclass(frozen=True)
class StudyDefinition:
    """What a study runs.

    Parameters
    ----------
    name : str
        Identifier, used in file names (letters, digits, ``-`` and ``_``).
    factors : tuple of Factor
        Factors, distinct names.
    base : BicycleParameters
        Values of every parameter that is not a factor (default: the benchmark).
    compliance : Compliance or None
        Front-assembly compliance of every run (``None``: rigid). A ``k_beta``
        factor replaces its stiffness run by run.
    damping : {"eq32", "fixed"}
        With a ``k_beta`` factor, ``"eq32"`` sets ``c_beta = 20 sqrt(k_beta/2000)``
        in every run (paper, eq. 32); ``"fixed"`` keeps ``compliance.c_beta``.
    design : {"full", "fractional", "random"}
        Full factorial (any number of levels), regular two-level fraction with
        ``generators``, or ``n_runs`` uniform random points (``seed``).
    rules : DesignRules
        Wheel scaling and front-frame placement (:mod:`bikemodel.design`).
    v_max, dv : float
        Upper end [m/s] and step [m/s] of the eigenvalue sweep from 0.
    v_extend : float
        Runs whose weave or capsize speed is not found below ``v_max`` are swept
        again up to ``v_extend`` [m/s] (same ``dv``) so that a very stable design is
        not mistaken for one without a self-stable range; column
        ``extended_range`` marks them. ``v_extend <= v_max`` switches this off.
    flagged : {"include", "exclude"}
        How flagged runs enter the statistics (module notes).
    description : str
        Free text.
    replaced : str
        For the compliance campaigns: the rigid factor the compliance replaced.
    """

    name: str
    factors: tuple[Factor, ...]
    base: BicycleParameters = field(default_factory=BicycleParameters.benchmark)
    compliance: Compliance | None = None
    damping: Literal["eq32", "fixed"] = "eq32"
    design: Literal["full", "fractional", "random"] = "full"
    generators: tuple[tuple[int, ...], ...] = ()
    n_runs: int = 0
    seed: int = 0
    rules: DesignRules = field(default_factory=DesignRules)
    v_max: float = 10.0
    dv: float = 0.01
    v_extend: float = 40.0
    flagged: Literal["include", "exclude"] = "include"
    description: str = ""
    replaced: str = ""

    def __post_init__(self) -> None:
        if not self.name or not all(ch.isalnum() or ch in "-_" for ch in self.name):
            raise ParameterError(
                f"study name {self.name!r} must be non-empty letters, digits, '-' or '_'"
            )
        object.__setattr__(self, "factors", tuple(self.factors))
        if not self.factors:
            raise ParameterError(f"study {self.name!r} has no factors")
        names = [f.name for f in self.factors]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ParameterError(f"study {self.name!r}: factor(s) given twice: {', '.join(dup)}")
        if "k_beta" in names and self.compliance is None:
            raise ParameterError(
                f"study {self.name!r}: factor 'k_beta' needs a compliance (h_W at least)"
            )
        _choice("damping", self.damping, ("eq32", "fixed"))
        _choice("design", self.design, ("full", "fractional", "random"))
        _choice("flagged", self.flagged, ("include", "exclude"))
        if isinstance(self.n_runs, bool) or not isinstance(self.n_runs, (int, np.integer)):
            raise ParameterError(f"study {self.name!r}: n_runs must be a whole number, not "
                                 f"{self.n_runs!r}")
        if self.design == "random" and self.n_runs < 1:
            raise ParameterError(f"study {self.name!r}: a random design needs n_runs >= 1")
        if self.design == "fractional" and not self.generators:
            raise ParameterError(f"study {self.name!r}: a fractional design needs generators")
        object.__setattr__(self, "generators", tuple(tuple(int(i) for i in g)
                                                     for g in self.generators))
        for key in ("v_max", "dv"):
            val = getattr(self, key)
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise ParameterError(f"study {self.name!r}: {key} must be positive, not {val!r}")
        if not (isinstance(self.v_extend, (int, float)) and math.isfinite(self.v_extend)):
            raise ParameterError(f"study {self.name!r}: v_extend must be a finite number")
        if self.dv >= self.v_max:
            raise ParameterError(f"study {self.name!r}: dv must be smaller than v_max")
        from .stability import beyond_any_bicycle

        for key in ("v_max", "v_extend"):
            if (msg := beyond_any_bicycle(key, getattr(self, key))) is not None:
                raise ParameterError(f"study {self.name!r}: {msg}")
        self._check_size()

    def planned_runs(self) -> int:
        """Number of runs of the design, without building it."""
        if self.design == "random":
            return int(self.n_runs)
        n = math.prod(len(f.levels) for f in self.factors)
        if self.design == "fractional":
            n //= 2 ** len(self.generators)
        return n

    def _check_size(self) -> None:
        """Refuse a study whose runs or speed grid need more memory than the machine has.

        Per run the study keeps its factor values, its two bicycle records and a result
        row (about 3 kB); per speed of the grid a batch of designs holds state matrices
        and eigenvalues (about 1.2 kB per design and speed, 256 designs a batch).
        """
        from .core.fileio import check_memory

        n_runs = self.planned_runs()
        n_speeds = max(self.v_max, self.v_extend) / self.dv + 1
        for what, nbytes in (("the design's runs (n_runs or levels)", 3e3 * n_runs),
                             ("the speed grid (v_max / dv)",
                              1.2e3 * n_speeds * min(n_runs, 256))):
            check_memory(nbytes, f"study {self.name!r}: {what}, {n_runs} runs x "
                                 f"{n_speeds:.3g} speeds")

    @property
    def factor_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.factors)

    def design_matrix(self) -> np.ndarray:
        """Factor values of every run, shape ``(n_runs, n_factors)``."""
        levels = [f.levels for f in self.factors]
        if self.design == "full":
            return full_factorial(levels)
        if self.design == "fractional":
            return fractional_factorial(levels, self.generators)
        return random_design(levels, self.n_runs, rng=self.seed)

    def run_inputs(self, values: Sequence[float]) -> tuple[BicycleParameters, Compliance | None]:
        """Bicycle and compliance of one run from its factor values."""
        changes = {f.name: float(v) for f, v in zip(self.factors, values) if f.name != "k_beta"}
        params = build_parameters(self.base, changes, rules=self.rules)
        comp = self.compliance
        if comp is not None and "k_beta" in self.factor_names:
            k = float(values[self.factor_names.index("k_beta")])
            c = damping_from_stiffness(k) if self.damping == "eq32" else comp.c_beta
            comp = Compliance(k_beta=k, c_beta=c, h_W=comp.h_W)
        return params, comp

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (the study-file schema, with the base bicycle spelt out)."""
        law = self.rules.wheel_scaling
        if law is None:
            wheel: Any = False
        elif isinstance(law, PowerLawWheelScaling):
            wheel = {"mass_exponent": law.mass_exponent, "inertia_exponent": law.inertia_exponent}
        else:
            wheel = f"custom: {law!r}"
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "design": self.design,
            "analysis": {"v_max": self.v_max, "dv": self.dv, "v_extend": self.v_extend,
                         "flagged": self.flagged},
            "rules": {
                "wheel_scaling": wheel,
                "correct_front_frame": self.rules.correct_front_frame,
                "rotate_front_inertia": self.rules.rotate_front_inertia,
            },
            "base": self.base.to_dict(),
            "factors": [
                {"name": f.name, "levels": list(f.levels), "label": f.label} for f in self.factors
            ],
        }
        if self.design == "fractional":
            out["generators"] = [list(g) for g in self.generators]
        if self.design == "random":
            out["n_runs"], out["seed"] = self.n_runs, self.seed
        if self.compliance is not None:
            out["compliance"] = {**self.compliance.to_dict(), "damping": self.damping}
        if self.replaced:
            out["replaced"] = self.replaced
        return out


def _choice(key: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ParameterError(f"{key} must be one of {', '.join(allowed)}, not {value!r}")


# -- study files -----------------------------------------------------------------------

_TOP_KEYS = {"name", "description", "design", "analysis", "rules", "base", "base_changes",
             "factors", "generators", "n_runs", "seed", "compliance", "replaced"}


def study_from_dict(data: Mapping[str, Any], *, source: str = "",
                    folder: Path | None = None) -> StudyDefinition:
    """Build a :class:`StudyDefinition` from the study-file schema (see ``datasets/studies``).

    ``source`` prefixes error messages; ``folder`` resolves a relative ``base`` file.
    """
    where = f"{source}: " if source else ""
    try:
        unknown = sorted(set(data) - _TOP_KEYS)
        if unknown:
            raise ParameterError(f"unknown key(s) {', '.join(unknown)}")
        base_spec = data.get("base", "benchmark")
        if base_spec == "benchmark":
            base = BicycleParameters.benchmark()
        elif isinstance(base_spec, str):
            path = Path(base_spec)
            if folder is not None and not path.is_absolute():
                path = folder / path
            base = load_parameters(path)
        elif isinstance(base_spec, Mapping):
            base = BicycleParameters.from_dict(dict(base_spec), source="base")
        else:
            raise ParameterError(f"'base' must be 'benchmark', a file name or a table, "
                                 f"not {base_spec!r}")
        changes = data.get("base_changes", {})
        if not isinstance(changes, Mapping):
            raise ParameterError("'base_changes' must be a table of parameter values")
        if changes:
            base = base.replace(**dict(changes))
        facs = data.get("factors")
        if not isinstance(facs, list) or not facs:
            raise ParameterError("'factors' must be a non-empty list of tables")
        factors = []
        for i, f in enumerate(facs):
            if not isinstance(f, Mapping) or set(f) - {"name", "levels", "label"} or "name" not in f:
                raise ParameterError(
                    f"factor {i + 1} must be a table with 'name', 'levels' and optional 'label'"
                )
            factors.append(Factor(name=f["name"], levels=tuple(f.get("levels", ())),
                                  label=str(f.get("label", ""))))
        comp = None
        damping = "eq32"
        if "compliance" in data:
            c = dict(data["compliance"])
            bad = sorted(set(c) - {"k_beta", "c_beta", "h_W", "damping"})
            if bad:
                raise ParameterError(f"unknown compliance key(s) {', '.join(bad)}")
            damping = c.pop("damping", "eq32")
            k = c.get("k_beta", 2000.0)
            c_beta = c.get("c_beta", damping_from_stiffness(k))
            comp = Compliance(k_beta=k, c_beta=c_beta, h_W=c.get("h_W", 0.0))
        an = dict(data.get("analysis", {}))
        bad = sorted(set(an) - {"v_max", "dv", "v_extend", "flagged"})
        if bad:
            raise ParameterError(f"unknown analysis key(s) {', '.join(bad)}")
        rl = dict(data.get("rules", {}))
        bad = sorted(set(rl) - {"wheel_scaling", "correct_front_frame", "rotate_front_inertia"})
        if bad:
            raise ParameterError(f"unknown rules key(s) {', '.join(bad)}")
        ws = rl.get("wheel_scaling", True)
        if ws is True:
            law: Any = PowerLawWheelScaling()
        elif ws is False:
            law = None
        elif isinstance(ws, Mapping):
            law = PowerLawWheelScaling(**dict(ws))
        else:
            raise ParameterError(
                f"rules.wheel_scaling must be true, false or a table of exponents, not {ws!r}"
            )
        rules = DesignRules(
            wheel_scaling=law,
            correct_front_frame=rl.get("correct_front_frame", True),
            rotate_front_inertia=rl.get("rotate_front_inertia", True),
        )
        return StudyDefinition(
            name=str(data.get("name", "")),
            description=str(data.get("description", "")),
            factors=tuple(factors),
            base=base,
            compliance=comp,
            damping=damping,
            design=data.get("design", "full"),
            generators=tuple(tuple(g) for g in data.get("generators", ())),
            n_runs=data.get("n_runs", 0),
            seed=int(data.get("seed", 0)),
            rules=rules,
            v_max=an.get("v_max", 10.0),
            dv=an.get("dv", 0.01),
            v_extend=an.get("v_extend", 40.0),
            flagged=an.get("flagged", "include"),
            replaced=str(data.get("replaced", "")),
        )
    except (ParameterError, TypeError, ValueError, OverflowError) as exc:
        msg = str(exc)
        raise ParameterError(msg if msg.startswith(where) or not where else where + msg) from None


def load_study_file(path: str | os.PathLike) -> StudyDefinition:
    """Read a study file: TOML (``.toml``) or JSON (``.json``); schema in ``datasets/studies``.

    Raises
    ------
    InputFileError
        Missing or unreadable file, bad TOML/JSON, unknown suffix.
    ParameterError
        Bad content; the message names the file and the key.
    """
    p = Path(path)
    if p.suffix.lower() not in (".json", ".toml"):
        raise InputFileError(f"{p}: a study file must end in .toml or .json")
    data = read_mapping(p)
    return study_from_dict(data, source=str(p), folder=p.parent)


# -- built-in campaigns ------------------------------------------------------------------


def rigid_campaign(*, base: BicycleParameters | None = None, v_max: float = 10.0,
                   dv: float = 0.01) -> StudyDefinition:
    """Campaign 1: the rigid bicycle's eight factors at Table 4's levels (2^8 = 256 runs)."""
    return StudyDefinition(
        name="rigid",
        description="Doria et al. campaign 1: rigid bicycle, Table 4 levels",
        factors=tuple(Factor(n, (lo, hi)) for n, _symbol, lo, hi in TABLE4_RIGID),
        base=BicycleParameters.benchmark() if base is None else base,
        v_max=v_max, dv=dv,
    )


def compliance_campaign(kind: Literal["wheel", "assembly"], rigid: StudyDefinition,
                        replace_factor: str) -> StudyDefinition:
    """Campaign 2 or 3: ``rigid``'s factors with ``replace_factor`` replaced by a stiffness.

    The stiffness factor takes the replaced factor's place in the factor list;
    ``c_beta`` follows eq. 32 in every run; the replaced parameter returns to the
    base value.
    """
    _choice("kind", kind, ("wheel", "assembly"))
    if replace_factor not in rigid.factor_names:
        raise ParameterError(f"factor {replace_factor!r} is not in study {rigid.name!r}")
    _symbol, lo, hi, h_w = TABLE4_COMPLIANCE[kind]
    nominal = 0.5 * (lo + hi)  # Table 4's nominal stiffness is the mean of its levels
    factors = tuple(
        Factor("k_beta", (lo, hi)) if f.name == replace_factor else f
        for f in rigid.factors
    )
    return replace(
        rigid,
        name=kind,
        description=f"Doria et al. campaign {'2' if kind == 'wheel' else '3'}: {kind} "
                    f"compliance (h_W = {h_w} m, c_beta by eq. 32) replacing {replace_factor}",
        factors=factors,
        compliance=Compliance.from_stiffness(nominal, h_w),
        damping="eq32",
        replaced=replace_factor,
    )


# -- running ---------------------------------------------------------------------------


@dataclass(frozen=True)
class StudyResult:
    """A study and its runs.

    Attributes
    ----------
    definition : StudyDefinition
    table : pandas.DataFrame
        One row per run (index ``run``, from 0): the factor values (columns named
        as the factors, SI units), the four :data:`INDEXES` and the two boolean
        :data:`FLAGS`.
    version : str
        Package version that computed it.
    """

    definition: StudyDefinition
    table: pd.DataFrame
    version: str = __version__

    def stats_table(self) -> pd.DataFrame:
        """The rows and index values that enter the statistics (module notes)."""
        t = self.table
        if self.definition.flagged == "exclude":
            t = t[~(t["no_stable_range"] | t["wobble_unstable"])]
        return t


def _indexes(res: Any) -> tuple[float, float, float, float, bool, bool]:
    """Table columns of one :class:`bikemodel.stability.StabilityResult` (module notes)."""
    vw = float(res.weave_speed)
    vc = float(res.capsize_speed)
    has_range = math.isfinite(vw) and math.isfinite(vc) and vc > vw
    rng = vc - vw if has_range else 0.0
    area = float(res.stable_area) if has_range else 0.0
    wobble = bool(res.compliant and has_range and res.wobble_unstable_in_range)
    return vw, vc, rng, area, not has_range, wobble


def _take(mats: Any, idx: np.ndarray) -> Any:
    from .whipple import ModelMatrices

    return ModelMatrices(*(getattr(mats, f)[idx] for f in ("M", "C1", "K0", "K2", "C", "K")))


def _run_matrices(defn: StudyDefinition, x: np.ndarray) -> Any:
    """Stacked model matrices of every run of ``defn`` (rows of the design matrix ``x``)."""
    from types import SimpleNamespace

    from .compliant import model_matrices
    from .design import build_parameter_columns, check_compliance_columns

    n = x.shape[0]
    changes = {f.name: x[:, j] for j, f in enumerate(defn.factors) if f.name != "k_beta"}
    if not changes:  # only k_beta varies: the base bicycle in every run
        changes = {"mR": np.full(n, defn.base.mR)}
    cols = build_parameter_columns(defn.base, changes, rules=defn.rules, item="run")
    comp = defn.compliance
    if comp is None:
        return model_matrices(cols)
    k = np.full(n, comp.k_beta)
    c = np.full(n, comp.c_beta)
    if "k_beta" in defn.factor_names:
        k = x[:, defn.factor_names.index("k_beta")].astype(float)
        # the bounds of a Compliance record, on every run's stiffness at once
        check_compliance_columns(k, c, comp.h_W, item="run")
        if defn.damping == "eq32":
            c = np.array([damping_from_stiffness(float(v)) for v in k])
        check_compliance_columns(k, c, comp.h_W, item="run")
    return model_matrices(cols, SimpleNamespace(k_beta=k, c_beta=c, h_W=comp.h_W))


def run_study(defn: StudyDefinition, *, chunk: int | None = None, workers: int | None = None,
              progress: Callable[[int], None] | None = None) -> StudyResult:
    """Compute the stability indexes of every run of ``defn``.

    Parameters
    ----------
    defn : StudyDefinition
    chunk : int, keyword-only
        Designs per batch of :func:`bikemodel.stability.analyse_designs` (default:
        its own choice; with ``method="grid"`` a chunk would hold
        ``chunk * (v_max/dv + 1)`` state matrices, the algebraic path about 60
        eigenproblems a design).
    workers : int, keyword-only
        Threads of :func:`~bikemodel.stability.analyse_designs` (default: its own,
        one thread for the algebraic path); runs are handed over ``chunk * workers``
        at a time.
    progress : callable, keyword-only
        Called with the number of runs finished after each chunk (e.g.
        ``tqdm.update``).

    Returns
    -------
    StudyResult
    """
    import pandas as pd

    from .stability import analyse_designs

    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int)
                              or chunk < 1):
        raise ParameterError(f"chunk must be a positive integer, not {chunk!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ParameterError(f"workers must be a positive integer, not {workers!r}")
    x = defn.design_matrix()
    # Every run's matrices at once (parameter columns, equal run by run to
    # ``defn.run_inputs`` and refused by the same physical bounds, so a 1e300 kg level
    # is a ParameterError naming the parameter and run), then the analysis in blocks of ``chunk * workers`` runs:
    # with the algebraic critical speeds the Python-level building of one bicycle per
    # run would cost more than the analysis.
    mats = _run_matrices(defn, x)
    block = max((chunk or 1024) * (workers or 1), 1024)
    rows = []
    for start in range(0, x.shape[0], block):
        part = _take(mats, np.arange(start, min(start + block, x.shape[0])))
        results = analyse_designs(part, v_max=defn.v_max, dv=defn.dv, chunk=chunk,
                                  workers=workers)
        extended = [False] * len(results)
        again = [i for i, r in enumerate(results)
                 if not (math.isfinite(r.weave_speed) and math.isfinite(r.capsize_speed))]
        if again and defn.v_extend > defn.v_max:
            redo = analyse_designs(_take(part, np.array(again)), v_max=defn.v_extend,
                                   dv=defn.dv, chunk=chunk, workers=workers)
            for i, r in zip(again, redo):
                results[i], extended[i] = r, True
        rows.extend((*_indexes(r), e) for r, e in zip(results, extended))
        if progress is not None:
            progress(len(results))
    table = pd.DataFrame(x, columns=list(defn.factor_names))
    ind = pd.DataFrame(rows, columns=[*INDEXES, *FLAGS, "extended_range"])
    table = pd.concat([table, ind], axis=1)
    table.index.name = "run"
    return StudyResult(definition=defn, table=table)


# -- analysis ---------------------------------------------------------------------------


def correlation_table(result: StudyResult) -> pd.DataFrame:
    """Correlation coefficient of each index with each factor (eqs. 33-36, Figures 19-21).

    Returns
    -------
    pandas.DataFrame
        Rows: factor names; columns: :data:`INDEXES`; values in ``[-1, 1]``.
    """
    import pandas as pd

    t = result.stats_table()
    names = list(result.definition.factor_names)
    rho = correlation(t[names].to_numpy(float), t[list(INDEXES)].to_numpy(float))
    out = pd.DataFrame(rho, index=names, columns=list(INDEXES))
    out.index.name = "factor"
    return out


def effects_table(result: StudyResult, *, interactions: bool = True) -> pd.DataFrame:
    """Main and two-factor interaction effects of each index, with their variance share.

    Returns
    -------
    pandas.DataFrame
        Index: term (``"c"`` or ``"xB:c"``); columns ``(index, "effect")`` in the
        index's unit (change from the low to the high level) and ``(index,
        "share")`` (fraction of the index's variance), for each of :data:`INDEXES`.
    """
    import pandas as pd

    t = result.stats_table()
    names = list(result.definition.factor_names)
    x = t[names].to_numpy(float)
    cols = {}
    terms: tuple[tuple[int, ...], ...] = ()
    n_f = x.shape[1]
    all_terms = [(j,) for j in range(n_f)]
    if interactions:
        all_terms += list(itertools.combinations(range(n_f), 2))
    for idx in INDEXES:
        y = t[idx].to_numpy(float)
        if np.count_nonzero(np.isfinite(y)) < len(all_terms) + 1:
            # too few runs with this index (e.g. none is ever self-stable): the runs are
            # flagged in the table; the effects are unknown, not an error
            terms = tuple(all_terms)
            cols[(idx, "effect")] = np.full(len(terms), np.nan)
            cols[(idx, "share")] = np.full(len(terms), np.nan)
            continue
        res: EffectsResult = effects(x, y, interactions=interactions)
        terms = res.terms
        cols[(idx, "effect")] = res.effect
        cols[(idx, "share")] = res.share
    labels = [":".join(names[i] for i in term) for term in terms]
    out = pd.DataFrame(cols, index=labels)
    out.columns = pd.MultiIndex.from_tuples(out.columns)
    out.index.name = "term"
    return out


#: Criteria of :func:`least_influential`.
CRITERIA: tuple[str, ...] = ("area", "range", "range+area")


def _scores(rho: pd.DataFrame, criterion: str) -> pd.Series:
    _choice("criterion", criterion, CRITERIA)
    r = rho["stable_range"].abs().fillna(0)
    a = rho["stable_area"].abs().fillna(0)
    if criterion == "area":
        return a + 1e-9 * r  # ties broken by the range
    if criterion == "range":
        return r + 1e-9 * a
    return r + a


def least_influential(result: StudyResult, *, criterion: str = "area") -> str:
    """The factor with the least influence on self-stability.

    Parameters
    ----------
    result : StudyResult
    criterion : {"area", "range", "range+area"}, keyword-only
        Smallest ``|rho|`` with the self-stability area (default), with the range,
        or of their sum. The default follows the paper (section 5.2): where range
        and area disagree, "the indication given by the self-stability area must be
        viewed as more reliable". The paper found lambda.
    """
    return str(_scores(correlation_table(result), criterion).idxmin())


def ranking(result: StudyResult, *, criterion: str = "area") -> pd.DataFrame:
    """Factors ranked by influence on self-stability.

    Returns
    -------
    pandas.DataFrame
        One row per factor, most influential first by ``score`` (the
        ``criterion`` of :func:`least_influential`): ``label``, ``rho_range``,
        ``rho_area``, ``score``, ``effect_range`` [m/s], ``effect_area`` [m/s^2]
        and ``share_range`` / ``share_area`` (main-effect variance shares).
    """
    import pandas as pd

    rho = correlation_table(result)
    eff = effects_table(result, interactions=False)
    names = list(result.definition.factor_names)
    out = pd.DataFrame({
        "label": [f.label for f in result.definition.factors],
        "rho_range": rho["stable_range"].to_numpy(),
        "rho_area": rho["stable_area"].to_numpy(),
        "effect_range": eff[("stable_range", "effect")].to_numpy(),
        "effect_area": eff[("stable_area", "effect")].to_numpy(),
        "share_range": eff[("stable_range", "share")].to_numpy(),
        "share_area": eff[("stable_area", "share")].to_numpy(),
    }, index=pd.Index(names, name="factor"))
    out.insert(3, "score", _scores(rho, criterion).to_numpy())
    return out.sort_values("score", ascending=False)


def run_campaigns(names: Sequence[str], *, chunk: int | None = None,
                  workers: int | None = None,
                  v_max: float = 10.0,
                  dv: float = 0.01, criterion: str = "area",
                  progress: Callable[[int], None] | None = None) -> dict[str, StudyResult]:
    """Run built-in campaigns in order; ``wheel``/``assembly`` need ``rigid`` first.

    The compliance campaigns replace the least influential factor of the rigid
    campaign (:func:`least_influential`), which is run (also when not asked for
    in ``names``) to find it.
    """
    bad = [n for n in names if n not in CAMPAIGNS]
    if bad:
        raise ParameterError(f"unknown campaign(s) {', '.join(bad)}; choose from "
                             f"{', '.join(CAMPAIGNS)} or all")
    rigid_def = rigid_campaign(v_max=v_max, dv=dv)
    out: dict[str, StudyResult] = {}
    rigid = run_study(rigid_def, chunk=chunk, workers=workers, progress=progress)
    if "rigid" in names:
        out["rigid"] = rigid
    drop = least_influential(rigid, criterion=criterion)
    for kind in ("wheel", "assembly"):
        if kind in names:
            out[kind] = run_study(compliance_campaign(kind, rigid_def, drop), chunk=chunk,
                                  workers=workers, progress=progress)
    return out
