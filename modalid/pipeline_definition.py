"""The pipeline definition: which tests, which modes, which bicycle (format and reader).

:func:`load_definition` reads and validates a definition file (TOML, or JSON by suffix;
format in ``datasets/pipeline/README.md``) into a frozen :class:`PipelineDefinition`:
the fork and wheel hammer tests with their :class:`ModeSelector`, the FRF estimator,
window and fit method, the ``modalid stiffness`` configuration, the bicycle parameters,
the speeds and, optionally, printed reference values to compare with.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from bikemodel import BicycleParameters, load_parameters
from bikemodel.core.config import ConfigTable
from bikemodel.core.fileio import check_input_file, read_mapping
from bikemodel.eigen import speed_grid
from bikemodel.errors import InputFileError, ParameterError
from bikemodel.stability import beyond_any_bicycle

from .data import PIPELINE_EXAMPLE
from .fit import METHODS
from .frf import ESTIMATORS
from .pipeline_uncertainty import UncertaintySettings
from .stiffness_config import StiffnessConfig, load_config
from .windows import WindowSettings

__all__ = [
    "DEFAULT_DEFINITION",
    "REFERENCE_KEYS",
    "CheckSettings",
    "ComponentSpec",
    "ModeSelector",
    "PipelineDefinition",
    "load_definition",
]

#: The bundled example: the paper's fork and wheel (synthetic tests), benchmark bicycle.
DEFAULT_DEFINITION = PIPELINE_EXAMPLE

#: Keys allowed in the ``[reference]`` table (printed values to compare with) and units.
REFERENCE_KEYS: Mapping[str, str] = MappingProxyType({
    "I_star": "kg m^2",
    "k_beta_f": "N m/rad",
    "k_beta_w": "N m/rad",
    "h_W": "m",
    "k_beta": "N m/rad",
    "c_beta": "N m s/rad",
    "weave_speed": "m/s",
    "capsize_speed": "m/s",
    "stable_range": "m/s",
    "rigid_weave_speed": "m/s",
    "rigid_capsize_speed": "m/s",
})

_MAX_SPEEDS = 100_001


#: Default relative tolerance of ``near_hz``: the chosen mode must lie within +-15 % of it.
#: Wide enough for a structure that differs from its nominal design by a few per cent
#: (the paper's modal and static stiffnesses differ by 8 %, i.e. 4 % in frequency), narrow
#: enough that the neighbouring mode of the bundled tests is never taken instead (the
#: wheel's next mode is 3.6 times higher, the fork's 1.18 times).
DEFAULT_NEAR_TOLERANCE = 0.15
#: Axis along which the chosen modes must move most (the paper picks the fork's lateral
#: bending and the wheel's diametric mode, both lateral: y in the frame x forward, y right).
DEFAULT_MODE_DIRECTION = "y"
_DIRECTIONS = ("x", "y", "z", "any")


@dataclass(frozen=True)
class ModeSelector:
    """How a fitted mode is recognised: by frequency (a band, or near a frequency) and shape.

    Attributes
    ----------
    band_hz : (float, float) or None
        ``(fmin, fmax)`` [Hz]: exactly one fitted mode (of the right direction) must lie in it.
    near_hz : float or None
        [Hz]: the fitted mode (of the right direction) nearest to it is taken, if it lies
        within ``tolerance``.
    where : str
        The definition field, for messages (e.g. ``"example.toml: [fork] lateral_mode"``).
    tolerance : float
        Relative tolerance of ``near_hz`` (default :data:`DEFAULT_NEAR_TOLERANCE`).
    direction : {"x", "y", "z", "any"}
        Global axis carrying most of the mode shape's squared amplitude
        (:func:`modalid.shapes.dominant_direction`); ``"any"``: not checked.
    """

    band_hz: tuple[float, float] | None
    near_hz: float | None
    where: str
    tolerance: float = DEFAULT_NEAR_TOLERANCE
    direction: str = DEFAULT_MODE_DIRECTION

    def describe(self) -> str:
        """In words, e.g. ``"the only fitted mode in 60-80 Hz"``."""
        shape = "" if self.direction == "any" else f", dominant direction {self.direction}"
        if self.band_hz is not None:
            return f"the only fitted mode in {self.band_hz[0]:g}-{self.band_hz[1]:g} Hz{shape}"
        return (f"the fitted mode nearest to {self.near_hz:g} Hz within "
                f"+-{100 * self.tolerance:g} %{shape}")

    def select(self, frequency_hz: np.ndarray,
               dominant: list[tuple[str, float]] | None = None) -> int:
        """Index of the chosen mode among ``frequency_hz`` [Hz].

        Parameters
        ----------
        frequency_hz : ndarray, shape (n_modes,)
        dominant : list of (str, float), optional
            Dominant direction and its fraction of each mode (``ModalFit.table`` columns
            ``dominant_direction``, ``dominant_fraction``); without it the direction is
            not checked.

        Raises
        ------
        ParameterError
            No mode (or more than one) in the band, none within the tolerance of
            ``near_hz``, or none there moving along ``direction``; the one-line message
            names the definition field, the expected frequency and every fitted mode with
            its direction.
        """
        f = np.asarray(frequency_hz, dtype=float)
        check_shape = self.direction != "any" and dominant is not None
        if dominant is None:
            dominant = [("?", math.nan)] * f.size
        found = ", ".join(f"{x:.4g} Hz ({d} {frac:.0%})" if math.isfinite(frac)
                          else f"{x:.4g} Hz" for x, (d, frac) in zip(f, dominant, strict=True))
        found = found or "none"
        if self.band_hz is not None:
            lo, hi = self.band_hz
            window = f"in {lo:g}-{hi:g} Hz"
            cand = np.flatnonzero((f >= lo) & (f <= hi))
        else:
            lo, hi = self.near_hz * (1 - self.tolerance), self.near_hz * (1 + self.tolerance)
            window = (f"within +-{100 * self.tolerance:g} % of {self.near_hz:g} Hz "
                      f"({lo:.4g}-{hi:.4g} Hz)")
            cand = np.flatnonzero((f >= lo) & (f <= hi))
        if cand.size == 0:
            raise ParameterError(f"{self.where}: no fitted mode {window} (fitted: {found}); "
                                 "the expected mode was not identified")
        if check_shape:
            right = np.array([i for i in cand if dominant[i][0] == self.direction], dtype=int)
            if right.size == 0:
                raise ParameterError(
                    f"{self.where}: no fitted mode {window} moves mainly along "
                    f"{self.direction} (fitted: {found}); the expected mode was not identified")
            cand = right
        if self.band_hz is not None:
            if cand.size != 1:
                raise ParameterError(f"{self.where}: {cand.size} fitted modes {window} "
                                     f"(fitted: {found}); narrow band_hz or use near_hz")
            return int(cand[0])
        return int(cand[np.argmin(np.abs(f[cand] - self.near_hz))])


@dataclass(frozen=True)
class ComponentSpec:
    """One tested component of the definition: its hammer test and the mode to use.

    Attributes
    ----------
    role : {"fork", "wheel"}
    test_path : Path
        Raw hammer test (HDF5 file or CSV manifest).
    mode_name : {"lateral", "diametric"}
        Which mode the stiffness chain needs from it (eq. 3 or eq. 7).
    selector : ModeSelector
    band_hz : (float, float) or None
        Band the modes are fitted in [Hz] (default: all lines).
    peaks_hz : tuple of float or None
        Approximate natural frequencies [Hz] (default: found automatically).
    """

    role: str
    test_path: Path
    mode_name: str
    selector: ModeSelector
    band_hz: tuple[float, float] | None = None
    peaks_hz: tuple[float, ...] | None = None


@dataclass(frozen=True)
class PipelineDefinition:
    """A validated pipeline definition (see ``datasets/pipeline/README.md``).

    Attributes
    ----------
    source : str
        The definition file.
    title : str
    fork, wheel : ComponentSpec
    estimator : {"H1", "H2"}
    window : WindowSettings
        Conditioning of every hit.
    method : {"circle", "peak", "lscf"}
        Modal fit (:data:`modalid.fit.METHODS`).
    stiffness_path : Path
    stiffness : StiffnessConfig
        The stiffness configuration as read; its modes are replaced by the fitted ones.
    parameters_path : Path or None
        Bicycle parameter file (``None``: the built-in benchmark).
    parameters : BicycleParameters
    speeds : (float, float, float)
        ``(start, stop, step)`` [m/s]: the speed range and the grid that brackets the
        critical speeds (each is then root-found to 1e-12 m/s).
    modes_speed : float
        Speed of the mode-shape diagram [m/s].
    gravity : float
        [m/s^2].
    reference : Mapping of str to float
        Printed values to compare with (keys of :data:`REFERENCE_KEYS`).
    reference_source : str
        Where they come from.
    uncertainty : UncertaintySettings
        The ``[uncertainty]`` table: bootstrap resamples, seed, on or off.
    checks : CheckSettings
        Plausibility checks of the result (``[checks]``).
    """

    source: str
    title: str
    fork: ComponentSpec
    wheel: ComponentSpec
    estimator: str
    window: WindowSettings
    method: str
    stiffness_path: Path
    stiffness: StiffnessConfig
    parameters_path: Path | None
    parameters: BicycleParameters
    speeds: tuple[float, float, float]
    modes_speed: float
    gravity: float
    reference: Mapping[str, float]
    reference_source: str
    uncertainty: UncertaintySettings = field(default_factory=UncertaintySettings)
    checks: CheckSettings = field(default_factory=lambda: CheckSettings())

    @property
    def speed_grid(self) -> np.ndarray:
        """The speeds of the eigenvalue sweep [m/s], ``start`` to ``stop`` by ``step``."""
        return speed_grid(*self.speeds)


#: Default tolerance between the modal and the static stiffness of the fork or the wheel
#: (relative to the static one): the paper's differ by 8 % (fork, eqs. 3 and 5) and 2 %
#: (wheel, eqs. 7 and 8); 20 % leaves room for a real test and still flags a wrong mode
#: (a mode at another frequency changes the modal stiffness by the square of the ratio).
DEFAULT_STATIC_TOLERANCE = 0.20
#: Default plausible range of k_beta [N m/rad]: a factor of about 3 to 4 either side of the
#: paper's front assemblies (k_beta_w = 2888, k_beta_f = 4725, k_beta = 4018).
DEFAULT_K_BETA_RANGE = (1000.0, 15000.0)


@dataclass(frozen=True)
class CheckSettings:
    """Plausibility checks of a pipeline result (``[checks]`` of the definition).

    Attributes
    ----------
    static_tolerance : float
        Largest accepted relative difference between the modal and the static stiffness of
        the fork (eqs. 3, 5) and of the wheel (eqs. 7, 8).
    k_beta_range : (float, float)
        Plausible k_beta [N m/rad].
    strict : bool
        Every plausibility warning is an error (``modalid pipeline --strict``).
    """

    static_tolerance: float = DEFAULT_STATIC_TOLERANCE
    k_beta_range: tuple[float, float] = DEFAULT_K_BETA_RANGE
    strict: bool = False


class _Section(ConfigTable):
    """One table of the definition (:class:`~bikemodel.core.config.ConfigTable`), with the
    definition's paths (relative to its file, checked to exist) and frequency bands."""

    def __init__(self, data: Any, name: str, source: str, base: Path):
        super().__init__(data, name, source, base, error=ParameterError)

    def _child(self, data: Any, where: str) -> _Section:
        return _Section(data, where, self.source, self.base)

    def path(self, key: str, *, required: bool = True, kind: str = "file") -> Path | None:
        """A path relative to the definition file; it must exist."""
        if key not in self.data:
            if required:
                raise ParameterError(f"{self.field(key)}: missing ({kind} path)")
            return None
        p = Path(self.string(key))
        # normalised, so that messages and the report show datasets/fork/fork.h5,
        # not datasets/pipeline/../fork/fork.h5
        p = Path(os.path.normpath(p if p.is_absolute() else self.base / p))
        if not p.exists():
            raise InputFileError(f"{self.field(key)}: {p}: no such file or folder")
        if not p.is_dir():
            check_input_file(p, what=kind, max_bytes=None)
        elif kind == "hammer test" and not (p / "manifest.csv").is_file():
            raise InputFileError(f"{self.field(key)}: {p}: a folder without manifest.csv")
        return p

    def band(self, key: str) -> tuple[float, float] | None:
        if key not in self.data:
            return None
        v = self.get(key)
        if (not isinstance(v, (list, tuple)) or len(v) != 2
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
                or not all(math.isfinite(x) for x in v) or not 0 <= v[0] < v[1]):
            raise ParameterError(f"{self.field(key)}: must be [FMIN, FMAX] in Hz with "
                                 f"0 <= FMIN < FMAX, not {v!r}")
        return float(v[0]), float(v[1])


