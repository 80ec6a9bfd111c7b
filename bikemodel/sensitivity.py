"""Global sensitivity of the stability indexes: Sobol first-order and total indices.

The paper ranks its factors by the Pearson correlation of each stability index with
each factor over a two-level full factorial (Doria et al., section 5, eqs. 33-36).
Correlation sees only the linear part of an effect at two levels and says nothing of
interactions. The variance-based indices of Sobol' (1993) do both, over the continuous
ranges between the levels:

``S1_i = V[E(Y | X_i)] / V(Y)``
    first-order index: the share of the variance of ``Y`` that factor ``i`` explains
    on its own;
``ST_i = E[V(Y | X_~i)] / V(Y)``
    total index: the share that involves factor ``i`` at all (alone or in any
    interaction); ``ST_i - S1_i`` is its interaction share.

They are estimated from ``N (d + 2)`` model runs on a scrambled Sobol' sequence
(Saltelli's scheme; the estimators of Saltelli et al. 2010 and Jansen 1999, as
implemented by SALib, with bootstrap confidence intervals). :func:`sobol_indices` is
the generic engine: factors with ranges, any vectorised model, chunked evaluation so
that the memory of the model runs does not grow with ``N``.

The bicycle study (:func:`run_sobol`)
-------------------------------------
Factors (:data:`SOBOL_FACTORS`): the eight of Table 4, each uniform between its two
levels, plus the compliance stiffness ``k_beta`` (from the wheel campaign's low to the
assembly campaign's high level, 2166-5022 N m/rad), its damping ``c_beta`` as an
independent factor (10-35 N m s/rad, around eq. 32's 21-32 over that stiffness range;
the paper's halved damping, 14.2, lies inside) and the height of the compliance joint
``h_W`` (0-0.137 m, the wheel and assembly cases). Every design is compliant. The
design rules are those of the factorial study (:mod:`bikemodel.design`).

Outputs: ``weave_speed``, ``capsize_speed``, ``stable_range``, ``stable_area`` of
:func:`bikemodel.stability.analyse_designs`. Designs without a self-stable range
(weave never stabilises below ``v_extend``, or capsize goes unstable first) have
``stable_range = stable_area = 0``: having no self-stable speed is the true value of
those indexes (as in :mod:`bikemodel.study`), not a missing one. A weave or capsize
speed still not found below ``v_extend`` is censored at ``v_extend`` (a Sobol
estimate needs every run); the counts of both cases are reported with the result.

References
----------
Sobol', I. M. (1993). Sensitivity estimates for nonlinear mathematical models.
Math. Modelling Comput. Exp. 1, 407-414.
Saltelli, A. et al. (2010). Variance based sensitivity analysis of model output.
Comput. Phys. Commun. 181, 259-270. doi:10.1016/j.cpc.2009.09.018
Herman, J. and Usher, W. (2017). SALib: an open-source Python library for
sensitivity analysis. J. Open Source Softw. 2(9), 97. doi:10.21105/joss.00097
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd

from . import __version__
from .design import DesignRules, build_parameter_columns, check_compliance_columns
from .errors import ParameterError
from .parameters import BicycleParameters, Compliance

__all__ = [
    "SOBOL_FACTORS",
    "SOBOL_OUTPUTS",
    "SobolFactor",
    "SobolIndices",
    "SobolResult",
    "SobolStudy",
    "run_sobol",
    "sobol_from_dict",
    "sobol_indices",
]

#: Outputs of the bicycle study, in the order of Figures 19-21.
SOBOL_OUTPUTS: tuple[str, ...] = ("weave_speed", "capsize_speed", "stable_range", "stable_area")
_COMPLIANCE_NAMES = ("k_beta", "c_beta", "h_W")
_PARAM_NAMES = tuple(BicycleParameters.__dataclass_fields__)


@dataclass(frozen=True)
class SobolFactor:
    """A factor varied uniformly over ``[low, high]`` (SI units, angles in rad).

    ``name`` is one of the 25 benchmark parameters or ``k_beta``, ``c_beta``, ``h_W``.
    """

    name: str
    low: float
    high: float
    label: str = ""

    def __post_init__(self) -> None:
        for key in ("low", "high"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"factor {self.name!r}: {key} must be a finite number, "
                                     f"not {v!r}")
            object.__setattr__(self, key, float(v))
        lo, hi = sorted((self.low, self.high))  # Table 4 gives z_B high-to-low
        if not hi > lo:
            raise ParameterError(f"factor {self.name!r}: the range [{lo}, {hi}] is empty")
        object.__setattr__(self, "low", lo)
        object.__setattr__(self, "high", hi)
        if not self.label:
            object.__setattr__(self, "label", self.name)


def _table4() -> tuple[SobolFactor, ...]:
    from .study import TABLE4_RIGID

    return tuple(SobolFactor(n, lo, hi) for n, _symbol, lo, hi in TABLE4_RIGID)


#: The study's default factors: Table 4's eight with their levels as ranges, plus the
#: compliance (module notes).
SOBOL_FACTORS: tuple[SobolFactor, ...] = (
    *_table4(),
    SobolFactor("k_beta", 2166.0, 5022.0, "k_beta"),
    SobolFactor("c_beta", 10.0, 35.0, "c_beta"),
    SobolFactor("h_W", 0.0, 0.137, "h_W"),
)


# -- the generic engine ----------------------------------------------------------------


@dataclass(frozen=True)
class SobolIndices:
    """Sobol indices of several outputs.

    Attributes
    ----------
    table : pandas.DataFrame
        Index: factor names; columns ``(output, stat)`` with ``stat`` in
        ``S1, S1_conf, ST, ST_conf`` (``*_conf``: half-width of the bootstrap
        confidence interval at ``conf_level``).
    samples : ndarray, shape (N (d + 2), d)
        The factor values of every run (Saltelli's layout).
    outputs : ndarray, shape (N (d + 2), n_outputs)
        The model outputs of every run.
    n_base, seed, n_resamples, conf_level
        How they were computed.
    """

    table: pd.DataFrame
    samples: np.ndarray
    outputs: np.ndarray
    n_base: int
    seed: int
    n_resamples: int
    conf_level: float


def _check_n_base(n_base: Any) -> int:
    if isinstance(n_base, bool) or not isinstance(n_base, (int, np.integer)):
        raise ParameterError(f"the number of base samples must be an integer, not {n_base!r}")
    n = int(n_base)
    if n < 2 or n & (n - 1):
        raise ParameterError(f"the number of base samples must be a power of 2 (>= 2) for "
                             f"the Sobol' sequence, not {n}")
    return n


def sobol_indices(
    names: Sequence[str],
    bounds: Sequence[tuple[float, float]],
    model: Callable[[np.ndarray], np.ndarray],
    *,
    n_base: int,
    output_names: Sequence[str],
    seed: int = 0,
    chunk: int = 16384,
    n_resamples: int = 100,
    conf_level: float = 0.95,
    progress: Callable[[int], None] | None = None,
) -> SobolIndices:
    """First-order and total Sobol indices of a vectorised model, with bootstrap intervals.

    Parameters
    ----------
    names : sequence of str
        Factor names, ``d`` of them.
    bounds : sequence of (low, high)
        Uniform range of each factor.
    model : callable
        ``model(x)`` with ``x`` of shape ``(k, d)`` returns the outputs, shape
        ``(k, n_outputs)``, all finite. Called on ``chunk`` rows at a time.
    n_base : int, keyword-only
        ``N``, a power of 2: ``N (d + 2)`` model runs.
    output_names : sequence of str, keyword-only
    seed : int, keyword-only
        Seeds the scrambling of the Sobol' sequence and the bootstrap.
    chunk : int, keyword-only
        Rows per model call: bounds the model's working memory.
    n_resamples, conf_level : keyword-only
        Bootstrap resamples and confidence level of the ``*_conf`` half-widths.
    progress : callable, keyword-only
        Called with the number of runs done after each chunk.

    Returns
    -------
    SobolIndices

    Raises
    ------
    ParameterError
        ``n_base`` not a power of 2, bad bounds or chunk, non-finite model outputs.

    Notes
    -----
    Sampling is SALib's ``sample.sobol`` (scrambled Sobol' sequence, Saltelli's
    ``A, B, AB_i`` matrices, without second-order terms; :func:`_saltelli_sample`, the
    same points without its Python loop) and the estimators its
    ``analyze.sobol``: ``S1`` of Saltelli et al. (2010, table 2 (b)) and ``ST`` of
    Jansen (1999, table 2 (f)), with its bootstrap (:func:`_saltelli_analyze`: the
    same arithmetic on the same resamples, equal to SALib's to the last bit, the
    parts shared by all factors computed once).
    """
    n = _check_n_base(n_base)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ParameterError(f"chunk must be a positive integer, not {chunk!r}")
    problem = {"num_vars": len(names), "names": list(names),
               "bounds": [[float(lo), float(hi)] for lo, hi in bounds]}
    x = _saltelli_sample(problem, n, seed)
    y = np.empty((x.shape[0], len(output_names)))
    for start in range(0, x.shape[0], chunk):
        part = np.asarray(model(x[start:start + chunk]), dtype=float)
        y[start:start + chunk] = part.reshape(part.shape[0], -1)
        if progress is not None:
            progress(part.shape[0])
    bad = ~np.isfinite(y)
    if bad.any():
        col = int(np.flatnonzero(bad.any(axis=0))[0])
        raise ParameterError(f"model output {output_names[col]!r} is not finite in "
                             f"{int(bad[:, col].sum())} run(s)")
    cols: dict[tuple[str, str], np.ndarray] = {}
    for k, out in enumerate(output_names):
        si = _saltelli_analyze(y[:, k], len(names), n_resamples, conf_level, seed)
        for stat in ("S1", "S1_conf", "ST", "ST_conf"):
            cols[(out, stat)] = si[stat]
    table = pd.DataFrame(cols, index=pd.Index(list(names), name="factor"))
    table.columns = pd.MultiIndex.from_tuples(table.columns, names=["output", "stat"])
    return SobolIndices(table=table, samples=x, outputs=y, n_base=n, seed=seed,
                        n_resamples=n_resamples, conf_level=conf_level)


def _saltelli_sample(problem: dict[str, Any], n: int, seed: int | None) -> np.ndarray:
    """``SALib.sample.sobol.sample(problem, n, calc_second_order=False, scramble=True)``.

    The same scrambled Sobol' points (``scipy.stats.qmc.Sobol`` of dimension ``2 d``,
    seeded as SALib seeds it) laid out in Saltelli's rows ``A, AB_1 .. AB_d, B`` for
    each base point and scaled by SALib's own ``scale_samples``, so the samples are
    SALib's bit for bit (``tests/test_sensitivity.py``), without its Python loop over
    the ``N (d + 2) d`` entries (0.6 s at N = 2^14, d = 11).
    """
    from SALib.util import scale_samples
    from scipy.stats import qmc  # lazy: heavy import

    d = problem["num_vars"]
    base = qmc.Sobol(d=2 * d, scramble=True, seed=seed).random(n)
    a, b = base[:, :d], base[:, d:]
    rows = np.empty((n, d + 2, d))
    rows[:, 0] = a
    rows[:, 1:d + 1] = a[:, None, :]
    k = np.arange(d)
    rows[:, 1 + k, k] = b  # AB_k: A with column k from B
    rows[:, d + 1] = b
    return scale_samples(rows.reshape(n * (d + 2), d), problem)


def _saltelli_analyze(Y: np.ndarray, D: int, num_resamples: int, conf_level: float,
                      seed: int | None) -> dict[str, np.ndarray]:
    """``SALib.analyze.sobol.analyze(..., calc_second_order=False)`` of one output.

    The same estimators, normalisation, resamples (``default_rng(seed).integers`` for
    a true ``seed``, else ``numpy.random.randint``, as SALib draws them) and
    arithmetic, operation for operation, so the results are SALib's bit for bit
    (``tests/test_sensitivity.py`` checks it). SALib recomputes the resampled
    ``A[r]``, ``B[r]``, their variance and range for each factor and each estimator
    (4 D times); here they are computed once: 4.7 -> ~1 s for three outputs at
    N = 2^14, d = 11.
    """
    from scipy.stats import norm  # already loaded by SALib's sampler

    rng = np.random.default_rng(seed).integers if seed else np.random.randint
    if Y.size % (D + 2):
        raise ParameterError(f"{Y.size} model outputs are not N (d + 2) for d = {D}")
    N = Y.size // (D + 2)
    Y = (Y - Y.mean()) / Y.std()
    step = D + 2
    A = Y[0:Y.size:step]
    B = Y[step - 1:Y.size:step]
    AB = np.zeros((N, D))
    for j in range(D):
        AB[:, j] = Y[j + 1:Y.size:step]
    r = rng(N, size=(N, num_resamples))
    Z = norm.ppf(0.5 + conf_level / 2)
    eps = np.finfo(float).eps

    def shared(a: np.ndarray, b: np.ndarray) -> tuple[bool, np.ndarray]:
        y = np.r_[a, b]
        return bool(np.ptp(y) <= eps), np.var(y, axis=0)

    def ratio(num: np.ndarray, var: np.ndarray) -> np.ndarray:
        return np.divide(num, var, out=np.zeros_like(var, dtype=np.float64), where=var > eps)

    const, var = shared(A, B)
    Ar, Br = A[r], B[r]
    const_r, var_r = shared(Ar, Br)
    var_diff = np.ptp(np.r_[Ar, Br])
    if const or const_r:
        import warnings

        warnings.warn("every model output of the study (or of a bootstrap resample) is "
                      "the same value: its Sobol indices are set to 0", stacklevel=3)
    out = {k: np.zeros(D) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    for j in range(D):
        ABj, ABr = AB[:, j], AB[r, j]
        if not const:
            out["S1"][j] = ratio(np.mean(B * (ABj - A), axis=0), var)
            out["ST"][j] = ratio(0.5 * np.mean((A - ABj) ** 2, axis=0), var)
        if var_diff != 0.0:
            s1 = (np.zeros(var_r.shape) if const_r
                  else ratio(np.mean(Br * (ABr - Ar), axis=0), var_r))
            st = (np.zeros(var_r.shape) if const_r
                  else ratio(0.5 * np.mean((Ar - ABr) ** 2, axis=0), var_r))
            out["S1_conf"][j] = Z * s1.std(ddof=1)
            out["ST_conf"][j] = Z * st.std(ddof=1)
    return out


# -- the bicycle study -------------------------------------------------------------------


@dataclass(frozen=True)
class SobolStudy:
    """A Sobol sensitivity study of the bicycle's stability indexes.

    Parameters
    ----------
    name : str
        Identifier used in file names.
    factors : tuple of SobolFactor
        Default :data:`SOBOL_FACTORS`.
    n_base : int
        ``N`` (a power of 2); ``N (d + 2)`` designs are analysed.
    seed : int
        Scrambling and bootstrap seed.
    base : BicycleParameters
        Values of the parameters that are not factors (default: the benchmark).
    compliance : Compliance or None
        Values of ``k_beta, c_beta, h_W`` that are not factors; ``None`` with no
        compliance factor: the rigid model.
    rules : DesignRules
        Wheel scaling and front-frame placement.
    v_max, dv, v_extend : float
        Speed range [m/s] and bracketing step [m/s] of :func:`analyse_designs`;
        designs whose weave or capsize speed lies beyond ``v_max`` are analysed again
        up to ``v_extend``.
    area : bool
        Compute the self-stability area (it needs the real parts along the range;
        without it ``stable_area`` is left out of the outputs).
    n_resamples, conf_level
        Bootstrap of the confidence intervals.
    """

    name: str = "sobol"
    factors: tuple[SobolFactor, ...] = SOBOL_FACTORS
    n_base: int = 1024
    seed: int = 0
    base: BicycleParameters = field(default_factory=BicycleParameters.benchmark)
    compliance: Compliance | None = field(default_factory=Compliance.assembly)
    rules: DesignRules = field(default_factory=DesignRules)
    v_max: float = 10.0
    dv: float = 0.01
    v_extend: float = 40.0
    area: bool = True
    n_resamples: int = 100
    conf_level: float = 0.95
    description: str = ""

    def __post_init__(self) -> None:
        if not self.name or not all(ch.isalnum() or ch in "-_" for ch in self.name):
            raise ParameterError(f"study name {self.name!r} must be letters, digits, - or _")
        object.__setattr__(self, "factors", tuple(self.factors))
        names = [f.name for f in self.factors]
        if not names:
            raise ParameterError("a Sobol study needs at least one factor")
        unknown = sorted(set(names) - set(_PARAM_NAMES) - set(_COMPLIANCE_NAMES))
        if unknown:
            raise ParameterError(f"unknown factor(s) {', '.join(unknown)}; factors are "
                                 f"benchmark parameters or {', '.join(_COMPLIANCE_NAMES)}")
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ParameterError(f"factor(s) given twice: {', '.join(dup)}")
        if self.compliance is None and set(names) & set(_COMPLIANCE_NAMES):
            object.__setattr__(self, "compliance", Compliance.assembly())
        _check_n_base(self.n_base)
        for key in ("v_max", "dv"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"{key} must be a positive number, not {v!r}")
        if isinstance(self.v_extend, bool) or not isinstance(self.v_extend, (int, float)) \
                or not math.isfinite(self.v_extend):
            raise ParameterError(f"v_extend must be a finite number, not {self.v_extend!r}")
        from .stability import beyond_any_bicycle

        for key in ("v_max", "v_extend"):
            if (msg := beyond_any_bicycle(key, getattr(self, key))) is not None:
                raise ParameterError(msg)
        if not 0 < self.conf_level < 1:
            raise ParameterError(f"conf_level must lie in (0, 1), not {self.conf_level!r}")
        if isinstance(self.n_resamples, bool) or not isinstance(self.n_resamples, int) or \
                self.n_resamples < 1:
            raise ParameterError(f"n_resamples must be a positive integer, not "
                                 f"{self.n_resamples!r}")

    @property
    def factor_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.factors)

    @property
    def outputs(self) -> tuple[str, ...]:
        return SOBOL_OUTPUTS if self.area else SOBOL_OUTPUTS[:3]

    @property
    def n_designs(self) -> int:
        return self.n_base * (len(self.factors) + 2)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form: the study-file schema of :func:`sobol_from_dict`, base spelt out."""
        from .study import Factor, StudyDefinition

        rules = StudyDefinition(name="x", factors=(Factor("w", (0.9, 1.1)),),
                                rules=self.rules).to_dict()["rules"]
        out: dict[str, Any] = {
            "name": self.name, "description": self.description,
            "analysis": {"v_max": self.v_max, "dv": self.dv, "v_extend": self.v_extend},
            "rules": rules,
            "base": self.base.to_dict(),
            "sobol": {
                "n_base": self.n_base, "seed": self.seed, "area": self.area,
                "n_resamples": self.n_resamples, "conf_level": self.conf_level,
                "factors": [{"name": f.name, "range": [f.low, f.high], "label": f.label}
                            for f in self.factors],
            },
        }
        if self.compliance is not None:
            out["compliance"] = self.compliance.to_dict()
        return out


