"""Parametric studies: the paper's campaigns, flags, files and the ``bikemodel study`` command.

The paper's qualitative findings (Doria et al., section 5.2 and conclusions) are
asserted as OUR MODEL GIVES THEM; where they differ from the paper the test says so
and the comparison is written in the README (study section), not tuned away.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from figure_checks import annotation_texts, has_unit, inside_figure, overlaps
from numpy.testing import assert_allclose

from bikemodel.cli import main
from bikemodel.errors import InputFileError, ParameterError
from bikemodel.parameters import Compliance
from bikemodel.study import (
    INDEXES,
    Factor,
    StudyDefinition,
    compliance_campaign,
    correlation_table,
    effects_table,
    least_influential,
    load_study_file,
    ranking,
    rigid_campaign,
    run_campaigns,
    run_study,
    study_from_dict,
)
from bikemodel.study_plots import (
    plot_correlations,
    plot_effects,
    plot_eigenvalue_overview,
    plot_speeds_by_factor,
    save_study_figures,
)
from bikemodel.studyio import load_study, save_study

STUDIES = Path(__file__).resolve().parent.parent / "datasets" / "studies"


@pytest.fixture(scope="module")
def campaigns():
    """The three campaigns of the paper (768 runs, about 3-4 s on two cores)."""
    return run_campaigns(["rigid", "wheel", "assembly"])


# -- the pipeline reproduces the paper's reference numbers ----------------------------


def test_run_at_benchmark_levels_reproduces_meijaard_and_table5():
    # A run whose factor levels are the benchmark's must be the benchmark bicycle:
    # v_w = 4.2924, v_c = 6.0243 m/s (Meijaard et al. 2007; 4 printed digits).
    rigid = run_study(StudyDefinition(name="anchor", factors=(Factor("c", (0.08, 0.11)),)))
    row = rigid.table.iloc[0]
    assert row["weave_speed"] == pytest.approx(4.2924, abs=5e-5)
    assert row["capsize_speed"] == pytest.approx(6.0243, abs=5e-5)
    assert row["stable_range"] == pytest.approx(6.0243 - 4.2924, abs=1e-4)
    # Table 5 of the paper (3 printed decimals): compliant wheel 4.344 / 6.061 and front
    # assembly 4.358 / 6.114 m/s, with c_beta by eq. 32 as in the paper's campaigns.
    for h_w, k, vw, vc in ((0.0, 2888.0, 4.344, 6.061), (0.137, 4018.0, 4.358, 6.114)):
        defn = StudyDefinition(name="t5", factors=(Factor("k_beta", (k, 5500.0)),),
                               compliance=Compliance.from_stiffness(k, h_w))
        row = run_study(defn).table.iloc[0]
        assert row["weave_speed"] == pytest.approx(vw, abs=5e-4)
        assert row["capsize_speed"] == pytest.approx(vc, abs=5e-4)


def test_study_matches_direct_analysis_of_the_same_bicycles():
    from bikemodel.stability import analyse_designs

    defn = StudyDefinition(name="two", factors=(Factor("rF", (0.305, 0.368)),
                                                Factor("lam", (math.pi / 12, 7 * math.pi / 60))))
    table = run_study(defn, chunk=1, workers=1).table
    direct = analyse_designs([defn.run_inputs(r)[0] for r in defn.design_matrix()])
    assert_allclose(table["weave_speed"], [r.weave_speed for r in direct], rtol=0, atol=1e-12)
    assert_allclose(table["stable_area"], [r.stable_area for r in direct], rtol=0, atol=1e-12)


# -- the paper's qualitative findings, as our model gives them ------------------------


def test_rigid_most_influential_are_xB_c_rF(campaigns):
    # Paper: "the most influential design parameters are the position of the centre
    # of mass in the longitudinal direction, trail, and front wheel radius". Agrees,
    # in this order, for the range, the area and both criteria.
    res = campaigns["rigid"]
    for criterion in ("area", "range", "range+area"):
        assert list(ranking(res, criterion=criterion).index[:3]) == ["xB", "c", "rF"]
    rk = ranking(res)
    # Together they explain most of the variance of the range (main effects).
    assert rk.loc[["xB", "c", "rF"], "share_range"].sum() > 0.8


def test_rigid_signs_of_the_effects(campaigns):
    rho = correlation_table(campaigns["rigid"])
    # Moving the mass centre forward and increasing trail widen the range and area;
    # larger front wheel and wheelbase narrow them (abstract, conclusions).
    for idx in ("stable_range", "stable_area"):
        assert rho.loc["xB", idx] > 0.4 and rho.loc["c", idx] > 0.4
        assert rho.loc["rF", idx] < -0.25 and rho.loc["w", idx] < 0
        # Small stabilising m_H and z_B (lower mass centre), moderate r_R (paper);
        # ours: all three positive but small.
        assert 0 < rho.loc["mH", idx] < 0.15 and 0 < rho.loc["zB", idx] < 0.15
        assert 0 < rho.loc["rR", idx] < 0.1
        # Caster angle: "small negative effect on area and range".
        assert -0.15 < rho.loc["lam", idx] < 0
    # Weave speed: down with r_F, strongly up with trail, moderately up with w and lambda.
    assert rho.loc["rF", "weave_speed"] < -0.25 and rho.loc["c", "weave_speed"] > 0.6
    assert 0.2 < rho.loc["w", "weave_speed"] < 0.6 and 0.1 < rho.loc["lam", "weave_speed"] < 0.4
    # Capsize speed: r_F destabilising, trail and forward x_B stabilising.
    assert rho.loc["rF", "capsize_speed"] < -0.25
    assert rho.loc["c", "capsize_speed"] > 0.5 and rho.loc["xB", "capsize_speed"] > 0.5


def test_least_influential_depends_on_the_criterion(campaigns):
    # Paper: lambda has the least effect. Ours: lambda by the area (the index the
    # paper calls more reliable, our default), but r_R by the range or by the sum:
    # lambda's range correlation (-0.12) is larger than r_R's (0.07). See README.
    res = campaigns["rigid"]
    assert least_influential(res) == "lam"
    assert least_influential(res, criterion="range") == "rR"
    assert least_influential(res, criterion="range+area") == "rR"
    assert abs(correlation_table(res).loc["lam", "stable_area"]) < 0.02


def test_compliance_campaigns_replace_lambda_and_keep_the_ranking(campaigns):
    rigid_rank = list(ranking(campaigns["rigid"]).index)
    for kind in ("wheel", "assembly"):
        res = campaigns[kind]
        assert res.definition.replaced == "lam"
        # "in the same place": k_beta sits where lambda was in the factor list.
        assert res.definition.factor_names.index("k_beta") == rigid_campaign().factor_names.index(
            "lam")
        rk = ranking(res)
        # The geometric and mass factors keep their order (lambda removed) ...
        assert [f for f in rk.index if f != "k_beta"] == [f for f in rigid_rank if f != "lam"]
        # ... and the stiffness itself is the least influential, |rho| < 0.05.
        assert rk.index[-1] == "k_beta"
        rho = correlation_table(res)
        assert (rho.loc["k_beta"].abs() < 0.05).all()
        # No run flagged: wobble stays stable in every self-stable range.
        assert not res.table["wobble_unstable"].any()
        assert not res.table["no_stable_range"].any()


def test_compliance_effect_paired_with_the_rigid_bicycles(campaigns):
    # Same 128 bicycles (lambda at the benchmark's pi/10), rigid and compliant.
    rig = rigid_campaign()
    rigid7 = run_study(replace(rig, name="rigid7",
                               factors=tuple(f for f in rig.factors if f.name != "lam")))
    base = rigid7.table[list(INDEXES)].to_numpy()
    diffs = {}
    for kind in ("wheel", "assembly"):
        t = campaigns[kind].table
        for k in sorted(t["k_beta"].unique()):
            sub = t[t["k_beta"] == k][list(INDEXES)].to_numpy()
            diffs[kind, k] = (sub - base).mean(axis=0)
    for d in diffs.values():
        # Compliance raises the weave speed: the self-stable range starts later.
        assert 0.0 < d[0] < 0.15
    # Wheel compliance (h_W = 0): range slightly narrower, as the paper says.
    assert -0.03 < diffs["wheel", 2166.0][2] < 0 and -0.03 < diffs["wheel", 3610.0][2] < 0
    # Front assembly (h_W = 0.137 m): range slightly WIDER on average (capsize speed
    # rises more than weave speed), as in the paper's own Table 5 (1.756 > 1.732 m/s)
    # but not as its section 5.2 ("small destabilising effect"). See README.
    assert 0 < diffs["assembly", 3013.0][2] < 0.06 and 0 < diffs["assembly", 5022.0][2] < 0.06
    # More compliance, bigger change.
    assert abs(diffs["wheel", 2166.0][2]) > abs(diffs["wheel", 3610.0][2])
    assert diffs["assembly", 3013.0][2] > diffs["assembly", 5022.0][2]


def test_fraction_ranks_like_the_full_factorial(campaigns):
    frac = run_study(load_study_file(STUDIES / "example_fraction.json"))
    assert len(frac.table) == 64
    full = effects_table(campaigns["rigid"], interactions=False)
    part = effects_table(frac, interactions=False)
    # Resolution V: main effects aliased only with >= 4-factor interactions.
    assert_allclose(part[("stable_range", "effect")], full[("stable_range", "effect")],
                    atol=0.05)
    assert list(ranking(frac).index[:3]) == ["xB", "c", "rF"]


# -- flags -----------------------------------------------------------------------------


def test_flag_no_stable_range_and_policy():
    # Negative trail: weave never stabilises below v_extend, no self-stable range.
    defn = StudyDefinition(name="flags", factors=(Factor("c", (0.08, -0.04)),
                                                  Factor("xB", (0.3, 0.4))))
    res = run_study(defn)
    t = res.table
    assert t["no_stable_range"].tolist() == [False, False, True, True]
    assert (t.loc[t["no_stable_range"], ["stable_range", "stable_area"]] == 0).all().all()
    assert t["extended_range"].tolist() == [False, False, True, True]
    # "include": all four runs count; "exclude": only the two unflagged.
    assert len(res.stats_table()) == 4
    excl = replace(res, definition=replace(defn, flagged="exclude"))
    assert len(excl.stats_table()) == 2


def test_flag_wobble_unstable_with_low_damping():
    # c_beta divided by ten (2.83 N m s/rad): wobble unstable from about 1.3 m/s
    # (paper, Figure 22), hence inside every self-stable range.
    defn = StudyDefinition(name="wob", factors=(Factor("c", (0.08, 0.11)),),
                           compliance=Compliance(4018.0, 2.83, 0.137), damping="fixed")
    t = run_study(defn).table
    assert t["wobble_unstable"].all() and not t["no_stable_range"].any()


def test_extension_beyond_v_max_finds_large_capsize_speeds(campaigns):
    t = campaigns["rigid"].table
    ext = t[t["extended_range"]]
    assert len(ext) == 3 and (ext["capsize_speed"] > 10.0).all()
    assert np.isfinite(t["capsize_speed"]).all()


# -- definitions, files ----------------------------------------------------------------


def test_compliance_campaign_uses_eq32_per_run():
    defn = compliance_campaign("assembly", rigid_campaign(), "lam")
    x = defn.design_matrix()
    _, comp = defn.run_inputs(x[1])
    assert comp.h_W == 0.137 and comp.k_beta == 5022.0
    assert comp.c_beta == pytest.approx(20 * math.sqrt(5022.0 / 2000.0), rel=1e-14)
    p, _ = defn.run_inputs(x[1])
    assert p.lam == pytest.approx(math.pi / 10)
    with pytest.raises(ParameterError, match="not in study"):
        compliance_campaign("wheel", rigid_campaign(), "k_beta")


def test_study_files_load_and_the_toml_equals_the_builtin_campaign():
    a = load_study_file(STUDIES / "table4_rigid.toml")
    assert np.array_equal(a.design_matrix(), rigid_campaign().design_matrix())
    b = load_study_file(STUDIES / "table4_assembly.toml")
    assert b.factor_names[-1] == "k_beta" and b.compliance.h_W == 0.137
    c = load_study_file(STUDIES / "example_three_level.toml")
    assert c.base.mB == 95.0 and len(c.design_matrix()) == 18
    assert study_from_dict(a.to_dict()) == a


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('name = "x"\nfoo = 1\n[[factors]]\nname = "c"\nlevels = [0.05, 0.1]\n', "foo"),
        ('name = "x"\n[[factors]]\nname = "trail"\nlevels = [0.05, 0.1]\n', "trail"),
        ('name = "x"\n[[factors]]\nname = "k_beta"\nlevels = [3000, 5000]\n', "compliance"),
        ('name = "x"\n[[factors]]\nname = "c"\nlevels = [0.05]\n', "two or more"),
        ('name = "x"\n[analysis]\nvmax = 3\n[[factors]]\nname = "c"\nlevels = [0.05, 0.1]\n',
         "vmax"),
        ('name = "x"\n' + '[[factors]]\nname = "c"\nlevels = [0.05, 0.1]\n' * 2, "twice"),
    ],
)
def test_bad_study_files_name_file_and_key(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError, match=match) as exc:
        load_study_file(f)
    assert str(f) in str(exc.value)


def test_unreadable_study_files(tmp_path):
    with pytest.raises(InputFileError, match="no such file"):
        load_study_file(tmp_path / "none.toml")
    (tmp_path / "b.toml").write_text("name = \n")
    with pytest.raises(InputFileError, match="not valid TOML"):
        load_study_file(tmp_path / "b.toml")
    (tmp_path / "c.yaml").write_text("")
    with pytest.raises(InputFileError, match=".toml or .json"):
        load_study_file(tmp_path / "c.yaml")


def test_save_and_reload_csv_and_hdf5(tmp_path):
    defn = load_study_file(STUDIES / "example_three_level.toml")
    res = run_study(defn)
    paths = save_study(res, tmp_path)
    for kind in ("csv", "hdf5"):
        back = load_study(paths[kind])
        assert back.definition == defn
        assert back.version == res.version
        assert list(back.table.columns) == list(res.table.columns)
        assert_allclose(back.table[list(INDEXES)].to_numpy(), res.table[list(INDEXES)].to_numpy(),
                        rtol=0, atol=0)
        assert (back.table["no_stable_range"] == res.table["no_stable_range"]).all()
    header = paths["csv"].read_text().splitlines()[0]  # layout 2: no comment lines
    assert "stable_area [m/s^2]" in header and "c [m]" in header
    import h5py

    with h5py.File(paths["hdf5"]) as h5:
        assert h5["runs/weave_speed"].attrs["unit"] == "m/s"
        assert json.loads(h5.attrs["study"])["name"] == "example_three_level"
    (tmp_path / "x.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputFileError, match="not a bikemodel study"):
        load_study(tmp_path / "x.csv")


def test_results_csv_is_plain_and_its_metadata_beside_it(tmp_path):
    import h5py
    import pandas as pd

    defn = load_study_file(STUDIES / "example_three_level.toml")
    res = run_study(defn)
    paths = save_study(res, tmp_path)
    plain = pd.read_csv(paths["csv"])  # no options needed
    assert plain.columns[0] == "run" and "weave_speed [m/s]" in plain.columns
    assert len(plain) == len(res.table)
    assert_allclose(plain["weave_speed [m/s]"], res.table["weave_speed"], rtol=0, atol=0)
    meta = json.loads(paths["json"].read_text())
    assert meta["kind"] == "bikemodel.study" and meta["layout_version"] == 2
    assert meta["units"]["stable_area"] == "m/s^2" and meta["csv"] == paths["csv"].name
    assert load_study(paths["json"]).definition == defn
    with h5py.File(paths["hdf5"]) as h5:
        assert h5.attrs["kind"] == "bikemodel.study" and h5.attrs["layout_version"] == 2
        assert json.loads(h5.attrs["units"])["weave_speed"] == "m/s"
    # a layout-1 file (metadata in comment lines) still loads
    old = tmp_path / "old_results.csv"
    old.write_text(f"# bikemodel {res.version}\n# study: {json.dumps(defn.to_dict())}\n"
                   + paths["csv"].read_text())
    assert load_study(old).definition == defn
    paths["json"].unlink()
    with pytest.raises(InputFileError, match="no sidecar"):
        load_study(paths["csv"])


# -- plots ------------------------------------------------------------------------------


def test_plots_draw_what_they_are_given(campaigns, tmp_path):
    res = campaigns["rigid"]
    fig, ax = plt.subplots()
    bars = plot_correlations(correlation_table(res), ax=ax)
    assert len(bars) == 8 and len(bars[0]) == 4
    assert bars[3][2].get_height() == pytest.approx(correlation_table(res).loc["xB",
                                                                             "stable_range"])
    assert has_unit(ax.get_ylabel())
    plt.close(fig)
    fig, ax = plt.subplots()
    b = plot_effects(effects_table(res), "stable_area", top=5, ax=ax)
    assert len(b) == 5
    assert b[-1].get_width() == pytest.approx(effects_table(res)[("stable_area", "effect")]
                                              .abs().max())
    assert "[m/s$^2$]" in ax.get_xlabel()
    # the variance shares written at the bars' ends do not collide
    assert not overlaps(fig, annotation_texts(fig))
    plt.close(fig)
    with pytest.raises(ParameterError, match="index"):
        plot_effects(effects_table(res), "range")


def test_speeds_by_factor_shows_each_factor_and_its_means(campaigns):
    res = campaigns["assembly"]
    fig, axes = plot_speeds_by_factor(res)
    visible = [ax for ax in axes.flat if ax.get_visible()]
    assert len(visible) == 8
    assert fig._suptitle.get_text().startswith("assembly:")  # titled with its campaign
    t = res.table
    for ax, f in zip(visible, res.definition.factors, strict=True):
        assert has_unit(ax.get_xlabel())
        assert [tick.get_text() for tick in ax.get_xticklabels()] == \
            [f"{lv * (180 / np.pi if f.name == 'lam' else 1):.4g}" for lv in f.levels]
        means = [ln for ln in ax.lines if ln.get_marker() == "s"]
        at_low = np.isclose(t[f.name], f.levels[0])
        assert_allclose(means[0].get_ydata()[0], t.loc[at_low, "weave_speed"].mean())
        assert_allclose(means[1].get_ydata()[0], t.loc[at_low, "capsize_speed"].mean())
    assert has_unit(axes[0, 0].get_ylabel())
    titles = [ax.title for ax in visible] + [fig._suptitle, fig.legends[0]]
    assert not overlaps(fig, titles) and not inside_figure(fig, titles)
    plt.close(fig)


def test_eigenvalue_overview_panels_titled_by_levels(campaigns):
    res = campaigns["rigid"]
    fig, axes = plot_eigenvalue_overview(res, n_speeds=51)
    visible = [ax for ax in axes.flat if ax.get_visible()]
    assert len(visible) == 8
    ranges = [float(ax.get_title().split("range ")[1].split(" m/s")[0]) for ax in visible]
    top = res.table["stable_range"].sort_values(ascending=False)
    assert_allclose(ranges[:4], top.iloc[:4].round(2))   # the widest ranges first
    first = visible[0].get_title()
    run = int(first.split()[1].rstrip(":"))
    row = res.table.iloc[run]
    # the levels in the title are the run's: x_B high (0.4 m) or low
    assert ("$x_B$+" in first) == (row["xB"] == 0.4)
    assert fig._suptitle.get_text().startswith("rigid:")
    for ax in visible:
        styles = {ln.get_linestyle() for ln in ax.lines if len(ln.get_xdata()) > 2}
        assert styles == {"-", "--"}
    titles = [ax.title for ax in visible] + [fig._suptitle, fig.legends[0]]
    assert not overlaps(fig, titles) and not inside_figure(fig, titles)
    plt.close(fig)
    fig, axes = plot_eigenvalue_overview(res, runs=range(5), n_speeds=11)
    assert sum(a.get_visible() for a in axes.flat) == 5
    plt.close(fig)


def test_every_study_figure_names_its_campaign(campaigns, tmp_path):
    import matplotlib.image

    drawn = []
    paths = save_study_figures(campaigns["wheel"], tmp_path, progress=drawn.append)
    assert drawn == ["wheel_correlation.png", "wheel_effects_range.png",
                     "wheel_effects_area.png", "wheel_speeds.png", "wheel_eigenvalues.png"]
    assert sorted(p.name for p in paths.values()) == sorted(drawn)
    assert all(matplotlib.image.imread(p).shape[0] > 300 for p in paths.values())


# -- command line ------------------------------------------------------------------------


def test_cli_study_file_with_plots_and_json(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["study", "--study", str(STUDIES / "example_three_level.toml"),
                 "--out", str(out), "--plot", "--json", "--quiet"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    s = data["example_three_level"]
    assert s["runs"] == 18 and s["ranking"][0]["factor"] in ("xB", "c")
    for kind in ("csv", "hdf5", "correlation", "effects", "ranking", "figure_correlation",
                 "figure_effects_range", "figure_effects_area", "figure_speeds",
                 "figure_eigenvalues"):
        assert Path(s["files"][kind]).is_file()
    assert not list(out.glob(".*tmp*"))  # atomic writes left no temporaries


def test_cli_campaign_prints_the_ranking(capsys):
    assert main(["study", "--campaign", "rigid", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "study rigid: 256 runs" in text
    lines = [ln.split() for ln in text.splitlines() if ln.strip()[:2] in ("1 ", "2 ", "3 ")]
    assert [ln[1] for ln in lines[:3]] == ["xB", "c", "rF"]  # one name per factor
    assert "least influential: lam" in text


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["study", "--plot"], "--plot needs --out"),
        (["study", "--study", "nothere.toml"], "no such file"),
        (["study", "--workers", "0"], "--workers"),
    ],
)
def test_cli_errors_exit_2_with_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


def test_cli_rejects_campaign_and_study_together(capsys):
    assert main(["study", "--campaign", "rigid", "--study", "x.toml"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def test_study_figures_drawn_by_workers_equal_those_drawn_in_turn(campaigns, tmp_path):
    from bikemodel.study_plots import save_study_figures

    res = campaigns["wheel"]
    par = save_study_figures(res, tmp_path / "par", parallel=True)
    seq = save_study_figures(res, tmp_path / "seq", parallel=False)
    assert list(par) == list(seq) and len(par) == 5
    for kind in par:
        assert par[kind].read_bytes() == seq[kind].read_bytes(), kind
    assert sorted(p.name for p in (tmp_path / "par").iterdir()) == sorted(
        p.name for p in seq.values())