def _read_file(path: Path) -> dict[str, Any]:
    if path.is_dir():
        raise InputFileError(f"{path}: is a folder; give the pipeline definition file "
                             "(TOML, or JSON with a .json suffix)")
    return read_mapping(path, default="toml")


def _component(top: _Section, role: str, mode_name: str) -> ComponentSpec:
    sec = top.sub(role, required=True)
    test_path = sec.path("test", kind="hammer test")
    key = f"{mode_name}_mode"
    chooser = sec.sub(key)
    if chooser is None:
        raise ParameterError(f"{sec.field(key)}: missing (give {{ band_hz = [FMIN, FMAX] }} "
                             "or { near_hz = F })")
    where = f"{sec.source}: [{sec.where}] {key}"
    band = chooser.band("band_hz")
    near = chooser.number("near_hz")
    if (band is None) == (near is None):
        raise ParameterError(f"{where}: give exactly one of band_hz = [FMIN, FMAX] and "
                             "near_hz = F")
    tolerance = chooser.number("tolerance", DEFAULT_NEAR_TOLERANCE)
    if chooser.has("tolerance") and band is not None:
        raise ParameterError(f"{where}: tolerance goes with near_hz, not band_hz")
    if not 0 < tolerance < 10:
        raise ParameterError(f"{chooser.field('tolerance')}: must be a relative tolerance in "
                             f"(0, 10), not {tolerance!r}")
    direction = chooser.string("direction", DEFAULT_MODE_DIRECTION, _DIRECTIONS)
    chooser.finish()
    fit_band = sec.band("band_hz")
    peaks = None
    if sec.has("peaks_hz"):
        v = sec.get("peaks_hz")
        ok = (isinstance(v, list) and v and all(
            not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)
            and x > 0 for x in v) and all(b > a for a, b in itertools.pairwise(v)))
        if not ok:
            raise ParameterError(f"{sec.field('peaks_hz')}: must be a list of increasing "
                                 f"positive frequencies [Hz], not {v!r}")
        peaks = tuple(float(x) for x in v)
    sec.finish()
    return ComponentSpec(role=role, test_path=test_path, mode_name=mode_name,
                         selector=ModeSelector(band, near, where, tolerance, direction),
                         band_hz=fit_band,
                         peaks_hz=peaks)


