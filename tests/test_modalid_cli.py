"""``modalid frf`` and ``modalid fit``: in-process through ``main(argv)``, and once as a script."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from modalfit_systems import circular_hits, make_test, three_dof

from modalid.cli import main
from modalid.formats.frffile import load_frf
from modalid.formats.hammer import save_test
from modalid.shapes import mac
from modalid.synth import true_modes

DATASETS = Path(__file__).resolve().parent.parent / "datasets"
TABLES = {
    "fork": [(73.94, 0.0131), (87.38, 0.0267), (196.3, 0.00391)],
    "wheel": [(27.75, 0.01607), (99.66, 0.008707), (148.8, 0.01292)],
    "fork_wheel": [(17.7, 0.00181), (24.99, 0.00552), (26.86, 0.00586), (53.38, 0.01041)],
}


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(code, err, *fragments):
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    # warnings about rejected hits may come first; the error is one line, the last
    errors = [ln for ln in lines if ln.startswith("modalid: error: ")]
    assert len(errors) == 1 and lines[-1] == errors[0], err
    assert all(ln.startswith("modalid: warning: ") for ln in lines[:-1]), err
    assert "Traceback" not in err
    for frag in fragments:
        assert frag in errors[0], errors[0]


def _check_modes(doc, name):
    modes = doc["modes"]
    f = np.array([m["frequency_hz"] for m in modes])
    z = np.array([m["damping_ratio"] for m in modes])
    truth = true_modes(name)
    for r, (fp, zp) in enumerate(TABLES[name]):
        k = int(np.argmin(np.abs(f - fp)))
        # the acceptance bounds: 0.1 % in frequency, 10 % in damping, MAC > 0.95
        assert f[k] == pytest.approx(fp, rel=1e-3)
        assert z[k] == pytest.approx(zp, rel=0.10)
        # achieved (circle fit): 1.5e-5 and 0.11 %; margins keep a 5 % damping bias out
        assert f[k] == pytest.approx(fp, rel=2e-4)
        assert z[k] == pytest.approx(zp, rel=0.02)
        shape = np.array([complex(*modes[k]["shape"][lab]) for lab in truth.dof_labels])
        assert mac(shape, truth.shapes[:, r])[0, 0] > 0.95


@pytest.mark.parametrize("name", sorted(TABLES))
def test_fit_json_recovers_tables_1_to_3(capsys, name):
    code, out, err = run(capsys, "fit", DATASETS / name / f"{name}.h5", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["exp_window_tau_s"] > 0
    _check_modes(doc, name)
    # the two quality traps of each bundled test are reported and left out
    assert len(doc["rejected_hits"]) == 2
    assert err.count("rejected:") == 2


def test_frf_then_fit_through_an_frf_file(capsys, tmp_path):
    out_h5 = tmp_path / "wheel_frf.h5"
    code, out, err = run(capsys, "frf", DATASETS / "wheel" / "wheel.h5", "--out", out_h5)
    assert code == 0, err
    assert "24 outputs x 1 inputs" in out and "2 hit(s) rejected" in out
    frf = load_frf(out_h5)
    assert frf.form == "accelerance" and frf.exp_window_tau > 0 and len(frf.rejected) == 2
    code, out, err = run(capsys, "fit", out_h5, "--json")
    assert code == 0, err
    _check_modes(json.loads(out), "wheel")
    # the CSV layout, in mobility, fitted by peak picking within a band
    out_csv = tmp_path / "wheel_frf.csv"
    assert run(capsys, "frf", DATASETS / "wheel" / "wheel.h5", "--out", out_csv,
               "--form", "mobility")[0] == 0
    code, out, err = run(capsys, "fit", out_csv, "--method", "peak", "--band", 80, 200,
                         "--json")
    assert code == 0, err
    f = [m["frequency_hz"] for m in json.loads(out)["modes"]]
    assert f == pytest.approx([99.66, 148.8], rel=1e-3)


def test_fit_table_csv_and_plots(capsys, tmp_path):
    modes_csv = tmp_path / "modes.csv"
    plots = tmp_path / "plots"
    code, out, err = run(capsys, "fit", DATASETS / "fork" / "fork.h5", "--out", modes_csv,
                         "--plot", plots, "--peaks", "74,87.5,196")
    assert code == 0, err
    assert "3 mode(s)" in out and "exponential window tau" in out
    table = pd.read_csv(modes_csv)
    assert table["frequency_hz"].to_numpy() == pytest.approx([73.94, 87.38, 196.3], rel=1e-3)
    assert {"damping_ratio", "mpc", "dominant_direction", "shape:F05:+y"} <= set(table.columns)
    # the table is what `modalid stiffness` reads
    from modalid.stiffness_config import read_modes_table
    assert read_modes_table(modes_csv).frequency_hz == pytest.approx(
        tuple(table["frequency_hz"]))
    names = sorted(p.name for p in plots.iterdir())
    for expected in ["indicator.png", "circle_mode1.png", "circle_mode3.png",
                     "shape_mode2.png"]:
        assert expected in names
    assert any(n.startswith("frf_") for n in names)
    for p in plots.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fit_csv_manifest_input(capsys):
    code, out, err = run(capsys, "fit", DATASETS / "wheel" / "csv", "--json",
                         "--estimator", "H2")
    assert code == 0, err
    _check_modes(json.loads(out), "wheel")


@pytest.fixture()
def all_clipped(tmp_path):
    # every hit overloads the force channel (range 1 N; the sampled pulses peak at 5-15 N)
    rng = np.random.default_rng(0)
    f = np.fft.rfftfreq(512, 1 / 512.0)
    H = three_dof().accelerance(f)[:1, 0, :]
    recs = circular_hits(H, 512, 512.0, n_hits=2, rng=rng, pre=20)
    test = make_test({"P": recs}, 512.0, pre=20, force_range=1.0)
    return save_test(test, tmp_path / "clipped.h5")


def test_errors_are_one_line_and_leave_nothing(capsys, tmp_path, all_clipped):
    out = tmp_path / "modes.csv"
    cases = [
        (("fit", tmp_path / "missing.h5", "--out", out), ["missing.h5", "no such file"]),
        (("fit", all_clipped, "--out", out), ["every hit at point P", "overload"]),
        (("fit", DATASETS / "wheel" / "wheel.h5", "--band", 200, 100, "--out", out),
         ["--band 200 100"]),
        (("fit", DATASETS / "wheel" / "wheel.h5", "--peaks", "400", "--band", 10, 200),
         ["peak 400 Hz lies outside the band"]),
        (("fit", DATASETS / "wheel" / "wheel.h5", "--band", 170, 230), ["no peak stands"]),
        (("fit", DATASETS / "wheel" / "wheel.h5", "--out", tmp_path / "modes.txt"),
         ["modes.txt", ".csv"]),
        (("frf", DATASETS / "wheel" / "wheel.h5", "--out", tmp_path / "w.txt"),
         ["w.txt", ".h5"]),
    ]
    for argv, fragments in cases:
        code, _, err = run(capsys, *argv)
        one_line_error(code, err, *fragments)
        assert not out.exists()
    assert not list(tmp_path.glob(".*tmp*"))


def test_malformed_inputs(capsys, tmp_path):
    # an FRF CSV with a text value; a raw CSV test with NaN in one record
    bad = tmp_path / "bad_frf.csv"
    bad.write_text("# modalid.frf layout_version=1\n# form=mobility\n"
                   "frequency_hz,re(A:+x/B+x),im(A:+x/B+x)\n1,1,1\n2,oops,1\n3,1,1\n")
    code, _, err = run(capsys, "fit", bad)
    one_line_error(code, err, "bad_frf.csv", "line 5", "'oops' is not a number")
    folder = tmp_path / "wheel_csv"
    shutil.copytree(DATASETS / "wheel" / "csv", folder)
    rec = folder / "W02_W01+y_h1.csv"
    lines = rec.read_text().splitlines()
    cells = lines[500].split(",")
    cells[2] = "nan"
    lines[500] = ",".join(cells)
    rec.write_text("\n".join(lines) + "\n")
    code, _, err = run(capsys, "fit", folder, "--json")
    one_line_error(code, err, "W02_W01+y_h1.csv")
    code, _, err = run(capsys, "frf", folder, "--out", tmp_path / "x.h5")
    one_line_error(code, err, "W02_W01+y_h1.csv")
    assert not (tmp_path / "x.h5").exists()
    # modalid frf refuses an FRF file; argparse rejects a malformed --peaks (exit 2)
    frf_file = tmp_path / "f.h5"
    assert run(capsys, "frf", DATASETS / "wheel" / "wheel.h5", "--out", frf_file)[0] == 0
    code, _, err = run(capsys, "frf", frf_file, "--out", tmp_path / "y.h5")
    one_line_error(code, err, "already an FRF file")
    code, _, err = run(capsys, "fit", frf_file, "--peaks", "27,abc")
    assert code == 2 and "'abc' is not a frequency" in err


def test_console_script_runs():
    exe = shutil.which("modalid")
    argv = [exe] if exe else [sys.executable, "-m", "modalid.cli"]
    proc = subprocess.run([*argv, "fit", str(DATASETS / "wheel" / "wheel.h5"), "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    _check_modes(json.loads(proc.stdout), "wheel")
    proc = subprocess.run([*argv, "fit", "no/such/file.h5"], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 2 and proc.stderr.startswith("modalid: error: ")


def test_plot_functions_return_what_they_drew():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from modalfit_systems import frfdata

    from modalid import plots
    from modalid.fit import fit_modes

    s = three_dof()
    frf = frfdata(s, np.arange(0.1, 250, 0.1), form="accelerance")
    frf = dataclasses.replace(frf, points={f"P{j}": (float(j), 0.0, 0.0) for j in range(3)},
                              edges=(("P0", "P1"), ("P1", "P2")))
    fit = fit_modes(frf)
    axes = plots.plot_frf(frf, "P1:+x", "P0+x", fit=fit)
    assert len(axes.magnitude.lines) == 1 + fit.n_modes        # FRF + one marker per mode
    ax = plots.plot_circle(fit.circles[0])
    assert ax.get_title().startswith("mode 1:") and len(ax.lines) == 4
    _, ax2 = plt.subplots()
    lines = plots.plot_shape(fit, 2, points=frf.points, output_points=frf.output_points,
                             edges=frf.edges, projection="xy", ax=ax2)
    # the undeformed and the deformed mesh lines (one polyline each), points, coloured points
    assert all(line.axes is ax2 for line in lines) and len(lines) == 4
    moved = lines[-1].get_offsets()     # the deformed points, coloured by normal motion
    assert np.ptp(moved[:, 0]) > 0
    ind = plots.plot_indicator(fit)
    assert len(ind.lines) == fit.indicator.shape[0] + 1   # curves + the peak markers
    assert len(ind.lines[-1].get_xdata()) == fit.n_modes
    with pytest.raises(ValueError, match="projection must be one of"):
        plots.plot_shape(fit, 1, points=frf.points, output_points=frf.output_points,
                         projection="top")
    plt.close("all")


def _corrupt(lines: list[str], kind: str) -> list[str]:
    header = lines[0].split(",")
    body = [ln.split(",") for ln in lines[1:]]
    if kind == "decreasing time":
        body[300][0], body[301][0] = body[301][0], body[300][0]
    elif kind == "unknown unit":
        header[2] = "ax [furlong/s^2]"
    elif kind == "missing force column":
        header = header[:1] + header[2:]
        body = [row[:1] + row[2:] for row in body]
    elif kind == "short row":
        body[700] = body[700][:-1]
    elif kind == "no impact":
        for row in body:
            row[1] = "0.0"
    elif kind == "infinite value":
        body[900][3] = "inf"
    return [",".join(header)] + [",".join(row) for row in body]


@pytest.mark.parametrize("kind", ["decreasing time", "unknown unit", "missing force column",
                                  "short row", "no impact", "infinite value"])
def test_each_bad_raw_record_is_one_line_naming_the_file(capsys, tmp_path, kind):
    folder = tmp_path / "wheel_csv"
    shutil.copytree(DATASETS / "wheel" / "csv", folder)
    rec = folder / "W04_W01+y_h3.csv"
    rec.write_text("\n".join(_corrupt(rec.read_text().splitlines(), kind)) + "\n")
    out = tmp_path / "modes.csv"
    code, _, err = run(capsys, "fit", folder, "--out", out)
    one_line_error(code, err, "W04_W01+y_h3.csv")
    assert not out.exists()


def test_fit_lscf_json_csv_and_figures(capsys, tmp_path):
    # the global fit on the bundled two-reference fork test (Table 1), every mode once
    modes_csv, plots = tmp_path / "modes.csv", tmp_path / "plots"
    code, out, err = run(capsys, "fit", DATASETS / "fork" / "fork.h5", "--method", "lscf",
                         "--band", "40", "250", "--orders", "2", "30", "--json",
                         "--out", modes_csv, "--plot", plots)
    assert code == 0, err
    doc = json.loads(out)
    _check_modes(doc, "fork")
    assert len(doc["modes"]) == 3
    assert {m["damping_method"] for m in doc["modes"]} == {"lscf"}
    assert {m["damping_flag"] for m in doc["modes"]} == {"ok"}
    g = doc["lscf"]
    assert g["orders"] == list(range(2, 31)) and len(g["poles_per_order"]) == 29
    assert len(g["selection"]["chosen"]) == 3 and g["selection"]["mode"] == "auto"
    assert all(q["frf_correlation"] > 0.99 for q in g["quality"])
    table = pd.read_csv(modes_csv)
    assert list(table["damping_method"]) == ["lscf"] * 3
    assert list(table["damping_flag"]) == ["ok"] * 3
    names = {p.name for p in plots.iterdir()}
    assert {"stabilization.png", "synthesis.png", "automac.png"} <= names
    for p in plots.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(("argv", "fragment"), [
    (["--order", "12"], "--order applies to --method lscf only"),
    (["--method", "lscf", "--orders", "30", "10"], "--orders 30 10"),
    (["--method", "lscf", "--freq-tol", "-1"], "freq_tol must be a positive number"),
    (["--method", "lscf", "--order", "10", "--peaks", "74"], "give one"),
    (["--method", "lscf", "--order", "99"], "model order 99 was not evaluated"),
])
def test_fit_lscf_bad_options_are_one_line(capsys, tmp_path, argv, fragment):
    code, _, err = run(capsys, "fit", DATASETS / "wheel" / "wheel.h5", *argv)
    one_line_error(code, err, fragment)