@dataclass(frozen=True)
class SobolResult:
    """A Sobol study and its indices.

    Attributes
    ----------
    study : SobolStudy
    indices : pandas.DataFrame
        :attr:`SobolIndices.table`: rows factors, columns ``(output, stat)``.
    runs : pandas.DataFrame
        One row per design (index ``run``): factor values, outputs and the boolean
        flags ``no_stable_range``, ``censored`` (a speed set to ``v_extend``) and
        ``wobble_unstable``.
    seconds : float
        Wall time of the design analysis and the estimation.
    version : str
    """

    study: SobolStudy
    indices: pd.DataFrame
    runs: pd.DataFrame
    seconds: float = float("nan")
    version: str = __version__

    def counts(self) -> dict[str, int]:
        """Designs, and designs with each flag."""
        out = {"designs": len(self.runs)}
        for flag in ("no_stable_range", "censored", "wobble_unstable"):
            out[flag] = int(self.runs[flag].sum())
        return out

    def ranking(self, output: str = "stable_range") -> pd.DataFrame:
        """Factors by decreasing total index on ``output``: ``label, S1, S1_conf, ST, ST_conf``."""
        if output not in self.study.outputs:
            raise ParameterError(f"output must be one of {', '.join(self.study.outputs)}, "
                                 f"not {output!r}")
        t = self.indices[output].copy()
        t.insert(0, "label", [f.label for f in self.study.factors])
        return t.sort_values("ST", ascending=False)


