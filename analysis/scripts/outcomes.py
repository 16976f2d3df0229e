"""Rule `outcomes`: outcome class probabilities per size and speed bin of every charge ->
outcomes/kernel_sizes.csv, outcomes/kernel_speed.csv and figures/outcomes.{png,pdf}."""

from typing import Any

from pyhybrid.analysis import outcomes as oc
from pyhybrid.workflow import logged


def main(sm: Any) -> None:
    p = sm.params
    with logged(sm.log[0]) as log:
        groups = oc.group_by_charge(sm.input.populations)
        if list(groups) != list(p.labels):
            raise ValueError(f"population files of the charges {list(groups)}, configured "
                             f"{list(p.labels)}")  # fmt: skip
        maps = [oc.outcome_maps(recs, p.size_bins, p.speed_bins) for recs in groups.values()]
        for m in maps:
            log.info("%s", m.summary())
        oc.write_outcomes(maps, sm.output.sizes, sm.output.speed, [sm.output.png, sm.output.pdf],
                          min_events=p.min_events, dpi=p.dpi)  # fmt: skip


main(snakemake)  # type: ignore[name-defined]  # noqa: F821 (set by Snakemake)
