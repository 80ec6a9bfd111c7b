"""The ``bikemodel stability`` and ``bikemodel eigenvalues`` commands."""

import csv
import json
import shutil
import subprocess

import pytest
from matplotlib.image import imread

from bikemodel.cli import main
from bikemodel.parameters import BicycleParameters, save_parameters


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_stability_json_rigid(capsys):
    code, out, err = run(capsys, "stability", "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert abs(data["weave_speed"] - 4.29238253634111) < 1e-9
    assert abs(data["capsize_speed"] - 6.02426201538837) < 1e-9
    assert data["wobble_speeds"] == [] and data["stable_area"] > 0
    assert {"weave_speed", "capsize_speed", "stable_range", "stable_area", "wobble_speeds"} <= set(data)


def test_stability_assembly_summary_and_plots(capsys, tmp_path):
    png, modes = tmp_path / "eig.png", tmp_path / "modes.pdf"
    code, out, _ = run(capsys, "stability", "--compliance", "assembly", "--plot", str(png),
                       "--modes-plot", str(modes), "--speeds", "0:10:0.05")
    assert code == 0
    assert "weave speed v_w:     4.357977" in out and "capsize speed v_c:   6.114500" in out
    img = imread(png)
    assert img.shape[0] > 500 and img.shape[1] > 500
    assert modes.read_bytes().startswith(b"%PDF")


def test_stability_explicit_and_file_compliance_agree(capsys, tmp_path):
    comp = tmp_path / "c.json"
    comp.write_text(json.dumps({"k_beta": 4018.0, "c_beta": 14.2, "h_W": 0.137}))
    _, out1, _ = run(capsys, "stability", "--json", "--compliance-file", str(comp))
    _, out2, _ = run(capsys, "stability", "--json", "--k-beta", "4018", "--c-beta", "14.2",
                     "--h-w", "0.137")
    a, b = json.loads(out1), json.loads(out2)
    assert a["wobble_speeds"] == b["wobble_speeds"] and round(a["wobble_speeds"][0], 1) == 7.5


def test_eq32_damping_when_c_beta_omitted(capsys):
    _, out, _ = run(capsys, "stability", "--json", "--k-beta", "4018", "--h-w", "0.137")
    assert round(json.loads(out)["compliance"]["c_beta"], 1) == 28.3


def test_eigenvalues_csv_and_json(capsys, tmp_path):
    path = tmp_path / "eig.csv"
    code, out, _ = run(capsys, "eigenvalues", "--speeds", "0:5:0.5", "--compliance", "wheel",
                       "--csv", str(path))
    assert code == 0 and "11 speeds x 6 roots" in out
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 66 and rows[0].keys() == {"speed [m/s]", "mode", "real [1/s]", "imag [1/s]"}
    at5 = [r for r in rows if float(r["speed [m/s]"]) == 5.0 and r["mode"] == "capsize"]
    assert float(at5[0]["real [1/s]"]) < 0
    code, out, _ = run(capsys, "eigenvalues", "--speeds", "5:5.5:0.5", "--json")
    data = json.loads(out)
    assert data["labels"] == ["weave", "weave", "capsize", "castering"]
    assert abs(data["real"][0][2] - -0.32286642900409) < 1e-12


def test_params_file(capsys, tmp_path):
    path = tmp_path / "long.json"
    save_parameters(BicycleParameters.benchmark().replace(w=1.1), path)
    _, out, _ = run(capsys, "stability", "--json", "--params", str(path))
    assert json.loads(out)["weave_speed"] != pytest.approx(4.2923825, abs=1e-3)


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["stability", "--params", "missing.json"], "missing.json: no such file"),
        (["stability", "--speeds", "0:10"], "expected START:STOP:STEP"),
        (["stability", "--speeds", "5:1:0.1"], "need 0 <= START < STOP"),
        (["stability", "--speeds", "0:10:-1"], "STEP must be positive"),
        (["stability", "--speeds", "a:b:c"], "must be numbers"),
        (["stability", "--speeds", "0:5000:1"], "STOP beyond any bicycle (at most 1000 m/s)"),
        (["damping", "--speeds", "0:5000:1"], "STOP beyond any bicycle"),
        (["stability", "--k-beta", "-5", "--h-w", "0"], "'k_beta' must be positive"),
        (["stability", "--k-beta", "4018"], "--k-beta and --h-w are both needed"),
        (["stability", "--compliance", "wheel", "--k-beta", "1"], "give only one of"),
        (["stability", "--plot", "out.gif"], "must end in .png, .svg or .pdf"),
        (["eigenvalues", "--speeds", "0:1:0.1", "--compliance-file", "nope.json"], "nope.json"),
    ],
)
def test_bad_input_one_line_exit_2(capsys, tmp_path, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_bad_parameter_file_names_file_and_key(capsys, tmp_path):
    data = BicycleParameters.benchmark().to_dict()
    data["mH"] = -4.0
    path = tmp_path / "neg.json"
    path.write_text(json.dumps(data))
    code, _, err = run(capsys, "stability", "--params", str(path))
    assert code == 2 and "neg.json" in err and "'mH' must be positive" in err


def test_unknown_key_in_compliance_file(capsys, tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"k_beta": 1.0, "c_beta": 1.0, "h_W": 0.0, "k_beta_f": 2.0}))
    code, _, err = run(capsys, "stability", "--compliance-file", str(path))
    assert code == 2 and "unknown parameter(s): k_beta_f" in err


def test_failed_plot_leaves_no_file(capsys, tmp_path):
    # --modes-speed outside the sweep fails after the eigenvalue plot was drawn:
    # neither figure may be left half-written, and the first is complete or absent.
    code, _, err = run(capsys, "stability", "--speeds", "0:3:0.1", "--plot",
                       str(tmp_path / "a.png"), "--modes-plot", str(tmp_path / "b.png"),
                       "--modes-speed", "9")
    assert code == 2 and "outside --speeds" in err
    assert not (tmp_path / "b.png").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_console_script_subprocess(tmp_path):
    exe = shutil.which("bikemodel")
    assert exe, "the bikemodel console script is not installed (pip install -e .)"
    ok = subprocess.run([exe, "stability", "--json", "--compliance", "wheel"],
                        capture_output=True, text=True, timeout=120, check=False)
    assert ok.returncode == 0
    data = json.loads(ok.stdout)
    assert (round(data["weave_speed"], 3), round(data["capsize_speed"], 3)) == (4.344, 6.061)
    bad = subprocess.run([exe, "stability", "--speeds", "x"], capture_output=True, text=True,
                         timeout=120, check=False)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and bad.stderr.count("\n") == 1