def _stability_outputs(study: SobolStudy, x: np.ndarray, first: int = 0) -> np.ndarray:
    """Outputs and flags of a block of designs (columns: outputs, then three flags).

    ``first``: the run number of the block's first row, for error messages. The
    sampled factor values pass the physical checks of the parameter records
    (vectorised) before any matrix is built.
    """
    from .compliant import compliant_matrices
    from .stability import stability_arrays
    from .whipple import whipple_matrices

    names = study.factor_names
    changes = {n: x[:, j] for j, n in enumerate(names) if n not in _COMPLIANCE_NAMES}
    cols = build_parameter_columns(study.base, changes, rules=study.rules, first_index=first,
                                   item="run")
    if study.compliance is None:
        mats = whipple_matrices(cols)
    else:
        comp = SimpleNamespace(**{
            n: x[:, names.index(n)] if n in names else getattr(study.compliance, n)
            for n in _COMPLIANCE_NAMES})
        check_compliance_columns(comp.k_beta, comp.c_beta, comp.h_W, first_index=first,
                                 item="run")
        mats = compliant_matrices(cols, comp)

    def analyse(m: Any, v_max: float, ids: np.ndarray) -> tuple[np.ndarray, ...]:
        # the algebraic path of analyse_designs as columns: no result object per
        # design, and no weave formation speed (not an output)
        res = stability_arrays(m, v_max=v_max, area=study.area, design_ids=first + ids)
        return (res["weave_speed"], res["capsize_speed"], res["stable_area"],
                res["wobble_unstable_in_range"])

    vw, vc, area, wob = analyse(mats, study.v_max, np.arange(x.shape[0]))
    again = np.flatnonzero(~(np.isfinite(vw) & np.isfinite(vc)))
    if again.size and study.v_extend > study.v_max:
        sub = type(mats)(*(getattr(mats, f)[again] for f in ("M", "C1", "K0", "K2", "C", "K")))
        for arr, new in zip((vw, vc, area, wob), analyse(sub, study.v_extend, again)):
            arr[again] = new
    top = max(study.v_max, study.v_extend)
    censored = ~(np.isfinite(vw) & np.isfinite(vc))
    has_range = np.isfinite(vw) & np.isfinite(vc) & (vc > vw)
    rng = np.where(has_range, vc - vw, 0.0)
    area = np.where(has_range, area, 0.0)
    vw = np.where(np.isfinite(vw), vw, top)
    vc = np.where(np.isfinite(vc), vc, top)
    outs = [vw, vc, rng, area][: len(study.outputs)]
    flags = [~has_range, censored, wob & has_range]
    return np.column_stack([*outs, *flags]).astype(float)


