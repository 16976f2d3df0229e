"""Which reading of the paper's model reproduces its published numbers? (physics.md
section 8 "Open"; not a test.)

Every ambiguous piece of the model is a config option (README "Model choices").  For each
reading this runs

* ``map``: the dimer-dimer outcome map, fractions of merge / bounce (two dimers back) /
  other outcome / miss (no contact) against the free speed v, per charge (only readings
  that change the collision itself: end rule, rolling radius, friction law);
* ``growth``: populations of dimers per charge over the early years: the pooled <M>(t), the
  slope s of <M>(t) - 2 = s t through the origin with a bootstrap error over populations,
  the ratio of the slopes of the largest and smallest charge, <M> at the end, top-ups;

and prints them beside the paper's values (Table 2: initial slopes (<M>_inf - 2)/t* =
0.060, 0.230, 0.508 per yr, ratio 8.5; <M>(t) of its fits).  Populations are written to
``--runs`` as ordinary population files and resumed from their checkpoints, so a killed
study continues where it stopped; summaries go to ``--json`` / ``--md``.

    python bench/fidelity_study.py growth --jobs 2 --json docs/fidelity_growth.json
    python bench/fidelity_study.py growth --readings baseline points --t-end 30 --populations 4
    python bench/fidelity_study.py map --json docs/fidelity_map.json
    python bench/fidelity_study.py growth --quick
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import pyhybrid as ph
from pyhybrid.config import parse_config
from pyhybrid.errors import NoCollision
from pyhybrid.outcomes import BOUNCING, MISS, STICKING, classify, touched_flag

sys.path.insert(0, str(Path(__file__).resolve().parent))
from job_pool import map_jobs  # noqa: E402

#: kmc-config overrides of each reading (baseline: the project defaults)
READINGS: dict[str, dict[str, Any]] = {
    "baseline": {},
    "end_receding": {"contact": {"end_rule": "receding"}},
    "epstein_1": {"gas": {"epstein_prefactor": 1.0}},
    "points": {"gas": {"aerodynamic_radius": "points"}},
    "points_r2": {"gas": {"aerodynamic_radius": "points_r2"}},
    "points_epstein_1": {"gas": {"aerodynamic_radius": "points", "epstein_prefactor": 1.0}},
    "maxwell": {"collision_speed": "maxwell"},
    "rolling_half": {"contact": {"rolling_radius": 0.125}},
    "classic_sds": {"contact": {"classic_sds": True}},
    "oc07_full": {"relative_velocity": "oc07_full"},
    "centres": {"cross_section_extent": "centres"},
}

#: readings that change the collision itself (the others only its speed and rate)
DEM_READINGS = ("baseline", "end_receding", "rolling_half", "classic_sds")

#: the paper's Table 2
PAPER = {0.9: (8.0, 100.0), 1.0: (10.5, 37.0), 1.1: (14.7, 25.0)}


def paper_mean(q: float, t_yr: np.ndarray) -> np.ndarray:
    m_inf, t_star = PAPER[q]
    return m_inf - (m_inf - 2.0) * np.exp(-t_yr / t_star)


def paper_slope(q: float) -> float:
    m_inf, t_star = PAPER[q]
    return (m_inf - 2.0) / t_star


def config_for(reading: str, q: float, args: argparse.Namespace) -> ph.KMCConfig:
    data: dict[str, Any] = {
        "seed": args.seed, "charges": [q], "populations": args.populations,
        "n_dimers": args.dimers, "t_end_yr": args.t_end, "output_times_yr": 10,
        "collision_mode": "fast", "checkpoint_every_collisions": 200,
        "checkpoint_every_seconds": 120.0,
    }  # fmt: skip
    for key, value in READINGS[reading].items():
        data[key] = dict(value) if isinstance(value, dict) else value
    return parse_config(data)


def run_population(job: tuple[str, float, int, str, argparse.Namespace]) -> str:
    reading, q, i, out, args = job
    if Path(out).exists():
        return out
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    ph.evolve(config_for(reading, q, args), q, i, out)
    return out


def population_curve(path: str, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """N(t) and N_A(t) on ``grid`` [yr] (state after the last event at or before t) and
    the top-up times [yr]."""
    rec = ph.read_population(path)
    ev = rec.events
    t = ev["time_yr"].to_numpy()
    n0 = len(rec.sizes_at(0.0))  # N_A,init dimers
    k = np.searchsorted(t, grid, side="right") - 1
    # before the first event (or with none: zero rates) the population is the initial one
    n_ev = np.append(ev["n_particles"].to_numpy(), 2 * n0)
    na_ev = np.append(ev["n_agglomerates"].to_numpy(), n0)
    n = np.where(k >= 0, n_ev[k], 2 * n0)
    na = np.where(k >= 0, na_ev[k], n0)
    tops = t[ev["topped_up"].to_numpy() > 0].tolist()
    return n.astype(float), na.astype(float), tops


def slope_through_origin(grid: np.ndarray, mean: np.ndarray) -> float:
    """s minimising sum (mean - 2 - s t)^2 [1/yr]."""
    return float(np.sum(grid * (mean - 2.0)) / np.sum(grid**2))


def growth_summary(curves: list, grid: np.ndarray, rng: np.random.Generator,
                   n_boot: int) -> dict[str, Any]:  # fmt: skip
    n = np.array([c[0] for c in curves])
    na = np.array([c[1] for c in curves])
    mean = n.sum(0) / na.sum(0)
    boots = []
    for _ in range(n_boot):
        idx = rng.integers(len(curves), size=len(curves))
        boots.append(slope_through_origin(grid, n[idx].sum(0) / na[idx].sum(0)))
    return {
        "mean_size": mean.tolist(),
        "slope": slope_through_origin(grid, mean),
        "slope_err": float(np.std(boots)),
        "slope_boot": boots,
        "mean_end": float(mean[-1]),
        "top_ups": [len(c[2]) for c in curves],
        "first_top_up_yr": [c[2][0] if c[2] else None for c in curves],
    }


def growth(args: argparse.Namespace) -> dict[str, Any]:
    runs = Path(args.runs)
    jobs = [
        (r, q, i, str(runs / f"{r}_n{args.dimers}_t{args.t_end:g}" / f"q~{q:.3f}" / f"pop~{i}.h5"),
            args)
        for r in args.readings for q in args.charges for i in range(args.populations)
    ]  # fmt: skip
    t0 = time.perf_counter()
    map_jobs(run_population, jobs, args.jobs,
             lambda k, out: print(f"  [{k + 1}/{len(jobs)}] {out} "
                                  f"({time.perf_counter() - t0:.0f} s)", flush=True))  # fmt: skip
    grid = np.linspace(args.t_end / 20, args.t_end, 20)
    rng = np.random.default_rng(args.seed)
    table: dict[str, Any] = {}
    for r in args.readings:
        per_q = {}
        for q in args.charges:
            curves = [population_curve(j[3], grid) for j in jobs if j[0] == r and j[1] == q]
            per_q[f"{q:g}"] = growth_summary(curves, grid, rng, args.bootstrap)
        lo, hi = f"{min(args.charges):g}", f"{max(args.charges):g}"
        b_lo = np.array(per_q[lo]["slope_boot"])
        b_hi = np.array(per_q[hi]["slope_boot"])
        ok = b_lo > 0
        ratio_boot = b_hi[ok] / b_lo[ok]
        s_lo = per_q[lo]["slope"]
        table[r] = {
            "charges": per_q,
            "ratio": per_q[hi]["slope"] / s_lo if s_lo > 0 else math.inf,
            "ratio_err": float(np.std(ratio_boot)) if ratio_boot.size > 1 else math.nan,
        }
        for v in per_q.values():
            del v["slope_boot"]
    return {"grid_yr": grid.tolist(), "readings": table}


def print_growth(res: dict[str, Any], args: argparse.Namespace) -> str:
    grid = np.array(res["grid_yr"])
    qs = [f"{q:g}" for q in args.charges]
    lines = [
        f"Early growth: {args.populations} populations x {args.dimers} dimers per charge, "
        f"0-{args.t_end:g} yr, fast mode; slope s of <M>(t) - 2 = s t through the origin "
        "[1/yr] +- bootstrap error over populations; <M>(t_end); top-ups per population.",
        "",
        "| reading | " + " | ".join(f"s (q={q})" for q in qs)
        + f" | ratio {qs[-1]}:{qs[0]} | " + " | ".join(f"<M>(t_end) q={q}" for q in qs)
        + " | top-ups |",
        "|---" * (2 * len(qs) + 3) + "|",
    ]  # fmt: skip
    paper_s = [paper_slope(float(q)) if float(q) in PAPER else math.nan for q in qs]
    paper_end = [float(paper_mean(float(q), grid[-1:])[0]) if float(q) in PAPER else math.nan
                 for q in qs]  # fmt: skip
    lines.append("| paper (Table 2 fit) | " + " | ".join(f"{s:.3f}" for s in paper_s)
                 + f" | {paper_s[-1] / paper_s[0]:.2f} | "
                 + " | ".join(f"{m:.2f}" for m in paper_end) + " | see Fig. 3 |")  # fmt: skip
    for r, row in res["readings"].items():
        c = row["charges"]
        tops = "/".join(f"{np.mean(c[q]['top_ups']):.1f}" for q in qs)
        lines.append(
            f"| {r} | " + " | ".join(f"{c[q]['slope']:.3f} +- {c[q]['slope_err']:.3f}" for q in qs)
            + f" | {row['ratio']:.2f} +- {row['ratio_err']:.2f} | "
            + " | ".join(f"{c[q]['mean_end']:.2f}" for q in qs) + f" | {tops} |"
        )  # fmt: skip
    text = "\n".join(lines)
    print(text, flush=True)
    return text


#: the classes of pyhybrid.outcomes as the map counts them for two dimers
MAP_CLASSES = {MISS: "miss", STICKING: "merge", BOUNCING: "bounce"}


def map_cell(job: tuple[str, float, float, int, int]) -> dict[str, Any]:
    reading, q, v, n, seed = job
    contact = READINGS[reading].get("contact", {})
    params = ph.ContactParams(**contact)
    rng = np.random.default_rng(seed)
    counts = {"merge": 0, "bounce": 0, "other": 0, "miss": 0}
    for _ in range(n):
        try:
            r = ph.collide(ph.dimer(q), ph.dimer(q), v, rng=rng, params=params, mode="fast")
        except NoCollision:
            continue
        code = classify(2, 2, [f.size for f in r.fragments], touched_flag(r.stats))
        counts[MAP_CLASSES.get(code, "other")] += 1
    return {"reading": reading, "q": q, "v": v, "n": n, **counts}


def outcome_map(args: argparse.Namespace) -> dict[str, Any]:
    readings = [r for r in args.readings if r in DEM_READINGS]
    jobs = [(r, q, v, args.draws, args.seed + 1000 * k)
            for r in readings for k, (q, v) in enumerate(
                (q, v) for q in args.charges for v in args.speeds)]  # fmt: skip
    cells = map_jobs(map_cell, jobs, args.jobs)
    return {"cells": cells}


def print_map(res: dict[str, Any], args: argparse.Namespace) -> str:
    lines = [
        f"Dimer-dimer outcomes, {args.draws} draws per cell (Coulomb-focused b, random "
        "orientations, fast mode): merge / bounce / other, fractions of the collisions that "
        "touched; then the fraction that touched.",
        "",
        "| reading | q | " + " | ".join(f"v={v:g}" for v in args.speeds) + " |",
        "|---|---|" + "---|" * len(args.speeds),
    ]
    cells = res["cells"]
    for r in dict.fromkeys(c["reading"] for c in cells):
        for q in args.charges:
            row = []
            for v in args.speeds:
                (c,) = [c for c in cells if c["reading"] == r and c["q"] == q and c["v"] == v]
                t = c["merge"] + c["bounce"] + c["other"]
                row.append(f"{c['merge'] / t:.2f}/{c['bounce'] / t:.2f}/{c['other'] / t:.2f} "
                           f"({t / c['n']:.2f})" if t else "-")  # fmt: skip
            lines.append(f"| {r} | {q:g} | " + " | ".join(row) + " |")
    text = "\n".join(lines)
    print(text, flush=True)
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("part", choices=["growth", "map"])
    ap.add_argument("--readings", nargs="+", default=list(READINGS), choices=list(READINGS))
    ap.add_argument("--charges", type=float, nargs="+", default=[0.9, 1.0, 1.1])
    ap.add_argument("--populations", type=int, default=8)
    ap.add_argument("--dimers", type=int, default=100)
    ap.add_argument("--t-end", type=float, default=5.0, help="[yr]")
    ap.add_argument("--speeds", type=float, nargs="+",
                    default=[0.5, 0.75, 1.0, 1.111, 1.25, 1.4, 1.6, 1.8, 2.0, 2.5])  # fmt: skip
    ap.add_argument("--draws", type=int, default=200, help="collisions per map cell")
    ap.add_argument("--bootstrap", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--runs", default="results/fidelity", help="population files")
    ap.add_argument("--quick", action="store_true", help="a tiny size for the tests")
    ap.add_argument("--json")
    ap.add_argument("--md")
    args = ap.parse_args(argv)
    if args.quick:
        args.populations, args.dimers, args.t_end, args.bootstrap = 2, 10, 1.0, 20
        args.draws, args.speeds = 6, [1.111, 2.0]
        if args.readings == list(READINGS):
            args.readings = ["baseline", "maxwell"]
    t0 = time.perf_counter()
    res = growth(args) if args.part == "growth" else outcome_map(args)
    text = print_growth(res, args) if args.part == "growth" else print_map(res, args)
    wall = time.perf_counter() - t0
    print(f"wall time {wall:.0f} s", flush=True)
    if args.json:
        rec = {"command": " ".join(["python", "bench/fidelity_study.py", *sys.argv[1:]]),
               "machine": platform.platform(), "pyhybrid": ph.__version__,
               "wall_s": wall, **res}  # fmt: skip
        Path(args.json).write_text(json.dumps(rec, indent=1))
    if args.md:
        Path(args.md).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
