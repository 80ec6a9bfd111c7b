"""``modalid pipeline``: the main job, from the bundled hammer tests to the bicycle's stability.

The real pipeline runs once per session, through the console script exactly as the README
says (``modalid pipeline`` in an empty folder, so the default ``pipeline-out``); the other
tests check its files and numbers, and run the command in-process on broken definitions.

Tolerances
----------
The accuracy the project accepts from a modal fit on the synthetic tests is a natural
frequency within 0.1 % of the truth (MODALID-INTERFACE.md). Every downstream number is a
smooth function of the two fitted frequencies (fork lateral ``f_f``, wheel diametric
``f_w``; the rest of the chain's inputs are the same files), so its error is bounded to
first order by ``sum_i |d y / d ln f_i| * 1e-3``. The partial derivatives are computed
here by central differences of an independent re-computation of the chain
(:func:`chain`: eqs. 3, 7, 14, 10, 32 written out by hand, the four-bar's I* of eq. 1 and
``bikemodel.stability_indexes``), not read from the pipeline. E.g. ``k = (2 pi f)^2 I``
gives 0.2 % on ``k_beta_f`` and ``k_beta_w``, 0.4 % on ``h_W``, 0.31 % on ``k_beta``.

Against the paper's printed digits two more terms enter: half a unit of the last printed
digit, and the bundled default fork geometry (READING-NOTES: the paper gives no drawing),
whose equivalent inertia I* is 0.46 % above the one implied by the printed k_beta_f = 4725
and the 73.94 Hz mode (eq. 3); that offset is propagated with the same derivatives.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from bikemodel import BicycleParameters, Compliance, load_compliance, stability_indexes
from bikemodel.core.figures import FigureError
from modalid.cli import main
from modalid.formats.hammer import load_test
from modalid.fourbar import FourBarGeometry, velocity_ratios
from modalid.pipeline_report import OUTPUT_FILES
from modalid.pipeline_uncertainty import format_interval
from modalid.stiffness import equivalent_inertia
from modalid.stiffness_config import read_modes_table

REPO = Path(__file__).resolve().parent.parent
DATASETS = REPO / "datasets"
EXAMPLE = DATASETS / "pipeline" / "example.toml"

#: Accepted relative error of a fitted natural frequency on the synthetic tests.
FREQ_RTOL = 1e-3
#: Printed values (Doria et al., sections 2.5-2.7, Table 5 row 3) and half their last digit.
PAPER = {"k_beta_w": (2888.0, 0.5), "k_beta_f": (4725.0, 0.5), "h_W": (0.137, 5e-4),
         "k_beta": (4018.0, 0.5), "c_beta": (28.3, 0.05), "weave_speed": (4.358, 5e-4),
         "capsize_speed": (6.114, 5e-4), "stable_range": (1.756, 5e-4)}
CHAIN_KEYS = tuple(PAPER)


# ---------------------------------------------------------------------------------------
# An independent re-computation of the chain, as a function of the two frequencies
# ---------------------------------------------------------------------------------------
def _value(v):
    """A number of the stiffness configuration, which may carry a tolerance."""
    return v["value"] if isinstance(v, dict) else v


def _stiffness_inputs() -> dict:
    config = tomllib.loads((DATASETS / "stiffness" / "paper.toml").read_text())
    geometry = FourBarGeometry.from_mapping(
        json.loads((DATASETS / "stiffness" / "fork_geometry.json").read_text()))
    r = velocity_ratios(geometry, 0.0)
    fork = config["fork"]
    I_star = equivalent_inertia(I1=_value(fork["I1"]), I2=_value(fork["I2"]),
                                I_G4=_value(fork["I_G4"]), m4=_value(fork["m4"]),
                                tau21=r.tau21, tau41=r.tau41, tau_y41=r.tau_y41)
    return {"I_star": I_star, "I_xx": _value(config["wheel"]["I_xx"]),
            "r_F": _value(config["wheel"]["r_F"]), "L": geometry.blade_span}


INPUTS = _stiffness_inputs()
BIKE = BicycleParameters.benchmark()


def chain(f_fork: float, f_wheel: float, *, fork_inertia_scale: float = 1.0) -> dict:
    """eqs. 3, 7, 14, 15, 32 and the critical speeds, from the two mode frequencies [Hz].

    The stiffness formulas are written out here from the paper, not taken from
    ``modalid.stiffness``, so that a slip there cannot move the reference with it.
    """
    k_f = (2 * math.pi * f_fork) ** 2 * INPUTS["I_star"] * fork_inertia_scale  # eq. 3
    k_w = (2 * math.pi * f_wheel) ** 2 * INPUTS["I_xx"]  # eq. 7
    lever = 2 * INPUTS["L"] / 3  # the blade below its lumped joint
    h_W = k_w / k_f * lever**2 / INPUTS["r_F"]  # eq. 14
    k_beta = k_w * (INPUTS["r_F"] + h_W) / INPUTS["r_F"]  # eq. 10, equal to eq. 15
    c_beta = 20 * math.sqrt(k_beta / 2000)  # eq. 32
    r = stability_indexes(BIKE, compliance=Compliance(k_beta=k_beta, c_beta=c_beta, h_W=h_W))
    return {"k_beta_f": k_f, "k_beta_w": k_w, "h_W": h_W, "k_beta": k_beta,
            "c_beta": c_beta, "weave_speed": r.weave_speed, "capsize_speed": r.capsize_speed,
            "stable_range": r.stable_range}


@pytest.fixture(scope="module")
def truth() -> dict:
    """The chain with the datasets' true frequencies and its derivatives d y / d ln f."""
    f_fork = load_test(DATASETS / "fork" / "fork.h5").metadata["true_modes"]["frequency_hz"][0]
    f_wheel = load_test(DATASETS / "wheel" / "wheel.h5").metadata["true_modes"][
        "frequency_hz"][0]
    assert (f_fork, f_wheel) == (73.94, 27.75)  # Tables 1 and 2
    ref = chain(f_fork, f_wheel)
    h = FREQ_RTOL
    d_fork = {k: (chain(f_fork * (1 + h), f_wheel)[k] - chain(f_fork * (1 - h), f_wheel)[k])
              / (2 * h) for k in CHAIN_KEYS}
    d_wheel = {k: (chain(f_fork, f_wheel * (1 + h))[k] - chain(f_fork, f_wheel * (1 - h))[k])
               / (2 * h) for k in CHAIN_KEYS}
    fit_tol = {k: (abs(d_fork[k]) + abs(d_wheel[k])) * FREQ_RTOL + 1e-9 for k in CHAIN_KEYS}
    # The default geometry's I* against the one the printed k_beta_f implies (eq. 3):
    # scaling I* is scaling k_beta_f, i.e. f_fork by the square root.
    implied = 4725.0 / (2 * math.pi * 73.94) ** 2  # eq. 3 with I* = 1
    geometry_ln = 0.5 * math.log(INPUTS["I_star"] / implied)
    assert 0.004 < 2 * geometry_ln < 0.005  # the 0.46 % of the module docstring
    geometry_tol = {k: abs(d_fork[k]) * geometry_ln for k in CHAIN_KEYS}
    return {"f_fork": f_fork, "f_wheel": f_wheel, "ref": ref, "fit_tol": fit_tol,
            "geometry_tol": geometry_tol}


