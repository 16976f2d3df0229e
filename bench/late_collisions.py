"""Where the resolved steps of late collisions go, by phase and by the state of the fragments
(a benchmark, not a test).

It draws ``--collisions`` pairs from the final state of a population file by KMC rate
(``replay_collisions.draw_pairs``: Gamma_ij / Gamma and the rms speed v_ij, physics.md
section 8), runs each in ``--mode`` with a trace row every ``--trace-every`` resolved steps,
and counts the resolved steps:

* by phase of the collision (section 7): soft approach (before the first contact, or before
  t_r when t_r comes first), contact up to t_r, after t_r (``population_cost.phase_steps``);
* by the state at each trace row (the core's trace columns ``n_fragments``, ``T_max`` and
  ``min_gap``): the fragments are *hot* when the largest particle kinetic energy in a
  fragment's co-moving, co-rotating frame is at or above the freezing temperature (the
  quantity of the freezing and end criteria, sections 6-7), *quiet* otherwise; and they are
  one fragment, apart by less than 0.1 d (a rattling agglomerate whose contacts flicker, or
  fragments just parting), by 0.1 d up to the switch gap (where fast mode must resolve the
  DEM), or by more than the switch gap (where quiet fragments may be rigid).

Quiet fragments beyond the switch gap are the only resolved steps that a freezing rule could
still take away; hot ones are the relaxation that the end rule waits for.  For every state
it also gives the share of the particle-steps in fragments that are quiet (trace column
``n_hot``) and of the particle pairs among them: where hot and quiet fragments are beyond the
switch gap together, this bounds what making only the quiet ones rigid could save (their
particles' contact work, and the all-pairs Coulomb sums among them).

With ``--end-factor F`` every collision runs once more with ``end_factor`` = F (the same
random numbers) and the outcomes (sorted fragment sizes) are compared: the end of these
collisions is converged when none changes (README "The end of a collision is now converged").

    python bench/late_collisions.py results/q~1.1/pop~0.h5 --collisions 30 --min-particles 100
    python bench/late_collisions.py POP.h5 --collisions 80 --min-particles 100 --end-factor 4
    python bench/late_collisions.py --quick --json late.json

Counts only, no timing is asserted.  A trace row costs an O(N^2) energy and gap sum, so the
traced collisions run slower than untraced ones (their steps are the same).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

import pyhybrid as ph
from pyhybrid.errors import NoCollision
from pyhybrid.kmc import DemBackend

sys.path.insert(0, str(Path(__file__).resolve().parent))
from population_cost import phase_steps  # noqa: E402
from replay_collisions import add_source_arguments, load_source  # noqa: E402

PHASES = ("soft approach", "contact to t_r", "after t_r")
#: gap classes of a trace row [d]; the last edge is the switch gap (set per run)
FLICKER_GAP = 0.1
STATES = tuple(f"{heat}, {where}" for heat in ("hot", "quiet")
               for where in ("one fragment", f"gap < {FLICKER_GAP} d",
                             f"gap {FLICKER_GAP} d to switch gap",
                             "gap >= switch gap"))  # fmt: skip


def state_index(n_fragments: float, t_max: float, min_gap: float, temperature: float,
                switch_gap: float) -> int:  # fmt: skip
    """Index into STATES of one trace row (NaN T_max counts as hot)."""
    heat = 0 if not t_max < temperature else 1
    if n_fragments < 2:
        where = 0
    elif min_gap < FLICKER_GAP:
        where = 1
    elif min_gap < switch_gap:
        where = 2
    else:
        where = 3
    return 4 * heat + where


@dataclasses.dataclass
class HeatCounts:
    """How the touching collisions stay hot after their first contact, from their trace
    rows (T_max, the largest particle kinetic energy in a fragment's co-moving, co-rotating
    frame, physics.md sections 6-7):

    * ``hot_time`` [tau]: the time with T_max at or above the freezing temperature T_f
      (each row stands for its trace_every steps of its step dt);
    * ``ring_down_time`` [tau]: what the vibrations of the slowest contact mode would need
      to fall from each collision's peak T_max to T_f, ln(T_peak / T_f) / (2 rate) with the
      rate of :meth:`pyhybrid.ContactParams.decay_rates` at the static overlap.  A hot time
      far beyond it is motion of whole parts (slow swinging, rolling, restructuring), not
      the ring-down of contacts;
    * windows of ``temperature_window`` after the first contact: ``hot_windows`` with their
      largest T_max >= T_f, of them ``rising_windows`` above the previous window's and
      ``very_hot_windows`` at or above 10 T_f."""

    touching: int = 0
    hot_time: float = 0.0
    ring_down_time: float = 0.0
    hot_windows: int = 0
    rising_windows: int = 0
    very_hot_windows: int = 0

    def add(self, t: np.ndarray, t_max: np.ndarray, row_time: np.ndarray, first_contact: float,
            t_f: float, window: float, ring_rate: float) -> None:  # fmt: skip
        """Count one collision's rows (times ``t`` [tau], ``t_max``, the time ``row_time``
        [tau] each stands for); nothing if it never touched."""
        if not np.isfinite(first_contact):
            return
        after = t >= first_contact
        if not after.any():
            return
        self.touching += 1
        ta, tm = t[after], t_max[after]
        hot = ~(tm < t_f)  # NaN counts as hot
        self.hot_time += float(row_time[after][hot].sum())
        peak = float(np.nanmax(tm))
        self.ring_down_time += max(np.log(peak / t_f), 0.0) / (2.0 * ring_rate)
        index = ((ta - first_contact) // window).astype(int)
        largest = np.full(index.max() + 1, np.nan)
        np.fmax.at(largest, index, tm)
        for prev, cur in zip(largest[:-1], largest[1:], strict=True):
            if np.isfinite(prev) and cur >= t_f:
                self.hot_windows += 1
                self.rising_windows += bool(cur > prev)
                self.very_hot_windows += bool(cur >= 10.0 * t_f)


def analyse(aggs: list[ph.Agglomerate], pairs: list[tuple[int, int, float]],
            contact: ph.ContactParams, mode: str, cross_section_extent: str, seed: int,
            trace_every: int, end_factor: float | None) -> dict[str, Any]:  # fmt: skip
    """Run every pair traced; collision c gets the generator seeded (seed, c)."""
    backend = DemBackend(contact, mode, cross_section_extent)
    longer = (DemBackend(dataclasses.replace(contact, end_factor=end_factor), mode,
                         cross_section_extent) if end_factor else None)  # fmt: skip
    phases = np.zeros(len(PHASES), np.int64)
    states = np.zeros(len(STATES), np.int64)
    # per state: particle-steps, those of particles in quiet fragments, and the same for
    # particle pairs (N^2 and n_quiet^2 per step: the all-pairs Coulomb work)
    work = np.zeros((len(STATES), 4))
    ran = resolved = changed = late_contact = 0
    heat = HeatCounts()
    ring_rate = min(contact.decay_rates(ph.static_overlap(aggs[0].q)).values())
    examples: list[str] = []
    for c, (i, j, v) in enumerate(pairs):
        try:
            res = backend.run(aggs[i], aggs[j], v, np.random.default_rng([seed, c]),
                              trace_every=trace_every)  # fmt: skip
        except NoCollision:
            continue
        ran += 1
        s, tr = res.stats, res.trace
        steps = int(s["resolved_steps"])
        resolved += steps
        rows = tr.iloc[1:]  # the row of the setup, t = 0, stands for no step
        phases += phase_steps(rows.t.to_numpy(), steps, trace_every,
                              float(s["first_contact_time"]), float(s["recede_time"]),
                              float(s["simulated_time"]))  # fmt: skip
        n = aggs[i].size + aggs[j].size
        for nf, t_max, gap, hot in zip(rows.n_fragments, rows.T_max, rows.min_gap, rows.n_hot,
                                       strict=True):  # fmt: skip
            k = state_index(nf, t_max, gap, contact.temperature, contact.switch_gap)
            states[k] += trace_every
            work[k] += trace_every * np.array([n, n - hot, n * n, (n - hot) ** 2])
        late_contact += bool(s["first_contact_time"] > s["recede_time"])
        heat.add(rows.t.to_numpy(), rows.T_max.to_numpy(), trace_every * rows.dt.to_numpy(),
                 float(s["first_contact_time"]), contact.temperature,
                 contact.temperature_window, ring_rate)  # fmt: skip
        if longer is not None:
            again = longer.run(aggs[i], aggs[j], v, np.random.default_rng([seed, c]))
            a = sorted((f.size for f in res.fragments), reverse=True)
            b = sorted((f.size for f in again.fragments), reverse=True)
            if a != b:
                changed += 1
                examples.append(f"{aggs[i].size} + {aggs[j].size}: {a} -> {b}")
    return {"ran_dem": ran, "resolved_steps": resolved,
            "phase_steps": dict(zip(PHASES, phases.tolist(), strict=True)),
            "state_steps_traced": dict(zip(STATES, states.tolist(), strict=True)),
            "quiet_share_traced": {name: {"particles": w[1] / w[0] if w[0] else None,
                                          "pairs": w[3] / w[2] if w[2] else None}
                                   for name, w in zip(STATES, work, strict=True)},
            "contact_after_t_r": late_contact, "heat": dataclasses.asdict(heat),
            "slowest_contact_decay_rate": ring_rate,
            "end_factor": end_factor, "outcomes_changed": changed if end_factor else None,
            "changed_examples": examples}  # fmt: skip


def _table(title: str, counts: dict[str, int],
           quiet: dict[str, dict[str, float | None]] | None = None) -> None:  # fmt: skip
    total = sum(counts.values())
    extra = " | particles in quiet fragments | pairs among them" if quiet else ""
    print(f"\n{title} | steps | share{extra}")
    print("---|---|---" + ("|---|---" if quiet else ""))
    for k, n in counts.items():
        row = f"{k} | {n} | {100 * n / total if total else 0:.1f} %"
        if quiet:
            row += "".join(f" | {100 * v:.1f} %" if v is not None else " | -"
                           for v in quiet[k].values())  # fmt: skip
        print(row)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    add_source_arguments(ap, collisions=30, seed=7)
    ap.add_argument("--mode", default="fast", choices=("fast", "paper"))
    ap.add_argument("--trace-every", type=int, default=20,
                    help="resolved steps per trace row (the resolution of the counts)")
    ap.add_argument("--end-factor", type=float, default=None,
                    help="also run every collision with this end_factor and compare outcomes")
    args = ap.parse_args(argv)
    if args.trace_every < 1:
        ap.error(f"--trace-every must be >= 1, got {args.trace_every}")
    if args.end_factor is not None and not args.end_factor > 0:
        ap.error(f"--end-factor must be > 0, got {args.end_factor}")
    src = load_source(ap, args)
    if src is None:
        return 1
    config = src.config
    print(f"{args.mode} mode, a trace row every {args.trace_every} resolved steps")
    out = analyse(src.aggs, src.pairs, config.contact, args.mode, config.cross_section_extent,
                  args.seed, args.trace_every, args.end_factor)  # fmt: skip
    print(f"{out['ran_dem']} collisions ran the DEM, {out['resolved_steps']} resolved steps; "
          f"first contact after t_r in {out['contact_after_t_r']}")  # fmt: skip
    _table("phase", out["phase_steps"])
    _table(f"state at the trace rows (freezing temperature {config.contact.temperature:g}, "
           f"switch gap {config.contact.switch_gap:g} d)", out["state_steps_traced"],
           out["quiet_share_traced"])  # fmt: skip
    h = out["heat"]
    if h["touching"]:
        print(f"\nafter the first contact ({h['touching']} touching collisions): hot "
              f"{h['hot_time'] / h['touching']:.2f} tau per collision, where the slowest "
              f"contact mode ({out['slowest_contact_decay_rate']:.1f} / tau) would ring "
              f"down from the peak T_max in {h['ring_down_time'] / h['touching']:.2f} tau; "
              f"of the hot {config.contact.temperature_window:g}-tau windows "
              f"{100 * h['rising_windows'] / max(h['hot_windows'], 1):.0f} % hotter than the "
              f"one before, {100 * h['very_hot_windows'] / max(h['hot_windows'], 1):.0f} % at "
              f"10 x the freezing temperature or more")  # fmt: skip
    if args.end_factor:
        print(f"\nend_factor {args.end_factor:g} against {config.contact.end_factor:g}: "
              f"{out['outcomes_changed']} of {out['ran_dem']} outcomes changed")
        for e in out["changed_examples"]:
            print("  ", e)
    if args.json:
        Path(args.json).write_text(json.dumps({
            "command": " ".join(["bench/late_collisions.py", *(argv or sys.argv[1:])]),
            "pyhybrid": ph.__version__, "core_build_hash": ph.core_build_hash(),
            "population": src.summary(),
            **out}, indent=1))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
