"""Read and write raw impact-hammer tests: an HDF5 layout and a CSV layout.

Both layouts hold the same thing, a :class:`~modalid.records.HammerTest`; the README
("Raw hammer-test files") documents them with examples. In short:

HDF5 (``layout_version`` 1), one file per test::

    /                                  attrs: layout_version=1, kind="modalid.hammer_test",
                                              name, metadata (JSON text),
                                              measurements ("<point_id>/<excitation_id>" in
                                              order) [optional; else group order]
    /mesh/point_id                     (n_points,) str
    /mesh/coordinates                  (n_points, 3) float, attr units="m"
    /mesh/edges                        (n_edges, 2) str            [optional]
    /points/<point_id>/                attrs: coordinates (3,) [m]
    /points/<point_id>/<excitation_id>/    attrs: excitation_point, excitation_direction (3,),
                                              channel_names (response channels, in order)
    /points/<point_id>/<excitation_id>/<hit_id>/   attrs: fs [Hz], t0 [s]
        force                          (n,) attrs: units ("N", "kN", "lbf"), full_scale [optional]
        <channel> (e.g. ax, ay, az)    (n,) attrs: units ("m/s^2", "g", "mm/s^2"),
                                              direction (3,), full_scale [optional]

CSV: a folder with ``manifest.csv`` (one row per hit file) and one CSV per hit whose header
names the columns with their units, ``time [s]``, ``force [N]``, ``ax [m/s^2]``..., in any
order. An optional ``manifest.json`` beside the manifest holds the test name, the whole mesh (point
coordinates, in order), mesh edges and free metadata.

Everything is validated on load; every problem raises :class:`~modalid.errors.DataError`
naming the file, the channel and the sample. Writers are atomic: a failed save leaves no
partial file or folder behind.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np

from bikemodel.core.fileio import atomic_path
from bikemodel.core.units import (
    ACCELERATION_UNITS,
    FORCE_UNITS,
    TIME_UNITS,
    unit_quantity,
)

from ..errors import DataError
from ..records import AXIS_NAMES, HammerTest, Hit, Measurement
from .daq import VOLTAGE_UNITS, channel_factor, parse_numbers, read_table

if TYPE_CHECKING:
    import h5py

__all__ = [
    "LAYOUT_VERSION",
    "MANIFEST_NAME",
    "check_impact",
    "load_test",
    "save_test",
]

#: The root attribute ``kind`` of a hammer-test file.
KIND = "modalid.hammer_test"
#: Version of both file layouts written by :func:`save_test`.
LAYOUT_VERSION = 1
#: File name of the manifest inside a CSV test folder.
MANIFEST_NAME = "manifest.csv"
#: Optional side file of a CSV test folder (name, mesh, edges, metadata).
SIDECAR_NAME = "manifest.json"

#: A force record is an impact only if its largest excursion from the median exceeds this
#: many robust noise standard deviations (1.4826 * median absolute deviation). The maximum
#: of 10^5 Gaussian samples is about 4.4 sigma, so pure noise never passes.
IMPACT_MIN_PEAK_TO_NOISE = 10.0

#: Relative tolerance on the spacing of a CSV time column (printed times are rounded).
TIME_STEP_RTOL = 1e-2

_HEADER_RE = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*\[(?P<unit>[^\[\]]*)\]\s*$")
_HDF5_SUFFIXES = (".h5", ".hdf5")


# --------------------------------------------------------------------------- validation

def check_impact(force: np.ndarray, where: str) -> None:
    """Raise :class:`DataError` unless ``force`` holds an impact clearly above its noise.

    Parameters
    ----------
    force : ndarray, shape (n_samples,)
        Force record [any unit].
    where : str
        File and channel, for the message.

    Notes
    -----
    The noise level is the robust standard deviation ``1.4826 * MAD`` of the whole record
    (an impact occupies a few samples, so it hardly moves the median). The record passes
    if ``max |f - median(f)| > IMPACT_MIN_PEAK_TO_NOISE * sigma`` (and is not all equal).
    """
    f = np.asarray(force, dtype=float)
    dev = np.abs(f - np.median(f))
    peak = float(dev.max()) if dev.size else 0.0
    sigma = 1.4826 * float(np.median(dev)) if dev.size else 0.0
    if peak == 0.0 or peak <= IMPACT_MIN_PEAK_TO_NOISE * sigma:
        k = int(np.argmax(dev)) if dev.size else 0
        raise DataError(
            f"{where}: no impact found: the largest excursion ({peak:.4g} at sample {k}) "
            f"is not clearly above the noise (robust std {sigma:.4g}; needs "
            f"> {IMPACT_MIN_PEAK_TO_NOISE:g} x)"
        )


def _check_finite(x: np.ndarray, where: str) -> None:
    bad = ~np.isfinite(x)
    if bad.any():
        k = int(np.argmax(bad))
        raise DataError(f"{where}: non-finite value {float(x[k])} at sample {k}")


def _unit_factor(unit: str, table: dict[str, float], where: str, kind: str) -> float:
    """SI factor of a ``kind`` unit of any spelling (read by its dimensions,
    :func:`bikemodel.core.units.unit_quantity`); ``table``'s spellings name the usual ones
    in the message."""
    found = unit_quantity(unit.strip(), (kind,))
    if found is None:
        raise DataError(
            f"{where}: unknown {kind} unit {unit!r}; accepted: {', '.join(table)}"
        )
    return found[1]


def _parse_direction(token: str, where: str) -> np.ndarray:
    """``"+x"``, ``"-y"`` ... or three numbers ``"0 0.7071 0.7071"`` -> unit vector."""
    t = token.strip()
    m = re.fullmatch(r"([+-]?)([xyzXYZ])", t)
    if m:
        v = np.zeros(3)
        v[AXIS_NAMES.index(m.group(2).lower())] = -1.0 if m.group(1) == "-" else 1.0
        return v
    try:
        v = np.array([float(s) for s in t.replace(",", " ").split()], dtype=float)
    except ValueError:
        v = np.array([])
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0:
        raise DataError(
            f"{where}: direction {token!r} is neither a signed axis (+x, -y, ...) nor "
            "three numbers"
        )
    n = np.linalg.norm(v)
    if abs(n - 1.0) > 1e-3:
        raise DataError(f"{where}: direction {token!r} is not a unit vector (norm {n:.6g})")
    return v / n


def _format_direction(v: np.ndarray) -> str:
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) < 1e-9:
        return ("+" if v[k] > 0 else "-") + AXIS_NAMES[k]
    return " ".join(f"{c:.12g}" for c in v)


def _check_name(name: str, what: str) -> None:
    if not name or "/" in name or name.strip() != name or name in (".", ".."):
        raise DataError(f"{what} {name!r} cannot be used as a group/file name "
                        "(empty, contains '/', or has surrounding spaces)")


# --------------------------------------------------------------------------- public API

def load_test(path: str | os.PathLike, *, delimiter: str | None = None,
              decimal: str | None = None) -> HammerTest:
    """Read a raw hammer test, dispatching on the suffix of ``path``.

    Parameters
    ----------
    path : path-like
        ``*.h5`` / ``*.hdf5`` (HDF5 layout), ``*.csv`` (a CSV manifest), ``*.uff`` / ``*.unv`` / ``*.ufb``
        (UFF time records, :func:`modalid.formats.uff.load_uff_test`) or a folder holding
        ``manifest.csv``.
    delimiter, decimal : str, optional
        CSV layout only: the field delimiter (``","``, ``";"`` or ``"\t"``) and decimal mark
        (``"."`` or ``","``) of the manifest and the hit files. Default: the side file's
        ``"delimiter"`` / ``"decimal"`` keys, else detected per file
        (:func:`modalid.formats.daq.sniff_dialect`).

    Returns
    -------
    HammerTest
        Channels converted to SI (N, m/s^2); ``source`` fields name the file.

    Raises
    ------
    DataError
        Missing file, unsupported suffix, or any problem listed in the module docstring:
        non-uniform or decreasing time, NaN/inf, channels of different length, missing
        columns/datasets/attributes, a force channel with no impact, an unknown unit, a bad
        manifest row. The message names file, channel and sample.
    """
    p = Path(path)
    if p.is_dir():
        p = p / MANIFEST_NAME
    if not p.exists():
        raise DataError(f"{p}: no such file")
    suffix = p.suffix.lower()
    if suffix in _HDF5_SUFFIXES:
        return _load_hdf5(p)
    if suffix == ".csv":
        from bikemodel.core.fileio import check_input_file

        from .h5safe import malformed_as

        check_input_file(p, what="CSV manifest", error=DataError)
        with malformed_as(p, DataError):
            return _load_csv(p, delimiter=delimiter, decimal=decimal)
    if suffix in (".uff", ".unv", ".ufb"):
        from .uff import load_uff_test

        return load_uff_test(p)
    raise DataError(f"{p}: unsupported file type {p.suffix!r} (use .h5, .hdf5, a .csv manifest "
                    "or a .uff/.unv/.ufb file)")


def save_test(test: HammerTest, path: str | os.PathLike, *,
              fmt: Literal["hdf5", "csv"] = "hdf5") -> Path:
    """Write ``test`` atomically in the HDF5 or CSV layout.

    Parameters
    ----------
    test : HammerTest
        The test to write. Channels are stored as float32 (about 7 significant digits)
        in N and m/s^2.
    path : path-like
        ``fmt="hdf5"``: the file to write. ``fmt="csv"``: the folder to create (or replace)
        holding ``manifest.csv``, ``manifest.json`` and one CSV per hit.
    fmt : {"hdf5", "csv"}
        File layout.

    Returns
    -------
    Path
        The HDF5 file or the CSV manifest written.

    Raises
    ------
    ValueError
        Unknown ``fmt``.
    DataError
        A point, excitation or hit id that cannot be a group or file name.
    """
    if fmt not in ("hdf5", "csv"):
        raise ValueError(f"fmt must be 'hdf5' or 'csv', not {fmt!r}")
    for m in test.measurements:
        _check_name(m.point_id, "point id")
        _check_name(m.excitation_id, "excitation id")
        for h in m.hits:
            _check_name(h.hit_id, "hit id")
        for c in m.channel_names:
            if c in ("force", "time"):
                raise DataError(f"response channel name {c!r} is reserved")
    if fmt == "hdf5":
        return _save_hdf5(test, Path(path))
    return _save_csv(test, Path(path))


# --------------------------------------------------------------------------- HDF5

def _metadata_json(test: HammerTest) -> str:
    try:
        return json.dumps(dict(test.metadata), allow_nan=True)
    except TypeError as exc:
        raise DataError(f"test {test.name!r}: metadata is not JSON-serialisable ({exc})") from None


def _save_hdf5(test: HammerTest, path: Path) -> Path:
    import h5py

    str_dt = h5py.string_dtype()
    comp = {"compression": "gzip", "compression_opts": 9, "shuffle": True}
    with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
        f.attrs["layout_version"] = LAYOUT_VERSION
        f.attrs["measurements"] = [f"{m.point_id}/{m.excitation_id}" for m in test.measurements]
        f.attrs["kind"] = "modalid.hammer_test"
        f.attrs["name"] = test.name
        f.attrs["metadata"] = _metadata_json(test)
        mesh = f.create_group("mesh")
        mesh.create_dataset("point_id", data=np.array(test.points.index, dtype=object),
                            dtype=str_dt)
        c = mesh.create_dataset("coordinates", data=test.points.to_numpy(dtype=float))
        c.attrs["units"] = "m"
        if test.edges:
            mesh.create_dataset("edges", data=np.array(test.edges, dtype=object), dtype=str_dt)
        pts = f.create_group("points", track_order=True)
        for m in test.measurements:
            if m.point_id not in pts:
                pts.create_group(m.point_id, track_order=True)
            gp = pts[m.point_id]
            gp.attrs["coordinates"] = m.coordinates
            ge = gp.create_group(m.excitation_id, track_order=True)
            ge.attrs["excitation_point"] = m.excitation_point
            ge.attrs["excitation_direction"] = m.excitation_direction
            ge.attrs["channel_names"] = list(m.channel_names)
            for h in m.hits:
                gh = ge.create_group(h.hit_id, track_order=True)
                gh.attrs["fs"] = h.fs
                gh.attrs["t0"] = h.t0
                d = gh.create_dataset("force", data=h.force.astype(np.float32), **comp)
                d.attrs["units"] = "N"
                if h.force_range is not None:
                    d.attrs["full_scale"] = h.force_range
                for k, name in enumerate(m.channel_names):
                    d = gh.create_dataset(name, data=h.response[k].astype(np.float32), **comp)
                    d.attrs["units"] = "m/s^2"
                    d.attrs["direction"] = m.response_directions[k]
                    if h.response_range is not None:
                        d.attrs["full_scale"] = h.response_range
    return path


#: The attributes of a channel's dataset that are read.
CHANNEL_ATTRS = ("units", "sensitivity", "sensitivity_units", "full_scale", "direction")


def _read_attrs(obj, names: tuple[str, ...]) -> dict:
    """The attributes ``names`` that ``obj`` has, read once: each HDF5 look-up costs
    ~0.1 ms, and a test has hundreds of channels. Others (a vendor's) are not read."""
    present = set(obj.attrs)
    return {n: obj.attrs[n] for n in names if n in present}


def _attr(obj, name: str, where: str):
    """Attribute ``name`` of an HDF5 object, or of a dict of attributes already read."""
    attrs = obj if isinstance(obj, dict) else obj.attrs
    if name not in attrs:
        raise DataError(f"{where}: missing attribute {name!r}")
    v = attrs[name]
    return v.decode() if isinstance(v, bytes) else v


def _float_attr(obj, name: str, where: str) -> float:
    v = _attr(obj, name, where)
    try:
        x = float(np.asarray(v).reshape(()))
    except (TypeError, ValueError):
        raise DataError(f"{where}: attribute {name!r} must be a number, not {v!r}") from None
    if not np.isfinite(x):
        raise DataError(f"{where}: attribute {name!r} is not finite ({x})")
    return x


def _vec_attr(obj, name: str, where: str) -> np.ndarray:
    raw = _attr(obj, name, where)
    try:
        v = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{where}: attribute {name!r} must be 3 finite numbers, not "
                        f"{raw!r}") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise DataError(f"{where}: attribute {name!r} must be 3 finite numbers, not {v.tolist()}")
    return v