# ---------------------------------------------------------------------------------------
# The one real run, through the console script
# ---------------------------------------------------------------------------------------
def _console_script() -> str:
    here = Path(sys.executable).parent / "modalid"
    found = str(here) if here.exists() else shutil.which("modalid")
    assert found, "the console script 'modalid' is not installed (pip install -e .[test])"
    return found


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> dict:
    """``modalid pipeline`` in an empty folder, as the README's first command runs it."""
    cwd = tmp_path_factory.mktemp("pipeline")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    t0 = time.perf_counter()
    proc = subprocess.run([_console_script(), "pipeline"], check=False, cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    out = cwd / "pipeline-out"
    summary = json.loads((out / "summary.json").read_text(),
                         parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))
    return {"cwd": cwd, "out": out, "proc": proc, "summary": summary, "elapsed": elapsed}


def test_console_run_writes_every_file_and_nothing_else(run):
    out = run["out"]
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)
    assert [p.name for p in run["cwd"].iterdir()] == ["pipeline-out"]  # no temporary left
    for name in OUTPUT_FILES:
        assert (out / name).stat().st_size > 0, name
    for name in (n for n in OUTPUT_FILES if n.endswith(".png")):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
        assert data[-12:-4] == b"\x00\x00\x00\x00IEND", name  # complete: ends with IEND


