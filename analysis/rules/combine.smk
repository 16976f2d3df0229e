# Per charge: the populations pooled at common times (physics spec, section 9).


rule combine:
    input:
        population_files,
    output:
        f"{RESULTS}/q~{{q}}/combined.h5",
    log:
        f"{LOGS}/combine/q~{{q}}.log",
    params:
        output_times_yr=list(KMC.output_times_yr),
        n_times=ANALYSIS["mean_size_times"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        ENV
    script:
        "../scripts/combine.py"
