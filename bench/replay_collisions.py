"""Replay collisions between the agglomerates of a grown population (a benchmark, not a test).

The agglomerates of the late stages of a run decide what a whole population costs (README
"Cost of a whole population"): relaxed, fractal, tens to hundreds of particles.  This draws
``--collisions`` pairs from the final state of a population file with the KMC's own pair
probabilities Gamma_ij / Gamma (physics.md section 8, from the configuration stored in the
file), each with its rms speed v_ij and its own random numbers for the impact parameter and
the orientations (section 7), and runs every collision in each ``--modes`` in turn with the
contact parameters stored in the file ("as stored") and with ``--set FIELD=VALUE ...`` once
more with those changed.  It prints, per mode: collisions that ran the DEM, resolved steps,
resolved wall time and its cost per step [us] (the core's own clock), the wall time of the
whole calls, and the mean N_DEM weighted by steps; then the wall-time ratios measured in the
same run; a SHA-1 digest of every collision's outcome (fragment sizes, steps, final
positions and velocities); and with ``--set``, how many outcomes (sorted fragment sizes)
the changed setting changes, into more or into fewer fragments.
Two builds give the same digest exactly when they compute bitwise the same collisions,
which is how a change meant to be bitwise neutral is checked.

Without a file (``--quick``, or ``--generate N T``) it first evolves a small population of N
dimers to T yr in fast mode (``config/config.yaml`` otherwise).

    python bench/replay_collisions.py results/q~1.1/pop~0.h5 --collisions 40
    python bench/replay_collisions.py --generate 50 30 --charge 1.1 --modes fast paper
    python bench/replay_collisions.py POP.h5 --set fast_dt_factor=1   # default vs dt_max
    python bench/replay_collisions.py POP.h5 --min-particles 150   # the large collisions
    python bench/replay_collisions.py --quick --json replay.json

Nothing is asserted about timings.  The machine's load shows in every number: run it alone.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import hashlib
import json
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

import pyhybrid as ph
from pyhybrid.agglomerate import Agglomerate
from pyhybrid.config import parse_config
from pyhybrid.errors import NoCollision
from pyhybrid.kinetics import representative_volume
from pyhybrid.kmc import DemBackend, Props, make_kernel

ROOT = Path(__file__).resolve().parent.parent
MODES = ("fast", "paper")


def draw_pairs(aggs: list[Agglomerate], config: ph.KMCConfig, k: int,
               rng: np.random.Generator, min_particles: int = 0
               ) -> list[tuple[int, int, float]]:  # fmt: skip
    """``k`` pairs (i < j) drawn with probability Gamma_ij / Gamma, with their rms speeds
    v_ij [d/tau] (section 8; the volume only scales Gamma and does not matter here), among
    the pairs of at least ``min_particles`` particles together."""
    kernel = make_kernel(config)
    props = Props.of(aggs, config.gas)
    n = len(aggs)
    volume = representative_volume(int(props.size.sum()), config.gas)
    rates = np.triu(kernel.rates(props, props, volume), 1)
    rates[props.size[:, None] + props.size[None, :] < min_particles] = 0.0
    if not rates.sum() > 0:
        raise ValueError(f"no pair of agglomerates has >= {min_particles} particles")
    speed = kernel.speed(props, props)
    flat = rates.ravel() / rates.sum()
    picks = rng.choice(n * n, size=k, p=flat)
    return [(int(p // n), int(p % n), float(speed[p // n, p % n])) for p in picks]


def replay(aggs: list[Agglomerate], pairs: list[tuple[int, int, float]],
           config: ph.KMCConfig, mode: str, seed: int,
           contact: ph.ContactParams, label: str) -> dict[str, Any]:  # fmt: skip
    """Run every pair in ``mode`` with ``contact``; collision c gets the generator seeded
    (seed, c)."""
    backend = DemBackend(contact, mode, config.cross_section_extent)
    digest = hashlib.sha1()
    outcomes: list[list[int] | None] = []  # sorted fragment sizes, None: no collision
    ran = steps = n_weighted = 0
    wall_dem = 0.0
    t0 = time.perf_counter()
    for c, (i, j, v) in enumerate(pairs):
        rng = np.random.default_rng([seed, c])
        try:
            res = backend.run(aggs[i], aggs[j], v, rng)
        except NoCollision:
            digest.update(b"none")
            outcomes.append(None)
            continue
        outcomes.append(sorted((f.size for f in res.fragments), reverse=True))
        ran += 1
        s = int(res.stats["resolved_steps"])
        steps += s
        n_weighted += s * (aggs[i].size + aggs[j].size)
        wall_dem += float(res.stats["wall_time_resolved"])
        digest.update(np.array([s] + [f.size for f in res.fragments], np.int64).tobytes())
        for f in res.fragments:
            digest.update(np.ascontiguousarray(f.positions).tobytes())
            digest.update(np.ascontiguousarray(f.velocities).tobytes())
    wall = time.perf_counter() - t0
    return {"mode": mode, "setting": label, "collisions": len(pairs), "ran_dem": ran,
            "resolved_steps": steps,
            "wall_s": wall, "wall_resolved_s": wall_dem,
            "us_per_step": 1e6 * wall_dem / steps if steps else None,
            "n_dem_step_weighted": n_weighted / steps if steps else None,
            "outcomes": outcomes, "digest": digest.hexdigest()}  # fmt: skip


def outcome_changes(a: list[list[int] | None], b: list[list[int] | None]) -> dict[str, int]:
    """Collisions whose sorted fragment sizes differ between two replays of the same draws,
    and of those the ones with more and with fewer fragments in ``b``."""
    pairs = [(x, y) for x, y in zip(a, b, strict=True) if x is not None and y is not None]
    return {"changed": sum(x != y for x, y in pairs),
            "more_fragments": sum(len(y) > len(x) for x, y in pairs),
            "fewer_fragments": sum(len(y) < len(x) for x, y in pairs)}  # fmt: skip


def _override(text: str) -> tuple[str, Any]:
    """KEY=VALUE of a ContactParams field (number, true/false or text)."""
    key, sep, value = text.partition("=")
    if not sep or key not in {f.name for f in dataclasses.fields(ph.ContactParams)}:
        raise argparse.ArgumentTypeError(f"expected FIELD=VALUE of ContactParams, got {text!r}")
    if value.lower() in ("true", "false"):
        return key, value.lower() == "true"
    kind = type(getattr(ph.ContactParams(), key))  # int fields take integers
    try:
        return key, (int if kind is int else float)(value)
    except ValueError:
        return key, value


def generate(n_dimers: int, t_end_yr: float, charge: float, seed: int, out: Path) -> Path:
    """A small fast-mode population to replay from (config/config.yaml otherwise)."""
    config = parse_config({"seed": seed, "charges": [charge], "populations": 1,
                           "n_dimers": n_dimers, "t_end_yr": t_end_yr, "output_times_yr": 2,
                           "collision_mode": "fast"})  # fmt: skip
    ph.evolve(config, charge, 0, out)
    return out


def add_source_arguments(ap: argparse.ArgumentParser, collisions: int, seed: int) -> None:
    """The arguments that say which collisions are replayed (this script and
    bench/late_collisions.py): a population file or --generate N T_YR (--quick: 12 dimers to
    2 yr, 4 collisions), how many pairs among which sizes, their seed, and --json."""
    ap.add_argument("population", nargs="?",
                    help="population file (its final state is replayed), or the checkpoint "
                         "(.ckpt) of a running or stopped run (its state then)")  # fmt: skip
    ap.add_argument(
        "--generate",
        nargs=2,
        type=float,
        metavar=("N", "T_YR"),
        help="evolve N dimers to T_YR yr first (fast mode)",
    )
    ap.add_argument("--charge", type=float, default=1.1, help="with --generate")
    ap.add_argument("--collisions", type=int, default=collisions)
    ap.add_argument("--min-particles", type=int, default=0,
                    help="draw only among pairs of at least this many particles together "
                         "(the large collisions that dominate a late population's cost)")
    ap.add_argument("--seed", type=int, default=seed, help="pair draw and collision seeds")
    ap.add_argument("--quick", action="store_true", help="12 dimers to 2 yr, 4 collisions")
    ap.add_argument("--json", help="write the record here")


@dataclasses.dataclass
class Source:
    """The replayed population's final state and the pairs drawn from it."""

    path: Path
    end_time_yr: float
    config: ph.KMCConfig
    aggs: list[Agglomerate]
    pairs: list[tuple[int, int, float]]

    def summary(self) -> dict[str, Any]:
        sizes = np.array([a.size for a in self.aggs])
        return {"t_yr": self.end_time_yr, "agglomerates": len(self.aggs),
                "mean_size": float(sizes.mean()), "largest": int(sizes.max())}  # fmt: skip