def run_sobol(study: SobolStudy, *, chunk: int = 16384,
              progress: Callable[[int], None] | None = None) -> SobolResult:
    """Sobol indices of the stability indexes over the study's factor ranges.

    Parameters
    ----------
    study : SobolStudy
    chunk : int, keyword-only
        Designs analysed per call of :func:`bikemodel.stability.analyse_designs`
        (bounds the working memory; the samples and outputs themselves take about
        ``8 (d + 7)`` bytes a design).
    progress : callable, keyword-only
        Called with the number of designs done after each chunk.

    Returns
    -------
    SobolResult
    """
    outs = study.outputs
    flags = ("no_stable_range", "censored", "wobble_unstable")
    flag_store: list[np.ndarray] = []

    def model(x: np.ndarray) -> np.ndarray:
        y = _stability_outputs(study, x, first=sum(len(f) for f in flag_store))
        flag_store.append(y[:, len(outs):].astype(bool))
        return y[:, : len(outs)]

    t0 = time.perf_counter()
    idx = sobol_indices(
        study.factor_names, [(f.low, f.high) for f in study.factors], model,
        n_base=study.n_base, output_names=outs, seed=study.seed, chunk=chunk,
        n_resamples=study.n_resamples, conf_level=study.conf_level, progress=progress,
    )
    seconds = time.perf_counter() - t0
    runs = pd.DataFrame(idx.samples, columns=list(study.factor_names))
    for k, out in enumerate(outs):
        runs[out] = idx.outputs[:, k]
    fl = np.concatenate(flag_store) if flag_store else np.zeros((0, 3), bool)
    for k, flag in enumerate(flags):
        runs[flag] = fl[:, k]
    runs.index.name = "run"
    return SobolResult(study=study, indices=idx.table, runs=runs, seconds=seconds)


