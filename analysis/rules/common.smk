# Helpers shared by the rules (no rules here).  The logic lives in pyhybrid; this file only
# turns the validated configuration into paths, parameters and target lists.

import sys
from pathlib import Path

from snakemake.settings.types import DeploymentMethod

from pyhybrid.workflow import charge_labels, job_config_yaml

# KMC (the validated kmc section, a pyhybrid.KMCConfig) is set in the Snakefile.
RESULTS = config["results"].rstrip("/")
LOGS = f"{RESULTS}/logs"
ANALYSIS = config["analysis"]
FIGURES = ANALYSIS["figures"]
#: label used in paths ("1.0") -> configured charge factor
CHARGES = charge_labels(KMC.charges)
LABELS = list(CHARGES)
POPULATIONS = list(range(KMC.populations))
FIGURE_NUMBERS = range(1, 7)
ENV = "../envs/pyhybrid.yaml"

# Shell commands run the Python that runs Snakemake (the project's virtual environment),
# unless a conda environment is deployed for the rule.
if DeploymentMethod.CONDA not in workflow.deployment_settings.deployment_method:
    shell.prefix(f"export PATH={Path(sys.executable).parent}:\"$PATH\"; ")


def population_files(wildcards):
    """The population files of the charge of a job."""
    return expand(f"{RESULTS}/q~{wildcards.q}/pop~{{i}}.h5", i=POPULATIONS)


def per_charge(pattern):
    """``pattern`` (with ``{q}``) for every configured charge."""
    return expand(pattern, q=LABELS)


def evolve_config(wildcards):
    """Text of the kmc config one evolve job runs with (its own charge and index)."""
    return job_config_yaml(KMC, CHARGES[wildcards.q], int(wildcards.i))


def figure_files(n):
    return [f"{RESULTS}/figures/fig{n}.png", f"{RESULTS}/figures/fig{n}.pdf"]


def all_targets():
    return [
        *[f for n in FIGURE_NUMBERS for f in figure_files(n)],
        f"{RESULTS}/table2.csv",
        f"{RESULTS}/table2.md",
        f"{RESULTS}/paper_comparison.md",
        f"{RESULTS}/figures/paper_comparison.png",
        f"{RESULTS}/figures/paper_comparison.pdf",
        f"{RESULTS}/outcomes/kernel_sizes.csv",
        f"{RESULTS}/outcomes/kernel_speed.csv",
        f"{RESULTS}/figures/outcomes.png",
        f"{RESULTS}/figures/outcomes.pdf",
        f"{RESULTS}/figures/structure.png",
        f"{RESULTS}/figures/structure.pdf",
        *per_charge(f"{RESULTS}/structure/fractal_q~{{q}}.csv"),
        *per_charge(f"{RESULTS}/fits/convergence_q~{{q}}.csv"),
        *per_charge(f"{RESULTS}/fits/asd_q~{{q}}.csv"),
    ]
