"""Cost of one collision with the resolved DEM ("paper" mode) against agglomerate size.

A benchmark, not a test (pytest never collects it): for each size N it collides a few pairs
of equal-size agglomerates built by :func:`pyhybrid.aggregation.ballistic_agglomerate` and
measures

- DEM steps per second and wall time per step and per collision;
- Coulomb pair evaluations per second, counted as ``steps * 2 * P`` with
  ``P = N_tot (N_tot - 1) / 2`` the pairs of the ``N_tot = 2 N`` particles (two force
  evaluations per explicit midpoint step, physics.md sections 4-5);
- the cost of one force evaluation of the same particles on its own (through the core's
  force routine), so that ``step / (2 eval)`` shows what the rest of a step costs (candidate
  list, contact bookkeeping, fragments);
- ratios measured in the same run: time per step between consecutive sizes against the O(N^2)
  expectation (the ratio of their pair counts), and the cost per pair evaluation of every
  size relative to the largest one.

Collisions follow physics.md section 7: impact parameter b = b_max sqrt(u) and two random
orientations from the generator, d_init = 10 x the larger extent (Table 1).  The free speed v
defaults to the size-appropriate rms turbulent relative speed of physics.md section 8
(``oc07_intermediate`` for two agglomerates of the measured mass and radius of gyration: 1.111
d/tau for two dimers, the paper's dimer-dimer speed); ``--v 1.111`` fixes it instead.

Large sizes are capped with ``max_steps`` so that the whole run stays within a few minutes on
a laptop: by default each collision may spend about ``--pair-step-budget`` pair-steps
(``steps * P``), which leaves the small sizes uncapped.  A capped collision is reported as
such: its steps per second and cost per step are valid measurements, its wall time is a lower
bound for the full collision, and the ``progress`` column (simulated time over the free-flight
time d_init / v_init) shows how far it got.  The core is single-threaded, so the number of
cores only matters for what else runs on the machine.

Ballistic agglomerates start out of many-body equilibrium (see
:func:`~pyhybrid.aggregation.ballistic_agglomerate`): they rattle during the approach, so the
time step set by the fastest candidate contact (section 5) stays below dt_max (the ``<dt>``
column), and capped runs end with many transient fragments (contacts that are open at that
moment; in the JSON record).  The cost per step does not depend on this.  The number of steps
per collision does: relaxed agglomerates would need fewer.

Usage::

    python bench/collision_cost.py [--json PATH] [--sizes 2,10,50,100,200,500]
                                   [--collisions K] [--seed S] [--max-steps M]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import sys
import time
from typing import Any

import numpy as np

import pyhybrid as ph
from pyhybrid import core
from pyhybrid.aggregation import ballistic_agglomerate
from pyhybrid.kinetics import relative_velocity_intermediate, stokes_number, stopping_time

DIMER_SPEED = 1.111  #: rms relative speed of two dimers, oc07_intermediate [d/tau] (section 8)
DEFAULT_SIZES = (2, 10, 50, 100, 200, 500)
DEFAULT_PAIR_STEP_BUDGET = 1e9  #: steps * P allowed per collision by the automatic cap


def _sizes(text: str) -> list[int]:
    try:
        sizes = [int(s) for s in text.split(",") if s.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--sizes must be integers, got {text!r}") from exc
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"--sizes must be integers >= 1, got {text!r}")
    return sizes


def _speed(text: str) -> str | float:
    if text == "oc07":
        return text
    try:
        v = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--v must be 'oc07' or a speed, got {text!r}") from exc
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"--v must be positive, got {text!r}")
    return v


def _nonneg_int(text: str) -> int:
    k = int(text)
    if k < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return k


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--json", metavar="PATH", help="write the full record to this JSON file")
    p.add_argument("--sizes", type=_sizes, default=list(DEFAULT_SIZES),
                   help="particles per agglomerate, comma-separated (default: "
                        + ",".join(map(str, DEFAULT_SIZES)) + ")")  # fmt: skip
    p.add_argument("--collisions", type=_nonneg_int, default=3, metavar="K",
                   help="collisions per size (default %(default)s)")  # fmt: skip
    p.add_argument("--seed", type=int, default=1, metavar="S", help="base seed (default 1)")
    p.add_argument("--max-steps", type=_nonneg_int, default=None, metavar="M",
                   help="cap every collision at M steps (0: never cap); default: automatic, "
                        "about --pair-step-budget pair-steps per collision")  # fmt: skip
    p.add_argument("--pair-step-budget", type=float, default=DEFAULT_PAIR_STEP_BUDGET,
                   help="steps * pairs per collision for the automatic cap "
                        "(default %(default)g)")  # fmt: skip
    p.add_argument("--q", type=float, default=1.0, help="charge factor (default 1.0)")
    p.add_argument("--v", type=_speed, default="oc07",
                   help="free relative speed [d/tau] or 'oc07' for the size-appropriate "
                        "oc07_intermediate rms speed (default)")  # fmt: skip
    p.add_argument(
        "--d-init-factor",
        type=float,
        default=ph.ContactParams().d_init_factor,
        help="initial distance / larger extent (default: Table 1, %(default)g)",
    )
    args = p.parse_args(argv)
    if args.collisions < 1:
        p.error("--collisions must be >= 1")
    return args


def speed_for(a: ph.Agglomerate, b: ph.Agglomerate) -> float:
    """oc07_intermediate rms relative speed of two agglomerates (physics.md section 8)."""
    st = [stokes_number(stopping_time(x.size, x.gyration_radius)) for x in (a, b)]
    return float(relative_velocity_intermediate(st[0], st[1]))


def step_cap(n_total: int, args: argparse.Namespace) -> int:
    """max_steps for one collision of n_total particles (0: uncapped)."""
    if args.max_steps is not None:
        return int(args.max_steps)
    pairs = n_total * (n_total - 1) // 2
    cap = int(args.pair_step_budget / max(pairs, 1))
    return 0 if cap >= 1_000_000 else max(cap, 100)


def _forces_state(a: ph.Agglomerate, b: ph.Agglomerate) -> core.State:
    """a and b side by side (not touching), at rest, with their internal contacts."""
    shift = np.array([a.extent + b.extent + 1.0, 0.0, 0.0])
    pos = np.concatenate([a.positions, b.positions + shift])
    pairs = np.concatenate([a.contacts, b.contacts + a.size]).astype(np.int32)
    return core.State.make(pos, np.zeros_like(pos), np.zeros_like(pos),
                           np.concatenate([a.charges, b.charges]), pairs,
                           np.concatenate([a.springs, b.springs]))  # fmt: skip


def _time_forces(state: core.State, params: ph.ContactParams, min_time: float = 0.05,
                 repeats: int = 5) -> float:  # fmt: skip
    """Seconds per call of the core's force routine: best of ``repeats`` timed blocks of at
    least ``min_time`` each (the minimum is the least disturbed by other processes)."""
    core.forces(params, state)  # warm-up
    reps = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(reps):
            core.forces(params, state)
        if time.perf_counter() - t0 >= min_time:
            break
        reps *= 2
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(reps):
            core.forces(params, state)
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def force_eval_time(a: ph.Agglomerate, b: ph.Agglomerate, params: ph.ContactParams,
                    overhead: float) -> float:  # fmt: skip
    """Seconds per force evaluation (Coulomb over all pairs + internal contacts) of a and b
    side by side, through the core's force routine, less its per-call overhead (measured on
    two monomers); NaN when the result is not larger than that overhead."""
    net = _time_forces(_forces_state(a, b), params) - overhead
    return net if net > overhead else math.nan


def call_overhead(params: ph.ContactParams) -> float:
    """Seconds per call of the core's force routine on two monomers (wrapper overhead)."""
    return _time_forces(_forces_state(ph.monomer(1.0, 1), ph.monomer(1.0, -1)), params)