def _str_list(v, what: str = "") -> list[str]:
    items = np.atleast_1d(v)
    if what and not all(isinstance(s, (str, bytes)) for s in items):
        raise DataError(f"{what}: must be a list of names, not {v!r}")
    return [s.decode() if isinstance(s, bytes) else str(s) for s in items]


def _read_channel(group, name: str, where: str, units: dict[str, float], kind: str):
    import h5py

    try:
        d = group[name]     # (group.get looks the name up twice)
    except KeyError:
        d = None
    if not isinstance(d, h5py.Dataset):
        raise DataError(f"{where}: missing dataset {name!r}")
    w = f"{where}/{name}"
    if d.ndim != 1:
        raise DataError(f"{w}: must be 1-D, has shape {d.shape}")
    if d.dtype.kind not in "iuf":
        raise DataError(f"{w}: must hold real numbers, not {d.dtype} data")
    attrs = _read_attrs(d, CHANNEL_ATTRS)
    unit = str(_attr(attrs, "units", w))
    if unit.strip() in VOLTAGE_UNITS:
        # a raw DAQ channel: attributes sensitivity and sensitivity_units convert it
        sens = _float_attr(attrs, "sensitivity", w) if "sensitivity" in attrs else None
        sens_unit = str(_attr(attrs, "sensitivity_units", w)) if "sensitivity_units" in attrs \
            else None
        factor = channel_factor(unit, kind, w, sensitivity=sens, sensitivity_unit=sens_unit)
    else:
        factor = _unit_factor(unit, units, w, kind)
    x = d[()].astype(float)
    _check_finite(x, w)
    full = None
    if "full_scale" in attrs:
        full = _float_attr(attrs, "full_scale", w) * factor
        if full <= 0:
            raise DataError(f"{w}: attribute 'full_scale' must be positive")
    return x * factor, full, attrs