def test_console_progress_and_result_lines(run):
    proc = run["proc"]
    err = proc.stderr.splitlines()
    assert all(line.startswith("modalid pipeline: ") for line in err)
    for step in ("fork: FRFs", "fork: fitting modes", "wheel: fitting modes", "stiffness:",
                 "bicycle:", "writing"):
        assert any(step in line for line in err), step
    s = run["summary"]
    # the speeds with their 95 % intervals (on by default; modalid.pipeline_uncertainty)
    for key, words in (("weave_speed", "weave speed"), ("capsize_speed", "capsize speed")):
        iv = s["intervals"][key]
        assert iv["value"] == s[key] and iv["low"] < s[key] < iv["high"]
        text = format_interval(iv["value"], iv["coverage_factor"] * iv["sd"], "m/s")
        assert f"{words} {text}" in proc.stdout
        # the value is printed to the decimal place of the half-width's second digit
        shown_value, shown_half = (float(t) for t in text.split()[0:3:2])
        assert abs(shown_value - s[key]) <= 0.5 * 10 ** math.floor(
            math.log10(iv["coverage_factor"] * iv["sd"]) - 1) + 1e-15
        assert shown_half > 0
    assert any("uncertainty: v_w" in line for line in err)
    assert "wrote pipeline-out/report.md" in proc.stdout
    print(f"modalid pipeline took {run['elapsed']:.1f} s")  # shown with -s; see benchmarks/


def test_identified_modes_match_the_datasets(run, truth):
    modes = run["summary"]["modes"]
    for role, f_true, desc in (("fork", truth["f_fork"], "Lateral bending"),
                               ("wheel", truth["f_wheel"], "Diametric")):
        m = modes[role]
        chosen = m["modes"][m["selected_mode"] - 1]
        assert chosen["description"] == desc
        assert chosen["true_frequency_hz"] == f_true
        assert_allclose(chosen["frequency_hz"], f_true, rtol=FREQ_RTOL)
        assert chosen["mac"] > 0.95
        # every fitted mode of the test, not only the chosen one
        for row in m["modes"]:
            assert_allclose(row["frequency_hz"], row["true_frequency_hz"], rtol=FREQ_RTOL)
            assert_allclose(row["damping_ratio"], row["true_damping_ratio"], rtol=0.10)
            # achieved: 1.5e-5 and 0.1 %; tight enough that a 5 % damping bias fails
            assert_allclose(row["frequency_hz"], row["true_frequency_hz"], rtol=2e-4)
            assert_allclose(row["damping_ratio"], row["true_damping_ratio"], rtol=0.02)
        assert m["hits_rejected"] == 2  # one double impact and one overload per dataset
    s = run["summary"]
    assert s["f_fork_lateral"] == modes["fork"]["modes"][0]["frequency_hz"]
    assert s["f_fork_lateral"] != truth["f_fork"]  # really the fitted value


def test_chain_within_fit_accuracy_of_the_paper_chain(run, truth):
    # The paper chain: the same inputs with the datasets' true (= Tables 1-2) frequencies.
    s = run["summary"]
    for key in CHAIN_KEYS:
        err = abs(s[key] - truth["ref"][key])
        assert err <= truth["fit_tol"][key], (key, s[key], truth["ref"][key],
                                              truth["fit_tol"][key])
    # the pipeline's own true-mode chain is the same computation
    for key in CHAIN_KEYS:
        assert_allclose(s["true_modes_chain"][key], truth["ref"][key], rtol=1e-9, err_msg=key)
    # the compliance passed on is the one the chain produced
    assert s["compliance"] == {"k_beta": s["k_beta"], "c_beta": s["c_beta"], "h_W": s["h_W"]}