def run_size(n: int, args: argparse.Namespace, params: ph.ContactParams,
             overhead: float) -> dict[str, Any]:  # fmt: skip
    rng = np.random.default_rng(np.random.SeedSequence([args.seed, n]))
    n_total = 2 * n
    pairs = n_total * (n_total - 1) // 2
    cap = step_cap(n_total, args)
    runs: list[dict[str, Any]] = []
    eval_times = []
    for k in range(args.collisions):
        a = ballistic_agglomerate(n, args.q, rng)
        b = ballistic_agglomerate(n, args.q, rng)
        v = speed_for(a, b) if args.v == "oc07" else float(args.v)
        if k == 0:
            eval_times.append(force_eval_time(a, b, params, overhead))
        t0 = time.perf_counter()
        try:
            res = ph.collide(a, b, v, rng=rng, params=params, max_steps=cap)
        except ph.NoCollision as exc:
            runs.append({"collision": k, "v": v, "skipped": str(exc)})
            continue
        total = time.perf_counter() - t0
        s = res.stats
        runs.append({
            "collision": k,
            "v": v,
            "impact_parameter": s["impact_parameter"],
            "steps": s["steps"],
            "simulated_time": s["simulated_time"],
            "core_wall_time": s["wall_time"],
            "call_wall_time": total,
            "capped": {0: "no", 1: "t_cap", 2: "max_steps"}[s["capped"]],
            "max_steps": cap,
            "first_contact": bool(np.isfinite(s["first_contact_time"])),
            "fragments": len(res.fragments),
            "dt_mean": s["simulated_time"] / max(s["steps"], 1),
            "dt_min": s["dt_min"],
            "progress": s["simulated_time"] / (s["d_init"] / s["v_init"]),
        })  # fmt: skip
    done = [r for r in runs if "steps" in r]
    steps = sum(r["steps"] for r in done)
    core_wall = sum(r["core_wall_time"] for r in done)
    out: dict[str, Any] = {
        "n": n,
        "n_total": n_total,
        "pairs": pairs,
        "max_steps": cap,
        "collisions": len(done),
        "skipped": len(runs) - len(done),
        "capped": sum(r["capped"] != "no" for r in done),
        "with_contact": sum(r["first_contact"] for r in done),
        "steps": steps,
        "core_wall_time": core_wall,
        "force_eval_time": eval_times[0] if eval_times else math.nan,
        "runs": runs,
    }
    if done and core_wall > 0:
        step_time = core_wall / steps
        out.update(
            steps_per_second=steps / core_wall,
            wall_per_collision=sum(r["call_wall_time"] for r in done) / len(done),
            wall_per_step=step_time,
            pair_evals_per_second=2.0 * pairs * steps / core_wall,
            ns_per_pair_eval=1e9 * step_time / (2.0 * pairs) if pairs else math.nan,
            step_over_two_evals=step_time / (2.0 * out["force_eval_time"]),
            mean_steps_per_collision=steps / len(done),
            mean_progress=float(np.mean([r["progress"] for r in done])),
            mean_dt=sum(r["simulated_time"] for r in done) / steps,
        )
    return out


