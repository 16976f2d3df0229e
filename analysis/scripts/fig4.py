"""Rule `fig4`: collapsed mean size <M>(t)."""

from typing import Any

import pandas as pd

from pyhybrid import analysis, plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        means, fits = {}, {}
        for lab, cf, ff in zip(p.labels, sm.input.combined, sm.input.fits, strict=True):
            c = analysis.read_combined(cf)
            means[lab] = (c.times_yr, c.mean_size)
            fits[lab] = pd.read_csv(ff).iloc[0].to_dict()
        plots.fig4_convergence(means, fits, list(sm.output), dpi=p.dpi)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
