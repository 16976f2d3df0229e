"""Analysis functions on synthetic data with known answers (physics.md section 9), the
workflow helpers, the configuration files and the figure functions."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import jsonschema
import numpy as np
import pandas as pd
import pytest
import yaml

import pyhybrid as ph
from pyhybrid import analysis as an
from pyhybrid import plots
from pyhybrid.config import ConfigError, KMCConfig, parse_config
from pyhybrid.kinetics import GasParams
from pyhybrid.workflow import charge_label, charge_labels, check_config, job_config

ROOT = Path(__file__).resolve().parent.parent
SCHEMA = yaml.safe_load((ROOT / "config" / "schema" / "config.schema.yaml").read_text())


# --------------------------------------------------------------------------------------------
# synthetic data
# --------------------------------------------------------------------------------------------


def synthetic_populations(rng: np.random.Generator, p: int, m_inf: float, t_star: float,
                          t: np.ndarray, n: int = 1000,
                          ) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """N and N_A of p populations whose <M> follows the convergence model, each with its own
    fluctuations (a persistent offset and noise in time)."""
    m = an.convergence_model(t, m_inf, t_star)
    offset = rng.normal(0, 0.05, (p, 1))
    noise = rng.normal(0, 0.03, (p, t.size))
    na = np.rint(n / (m[None, :] * np.exp(offset * (1 - np.exp(-t / t_star)) + noise)))
    na[:, 0] = n // 2  # all dimers at t = 0
    return np.full((p, t.size), n, np.int64), na.astype(np.int64)


def sample_sizes(rng: np.random.Generator, n: int, slope: float = -1.5, m_c: int = 20,
                 m_star: float = 30.0) -> np.ndarray:  # fmt: skip
    """Sizes from a power law M^slope below m_c continued by exp(-(M - m_c)/M*) above."""
    m = np.arange(1, m_c + 40 * int(m_star))
    w = np.where(m < m_c, m.astype(float) ** slope,
                 float(m_c) ** slope * np.exp(-(m - m_c) / m_star))  # fmt: skip
    return rng.choice(m, size=n, p=w / w.sum())


def split_counts(sizes: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Sizes as p equal 'populations': occurring sizes and the (p, S) count matrix."""
    occ = np.unique(sizes)
    mat = np.zeros((p, occ.size), np.int64)
    for k, part in enumerate(np.array_split(sizes, p)):
        s, c = np.unique(part, return_counts=True)
        mat[k, np.searchsorted(occ, s)] = c
    return occ, mat


# --------------------------------------------------------------------------------------------
# <M>(t) and its convergence fit
# --------------------------------------------------------------------------------------------


def test_pooled_mean_is_ratio_of_sums():
    n = np.array([[100, 200], [400, 400]])
    na = np.array([[50, 20], [100, 100]])
    assert np.allclose(an.pooled_mean_size(n, na), [500 / 150, 600 / 120])


def test_convergence_fit_exact_model():
    t = np.linspace(0, 98, 200)
    m = an.convergence_model(t, 10.5, 37.0)
    m_inf, t_star, cov = an.fit_convergence(t, m)
    assert m_inf == pytest.approx(10.5, rel=1e-6) and t_star == pytest.approx(37.0, rel=1e-6)
    assert cov.shape == (2, 2)
    assert an.convergence_model(0.0, 10.5, 37.0) == pytest.approx(an.M0)


@pytest.mark.parametrize("m_inf,t_star", [(8.0, 100.0), (10.5, 37.0), (14.7, 25.0)])
def test_bootstrap_convergence_recovers_known_values(m_inf, t_star):
    rng = np.random.default_rng(7)
    t = np.linspace(0, 98, 99)
    n, na = synthetic_populations(rng, 30, m_inf, t_star, t)
    fit = an.bootstrap_convergence(t, n, na, charge=1.0, n_boot=200, seed=3)
    assert fit.n_populations == 30 and fit.n_boot + fit.n_boot_failed == 200
    assert fit.m_inf_err > 0 and fit.t_star_yr_err > 0
    assert abs(fit.m_inf - m_inf) < 4 * fit.m_inf_err
    assert abs(fit.t_star_yr - t_star) < 4 * fit.t_star_yr_err
    assert fit.extrapolated == (fit.t_star_yr > 98)