def _is_int_scalar(v) -> bool:
    return (np.ndim(v) == 0 and isinstance(v, (int, np.integer))) and not isinstance(v, bool)


def _load_hdf5(path: Path) -> HammerTest:
    from .h5safe import malformed_as, open_hdf5

    with open_hdf5(path, error=DataError, what="hammer-test file") as f, \
            malformed_as(path, DataError):
        return _parse_hdf5(f, path)


def _parse_hdf5(f: h5py.File, path: Path) -> HammerTest:
    import pandas as pd

    root = f"{path}"
    kind = f.attrs.get("kind", KIND)
    kind = kind.decode() if isinstance(kind, bytes) else kind
    if kind != KIND:
        raise DataError(f"{root}: root attribute kind={kind!r} is not a raw hammer test "
                        f"({KIND!r})")
    version = _attr(f, "layout_version", root)
    if not _is_int_scalar(version) or int(version) != LAYOUT_VERSION:
        raise DataError(f"{root}: layout_version {version} is not supported "
                        f"(this version reads {LAYOUT_VERSION})")
    name = str(_attr(f, "name", root))
    from bikemodel.core.fileio import parse_json

    metadata = parse_json(str(f.attrs.get("metadata", "{}")), f"{root}: attribute 'metadata'",
                          error=DataError)
    if not isinstance(metadata, dict):
        raise DataError(f"{root}: attribute 'metadata' must be a JSON object")
    for g in ("mesh", "points"):
        if g not in f:
            raise DataError(f"{root}: missing group '/{g}'")
    mesh = f["mesh"]
    for d in ("point_id", "coordinates"):
        if d not in mesh:
            raise DataError(f"{root}: missing dataset '/mesh/{d}'")
    ids = _str_list(mesh["point_id"][()])
    coords = np.asarray(mesh["coordinates"][()], dtype=float)
    if coords.shape != (len(ids), 3) or not np.all(np.isfinite(coords)):
        raise DataError(f"{root}/mesh/coordinates: must be {len(ids)} x 3 finite numbers, "
                        f"has shape {coords.shape}")
    points = pd.DataFrame(coords, index=pd.Index(ids, name="point_id"),
                          columns=list(AXIS_NAMES))
    edges = ()
    if "edges" in mesh:
        e = np.asarray(mesh["edges"][()])
        edges = tuple(tuple(_str_list(row)) for row in e.reshape(-1, 2))
    # measurement order: the optional root attribute, else the groups' order
    if "measurements" in f.attrs:
        order = [tuple(s.split("/", 1)) for s in _str_list(f.attrs["measurements"],
                                                            f"{root}: attribute measurements")]
        if any(len(o) != 2 for o in order):
            raise DataError(f"{root}: attribute measurements must name 'point/excitation' "
                            "groups")
    else:
        order = [(pid, exc) for pid, gp in f["points"].items() for exc in gp]
    measurements = []
    for pid, exc_id in order:
        wp = f"{root}:/points/{pid}"
        if pid not in f["points"]:
            raise DataError(f"{wp}: missing group (listed in the root 'measurements')")
        gp = f["points"][pid]
        xyz = _vec_attr(gp, "coordinates", wp)
        if exc_id not in gp:
            raise DataError(f"{wp}/{exc_id}: missing group")
        ge = gp[exc_id]
        we = f"{wp}/{exc_id}"
        exc_point = str(_attr(ge, "excitation_point", we))
        exc_dir = _vec_attr(ge, "excitation_direction", we)
        channels = _str_list(_attr(ge, "channel_names", we), f"{we}: attribute channel_names")
        hits, dirs = [], None
        for hit_id, gh in ge.items():
            wh = f"{we}/{hit_id}"
            hit_attrs = _read_attrs(gh, ("fs", "t0"))
            fs = _float_attr(hit_attrs, "fs", wh)
            if fs <= 0:
                raise DataError(f"{wh}: attribute 'fs' must be positive, not {fs}")
            t0 = _float_attr(hit_attrs, "t0", wh)
            force, f_range, _ = _read_channel(gh, "force", wh, FORCE_UNITS, "force")
            check_impact(force, f"{wh}/force")
            resp, r_ranges, hdirs = [], [], []
            for ch in channels:
                x, rr, d = _read_channel(gh, ch, wh, ACCELERATION_UNITS, "acceleration")
                if x.shape != force.shape:
                    raise DataError(f"{wh}/{ch}: has {x.size} samples but force has "
                                    f"{force.size}")
                v = _vec_attr(d, "direction", f"{wh}/{ch}")
                if abs(np.linalg.norm(v) - 1.0) > 1e-6:
                    raise DataError(f"{wh}/{ch}: attribute 'direction' is not a unit "
                                    f"vector ({v.tolist()})")
                resp.append(x)
                hdirs.append(v)
                if rr is not None:
                    r_ranges.append(rr)
            hdirs = np.array(hdirs)
            if dirs is None:
                dirs = hdirs
            elif not np.allclose(dirs, hdirs):
                raise DataError(f"{wh}: channel directions differ from the other hits "
                                "of this point")
            hits.append(Hit(fs=fs, force=force, response=np.array(resp), t0=t0,
                            hit_id=hit_id, source=f"{wh}", force_range=f_range,
                            response_range=min(r_ranges) if r_ranges else None))
        if not hits:
            raise DataError(f"{we}: no hit groups")
        measurements.append(Measurement(
            point_id=pid, coordinates=xyz, channel_names=tuple(channels),
            response_directions=dirs, excitation_id=exc_id,
            excitation_point=exc_point, excitation_direction=exc_dir,
            hits=tuple(hits)))
    if not measurements:
        raise DataError(f"{root}: no measurements under '/points'")
    return HammerTest(name=name, measurements=tuple(measurements), points=points,
                      source=str(path), metadata=metadata, edges=edges)


