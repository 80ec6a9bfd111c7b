"""Sobol indices: an analytic function with known indices, the bicycle study, files, CLI."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from bikemodel.cli import main
from bikemodel.design import build_parameters
from bikemodel.errors import InputFileError, ParameterError
from bikemodel.parameters import BicycleParameters, Compliance
from bikemodel.sensitivity import (
    SobolFactor,
    SobolStudy,
    run_sobol,
    sobol_from_dict,
    sobol_indices,
)
from bikemodel.sobolio import load_sobol, save_sobol
from bikemodel.stability import analyse_designs


def ishigami(x, a=7.0, b=0.1):
    return (np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2
            + b * x[:, 2] ** 4 * np.sin(x[:, 0]))[:, None]


def ishigami_reference(a=7.0, b=0.1):
    """Analytic indices (Ishigami and Homma 1990; Sobol' and Levitan 1999)."""
    v1 = 0.5 * (1 + b * math.pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * math.pi**8 * (1 / 18 - 1 / 50)
    var = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / var, np.array([v1 + v13, v2, v13]) / var


def test_ishigami_indices_through_the_engine():
    pi = math.pi
    calls = []

    def model(x):
        calls.append(len(x))
        return ishigami(x)

    res = sobol_indices(["x1", "x2", "x3"], [(-pi, pi)] * 3, model, n_base=4096,
                        output_names=["y"], seed=1, chunk=5000, n_resamples=50)
    s1, st = ishigami_reference()
    t = res.table["y"]
    # N = 4096 scrambled Sobol' points: the estimators are within ~0.02 of the truth;
    # the bootstrap half-widths are of that size too
    np.testing.assert_allclose(t["S1"], s1, atol=0.025)
    np.testing.assert_allclose(t["ST"], st, atol=0.025)
    assert np.all(t["S1_conf"] > 0) and np.all(t["ST_conf"] < 0.1)
    # chunked: the model saw at most `chunk` rows at a time, N (d + 2) in all
    assert max(calls) <= 5000 and sum(calls) == 4096 * 5
    assert res.samples.shape == (4096 * 5, 3) and res.outputs.shape == (4096 * 5, 1)


@pytest.mark.parametrize("n", [0, 3, 100, 2.0, True])
def test_bad_base_sample_counts(n):
    with pytest.raises(ParameterError, match="power of 2|integer"):
        sobol_indices(["x"], [(0, 1)], lambda x: x, n_base=n, output_names=["y"])


def test_non_finite_model_output_is_named():
    with pytest.raises(ParameterError, match="'y' is not finite"):
        sobol_indices(["a", "b"], [(0, 1), (0, 1)], lambda x: np.where(x[:, :1] > 0.5, np.nan, x[:, :1]),
                      n_base=8, output_names=["y"])


def _small_study(**kw):
    factors = (SobolFactor("c", 0.05, 0.11), SobolFactor("xB", 0.2, 0.4, "x_B"),
               SobolFactor("k_beta", 2166.0, 5022.0))
    return SobolStudy(name="small", factors=factors, n_base=4, dv=0.05, n_resamples=20, **kw)


@pytest.fixture(scope="module")
def small_result():
    return run_sobol(_small_study(), chunk=7)  # chunks smaller than the study


def test_bicycle_outputs_equal_designs_built_one_by_one(small_result):
    res = small_result
    runs = res.runs
    assert len(runs) == 4 * 5 and list(res.indices.index) == ["c", "xB", "k_beta"]
    base = BicycleParameters.benchmark()
    designs = [build_parameters(base, {"c": r.c, "xB": r.xB}) for r in runs.itertuples()]
    comps = [Compliance(k_beta=r.k_beta, c_beta=28.3, h_W=0.137) for r in runs.itertuples()]
    ref = analyse_designs(designs, comps, dv=0.05)
    np.testing.assert_allclose(runs["weave_speed"], [r.weave_speed for r in ref], atol=1e-10)
    np.testing.assert_allclose(runs["capsize_speed"], [r.capsize_speed for r in ref], atol=1e-10)
    np.testing.assert_allclose(runs["stable_area"], [r.stable_area for r in ref], atol=1e-10)
    assert res.counts()["no_stable_range"] == 0
    assert res.ranking("stable_range").index[0] in ("c", "xB")


def test_designs_without_a_stable_range_count_as_zero():
    # negative trail: never self-stable; with a little positive trail: stable
    study = SobolStudy(name="trail", factors=(SobolFactor("c", -0.06, 0.08),),
                       compliance=None, n_base=8, dv=0.05, v_extend=12.0, n_resamples=10)
    runs = run_sobol(study).runs
    none = runs["no_stable_range"]
    assert none.any() and (~none).any()
    assert (runs.loc[none, ["stable_range", "stable_area"]] == 0).all().all()
    assert (runs.loc[~none, "stable_range"] > 0).all()
    # a speed not found below v_extend is censored there, never NaN
    assert np.isfinite(runs[["weave_speed", "capsize_speed"]].to_numpy()).all()
    assert (runs.loc[runs["censored"], ["weave_speed", "capsize_speed"]].max(axis=1) == 12).all()


def test_results_files_reload(tmp_path):
    res = run_sobol(_small_study(area=False))
    paths = save_sobol(res, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "small.h5", "small.json", "small_indices.csv", "small_runs.csv"]
    for key in ("json", "hdf5"):
        back = load_sobol(paths[key])
        pd.testing.assert_frame_equal(back.indices, res.indices)
        pd.testing.assert_frame_equal(back.runs, res.runs)
        assert back.study == res.study
    meta = json.loads(paths["json"].read_text())
    assert meta["kind"] == "sobol" and meta["layout_version"] == 1
    assert meta["units"]["k_beta"] == "N m/rad" and meta["units"]["xB"] == "m"
    # plain CSV, readable by pandas without options
    flat = pd.read_csv(paths["indices"], index_col=0)
    assert "stable_range_ST_conf" in flat.columns and "stable_area_S1" not in flat.columns
    other = tmp_path / "x.json"
    other.write_text('{"kind": "study"}')
    with pytest.raises(InputFileError, match="not a bikemodel Sobol"):
        load_sobol(other)


def test_study_file_section_round_trip(tmp_path):
    study = _small_study()
    assert sobol_from_dict(study.to_dict()) == study
    with pytest.raises(ParameterError, match="f.toml: unknown \\[sobol\\] key"):
        sobol_from_dict({"sobol": {"N": 4}}, source="f.toml")
    with pytest.raises(ParameterError, match="range"):
        sobol_from_dict({"sobol": {"factors": [{"name": "c", "range": [1]}]}})


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("n", ["100", "abc", "0", "-4"])
def test_cli_bad_n_is_one_line_and_writes_nothing(capsys, tmp_path, n):
    out_dir = tmp_path / "out"
    code, out, err = run_cli(capsys, "study", "--sobol", n, "--out", str(out_dir), "--quiet")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "--sobol N" in err and "power of 2" in err
    assert not out_dir.exists()


def test_cli_study_file_json_and_files(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        'name = "tiny"\n[analysis]\ndv = 0.05\n[sobol]\nn_base = 2\nn_resamples = 10\n'
        'area = false\nfactors = [{name = "c", range = [0.05, 0.11]},'
        ' {name = "xB", range = [0.2, 0.4]}]\n')
    code, out, err = run_cli(capsys, "study", "--study", str(f), "--json", "--quiet",
                             "--out", str(tmp_path / "o"))
    assert code == 0, err
    data = json.loads(out)
    assert data["kind"] == "sobol" and data["counts"]["designs"] == 2 * 4
    assert set(data["indices"]) == {"weave_speed", "capsize_speed", "stable_range"}
    back = load_sobol(data["files"]["hdf5"])
    assert back.study.name == "tiny" and len(back.runs) == 8
    code, _, err = run_cli(capsys, "study", "--sobol", "4", "--campaign", "rigid")
    assert code == 2 and err.count("\n") == 1


def test_bundled_study_file_is_the_default_study():
    from pathlib import Path

    from bikemodel.core.fileio import read_mapping

    p = Path(__file__).resolve().parent.parent / "datasets" / "studies" / "sobol_table4.toml"
    study = sobol_from_dict(read_mapping(p), source=str(p), folder=p.parent)
    assert study == SobolStudy(name="sobol_table4", description=study.description)


def test_figure_beside_correlation_bars(tmp_path, small_result):
    import matplotlib.pyplot as plt
    from matplotlib.image import imread

    from bikemodel.sensitivity_plots import plot_sobol, save_sobol_figure

    res = small_result
    corr = pd.DataFrame({"stable_range": [0.5, 0.6]}, index=["c", "xB"])
    for out in ("weave_speed", "capsize_speed", "stable_area"):
        corr[out] = 0.1
    fig, axes = plot_sobol(res, corr)
    assert axes.shape == (4, 2)
    from matplotlib.container import BarContainer

    bars = [c for c in axes[2, 1].containers if isinstance(c, BarContainer)]
    st_bars = bars[1]  # range row: S1 then ST
    np.testing.assert_allclose([b.get_height() for b in st_bars],
                               res.indices[("stable_range", "ST")].to_numpy())
    rho_bars = axes[2, 0].containers[0]
    assert [b.get_height() for b in rho_bars] == [0.5, 0.6, 0.0]  # k_beta: not in corr
    plt.close(fig)
    png = save_sobol_figure(res, tmp_path, corr)
    assert png.name == "small.png" and imread(png).shape[0] > 500


@pytest.mark.parametrize("seed", [0, 7])
def test_estimators_are_salibs_bit_for_bit(seed):
    # the engine's own Saltelli/Jansen estimators and bootstrap (the shared parts
    # computed once) against SALib's analyze on the same outputs
    from SALib.analyze import sobol as salib

    from bikemodel.sensitivity import _saltelli_analyze

    d, n = 4, 256
    rng = np.random.default_rng(5)
    y = np.sin(rng.uniform(-3, 3, n * (d + 2))) + rng.uniform(0, 1, n * (d + 2)) ** 3
    problem = {"num_vars": d, "names": list("abcd"), "bounds": [[0, 1]] * d}
    np.random.seed(11)  # seed 0: both draw the resamples from numpy's global state
    ref = salib.analyze(problem, y, calc_second_order=False, num_resamples=30,
                        conf_level=0.9, seed=seed)
    np.random.seed(11)
    ours = _saltelli_analyze(y, d, 30, 0.9, seed)
    for stat in ("S1", "S1_conf", "ST", "ST_conf"):
        np.testing.assert_array_equal(ours[stat], np.asarray(ref[stat], dtype=float))


def test_impossible_factor_range_is_refused_naming_parameter_and_run():
    # the sampled columns pass the records' bounds (vectorised) before any matrix
    study = SobolStudy(name="heavy", factors=(SobolFactor("mB", 85.0, 1e300),
                                              SobolFactor("k_beta", 2000.0, 1e300)),
                       n_base=4, n_resamples=10)
    with pytest.raises(ParameterError, match=r"'mB' = .* is beyond any bicycle .* in run \d+"):
        run_sobol(study, chunk=3)
    stiff = SobolStudy(name="stiff", factors=(SobolFactor("k_beta", 2000.0, 1e300),),
                       n_base=4, n_resamples=10)
    with pytest.raises(ParameterError, match=r"'k_beta' = .* is beyond any bicycle .* in run"):
        run_sobol(stiff, chunk=3)


@pytest.mark.parametrize("seed", [0, 3])
def test_samples_are_salibs_bit_for_bit(seed):
    from SALib.sample import sobol as salib

    from bikemodel.sensitivity import _saltelli_sample

    problem = {"num_vars": 3, "names": ["a", "b", "c"], "bounds": [[0, 1], [-2, 5], [10, 11]]}
    ref = salib.sample(dict(problem), 64, calc_second_order=False, scramble=True, seed=seed)
    np.testing.assert_array_equal(_saltelli_sample(dict(problem), 64, seed), ref)
