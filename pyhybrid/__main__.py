"""Command-line interface: ``python -m pyhybrid <command>``.

Commands
--------
demo
    One collision of two neutral dimers at the paper's relative velocity; prints the outcome.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np


def _demo(args: argparse.Namespace) -> int:
    from . import collide, dimer

    rng = np.random.default_rng(args.seed)
    a, b = dimer(args.q), dimer(args.q)
    res = collide(a, b, args.v, rng=rng)
    s = res.stats
    print(f"collision of two dimers, q = {args.q} q_ref, v = {args.v} d/tau, seed {args.seed}")
    print(f"  impact parameter b = {s['impact_parameter']:.4f} d, v_init = {s['v_init']:.4f} d/tau")
    print(f"  outcome sizes: {sorted((f.size for f in res.fragments), reverse=True)}")
    print(f"  {s['steps']} DEM steps, {s['simulated_time']:.3f} tau simulated, "
          f"{s['wall_time'] * 1e3:.1f} ms wall")  # fmt: skip
    print(f"  energy dissipated: {s['energy_dissipated']:.5f} m d^2/tau^2")
    if args.json:
        keep = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in s.items()}
        print(json.dumps(keep, indent=1))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m pyhybrid", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="one dimer-dimer collision")
    demo.add_argument("--q", type=float, default=1.0, help="charge factor q/q_ref (default 1)")
    demo.add_argument("--v", type=float, default=1.111, help="relative speed [d/tau]")
    demo.add_argument("--seed", type=int, default=1)
    demo.add_argument("--json", action="store_true", help="also print all diagnostics")
    demo.set_defaults(func=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
