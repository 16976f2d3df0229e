"""Rule `fig6`: rescaled ASDs at the end time."""

from typing import Any

import pandas as pd

from pyhybrid import analysis, plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        asds, fits = {}, {}
        t_end = None
        for lab, af, ff in zip(p.labels, sm.input.asd, sm.input.fits, strict=True):
            t_end, asds[lab] = analysis.asds_from_table(pd.read_csv(af))[-1]
            fits[lab] = pd.read_csv(ff).iloc[0].to_dict()
        plots.fig6_rescaled_asd(asds, fits, list(sm.output), t_yr=t_end, dpi=p.dpi)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
