"""Rule `asd`: the pooled ASD of one charge at every output time -> q~{q}/asd.csv."""

from typing import Any

from pyhybrid import analysis
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    with logged(sm.log[0]):
        analysis.asd_table(analysis.read_combined(sm.input[0])).to_csv(sm.output[0], index=False)


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
