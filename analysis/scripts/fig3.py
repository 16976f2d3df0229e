"""Rule `fig3`: collisions against N_A at the end, per population."""

from typing import Any

from pyhybrid import analysis, plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        data = {lab: analysis.read_combined(f).summary
                for lab, f in zip(p.labels, sm.input.combined, strict=True)}  # fmt: skip
        plots.fig3_collisions(data, list(sm.output), dpi=p.dpi)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
