"""UFF (universal file) reading and writing: round trips, units, geometry, vendor files, errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import pyuff

from modalid.cli import main
from modalid.errors import DataError
from modalid.fit import fit_modes
from modalid.formats import uff
from modalid.formats.hammer import load_test
from modalid.frf import FRFData, convert_form, estimate_frf
from modalid.records import HammerTest
from modalid.synth import datasets_dir
from modalid.windows import WindowSettings

DATA = Path(__file__).parent / "data" / "uff"


@pytest.fixture(scope="module")
def wheel_test() -> HammerTest:
    return load_test(datasets_dir() / "wheel" / "wheel.h5")


@pytest.fixture(scope="module")
def wheel_frf(wheel_test) -> FRFData:
    frf = estimate_frf(wheel_test, window=WindowSettings(exp_final=0.01))
    return frf.band(0.25, 160.0)


def _write(path: Path, sets: list[dict]) -> Path:
    pyuff.UFF(str(path)).write_sets(sets, mode="overwrite")
    return path


def _rec58(func_type=4, rsp=(1, 2), ref=(1, 2), x=None, data=None, **extra) -> dict:
    x = np.arange(1, 9) * 0.5 if x is None else x
    data = np.linspace(1, 2, x.size) * (1 + 0.5j) if data is None else data
    d = {"type": 58, "func_type": func_type, "rsp_node": rsp[0], "rsp_dir": rsp[1],
         "ref_node": ref[0], "ref_dir": ref[1], "x": x, "data": data,
         "abscissa_spacing": 1, "abscissa_min": float(x[0]), "abscissa_inc": 0.5,
         "num_pts": x.size, "abscissa_spec_data_type": 18, "abscissa_axis_units_lab": "Hz",
         "ordinate_spec_data_type": 12, "ordinate_axis_units_lab": "m/s^2",
         "orddenom_spec_data_type": 13, "orddenom_axis_units_lab": "N"}
    d.update(extra)
    return d


def _nodes(n=3, **extra) -> dict:
    d = {"type": 15, "node_nums": list(range(1, n + 1)), "def_cs": [0] * n, "disp_cs": [0] * n,
         "color": [1] * n, "x": [0.1 * k for k in range(n)], "y": [0.0] * n, "z": [0.0] * n}
    d.update(extra)
    return d


# ------------------------------------------------------------------ round trips (ours -> UFF -> ours)

@pytest.mark.parametrize("binary", [False, True])
def test_frf_round_trip_keeps_numbers_labels_and_mesh(wheel_frf, tmp_path, binary):
    path = uff.save_uff_frf(wheel_frf, tmp_path / "wheel.uff", binary=binary)
    back = uff.load_uff_frf(path)
    assert back.output_labels == wheel_frf.output_labels
    assert back.input_labels == wheel_frf.input_labels
    assert back.output_points == wheel_frf.output_points
    assert back.form == "accelerance" and back.estimator == "H1"
    assert back.exp_window_tau == pytest.approx(wheel_frf.exp_window_tau, rel=1e-15)
    # 0.25 Hz steps are exact in the E13.5 header: the axis is unchanged
    np.testing.assert_array_equal(back.frequency_hz, wheel_frf.frequency_hz)
    scale = np.max(np.abs(wheel_frf.H))
    # ASCII stores E20.12 (12 significant digits); binary stores the doubles
    tol = 0.0 if binary else 1e-11
    np.testing.assert_allclose(back.H, wheel_frf.H, rtol=0, atol=tol * scale)
    np.testing.assert_allclose(back.coherence, wheel_frf.coherence, rtol=0, atol=tol + 0)
    np.testing.assert_allclose(back.output_coordinates, wheel_frf.output_coordinates, atol=1e-15)
    np.testing.assert_array_equal(back.output_directions, wheel_frf.output_directions)
    assert back.points == wheel_frf.points and back.edges == wheel_frf.edges


def test_uneven_axis_is_stored_point_by_point(tmp_path, wheel_frf):
    # 1/48 Hz (the fork_wheel test) has no exact E13.5 increment: every frequency is stored
    f = np.arange(1, 200) / 48.0
    frf = dataclasses.replace(wheel_frf.band(0.25, 49.75), frequency_hz=f, coherence=None)
    ascii_ = uff.load_uff_frf(uff.save_uff_frf(frf, tmp_path / "a.uff"))
    binary = uff.load_uff_frf(uff.save_uff_frf(frf, tmp_path / "b.uff", binary=True))
    np.testing.assert_allclose(ascii_.frequency_hz, f, rtol=5e-6)      # E13.5
    np.testing.assert_array_equal(binary.frequency_hz, f)
    np.testing.assert_array_equal(binary.H, frf.H)


def test_binary_byte_count_is_correct_for_complex_records(wheel_frf, tmp_path):
    # pyuff writes 8 * num_pts for complex doubles (half the record); ours is fixed
    path = uff.save_uff_frf(wheel_frf.band(0.25, 2.0), tmp_path / "b.uff", binary=True)
    lines = [ln for ln in path.read_bytes().split(b"\n") if ln.startswith(b"    58b")]
    n = wheel_frf.band(0.25, 2.0).frequency_hz.size
    assert {int(ln[31:43]) for ln in lines} == {16 * n, 8 * n}   # FRF (complex), coherence


def test_hammer_test_round_trip_gives_the_same_frfs(tmp_path, wheel_test):
    test = dataclasses.replace(wheel_test, measurements=wheel_test.measurements[1:3])
    for binary in (False, True):
        path = uff.save_uff_test(test, tmp_path / f"t{binary}.uff", binary=binary)
        assert uff.uff_kind(path) == "time"
        back = uff.load_uff_test(path)
        assert [m.point_id for m in back.measurements] == [m.point_id for m in test.measurements]
        for a, b in zip(test.measurements, back.measurements, strict=True):
            assert a.excitation_id == b.excitation_id and a.channel_names == b.channel_names
            for ha, hb in zip(a.hits, b.hits, strict=True):
                assert hb.fs == pytest.approx(ha.fs, rel=1e-12)
                np.testing.assert_allclose(hb.force, ha.force, rtol=1e-11, atol=1e-12)
                np.testing.assert_allclose(hb.response, ha.response, rtol=1e-11, atol=1e-12)
        f1 = estimate_frf(test, quality="off")
        f2 = estimate_frf(back, quality="off")
        np.testing.assert_allclose(f2.H, f1.H, rtol=1e-9, atol=1e-12 * np.nanmax(abs(f1.H)))


def test_mode_shapes_round_trip_through_uff55(wheel_frf, tmp_path):
    fit = fit_modes(wheel_frf, band=(20.0, 160.0))
    path = uff.save_uff_modes(fit, wheel_frf, tmp_path / "modes.uff")
    modes = uff.load_uff_modes(path)
    # E13.5: 6 significant digits
    np.testing.assert_allclose(modes.frequency_hz, fit.frequency_hz, rtol=5e-6)
    np.testing.assert_allclose(modes.damping_ratio, fit.damping_ratio, rtol=5e-6)
    from modalid.shapes import real_shapes

    real = real_shapes(fit.shapes)
    nodes = list(dict.fromkeys(wheel_frf.output_points))
    for j, (pt, d) in enumerate(zip(wheel_frf.output_points, wheel_frf.output_directions,
                                    strict=True)):
        row = modes.nodes.index(nodes.index(pt) + 1)
        np.testing.assert_allclose(modes.shapes[row].T @ d, real[j], atol=6e-6)
    geo = uff.load_uff_geometry(path)
    assert len(geo.points) == len(wheel_frf.points) and len(geo.edges) == len(wheel_frf.edges)


# ------------------------------------------------------------------ reading: units, spectra, geometry

def test_units_labels_and_dataset_164_are_converted_to_si(tmp_path):
    x = np.arange(1, 9) * 0.5
    y = np.linspace(1, 2, x.size) * (1 - 2j)
    units_mm = {"type": 164, "units_code": 5, "units_description": "mm (milli newton)",
                "temp_mode": 1, "length": 1000.0, "force": 1000.0, "temp": 1.0,
                "temp_offset": 273.15}
    sets = [units_mm, _nodes(3, x=[0.0, 100.0, 200.0]),
            # label g over N: the label wins over dataset 164
            _rec58(rsp=(1, 2), ref=(1, 2), data=y, ordinate_axis_units_lab="g",
                   orddenom_axis_units_lab="N"),
            # compound label
            _rec58(rsp=(2, 2), ref=(1, 2), data=y, ordinate_axis_units_lab="(1/N)*(m/s²)",
                   orddenom_axis_units_lab="NONE"),
            # no labels: dataset 164 (mm/s^2 over mN)
            _rec58(rsp=(3, -3), ref=(1, 2), data=y, ordinate_axis_units_lab="NONE",
                   orddenom_axis_units_lab="NONE")]
    frf = uff.load_uff_frf(_write(tmp_path / "u.uff", sets))
    assert frf.output_labels == ("1:+y", "2:+y", "3:-z") and frf.input_labels == ("1+y",)
    np.testing.assert_allclose(frf.H[0, 0], y * 9.80665)
    np.testing.assert_allclose(frf.H[1, 0], y)
    np.testing.assert_allclose(frf.H[2, 0], y * 1e-3 / 1e-3)
    np.testing.assert_allclose(frf.output_coordinates[:, 0], [0.0, 0.1, 0.2])
    np.testing.assert_allclose(frf.output_directions[2], [0, 0, -1])


def test_mobility_in_mm_per_s_reads_as_mobility(tmp_path):
    y = np.ones(8) * (0.5 + 1j)
    sets = [_nodes(2), _rec58(rsp=(2, 1), ref=(1, 1), data=y, ordinate_spec_data_type=11,
                              ordinate_axis_units_lab="mm/s", orddenom_axis_units_lab="lbf")]
    frf = uff.load_uff_frf(_write(tmp_path / "m.uff", sets))
    assert frf.form == "mobility"
    np.testing.assert_allclose(frf.H[0, 0], y * 1e-3 / 4.4482216152605)


@pytest.mark.parametrize(("label", "form", "factor"), [
    ("m/(s^2 N)", "accelerance", 1.0), ("1/kg", "accelerance", 1.0),
    ("G/N", "accelerance", 9.80665), ("m s^-2 N^-1", "accelerance", 1.0),
    ("in/s^2/lbf", "accelerance", 0.0254 / 4.4482216152605), ("s/kg", "mobility", 1.0),
    ("um/N", "receptance", 1e-6)])
def test_compound_labels_of_any_spelling_are_read_by_their_dimensions(tmp_path, label, form,
                                                                      factor):
    y = np.ones(8) * (0.5 + 1j)
    sets = [_nodes(2), _rec58(rsp=(2, 1), ref=(1, 1), data=y, ordinate_axis_units_lab=label,
                              orddenom_axis_units_lab="NONE")]
    frf = uff.load_uff_frf(_write(tmp_path / "c.uff", sets))
    assert frf.form == form
    np.testing.assert_allclose(frf.H[0, 0], y * factor, rtol=1e-14)


def test_cross_and_auto_spectra_give_h1_and_coherence(tmp_path, wheel_frf):
    rng = np.random.default_rng(3)
    f = wheel_frf.frequency_hz[:64]
    H = wheel_frf.H[1, 0, :64]
    G_ff = 1.0 + rng.random(f.size)
    G_xf = H * G_ff
    G_xx = np.abs(H) ** 2 * G_ff * 1.25        # coherence 0.8
    common = {"x": f, "abscissa_inc": 0.25, "abscissa_min": f[0]}
    sets = [_nodes(2),
            _rec58(func_type=2, rsp=(1, 2), ref=(1, 2), data=G_ff, ordinate_spec_data_type=13,
                   ordinate_axis_units_lab="NONE", **common),
            _rec58(func_type=2, rsp=(2, 2), ref=(2, 2), data=G_xx, ordinate_axis_units_lab="NONE",
                   **common),
            _rec58(func_type=3, rsp=(2, 2), ref=(1, 2), data=G_xf, ordinate_axis_units_lab="NONE",
                   orddenom_axis_units_lab="NONE", **common)]
    frf = uff.load_uff_frf(_write(tmp_path / "s.uff", sets))
    assert frf.estimator == "H1" and frf.output_labels == ("2:+y",)
    np.testing.assert_allclose(frf.H[0, 0], H, rtol=1e-10)
    np.testing.assert_allclose(frf.coherence[0, 0], 0.8, rtol=1e-10)


def test_local_displacement_systems_rotate_the_directions(tmp_path):
    # dataset 18: system 5 has its x axis along global -y and z along global +z
    cs = {"type": 18, "cs_num": [5], "cs_type": [0], "ref_cs_num": [0], "color": [1],
          "method": [1], "cs_name": ["ROT"], "ref_o": [[1.0, 0.0, 0.0]],
          "x_point": [[1.0, -1.0, 0.0]], "xz_point": [[1.0, -1.0, 1.0]]}
    sets = [cs, _nodes(2, def_cs=[0, 5], disp_cs=[0, 5], x=[0.0, 0.5]),
            _rec58(rsp=(2, 1), ref=(1, 2))]
    frf = uff.load_uff_frf(_write(tmp_path / "cs.uff", sets))
    np.testing.assert_allclose(frf.output_directions[0], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(frf.output_coordinates[0], [1.0, -0.5, 0.0], atol=1e-12)
    assert frf.output_labels == ("2:-y",)


def _cs2420(labels, matrices) -> dict:
    return {"type": 2420, "Part_UID": 1, "Part_Name": "part", "CS_sys_labels": labels,
            "CS_types": [0] * len(labels), "CS_colors": [8] * len(labels),
            "CS_names": [f"CS{k}" for k in labels], "CS_matrices": matrices}


def test_dataset_2420_systems_whose_rotation_is_unambiguous(tmp_path):
    # as Test.Lab writes them: one system per node; system 7 turns x and z over (a
    # symmetric rotation, read alike whether its rows or its columns are the local axes),
    # with its origin at x = 0.5 m; system 8 is the global one
    flip = np.vstack([np.diag([-1.0, 1.0, -1.0]), [0.5, 0.0, 0.0]])
    same = np.vstack([np.eye(3), np.zeros(3)])
    sets = [_cs2420([7, 8], [flip, same]),
            _nodes(2, def_cs=[7, 8], disp_cs=[7, 8], x=[0.1, 0.2], z=[0.3, 0.0]),
            _rec58(rsp=(1, 3), ref=(2, 1))]
    frf = uff.load_uff_frf(_write(tmp_path / "cs.uff", sets))
    np.testing.assert_allclose(frf.output_coordinates[0], [0.4, 0.0, -0.3], atol=1e-12)
    np.testing.assert_allclose(frf.output_directions[0], [0, 0, -1], atol=1e-12)
    assert frf.output_labels == ("1:-z",) and frf.input_labels == ("2+x",)
    assert frf.points["2"] == (0.2, 0.0, 0.0)


@pytest.mark.parametrize("case", ["rotation", "not-a-rotation", "cylindrical", "twice"])
def test_dataset_2420_systems_refused_in_one_line(tmp_path, case):
    c, s = np.cos(0.3), np.sin(0.3)
    turn = np.array([[1, 0, 0], [0, c, -s], [0, s, c], [0, 0, 0]])   # about x: R != R.T
    cs = {"rotation": _cs2420([1], [turn]),
          "not-a-rotation": _cs2420([1], [np.vstack([2 * np.eye(3), np.zeros(3)])]),
          "cylindrical": {**_cs2420([1], [np.vstack([np.eye(3), np.zeros(3)])]),
                          "CS_types": [1]},
          "twice": _cs2420([1, 1], [np.vstack([np.eye(3), np.zeros(3)])] * 2)}[case]
    path = _write(tmp_path / "cs.uff", [cs, _nodes(1, disp_cs=[1]), _rec58(rsp=(1, 3),
                                                                           ref=(1, 3))])
    msg = _message(path)
    assert "record 1 (dataset 2420): coordinate system 1" in msg
    assert {"rotation": "rows or its columns as the local axes); not supported",
            "not-a-rotation": "are not a rotation", "cylindrical": "is of type 1",
            "twice": "is also defined by record 1"}[case] in msg


# ------------------------------------------------------------------ validation: one line, file and record

def _message(path: Path, loader=uff.load_uff_frf) -> str:
    with pytest.raises(DataError) as e:
        loader(path)
    msg = str(e.value)
    assert "\n" not in msg and str(path) in msg
    return msg


def test_truncated_file_names_the_record(wheel_frf, tmp_path):
    good = uff.save_uff_frf(wheel_frf.band(0.25, 5.0), tmp_path / "g.uff")
    raw = good.read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[: int(len(raw) * 0.6)])
    assert "truncated" in _message(cut) and "record" in _message(cut)
    # a record losing its values (but not its delimiter) is caught by the declared count
    lines = raw.split(b"\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith(b"    58"))
    del lines[k + 14: k + 16]
    short = tmp_path / "short.uff"
    short.write_bytes(b"\n".join(lines))
    assert "declares" in _message(short)


def test_malformed_value_and_header(tmp_path, wheel_frf):
    good = uff.save_uff_frf(wheel_frf.band(0.25, 2.0), tmp_path / "g.uff")
    lines = good.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("    58"))
    lines[k + 13] = lines[k + 13][:5] + "x" + lines[k + 13][6:]    # a digit of a value
    bad = tmp_path / "bad.uff"
    bad.write_text("\n".join(lines) + "\n")
    msg = _message(bad)
    assert "cannot be parsed" in msg and "(dataset 58)" in msg
    (tmp_path / "junk.uff").write_text("not a universal file\n")
    assert "no '    -1'" in _message(tmp_path / "junk.uff")


def test_58_without_abscissa_spacing(tmp_path):
    rec = _rec58(abscissa_inc=0.0)
    rec["x"] = np.zeros(8)
    path = _write(tmp_path / "nospacing.uff", [_nodes(1), rec])
    assert "no abscissa spacing" in _message(path)
    # the spacing field itself left empty: pyuff cannot parse the record
    text = (tmp_path / "nospacing.uff").read_text().splitlines()
    k = next(i for i, ln in enumerate(text) if ln.startswith("    58"))
    text[k + 7] = text[k + 7][:20] + " " * 10 + text[k + 7][30:]
    blank = tmp_path / "blank.uff"
    blank.write_text("\n".join(text) + "\n")
    msg = _message(blank)
    assert "record 2 (dataset 58)" in msg


def test_mixed_units_are_refused(tmp_path):
    sets = [_nodes(2), _rec58(rsp=(1, 2)),
            _rec58(rsp=(2, 2), ordinate_spec_data_type=11, ordinate_axis_units_lab="m/s")]
    msg = _message(_write(tmp_path / "mixed.uff", sets))
    assert "mixed units" in msg and "record 3" in msg
    x2 = np.arange(1, 9) * 0.25
    sets = [_nodes(2), _rec58(rsp=(1, 2)), _rec58(rsp=(2, 2), x=x2, abscissa_inc=0.25)]
    assert "frequency axis" in _message(_write(tmp_path / "axes.uff", sets))
    units = [{"type": 164, "units_code": 1, "units_description": "SI", "temp_mode": 1,
              "length": 1.0, "force": 1.0, "temp": 1.0, "temp_offset": 273.15},
             {"type": 164, "units_code": 5, "units_description": "mm", "temp_mode": 1,
              "length": 1000.0, "force": 1000.0, "temp": 1.0, "temp_offset": 273.15}]
    assert "mixed units" in _message(_write(tmp_path / "two164.uff", [*units, _nodes(1),
                                                                       _rec58()]))
    assert "not supported" in _message(_write(tmp_path / "volt.uff", [
        _nodes(1), _rec58(ordinate_axis_units_lab="V")]))


@pytest.mark.parametrize("binary", [False, True])
def test_a_real_valued_frf_is_refused(tmp_path, binary):
    # e.g. UFFFiles.jl's dataset58_case1_ascii.unv stores a complex FRF as 2n reals: read
    # as an FRF it would be fitted as nonsense with exit status 0
    rec = _rec58(data=np.linspace(1, 2, 8), ord_data_type=4, binary=int(binary))
    path = _write(tmp_path / "real.uff", [_nodes(1), rec])
    msg = _message(path)
    assert f"record 2 (dataset {'58b' if binary else '58'})" in msg
    assert "FRF with real ordinates (ordinate data type 4)" in msg


def test_reference_dof_missing_from_the_geometry(tmp_path):
    path = _write(tmp_path / "ref.uff", [_nodes(2), _rec58(rsp=(2, 2), ref=(7, 2))])
    msg = _message(path)
    assert "record 2 (dataset 58)" in msg and "reference node 7 is not in the geometry" in msg


def test_rotational_and_scalar_dofs_are_refused(tmp_path):
    assert "rotation" in _message(_write(tmp_path / "r.uff", [_nodes(2), _rec58(rsp=(2, 5))]))
    assert "scalar" in _message(_write(tmp_path / "s.uff", [_nodes(2), _rec58(rsp=(2, 0))]))


@pytest.mark.parametrize("command", ["fit", "frf"])
def test_cli_refuses_bad_uff_with_one_line_and_writes_nothing(tmp_path, capsys, command):
    if command == "fit":
        bad = _write(tmp_path / "ref.uff", [_nodes(2), _rec58(rsp=(2, 2), ref=(7, 2))])
    else:     # time records: a hammer hit at node 1, an accelerometer on node 7
        t = np.arange(64) / 64.0
        pulse = np.exp(-((t - 0.1) / 0.01) ** 2)
        time = {"func_type": 1, "x": t, "abscissa_inc": 1 / 64, "abscissa_min": 0.0,
                "num_pts": 64, "abscissa_spec_data_type": 17, "abscissa_axis_units_lab": "s",
                "orddenom_spec_data_type": 0, "orddenom_axis_units_lab": "NONE"}
        bad = _write(tmp_path / "ref.uff", [
            _nodes(2), _rec58(rsp=(1, 2), ref=(1, 2), data=pulse, ordinate_spec_data_type=13,
                              ordinate_axis_units_lab="N", **{k: v for k, v in time.items()
                                                              if k != "ordinate"}),
            _rec58(rsp=(7, 2), ref=(1, 2), data=pulse, **time)])
    out = tmp_path / ("modes.uff" if command == "fit" else "frf.uff")
    assert main([command, str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "node 7 is not in the geometry" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ref.uff"]


# ------------------------------------------------------------------ the command line

def test_frf_to_uff_then_fit_uff_to_modes_uff(tmp_path, capsys):
    wheel = datasets_dir() / "wheel" / "wheel.h5"
    out = tmp_path / "wheel.uff"
    assert main(["frf", str(wheel), "--out", str(out), "--uff-binary"]) == 0
    capsys.readouterr()
    assert main(["fit", str(out), "--band", "20", "160", "--out", str(tmp_path / "m.uff"),
                 "--json"]) == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    f = [m["frequency_hz"] for m in doc["modes"]]
    # the bundled wheel's Table 2 modes; the window correction survives the round trip
    np.testing.assert_allclose(f, [27.75, 99.66, 148.8], rtol=2e-3)
    z = [m["damping_ratio"] for m in doc["modes"]]
    np.testing.assert_allclose(z, [0.01607, 0.008707, 0.01292], rtol=0.05)
    assert uff.load_uff_modes(tmp_path / "m.uff").frequency_hz.size == 3


def test_fit_reads_time_records_of_a_uff_test(tmp_path, capsys, wheel_test):
    small = dataclasses.replace(wheel_test, measurements=wheel_test.measurements[:2])
    path = uff.save_uff_test(small, tmp_path / "t.uff", binary=True)
    assert main(["fit", str(path), "--peaks", "27.7"]) == 0
    assert "27.7" in capsys.readouterr().out


# ------------------------------------------------------------------ files we did not write

VENDOR_REFUSALS = {
    # file: what the one-line message must say
    "catman_time.uff": "no force record",
    "time_58b_double.uff": "no force record",
    "vibcontrol_psd.uff": "power spectral density (9)",
    "frf_scalar_dof.uff": "response node is 0",
    "pressure_truncated.uff": "'Sound Pressure' [Pa]",
    "testlab_geometry.uff": "holds no dataset 58",
    "artemis_geometry.uff": "holds no dataset 58",
    "oros_geometry.uff": "holds no dataset 58",
}


@pytest.mark.parametrize("name", sorted(VENDOR_REFUSALS))
def test_vendor_files_load_or_are_refused_in_one_line(name):
    path = DATA / name
    with pytest.raises(DataError) as e:
        if uff.uff_kind(path) == "frf":
            uff.load_uff_frf(path)
        else:
            uff.load_uff_test(path)
    msg = str(e.value)
    assert "\n" not in msg and VENDOR_REFUSALS[name] in msg and str(path) in msg


def test_testlab_geometry_with_local_systems():
    geo = uff.load_uff_geometry(DATA / "testlab_geometry.uff")
    assert len(geo.points) == 36 and geo.points["1"] == (-2.4, -0.95, 0.0)
    assert "dataset 164" in geo.units
    # node 1 measures in system 1: x along global -x, z along global -z (dataset 18)
    np.testing.assert_allclose(geo.directions["1"], np.diag([-1.0, 1.0, -1.0]), atol=1e-7)
    assert ("2", "5") in geo.edges and len(geo.edges) == 30


def test_artemis_and_oros_geometry():
    art = uff.load_uff_geometry(DATA / "artemis_geometry.uff")
    assert len(art.points) == 74 and art.points["17"] == (1.53, 0.0, 0.0)
    assert ("16", "17") in art.edges and art.units == "no dataset 164: SI assumed"
    oros = uff.load_uff_geometry(DATA / "oros_geometry.uff")
    assert len(oros.points) == 96
    np.testing.assert_allclose(oros.points["7"], (-51.619, 51.619, 50.0))   # system 1 = global
    assert oros.edges == ()


def test_every_convert_form_is_written_with_its_units(tmp_path, wheel_frf):
    small = wheel_frf.band(1.0, 3.0)
    for form in ("receptance", "mobility", "accelerance"):
        back = uff.load_uff_frf(uff.save_uff_frf(small.to_form(form), tmp_path / f"{form}.uff"))
        assert back.form == form
        np.testing.assert_allclose(
            convert_form(back.H, back.frequency_hz, from_form=form, to_form="accelerance"),
            small.H, rtol=1e-10)