# --------------------------------------------------------------------------- CSV

#: Manifest columns: name -> required?
MANIFEST_COLUMNS = {
    "point_id": True, "x [m]": True, "y [m]": True, "z [m]": True,
    "channels": True, "directions": True,
    "excitation_id": True, "excitation_point": True, "excitation_direction": True,
    "hit_id": True, "file": True,
    "force_full_scale [N]": False, "response_full_scale [m/s^2]": False,
}


def _hit_file_name(m: Measurement, h: Hit) -> str:
    return f"{m.point_id}_{m.excitation_id}_{h.hit_id}.csv"


def _fmt_array(x: np.ndarray, fmt: str) -> np.ndarray:
    return np.char.mod(fmt, x)


def _write_hit_csv(path: Path, m: Measurement, h: Hit) -> None:
    cols = {"time [s]": _fmt_array(h.time, "%.10g"),
            "force [N]": _fmt_array(h.force.astype(np.float32).astype(float), "%.9g")}
    for k, name in enumerate(m.channel_names):
        cols[f"{name} [m/s^2]"] = _fmt_array(h.response[k].astype(np.float32).astype(float),
                                             "%.9g")
    lines = [",".join(cols)]
    lines.extend(",".join(row) for row in zip(*cols.values(), strict=True))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _save_csv(test: HammerTest, folder: Path) -> Path:
    import pandas as pd

    folder = folder.resolve()
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=folder.parent))
    try:
        rows = []
        for m in test.measurements:
            for h in m.hits:
                fname = _hit_file_name(m, h)
                _write_hit_csv(tmp / fname, m, h)
                rows.append({
                    "point_id": m.point_id,
                    "x [m]": repr(float(m.coordinates[0])),
                    "y [m]": repr(float(m.coordinates[1])),
                    "z [m]": repr(float(m.coordinates[2])),
                    "channels": ";".join(m.channel_names),
                    "directions": ";".join(_format_direction(d) for d in m.response_directions),
                    "excitation_id": m.excitation_id,
                    "excitation_point": m.excitation_point,
                    "excitation_direction": _format_direction(m.excitation_direction),
                    "hit_id": h.hit_id,
                    "file": fname,
                    "force_full_scale [N]": "" if h.force_range is None else repr(h.force_range),
                    "response_full_scale [m/s^2]":
                        "" if h.response_range is None else repr(h.response_range),
                })
        pd.DataFrame(rows, columns=list(MANIFEST_COLUMNS)).to_csv(tmp / MANIFEST_NAME,
                                                                  index=False)
        mesh = {pid: [float(v) for v in row] for pid, row in
                zip(test.points.index, test.points.to_numpy(), strict=True)}
        sidecar = {"layout_version": LAYOUT_VERSION, "kind": "modalid.hammer_test",
                   "name": test.name, "edges": [list(e) for e in test.edges],
                   "mesh": mesh, "metadata": json.loads(_metadata_json(test))}
        (tmp / SIDECAR_NAME).write_text(json.dumps(sidecar, indent=1) + "\n", encoding="utf-8")
        _replace_dir(tmp, folder)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return folder / MANIFEST_NAME


