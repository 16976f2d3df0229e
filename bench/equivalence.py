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

With ``--population POP.h5`` the collisions are drawn instead from the final state of a
grown population by KMC rate (``replay_collisions.draw_pairs``; ``--min-particles`` for the
large ones), which is where the late stages of a run spend their time; ``--modes`` picks the
modes to run (paper mode without freezing is slow for large agglomerates).

    python bench/equivalence.py --collisions 300 --max-size 100 --json equivalence.json
    python bench/equivalence.py --population POP.h5 --min-particles 100 --modes fast_default
    python bench/equivalence.py --pool run1.json run2.json
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

import pyhybrid as ph
from pyhybrid.config import parse_config
from pyhybrid.validation import Comparison, compare, compare_pairs, grow_library

sys.path.insert(0, str(Path(__file__).resolve().parent))
from replay_collisions import draw_pairs  # noqa: E402


def all_modes() -> dict[str, tuple[str, ph.ContactParams]]:
    """Every collision mode this study can compare: name -> (collide mode, parameters)."""
    p = ph.ContactParams()
    # the paper's midpoint step, the resolved departure after t_r down to the refreeze gap,
    # and the relaxation by the contact laws alone
    paper_step = {"fast_dt_factor": 1.0, "fast_coulomb_every": 0, "fast_rigid_after_recede": False,
                  "fast_relax_rate": 0.0}  # fmt: skip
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
        # rigid after t_r beyond the switch gap, relaxation by the contact laws alone)
        "fast_default": ("fast", p),
        # on it, options not adopted: separated fragments damped at 1 / tau (README
        # "Collision modes"), the step rule x 3, velocity Verlet at the step rule x 2 and x 3
        "fast_relax": ("fast", replace(p, fast_relax_rate=1.0)),
        "fast_dt3": ("fast", replace(p, fast_dt_factor=3.0)),
        "fast_verlet": ("fast", replace(p, fast_verlet=True)),
        "fast_verlet3": ("fast", replace(p, fast_verlet=True, fast_dt_factor=3.0)),
    }
    return modes


MODE_NAMES = tuple(all_modes())
#: variants run only when asked for (--modes)
OPTIONS_NOT_ADOPTED = ("fast_dt3", "fast_verlet", "fast_relax")


def chosen_modes(names: list[str]) -> dict[str, tuple[str, ph.ContactParams]]:
    """The modes of ``names`` in their order in :func:`all_modes`, paper mode (the
    reference) always among them."""
    return {m: spec for m, spec in all_modes().items() if m == "paper" or m in names}


def pooled(paths: list[Path]) -> Comparison:
    """The collisions recorded in the ``--json`` files of earlier runs, in one Comparison;
    every file must hold the same modes."""
    cmp: Comparison | None = None
    for path in paths:
        rec = json.loads(path.read_text())
        if "collisions" not in rec:
            raise ValueError(f"{path} has no per-collision records")
        cols = rec["collisions"]
        if cmp is None:
            cmp = Comparison(tuple(cols))
        elif set(cols) != set(cmp.modes):
            raise ValueError(f"{path} holds the modes {sorted(cols)}, not {sorted(cmp.modes)}")
        cmp.sizes += [(int(a), int(b)) for a, b in rec["pair_sizes"]]
        for m, c in cols.items():
            steps = c.get("steps", [-1] * len(c["fragments"]))  # -1: not recorded
            for k, frags in enumerate(c["fragments"]):
                cmp.add(m, frags, c["energy_dissipated"][k], c["wall_s"][k], steps[k],
                        c["touched"][k])  # fmt: skip
    if cmp is None:
        raise ValueError("no file to pool")
    return cmp


def report_comparison(cmp: Comparison, report: dict, json_path: str | None) -> None:
    """Print (and with ``json_path`` write) the tests of every mode against paper mode and
    the wall-time ratios per size class."""
    modes = list(cmp.modes)
    edges = [2, 11, 31, 101]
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
    ratios = [("paper", m) for m in others if m != "no_freezing"]
    if "no_freezing" in modes:
        ratios += [("no_freezing", "paper")] + [("no_freezing", "fast")] * ("fast" in modes)
    for a, b in ratios:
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
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(report, fh, indent=1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--collisions", type=int, default=300)
    ap.add_argument("--max-size", type=int, default=100, help="largest library agglomerate")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--q", type=float, default=1.0, help="charge factor")
    ap.add_argument("--population", type=Path,
                    help="draw the collisions from this population file's final state instead")
    ap.add_argument("--min-particles", type=int, default=0,
                    help="with --population: only pairs of at least this many particles")
    ap.add_argument("--modes", nargs="+", choices=MODE_NAMES,
                    default=[m for m in MODE_NAMES if not m.startswith(OPTIONS_NOT_ADOPTED)],
                    help="modes to run; paper mode (the reference) is always among them")
    ap.add_argument("--pool", type=Path, nargs="+",
                    help="compare the collisions recorded in these --json files of earlier "
                         "runs instead of running any")  # fmt: skip
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    if args.collisions < 1:
        ap.error(f"--collisions must be >= 1, got {args.collisions}")

    warnings.filterwarnings("ignore", message="ks_2samp: Exact calculation unsuccessful")
    machine = {"platform": platform.platform(), "python": sys.version.split()[0],
               "numpy": np.__version__, "core_build_hash": ph.core_build_hash()}  # fmt: skip
    if args.pool:
        try:
            cmp = pooled(args.pool)
        except (OSError, ValueError, KeyError) as err:
            ap.error(f"--pool: {err}")
        print(f"{len(cmp.sizes)} collisions pooled from {len(args.pool)} runs")
        report_comparison(cmp, {"machine": machine, "pooled": [str(x) for x in args.pool],
                                "pair_sizes": cmp.sizes}, args.json)  # fmt: skip
        return 0

    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    pairs: list[tuple[int, int, float]] = []
    if args.population:
        rec = ph.read_population(args.population)
        library = rec.final_state()
        try:
            pairs = draw_pairs(library, parse_config(rec.config), args.collisions, rng,
                               args.min_particles)  # fmt: skip
        except ValueError as err:
            ap.error(str(err))
        source = f"{args.population}: t = {rec.end_time_yr:g} yr"
    else:
        library = grow_library(rng, args.max_size, args.q)
        source = f"library built in {time.perf_counter() - t0:.0f} s"
    sizes = np.array([x.size for x in library])
    print(f"{len(library)} agglomerates, sizes 1..{sizes.max()} (median {np.median(sizes):.0f}); "
          f"{source}", flush=True)  # fmt: skip
    modes = chosen_modes(args.modes)

    def progress(k: int) -> None:
        if k % 10 == 0:
            print(
                f"  {k}/{args.collisions} collisions, {time.perf_counter() - t0:.0f} s", flush=True
            )

    cmp = (compare_pairs(library, pairs, modes, args.seed, progress) if args.population
           else compare(library, args.collisions, rng, modes, progress))  # fmt: skip
    report = {
        "machine": machine,
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "library_sizes": sizes.tolist(),
        "pair_sizes": cmp.sizes,
        # per collision and mode, to pool runs (--pool)
        "collisions": {m: {"fragments": cmp.outcomes[m], "energy_dissipated": cmp.dissipated[m],
                           "touched": cmp.touched[m], "wall_s": cmp.wall[m],
                           "steps": cmp.steps[m]}
                       for m in modes},  # fmt: skip
    }
    report_comparison(cmp, report, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
