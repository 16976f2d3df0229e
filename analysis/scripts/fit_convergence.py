"""Rule `fit_convergence`: <M>(t) fit with bootstrap errors -> fits/convergence_q~{q}.csv."""

from typing import Any

import pandas as pd

from pyhybrid import analysis
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    with logged(sm.log[0]) as log:
        c = analysis.read_combined(sm.input[0])
        fit = analysis.bootstrap_convergence(
            c.times_yr, c.n_particles, c.n_agglomerates, charge=c.charge,
            n_boot=sm.params.n_boot, seed=sm.params.seed, t_min_yr=sm.params.t_min_yr,
            t_max_yr=sm.params.t_max_yr,
        )  # fmt: skip
        pd.DataFrame([fit.to_row()]).to_csv(sm.output[0], index=False)
        log.info("%s", fit)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
