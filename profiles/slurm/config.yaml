# Cluster runs with the SLURM executor plugin (pip install snakemake-executor-plugin-slurm,
# part of the project's dependencies):
#   snakemake --configfile config/paper.yaml --workflow-profile profiles/slurm
# Every key is a command-line option of snakemake without the leading "--".  Adapt the
# account / partition lines to your cluster; run Snakemake itself on a login node (inside
# screen/tmux: it submits and watches the jobs).
executor: slurm
jobs: 200                  # jobs queued at once (168 evolve jobs for config/paper.yaml)
latency-wait: 60           # seconds to wait for outputs on a shared file system
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
# A population killed at its time limit (or by preemption) leaves a checkpoint; a retry
# resumes from it instead of starting over.
retries: 3

default-resources:
  # slurm_account: "my_account"
  # slurm_partition: "compute"
  mem_mb: 2000
  runtime: 30              # minutes
  cpus_per_task: 1

set-resources:
  evolve:
    # One population per job on one core.  The paper's populations (500 dimers, 98 yr)
    # took up to two weeks each; ask for the longest limit the partition allows: a job
    # that hits it is resumed from its checkpoint by the retry above (checkpoints every
    # kmc.checkpoint_every_seconds).
    runtime: 10080         # minutes (7 days)
    mem_mb: 2000
    cpus_per_task: 1
    # slurm_partition: "long"
    # Ask SLURM for SIGTERM 10 minutes before the limit, so that the job writes a
    # checkpoint after its current collision and exits cleanly:
    # slurm_extra: "'--signal=TERM@600'"
  combine:
    mem_mb: 8000           # all populations of a charge in memory
    runtime: 60
  fit_convergence:
    runtime: 60            # bootstrap: analysis.bootstrap refits
  fit_asd:
    runtime: 60

set-threads:
  evolve: 1