def test_bootstrap_errors_match_the_spread_of_independent_ensembles():
    """The bootstrap error of one ensemble estimates the scatter of the fit between
    independent ensembles, and shrinks like 1/sqrt(populations)."""
    t = np.linspace(0, 60, 61)
    rng = np.random.default_rng(11)
    est, errs = [], []
    for _ in range(16):
        n, na = synthetic_populations(rng, 16, 10.5, 37.0, t)
        f = an.bootstrap_convergence(t, n, na, charge=1.0, n_boot=100, seed=int(rng.integers(99)))
        est.append(f.m_inf)
        errs.append(f.m_inf_err)
    ratio = np.std(est, ddof=1) / np.median(errs)
    assert 0.5 < ratio < 2.0, ratio
    n, na = synthetic_populations(np.random.default_rng(5), 64, 10.5, 37.0, t)
    big = an.bootstrap_convergence(t, n, na, charge=1.0, n_boot=100, seed=1)
    assert 1.2 < np.median(errs) / big.m_inf_err < 4.0  # expected 2


def test_bootstrap_is_seeded_and_needs_two_populations():
    t = np.linspace(0, 30, 31)
    n, na = synthetic_populations(np.random.default_rng(1), 5, 10.0, 20.0, t)
    a = an.bootstrap_convergence(t, n, na, charge=1.1, n_boot=50, seed=4)
    b = an.bootstrap_convergence(t, n, na, charge=1.1, n_boot=50, seed=4)
    c = an.bootstrap_convergence(t, n, na, charge=1.1, n_boot=50, seed=5)
    assert a == b and a.m_inf_err != c.m_inf_err
    one = an.bootstrap_convergence(t, n[:1], na[:1], charge=1.1, n_boot=50)
    assert math.isnan(one.m_inf_err) and one.n_boot == 0 and math.isfinite(one.m_inf)


def test_fit_window():
    t = np.linspace(0, 50, 51)
    m = an.convergence_model(t, 12.0, 10.0)
    m[:10] = 100.0  # garbage outside the window
    n = np.full((2, t.size), 1200)
    na = np.rint(n / m).astype(np.int64)
    fit = an.bootstrap_convergence(t, n, na, charge=1.0, n_boot=10, t_min_yr=10.0)
    assert fit.t_min_yr == 10.0 and fit.n_points == 41
    assert fit.m_inf == pytest.approx(12.0, rel=2e-3)


# --------------------------------------------------------------------------------------------
# size distribution and its fits
# --------------------------------------------------------------------------------------------


def test_difference_quotients_contiguous_sizes_are_frequencies():
    d = an.size_distribution([1, 1, 2, 3, 3, 3])
    assert d.size.tolist() == [1, 2, 3] and d.count.tolist() == [2, 1, 3]
    assert np.allclose(d.p, [2 / 6, 1 / 6, 3 / 6]) and np.allclose(d.x, [1, 2, 3])
    assert d.mean_size == pytest.approx(13 / 6)


def test_difference_quotients_use_only_occurring_sizes():
    d = an.size_distribution([2, 5, 5, 9], counts=None)
    # F = 1/4, 3/4, 1 at M = 2, 5, 9; quotients over (first: width 1), 5-2, 9-5
    assert d.width.tolist() == [1, 3, 4]
    assert np.allclose(d.p, [0.25, 0.5 / 3, 0.25 / 4])
    assert np.allclose(d.x, [2, 4, 7.5])  # centres of {2}, {3,4,5}, {6..9}
    assert np.sum(d.p * d.width) == pytest.approx(1.0)
    same = an.size_distribution([9, 2, 5], counts=[1, 1, 2])
    assert np.allclose(same.p, d.p)
    with pytest.raises(ValueError):
        an.size_distribution([0, 1])
    with pytest.raises(ValueError):
        an.size_distribution([1, 1], counts=[1, 2])