def test_chain_against_the_papers_printed_digits(run, truth):
    s = run["summary"]
    for key, (printed, half_digit) in PAPER.items():
        tol = truth["fit_tol"][key] + truth["geometry_tol"][key] + half_digit
        assert abs(s[key] - printed) <= tol, (key, s[key], printed, tol)
    # What those tolerances are, so that a loosening shows in review.
    assert truth["fit_tol"]["k_beta_w"] / 2888 < 2.1e-3
    assert (truth["fit_tol"]["k_beta_f"] + truth["geometry_tol"]["k_beta_f"]) / 4725 < 7e-3
    assert truth["fit_tol"]["weave_speed"] + truth["geometry_tol"]["weave_speed"] < 1e-3
    assert truth["fit_tol"]["capsize_speed"] + truth["geometry_tol"]["capsize_speed"] < 1.5e-3
    # The rigid bicycle of the same run: Meijaard et al. (2007), 4.2923825363 / 6.0242620154.
    assert_allclose(s["rigid"]["weave_speed"], 4.29238253634111, atol=1e-9)
    assert_allclose(s["rigid"]["capsize_speed"], 6.02426201538837, atol=1e-9)


def test_output_files_agree_with_the_summary(run):
    out, s = run["out"], run["summary"]
    comp = load_compliance(out / "compliance.json")
    assert comp.to_dict() == s["compliance"]
    for role in ("fork", "wheel"):
        table = read_modes_table(out / f"{role}_modes.csv")
        assert_allclose(table.frequency_hz,
                        [m["frequency_hz"] for m in s["modes"][role]["modes"]], rtol=1e-9)
    assert s["outputs"] == list(OUTPUT_FILES)
    assert s["stability"]["weave_speed"] == s["weave_speed"]
    assert s["stability"]["compliant"] is True and s["rigid"]["compliant"] is False


def test_report_mentions_every_quantity_and_embeds_the_figures(run):
    out, s = run["out"], run["summary"]
    text = (out / "report.md").read_text(encoding="utf-8")
    for figure in (n for n in OUTPUT_FILES if n.endswith(".png")):
        assert f"]({figure})" in text, figure
    for words in ("k_beta_f", "k_beta_w", "h_W", "k_beta", "c_beta", "I*", "eq. 1", "eq. 3",
                  "eq. 7", "eq. 14", "eq. 15", "eq. 32", "N m/rad", "N m s/rad", "v_w", "v_c",
                  "Table 5, row 3", "Lateral bending", "Diametric", "MAC"):
        assert words in text, words
    for key in ("k_beta_f", "k_beta_w", "h_W", "k_beta", "c_beta"):
        assert f"{s[key]:.7g}" in text, key
    assert f"{s['weave_speed']:.4f}" in text and f"{s['capsize_speed']:.4f}" in text
    assert "| compliant, paper (Table 5, row 3) | 4.358 | 6.114 | 1.756 |" in text
    assert "hit h2: double hit" in text  # the rejected hits are listed


# ---------------------------------------------------------------------------------------
# In-process: the output folder, and broken definitions
# ---------------------------------------------------------------------------------------
def _definition(tmp_path: Path, text: str | None = None, name: str = "def.toml") -> Path:
    """The example with absolute paths, so that it can live in ``tmp_path``."""
    if text is None:
        text = EXAMPLE.read_text()
    text = text.replace('"../', f'"{DATASETS.as_posix()}/')
    p = tmp_path / name
    p.write_text(text)
    return p


def test_existing_out_keeps_other_files_and_gets_new_ones(capsys, tmp_path, run):
    out = tmp_path / "results"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "report.md").write_text("stale")
    assert main(["pipeline", str(_definition(tmp_path)), "--out", str(out)]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in out.iterdir()) == sorted([*OUTPUT_FILES, "notes.txt"])
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "report.md").read_text() != "stale"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml", "results"]
    # deterministic: the same numbers as the console run
    s = json.loads((out / "summary.json").read_text())
    for key in CHAIN_KEYS:
        assert s[key] == run["summary"][key], key


