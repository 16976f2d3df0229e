"""Rule `fig1`: relative-velocity map."""

from typing import Any

from pyhybrid import analysis, plots
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    with logged(sm.log[0]):
        tau_s, dv, model, marks = analysis.read_velocity_map(sm.input[0])
        plots.fig1_velocity_map(tau_s, dv, model, list(sm.output), marks, dpi=sm.params.dpi)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
