"""Outcome maps and kernel tables (pyhybrid.analysis.outcomes, rule ``outcomes``) on two
hand-made population files whose events per size and speed bin are counted by hand below."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy.stats import binomtest

from pyhybrid.analysis import outcomes as oc
from pyhybrid.config import ConfigError
from pyhybrid.io import (
    EVENT_COLUMNS,
    FORMAT,
    FORMAT_VERSION,
    atomic_h5,
    write_events,
    write_snapshots,
)
from pyhybrid.outcomes import CODES, classify_events
from pyhybrid.params import YEAR_TAU
from pyhybrid.workflow import check_config

ROOT = Path(__file__).resolve().parent.parent
SIZE_BINS = [1, 2, 4, 8, 32]  # [particles]
SPEED_BINS = [0.0, 1.0, 2.0, 3.0]  # [d/tau]
NAN = math.nan


def products(a: int, b: int, name: str) -> tuple[list[int], int]:
    """Outcome sizes and touched flag that make an event of class ``name``."""
    m1, m2 = max(a, b), min(a, b)
    return {
        "sticking": ([a + b], 1),
        "bouncing": ([a, b], 1),
        "miss": ([a, b], 0),
        "unknown": ([a, b], -1),
        "mass_transfer": ([m1 + 1, m2 - 1], 1),
        "erosion": ([m1, m2 - 1, 1], 1),
        "fragmentation": ([1] * (a + b), 1),
    }[name]


#: (size_i, size_j, v [d/tau], class) of every event of the two populations of q = 1.0
EVENTS = [
    [(2, 2, 0.5, "sticking")] * 3 + [(2, 2, 0.5, "miss")] + [(2, 3, 1.5, "bouncing")] * 2
    + [(16, 4, 1.5, "erosion"), (4, 1, NAN, "fragmentation")],
    [(2, 2, 0.7, "sticking")] * 2 + [(2, 2, 0.9, "unknown"), (4, 16, 2.5, "mass_transfer"),
                                     (40, 2, 1.2, "sticking"), (2, 2, 3.5, "miss")],
]  # fmt: skip
#: size map by hand: (m1_lo, m2_lo) -> class counts (every other cell is empty); (40, 2) is
#: beyond the last edge
SIZE_COUNTS = {
    (2.0, 2.0): {"sticking": 5, "miss": 2, "bouncing": 2, "unknown": 1},
    (8.0, 4.0): {"erosion": 1, "mass_transfer": 1},
    (4.0, 1.0): {"fragmentation": 1},
}
#: speed map by hand: v_lo -> class counts; NaN v (fragmentation) and v = 3.5 are left out
SPEED_COUNTS = {
    0.0: {"sticking": 5, "miss": 1, "unknown": 1},
    1.0: {"bouncing": 2, "erosion": 1, "sticking": 1},
    2.0: {"mass_transfer": 1},
}


def write_population(path: Path, q: float, index: int, events: list) -> None:
    """A minimal population file of format version 2 (what read_population reads)."""
    n = len(events)
    cols = {name: np.zeros(n, dtype=dt) for name, (dt, _, _) in EVENT_COLUMNS.items()}
    cols["time_yr"] = np.linspace(0.1, 1.0, n)
    cols["time_tau"] = cols["time_yr"] * YEAR_TAU
    cols["j"] = np.ones(n, np.int64)
    cols["size_i"] = np.array([e[0] for e in events], np.int64)
    cols["size_j"] = np.array([e[1] for e in events], np.int64)
    cols["v"] = np.array([e[2] for e in events], np.float64)
    made = [products(e[0], e[1], e[3]) for e in events]
    sizes = [np.array(p, np.int64) for p, _ in made]
    cols["n_outcome"] = np.array([len(p) for p, _ in made], np.int64)
    cols["touched"] = np.array([t for _, t in made], np.int8)
    offsets = np.concatenate([[0], np.cumsum(cols["n_outcome"])])
    cols["outcome_class"] = classify_events(cols["size_i"], cols["size_j"], np.concatenate(sizes),
                                            offsets, cols["touched"], cols["status"])  # fmt: skip
    assert cols["outcome_class"].tolist() == [CODES[e[3]] for e in events]  # as intended
    with atomic_h5(path) as f:
        f.attrs.update({"format": FORMAT, "format_version": FORMAT_VERSION, "kind": "population",
                        "seed": 1, "charge": q, "population": index, "time_yr": 1.0,
                        "time_tau": YEAR_TAU, "n_events": n})  # fmt: skip
        f.create_dataset("initial_sizes", data=np.full(4, 2, np.int64))
        write_events(f.create_group("events"), cols, sizes)
        write_snapshots(f.create_group("snapshots"), [], [])


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> list[Path]:
    root = tmp_path_factory.mktemp("outcomes")
    paths = [root / f"pop~{i}.h5" for i in range(len(EVENTS))]
    for i, (p, ev) in enumerate(zip(paths, EVENTS, strict=True)):
        write_population(p, 1.0, i, ev)
    return paths


@pytest.fixture(scope="module")
def maps(files) -> oc.OutcomeMaps:
    return oc.outcome_maps(files, SIZE_BINS, SPEED_BINS)


def counts_of(row: pd.Series) -> dict[str, int]:
    return {c: int(row[f"n_{c}"]) for c in oc.CLASS_ORDER if row[f"n_{c}"]}


# --------------------------------------------------------------------------------------------
# counts and probabilities
# --------------------------------------------------------------------------------------------


def test_totals(maps):
    assert (maps.label, maps.charge, maps.n_populations) == ("1.0", 1.0, 2)
    assert maps.n_events == 14
    assert maps.n_no_speed == 1  # the constant-kernel event
    assert maps.n_outside_sizes == 1  # M_1 = 40 >= 32
    assert maps.n_outside_speed == 1  # v = 3.5 >= 3
    assert int(maps.sizes["n_events"].sum()) == 13
    assert int(maps.speed["n_events"].sum()) == 12


def test_size_map_by_hand(maps):
    d = maps.sizes
    nb = len(SIZE_BINS) - 1
    assert len(d) == nb * (nb + 1) // 2  # every cell with bin(M_1) >= bin(M_2)
    assert (d["m1_lo_particles"] >= d["m2_lo_particles"]).all()
    assert (d["m1_hi_particles"] > d["m1_lo_particles"]).all()
    for row in d.itertuples(index=False):
        want = SIZE_COUNTS.get((row.m1_lo_particles, row.m2_lo_particles), {})
        assert counts_of(pd.Series(row._asdict())) == want
        assert row.n_events == sum(want.values())
    cell = d[(d["m1_lo_particles"] == 2) & (d["m2_lo_particles"] == 2)].iloc[0]
    assert (cell["m1_hi_particles"], cell["m2_hi_particles"]) == (4.0, 4.0)
    assert cell["p_sticking"] == pytest.approx(0.5)
    assert cell["p_miss"] == pytest.approx(0.2) and cell["p_unknown"] == pytest.approx(0.1)
    assert cell["m1_mean_particles"] == pytest.approx(22 / 10)
    assert cell["m2_mean_particles"] == pytest.approx(2.0)
    assert cell["v_mean_d_per_tau"] == pytest.approx((4 * 0.5 + 2 * 1.5 + 2 * 0.7 + 0.9 + 3.5) / 10)
    frag = d[(d["m1_lo_particles"] == 4) & (d["m2_lo_particles"] == 1)].iloc[0]
    assert frag["p_fragmentation"] == 1.0 and math.isnan(frag["v_mean_d_per_tau"])  # NaN v


def test_speed_map_by_hand_leaves_out_nan_speeds(maps):
    d = maps.speed
    assert d["v_lo_d_per_tau"].tolist() == SPEED_BINS[:-1]
    assert d["v_hi_d_per_tau"].tolist() == SPEED_BINS[1:]
    for row in d.itertuples(index=False):
        assert counts_of(pd.Series(row._asdict())) == SPEED_COUNTS[row.v_lo_d_per_tau]
    assert int(d["n_fragmentation"].sum()) == 0  # its only event has no speed
    slow = d.iloc[0]
    assert slow["v_mean_d_per_tau"] == pytest.approx((4 * 0.5 + 2 * 0.7 + 0.9) / 7)
    assert slow["p_sticking"] == pytest.approx(5 / 7)


def test_probabilities_add_up_to_one_and_empty_bins_are_nan(maps):
    for table in (maps.sizes, maps.speed):
        p = table[[f"p_{c}" for c in oc.CLASS_ORDER]]
        n = table[[f"n_{c}" for c in oc.CLASS_ORDER]].sum(axis=1)
        assert (n == table["n_events"]).all()
        full = table["n_events"] > 0
        assert np.allclose(p[full].sum(axis=1), 1.0)
        assert p[~full].isna().all().all()
        assert table.loc[~full, [f"p_{c}_lo" for c in oc.CLASS_ORDER]].isna().all().all()
    assert (~(maps.sizes["n_events"] > 0)).sum() > 0  # the test has empty cells


def test_wilson_intervals_match_scipy(maps):
    checked = 0
    for table in (maps.sizes, maps.speed):
        for _, row in table[table["n_events"] > 0].iterrows():
            n = int(row["n_events"])
            for c in oc.CLASS_ORDER:
                ci = binomtest(int(row[f"n_{c}"]), n).proportion_ci(
                    confidence_level=oc.WILSON_CONFIDENCE, method="wilson")  # fmt: skip
                assert row[f"p_{c}_lo"] == pytest.approx(ci.low, abs=1e-12)
                assert row[f"p_{c}_hi"] == pytest.approx(ci.high, abs=1e-12)
                assert row[f"p_{c}_lo"] <= row[f"p_{c}"] <= row[f"p_{c}_hi"]
                checked += 1
    assert checked == 7 * 6


def test_wilson_interval_by_hand():
    assert oc.WILSON_CONFIDENCE == pytest.approx(0.6827, abs=1e-4)
    lo, hi = oc.wilson_interval([0, 1, 5, 0], [1, 1, 10, 0])
    # k = 0, n = 1, z = 1: centre 0.5/2, half 1/2 sqrt(1/4) -> [0, 0.5]
    assert lo[:3] == pytest.approx([0.0, 0.5, 0.5 - math.sqrt(2.5 + 0.25) / 11])
    assert hi[:3] == pytest.approx([0.5, 1.0, 0.5 + math.sqrt(2.5 + 0.25) / 11])
    assert math.isnan(lo[3]) and math.isnan(hi[3])
    with pytest.raises(ValueError, match="k <= n"):
        oc.wilson_interval([3], [2])
    with pytest.raises(ValueError, match="-1"):
        oc.wilson_interval([1], [2], z=-1.0)


def test_pooling_adds_the_populations(files, maps):
    one = [oc.outcome_maps([f], SIZE_BINS, SPEED_BINS) for f in files]
    for attr in ("sizes", "speed"):
        cols = ["n_events"] + [f"n_{c}" for c in oc.CLASS_ORDER]
        total = getattr(maps, attr)[cols].to_numpy()
        assert (total == sum(getattr(m, attr)[cols].to_numpy() for m in one)).all()
    assert [m.n_events for m in one] == [8, 6] and [m.n_no_speed for m in one] == [1, 0]


def test_charges_are_kept_apart(files, tmp_path):
    other = tmp_path / "pop~0.h5"
    write_population(other, 1.1, 0, EVENTS[0])
    with pytest.raises(ValueError, match="1.1"):
        oc.pool_events([files[0], other])
    groups = oc.group_by_charge([other, *files])
    assert list(groups) == ["1.0", "1.1"] and [len(g) for g in groups.values()] == [2, 1]


@pytest.mark.parametrize("edges,positive,match", [
    ([1, 4, 2], True, "2.0 follows 4.0"),
    ([1, 1, 2], True, "1.0 follows 1.0"),
    ([0, 1, 2], True, "above 0.*0.0"),
    ([-0.5, 1.0], False, "-0.5"),
    ([1.0], False, "at least two"),
    ([0.0, math.inf], False, "finite.*inf"),
    (["a", "b"], False, "numbers.*'a'"),
])  # fmt: skip
def test_bad_bin_edges_are_named(edges, positive, match):
    with pytest.raises(ValueError, match=match):
        oc.check_bin_edges(edges, "bins", positive=positive)


def test_bad_bin_edges_of_outcome_maps(files):
    with pytest.raises(ValueError, match="size_bins.*0.0"):
        oc.outcome_maps(files, [0, 2, 4], SPEED_BINS)
    with pytest.raises(ValueError, match=r"speed_bins_d_per_tau.*1\.0 follows 2\.0"):
        oc.outcome_maps(files, SIZE_BINS, [0, 2, 1])


# --------------------------------------------------------------------------------------------
# kernel tables, figure, configuration
# --------------------------------------------------------------------------------------------


def test_kernel_csv_columns(files, maps, tmp_path):
    other = oc.outcome_maps([files[1]], SIZE_BINS, SPEED_BINS)
    other.charge, other.label = 0.9, "0.9"
    sizes, speed = tmp_path / "k" / "kernel_sizes.csv", tmp_path / "k" / "kernel_speed.csv"
    oc.write_kernels([maps, other], sizes, speed)
    per_bin = ["n_events", "m1_mean_particles", "m2_mean_particles", "v_mean_d_per_tau"]
    for c in ("miss", "sticking", "bouncing", "mass_transfer", "erosion", "fragmentation",
              "unknown"):
        per_bin += [f"n_{c}", f"p_{c}", f"p_{c}_lo", f"p_{c}_hi"]
    k = pd.read_csv(sizes)
    assert list(k.columns) == ["q", "m1_lo_particles", "m1_hi_particles", "m2_lo_particles",
                               "m2_hi_particles", *per_bin]  # fmt: skip
    assert k["q"].tolist() == [0.9] * 10 + [1.0] * 10  # increasing charge
    v = pd.read_csv(speed)
    assert list(v.columns) == ["q", "v_lo_d_per_tau", "v_hi_d_per_tau", *per_bin]
    mine = k[k["q"] == 1.0].reset_index(drop=True)
    pd.testing.assert_frame_equal(mine.drop(columns="q"), maps.sizes, check_dtype=False)
    # every column is documented in the module docstring and the README
    readme = (ROOT / "README.md").read_text()
    classes = "|".join(oc.CLASS_ORDER)
    for col in {*k.columns, *v.columns}:
        generic = re.sub(rf"^(n|p)_({classes})", r"\1_<c>", col)
        assert f"``{generic}``" in oc.__doc__, col
        assert f"`{generic}`" in readme, col


def test_figure_is_written(maps, files, tmp_path):
    png, pdf = tmp_path / "fig" / "outcomes.png", tmp_path / "fig" / "outcomes.pdf"
    oc.write_outcomes([maps], tmp_path / "s.csv", None, [png, pdf], min_events=3, dpi=60)
    assert png.stat().st_size > 1000 and pdf.stat().st_size > 1000
    assert not (tmp_path / "kernel_speed.csv").exists()
    # a charge without speeds (constant kernel) and without events in the size bins plots
    q, ev = oc.pool_events(files)
    ev["v"] = np.nan
    empty = oc.maps_from_events(ev, 1.1, [64, 128], SPEED_BINS)
    assert (empty.n_no_speed, empty.n_outside_sizes, empty.n_events) == (14, 14, 14)
    assert int(empty.speed["n_events"].sum()) == 0 and int(empty.sizes["n_events"].sum()) == 0
    from pyhybrid.plots import outcome_maps as figure

    figure([maps, empty], [tmp_path / "two.png"], dpi=60)
    assert (tmp_path / "two.png").stat().st_size > 1000


def test_config_defaults_and_checks():
    schema = yaml.safe_load((ROOT / "config" / "schema" / "config.schema.yaml").read_text())
    props = schema["properties"]["analysis"]["properties"]["outcomes"]["properties"]
    assert props["size_bins"]["default"] == list(oc.DEFAULT_SIZE_BINS)
    assert props["speed_bins_d_per_tau"]["default"] == pytest.approx(
        oc.DEFAULT_SPEED_BINS_D_PER_TAU)  # fmt: skip
    assert props["min_events"]["default"] == oc.MIN_EVENTS
    for name in ("config.yaml", "test.yaml", "paper.yaml"):
        cfg = yaml.safe_load((ROOT / "config" / name).read_text())
        out = cfg["analysis"]["outcomes"]
        assert out["size_bins"] == list(oc.DEFAULT_SIZE_BINS), name
        assert out["speed_bins_d_per_tau"] == pytest.approx(oc.DEFAULT_SPEED_BINS_D_PER_TAU)
        check_config(cfg)
        out["speed_bins_d_per_tau"] = [0.0, 2.0, 1.0]
        with pytest.raises(ConfigError, match=r"analysis\.outcomes\.speed_bins_d_per_tau"):
            check_config(cfg)
