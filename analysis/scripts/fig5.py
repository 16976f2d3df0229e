"""Rule `fig5`: time evolution of the ASD."""

from typing import Any

import pandas as pd

from pyhybrid import analysis, plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        asds, means = {}, {}
        for lab, af, cf in zip(p.labels, sm.input.asd, sm.input.combined, strict=True):
            asds[lab] = analysis.asds_from_table(pd.read_csv(af))
            c = analysis.read_combined(cf)
            means[lab] = (c.times_yr, c.mean_size)
        plots.fig5_asd_evolution(asds, list(sm.output), means, dpi=p.dpi)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