def _replace_dir(new: Path, target: Path) -> None:
    """Move folder ``new`` to ``target``, replacing an existing ``target`` folder."""
    if not target.exists():
        os.rename(new, target)
        return
    if not target.is_dir():
        raise DataError(f"{target}: exists and is not a folder; cannot write a CSV test there")
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
    os.rmdir(old)
    os.rename(target, old)
    try:
        os.rename(new, target)
    except BaseException:
        os.rename(old, target)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _parse_header(columns: Iterable[str], where: str) -> dict[str, tuple[str, str]]:
    """Map channel name -> (column label, unit) from ``"name [unit]"`` headers."""
    out = {}
    for col in columns:
        m = _HEADER_RE.match(str(col))
        if not m:
            raise DataError(f"{where}: column header {col!r} does not read 'name [unit]'")
        name = m.group("name").strip()
        if name in out:
            raise DataError(f"{where}: column {name!r} appears twice")
        out[name] = (col, m.group("unit").strip())
    return out


class _Sensitivity(NamedTuple):
    """Transducer sensitivities of a manifest row: values and their units (None: none given)."""

    force: float | None = None
    force_unit: str | None = None
    response: tuple[float, ...] | None = None
    response_unit: str | None = None


_NO_SENSITIVITY = _Sensitivity()


