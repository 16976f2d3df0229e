"""Rule `structure`: the structure of every agglomerate of a charge's populations at every
output time -> structure/structure_q~{q}.csv, and the fractal dimension at each time ->
structure/fractal_q~{q}.csv (units: pyhybrid.analysis.structure.STRUCTURE_COLUMNS)."""

from typing import Any

from pyhybrid.analysis.structure import fractal_fits, population_structure
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    with logged(sm.log[0]) as log:
        table = population_structure(list(sm.input))
        fits = fractal_fits(table, m_min=int(sm.params.m_min))
        table.to_csv(sm.output.table, index=False)
        fits.to_csv(sm.output.fits, index=False)
        last = fits.iloc[-1]
        log.info("%d agglomerate rows; at t = %.3g yr D_f = %.3f +- %.3f (%d agglomerates of "
                 ">= %d particles)", len(table), last["time_yr"], last["d_f"], last["d_f_err"],
                 last["n"], last["m_min"])  # fmt: skip


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
