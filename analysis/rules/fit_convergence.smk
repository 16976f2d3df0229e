# Per charge: <M>(t) = <M>_inf - (<M>_inf - 2) exp(-t/t*), bootstrap over populations.


rule fit_convergence:
    input:
        f"{RESULTS}/q~{{q}}/combined.h5",
    output:
        f"{RESULTS}/fits/convergence_q~{{q}}.csv",
    log:
        f"{LOGS}/fit_convergence/q~{{q}}.log",
    params:
        n_boot=ANALYSIS["bootstrap"],
        seed=ANALYSIS["seed"],
        t_min_yr=ANALYSIS["convergence"]["t_min_yr"],
        t_max_yr=ANALYSIS["convergence"]["t_max_yr"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        ENV
    script:
        "../scripts/fit_convergence.py"
