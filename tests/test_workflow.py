"""The Snakemake workflow: lint, planning (paper scale on SLURM, config edits), config
errors before any job, and a real run of config/test.yaml with --cores 2 in a copy of the
workflow (architecture.md, "Tests and benchmarks")."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

pytestmark = pytest.mark.workflow

ROOT = Path(__file__).resolve().parent.parent
SNAKEMAKE = Path(sys.executable).with_name("snakemake")
WORKFLOW_FILES = ("Snakefile", "analysis", "config", "profiles")


def copy_workflow(dst: Path) -> Path:
    for name in WORKFLOW_FILES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name)
        else:
            shutil.copy2(src, dst / name)
    return dst


def snakemake(cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(SNAKEMAKE), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a (dry) run: rule -> jobs."""
    block = output.split("Job stats:", 1)[1].split("total", 1)[0]
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)\s*$", block, re.M)}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return copy_workflow(tmp_path_factory.mktemp("workflow"))


def test_lint_is_clean(workdir):
    res = snakemake(workdir, "--lint", "--configfile", "config/test.yaml")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Lints for" not in res.stdout + res.stderr, res.stdout + res.stderr


def test_paper_scale_on_slurm_plans_168_populations(tmp_path):
    wd = copy_workflow(tmp_path)
    res = snakemake(wd, "-n", "--workflow-profile", "profiles/slurm", "--configfile",
                    "config/paper.yaml")  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr
    counts = job_counts(res.stdout)
    assert counts["evolve"] == 168
    assert counts["combine"] == counts["fit_convergence"] == counts["fit_asd"] == 3
    assert all(counts[f"fig{n}"] == 1 for n in range(1, 7)) and counts["table2"] == 1
    assert counts["outcomes"] == 1 and counts["fig_structure"] == 1 and counts["structure"] == 3


@pytest.mark.parametrize("override,key", [
    ({"kmc": {"n_dimers": 1}}, "n_dimers"),                   # schema: minimum
    ({"kmc": {"charges": [1.0, 1.0001]}}, "kmc.charges"),     # pyhybrid: distinct seed keys
    ({"analysis": {"bootstrap": "many"}}, "bootstrap"),       # schema: type
    ({"analysis": {"convergence": {"t_min_yr": 50.0}}},       # pyhybrid: window in the run
     "analysis.convergence.t_min_yr"),
    ({"kmc": {"contact": {"k_nn": 1.0}}}, "k_nn"),            # schema: unknown key
])  # fmt: skip
def test_bad_config_fails_before_any_job(tmp_path, override, key):
    wd = copy_workflow(tmp_path)
    (wd / "bad.yaml").write_text(yaml.safe_dump(override))
    res = snakemake(wd, "--cores", "1", "--configfile", "config/test.yaml", "bad.yaml")
    out = res.stdout + res.stderr
    assert res.returncode != 0 and key in out, out
    assert not (wd / "results").exists()


