"""Raw hammer-test records and their HDF5 / CSV layouts: round trips and every bad input."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from modalid.errors import DataError
from modalid.formats.hammer import load_test, save_test
from modalid.records import HammerTest, Hit, Measurement, dof_label
from modalid.synth import SimulationSpec, simulate_test


@pytest.fixture(scope="module")
def small_test() -> HammerTest:
    """A two-point, two-hit wheel test: small but real (noise, quantisation, traps)."""
    spec = SimulationSpec(structure="wheel", fs=512.0, n_samples=512, pretrigger=16,
                    excitations=("W01+y",), points=("W01", "W03"), n_hits=2,
                    pulse_width=4e-3, force_range=512.0, response_range=512.0,
                    double_impact=("W03", "W01+y", 1), clipped=("W01", "W01+y", 0))
    return simulate_test(spec, rng=7)


def assert_same_test(a: HammerTest, b: HammerTest, *, exact: bool) -> None:
    """Same content; ``exact=False`` allows the float32 rounding of stored channels."""
    assert a.name == b.name
    assert a.metadata == b.metadata
    assert a.edges == b.edges
    pd.testing.assert_frame_equal(a.points, b.points, check_exact=False, rtol=1e-15)
    assert len(a.measurements) == len(b.measurements)
    for ma, mb in zip(a.measurements, b.measurements, strict=True):
        assert (ma.point_id, ma.excitation_id, ma.excitation_point, ma.channel_names) == \
               (mb.point_id, mb.excitation_id, mb.excitation_point, mb.channel_names)
        assert_array_equal(ma.coordinates, mb.coordinates)
        assert_array_equal(ma.response_directions, mb.response_directions)
        assert_array_equal(ma.excitation_direction, mb.excitation_direction)
        for ha, hb in zip(ma.hits, mb.hits, strict=True):
            assert ha.hit_id == hb.hit_id
            assert (ha.force_range, ha.response_range) == (hb.force_range, hb.response_range)
            assert ha.n_samples == hb.n_samples
            # CSV stores time to 10 significant digits: fs and t0 agree to ~1e-10
            assert_allclose([ha.fs, ha.t0], [hb.fs, hb.t0], rtol=1e-9, atol=1e-12)
            if exact:
                assert_array_equal(ha.force, hb.force)
                assert_array_equal(ha.response, hb.response)
            else:
                # float32 storage: relative rounding 2^-24 ~ 6e-8 of each value
                assert_allclose(hb.force, ha.force, rtol=1.2e-7, atol=0)
                assert_allclose(hb.response, ha.response, rtol=1.2e-7, atol=0)


# --------------------------------------------------------------------------- records

def test_records_validate_shapes():
    with pytest.raises(DataError, match=r"mem hit 'h1': response has 7 samples, force has 8"):
        Hit(fs=100.0, force=np.zeros(8), response=np.zeros((3, 7)), t0=0.0, hit_id="h1",
            source="mem")
    with pytest.raises(DataError, match="sampling rate"):
        Hit(fs=0.0, force=np.zeros(8), response=np.zeros((3, 8)), t0=0.0, hit_id="h1",
            source="mem")
    h = Hit(fs=100.0, force=np.zeros(8), response=np.zeros((2, 8)), t0=-0.02, hit_id="h1",
            source="mem")
    assert_allclose(h.time, -0.02 + np.arange(8) / 100.0)
    assert not h.force.flags.writeable
    with pytest.raises(DataError, match=r"2 response channels, but the measurement names 3"):
        Measurement("P1", [0, 0, 0], ("ax", "ay", "az"), np.eye(3), "P1+y", "P1", [0, 1, 0],
                    (h,))
    with pytest.raises(DataError, match="unit vectors"):
        Measurement("P1", [0, 0, 0], ("ax", "ay"), [[1, 0, 0], [0, 2, 0]], "P1+y", "P1",
                    [0, 1, 0], (h,))
    m = Measurement("P1", [0, 0, 0], ("ax", "ay"), [[1, 0, 0], [0, -1, 0]], "P1+y", "P1",
                    [0, 1, 0], (h,))
    assert m.output_labels == ("P1:+x", "P1:-y")
    with pytest.raises(DataError, match="measurement point 'P1' is not in the mesh"):
        HammerTest("t", (m,), {"P2": (0, 0, 0)})
    t = HammerTest("t", (m,), {"P1": (0, 0, 0)})
    assert t.points.loc["P1"].tolist() == [0.0, 0.0, 0.0]
    assert t.measurement("P1", "P1+y") is t.measurements[0]
    assert dof_label("Q", np.array([0.6, 0.8, 0.0]), "skew") == "Q:skew"


# --------------------------------------------------------------------------- round trips

def test_hdf5_round_trip(small_test, tmp_path):
    path = save_test(small_test, tmp_path / "t.h5")
    back = load_test(path)
    assert back.source == str(path)
    assert_same_test(small_test, back, exact=False)
    with h5py.File(path) as f:
        assert f.attrs["layout_version"] == 1
        d = f["points/W01/W01+y/h1/ay"]
        assert d.dtype == np.float32 and d.compression == "gzip"
        assert d.attrs["units"] == "m/s^2"
    # second save/load is lossless (values are already float32)
    again = load_test(save_test(back, tmp_path / "t2.hdf5"))
    assert_same_test(back, again, exact=True)


def test_csv_round_trip_and_replace(small_test, tmp_path):
    folder = tmp_path / "wheel_csv"
    manifest = save_test(small_test, folder, fmt="csv")
    assert manifest == folder.resolve() / "manifest.csv"
    back = load_test(folder)                     # a folder is read through its manifest
    assert_same_test(small_test, back, exact=False)
    # HDF5 and CSV copies of the same test agree exactly (both float32)
    from_h5 = load_test(save_test(small_test, tmp_path / "t.h5"))
    assert_same_test(from_h5, load_test(manifest), exact=True)
    # saving again replaces the folder (no stale files survive)
    (folder / "stale.csv").write_text("x\n")
    save_test(small_test, folder, fmt="csv")
    assert not (folder / "stale.csv").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_csv_columns_found_by_name_and_units_converted(small_test, tmp_path):
    folder = tmp_path / "daq"
    save_test(small_test, folder, fmt="csv")
    f = folder / "W01_W01+y_h2.csv"
    df = pd.read_csv(f)
    ref = load_test(folder).measurement("W01", "W01+y").hits[1]
    # a DAQ's order and units: acceleration first, in g; force in kN; time in ms
    out = pd.DataFrame({"az [g]": df["az [m/s^2]"] / 9.80665, "time [ms]": df["time [s]"] * 1e3,
                        "ay [g]": df["ay [m/s^2]"] / 9.80665, "force [kN]": df["force [N]"] / 1e3,
                        "ax [mm/s^2]": df["ax [m/s^2]"] * 1e3})
    out.to_csv(f, index=False, float_format="%.17g")
    hit = load_test(folder).measurement("W01", "W01+y").hits[1]
    assert_allclose(hit.force, ref.force, rtol=1e-13, atol=1e-12)
    assert_allclose(hit.response, ref.response, rtol=1e-13, atol=1e-12)
    assert_allclose(hit.fs, ref.fs, rtol=1e-12)


def test_save_rejects_bad_names_and_fmt(small_test, tmp_path):
    with pytest.raises(ValueError, match="fmt must be"):
        save_test(small_test, tmp_path / "x", fmt="xlsx")
    m = small_test.measurements[0]
    bad_hit = dataclasses.replace(m.hits[0], hit_id="a/b")
    bad = dataclasses.replace(small_test, measurements=(dataclasses.replace(m, hits=(bad_hit,)),))
    with pytest.raises(DataError, match="hit id 'a/b'"):
        save_test(bad, tmp_path / "bad.h5")
    with pytest.raises(DataError, match="hit id 'a/b'"):
        save_test(bad, tmp_path / "bad", fmt="csv")
    assert list(tmp_path.iterdir()) == []       # nothing half-written


def test_load_dispatch_errors(tmp_path):
    with pytest.raises(DataError, match=r"nothere\.h5: no such file"):
        load_test(tmp_path / "nothere.h5")
    (tmp_path / "t.txt").write_text("x")
    with pytest.raises(DataError, match=r"t\.txt: unsupported file type '\.txt'"):
        load_test(tmp_path / "t.txt")
    (tmp_path / "junk.h5").write_text("not hdf5")
    with pytest.raises(DataError, match=r"junk\.h5: not a readable HDF5 file"):
        load_test(tmp_path / "junk.h5")


# --------------------------------------------------------------------------- bad CSV input

@pytest.fixture
def csv_folder(small_test, tmp_path) -> Path:
    folder = tmp_path / "t"
    save_test(small_test, folder, fmt="csv")
    return folder


def _edit_cell(path: Path, row: int, col: int, value: str) -> None:
    """Set data row ``row`` (0-based, after the header), column ``col`` of a CSV file."""
    lines = path.read_text().splitlines()
    cells = lines[row + 1].split(",")
    cells[col] = value
    lines[row + 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


HIT = "W03_W01+y_h1.csv"


@pytest.mark.parametrize("col, value, message", [
    (0, "0.1646484375", r"column 'time \[s\]': non-uniform sampling at sample 100"),
    (2, "nan", r"column 'ax \[m/s\^2\]': non-finite value nan at sample 100"),
    (3, "inf", r"column 'ay \[m/s\^2\]': non-finite value inf at sample 100"),
    (4, "1.2.3", r"column 'az \[m/s\^2\]': value at sample 100 is '1.2.3', not a number"),
])
def test_csv_bad_samples(csv_folder, col, value, message):
    _edit_cell(csv_folder / HIT, 100, col, value)
    with pytest.raises(DataError, match=re.escape(str(csv_folder / HIT)) + ".*" + message):
        load_test(csv_folder)


def test_csv_decreasing_time(csv_folder):
    f = csv_folder / HIT
    t = pd.read_csv(f)["time [s]"].to_numpy()
    _edit_cell(f, 200, 0, repr(float(t[198])))
    with pytest.raises(DataError, match=r"W03_W01\+y_h1\.csv: column 'time \[s\]': time does "
                                        r"not increase at sample 200"):
        load_test(csv_folder)


def test_csv_channels_of_different_length(csv_folder):
    f = csv_folder / HIT
    lines = f.read_text().splitlines()
    lines[-1] = ",".join(lines[-1].split(",")[:3]) + ",,"    # ay, az end one sample early
    f.write_text("\n".join(lines) + "\n")
    n = len(lines) - 2
    with pytest.raises(DataError, match=rf"column 'ay \[m/s\^2\]': value at sample {n} is empty"):
        load_test(csv_folder)


def test_csv_missing_column_and_unknown_unit(csv_folder):
    f = csv_folder / HIT
    df = pd.read_csv(f, dtype=str)
    df.drop(columns="az [m/s^2]").to_csv(f, index=False)
    with pytest.raises(DataError, match=r"W03_W01\+y_h1\.csv: missing column\(s\) \['az'\]"):
        load_test(csv_folder)
    df.rename(columns={"az [m/s^2]": "az [m/s^3]"}).to_csv(f, index=False)  # a jerk
    with pytest.raises(DataError, match=r"column 'az \[m/s\^3\]': unknown acceleration unit "
                                        r"'m/s\^3'"):
        load_test(csv_folder)
    df.rename(columns={"force [N]": "force [kg]"}).to_csv(f, index=False)  # a mass
    with pytest.raises(DataError, match=r"column 'force \[kg\]': unknown force unit 'kg'"):
        load_test(csv_folder)
    df.rename(columns={"force [N]": "force"}).to_csv(f, index=False)
    with pytest.raises(DataError, match=r"column header 'force' does not read 'name \[unit\]'"):
        load_test(csv_folder)


def test_csv_units_of_any_spelling_are_converted_by_their_dimensions(csv_folder):
    f = csv_folder / HIT
    df = pd.read_csv(f, dtype=str)
    ref = load_test(csv_folder).measurement("W03", "W01+y").hits[0]
    ft, kgf = 0.3048, 9.80665
    df = df.rename(columns={"az [m/s^2]": "az [ft/s^2]", "force [N]": "force [kgf]"})
    df["az [ft/s^2]"] = (df["az [ft/s^2]"].astype(float) / ft).map(repr)
    df["force [kgf]"] = (df["force [kgf]"].astype(float) / kgf).map(repr)
    df.to_csv(f, index=False)
    hit = load_test(csv_folder).measurement("W03", "W01+y").hits[0]
    assert_allclose(hit.force, ref.force, rtol=1e-14)
    assert_allclose(hit.response, ref.response, rtol=1e-14, atol=1e-300)


def test_csv_force_without_impact(csv_folder):
    f = csv_folder / HIT
    df = pd.read_csv(f)
    rng = np.random.default_rng(0)
    df["force [N]"] = 0.1 * rng.standard_normal(len(df))      # the hammer missed
    df.to_csv(f, index=False)
    with pytest.raises(DataError, match=r"W03_W01\+y_h1\.csv: column 'force \[N\]': no impact "
                                        r"found.*at sample \d+"):
        load_test(csv_folder)


@pytest.mark.parametrize("column, value, message", [
    ("x [m]", "abc", r"row 3: column 'x \[m\]' is 'abc', not a number"),
    ("directions", "+x;+y", r"row 3: 3 channels \['ax', 'ay', 'az'\] but 2 directions"),
    ("directions", "+x;+q;+z", r"row 3: column 'directions': direction '\+q' is neither"),
    ("excitation_direction", "0 2 0", (r"row 3: column 'excitation_direction': direction "
                                       r"'0 2 0' is not a unit vector")),
    ("file", "gone.csv", r"gone\.csv: no such file \(listed in the manifest\)"),
    ("hit_id", "h1", r"row 3: hit 'h1' listed twice"),
    ("point_id", "", r"row 3: column 'point_id' is empty"),
    ("y [m]", "0.5", r"row 3: point 'W01' has coordinates .* but an earlier row gives"),
    ("response_full_scale [m/s^2]", "-3", (r"row 3: column 'response_full_scale \[m/s\^2\]' "
                                           "must be positive")),
])
def test_csv_bad_manifest_rows(csv_folder, column, value, message):
    man = csv_folder / "manifest.csv"
    df = pd.read_csv(man, dtype=str, keep_default_na=False)
    df.loc[1, column] = value                  # data row 1 is line 3 of the file
    df.to_csv(man, index=False)
    with pytest.raises(DataError, match=message):
        load_test(man)


def test_csv_manifest_missing_column(csv_folder):
    man = csv_folder / "manifest.csv"
    pd.read_csv(man, dtype=str).drop(columns="excitation_direction").to_csv(man, index=False)
    with pytest.raises(DataError, match=r"manifest\.csv: manifest lacks column\(s\) "
                                        r"\['excitation_direction'\]"):
        load_test(man)


# --------------------------------------------------------------------------- bad HDF5 input

@pytest.fixture
def h5_file(small_test, tmp_path) -> Path:
    return save_test(small_test, tmp_path / "t.h5")


G = re.escape("points/W03/W01+y/h1")
G_PATH = "points/W03/W01+y/h1"


def test_hdf5_nan_and_length(h5_file):
    with h5py.File(h5_file, "r+") as f:
        d = f[f"{G_PATH}/ay"]
        x = d[()]
        x[37] = np.nan
        d[...] = x
    with pytest.raises(DataError, match=rf"t\.h5:/{G}/ay: non-finite value nan at sample 37"):
        load_test(h5_file)
    with h5py.File(h5_file, "r+") as f:
        attrs = dict(f[f"{G_PATH}/ay"].attrs)
        del f[f"{G_PATH}/ay"]
        d = f[G_PATH].create_dataset("ay", data=np.zeros(100, np.float32))
        d.attrs.update(attrs)
    with pytest.raises(DataError, match=rf"/{G}/ay: has 100 samples but force has 512"):
        load_test(h5_file)


def test_hdf5_missing_dataset_attribute_and_unit(h5_file):
    with h5py.File(h5_file, "r+") as f:
        f[f"{G_PATH}/az"].attrs["units"] = "furlong/fortnight^2"
    with pytest.raises(DataError, match=rf"/{G}/az: unknown acceleration unit "
                                        r"'furlong/fortnight\^2'"):
        load_test(h5_file)
    with h5py.File(h5_file, "r+") as f:
        del f[f"{G_PATH}/az"]
    with pytest.raises(DataError, match=rf"t\.h5:/{G}: missing dataset 'az'"):
        load_test(h5_file)
    with h5py.File(h5_file, "r+") as f:
        del f[G_PATH].attrs["fs"]
    with pytest.raises(DataError, match=rf"/{G}: missing attribute 'fs'"):
        load_test(h5_file)


def test_hdf5_no_impact_and_version(h5_file):
    with h5py.File(h5_file, "r+") as f:
        f[f"{G_PATH}/force"][...] = np.zeros(512, np.float32)
    with pytest.raises(DataError, match=rf"/{G}/force: no impact found"):
        load_test(h5_file)
    with h5py.File(h5_file, "r+") as f:
        f.attrs["layout_version"] = 99
    with pytest.raises(DataError, match=r"t\.h5: layout_version 99 is not supported"):
        load_test(h5_file)


def test_hdf5_units_converted(h5_file, small_test):
    with h5py.File(h5_file, "r+") as f:
        d = f[f"{G_PATH}/force"]
        d[...] = (d[()].astype(float) / FORCE_LBF).astype(np.float64)
        d.attrs["units"] = "lbf"
        a = f[f"{G_PATH}/ay"]
        a[...] = a[()] / np.float32(9.80665)
        a.attrs["units"] = "g"
        a.attrs["full_scale"] = 512.0 / 9.80665
    hit = load_test(h5_file).measurement("W03", "W01+y").hits[0]
    ref = small_test.measurement("W03", "W01+y").hits[0]
    assert_allclose(hit.force, ref.force, rtol=1e-6, atol=1e-6 * 512)
    assert_allclose(hit.response[1], ref.response[1], rtol=1e-6, atol=1e-6 * 512)
    assert hit.response_range == pytest.approx(512.0, rel=1e-12)


FORCE_LBF = 4.4482216152605


def test_metadata_survives_as_json(h5_file, small_test):
    back = load_test(h5_file)
    assert back.metadata["quality_traps"] == small_test.metadata["quality_traps"]
    with h5py.File(h5_file) as f:
        assert json.loads(f.attrs["metadata"])["spec"]["fs"] == 512.0


def test_csv_spreadsheet_export_with_bom(csv_folder, small_test):
    """Spreadsheet exports start with a UTF-8 byte-order mark and may pad headers."""
    f = csv_folder / HIT
    text = f.read_text().replace("time [s],force [N]", "time[s], force [N]", 1)
    f.write_bytes(b"\xef\xbb\xbf" + text.encode())
    man = csv_folder / "manifest.csv"
    man.write_bytes(b"\xef\xbb\xbf" + man.read_bytes())
    hit = load_test(csv_folder).measurement("W03", "W01+y").hits[0]
    assert_allclose(hit.force, small_test.measurement("W03", "W01+y").hits[0].force, rtol=1.2e-7)


@pytest.mark.parametrize("fmt", ["csv", "hdf5"])
def test_bad_input_through_the_cli(small_test, tmp_path, capsys, fmt):
    """`modalid fit` on a malformed test: exit status 2, one line naming file/channel/sample."""
    from modalid.cli import main

    if fmt == "csv":
        folder = tmp_path / "t"
        save_test(small_test, folder, fmt="csv")
        _edit_cell(folder / HIT, 100, 3, "nan")
        path = folder / "manifest.csv"
        expect = r"W03_W01\+y_h1\.csv: column 'ay \[m/s\^2\]': non-finite value nan at sample 100"
    else:
        path = save_test(small_test, tmp_path / "t.h5")
        with h5py.File(path, "r+") as f:
            f[f"{G_PATH}/ay"].attrs["units"] = "m/s^3"
        expect = rf"t\.h5:/{G}/ay: unknown acceleration unit 'm/s\^3'"
    assert main(["fit", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(expect, err[0]), err