def load_definition(path: str | Path | None = None) -> PipelineDefinition:
    """Read and validate a pipeline definition (TOML, or JSON by its ``.json`` suffix).

    Every file it names must exist; the stiffness configuration and the bicycle
    parameters are read and checked here (the hammer tests are read by
    :func:`run_pipeline`). Relative paths are relative to the definition file.

    Parameters
    ----------
    path : path-like, optional
        Default :data:`DEFAULT_DEFINITION`, the bundled example.

    Raises
    ------
    BikemodelError
        ``InputFileError`` or ``ParameterError`` (or a ``DataError`` from a file it
        names) whose one-line message names the file and the field.
    """
    p = Path(DEFAULT_DEFINITION if path is None else path)
    source = str(p)
    top = _Section(_read_file(p), "top level", source, p.parent)
    title = top.string("title", default=p.stem)
    fork = _component(top, "fork", "lateral")
    wheel = _component(top, "wheel", "diametric")

    proc = top.sub("processing") or _Section({}, "processing", source, p.parent)
    estimator = proc.string("estimator", "H1", ESTIMATORS)
    method = proc.string("method", "circle", METHODS)
    exp_final = proc.number("exp_final")
    exp_tau = proc.number("exp_tau_s")
    if exp_final is not None and exp_tau is not None:
        raise ParameterError(f"{proc.field('exp_final')}: give at most one of exp_final and "
                             "exp_tau_s")
    if exp_final is not None and not exp_final < 1:
        raise ParameterError(f"{proc.field('exp_final')}: must lie in (0, 1), not {exp_final!r}")
    try:
        window = WindowSettings(exp_final=exp_final, exp_tau_s=exp_tau)
    except ValueError as exc:
        raise ParameterError(f"{source}: [processing] {exc}") from None
    proc.finish()

    stiff = top.sub("stiffness", required=True)
    stiffness_path = stiff.path("config", kind="modalid stiffness configuration")
    stiff.finish()
    stiffness = load_config(stiffness_path)

    bike = top.sub("bicycle", required=True)
    parameters_path = bike.path("parameters", required=False)
    parameters = (BicycleParameters.benchmark() if parameters_path is None
                  else load_parameters(parameters_path))
    speeds_sec = bike.sub("speeds")
    if speeds_sec is None:
        speeds = (0.0, 10.0, 0.01)
    else:
        start = speeds_sec.number("start", 0.0, allow_zero=True)
        stop = speeds_sec.number("stop", 10.0)
        step = speeds_sec.number("step", 0.01)
        speeds_sec.finish()
        if not start < stop:
            raise ParameterError(f"{speeds_sec.field('stop')}: must be above start "
                                 f"({start:g} m/s), not {stop:g}")
        if (msg := beyond_any_bicycle(speeds_sec.field("stop"), stop)) is not None:
            raise ParameterError(msg)
        if step > stop - start:
            raise ParameterError(f"{speeds_sec.field('step')}: must be at most stop - start")
        if (stop - start) / step + 1 > _MAX_SPEEDS:
            raise ParameterError(f"{speeds_sec.field('step')}: more than {_MAX_SPEEDS - 1} "
                                 "speeds; use a larger step")
        speeds = (start, stop, step)
    modes_speed = bike.number("modes_speed", 5.0, allow_zero=True)
    if not speeds[0] <= modes_speed <= speeds[1]:
        raise ParameterError(f"{bike.field('modes_speed')}: {modes_speed:g} m/s lies outside "
                             f"the speeds {speeds[0]:g}-{speeds[1]:g} m/s")
    gravity = bike.number("gravity", 9.81)
    if not gravity <= 100.0:
        raise ParameterError(f"{bike.field('gravity')}: {gravity:g} m/s^2 is not a "
                             "planet's gravity (at most 100)")
    bike.finish()

    unc = top.sub("uncertainty")
    uncertainty = UncertaintySettings()
    if unc is not None:
        enabled = unc.get("enabled", True)
        if not isinstance(enabled, bool):
            raise ParameterError(f"{unc.field('enabled')}: must be true or false, not "
                                 f"{enabled!r}")
        options = {"enabled": enabled}
        for key in ("resamples", "seed"):
            if unc.has(key):
                options[key] = unc.get(key)
        try:
            uncertainty = UncertaintySettings(**options)
        except ValueError as exc:
            raise ParameterError(f"{source}: [uncertainty] {exc}") from None
        unc.finish()

    ref = top.sub("reference")
    reference: dict[str, float] = {}
    reference_source = ""
    if ref is not None:
        reference_source = ref.string("source", "") or ""
        for key in REFERENCE_KEYS:
            v = ref.number(key, positive=False)
            if v is not None:
                reference[key] = v
        ref.finish()
    checks = CheckSettings()
    chk = top.sub("checks")
    if chk is not None:
        tol = chk.number("static_tolerance", DEFAULT_STATIC_TOLERANCE)
        k_range = DEFAULT_K_BETA_RANGE
        if chk.has("k_beta_range"):
            v = chk.get("k_beta_range")
            if (not isinstance(v, list) or len(v) != 2 or any(
                    isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)
                    or not all(math.isfinite(x) for x in v) or not 0 < v[0] < v[1]):
                raise ParameterError(f"{chk.field('k_beta_range')}: must be [MIN, MAX] in "
                                     f"N m/rad with 0 < MIN < MAX, not {v!r}")
            k_range = (float(v[0]), float(v[1]))
        strict = chk.get("strict", False)
        if not isinstance(strict, bool):
            raise ParameterError(f"{chk.field('strict')}: must be true or false, not {strict!r}")
        chk.finish()
        checks = CheckSettings(tol, k_range, strict)
    top.finish()
    return PipelineDefinition(
        source=source, title=title, fork=fork, wheel=wheel, estimator=estimator,
        window=window, method=method, stiffness_path=stiffness_path, stiffness=stiffness,
        parameters_path=parameters_path, parameters=parameters, speeds=speeds,
        modes_speed=modes_speed, gravity=gravity, reference=MappingProxyType(reference),
        reference_source=reference_source, uncertainty=uncertainty, checks=checks)


