"""UFF files written by other systems (tests/data/vendor_uff/README.md): FRFs load, or refuse.

Every expectation is checked against the raw file text, read here by a small parser of
our own (``_raw``) that shares nothing with ``modalid.formats.uff`` or pyuff: the number
of FRF records, their response/reference node and direction, the abscissa start and step,
every ordinate, and the unit factors of dataset 164.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from modalid.cli import main
from modalid.errors import DataError
from modalid.formats import uff

DATA = Path(__file__).parent / "data" / "vendor_uff"
AXES = {1: "x", 2: "y", 3: "z"}


# ------------------------------------------------------------------ an independent reader

def _raw(path: Path) -> list[dict]:
    """The records of a UFF file, by dataset; 58/58b decoded as the SDRC layout says.

    ASCII 58: 11 header lines (ID lines 1-5, DOF line 6, abscissa line 7, axis lines 8-11)
    then the ordinates; 58b: the same 11 lines after the ``58b`` line, then the byte count
    it declares. Only what these files use is decoded (even spacing; real or complex,
    single or double).
    """
    data = path.read_bytes()
    pos, recs = 0, []

    def line() -> bytes:
        nonlocal pos
        end = data.index(b"\n", pos) if b"\n" in data[pos:] else len(data)
        s, pos = data[pos:end].rstrip(b"\r"), end + 1
        return s

    while pos < len(data):
        if line().strip() != b"-1":
            continue
        head = line().decode("latin-1")
        ds = head.split()[0]
        if ds in ("58", "58b"):
            hdr = [line().decode("latin-1") for _ in range(11)]
            dof, absc = hdr[5], hdr[6]
            r = {"dataset": ds, "ids": [h.strip() for h in hdr[:5]],
                 # Format(2(I5,I10),2(1X,10A1,I10,I4)) and Format(3I10,3E13.5)
                 "func_type": int(dof[0:5]), "rsp_ent": dof[31:41].strip(),
                 "rsp_node": int(dof[41:51]), "rsp_dir": int(dof[51:55]),
                 "ref_ent": dof[56:66].strip(), "ref_node": int(dof[66:76]),
                 "ref_dir": int(dof[76:80]), "dtype": int(absc[0:10]),
                 "n": int(absc[10:20]), "even": int(absc[20:30]),
                 "x0": float(absc[30:43]), "dx": float(absc[43:56]),
                 "types": [int(h[0:10]) for h in hdr[7:11]],
                 # axis lines: Format(I10,3I5,2(1X,20A1)), the units label last
                 "units": [h[47:67].strip() for h in hdr[7:11]]}
            assert r["even"] == 1, "the test parser reads evenly spaced records only"
            complex_ = r["dtype"] in (5, 6)
            count = r["n"] * (2 if complex_ else 1)
            if ds == "58b":
                f = head.split()
                order = {"1": "<", "2": ">"}[f[1]]
                nbytes = int(f[4])
                width = 4 if r["dtype"] in (2, 5) else 8
                v = np.frombuffer(data[pos:pos + nbytes], dtype=f"{order}f{width}").astype(float)
                assert v.size == count
                pos += nbytes        # the closing "-1" follows, on this line or the next
            else:
                vals: list[float] = []
                while len(vals) < count:
                    vals += [float(t.replace(b"D", b"E")) for t in line().split()]
                v = np.array(vals)
            r["y"] = v[0::2] + 1j * v[1::2] if complex_ else v
            recs.append(r)
        else:
            body = []
            while (s := line()).strip() != b"-1":
                body.append(s.decode("latin-1"))
            recs.append({"dataset": ds, "body": body})
            continue
        end = line()
        assert (end if end.strip() else line()).strip() == b"-1"
    return recs


def _frfs(recs: list[dict]) -> list[dict]:
    return [r for r in recs if r["dataset"].startswith("58") and r["func_type"] == 4]


def _check_frfs(frf, raw: list[dict], factor: float = 1.0) -> None:
    """Every raw FRF record is one FRF of ``frf``, labelled by its DOFs, values in SI."""
    assert len(frf.output_labels) * len(frf.input_labels) >= len(raw)
    for r in raw:
        out = f"{r['rsp_node']}:+{AXES[r['rsp_dir']]}"
        inp = f"{r['ref_node']}+{AXES[r['ref_dir']]}"
        i, j = frf.output_labels.index(out), frf.input_labels.index(inp)
        np.testing.assert_allclose(frf.frequency_hz, r["x0"] + r["dx"] * np.arange(r["n"]),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(frf.H[i, j], r["y"] * factor, rtol=1e-12, atol=0)
    measured = np.isfinite(frf.H[..., 0]).sum()
    assert measured == len(raw)


# ------------------------------------------------------------------ FRFs that load

def test_dam_frfs_ascii_26_records_labels_and_values():
    path = DATA / "readuff_dam_frf.unv"
    raw = _frfs(_raw(path))
    assert len(raw) == 26 and {r["func_type"] for r in _raw(path)} == {4}
    # ordinate: specific data type 12 (acceleration) over 13 (force), no units label and no
    # dataset 164: SI, i.e. accelerance in (m/s^2)/N
    assert {tuple(r["types"][1:3]) for r in raw} == {(12, 13)}
    assert {r["units"][1] for r in raw} == {"NONE"}
    frf = uff.load_uff_frf(path)
    assert frf.form == "accelerance" and frf.estimator == "external"
    assert frf.output_labels == tuple(f"{n}:+x" for n in [*range(1, 14), *range(101, 114)])
    assert frf.input_labels == ("3+x",)
    _check_frfs(frf, raw)
    assert frf.frequency_hz[1] == 0.03125 and frf.frequency_hz[-1] == 12.5
    assert frf.H[0, 0, 0] == complex(-6.36716e-04, 0.0)     # first ordinate of the file
    assert frf.points == {}                                  # no nodes in this file


def test_dam_geometry_nodes_and_trace_lines():
    path = DATA / "readuff_dam_geometry.unv"
    recs = _raw(path)
    nodes = {}
    for r in (r for r in recs if r["dataset"] == "15"):
        for s in r["body"]:
            f = s.split()
            nodes[f[0]] = tuple(float(v) for v in f[4:7])
    assert len(nodes) == 26
    geo = uff.load_uff_geometry(path)
    assert geo.points == nodes        # no dataset 164: SI assumed, as documented
    assert geo.units == "no dataset 164: SI assumed"
    assert all(np.array_equal(m, np.eye(3)) for m in geo.directions.values())
    lines = [r for r in recs if r["dataset"] == "82"]
    assert len(lines) == 3
    assert ("1", "2") in geo.edges and ("12", "13") in geo.edges
    assert ("101", "102") in geo.edges and len(geo.edges) == 37


def test_dam_frfs_with_their_geometry_fit_to_modes_in_the_band(tmp_path, capsys):
    # the two files of the same test, one after the other, are one UFF file
    both = tmp_path / "dam.unv"
    both.write_bytes((DATA / "readuff_dam_geometry.unv").read_bytes()
                     + (DATA / "readuff_dam_frf.unv").read_bytes())
    frf = uff.load_uff_frf(both)
    geo = uff.load_uff_geometry(DATA / "readuff_dam_geometry.unv")
    assert frf.points == geo.points and len(frf.edges) == 37
    for pt, c in zip(frf.output_points, frf.output_coordinates, strict=True):
        assert tuple(c) == geo.points[pt]
    modes = tmp_path / "modes.uff"
    assert main(["fit", str(both), "--out", str(modes), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    f = np.array([m["frequency_hz"] for m in doc["modes"]])
    assert f.size >= 2 and np.all((f > 0) & (f < 12.5))
    # the strongest resonance of the summed FRFs, found here without any fit, is among them
    # (above 1 Hz: the lowest lines of this accelerance are its largest values, noise)
    above = frf.frequency_hz > 1.0
    s = np.nansum(np.abs(frf.H[:, 0, above]), axis=0)
    peak = frf.frequency_hz[above][np.argmax(s)]
    assert np.min(np.abs(f - peak)) < 0.02 * peak
    back = uff.load_uff_modes(modes)
    np.testing.assert_allclose(back.frequency_hz, f, rtol=1e-5)
    assert len(back.nodes) == 26


def test_binary_58b_frfs_of_a_ufb_file(tmp_path, capsys):
    path = DATA / "uffjl_frf_58b.ufb"
    raw = _frfs(_raw(path))
    assert len(raw) == 2 and {r["dataset"] for r in raw} == {"58b"}
    assert {r["dtype"] for r in raw} == {5}                   # complex single precision
    frf = uff.load_uff_frf(path)
    assert frf.output_labels == ("1:+x", "1:+y") and frf.input_labels == ("22+x",)
    assert frf.form == "accelerance"
    _check_frfs(frf, raw)
    assert frf.frequency_hz[1] == 0.25 and frf.frequency_hz[-1] == 200.0
    # `.ufb` (binary UFF) is read like .uff/.unv by the command line, not written
    assert main(["fit", str(path), "--json"]) == 0
    f = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    assert f and all(0 < x < 200 for x in f)
    assert main(["fit", str(path), "--out", str(tmp_path / "modes.ufb")]) == 2
    assert ".csv (table) or .uff/.unv" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_dataset_164_inch_pound_force_converted_to_si():
    path = DATA / "uffjl_inch_lbf_frf_complex55.unv"
    recs = _raw(path)
    (u,) = [r for r in recs if r["dataset"] == "164"]
    assert "Inch (pound f)" in u["body"][0]
    length, force = (float(t.replace("D", "E")) for t in u["body"][1].split()[:2])
    assert length == pytest.approx(39.37, rel=1e-4) and force == pytest.approx(0.2248, rel=1e-3)
    raw = _frfs(recs)
    assert len(raw) == 1 and raw[0]["types"][1:3] == [12, 13]
    frf = uff.load_uff_frf(path)
    # SI = file value / factor: (in/s^2 -> m/s^2) / (lbf -> N)
    _check_frfs(frf, raw, factor=force / length)
    assert frf.output_labels == ("1:+x",) and frf.input_labels == ("22+x",)
    np.testing.assert_allclose(abs(frf.H[0, 0, 0]), 1.73331e-04 * 0.2248089431 / 39.37007874,
                               rtol=1e-9)
    # its dataset 55 is a complex mode (analysis type 3): refused in one line
    with pytest.raises(DataError, match=r"record 4 \(dataset 55\): analysis type 3 is not a "
                                        r"normal mode \(2\); not supported$"):
        uff.load_uff_modes(path)


# ------------------------------------------------------------------ files that are refused

_NO_FRF = "holds no FRF, cross spectrum or time response (dataset 58 function types: "
REFUSED = {
    # file: (what the raw file holds, checked below; what the one-line message says)
    "readuff_58b_scalar.uff": (
        "scalar", ("record 1 (dataset 58b): response direction is 0 (scalar): an FRF needs "
                   "a translational DOF")),
    "uffjl_frf_entity_dofs.unv": (
        "entity", ("record 1 (dataset 58): response node is 0: the record names no DOF (only "
                   "the entity name '.1.Z-', which is not read as a DOF)")),
    "uffjl_coherence_entity_dofs.unv": ("coherence", _NO_FRF + "coherence (6) x1); not supported"),
    "uffjl_time_force_entity_dofs.unv": ("time", "time records without geometry"),
    "uffjl_polytec_spectrum.unv": ("spectrum", _NO_FRF + "spectrum (12) x1); not supported"),
    "readuff_dam_geometry.unv": ("geometry", "holds no dataset 58"),
}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_in_one_line_with_exit_status_2(name, tmp_path, capsys):
    kind, message = REFUSED[name]
    src = DATA / name
    recs = [r for r in _raw(src) if r["dataset"].startswith("58")]
    if kind == "scalar":
        assert len(recs) == 1 and recs[0]["func_type"] == 4 and recs[0]["rsp_dir"] == 0
    elif kind == "entity":
        assert [(r["func_type"], r["rsp_node"], r["rsp_ent"], r["ref_node"], r["ref_ent"])
                for r in recs] == [(4, 0, ".1.Z-", 0, ".56.Z")]
    elif kind == "coherence":
        assert [(r["func_type"], r["rsp_node"]) for r in recs] == [(6, 0)]
    elif kind == "time":
        assert [(r["func_type"], r["rsp_node"], r["units"][1]) for r in recs] == [(1, 0, "N")]
    elif kind == "spectrum":
        assert [r["func_type"] for r in recs] == [12]
        assert recs[0]["ids"][3].endswith(".svd")            # a Polytec PSV scan file
    else:
        assert recs == []
    path = tmp_path / name               # a copy, so that "nothing written" can be checked
    shutil.copyfile(src, path)
    out = tmp_path / "modes.csv"
    assert main(["fit", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and str(path) in err
    assert "Traceback" not in err and not out.exists()


def test_console_script_exit_status_on_a_vendor_file(tmp_path):
    # the real process, not main(): what a shell sees
    exe = shutil.which("modalid")
    argv = [exe] if exe else [sys.executable, "-m", "modalid.cli"]
    path = tmp_path / "uffjl_polytec_spectrum.unv"
    shutil.copyfile(DATA / path.name, path)
    proc = subprocess.run([*argv, "fit", str(path)], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("modalid: error: ") and len(proc.stderr.splitlines()) == 1
    assert "spectrum (12) x1); not supported" in proc.stderr


def test_every_bundled_file_is_covered():
    tested = {"readuff_dam_frf.unv", "readuff_dam_geometry.unv", "uffjl_frf_58b.ufb",
              "uffjl_inch_lbf_frf_complex55.unv", *REFUSED}
    bundled = {p.name for p in DATA.iterdir() if uff.is_uff_path(p)}
    assert bundled == tested
    readme = (DATA / "README.md").read_text(encoding="utf-8")
    assert all(f"`{n}`" in readme for n in bundled)
    total = sum(p.stat().st_size for p in DATA.iterdir())
    assert total < 3e6


def test_raw_parser_agrees_with_itself_on_the_ascii_dam_values():
    # guard for the test-side parser: the 6 values of the first data line, by regex
    text = (DATA / "readuff_dam_frf.unv").read_text(encoding="latin-1").splitlines()
    first = [float(t) for t in re.findall(r"-?\d\.\d+E[+-]\d+", text[13])]
    y = _frfs(_raw(DATA / "readuff_dam_frf.unv"))[0]["y"]
    np.testing.assert_array_equal(first, np.column_stack([y.real, y.imag]).ravel()[:6])


def test_a_fit_that_cannot_be_done_names_the_file(capsys):
    # the inch/lbf sample has 10 lines: too few for any fit; the refusal names the file
    path = DATA / "uffjl_inch_lbf_frf_complex55.unv"
    for method in ("lscf", "circle"):
        assert main(["fit", str(path), "--method", method]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"modalid: error: {path}: "), err


@pytest.mark.parametrize("method", ["circle", "peak", "lscf"])
def test_measured_frfs_never_give_a_non_positive_damping(method):
    # On the measured FRFs of other systems every reported damping ratio is positive.
    # The circle fit of UFFFiles.jl's 52.26 Hz peak gave the pairwise mean -2.4e-5 and
    # was reported "ok" until the circle fit refused a non-positive damping: that peak
    # now falls to the local single-mode fit, which leaves its damping undetermined, so
    # it is skipped with a warning.
    import warnings

    from modalid.fit import fit_modes

    for name in ("uffjl_frf_58b.ufb", "readuff_dam_frf.unv"):
        frf = uff.load_uff_frf(DATA / name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = fit_modes(frf, method=method)
        assert fit.n_modes >= 2 and np.all(fit.damping_ratio > 0), (name, method)
        if method == "circle" and name.startswith("uffjl"):
            assert not np.any(np.abs(fit.frequency_hz - 52.26) < 0.1)
