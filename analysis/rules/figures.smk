# Figures 1-6 of the paper (PNG for the report, PDF for print); one rule per figure.


rule fig1:
    input:
        f"{RESULTS}/velocity_map.h5",
    output:
        png=report(f"{RESULTS}/figures/fig1.png", caption="../report/fig1.rst",
                   category="Figures", labels={"figure": "1 relative velocities"}),
        pdf=f"{RESULTS}/figures/fig1.pdf",
    log:
        f"{LOGS}/figures/fig1.log",
    params:
        dpi=FIGURES["dpi"],
    conda:
        ENV
    script:
        "../scripts/fig1.py"


rule fig2:
    input:
        combined=per_charge(f"{RESULTS}/q~{{q}}/combined.h5"),
    output:
        png=report(f"{RESULTS}/figures/fig2.png", caption="../report/fig2.rst",
                   category="Figures", labels={"figure": "2 DEM steps"}),
        pdf=f"{RESULTS}/figures/fig2.pdf",
    log:
        f"{LOGS}/figures/fig2.log",
    params:
        labels=LABELS,
        dpi=FIGURES["dpi"],
        max_points=FIGURES["fig2_max_points"],
        reference_slopes=FIGURES["fig2_reference_slopes"],
        seed=ANALYSIS["seed"],
    conda:
        ENV
    script:
        "../scripts/fig2.py"


rule fig3:
    input:
        combined=per_charge(f"{RESULTS}/q~{{q}}/combined.h5"),
    output:
        png=report(f"{RESULTS}/figures/fig3.png", caption="../report/fig3.rst",
                   category="Figures", labels={"figure": "3 collisions"}),
        pdf=f"{RESULTS}/figures/fig3.pdf",
    log:
        f"{LOGS}/figures/fig3.log",
    params:
        labels=LABELS,
        dpi=FIGURES["dpi"],
    conda:
        ENV
    script:
        "../scripts/fig3.py"


rule fig4:
    input:
        combined=per_charge(f"{RESULTS}/q~{{q}}/combined.h5"),
        fits=per_charge(f"{RESULTS}/fits/convergence_q~{{q}}.csv"),
    output:
        png=report(f"{RESULTS}/figures/fig4.png", caption="../report/fig4.rst",
                   category="Figures", labels={"figure": "4 mean size"}),
        pdf=f"{RESULTS}/figures/fig4.pdf",
    log:
        f"{LOGS}/figures/fig4.log",
    params:
        labels=LABELS,
        dpi=FIGURES["dpi"],
    conda:
        ENV
    script:
        "../scripts/fig4.py"


rule fig5:
    input:
        asd=per_charge(f"{RESULTS}/q~{{q}}/asd.csv"),
        combined=per_charge(f"{RESULTS}/q~{{q}}/combined.h5"),
    output:
        png=report(f"{RESULTS}/figures/fig5.png", caption="../report/fig5.rst",
                   category="Figures", labels={"figure": "5 ASD evolution"}),
        pdf=f"{RESULTS}/figures/fig5.pdf",
    log:
        f"{LOGS}/figures/fig5.log",
    params:
        labels=LABELS,
        dpi=FIGURES["dpi"],
    conda:
        ENV
    script:
        "../scripts/fig5.py"


rule fig6:
    input:
        asd=per_charge(f"{RESULTS}/q~{{q}}/asd.csv"),
        fits=per_charge(f"{RESULTS}/fits/asd_q~{{q}}.csv"),
    output:
        png=report(f"{RESULTS}/figures/fig6.png", caption="../report/fig6.rst",
                   category="Figures", labels={"figure": "6 rescaled ASD"}),
        pdf=f"{RESULTS}/figures/fig6.pdf",
    log:
        f"{LOGS}/figures/fig6.log",
    params:
        labels=LABELS,
        dpi=FIGURES["dpi"],
    conda:
        ENV
    script:
        "../scripts/fig6.py"
