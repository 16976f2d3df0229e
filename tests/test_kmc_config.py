"""Validation of the ``kmc`` config section (pyhybrid.config): every bad value raises an
error naming its key path; the shipped configs are valid."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import pyhybrid as ph
from pyhybrid.config import ConfigError, KMCConfig, charge_key, load_config, parse_config

ROOT = Path(__file__).resolve().parent.parent


def test_defaults_are_the_paper_run():
    c = KMCConfig()
    assert (c.charges, c.populations, c.n_dimers, c.t_end_yr) == ((0.9, 1.0, 1.1), 56, 500, 98.0)
    assert c.relative_velocity == "oc07_intermediate" and c.backend == "dem"
    assert c.collision_mode == "fast"  # the paper's physics (README "Collision modes")
    assert c.gas == ph.kinetics.GasParams() and c.contact == ph.ContactParams()
    assert len(c.output_times_yr) == 20 and c.output_times_yr[-1] == pytest.approx(98.0)


def test_round_trip_and_frozen():
    c = parse_config({"n_dimers": 10, "gas": {"beta": 50}, "contact": {"dt_max": 5e-4},
                      "output_times_yr": [0, 1.5, 3], "t_end_yr": 3})  # fmt: skip
    assert parse_config(c.to_dict()) == c
    assert parse_config(yaml.safe_load(c.to_yaml())["kmc"]) == c
    assert c.gas.beta == 50.0 and c.contact.dt_max == 5e-4
    assert c.output_times_yr == (0.0, 1.5, 3.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.n_dimers = 3  # type: ignore[misc]


def test_output_time_count():
    c = parse_config({"t_end_yr": 10, "output_times_yr": 4})
    assert c.output_times_yr == (2.5, 5.0, 7.5, 10.0)
    # the last output time is t_end exactly (0.05 * 3 / 3 rounds above 0.05)
    assert parse_config({"t_end_yr": 0.05, "output_times_yr": 3}).output_times_yr[-1] == 0.05


def test_shipped_test_config_is_valid():
    c = load_config(ROOT / "config" / "test.yaml")
    assert c.backend == "dem" and c.n_dimers <= 100 and c.t_end_yr <= 10


BAD = [
    ({"n_dimers": -3}, "kmc.n_dimers", "integer >= 2"),
    ({"n_dimers": 2.5}, "kmc.n_dimers", "integer"),
    ({"n_dimers": True}, "kmc.n_dimers", "integer"),
    ({"seed": -1}, "kmc.seed", ">= 0"),
    ({"seed": "one"}, "kmc.seed", "integer"),
    ({"populations": 0}, "kmc.populations", ">= 1"),
    ({"charges": []}, "kmc.charges", "non-empty"),
    ({"charges": 1.0}, "kmc.charges", "list"),
    ({"charges": [1.0, -0.5]}, "kmc.charges[1]", "> 0"),
    ({"charges": [1.0, float("nan")]}, "kmc.charges[1]", "finite"),
    ({"charges": [1.0, 1.0001]}, "kmc.charges", "distinct"),
    ({"t_end_yr": 0}, "kmc.t_end_yr", "> 0"),
    ({"t_end_yr": "long"}, "kmc.t_end_yr", "number"),
    ({"output_times_yr": 0}, "kmc.output_times_yr", ">= 1"),
    ({"output_times_yr": [2, 1]}, "kmc.output_times_yr", "increasing"),
    ({"output_times_yr": [1, 200]}, "kmc.output_times_yr[1]", "t_end_yr"),
    ({"output_times_yr": [-1]}, "kmc.output_times_yr[0]", ">= 0"),
    ({"relative_velocity": "oc07"}, "kmc.relative_velocity", "oc07_intermediate"),
    ({"backend": "lammps"}, "kmc.backend", "'dem'"),
    ({"kernel": "sum"}, "kmc.kernel", "'constant'"),
    ({"kernel": "constant"}, "kmc.kernel", "merge"),
    ({"constant_kernel": 0, "backend": "merge"}, "kmc.constant_kernel", "> 0"),
    ({"top_up": 1}, "kmc.top_up", "true or false"),
    ({"collision_mode": "turbo"}, "kmc.collision_mode", "paper"),
    ({"checkpoint_every_collisions": -5}, "kmc.checkpoint_every_collisions", ">= 0"),
    ({"checkpoint_every_seconds": float("inf")}, "kmc.checkpoint_every_seconds", "finite"),
    ({"gas": 3}, "kmc.gas", "mapping"),
    ({"gas": {"v_g": -1}}, "kmc.gas.v_g", "positive"),
    ({"gas": {"rho_g": "dense"}}, "kmc.gas.rho_g", "number"),
    ({"contact": {"k_n": 0}}, "kmc.contact.k_n", "positive"),
    ({"contact": {"d_init_factor": 1.0}}, "kmc.contact.d_init_factor", ">= 2"),
    ({"contact": {"classic_sds": "yes"}}, "kmc.contact.classic_sds", "true or false"),
]


@pytest.mark.parametrize(("patch", "key", "what"), BAD, ids=[b[1] for b in BAD])
def test_bad_value_names_key(patch, key, what):
    with pytest.raises(ConfigError) as info:
        parse_config(patch)
    msg = str(info.value)
    assert f"'{key}" in msg and what in msg
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(("patch", "key"), [
    ({"n_dimer": 3}, "kmc.n_dimer"),
    ({"gas": {"vg": 1.0}}, "kmc.gas.vg"),
    ({"contact": {"kn": 1.0}}, "kmc.contact.kn"),
])  # fmt: skip
def test_unknown_key_is_an_error(patch, key):
    with pytest.raises(ConfigError, match=f"unknown config key '{key}'"):
        parse_config(patch)


def test_direct_construction_is_validated():
    with pytest.raises(ConfigError, match="'kmc.n_dimers'"):
        KMCConfig(n_dimers=1)
    c = dataclasses.replace(KMCConfig(), n_dimers=4, output_times_yr=2, t_end_yr=1.0)
    assert c.output_times_yr == (0.5, 1.0)


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("kmc: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(bad)
    bad.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping at the top level"):
        load_config(bad)
    bad.write_text("kmc: 3\n")
    with pytest.raises(ConfigError, match="config key 'kmc' must be a mapping"):
        load_config(bad)
    other = tmp_path / "other.yaml"
    other.write_text("analysis: {bootstrap: 100}\nkmc: {n_dimers: 8}\n")
    assert load_config(other).n_dimers == 8  # other sections belong to the workflow


def test_check_run_names_key():
    c = KMCConfig(populations=3)
    c.check_run(1.0, 2)
    with pytest.raises(ConfigError, match="'kmc.charges'"):
        c.check_run(1.05, 0)
    with pytest.raises(ConfigError, match="'kmc.populations'"):
        c.check_run(1.0, 3)
    assert charge_key(0.9) == 900 and charge_key(1.1) == 1100


def test_cli_reports_bad_config(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("kmc:\n  n_dimers: -3\n")
    cmd = [sys.executable, "-m", "pyhybrid", "evolve", "--config", str(cfg), "--charge", "1.0",
           "--population", "0", "--out", str(tmp_path / "p.h5")]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "config key 'kmc.n_dimers' must be an integer >= 2, got -3" in r.stderr
    assert not (tmp_path / "p.h5").exists()
