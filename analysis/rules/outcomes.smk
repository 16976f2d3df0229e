# Outcome maps (pyhybrid.analysis.outcomes): the probability of every outcome class per bin
# of the two partners' sizes and per bin of the collision speed, per charge, pooled over
# populations; the kernel tables a coagulation code can read (columns: README "Outcome maps").

rule outcomes:
    input:
        populations=expand(f"{RESULTS}/q~{{q}}/pop~{{i}}.h5", q=LABELS, i=POPULATIONS),
    output:
        sizes=f"{RESULTS}/outcomes/kernel_sizes.csv",
        speed=f"{RESULTS}/outcomes/kernel_speed.csv",
        png=report(f"{RESULTS}/figures/outcomes.png", caption="../report/outcomes.rst",
                   category="Outcome maps"),
        pdf=f"{RESULTS}/figures/outcomes.pdf",
    log:
        f"{LOGS}/outcomes.log",
    params:
        labels=LABELS,
        size_bins=ANALYSIS["outcomes"]["size_bins"],
        speed_bins=ANALYSIS["outcomes"]["speed_bins_d_per_tau"],
        min_events=ANALYSIS["outcomes"]["min_events"],
        dpi=FIGURES["dpi"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    conda:
        ENV
    script:
        "../scripts/outcomes.py"