def test_asd_fits_recover_power_law_and_exponential_tail():
    rng = np.random.default_rng(2025)
    sizes = sample_sizes(rng, 100_000, slope=-1.5, m_c=20, m_star=30.0)
    occ, mat = split_counts(sizes, 20)
    mean = sizes.mean()
    for method in ("mle", "lsq"):
        fit = an.bootstrap_asd(occ, mat, charge=1.0, t_yr=98.0, head_min=1,
                               head_max_mean_factor=12 / mean, tail_min_mean_factor=20 / mean,
                               tail_method=method, n_boot=200, seed=1)  # fmt: skip
        assert fit.head_slope_err > 0 and fit.m_star_err > 0
        assert abs(fit.head_slope + 1.5) < 4 * fit.head_slope_err, (method, fit)
        assert abs(fit.m_star - 30.0) < 4 * fit.m_star_err, (method, fit)
        assert fit.m_star_err < 0.1 * 30.0
    # the tail amplitude reproduces the tail's probabilities
    d = an.size_distribution(sizes)
    tail = an.fit_exponential_tail(d, 20)
    k = (d.size >= 40) & (d.size <= 60)
    model = tail.amplitude * np.exp(-d.size[k] / tail.m_star)
    assert np.mean(d.p[k]) == pytest.approx(np.mean(model), rel=0.1)


def test_asd_bootstrap_errors_match_independent_samples():
    rng = np.random.default_rng(3)
    est, errs = [], []
    for _ in range(12):
        sizes = sample_sizes(rng, 5_000, m_c=20, m_star=30.0)
        occ, mat = split_counts(sizes, 10)
        m = sizes.mean()
        f = an.bootstrap_asd(occ, mat, charge=1.0, t_yr=1.0, head_max_mean_factor=12 / m,
                             tail_min_mean_factor=20 / m, n_boot=100, seed=2)  # fmt: skip
        est.append(f.m_star)
        errs.append(f.m_star_err)
    ratio = np.std(est, ddof=1) / np.median(errs)
    assert 0.5 < ratio < 2.0, ratio


def test_tail_fit_needs_enough_agglomerates():
    d = an.size_distribution([1, 2, 3, 50])
    assert math.isnan(an.fit_exponential_tail(d, 10, min_count=5).m_star)
    with pytest.raises(ValueError, match="method"):
        an.fit_exponential_tail(an.size_distribution(np.arange(1, 100)), 10, method="x")


def test_rescale_collapses_distributions_differing_only_in_m_star():
    rng = np.random.default_rng(9)
    curves = []
    for m_star in (30.0, 60.0):
        d = an.size_distribution(rng.geometric(1 - np.exp(-1 / m_star), 200_000))
        tail = an.fit_exponential_tail(d, 1)
        assert tail.m_star == pytest.approx(m_star, rel=0.02)
        x, y = an.rescale(d, tail.m_star)
        sel = (x > 0.5) & (x < 2)
        slope = np.polyfit(x[sel], np.log(y[sel]), 1)[0]
        assert slope == pytest.approx(-1.0, abs=0.1)  # tails of slope -1 (paper, Fig. 6)
        curves.append(np.interp([0.5, 1.0, 1.5], x, y))
    assert np.allclose(curves[0], curves[1], rtol=0.1)
    with pytest.raises(ValueError):
        an.rescale(an.size_distribution([1, 2]), math.nan)


# --------------------------------------------------------------------------------------------
# combining population files
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def merge_populations(tmp_path_factory):
    """Three small populations with perfect sticking (no DEM: fast)."""
    d = tmp_path_factory.mktemp("pops")
    cfg = KMCConfig(charges=(1.0,), populations=3, n_dimers=30, t_end_yr=5.0, output_times_yr=5,
                    backend="merge", checkpoint_every_collisions=0,
                    checkpoint_every_seconds=0)  # fmt: skip
    paths = []
    for i in range(3):
        paths.append(d / f"pop~{i}.h5")
        ph.evolve(cfg, 1.0, i, paths[-1])
    return paths


def test_combine_pools_states_at_common_times(merge_populations, tmp_path):
    recs = [ph.read_population(p) for p in merge_populations]
    c = an.combine(recs, [1.0, 2.5], n_times=10)
    assert c.populations.tolist() == [0, 1, 2]
    assert np.allclose(c.output_times_yr, [1.0, 2.5, 5.0])  # the end time is added
    for k, t in enumerate(c.output_times_yr):
        pooled = np.concatenate([r.sizes_at(t) for r in recs])
        sizes, counts = c.pooled_sizes(k)
        assert np.array_equal(np.repeat(sizes, counts), np.sort(pooled))
    for j, t in enumerate(c.times_yr):
        s = [r.sizes_at(t) for r in recs]
        assert c.mean_size[j] == pytest.approx(sum(x.sum() for x in s) / sum(x.size for x in s))
    assert c.mean_size[0] == pytest.approx(2.0)
    assert c.summary["n_collisions"].tolist() == [int(r.attrs["n_collisions"]) for r in recs]
    assert len(c.collisions) == sum(len(r.events) for r in recs)
    path = tmp_path / "combined.h5"
    an.write_combined(path, c)
    back = an.read_combined(path)
    assert np.array_equal(back.n_agglomerates, c.n_agglomerates)
    pd.testing.assert_frame_equal(back.size_counts, c.size_counts, check_dtype=False)
    pd.testing.assert_frame_equal(back.collisions, c.collisions, check_dtype=False)
    table = an.asd_table(back)
    assert sorted(table["time_yr"].unique()) == [1.0, 2.5, 5.0]
    for _t, d in an.asds_from_table(table):
        assert np.sum(d.p * d.width) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="output times"):
        an.combine(recs, [6.0])


