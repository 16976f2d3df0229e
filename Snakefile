# pyhybrid workflow: ensembles of populations over charges, their combination at common
# times, the fits, Figures 1-6 and Table 2 of the paper (physics spec, section 9), and the
# comparison with the paper's published numbers, the outcome maps (collision outcome kernel)
# and the structure of the grown agglomerates.
#
#   snakemake --cores 2                                   # default laptop run
#   snakemake --configfile config/paper.yaml --workflow-profile profiles/slurm   # cluster
#   snakemake --report results/report.html                # after a run
#
# This file only loads and validates the configuration and includes the stages.

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

min_version("9.0")

from pyhybrid.config import ConfigError
from pyhybrid.workflow import check_config


configfile: "config/config.yaml"


# Types, ranges and defaults (config/schema/config.schema.yaml) ...
validate(config, "config/schema/config.schema.yaml")
# ... then the package's own checks, before any job: the kmc section exactly as
# `python -m pyhybrid evolve` checks it (pyhybrid.config), and the analysis fit windows.
try:
    KMC = check_config(config)
except ConfigError as exc:
    raise WorkflowError(f"invalid configuration: {exc}") from None


include: "analysis/rules/common.smk"


wildcard_constraints:
    q=r"\d+\.\d+",
    i=r"\d+",


report: "analysis/report/workflow.rst"


include: "analysis/rules/evolve.smk"
include: "analysis/rules/combine.smk"
include: "analysis/rules/fit_convergence.smk"
include: "analysis/rules/asd.smk"
include: "analysis/rules/fit_asd.smk"
include: "analysis/rules/velocity_map.smk"
include: "analysis/rules/figures.smk"
include: "analysis/rules/table2.smk"
include: "analysis/rules/paper_comparison.smk"
include: "analysis/rules/outcomes.smk"
include: "analysis/rules/structure.smk"


rule all:
    input:
        all_targets(),
    default_target: True
