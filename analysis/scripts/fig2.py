"""Rule `fig2`: DEM steps per collision against N_DEM."""

from typing import Any

from pyhybrid import analysis, plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        data = {lab: analysis.read_combined(f).collisions
                for lab, f in zip(p.labels, sm.input.combined, strict=True)}  # fmt: skip
        plots.fig2_steps(data, list(sm.output), p.max_points, p.reference_slopes, p.seed,
                         dpi=p.dpi)  # fmt: skip


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