# --------------------------------------------------------------------------------------------
# Table 2 and figures
# --------------------------------------------------------------------------------------------


def test_format_pm():
    assert an.format_pm(10.4567, 0.123) == "10.46 ± 0.12"
    assert an.format_pm(37.2, 4.6) == "37.2 ± 4.6"
    assert an.format_pm(123.0, 25.0) == "123 ± 25"
    assert an.format_pm(math.nan, 1.0) == "n/a"
    assert an.format_pm(3.14159, math.nan) == "3.14"


def test_table2_beside_the_paper():
    conv = pd.DataFrame([{"charge": q, "m_inf": 8 + q, "m_inf_err": 0.5, "t_star_yr": 30.0,
                          "t_star_yr_err": 3.0, "extrapolated": q < 1, "at_bound": False,
                          "n_populations": 4}
                         for q in (0.9, 1.0, 1.1, 1.25)])  # fmt: skip
    asd = pd.DataFrame([{"charge": q, "m_star": 60.0, "m_star_err": 5.0, "head_slope": -1.5,
                         "head_slope_err": 0.05, "mean_size": 9.0, "t_yr": 20.0,
                         "n_populations": 4} for q in (0.9, 1.0, 1.1, 1.25)])  # fmt: skip
    df = an.table2(conv, asd, {"n_dimers": 50})
    assert df["q"].tolist() == [0.9, 1.0, 1.1, 1.25]
    assert df["paper_t_star_yr"].tolist()[:3] == [100.0, 37.0, 25.0]
    assert math.isnan(df["paper_m_star"].iloc[3]) and (df["n_dimers"] == 50).all()
    md = an.table2_markdown(df, an.table2_note({"n_dimers": 50}))
    assert "| 1.0 | 9.00 ± 0.50 | 10.5 |" in md and "| 1.25 |" in md
    assert "t* > fitted span" in md and "n_dimers = 50" in md


def test_figures_are_written(merge_populations, tmp_path):
    c = an.combine_files(merge_populations, [2.5, 5.0], n_times=20)
    tau, dv = an.velocity_grid(10.0, 1e6, 20)
    assert dv.shape == (20, 20) and np.all(dv > 0)
    out = []
    plots.fig1_velocity_map(tau, dv, "oc07_intermediate", [tmp_path / "f1.png"],
                            an.reference_stopping_times())  # fmt: skip
    plots.fig2_steps({"1.0": c.collisions.assign(steps=10)}, [tmp_path / "f2.png"])
    plots.fig3_collisions({"1.0": c.summary}, [tmp_path / "f3.png"])
    fit = an.bootstrap_convergence(c.times_yr, c.n_particles, c.n_agglomerates, charge=1.0,
                                   n_boot=10)  # fmt: skip
    plots.fig4_convergence({"1.0": (c.times_yr, c.mean_size)}, {"1.0": fit.to_row()},
                           [tmp_path / "f4.png", tmp_path / "f4.pdf"])  # fmt: skip
    asds = an.asds_from_table(an.asd_table(c))
    plots.fig5_asd_evolution({"1.0": asds, "1.1": asds}, [tmp_path / "f5.png"],
                             {"1.0": (c.times_yr, c.mean_size)})  # fmt: skip
    sizes, counts = c.count_matrix(len(c.output_times_yr) - 1)
    afit = an.bootstrap_asd(sizes, counts, charge=1.0, t_yr=5.0, tail_min_mean_factor=1.0,
                            min_tail_count=3, n_boot=10).to_row()  # fmt: skip
    plots.fig6_rescaled_asd({"1.0": asds[-1][1]}, {"1.0": afit}, [tmp_path / "f6.png"], 5.0)
    out = sorted(p.name for p in tmp_path.iterdir())
    assert out == ["f1.png", "f2.png", "f3.png", "f4.pdf", "f4.png", "f5.png", "f6.png"]
    assert all((tmp_path / n).stat().st_size > 5000 for n in out)