def _read_hit_csv(path: Path, channels: list[str], hit_id: str,
                  f_range: float | None, r_range: float | None, *,
                  delimiter: str | None = None, decimal: str | None = None,
                  sensitivity: _Sensitivity | None = None) -> Hit:
    sensitivity = _NO_SENSITIVITY if sensitivity is None else sensitivity
    if not path.exists():
        raise DataError(f"{path}: no such file (listed in the manifest)")
    df, dialect = read_table(path, delimiter=delimiter, decimal=decimal)
    cols = _parse_header(df.columns, str(path))
    need = ["time", "force", *channels]
    missing = [c for c in need if c not in cols]
    if missing:
        raise DataError(f"{path}: missing column(s) {missing}; found {list(cols)}")
    if len(df) < 2:
        raise DataError(f"{path}: fewer than 2 samples")

    def column(name: str, kind: str, sens: float | None = None,
               sens_unit: str | None = None) -> np.ndarray:
        label, unit = cols[name]
        where = f"{path}: column {label!r}"
        if kind == "time":
            factor = _unit_factor(unit, TIME_UNITS, where, kind)
        else:
            factor = channel_factor(unit, kind, where, sensitivity=sens,
                                    sensitivity_unit=sens_unit)
        vals = parse_numbers(df[label].to_numpy(), dialect.decimal, where)
        _check_finite(vals, where)
        return vals * factor

    t = column("time", "time")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0)) + 1
        raise DataError(f"{path}: column {cols['time'][0]!r}: time does not increase at sample "
                        f"{k} ({t[k - 1]:.10g} s -> {t[k]:.10g} s)")
    step = (t[-1] - t[0]) / (t.size - 1)
    dev = np.abs(dt - step) > TIME_STEP_RTOL * step
    if dev.any():
        k = int(np.argmax(dev)) + 1
        raise DataError(f"{path}: column {cols['time'][0]!r}: non-uniform sampling at sample "
                        f"{k} (step {dt[k - 1]:.6g} s, mean step {step:.6g} s)")
    force = column("force", "force", sensitivity.force, sensitivity.force_unit)
    check_impact(force, f"{path}: column {cols['force'][0]!r}")
    rs = sensitivity.response
    if rs is not None and len(rs) == 1:
        rs = rs * len(channels)
    if rs is not None and len(rs) != len(channels):
        raise DataError(f"{path}: {len(rs)} response sensitivities for {len(channels)} "
                        f"channels {channels}")
    resp = np.array([column(c, "acceleration", None if rs is None else rs[k],
                            sensitivity.response_unit) for k, c in enumerate(channels)])
    return Hit(fs=1.0 / step, force=force, response=resp, t0=float(t[0]), hit_id=hit_id,
               source=str(path), force_range=f_range, response_range=r_range)


