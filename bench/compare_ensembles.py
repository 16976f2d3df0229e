"""Compare two ensembles of populations, e.g. the same config run in fast and in paper
collision mode (not a test; README "Collision modes").

For every charge present in both results directories, the mean agglomerate size <M> of each
population at the given times (per-population size lists, physics.md section 9) is compared
between the two ensembles with the two-sample Kolmogorov-Smirnov and Mann-Whitney tests;
populations are independent, so these are exact two-sample comparisons.

    snakemake --cores 2                                        # results/ (config default)
    snakemake --cores 2 --configfile other.yaml                # e.g. results_paper/
    python bench/compare_ensembles.py results results_paper --times 5 10
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy import stats

import pyhybrid as ph


def mean_sizes(directory: Path, times: list[float]) -> dict[str, np.ndarray]:
    """Charge directory name -> (populations, times) array of <M> [monomers]."""
    out = {}
    for qdir in sorted(directory.glob("q~*")):
        rows = []
        for f in sorted(qdir.glob("pop~*.h5")):
            rec = ph.read_population(f)
            rows.append([rec.sizes_at(t).mean() for t in times])
        if rows:
            out[qdir.name] = np.array(rows)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("a", type=Path, help="results directory of the first ensemble")
    ap.add_argument("b", type=Path, help="results directory of the second ensemble")
    ap.add_argument("--times", type=float, nargs="+", default=[5.0, 10.0], help="[yr]")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    for d in (args.a, args.b):
        if not d.is_dir():
            ap.error(f"{d} is not a directory")
    ma, mb = mean_sizes(args.a, args.times), mean_sizes(args.b, args.times)
    common = sorted(set(ma) & set(mb))
    if not common:
        ap.error(f"no charge directory (q~*) with populations in both {args.a} and {args.b}")
    print(
        f"{'charge':8s} {'t [yr]':>6s} {'pops':>9s} {'<M> ' + args.a.name:>18s} "
        f"{'<M> ' + args.b.name:>18s} {'KS p':>7s} {'MW p':>7s}"
    )
    report = []
    for q in common:
        for k, t in enumerate(args.times):
            x, y = ma[q][:, k], mb[q][:, k]
            ks = float(stats.ks_2samp(x, y).pvalue)
            mw = float(stats.mannwhitneyu(x, y).pvalue)
            se = [float(v.std(ddof=1) / np.sqrt(v.size)) for v in (x, y)]
            report.append(
                {
                    "charge": q,
                    "t_yr": t,
                    "n": [x.size, y.size],
                    "mean": [x.mean(), y.mean()],
                    "se": se,
                    "ks_p": ks,
                    "mw_p": mw,
                }  # fmt: skip
            )
            print(
                f"{q:8s} {t:6.1f} {x.size:4d}/{y.size:<4d} {x.mean():10.3f} +- {se[0]:5.3f} "
                f"{y.mean():10.3f} +- {se[1]:5.3f} {ks:7.3f} {mw:7.3f}"
            )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(report, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
