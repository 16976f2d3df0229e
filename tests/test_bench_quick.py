"""The --quick sizes of the studies in bench/ run and write their summaries (no timing)."""

from __future__ import annotations

import dataclasses
import json
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

import pyhybrid as ph
from pyhybrid.config import parse_config

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "bench"


def _run(script: str, *args: str) -> None:
    argv = sys.argv
    sys.argv = [script, *args]
    try:
        with pytest.raises(SystemExit) as exc:
            runpy.run_path(str(BENCH / script), run_name="__main__")
        assert exc.value.code == 0
    finally:
        sys.argv = argv


def test_fidelity_study_quick(tmp_path: Path) -> None:
    out = tmp_path / "growth.json"
    _run("fidelity_study.py", "growth", "--quick", "--runs", str(tmp_path / "runs"),
         "--json", str(out))  # fmt: skip
    rec = json.loads(out.read_text())
    assert set(rec["readings"]) == {"baseline", "maxwell"}
    for row in rec["readings"].values():
        assert set(row["charges"]) == {"0.9", "1", "1.1"}
    out = tmp_path / "map.json"
    _run("fidelity_study.py", "map", "--quick", "--json", str(out))
    cells = json.loads(out.read_text())["cells"]
    assert len(cells) == 3 * 2
    assert all(c["merge"] + c["bounce"] + c["other"] + c["miss"] == c["n"] for c in cells)


def test_end_convergence_quick(tmp_path: Path) -> None:
    out = tmp_path / "end.json"
    _run("end_convergence.py", "--quick", "--rules", "settled", "--json", str(out))
    rows = json.loads(out.read_text())["rows"]
    assert [r["set"] for r in rows] == ["dimers q=1 v=1.4", "library q=1"]


def test_compare_ensembles_quick(tmp_path: Path) -> None:
    out = tmp_path / "eq.json"
    _run("compare_ensembles.py", "study", str(tmp_path / "runs"), "--quick", "--json", str(out))
    rec = json.loads(out.read_text())["variants"]["fast_dt2"]
    assert set(rec["charges"]) == {"q~1.0"} and rec["charges"]["q~1.0"]["populations"] == 4
    obs = rec["charges"]["q~1.0"]["observables"]
    assert {"mean_size@1", "n_agglomerates@1", "events@1", "contact_collisions@1", "top_ups",
            "first_top_up_yr", "final_size_distribution", "final_d_f", "final_filling_factor",
            "final_coordination"} <= set(obs)  # fmt: skip
    assert 0 < obs["final_size_distribution"]["perm_p"] <= 1
    tail = obs["final_tail_m_star"]  # NaN when the tiny run has < 10 tail agglomerates
    assert set(tail) == {"m_star_ref", "m_star_var", "rel_m_star", "perm_p"}
    assert isinstance(rec["passes"], bool) and rec["n_tests"] > 0
    # a rerun adds nothing and compares the same files
    _run("compare_ensembles.py", "study", str(tmp_path / "runs"), "--quick", "--json", str(out))
    again = json.loads(out.read_text())["variants"]["fast_dt2"]
    assert again["charges"] == rec["charges"]


def test_compare_ensembles_statistics() -> None:
    """Holm's correction and the detectable difference against hand-computed values."""
    mod = runpy.run_path(str(BENCH / "compare_ensembles.py"), run_name="compare_ensembles")
    assert mod["holm"]([0.01, 0.04, 0.03, float("nan")])[:3] == pytest.approx([0.03, 0.06, 0.06])
    rng = np.random.default_rng(0)
    x, y = rng.normal(10, 1, 40), rng.normal(10, 1, 40)
    row = mod["compare_scalar"](x, y, rng)
    se = np.sqrt(x.var(ddof=1) / 40 + y.var(ddof=1) / 40)
    assert row["detectable_rel"] == pytest.approx(2.8016 * se / x.mean(), rel=1e-4)
    assert row["diff_lo"] < row["diff"] < row["diff_hi"]
    far = mod["compare_scalar"](x, y + 2.0, rng)  # two standard deviations apart
    assert far["mw_p"] < 1e-6 and far["rel_lo"] > 0


