# Structure of the grown agglomerates (pyhybrid.analysis.structure): r_g, filling factor,
# coordination number and Coulomb binding energy of every agglomerate at every output time,
# per charge; the fractal dimension at each time; one figure over the charges.


rule structure:
    input:
        population_files,
    output:
        table=f"{RESULTS}/structure/structure_q~{{q}}.csv",
        fits=f"{RESULTS}/structure/fractal_q~{{q}}.csv",
    log:
        f"{LOGS}/structure/q~{{q}}.log",
    params:
        m_min=ANALYSIS["structure"]["m_min"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        ENV
    script:
        "../scripts/structure.py"


rule fig_structure:
    input:
        tables=per_charge(f"{RESULTS}/structure/structure_q~{{q}}.csv"),
        fits=per_charge(f"{RESULTS}/structure/fractal_q~{{q}}.csv"),
    output:
        png=report(f"{RESULTS}/figures/structure.png", caption="../report/structure.rst",
                   category="Structure"),
        pdf=f"{RESULTS}/figures/structure.pdf",
    log:
        f"{LOGS}/figures/structure.log",
    params:
        labels=LABELS,
        dpi=FIGURES["dpi"],
    conda:
        ENV
    script:
        "../scripts/fig_structure.py"
