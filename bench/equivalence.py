"""Equivalence study of the collision modes (not a test; architecture.md "Collision phases").

Grows a library of quiescent agglomerates from dimers by DEM collisions, draws collisions
from it like a growing population draws them (random pairs, the Ormel & Cuzzi relative
speed, random impact parameter and orientations), runs each collision in paper mode (with
and without freezing) and in the fast-mode variants (soft within the paper's freezing
distance, the default, or only inside the switch gap; each with the paper's step-size rule
and with ``dt_normal_speed``) with the same random numbers, and prints two-sample p-values
of the fragment number, the largest fragment mass and the energy dissipated, the paired
Wilcoxon p-value and the per-collision agreement rate, on all collisions and separately on
those where the bodies touch and on the pass-bys, and the wall-time ratios per size class,
all measured in this one run.

    python bench/equivalence.py --collisions 300 --max-size 100 --json equivalence.json
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
import warnings

import numpy as np

import pyhybrid as ph
from pyhybrid.validation import compare, grow_library


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--collisions", type=int, default=300)
    ap.add_argument("--max-size", type=int, default=100, help="largest library agglomerate")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--q", type=float, default=1.0, help="charge factor")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)

    warnings.filterwarnings("ignore", message="ks_2samp: Exact calculation unsuccessful")
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    library = grow_library(rng, args.max_size, args.q)
    sizes = np.array([x.size for x in library])
    print(
        f"library: {len(library)} agglomerates, sizes 1..{sizes.max()} "
        f"(median {np.median(sizes):.0f}), built in {time.perf_counter() - t0:.0f} s",
        flush=True,
    )
    p = ph.ContactParams()
    # the paper's midpoint step, and the resolved departure after t_r down to the refreeze gap
    paper_step = {"fast_dt_factor": 1.0, "fast_coulomb_every": 0, "fast_rigid_after_recede": False}
    modes = {
        "paper": ("paper", p),  # the paper's method: resolved DEM with freezing
        "no_freezing": ("paper", ph.ContactParams(freezing=False)),
        # fast mode, soft where paper mode is (within the freezing distance)
        "fast": ("fast", ph.ContactParams(fast_paper_thaw=True, dt_normal_speed=False,
                                          **paper_step)),  # fmt: skip
        "fast_normal_dt": ("fast", ph.ContactParams(fast_paper_thaw=True, dt_normal_speed=True,
                                                    **paper_step)),  # fmt: skip
        # fast mode soft only inside the switch gap
        "fast_gap": ("fast", ph.ContactParams(fast_paper_thaw=False, dt_normal_speed=False,
                                              **paper_step)),  # fmt: skip
        "fast_gap_normal_dt": ("fast", ph.ContactParams(**paper_step)),
        # the KMC default (ContactParams() in fast mode: step bounds x 2, Coulomb splitting,
        # rigid after t_r beyond the switch gap)
        "fast_default": ("fast", p),
    }

    def progress(k: int) -> None:
        if k % 10 == 0:
            print(
                f"  {k}/{args.collisions} collisions, {time.perf_counter() - t0:.0f} s", flush=True
            )

    cmp = compare(library, args.collisions, rng, modes, progress)
    edges = [2, 11, 31, 101]
    report = {
        "machine": {
            "platform": platform.platform(),
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "core_build_hash": ph.core_build_hash(),
        },
        "args": vars(args),
        "library_sizes": sizes.tolist(),
        "pair_sizes": cmp.sizes,
    }
    # "contact": the bodies touched in both modes; "no_contact": in neither (pass-bys)
    subsets = ("all", "contact", "no_contact")
    print(
        f"\n{'comparison':26s} {'subset':>10s} {'coll':>5s} {'agree':>6s} {'nfrag KS p':>10s} "
        f"{'largest KS p':>12s} {'E_diss KS p':>11s} {'Wilcoxon p':>10s} {'<E_diss> a':>10s} "
        f"{'rel diff':>9s}"
    )
    others = [m for m in modes if m != "paper"]
    for b in others:
        report[f"paper_vs_{b}"] = {w: cmp.tests("paper", b, w) for w in subsets}
        report[f"paper_vs_{b}"]["contact_agreement"] = cmp.contact_agreement("paper", b)
        for w in subsets:
            t = report[f"paper_vs_{b}"][w]
            print(
                f"{'paper vs ' + b:26s} {w:>10s} {t['collisions']:5.0f} {t['agreement']:6.3f} "
                f"{t['n_fragments_ks_p']:10.3g} {t['largest_ks_p']:12.3g} "
                f"{t['energy_dissipated_ks_p']:11.3g} {t['energy_dissipated_wilcoxon_p']:10.3g} "
                f"{t['energy_dissipated_mean_a']:10.4f} {t['energy_dissipated_rel_diff']:+9.3f}"
            )
    for a, b in [("paper", m) for m in others if m != "no_freezing"] + [
        ("no_freezing", "paper"),
        ("no_freezing", "fast"),
    ]:
        print(
            f"\n{'N total':>12s} {'subset':>10s} {'coll':>5s} {a + ' s':>14s} {b + ' s':>16s} "
            f"{'ratio':>8s}"
        )
        for w in subsets:
            rows = cmp.wall_ratios(a, b, edges, w)
            report[f"wall_ratio_{a}_over_{b}_{w}"] = rows
            for r in rows:
                print(
                    f"{r['N_from']:5d}-{r['N_to']:<6g} {w:>10s} {r['collisions']:5d} "
                    f"{r['wall_a_s']:14.2f} {r['wall_b_s']:16.2f} {r['ratio']:8.2f}"
                )
        total = sum(cmp.wall[a]) / sum(cmp.wall[b])
        report[f"wall_ratio_{a}_over_{b}_total"] = total
        print(f"all: {a}/{b} wall-time ratio {total:.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
