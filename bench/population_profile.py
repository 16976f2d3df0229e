"""Where the wall time of a finished population went (an analysis of a benchmark run, not a
test; README "Cost of a whole population").

Reads a population file of ``python -m pyhybrid evolve`` or of the workflow (or the
checkpoint ``<out>.ckpt`` of a run that has not ended: the population up to the time it was
written, ``pyhybrid.read_population(..., checkpoint=True)``) and prints, from
its event table (physics.md section 8; every event's ``wall_time`` is the wall-clock time of
its collision: the core and its Python wrapper) and its snapshots:

* the wall time up to each of ``--times`` [yr] (the sum of the events' wall times up to
  then; the run's total also holds the KMC bookkeeping and the checkpoints), and <M> =
  N / N_A [particles] and N_A then (after the last event up to that time; physics.md
  section 9);
* the times of the top-ups [yr] and the number of collisions ended by a cap;
* per bin of simulated time (``--bins`` equal bins): events, wall time [s], cost per
  simulated year [s/yr], and <M> and the largest agglomerate [particles] at the last
  snapshot in the bin;
* for the events after ``--after-yr``: the share of the wall time by outcome class
  (:mod:`pyhybrid.outcomes`) and by the size of the collision, N_DEM = the particles of the
  two agglomerates: events, wall time, resolved DEM steps, wall time per step [us] and steps
  per event.

    python bench/population_profile.py POP.h5 --after-yr 60
    python bench/population_profile.py POP.h5 --times 20 40 60 80 98 --json profile.json
"""

from __future__ import annotations

import argparse
import json
import sys
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

import pyhybrid as ph
from pyhybrid.analysis.paper_comparison import top_up_times_yr

SIZE_EDGES = (0, 50, 100, 200, 300, 400, 500, 10**9)  # N_DEM bins [particles]


def profile(path: str | Path, times: list[float], bins: int, after_yr: float) -> dict[str, Any]:
    """The tables of the module docstring as a dictionary (times in yr, walls in s)."""
    rec = ph.read_population(path, checkpoint=True)
    ev = rec.events
    t, wall = ev["time_yr"].to_numpy(), ev["wall_time"].to_numpy()
    steps = ev["steps"].to_numpy()
    n_dem = (ev["size_i"] + ev["size_j"]).to_numpy()
    if rec.is_checkpoint:  # its last events come after its last snapshot
        t_end = rec.end_time_yr
    else:
        t_end = float(rec.snapshot_times_yr[-1]) if len(rec.snapshot_times_yr) else float(t.max())
    snap_t = np.asarray(rec.snapshot_times_yr)
    out: dict[str, Any] = {"file": Path(path).name, "checkpoint": rec.is_checkpoint,
                           "t_end_yr": t_end, "events": len(ev),
                           "wall_s": float(wall.sum())}  # fmt: skip
    if rec.is_checkpoint:  # nothing is known past a checkpoint's time
        times = [x for x in times if x <= t_end]
    out["wall_to"] = [{"t_yr": x, "wall_s": float(wall[t <= x].sum())} for x in times]
    for row in out["wall_to"]:  # a time past the end of the run gives its end state
        sizes = rec.sizes_at(min(max(row["t_yr"], 0.0), rec.end_time_yr))
        row.update(mean_size=float(np.mean(sizes)), n_agglomerates=len(sizes))
    out["top_ups_yr"] = [float(x) for x in top_up_times_yr(rec)]
    out["capped"] = int((ev["capped"].to_numpy() > 0).sum())
    out["bins"] = []
    edges = np.linspace(0.0, t_end, bins + 1)
    for a, b in pairwise(edges):
        m = (t >= a) & ((t < b) | (b == edges[-1]))
        k = np.flatnonzero(snap_t <= b + 1e-9)
        sizes = rec.snapshots[k[-1]] if len(k) else rec.initial_sizes
        out["bins"].append({"from_yr": float(a), "to_yr": float(b), "events": int(m.sum()),
                            "wall_s": float(wall[m].sum()),
                            "s_per_yr": float(wall[m].sum() / (b - a)),
                            "mean_size": float(np.mean(sizes)),
                            "largest": int(np.max(sizes))})  # fmt: skip
    late = t > after_yr
    total = float(wall[late].sum())
    out["after_yr"], out["late_wall_s"], out["late_events"] = after_yr, total, int(late.sum())
    out["by_outcome"] = []
    for name in ev["outcome"].cat.categories:
        m = late & (ev["outcome"] == name).to_numpy()
        if m.any():
            out["by_outcome"].append({"outcome": str(name), "events": int(m.sum()),
                                      "wall_s": float(wall[m].sum()),
                                      "share": float(wall[m].sum() / total)})  # fmt: skip
    out["by_size"] = []
    for lo, hi in pairwise(SIZE_EDGES):
        m = late & (n_dem >= lo) & (n_dem < hi)
        if not m.any():
            continue
        n_steps = int(steps[m].sum())
        out["by_size"].append({"n_dem_from": lo, "n_dem_to": hi if hi < 10**9 else None,
                               "events": int(m.sum()), "wall_s": float(wall[m].sum()),
                               "share": float(wall[m].sum() / total), "steps": n_steps,
                               "us_per_step": 1e6 * float(wall[m].sum()) / n_steps
                               if n_steps else None,
                               "steps_per_event": n_steps / int(m.sum())})  # fmt: skip
    return out


