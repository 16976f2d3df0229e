# Local runs (used automatically when no other workflow profile is given):
#   snakemake --cores 2
# Every key is a command-line option of snakemake without the leading "--".
cores: 2                  # two populations evolve at once (one core each)
printshellcmds: true
show-failed-logs: true    # print the log of a failed job
rerun-incomplete: true    # a killed evolve job resumes from its checkpoint on the next run
keep-going: false