def test_failure_while_publishing_leaves_out_untouched(capsys, tmp_path):
    out = tmp_path / "results"
    (out / "report.md").mkdir(parents=True)  # a folder where the report should go
    rc = main(["pipeline", str(_definition(tmp_path)), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and err[-1].startswith("modalid: error: --out ")
    assert [p.name for p in out.iterdir()] == ["report.md"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml", "results"]


def test_a_figure_failing_in_its_worker_leaves_out_untouched(capsys, tmp_path, monkeypatch):
    import modalid.pipeline_figures as figures

    def broken(comp):
        raise ZeroDivisionError(f"planted in the {comp.spec.role} figure")

    # a local function cannot be sent to the warm figure process: a worker forked from
    # this process (which inherits the patch) draws it
    monkeypatch.setattr(figures, "fit_figure", broken)
    out = tmp_path / "results"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(FigureError, match="(?s)fork_fit.png: Traceback.*planted in the fork figure"):
        main(["pipeline", str(_definition(tmp_path)), "--out", str(out), "--resamples", "4"])
    capsys.readouterr()
    assert [p.name for p in out.iterdir()] == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml", "results"]


def test_figures_drawn_in_workers_equal_those_drawn_in_turn(tmp_path):
    from modalid.pipeline import run_pipeline
    from modalid.pipeline_report import write_output_folder

    result = run_pipeline(_definition(tmp_path), uncertainty=None)
    write_output_folder(result, tmp_path / "parallel", parallel=True)
    write_output_folder(result, tmp_path / "serial", parallel=False)
    names = sorted(p.name for p in (tmp_path / "serial").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "parallel").iterdir())
    assert names == sorted(OUTPUT_FILES)
    for name in names:
        assert (tmp_path / "parallel" / name).read_bytes() == (
            tmp_path / "serial" / name).read_bytes(), name


_BAD = [
    # (replace old -> new in the example, words the one-line message must contain)
    ('test = "../fork/fork.h5"', 'test = "../fork/nofork.h5"', ["[fork] test", "nofork.h5"]),
    ("lateral_mode = { band_hz = [60.0, 80.0] }", "lateral_mode = { band_hz = [80.0, 60.0] }",
     ["[fork.lateral_mode] band_hz"]),
    ("lateral_mode = { band_hz = [60.0, 80.0] }",
     "lateral_mode = { band_hz = [60.0, 80.0], near_hz = 74.0 }",
     ["[fork] lateral_mode", "exactly one"]),
    ("diametric_mode = { near_hz = 28.0 }", "", ["[wheel] diametric_mode", "missing"]),
    ('estimator = "H1"', 'estimator = "H3"', ["[processing] estimator", "H3"]),
    ('method = "circle"', 'method = "circle"\nexp_final = 2.0', ["[processing] exp_final"]),
    ('config = "../stiffness/paper.toml"', 'config = "../stiffness/none.toml"',
     ["[stiffness] config", "none.toml"]),
    ("speeds = { start = 0.0, stop = 10.0, step = 0.01 }",
     "speeds = { start = 0.0, stop = 10.0, step = -0.01 }", ["[bicycle.speeds] step"]),
    ("speeds = { start = 0.0, stop = 10.0, step = 0.01 }",
     "speeds = { start = 0.0, stop = 5000.0, step = 1.0 }",
     ["[bicycle.speeds] stop", "beyond any bicycle"]),
    ("modes_speed = 5.0", "modes_speed = 12.0", ["[bicycle] modes_speed", "outside"]),
    ("gravity = 9.81", 'gravity = "9.81"', ["[bicycle] gravity"]),
    ("k_beta = 4018.0", "k_beta = 4018.0\nk_betta = 1.0", ["[reference]", "k_betta"]),
    ("[bicycle]", "[bike]", ["missing table [bicycle]"]),
    ('title = "', 'title = ', ["not valid TOML"]),
]


@pytest.mark.parametrize(("old", "new", "words"), _BAD, ids=[b[2][0] for b in _BAD])
def test_bad_definition_is_one_line_error_and_no_output(capsys, tmp_path, old, new, words):
    text = EXAMPLE.read_text()
    assert old in text
    path = _definition(tmp_path, text.replace(old, new, 1))
    out = tmp_path / "out"
    assert main(["pipeline", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("modalid: error: "), err
    assert str(path) in err[0] or "nofork" in err[0] or "none.toml" in err[0], err[0]
    for w in words:
        assert w in err[0], (w, err[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml"]


@pytest.mark.parametrize(("old", "new", "words"), [
    # Only known once the modes are fitted: the band holds the longitudinal mode as well
    # (with the shape check off; with it, the lateral mode's direction y decides).
    ("band_hz = [60.0, 80.0]", 'band_hz = [60.0, 90.0], direction = "any"',
     ["[fork] lateral_mode: 2 fitted modes in 60-90 Hz", "73.94 Hz (y", "87.38 Hz (x"]),
    # A peak the fit cannot use: the message names the test file and the definition.
    ('test = "../wheel/wheel.h5"', 'test = "../wheel/wheel.h5"\npeaks_hz = [600.0]',
     ["wheel.h5 ([wheel] of ", "def.toml", "600"]),
], ids=["band", "peak"])
def test_mode_not_found_after_fitting_is_one_line_error(capsys, tmp_path, old, new, words):
    text = EXAMPLE.read_text()
    assert old in text
    path = _definition(tmp_path, text.replace(old, new, 1))
    assert main(["pipeline", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("modalid: error: ")
    assert not any("error" in line for line in err[:-1])
    for w in words:
        assert w in err[-1], (w, err[-1])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["def.toml"]


@pytest.mark.parametrize("case", ["missing", "folder", "out_is_file", "no_parent"])
def test_bad_paths_are_one_line_errors(capsys, tmp_path, case):
    definition, out = str(EXAMPLE), tmp_path / "out"
    if case == "missing":
        definition = str(tmp_path / "nothing.toml")
    elif case == "folder":
        definition = str(tmp_path)
    elif case == "out_is_file":
        out.write_text("x")
    else:
        out = tmp_path / "a" / "b"
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["pipeline", definition, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("modalid: error: ")
    assert (definition if case in ("missing", "folder") else str(out)) in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    if case == "out_is_file":
        assert out.read_text() == "x"


def test_json_definition_is_accepted(tmp_path):
    # The same definition as JSON (by suffix), read without running the pipeline.
    from modalid.pipeline_definition import load_definition

    data = tomllib.loads(EXAMPLE.read_text().replace('"../', f'"{DATASETS.as_posix()}/'))
    path = tmp_path / "def.json"
    path.write_text(json.dumps(data))
    d = load_definition(path)
    t = load_definition(EXAMPLE)
    assert d.fork.test_path == t.fork.test_path and d.wheel.selector.near_hz == 28.0
    assert d.reference == t.reference and d.speeds == (0.0, 10.0, 0.01)
    grid = d.speed_grid
    assert grid.size == 1001 and grid[0] == 0.0 and grid[-1] == 10.0
    assert_allclose(np.diff(grid), 0.01, rtol=1e-9)


def test_every_figure_maker_can_be_sent_to_the_warm_figure_process():
    # a maker that cannot be pickled is still drawn, by a worker forked from the caller,
    # but that worker pays matplotlib's import (~0.5 s): every figure of a run must go
    # to the warm process
    import pickle
    from functools import partial

    from bikemodel.core.figures import _dumps
    from modalid import pipeline_figures
    from modalid.pipeline import run_pipeline

    result = run_pipeline()
    assert result.uncertainty is not None
    makers = [*pipeline_figures.nominal_figures(result).values(),
              partial(pipeline_figures.uncertainty_figure, result.uncertainty, title="t")]
    for make in makers:
        back = pickle.loads(_dumps(make))
        assert back.func is make.func and len(back.args) == len(make.args)


def test_fit_figure_makes_room_for_long_reference_and_mode_names():
    # fixed margins suit the bundled tests; a lab's own names must still fit: the legend
    # and the table right of the indicator, and the title (wrapped) stay inside the figure
    import dataclasses

    import matplotlib.pyplot as plt
    from figure_checks import inside_figure, overlaps

    from modalid import pipeline_figures
    from modalid.pipeline import run_pipeline
    from modalid.pipeline_definition import load_definition

    d = load_definition(None)
    result = run_pipeline(d, uncertainty=dataclasses.replace(d.uncertainty, enabled=False))
    comp = result.fork
    long_refs = ("left-dropout-triaxial-accelerometer-hammer+y",
                 "right-dropout-triaxial-accelerometer-hammer+x")
    comp = dataclasses.replace(
        comp, test_name="steel fork, 2026-12-17, second mounting, clamp torque 40 N m",
        fit=dataclasses.replace(comp.fit, input_labels=long_refs),
        spec=dataclasses.replace(comp.spec, mode_name="first lateral bending"))
    for c in (result.fork, comp):
        fig = pipeline_figures.fit_figure(c)
        top = fig.axes[0]
        table = [t for t in top.texts if t.get_transform() == top.transAxes]
        side = [top.get_legend(), *table]
        assert not inside_figure(fig, [*side, top.title]), c.test_name
        assert not overlaps(fig, side)
        plt.close(fig)
