"""Rule `fig_structure`: structure of the grown agglomerates against size and time."""

from typing import Any

import pandas as pd

from pyhybrid import plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        tables = {lab: pd.read_csv(f) for lab, f in zip(p.labels, sm.input.tables, strict=True)}
        fits = {lab: pd.read_csv(f) for lab, f in zip(p.labels, sm.input.fits, strict=True)}
        plots.structure_figure(tables, fits, list(sm.output), dpi=p.dpi)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
