# Per charge: the agglomerate size distribution at every output time (difference quotients
# of the empirical CDF, physics spec, section 9).


rule asd:
    input:
        f"{RESULTS}/q~{{q}}/combined.h5",
    output:
        f"{RESULTS}/q~{{q}}/asd.csv",
    log:
        f"{LOGS}/asd/q~{{q}}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        ENV
    script:
        "../scripts/asd.py"