# -- the study-file section ----------------------------------------------------------------

_SOBOL_KEYS = {"n_base", "seed", "area", "n_resamples", "conf_level", "factors"}


def sobol_from_dict(data: dict[str, Any], *, source: str = "",
                    folder: Any = None) -> SobolStudy:
    """A :class:`SobolStudy` from a study file with a ``[sobol]`` section.

    The file's ``name``, ``description``, ``base``/``base_changes``, ``rules``,
    ``analysis`` (``v_max``, ``dv``, ``v_extend``) and ``compliance`` mean what they
    mean in a factorial study file (``datasets/studies/README.md``); the ``[sobol]``
    table holds ``n_base`` (a power of 2), ``seed``, ``area``, ``n_resamples``,
    ``conf_level`` and optionally ``factors``, a list of ``{name, range = [low, high],
    label}`` (default :data:`SOBOL_FACTORS`). A top-level ``factors`` list is not
    allowed with ``[sobol]``.

    Raises
    ------
    ParameterError
        Unknown or bad keys; the message starts with ``source``.
    """
    from .study import study_from_dict

    where = f"{source}: " if source else ""
    try:
        sec = data.get("sobol")
        if not isinstance(sec, dict):
            raise ParameterError("the [sobol] section must be a table")
        bad = sorted(set(sec) - _SOBOL_KEYS)
        if bad:
            raise ParameterError(f"unknown [sobol] key(s) {', '.join(bad)}")
        if "factors" in data:
            raise ParameterError("a Sobol study lists its factors in [sobol] (with ranges), "
                                 "not at the top level")
        an = dict(data.get("analysis", {}))
        if "flagged" in an:
            raise ParameterError("analysis.flagged does not apply to a Sobol study")
        # base, rules and compliance parsed exactly as for a factorial study file
        shell = {k: v for k, v in data.items() if k in ("name", "base", "base_changes",
                                                          "rules", "compliance")}
        shell["name"] = str(data.get("name", "sobol"))
        shell["factors"] = [{"name": "w", "levels": [0.9, 1.1]}]
        if "compliance" in shell:
            shell["compliance"] = {k: v for k, v in dict(shell["compliance"]).items()
                                   if k != "damping"}
        defn = study_from_dict(shell, folder=folder)
        facs = sec.get("factors")
        if facs is None:
            factors = SOBOL_FACTORS
        else:
            if not isinstance(facs, list) or not facs:
                raise ParameterError("[sobol] factors must be a non-empty list of tables")
            factors = []
            for i, f in enumerate(facs):
                if (not isinstance(f, dict) or "name" not in f or "range" not in f
                        or set(f) - {"name", "range", "label"}):
                    raise ParameterError(f"[sobol] factor {i + 1} must be a table with "
                                         f"'name', 'range' = [low, high] and optional 'label'")
                rng = f["range"]
                if not isinstance(rng, (list, tuple)) or len(rng) != 2:
                    raise ParameterError(f"[sobol] factor {f['name']!r}: range must be "
                                         f"[low, high]")
                factors.append(SobolFactor(str(f["name"]), rng[0], rng[1],
                                           str(f.get("label", ""))))
        bad = sorted(set(an) - {"v_max", "dv", "v_extend"})
        if bad:
            raise ParameterError(f"unknown analysis key(s) {', '.join(bad)}")
        return SobolStudy(
            name=defn.name, description=str(data.get("description", "")),
            factors=tuple(factors), n_base=sec.get("n_base", 1024), seed=sec.get("seed", 0),
            base=defn.base, compliance=defn.compliance or Compliance.assembly(),
            rules=defn.rules, v_max=an.get("v_max", 10.0), dv=an.get("dv", 0.01),
            v_extend=an.get("v_extend", 40.0), area=bool(sec.get("area", True)),
            n_resamples=sec.get("n_resamples", 100), conf_level=sec.get("conf_level", 0.95),
        )
    except (ParameterError, TypeError, ValueError) as exc:
        msg = str(exc)
        raise ParameterError(msg if msg.startswith(where) or not where else where + msg) from None