def load_source(ap: argparse.ArgumentParser, args: argparse.Namespace) -> Source | None:
    """Check the arguments of :func:`add_source_arguments`, read (or generate) the population
    and draw the pairs; print what was drawn.  None (after saying why) if fewer than two
    agglomerates are left to collide."""
    if args.collisions < 1:
        ap.error(f"--collisions must be >= 1, got {args.collisions}")
    if args.quick:
        args.generate, args.collisions = (12, 2.0), 4
    if (args.population is None) == (args.generate is None):
        ap.error("give a population file or --generate N T_YR (or --quick)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.population) if args.population else generate(
            int(args.generate[0]), args.generate[1], args.charge, args.seed,
            Path(tmp) / "pop.h5")  # fmt: skip
        rec = ph.read_population(path, checkpoint=path.name.endswith(".ckpt"))
        config = parse_config(rec.config)
        aggs = rec.final_state()
    if len(aggs) < 2:
        print(f"{path}: fewer than two agglomerates at the end; nothing to replay")
        return None
    rng = np.random.default_rng(args.seed)
    try:
        pairs = draw_pairs(aggs, config, args.collisions, rng, args.min_particles)
    except ValueError as err:
        ap.error(str(err))
    src = Source(path, rec.end_time_yr, config, aggs, pairs)
    pop = src.summary()
    print(
        f"pyhybrid {ph.__version__} core build {ph.core_build_hash()}; python "
        f"{platform.python_version()}; {platform.processor() or platform.machine()}"
    )
    print(
        f"{path}: t = {pop['t_yr']:g} yr, {pop['agglomerates']} agglomerates, <M> = "
        f"{pop['mean_size']:.1f}, largest {pop['largest']}; {len(pairs)} pairs by KMC rate"
        + (f" among pairs of >= {args.min_particles} particles" if args.min_particles else "")
    )
    return src


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    add_source_arguments(ap, collisions=40, seed=3)
    ap.add_argument("--modes", nargs="+", default=["fast"], choices=MODES)
    ap.add_argument(
        "--set",
        type=_override,
        nargs="+",
        default=[],
        metavar="FIELD=VALUE",
        help="also run every mode with these ContactParams changed (same collisions)",
    )
    args = ap.parse_args(argv)
    src = load_source(ap, args)
    if src is None:
        return 1
    config, aggs, pairs = src.config, src.aggs, src.pairs
    settings = [("as stored", config.contact)]  # the file's contact parameters
    if args.set:
        try:
            changed = dataclasses.replace(config.contact, **dict(args.set))
        except (TypeError, ValueError) as err:
            ap.error(f"--set: {err}")
        settings.append((" ".join(f"{k}={v}" for k, v in args.set), changed))
    rows = [replay(aggs, pairs, config, mode, args.seed, contact, label)
            for label, contact in settings for mode in args.modes]  # fmt: skip
    head = ("mode", "setting", "ran DEM", "resolved steps", "resolved [s]", "us/step",
            "N_DEM (steps)", "wall [s]", "digest")  # fmt: skip
    print(" | ".join(head))
    for r in rows:
        us = f"{r['us_per_step']:.1f}" if r["us_per_step"] else "-"
        nd = f"{r['n_dem_step_weighted']:.1f}" if r["n_dem_step_weighted"] else "-"
        print(f"{r['mode']} | {r['setting']} | {r['ran_dem']} | {r['resolved_steps']} | "
              f"{r['wall_resolved_s']:.2f} | {us} | {nd} | {r['wall_s']:.2f} | "
              f"{r['digest'][:16]}")  # fmt: skip
    for r in rows[1:]:  # ratios measured in this run, against the first row
        print(
            f"wall time ({r['mode']}, {r['setting']}) / ({rows[0]['mode']}, "
            f"{rows[0]['setting']}): {r['wall_s'] / rows[0]['wall_s']:.2f}"
        )
    for r in rows[len(args.modes):]:  # the changed setting against the stored one, per mode
        ref = next(q for q in rows if q["mode"] == r["mode"])
        c = outcome_changes(ref["outcomes"], r["outcomes"])
        print(f"outcomes ({r['mode']}, {r['setting']}) against as stored: {c['changed']} of "
              f"{r['ran_dem']} changed ({c['more_fragments']} into more fragments, "
              f"{c['fewer_fragments']} into fewer)")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "command": " ".join(["bench/replay_collisions.py", *(argv or sys.argv[1:])]),
            "date": _dt.datetime.now().isoformat(timespec="seconds"),
            "pyhybrid": ph.__version__, "core_build_hash": ph.core_build_hash(),
            "population": src.summary(), "rows": rows}, indent=1))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