_SENS_RE = re.compile(r"^(?P<kind>force|response)_sensitivity\s*\[(?P<unit>.+)\]$")


def _split_list(cell: str) -> list[str]:
    """A list cell of the manifest: ``;``-separated, or ``|``-separated (handy when ``;`` is
    the file's delimiter and the cell is not quoted)."""
    sep = "|" if "|" in cell else ";"
    return [c.strip() for c in cell.split(sep) if c.strip()]


def _load_csv(path: Path, *, delimiter: str | None = None,
              decimal: str | None = None) -> HammerTest:
    sidecar: dict = {}
    side = path.with_name(SIDECAR_NAME) if path.name == MANIFEST_NAME else path.with_suffix(".json")
    if side.exists():
        from bikemodel.core.fileio import parse_json, read_text

        sidecar = parse_json(read_text(side, what="manifest side file", error=DataError), side,
                             error=DataError)
        if not isinstance(sidecar, dict):
            raise DataError(f"{side}: top level must be an object")
    # the dialect of every file of the test: the option, else the side file, else detected
    for key, given in (("delimiter", delimiter), ("decimal", decimal)):
        if given is None and key in sidecar and not isinstance(sidecar[key], str):
            raise DataError(f"{side}: {key!r} must be a string, not {sidecar[key]!r}")
    delimiter = delimiter if delimiter is not None else sidecar.get("delimiter")
    decimal = decimal if decimal is not None else sidecar.get("decimal")
    man, dialect = read_table(path, delimiter=delimiter, decimal=decimal, what="CSV manifest")
    missing = [c for c, req in MANIFEST_COLUMNS.items() if req and c not in man.columns]
    if missing:
        raise DataError(f"{path}: manifest lacks column(s) {missing}")
    if man.empty:
        raise DataError(f"{path}: manifest has no rows")
    sens_cols: dict[str, tuple[str, str]] = {}
    for c in man.columns:
        m = _SENS_RE.match(c)
        if m:
            if m.group("kind") in sens_cols:
                raise DataError(f"{path}: two {m.group('kind')}_sensitivity columns")
            sens_cols[m.group("kind")] = (c, m.group("unit").strip())

    def to_float(text: str) -> float:
        t = text.strip()
        if dialect.decimal == ",":
            if "." in t:
                raise ValueError(t)
            t = t.replace(",", ".")
        return float(t)

    def direction(token: str, where: str) -> np.ndarray:
        t = token.strip()
        if dialect.decimal == "," and not re.fullmatch(r"[+-]?[xyzXYZ]", t):
            t = " ".join(t.split()).replace(",", ".")
        return _parse_direction(t, where)
    groups: dict[tuple[str, str], dict] = {}
    coords_of: dict[str, np.ndarray] = {}
    for i, row in man.iterrows():
        where = f"{path}: row {i + 2}"   # +1 for the header, +1 for 1-based line numbers

        def num(col: str, _row=row, _where=where) -> float:
            try:
                v = to_float(_row[col])
            except ValueError:
                raise DataError(f"{_where}: column {col!r} is {_row[col]!r}, not a number") \
                    from None
            if not np.isfinite(v):
                raise DataError(f"{_where}: column {col!r} is not finite")
            return v

        def opt_range(col: str, _row=row, _where=where) -> float | None:
            if col not in man.columns or str(_row[col]).strip() == "":
                return None
            v = num(col)
            if v <= 0:
                raise DataError(f"{_where}: column {col!r} must be positive")
            return v

        pid = row["point_id"].strip()
        exc_id = row["excitation_id"].strip()
        hit_id = row["hit_id"].strip()
        fname = row["file"].strip()
        for col, val in (("point_id", pid), ("excitation_id", exc_id), ("hit_id", hit_id),
                         ("file", fname), ("excitation_point", row["excitation_point"].strip())):
            if not val:
                raise DataError(f"{where}: column {col!r} is empty")
        xyz = np.array([num("x [m]"), num("y [m]"), num("z [m]")])
        if pid in coords_of and not np.allclose(coords_of[pid], xyz):
            raise DataError(f"{where}: point {pid!r} has coordinates {xyz.tolist()}, "
                            f"but an earlier row gives {coords_of[pid].tolist()}")
        coords_of[pid] = xyz
        channels = _split_list(row["channels"])
        dir_tokens = _split_list(row["directions"])
        if not channels:
            raise DataError(f"{where}: column 'channels' is empty")
        if len(dir_tokens) != len(channels):
            raise DataError(f"{where}: {len(channels)} channels {channels} but "
                            f"{len(dir_tokens)} directions")
        dirs = np.array([direction(d, f"{where}: column 'directions'") for d in dir_tokens])
        exc_dir = direction(row["excitation_direction"],
                            f"{where}: column 'excitation_direction'")
        sens = _Sensitivity()
        if "force" in sens_cols and row[sens_cols["force"][0]].strip():
            sens = sens._replace(force=num(sens_cols["force"][0]),
                                 force_unit=sens_cols["force"][1])
        if "response" in sens_cols and row[sens_cols["response"][0]].strip():
            col = sens_cols["response"][0]
            try:
                vals = tuple(to_float(v) for v in _split_list(row[col]))
            except ValueError:
                raise DataError(f"{where}: column {col!r} is {row[col]!r}, not one number or "
                                "one per channel") from None
            sens = sens._replace(response=vals, response_unit=sens_cols["response"][1])
        key = (pid, exc_id)
        g = groups.setdefault(key, {"coords": xyz, "channels": channels, "dirs": dirs,
                                    "exc_point": row["excitation_point"].strip(),
                                    "exc_dir": exc_dir, "hits": [], "where": where})
        if g["channels"] != channels or not np.allclose(g["dirs"], dirs) \
                or g["exc_point"] != row["excitation_point"].strip() \
                or not np.allclose(g["exc_dir"], exc_dir):
            raise DataError(f"{where}: channels, directions or excitation differ from "
                            f"{g['where']} for the same point {pid!r} and excitation {exc_id!r}")
        if any(h.hit_id == hit_id for h in g["hits"]):
            raise DataError(f"{where}: hit {hit_id!r} listed twice for point {pid!r}, "
                            f"excitation {exc_id!r}")
        file_path = Path(fname) if Path(fname).is_absolute() else path.parent / fname
        g["hits"].append(_read_hit_csv(file_path, channels, hit_id,
                                       opt_range("force_full_scale [N]"),
                                       opt_range("response_full_scale [m/s^2]"),
                                       delimiter=delimiter, decimal=decimal, sensitivity=sens))
    measurements = tuple(
        Measurement(point_id=pid, coordinates=g["coords"], channel_names=tuple(g["channels"]),
                    response_directions=g["dirs"], excitation_id=exc_id,
                    excitation_point=g["exc_point"], excitation_direction=g["exc_dir"],
                    hits=tuple(g["hits"]))
        for (pid, exc_id), g in groups.items())
    # the mesh: the side file's points (all of them, in order), then any measured point
    # it lacks; a measured point must sit where the side file puts it
    pts: dict[str, np.ndarray] = {}
    mesh = sidecar.get("mesh", {})
    if not isinstance(mesh, dict):
        raise DataError(f"{side}: 'mesh' must map point ids to [x, y, z]")
    for pid, xyz in mesh.items():
        try:
            v = np.asarray(xyz, dtype=float)
        except (TypeError, ValueError):
            v = np.full(1, np.nan)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise DataError(f"{side}: mesh point {pid!r} must be 3 finite numbers [m]")
        pts[str(pid)] = v
    for pid, xyz in coords_of.items():
        if pid in pts and not np.allclose(pts[pid], xyz, rtol=0, atol=1e-9):
            raise DataError(f"{path}: point {pid!r} at {xyz.tolist()} but {side.name} puts it "
                            f"at {pts[pid].tolist()}")
        pts.setdefault(pid, xyz)
    for m in measurements:
        if m.excitation_point not in pts:
            raise DataError(f"{path}: excitation point {m.excitation_point!r} of excitation "
                            f"{m.excitation_id!r} is neither a measured point nor in "
                            f"{SIDECAR_NAME} 'mesh'")
    name = sidecar.get("name", path.parent.name if path.name == MANIFEST_NAME else path.stem)
    if not isinstance(name, str):
        raise DataError(f"{side}: 'name' must be a string, not {name!r}")
    edges = sidecar.get("edges", [])
    if not (isinstance(edges, list) and all(
            isinstance(e, list) and len(e) == 2 and all(isinstance(q, str) for q in e)
            for e in edges)):
        raise DataError(f"{side}: 'edges' must be a list of [point id, point id] pairs")
    metadata = sidecar.get("metadata", {})
    if not isinstance(metadata, dict):
        raise DataError(f"{side}: 'metadata' must be an object")
    return HammerTest(name=name, measurements=measurements, points=pts, source=str(path),
                      metadata=dict(metadata), edges=tuple(tuple(e) for e in edges))
