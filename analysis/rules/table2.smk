# Table 2: <M>_inf, t*, M* with bootstrap errors beside the paper's values.


rule table2:
    input:
        convergence=per_charge(f"{RESULTS}/fits/convergence_q~{{q}}.csv"),
        asd=per_charge(f"{RESULTS}/fits/asd_q~{{q}}.csv"),
    output:
        csv=report(f"{RESULTS}/table2.csv", caption="../report/table2.rst",
                   category="Table 2"),
        md=f"{RESULTS}/table2.md",
    log:
        f"{LOGS}/table2.log",
    params:
        meta={
            "n_dimers": KMC.n_dimers,
            "populations": KMC.populations,
            "t_end_yr": KMC.t_end_yr,
            "relative_velocity": KMC.relative_velocity,
            "collision_mode": KMC.collision_mode,
            "tail_method": ANALYSIS["asd"]["tail_method"],
            "bootstrap": ANALYSIS["bootstrap"],
        },
    conda:
        ENV
    script:
        "../scripts/table2.py"
