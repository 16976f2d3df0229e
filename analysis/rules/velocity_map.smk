# dv(tau_s1, tau_s2) of the configured relative-velocity model (physics spec, section 8).


rule velocity_map:
    output:
        f"{RESULTS}/velocity_map.h5",
    log:
        f"{LOGS}/velocity_map.log",
    params:
        model=KMC.relative_velocity,
        gas=KMC.to_dict()["gas"],
        tau_min_s=FIGURES["velocity_map"]["tau_min_s"],
        tau_max_s=FIGURES["velocity_map"]["tau_max_s"],
        n=FIGURES["velocity_map"]["n"],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    conda:
        ENV
    script:
        "../scripts/velocity_map.py"