# --------------------------------------------------------------------------------------------
# workflow helpers and configuration files
# --------------------------------------------------------------------------------------------


def test_charge_labels():
    assert [charge_label(q) for q in (0.9, 1.0, 1.1, 1, 0.95, 2.125, 0.0004)] == [
        "0.9", "1.0", "1.1", "1.0", "0.95", "2.125", "0.0"]  # fmt: skip
    assert charge_labels([0.9, 1.0]) == {"0.9": 0.9, "1.0": 1.0}
    with pytest.raises(ValueError):
        charge_label(-1.0)


def test_job_config_keeps_only_the_jobs_charge_and_index():
    kmc = parse_config({"charges": [0.9, 1.0], "populations": 8, "n_dimers": 40})
    job = job_config(kmc, 1.0, 5)
    assert job["charges"] == [1.0] and job["populations"] == 6 and job["n_dimers"] == 40
    wider = dataclasses.replace(kmc, charges=(0.9, 1.0, 1.1), populations=56)
    assert job_config(wider, 1.0, 5) == job  # adding charges / populations: same job
    assert parse_config(job).check_run(1.0, 5) == 1.0
    with pytest.raises(ConfigError, match="kmc.charges"):
        job_config(kmc, 1.2, 0)


@pytest.mark.parametrize("name", ["config.yaml", "paper.yaml", "test.yaml"])
def test_shipped_configs_are_valid(name):
    data = yaml.safe_load((ROOT / "config" / name).read_text())
    jsonschema.validate(data, SCHEMA)
    kmc = check_config(data)
    assert ph.load_config(ROOT / "config" / name) == kmc  # other sections are ignored
    if name == "paper.yaml":
        assert (kmc.populations, kmc.n_dimers, kmc.t_end_yr) == (56, 500, 98.0)
        assert len(kmc.charges) * kmc.populations == 168


def test_schema_defaults_are_the_package_defaults():
    kmc = SCHEMA["properties"]["kmc"]["properties"]
    defaults = KMCConfig()
    for name, value in defaults.to_dict().items():
        if name in ("gas", "contact"):
            continue
        expected = list(value) if isinstance(value, tuple) else value
        if name == "output_times_yr":
            expected = 20  # the count; the package normalises it to times
        assert kmc[name]["default"] == expected, name
    assert set(kmc) == {f.name for f in dataclasses.fields(KMCConfig)}
    for section, obj in (("gas", GasParams()), ("contact", ph.ContactParams())):
        props = kmc[section]["properties"]
        assert set(props) == {f.name for f in dataclasses.fields(obj)}, section
        for f in dataclasses.fields(obj):
            assert props[f.name]["default"] == getattr(obj, f.name), (section, f.name)
            # booleans and named choices carry no unit
            assert "[" in props[f.name]["description"] or props[f.name]["type"] in (
                "boolean", "string", ["boolean", "null"])
            assert (props[f.name]["type"] == "boolean") == (f.type in ("bool", bool)), f.name


def test_check_config_names_the_key(tmp_path):
    with pytest.raises(ConfigError, match="kmc.n_dimers"):
        check_config({"kmc": {"n_dimers": 1}})
    with pytest.raises(ConfigError, match="analysis.convergence.t_min_yr"):
        check_config({"kmc": {"t_end_yr": 5.0}, "analysis": {"convergence": {"t_min_yr": 6.0}}})
    with pytest.raises(ConfigError, match="tail_min_mean_factor"):
        check_config({"analysis": {"asd": {"head_max_mean_factor": 3.0,
                                           "tail_min_mean_factor": 2.0}}})  # fmt: skip
    with pytest.raises(ConfigError, match="tau_max_s"):
        check_config({"analysis": {"figures": {"velocity_map": {"tau_min_s": 10.0,
                                                                "tau_max_s": 1.0}}}})  # fmt: skip
    # pyhybrid.config validates the kmc section only and ignores the others
    f = tmp_path / "c.yaml"
    f.write_text("results: out\nanalysis: {bootstrap: -1, anything: [1]}\nkmc: {n_dimers: 10}\n")
    assert ph.load_config(f) == parse_config({"n_dimers": 10})
