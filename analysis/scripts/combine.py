"""Rule `combine`: the populations of one charge at common times -> combined.h5."""

from typing import Any

from pyhybrid import analysis
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    with logged(sm.log[0]) as log:
        c = analysis.combine_files(list(sm.input), sm.params.output_times_yr, sm.params.n_times)
        analysis.write_combined(sm.output[0], c)
        log.info("q = %g: %d populations, <M>(t_end) = %.4g", c.charge, c.populations.size,
                 c.mean_size[-1])  # fmt: skip


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
