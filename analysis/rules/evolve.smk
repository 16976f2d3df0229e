# One job per charge x population: `python -m pyhybrid evolve` (physics spec, section 8).
# The population's seed is derived inside pyhybrid from (kmc.seed, charge, index).  A killed
# job leaves <output>.ckpt beside its output; rerunning the workflow resumes from it.


rule evolve:
    output:
        f"{RESULTS}/q~{{q}}/pop~{{i}}.h5",
    log:
        f"{LOGS}/evolve/q~{{q}}/pop~{{i}}.log",
    params:
        # the job's own kmc section (its charge and index only: adding charges or
        # populations to the config leaves finished populations alone)
        kmc=evolve_config,
        charge=lambda wildcards: CHARGES[wildcards.q],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    conda:
        ENV
    shell:
        """
        cfg=$(mktemp "${{TMPDIR:-/tmp}}/pyhybrid-evolve-XXXXXX")
        trap 'rm -f "$cfg"' EXIT
        printf '%s\\n' {params.kmc:q} > "$cfg"
        {{ echo "# kmc config of this job"; cat "$cfg"; }} > {log:q}
        OMP_NUM_THREADS={threads} python -m pyhybrid evolve --config "$cfg" \
            --charge {params.charge} --population {wildcards.i} --out {output:q} \
            --no-progress >> {log:q} 2>&1
        """
