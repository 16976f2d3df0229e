"""Rule `table2`: Table 2 (CSV and Markdown) from the per-charge fits."""

from typing import Any

import pandas as pd

from pyhybrid import analysis
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]):
        conv = pd.concat([pd.read_csv(f) for f in sm.input.convergence], ignore_index=True)
        asd = pd.concat([pd.read_csv(f) for f in sm.input.asd], ignore_index=True)
        df = analysis.table2(conv, asd, p.meta)
        df.to_csv(sm.output.csv, index=False)
        with open(sm.output.md, "w") as fh:
            fh.write(analysis.table2_markdown(df, analysis.table2_note(p.meta)))


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
