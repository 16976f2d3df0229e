"""Rule `fit_asd`: head power law and exponential tail of the ASD at the end time, with
bootstrap errors -> fits/asd_q~{q}.csv."""

from typing import Any

import pandas as pd

from pyhybrid import analysis
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    with logged(sm.log[0]) as log:
        c = analysis.read_combined(sm.input[0])
        k = len(c.output_times_yr) - 1  # the end time
        sizes, counts = c.count_matrix(k)
        p = sm.params
        fit = analysis.bootstrap_asd(
            sizes, counts, charge=c.charge, t_yr=float(c.output_times_yr[k]),
            head_min=p.head_min, head_max_mean_factor=p.head_max_mean_factor,
            tail_min_mean_factor=p.tail_min_mean_factor, tail_method=p.tail_method,
            min_tail_count=p.min_tail_count, n_boot=p.n_boot, seed=p.seed,
        )  # fmt: skip
        pd.DataFrame([fit.to_row()]).to_csv(sm.output[0], index=False)
        log.info("%s", fit)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