def ratios(sizes: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Time-per-step ratios of consecutive sizes vs O(N^2), and cost per pair evaluation
    relative to the largest size."""
    ok = [s for s in sizes if "wall_per_step" in s and s["pairs"] > 0]
    if not ok:
        return []
    ref = ok[-1]
    rows = []
    for prev, cur in zip([None, *ok[:-1]], ok, strict=True):
        row: dict[str, Any] = {
            "n": cur["n"],
            "pair_cost_vs_largest": cur["ns_per_pair_eval"] / ref["ns_per_pair_eval"],
        }
        if prev is not None:
            measured = cur["wall_per_step"] / prev["wall_per_step"]
            expected = cur["pairs"] / prev["pairs"]
            row.update(
                from_n=prev["n"],
                step_time_ratio=measured,
                n2_expected_ratio=expected,
                scaling_exponent=math.log(measured) / math.log(cur["n"] / prev["n"]),
            )
        rows.append(row)
    return rows


def machine_info() -> dict[str, Any]:
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "pyhybrid": ph.__version__,
        "core_version": ph.core_version(),
        "core_build_hash": ph.core_build_hash(),
        # hash of the C sources beside the package (None if absent): differs from the build
        # hash when the loaded core is older than the sources
        "core_source_hash": source_hash()
        if (source_hash := getattr(core, "_source_hash", None))
        else None,  # fmt: skip
    }


def _fmt(x: float, spec: str) -> str:
    """format(x, spec), or a right-aligned '-' of the same width for NaN."""
    if math.isfinite(x):
        return format(x, spec)
    return format("-", ">" + spec.split(".")[0])


def print_table(sizes: list[dict[str, Any]], rat: list[dict[str, Any]]) -> None:
    head = (f"{'N':>5} {'N_tot':>6} {'coll':>4} {'capped':>6} {'cont':>4} {'steps/coll':>10} "
            f"{'progress':>8} {'steps/s':>10} {'us/step':>9} {'s/coll':>8} {'pairs/s':>9} "
            f"{'ns/pair':>8} {'eval us':>9} {'st/2ev':>6} {'<dt>':>7}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for s in sizes:
        if "wall_per_step" not in s:
            print(f"{s['n']:>5} {s['n_total']:>6} {s['collisions']:>4}   (no collision ran)")
            continue
        cap = f"{s['capped']}/{s['collisions']}"
        print(f"{s['n']:>5} {s['n_total']:>6} {s['collisions']:>4} {cap:>6} "
              f"{s['with_contact']:>4} {s['mean_steps_per_collision']:>10.0f} "
              f"{s['mean_progress']:>8.2f} {s['steps_per_second']:>10.4g} "
              f"{1e6 * s['wall_per_step']:>9.2f} {s['wall_per_collision']:>8.3g} "
              f"{s['pair_evals_per_second']:>9.3g} {_fmt(s['ns_per_pair_eval'], '8.2f')} "
              f"{_fmt(1e6 * s['force_eval_time'], '9.1f')} "
              f"{_fmt(s['step_over_two_evals'], '6.2f')} {s['mean_dt']:>7.1e}")  # fmt: skip
    print()
    print("columns: capped = collisions stopped by max_steps or t_cap (their s/coll is a lower "
          "bound); cont = collisions whose bodies touched; progress = simulated time / "
          "(d_init / v_init); pairs/s = 2 * P * steps / s; eval us = one force evaluation "
          "alone, less the wrapper's call overhead ('-' where it does not exceed it); "
          "st/2ev = step time / (2 force evaluations); <dt> = mean time step [tau]")  # fmt: skip
    if rat:
        print()
        print(f"{'N':>5} {'from N':>6} {'t_step ratio':>12} {'O(N^2) ratio':>12} "
              f"{'exponent':>8} {'pair cost / largest N':>22}")  # fmt: skip
        for r in rat:
            if "from_n" in r:
                print(f"{r['n']:>5} {r['from_n']:>6} {r['step_time_ratio']:>12.3g} "
                      f"{r['n2_expected_ratio']:>12.3g} {r['scaling_exponent']:>8.2f} "
                      f"{r['pair_cost_vs_largest']:>22.2f}")  # fmt: skip
            else:
                print(f"{r['n']:>5} {'-':>6} {'-':>12} {'-':>12} {'-':>8} "
                      f"{r['pair_cost_vs_largest']:>22.2f}")  # fmt: skip
        print("exponent: log(t_step ratio) / log(N ratio); 2 = pure O(N^2) pair cost")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    params = ph.ContactParams(d_init_factor=args.d_init_factor)
    info = machine_info()
    print(f"pyhybrid {info['pyhybrid']} core {info['core_version']} build "
          f"{info['core_build_hash']}; python {info['python']}, numpy {info['numpy']}; "
          f"{info['platform']}, {info['cpu_count']} cpus")  # fmt: skip
    if info["core_source_hash"] not in (None, info["core_build_hash"]):
        print(f"note: the loaded core is older than the C sources ({info['core_source_hash']})")
    print(f"q = {args.q}, v = {args.v}, seed = {args.seed}, {args.collisions} collisions per "
          f"size, d_init factor {args.d_init_factor}, max_steps "
          f"{'auto' if args.max_steps is None else args.max_steps}")  # fmt: skip
    t_start = time.perf_counter()
    overhead = call_overhead(params)
    info["force_call_overhead"] = overhead
    sizes = []
    for n in sorted(set(args.sizes)):
        s = run_size(n, args, params, overhead)
        sizes.append(s)
        print(f"  N = {n}: {s['collisions']} collisions, {s['steps']} steps, "
              f"{s['core_wall_time']:.2f} s (cap {s['max_steps'] or 'none'})",
              file=sys.stderr, flush=True)  # fmt: skip
    elapsed = time.perf_counter() - t_start
    rat = ratios(sizes)
    print()
    print_table(sizes, rat)
    print(f"\ntotal wall time {elapsed:.1f} s")
    if args.json:
        record = {
            "benchmark": "collision_cost",
            "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "machine": info,
            "arguments": {k: v for k, v in vars(args).items() if k != "json"},
            "params": params.as_dict(),
            "pair_count": "P = N_tot (N_tot - 1) / 2; pair evaluations = 2 * P * steps",
            "total_wall_time": elapsed,
            "sizes": sizes,
            "ratios": rat,
        }
        with open(args.json, "w") as fh:
            json.dump(record, fh, indent=2, default=float)
            fh.write("\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
