"""Rule `velocity_map`: dv(tau_s1, tau_s2) of the configured model -> velocity_map.h5."""

from typing import Any

from pyhybrid import analysis
from pyhybrid.kinetics import GasParams
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        gas = GasParams(**p.gas)
        tau_s, dv = analysis.velocity_grid(p.tau_min_s, p.tau_max_s, p.n, p.model, gas)
        marks = analysis.reference_stopping_times(gas)
        analysis.write_velocity_map(sm.output[0], tau_s, dv, p.model, marks)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