def test_real_run_of_the_test_config(workdir):
    t0 = time.perf_counter()
    res = snakemake(workdir, "--cores", "2", "--configfile", "config/test.yaml", timeout=600)
    wall = time.perf_counter() - t0
    assert res.returncode == 0, res.stdout[-5000:] + res.stderr[-5000:]
    results = workdir / "results"
    cfg = yaml.safe_load((workdir / "config" / "test.yaml").read_text())["kmc"]
    for q in ("0.9", "1.0", "1.1"):
        for i in range(cfg["populations"]):
            assert (results / f"q~{q}" / f"pop~{i}.h5").is_file()
        assert (results / f"q~{q}" / "combined.h5").is_file()
        assert (results / "fits" / f"convergence_q~{q}.csv").is_file()
        assert (results / "fits" / f"asd_q~{q}.csv").is_file()
    for n in range(1, 7):
        for ext in ("png", "pdf"):
            f = results / "figures" / f"fig{n}.{ext}"
            assert f.is_file() and f.stat().st_size > 1000, f
    table = pd.read_csv(results / "table2.csv")
    assert table["q"].tolist() == [0.9, 1.0, 1.1]
    assert table["paper_m_inf"].tolist() == [8.0, 10.5, 14.7]
    md = (results / "table2.md").read_text()
    assert md.startswith("| q/q_ref |") and "| 1.1 |" in md
    kernel = pd.read_csv(results / "outcomes" / "kernel_sizes.csv")
    assert sorted(set(kernel["q"])) == [0.9, 1.0, 1.1]
    assert list(kernel.columns[:5]) == ["q", "m1_lo_particles", "m1_hi_particles",
                                        "m2_lo_particles", "m2_hi_particles"]  # fmt: skip
    full = kernel[kernel["n_events"] > 0]
    p = full[[f"p_{c}" for c in ("miss", "sticking", "bouncing", "mass_transfer", "erosion",
                                 "fragmentation", "unknown")]]  # fmt: skip
    assert not full.empty and np.allclose(p.sum(axis=1), 1.0)
    assert (results / "outcomes" / "kernel_speed.csv").is_file()
    assert (results / "figures" / "outcomes.png").stat().st_size > 1000
    structure = pd.read_csv(results / "structure" / "structure_q~1.0.csv")
    assert {"time_yr", "size", "gyration_radius", "filling_factor", "coordination_number",
            "binding_energy"} <= set(structure.columns)  # fmt: skip
    assert sorted(set(structure["time_yr"]))[-1] == pytest.approx(cfg["t_end_yr"])
    fractal = pd.read_csv(results / "structure" / "fractal_q~1.0.csv")
    assert len(fractal) == structure["time_yr"].nunique() and "d_f_err" in fractal.columns
    assert (results / "figures" / "structure.png").stat().st_size > 1000
    for log in ("evolve/q~1.0/pop~0.log", "combine/q~1.0.log", "table2.log"):
        assert (results / "logs" / log).is_file()
    print(f"workflow run of config/test.yaml: {wall:.1f} s")
    # nothing left to do
    again = snakemake(workdir, "-n", "--configfile", "config/test.yaml")
    assert again.returncode == 0 and "Nothing to be done" in again.stdout + again.stderr


def test_report(workdir):
    if not (workdir / "results" / "table2.csv").exists():
        pytest.skip("needs the real run")
    res = snakemake(workdir, "--report", "results/report.html", "--configfile",
                    "config/test.yaml")  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr
    report = workdir / "results" / "report.html"
    assert report.is_file() and report.stat().st_size > 10_000


def test_config_edits_rerun_exactly_the_affected_jobs(workdir):
    if not (workdir / "results" / "table2.csv").exists():
        pytest.skip("needs the real run")
    data = yaml.safe_load((workdir / "config" / "test.yaml").read_text())
    pops = data["kmc"]["populations"]
    data["kmc"]["charges"] = [0.9, 1.0, 1.1, 1.2]
    (workdir / "config" / "more.yaml").write_text(yaml.safe_dump(data))
    res = snakemake(workdir, "-n", "--configfile", "config/more.yaml")
    counts = job_counts(res.stdout)
    assert counts["evolve"] == pops and counts["combine"] == 1, res.stdout
    assert counts["fit_asd"] == counts["fit_convergence"] == counts["asd"] == 1
    assert "velocity_map" not in counts and "fig1" not in counts
    assert counts["structure"] == 1 and counts["fig_structure"] == 1
    data["kmc"]["charges"] = [0.9, 1.1]
    data["kmc"]["populations"] = pops + 1
    (workdir / "config" / "fewer.yaml").write_text(yaml.safe_dump(data))
    res = snakemake(workdir, "-n", "--configfile", "config/fewer.yaml")
    counts = job_counts(res.stdout)
    assert counts["evolve"] == 2 and counts["combine"] == 2, res.stdout
    assert f"pop~{pops}.h5" in res.stdout and "q~1.0" not in res.stdout
