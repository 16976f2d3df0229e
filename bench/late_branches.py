"""Late-stage equivalence of collision-mode variants by branching from a grown population
(not a test; README "Collision modes", issue "a paper-parameter population in under 30
minutes").

The population studies of ``compare_ensembles.py`` start from dimers, so they reach the late
stages (agglomerates of hundreds of particles, where a 98-yr population spends most of its
time) only with whole 98-yr populations per variant.  This study starts every run from the
same grown state instead: the final state of a population file (its agglomerates, its time
t0, its N_A,init, its volume) is evolved on to t0 + ``--years`` in each variant with
``--branches`` KMC random streams (branch b of every variant draws from the same seed).  The
branches are independent samples of the late-stage growth given the start, and their spread
is the KMC noise over the window, so a variant's effect on late growth shows at the cost of
a window rather than of a whole run.  They are compared with ``compare_ensembles``'s
protocol, the branches taking the place of the populations: <M>(t), N_A(t), the events and
the touching collisions up to t at every ``--times``, the top-ups in the window and the time
of the first, and the pooled final sizes (KS distance and tail M*, permutation p over
branches); Mann-Whitney and KS p-values with Holm's correction, differences with 95 %
bootstrap intervals, Hedges' g, the detectable difference, the wall-time ratio.

Each branch is a population file ``ROOT/<variant>/q~<q>/pop~<b>.h5`` (the package's format,
with ``branch_of``, ``branch_start_yr`` and ``branch_seed`` in its attributes), written
atomically when the branch ends; a rerun keeps the finished branches and runs the others
(a killed run loses only the branches in progress).

    python bench/late_branches.py run runs/br30 POP.h5 --years 20 --branches 6 \\
        --variants fast_slider2 fast_dt3 --jobs 2
    python bench/late_branches.py compare runs/br30 --reference fast_slider2 --json br30.json
    python bench/late_branches.py run runs/brq --quick          # seconds, for the tests
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import pyhybrid as ph
from pyhybrid.config import parse_config
from pyhybrid.kmc import (
    YEAR_TAU,
    Population,
    make_backend,
    make_kernel,
    provenance,
    write_result,
)
from pyhybrid.workflow import charge_labels

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare_ensembles import (  # noqa: E402
    VARIANTS,
    compare_ensembles,
    ensemble,
    print_comparison,
    run_pool,
    variant_config,
    write_results,
)
from replay_collisions import generate  # noqa: E402


def branch(start: Path, variant: str, index: int, seed: int, years: float,
           n_outputs: int, out: Path) -> float:  # fmt: skip
    """Evolve the final state of population file ``start`` for ``years`` in ``variant``
    with the random stream seeded (seed, index) and write the result to ``out``; returns
    the wall time [s]."""
    rec = ph.read_population(start)
    config = variant_config(parse_config(rec.config), variant)
    charge = float(rec.attrs["charge"])
    t0 = rec.end_time_yr * YEAR_TAU
    t_end = t0 + years * YEAR_TAU
    times = np.linspace(t0, t_end, n_outputs + 1)[1:]
    pop = Population(rec.final_state(), rng=np.random.default_rng([seed, index]),
                     kernel=make_kernel(config), backend=make_backend(config),
                     gas=config.gas, n_init=config.n_dimers, top_up=config.top_up,
                     output_times_tau=times)  # fmt: skip
    pop.time = t0
    prov = {**provenance(config, charge, index), "seed_entropy": [seed, index],
            "branch_of": str(start), "branch_of_core_build_hash": rec.attrs["core_build_hash"],
            "branch_start_yr": rec.end_time_yr, "branch_seed": seed}  # fmt: skip
    w0 = time.perf_counter()
    pop.run(t_end)
    wall = time.perf_counter() - w0
    out.parent.mkdir(parents=True, exist_ok=True)
    write_result(out, pop, prov, wall, 0)
    return wall


def _branch_job(job: tuple[Path, str, int, int, float, int, Path]) -> tuple[Path, float]:
    return job[-1], branch(*job)


def run_branches(root: Path, start: Path, variants: Sequence[str], branches: int, seed: int,
                 years: float, n_outputs: int, jobs: int) -> None:  # fmt: skip
    """Every missing branch of every variant, the variants interleaved so that a partial
    run has branches of each."""
    label = next(iter(charge_labels([float(ph.read_population(start).attrs["charge"])])))
    todo = [(start, v, b, seed, years, n_outputs, root / v / f"q~{label}" / f"pop~{b}.h5")
            for b in range(branches) for v in variants]  # fmt: skip
    todo = [job for job in todo if not job[-1].exists()]
    run_pool(_branch_job, todo, jobs, "branches")


def compare(root: Path, reference: str, variants: Sequence[str] | None,
            times: Sequence[float] | None, seed: int) -> dict[str, Any]:  # fmt: skip
    """Each variant's branches against the reference's (``compare_ensembles``'s protocol)."""
    names = variants or sorted(p.name for p in root.iterdir() if p.is_dir() and p.name != reference)
    files = sorted((root / reference).glob("q~*/pop~*.h5"))
    if not files:
        raise SystemExit(f"late_branches.py: no branches of {reference} in {root}")
    if not times:  # quarters of the window (ensemble's default would be of [0, t_end])
        first = ph.read_population(files[0])
        t0, t1 = float(first.attrs["branch_start_yr"]), first.end_time_yr
        times = [t0 + (t1 - t0) * k / 4 for k in (1, 2, 3, 4)]
    ref = ensemble(root / reference, times)
    results = {}
    for name in names:
        results[name] = compare_ensembles(ref, ensemble(root / name, times), seed)
        print_comparison(name, results[name], reference)
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = ap.add_subparsers(dest="command", required=True)
    rn = sub.add_parser("run", help="run the branches, then compare")
    rn.add_argument("root", type=Path, help="directory of the branches")
    rn.add_argument("start", type=Path, nargs="?", help="population file to branch from")
    rn.add_argument("--variants", nargs="+", choices=list(VARIANTS),
                    default=["fast_slider2", "fast_dt3"],
                    help="the first is the reference (default: fast_slider2, the fast-mode "
                         "default before fast_relax_rate, against the step rule x 3 on it)")
    rn.add_argument("--branches", type=int, default=6, help="per variant")
    rn.add_argument("--years", type=float, default=20.0, help="length of the window [yr]")
    rn.add_argument("--outputs", type=int, default=20, help="output times in the window")
    rn.add_argument("--seed", type=int, default=1, help="KMC seed of the branches")
    rn.add_argument("--jobs", type=int, default=1, help="branches run in parallel")
    rn.add_argument("--quick", action="store_true",
                    help="branch a 12-dimer, 2-yr population for 1 yr, 2 branches per variant")
    cp = sub.add_parser("compare", help="compare the branches there")
    cp.add_argument("root", type=Path)
    for p in (rn, cp):
        p.add_argument("--times", type=float, nargs="+",
                       help="comparison times [yr] (default: quarters of the window)")
        p.add_argument("--json", help="write the comparison here")
    cp.add_argument("--reference", default="fast_slider2", choices=list(VARIANTS))
    cp.add_argument("--variants", nargs="+", choices=list(VARIANTS))
    cp.add_argument("--stats-seed", type=int, default=1, help="bootstrap and permutation seed")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", message="ks_2samp: Exact calculation unsuccessful")

    if args.command == "run":
        for name, value in (("--branches", args.branches), ("--outputs", args.outputs)):
            if value < 1:
                ap.error(f"{name} must be >= 1, got {value}")
        if not args.years > 0 or not math.isfinite(args.years):
            ap.error(f"--years must be positive, got {args.years}")
        if len(set(args.variants)) < 2:
            ap.error("give at least two different --variants (the first is the reference)")
        with tempfile.TemporaryDirectory() as tmp:
            start = args.start
            if args.quick:
                start = generate(12, 2.0, 1.1, 1, Path(tmp) / "start.h5")
                args.branches, args.years, args.outputs = 2, 1.0, 2
            elif start is None or not start.is_file():
                ap.error(f"give the population file to branch from (got {start})")
            run_branches(args.root, start, args.variants, args.branches, args.seed,
                         args.years, args.outputs, max(1, args.jobs))  # fmt: skip
        results = compare(args.root, args.variants[0], args.variants[1:], args.times, 1)
    else:
        if not args.root.is_dir():
            ap.error(f"{args.root} is not a directory")
        results = compare(args.root, args.reference, args.variants, args.times,
                          args.stats_seed)  # fmt: skip
    if args.json:
        write_results(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