def report(p: dict[str, Any]) -> str:
    kind = " (checkpoint: the run had not ended)" if p["checkpoint"] else ""
    lines = [f"{p['file']}{kind}: {p['events']} events to {p['t_end_yr']:g} yr, "
             f"{p['wall_s']:.0f} s of collisions"]  # fmt: skip
    lines += ["", "t [yr] | wall to t [s] | <M> | N_A", "---|---|---|---"]
    lines += [f"{r['t_yr']:g} | {r['wall_s']:.0f} | {r['mean_size']:.1f} | "
              f"{r['n_agglomerates']}" for r in p["wall_to"]]  # fmt: skip
    lines += ["", "top-ups at [yr]: " + (", ".join(f"{x:.1f}" for x in p["top_ups_yr"])
                                        or "none"),
              f"collisions ended by a cap: {p['capped']}"]  # fmt: skip
    lines += ["", "years | events | wall [s] | cost [s/yr] | <M> at the end | largest",
              "---|---|---|---|---|---"]  # fmt: skip
    lines += [f"{r['from_yr']:.0f}-{r['to_yr']:.0f} | {r['events']} | {r['wall_s']:.0f} | "
              f"{r['s_per_yr']:.1f} | {r['mean_size']:.1f} | {r['largest']}"
              for r in p["bins"]]  # fmt: skip
    lines += ["", f"after {p['after_yr']:g} yr: {p['late_events']} events, "
              f"{p['late_wall_s']:.0f} s", "", "outcome | events | wall [s] | share",
              "---|---|---|---"]  # fmt: skip
    lines += [f"{r['outcome']} | {r['events']} | {r['wall_s']:.0f} | {100 * r['share']:.0f} %"
              for r in p["by_outcome"]]  # fmt: skip
    lines += ["", "N_DEM | events | wall [s] | share | steps | us/step | steps/event",
              "---|---|---|---|---|---|---"]  # fmt: skip
    for r in p["by_size"]:
        hi = "" if r["n_dem_to"] is None else str(r["n_dem_to"])
        us = "-" if r["us_per_step"] is None else f"{r['us_per_step']:.1f}"
        lines.append(f"{r['n_dem_from']}-{hi} | {r['events']} | {r['wall_s']:.0f} | "
                     f"{100 * r['share']:.0f} % | {r['steps']} | {us} | "
                     f"{r['steps_per_event']:.0f}")  # fmt: skip
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("population", help="population file, or the checkpoint of a run")
    ap.add_argument("--times", type=float, nargs="+", default=[20, 40, 60, 80, 98],
                    help="wall time, <M> and N_A up to these simulated times [yr]")  # fmt: skip
    ap.add_argument("--bins", type=int, default=7, help="equal bins of simulated time")
    ap.add_argument("--after-yr", type=float, default=60.0,
                    help="outcome and size shares of the events after this time [yr]")
    ap.add_argument("--json", help="write the tables here")
    args = ap.parse_args(argv)
    if args.bins < 1:
        ap.error(f"--bins must be >= 1, got {args.bins}")
    try:
        p = profile(args.population, args.times, args.bins, args.after_yr)
    except (OSError, ValueError) as err:
        ap.error(str(err))
    print(report(p))
    if args.json:
        Path(args.json).write_text(json.dumps(p, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