def test_population_cost_quick(tmp_path: Path) -> None:
    out, fig = tmp_path / "cost.json", tmp_path / "fig2.png"
    _run("population_cost.py", "--quick", "--json", str(out), "--figure", str(fig))
    rec = json.loads(out.read_text())
    assert {"command", "settings", "methods", "runs", "mode_ratios", "figures"} <= set(rec)
    assert [(r["charge"], r["mode"]) for r in rec["runs"]] == [(1.1, "paper"), (1.1, "fast")]
    for r in rec["runs"]:
        assert {"t_reached_yr", "wall_s", "events", "cost", "time_fit", "size_fit",
                "projection", "event_kinds", "phases", "per_collision"} <= set(r)  # fmt: skip
        assert r["events"] == len(r["events_table"]["n_dem"]) > 0
        kinds = r["event_kinds"]
        assert {"miss", "sticking", "bouncing", "fragmentation"} <= set(kinds)
        assert sum(k["events"] for k in kinds.values()) == r["events"]
        assert sum(k["fraction_events"] for k in kinds.values()) == pytest.approx(1.0, abs=1e-9)
        assert sum(k["fraction_wall"] for k in kinds.values()) == pytest.approx(1.0, abs=1e-9)
        phases = r["phases"]
        assert {"rigid_flight", "soft_approach", "contact", "after_recede"} <= set(phases)
        total = sum(p["wall_s"] for p in phases.values())
        assert total == pytest.approx(r["wall_s"], rel=1e-9)
        assert sum(p["fraction_wall"] for p in phases.values()) == pytest.approx(1.0, rel=1e-9)
        steps = sum(phases[p]["steps"] for p in ("soft_approach", "contact", "after_recede"))
        assert steps == sum(r["events_table"]["steps"])
        assert {"time_law_h", "size_law_h", "latest_rate_h"} <= set(r["projection"])
    (ratio,) = rec["mode_ratios"]
    assert ratio["charge"] == 1.1
    assert set(rec["figures"]) == {"paper", "fast"}
    assert rec["figures"]["paper"] == str(fig)
    for path in rec["figures"].values():
        assert Path(path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_population_cost_compares_two_records(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--compare: wall and steps to the same simulated times, interpolated between events
    (A's events cost twice B's, at the same times, and A has half B's steps)."""
    def record(wall: float, steps: int, t_end: float) -> dict:
        t = np.arange(1.0, t_end + 0.5, 1.0)
        table = {"time_yr": t.tolist(), "wall_s": [wall] * len(t), "steps": [steps] * len(t)}
        return {"runs": [{"charge": 1.1, "mode": "fast", "t_reached_yr": t_end, "setup_s": 0.0,
                          "events_table": table}]}  # fmt: skip
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(record(2.0, 5, 25.0)))
    b.write_text(json.dumps(record(1.0, 10, 30.0)))
    mod = runpy.run_path(str(BENCH / "population_cost.py"), run_name="population_cost")
    rows = mod["compare_records"](json.loads(a.read_text()), json.loads(b.read_text()))
    assert [r["t_yr"] for r in rows] == [10.0, 20.0, 25.0]
    assert [r["wall_a_s"] for r in rows] == [20.0, 40.0, 50.0]
    assert all(r["wall_a_over_b"] == 2.0 and r["steps_a_over_b"] == 0.5 for r in rows)
    assert mod["wall_at"](json.loads(b.read_text())["runs"][0], 2.5) == pytest.approx(2.5)
    _run("population_cost.py", "--compare", str(a), str(b))
    assert "| 1.1 | fast | 25 | 50 | 25 | 2.00 | 125 | 250 | 0.50 |" in capsys.readouterr().out


def test_population_cost_records_the_same_collision() -> None:
    """The recording backend of population_cost.py traces the core but collides exactly as
    the KMC's DemBackend does (same random numbers, bitwise the same fragments)."""
    import pyhybrid as ph
    from pyhybrid.kmc import DemBackend

    mod = runpy.run_path(str(BENCH / "population_cost.py"), run_name="population_cost")
    dem = DemBackend(ph.ContactParams(), "fast")
    rec = mod["RecordingBackend"](dem, trace_every=16)
    a, b = ph.dimer(1.0), ph.dimer(1.0)
    out = [backend(a, b, 1.2, np.random.default_rng(3)) for backend in (dem, rec)]
    for fa, fb in zip(out[0].fragments, out[1].fragments, strict=True):
        assert np.array_equal(fa.positions, fb.positions)
        assert np.array_equal(fa.velocities, fb.velocities)
    (r,) = rec.records
    assert r["status"] == 0 and int(np.sum(r["phase_steps"])) == r["steps"] > 0


def test_replay_collisions_quick(tmp_path: Path) -> None:
    out = tmp_path / "replay.json"
    _run("replay_collisions.py", "--quick", "--modes", "fast", "paper", "--set",
         "fast_dt_factor=1", "--json", str(out))  # fmt: skip
    rec = json.loads(out.read_text())
    assert [(r["mode"], r["setting"]) for r in rec["rows"]] == [
        ("fast", "as stored"), ("paper", "as stored"),
        ("fast", "fast_dt_factor=1.0"), ("paper", "fast_dt_factor=1.0")]  # fmt: skip
    # paper mode ignores the fast-mode step factor: bitwise the same collisions, the same
    # outcomes, so no outcome changed
    assert rec["rows"][1]["digest"] == rec["rows"][3]["digest"]
    assert rec["rows"][1]["outcomes"] == rec["rows"][3]["outcomes"]
    mod = runpy.run_path(str(BENCH / "replay_collisions.py"), run_name="replay_collisions")
    same = mod["outcome_changes"](rec["rows"][1]["outcomes"], rec["rows"][3]["outcomes"])
    assert same == {"changed": 0, "more_fragments": 0, "fewer_fragments": 0}
    assert mod["outcome_changes"]([[2, 2], None, [4]], [[4], [4], [2, 1, 1]]) == {
        "changed": 2, "more_fragments": 1, "fewer_fragments": 1}  # fmt: skip
    for r in rec["rows"]:
        assert r["collisions"] == 4 and 0 <= r["ran_dem"] <= 4 and len(r["digest"]) == 40
    # the same collisions give the same digest: the replay is deterministic
    _run("replay_collisions.py", "--quick", "--modes", "fast", "--json", str(out))
    assert json.loads(out.read_text())["rows"][0]["digest"] == rec["rows"][0]["digest"]


def test_late_collisions_quick(tmp_path: Path) -> None:
    """late_collisions.py splits the resolved steps by phase into exactly the collisions'
    steps, counts a trace row's steps in one state class, and compares the outcomes of
    the longer run."""
    out = tmp_path / "late.json"
    _run("late_collisions.py", "--quick", "--end-factor", "4", "--trace-every", "8",
         "--json", str(out))  # fmt: skip
    rec = json.loads(out.read_text())
    assert rec["ran_dem"] > 0
    assert sum(rec["phase_steps"].values()) == rec["resolved_steps"] > 0
    # each trace row stands for 8 steps and is written at or after every 8th resolved step
    traced = sum(rec["state_steps_traced"].values())
    assert traced % 8 == 0 and 0 < traced <= rec["resolved_steps"]
    assert 0 <= rec["outcomes_changed"] <= rec["ran_dem"]
    heat = rec["heat"]
    assert 0 < heat["touching"] <= rec["ran_dem"] and heat["hot_time"] > 0
    assert 0 <= heat["very_hot_windows"] <= heat["hot_windows"]
    assert 0 <= heat["rising_windows"] <= heat["hot_windows"]
    # quiet rows have every particle in quiet fragments, one hot fragment none
    for state, share in rec["quiet_share_traced"].items():
        if rec["state_steps_traced"][state] == 0:
            assert share == {"particles": None, "pairs": None}
        elif state.startswith("quiet"):
            assert share == {"particles": 1.0, "pairs": 1.0}
        elif state == "hot, one fragment":
            assert share == {"particles": 0.0, "pairs": 0.0}
        else:
            assert 0.0 <= share["pairs"] <= share["particles"] < 1.0


def test_equivalence_on_a_population_quick(tmp_path: Path) -> None:
    """equivalence.py --population draws its collisions from a population file and records
    every collision of every mode it was asked for (paper mode always)."""
    mod = runpy.run_path(str(BENCH / "replay_collisions.py"), run_name="replay_collisions")
    pop = mod["generate"](12, 2.0, 1.1, 3, tmp_path / "pop.h5")
    out = tmp_path / "eq.json"
    _run("equivalence.py", "--population", str(pop), "--collisions", "3", "--modes",
         "fast_default", "--json", str(out))  # fmt: skip
    rec = json.loads(out.read_text())
    assert set(rec["collisions"]) == {"paper", "fast_default"}
    n = len(rec["pair_sizes"])
    assert 0 < n <= 3
    assert all(len(rec["collisions"][m]["fragments"]) == n for m in rec["collisions"])
    assert rec["paper_vs_fast_default"]["all"]["collisions"] == n
    # --pool compares the recorded collisions of several runs as one sample
    both = tmp_path / "pooled.json"
    _run("equivalence.py", "--pool", str(out), str(out), "--json", str(both))
    twice = json.loads(both.read_text())["paper_vs_fast_default"]
    assert twice["all"]["collisions"] == 2 * n
    assert twice["all"]["agreement"] == rec["paper_vs_fast_default"]["all"]["agreement"]


def test_late_collisions_heat_counts() -> None:
    """HeatCounts on series with known answers: an exponential cooling from 10 T_f is hot
    to the end, rings down as ln(10) / (2 rate) says and never rises; a warming one rises in
    every window; a collision that never touched counts nothing."""
    mod = runpy.run_path(str(BENCH / "late_collisions.py"), run_name="late_collisions")
    t = 0.01 * np.arange(200)  # 10 windows of 0.2; the first has no window before it
    cooling = mod["HeatCounts"]()
    rows = np.full_like(t, 0.01)  # each row stands for 0.01 tau
    cooling.add(t + 5.0, 1e-2 * np.exp(-t), rows, 5.0, 1e-3, 0.2, 4.0)
    assert cooling.touching == 1 and cooling.hot_time == pytest.approx(2.0)
    assert cooling.ring_down_time == pytest.approx(np.log(10.0) / 8.0)
    assert cooling.hot_windows == 9 and cooling.rising_windows == 0
    assert cooling.very_hot_windows == 0  # only the first window reaches 10 T_f
    warming = mod["HeatCounts"]()
    warming.add(t, 1e-3 * (1.0 + 10.0 * t), rows, 0.0, 1e-3, 0.2, 4.0)
    assert warming.hot_windows == warming.rising_windows == 9
    assert warming.very_hot_windows == 6  # 10 T_f from t = 0.9: windows 4-9
    never = mod["HeatCounts"]()
    never.add(t, np.ones_like(t), rows, float("nan"), 1e-3, 0.2, 4.0)
    assert never == mod["HeatCounts"]()


def test_late_collisions_state_classes() -> None:
    mod = runpy.run_path(str(BENCH / "late_collisions.py"), run_name="late_collisions")
    idx, states = mod["state_index"], mod["STATES"]
    assert states[idx(1, 5e-4, float("nan"), 1e-3, 2.0)] == "quiet, one fragment"
    assert states[idx(3, 2e-3, 0.05, 1e-3, 2.0)] == "hot, gap < 0.1 d"
    assert states[idx(2, 1e-3, 1.0, 1e-3, 2.0)] == "hot, gap 0.1 d to switch gap"  # T = T_f
    assert states[idx(2, 1e-4, 2.0, 1e-3, 2.0)] == "quiet, gap >= switch gap"
    assert states[idx(2, float("nan"), 3.0, 1e-3, 2.0)] == "hot, gap >= switch gap"


def test_replay_draws_only_large_pairs_with_min_particles() -> None:
    """--min-particles draws by KMC rate among the pairs of at least that many particles
    together, and names the bound when no pair has them."""
    mod = runpy.run_path(str(BENCH / "replay_collisions.py"), run_name="replay_collisions")
    aggs = [ph.dimer(1.1)] * 6 + [ph.Agglomerate(np.arange(k)[:, None] * [0.99, 0, 0],
                                                  [(-1) ** i for i in range(k)], q=1.1)
                                   for k in (5, 9)]  # fmt: skip
    config = ph.KMCConfig()
    pairs = mod["draw_pairs"](aggs, config, 50, np.random.default_rng(1), 11)
    # 2 + 9 and 5 + 9 particles; never 2 + 2 or 2 + 5
    assert {j for _, j, _ in pairs} == {7} and {i for i, _, _ in pairs} <= set(range(7))
    assert all(v > 0 for _, _, v in pairs)
    with pytest.raises(ValueError, match=">= 15 particles"):
        mod["draw_pairs"](aggs, config, 5, np.random.default_rng(1), 15)


def test_the_default_variants_are_the_kmc_defaults() -> None:
    """The variants the studies name as today's default are ContactParams() exactly: the
    population studies' ``fast_slider2`` and the collision studies' ``fast_default``; the
    damping of separated fragments (``fast_relax``) is an option on top of them."""

    def fast(overrides: dict) -> ph.ContactParams:  # as the core gets them in fast mode
        return dataclasses.replace(ph.ContactParams(), **overrides).resolved("fast")

    ens = runpy.run_path(str(BENCH / "compare_ensembles.py"), run_name="compare_ensembles")
    mode, overrides = ens["VARIANTS"]["fast_slider2"]
    assert mode == "fast" and fast(overrides) == ph.ContactParams().resolved("fast")
    assert fast(ens["VARIANTS"]["fast_relax"][1]) == fast({"fast_relax_rate": 1.0})
    eq = runpy.run_path(str(BENCH / "equivalence.py"), run_name="equivalence")
    assert eq["all_modes"]()["fast_relax"][1] == ph.ContactParams(fast_relax_rate=1.0)
    # and they are what the shipped configs run (make reproduce, the paper's full run)
    default = eq["all_modes"]()["fast_default"]
    for name in ("config.yaml", "paper.yaml"):
        shipped = parse_config(yaml.safe_load((ROOT / "config" / name).read_text())["kmc"])
        assert (shipped.collision_mode, shipped.contact) == default, name


def test_compare_ensembles_reference_must_differ_from_the_variants(tmp_path: Path) -> None:
    argv = sys.argv
    sys.argv = ["compare_ensembles.py", "study", str(tmp_path), "--quick", "--reference",
                "fast_dt2", "--variants", "fast_dt2", "--no-run"]  # fmt: skip
    try:
        with pytest.raises(SystemExit) as exc:
            runpy.run_path(str(BENCH / "compare_ensembles.py"), run_name="__main__")
        assert exc.value.code == 2
    finally:
        sys.argv = argv


def test_compare_lammps_splitting_inputs_without_lammps(monkeypatch: pytest.MonkeyPatch) -> None:
    """--coulomb-every M: step counts are multiples of M, and the LAMMPS input of the rRESPA
    run puts granular on the inner and coul/cut on the outer level with an outer step of
    M x dt and K / M steps (no LAMMPS needed for the input itself)."""
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # the script sets it; restored afterwards
    cl = runpy.run_path(str(BENCH / "compare_lammps.py"))
    args = cl["parse_args"](["--sizes", "50", "--coulomb-every", "3"])
    assert cl["step_count"](50, args) % 3 == 0 and cl["step_count"](2000, args) % 3 == 0
    with pytest.raises(SystemExit):
        cl["parse_args"](["--coulomb-every", "2", "--steps", "101"])
    with pytest.raises(SystemExit):
        cl["parse_args"](["--coulomb-every", "-1"])
    sysd = {"pos": np.zeros((4, 3)), "dt": 5e-4, "steps": 900}
    p = {k: 1.0 for k in "k_n gamma_n k_t mu_t k_r gamma_r mu_r k_s gamma_s mu_s".split()}
    cfg = {"params": {**p, "torsion_length": 1.0}, "x_gamma_t": 1.0, "skin": 0.3,
           "respa_inner_steps": 3}  # fmt: skip
    cmds = cl["lammps_input"]("full_respa", sysd, cfg, "system.data", 100.0)
    assert "run_style respa 2 3 hybrid 1 2" in cmds and "fix integrate all nve/sphere" in cmds
    assert f"timestep {3 * 5e-4!r}" in cmds and "thermo 300" in cmds
    assert not any(
        c.startswith("run_style")
        for c in cl["lammps_input"]("full", sysd, cfg, "system.data", 100.0)
    )
    with pytest.raises(ValueError, match="multiple"):
        cl["lammps_input"]("full_respa", {**sysd, "steps": 901}, cfg, "system.data", 100.0)


def test_compare_ensembles_structure_summary() -> None:
    """The population's structure observables against a hand-built table: D_f is the exact
    power law M = 3 r_g^2.3 of the agglomerates of at least 4 particles (the trimer and
    the dimers off the law are left out), the means run over those of at least 10."""
    mod = runpy.run_path(str(BENCH / "compare_ensembles.py"), run_name="compare_ensembles")
    sizes = np.array([2, 2, 3, 4, 6, 9, 10, 20, 40])
    rg = (sizes / 3.0) ** (1 / 2.3)
    rg[:3] = [0.9, 0.9, 5.0]
    big = sizes >= 10
    table = pd.DataFrame({"size": sizes, "gyration_radius": rg,
                          "filling_factor": np.where(big, [0.1, 0.1, 0.1, 0.1, 0.1, 0.1,
                                                           0.2, 0.3, 0.4], 0.9),
                          "coordination_number": np.where(big, 2.0 + sizes / 20.0, 1.0),
                          "binding_energy": np.zeros(sizes.size)})  # fmt: skip
    out = mod["structure_summary"](table)
    assert out["final_d_f"] == pytest.approx(2.3, rel=1e-12)
    assert out["final_filling_factor"] == pytest.approx(0.3, rel=1e-12)
    assert out["final_coordination"] == pytest.approx(2.0 + 70.0 / 60.0, rel=1e-12)
    few = mod["structure_summary"](table[sizes < 10].iloc[:5])  # two agglomerates >= 4
    assert np.isnan(few["final_d_f"]) and np.isnan(few["final_coordination"])


def test_compare_ensembles_tail_m_star() -> None:
    """The tail M* of pooled sizes against geometric samples of known M* = -1 / ln r (the
    maximum-likelihood fit is unbiased for them, pyhybrid.analysis.asd), and its
    permutation test: same M* not rejected, twice the M* rejected."""
    mod = runpy.run_path(str(BENCH / "compare_ensembles.py"), run_name="compare_ensembles")
    rng = np.random.default_rng(3)

    def ensemble(m_star: float) -> list[np.ndarray]:  # 16 populations of 60 sizes >= 1
        return [rng.geometric(1.0 - np.exp(-1.0 / m_star), 60) for _ in range(16)]

    a, b, c = ensemble(8.0), ensemble(8.0), ensemble(16.0)
    assert mod["tail_m_star"](np.concatenate(a)) == pytest.approx(8.0, rel=0.25)
    _, same = mod["compare_pooled_sizes"](a, b, rng)
    _, twice = mod["compare_pooled_sizes"](a, c, rng)
    assert same["perm_p"] > 0.01
    assert twice["perm_p"] < 0.01 and twice["rel_m_star"] > 0.5


def test_coulomb_kernel_quick(capsys: pytest.CaptureFixture[str]) -> None:
    """The loops compile with the core's flags and agree to double round-off, the
    single-precision reference to float round-off (the timing is not looked at)."""
    _run("coulomb_kernel.py", "--quick", "--sizes", "9", "40")
    rows = [line.split("|") for line in capsys.readouterr().out.splitlines()[1:]]
    assert [int(r[0]) for r in rows] == [9, 40]
    assert all(float(r[4]) < 1e-14 for r in rows)
    assert all(1e-9 < float(r[7]) < 1e-4 for r in rows)  # single precision: float round-off


@pytest.mark.skipif(not (BENCH.parent / ".git").exists(), reason="needs the git checkout")
def test_compare_builds_quick(capsys: pytest.CaptureFixture[str]) -> None:
    """HEAD is exported, built and replayed beside this tree (timings not looked at).  Where
    the core's and the package's sources are HEAD's (a clean checkout, as in CI) the two
    builds must compute bitwise the same collisions (each runs its own package, whose
    defaults are part of what it computes)."""
    _run("compare_builds.py", "HEAD", "--quick", "--repeats", "1")
    out = capsys.readouterr().out
    rows = [line.split(" | ") for line in out.splitlines() if line.startswith("0 | ")]
    assert [r[1] for r in rows] == ["base", "this tree"]
    assert all(int(r[2]) > 0 for r in rows)  # both ran the DEM
    same_sources = subprocess.run(["git", "-C", str(BENCH.parent), "diff", "--quiet", "HEAD",
                                   "--", "csrc", "pyhybrid", "bench"]).returncode == 0
    if same_sources:
        assert rows[0][2] == rows[1][2] and "digests: equal" in out


def test_population_profile_of_a_checkpoint(tmp_path: Path) -> None:
    """The checkpoint of a run that has not ended is profiled up to its time: every event
    in the bins, no row past it."""
    cfg = ph.KMCConfig(backend="merge", n_dimers=20, t_end_yr=4.0, charges=[1.0],
                       populations=1)  # fmt: skip
    pop = ph.Population.initial(20, 1.0, rng=ph.kmc.population_rng(cfg.seed, 1.0, 0),
                                kernel=ph.kmc.make_kernel(cfg),
                                backend=ph.kmc.make_backend(cfg))  # fmt: skip
    n_after = [(0.0, pop.n_agglomerates)]  # (time [yr], N_A) after each event, live
    for _ in range(12):
        pop.step(np.inf)
        n_after.append((pop.time / ph.kmc.YEAR_TAU, pop.n_agglomerates))
    ckpt = tmp_path / "pop.h5.ckpt"
    ph.kmc._write_checkpoint(ckpt, pop, ph.kmc.provenance(cfg, 1.0, 0), 0.0, 0)
    t_end = pop.time / ph.kmc.YEAR_TAU
    mod = runpy.run_path(str(BENCH / "population_profile.py"), run_name="population_profile")
    p = mod["profile"](ckpt, [t_end / 2, 2 * t_end], 3, 0.0)
    assert p["checkpoint"] and p["t_end_yr"] == pytest.approx(t_end)
    assert [r["t_yr"] for r in p["wall_to"]] == [t_end / 2]
    assert sum(r["events"] for r in p["bins"]) == p["events"] == 12
    assert p["wall_to"][0]["n_agglomerates"] == [n for t, n in n_after if t <= t_end / 2][-1]
    assert n_after[-1][1] < n_after[0][1]  # merges happened: the check can tell times apart
    assert "checkpoint" in mod["report"](p)
    # the replays draw their pairs from a checkpoint's state too
    _run("replay_collisions.py", str(ckpt), "--collisions", "2", "--modes", "fast", "--json",
         str(tmp_path / "replay.json"))  # fmt: skip
    drawn = json.loads((tmp_path / "replay.json").read_text())["population"]
    assert drawn["t_yr"] == pytest.approx(t_end) and drawn["agglomerates"] == n_after[-1][1]


def test_population_profile_adds_up(tmp_path: Path) -> None:
    """The tables of a small population's profile partition its events' wall time; its
    growth and top-ups agree with the final snapshot and with N doubling at each top-up."""
    replay = runpy.run_path(str(BENCH / "replay_collisions.py"), run_name="replay_collisions")
    pop = replay["generate"](12, 6.0, 1.1, 3, tmp_path / "pop.h5")  # 2 top-ups by 6 yr
    mod = runpy.run_path(str(BENCH / "population_profile.py"), run_name="population_profile")
    p = mod["profile"](pop, [1.0, 6.0], 4, 0.5)
    rec = ph.read_population(pop)
    events = rec.events
    total = events["wall_time"].sum()
    assert p["wall_s"] == pytest.approx(total)
    assert p["wall_to"][-1]["wall_s"] == pytest.approx(total)
    assert sum(b["wall_s"] for b in p["bins"]) == pytest.approx(total)
    assert sum(b["events"] for b in p["bins"]) == len(events)
    late = events[events["time_yr"] > 0.5]
    for table in ("by_outcome", "by_size"):
        assert sum(r["wall_s"] for r in p[table]) == pytest.approx(p["late_wall_s"])
        assert sum(r["events"] for r in p[table]) == len(late)
    assert sum(r["steps"] for r in p["by_size"]) == late["steps"].sum()
    # growth at the end from the event table = the final snapshot's sizes; top-ups = the run's
    assert rec.snapshot_times_yr[-1] == pytest.approx(6.0)
    assert p["wall_to"][-1]["n_agglomerates"] == len(rec.snapshots[-1])
    assert p["wall_to"][-1]["mean_size"] == pytest.approx(np.mean(rec.snapshots[-1]))
    assert rec.attrs["n_top_ups"] >= 1 and len(p["top_ups_yr"]) == rec.attrs["n_top_ups"]
    assert p["top_ups_yr"] == sorted(p["top_ups_yr"])
    n_part = events["n_particles"].to_numpy()  # N doubles exactly at the top-ups' events
    doubled = events["time_yr"].to_numpy()[1:][n_part[1:] == 2 * n_part[:-1]]
    assert p["top_ups_yr"] == pytest.approx(doubled.tolist())
    assert p["capped"] == int((events["capped"] > 0).sum())
    _run("population_profile.py", str(pop), "--times", "1", "--json", str(tmp_path / "p.json"))
    assert json.loads((tmp_path / "p.json").read_text())["events"] == len(events)


def test_late_branches_quick(tmp_path: Path) -> None:
    """late_branches.py runs every branch of every variant and compares them with
    compare_ensembles' protocol over the window; a rerun adds nothing."""
    out = tmp_path / "br.json"
    _run("late_branches.py", "run", str(tmp_path / "br"), "--quick", "--json", str(out))
    rec = json.loads(out.read_text())["variants"]["fast_dt3"]
    assert rec["charges"]["q~1.1"]["populations"] == 2 and rec["n_tests"] > 0
    obs = rec["charges"]["q~1.1"]["observables"]
    # default times: quarters of the window 2-3 yr, not of [0, 3 yr]
    assert {"mean_size@2.25", "mean_size@3", "n_agglomerates@3", "top_ups"} <= set(obs)
    files = sorted((tmp_path / "br").glob("*/q~1.1/pop~*.h5"))
    assert len(files) == 4
    stamp = [f.stat().st_mtime_ns for f in files]
    _run("late_branches.py", "run", str(tmp_path / "br"), "--quick")
    assert [f.stat().st_mtime_ns for f in files] == stamp


def test_late_branch_continues_the_start_state(tmp_path: Path) -> None:
    """A branch starts from the start file's final state at its end time (sizes, number of
    particles, N_A,init of the config for the top-ups) and is reproducible bitwise."""
    mod = runpy.run_path(str(BENCH / "late_branches.py"), run_name="late_branches")
    start = mod["generate"](12, 2.0, 1.1, 1, tmp_path / "start.h5")
    s = ph.read_population(start)
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    for out in (a, b):
        mod["branch"](start, "fast_slider2", 3, 7, 2.0, 4, out)
    ra, rb = ph.read_population(a), ph.read_population(b)
    assert ra.attrs["branch_start_yr"] == s.end_time_yr == 2.0
    assert ra.end_time_yr == pytest.approx(4.0)
    np.testing.assert_array_equal(ra.sizes_at(2.0), s.sizes_at(2.0))
    t_ev = ra.events["time_yr"].to_numpy()
    assert t_ev.size > 0 and np.all(t_ev > 2.0)
    n_start = int(s.sizes_at(2.0).sum())
    assert int(ra.sizes_at(4.0).sum()) == n_start * 2 ** int(ra.attrs["n_top_ups"])
    # top-ups exactly when N_A after an event falls to N_A,init / 2 = 6 (the config's
    # n_dimers), not half the branch's starting N_A
    tops = ra.events["topped_up"].to_numpy()
    for k, t in enumerate(t_ev):
        n_after = ra.sizes_at(float(t)).size // 2 ** int(tops[k])
        assert (n_after <= 6) == (tops[k] > 0), (k, n_after, tops[k])
    wall = list(ph.io.WALL_CLOCK_COLUMNS)
    assert ra.events.drop(columns=wall).equals(rb.events.drop(columns=wall))
    for x, y in zip(ra.final_state(), rb.final_state(), strict=True):
        np.testing.assert_array_equal(x.positions, y.positions)


def test_integrator_accuracy_quick(tmp_path: Path) -> None:
    """The converged restitution the study measures against is the Pade form of the HKK law
    (physics.md section 2) to 1e-3; velocity Verlet's decay errors, from the eigenvalues of
    its step map, fall as dt^2 (second order: 4x for half the step) on the modes damped near
    or beyond critical."""
    from conftest import pade_restitution

    out = tmp_path / "acc.json"
    _run("integrator_accuracy.py", "--quick", "--json", str(out))
    rec = json.loads(out.read_text())
    rows = rec["restitution_error_percent"]
    assert [r["g"] for r in rows] == [0.3, 3.0]
    for r in rows:
        assert r["limit"] == pytest.approx(pade_restitution(r["g"]), rel=1e-3)
    fine, coarse = rec["decay_errors"]["0.001"], rec["decay_errors"]["0.002"]
    for mode in ("sliding", "rolling", "torsion"):
        assert 3.0 < coarse[mode]["verlet"] / fine[mode]["verlet"] < 5.5
