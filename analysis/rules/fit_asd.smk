# Per charge: power-law head and exponential tail exp(-M/M*) of the ASD at the end time,
# bootstrap over populations.


rule fit_asd:
    input:
        f"{RESULTS}/q~{{q}}/combined.h5",
    output:
        f"{RESULTS}/fits/asd_q~{{q}}.csv",
    log:
        f"{LOGS}/fit_asd/q~{{q}}.log",
    params:
        n_boot=ANALYSIS["bootstrap"],
        seed=ANALYSIS["seed"],
        head_min=ANALYSIS["asd"]["head_min"],
        head_max_mean_factor=ANALYSIS["asd"]["head_max_mean_factor"],
        tail_min_mean_factor=ANALYSIS["asd"]["tail_min_mean_factor"],
        tail_method=ANALYSIS["asd"]["tail_method"],
        min_tail_count=ANALYSIS["asd"]["min_tail_count"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        ENV
    script:
        "../scripts/fit_asd.py"
