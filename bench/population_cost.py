"""Cost of a whole population run, per charge and collision mode (a benchmark, not a test).

One population at the paper's parameters (``config/paper.yaml``: 500 neutral dimers,
``oc07_intermediate`` speeds, topping up; physics.md sections 8-9) is evolved per charge and
per collision mode (``paper``: resolved DEM throughout; ``fast``: rigid-body flight where
allowed) for a wall-clock budget, as far as it gets towards the paper's end time of 98 yr.
The population is the one :func:`pyhybrid.evolve` would run (same seed, same configuration,
same random numbers: the only addition is a sampled trace of the collision core, which does
not change a collision).  From its events this prints and writes:

* simulated years reached, wall time, events, <M> (= N / N_A [particles]);
* cost per simulated year [s/yr]: mean (total wall / years reached) and in the latest window
  (the last of ``--windows`` windows of equally many events: its wall time over its
  simulated time);
* fitted growth of the cost: the cumulative wall time W(t) = a t^p [s, t in yr] (least
  squares in log-log on 40 log-spaced times between a tenth of the years reached and the
  last event), and the cost rate of the windows against their mean size,
  dW/dt = b <M>^k [s/yr];
* projected wall time to 98 yr [h], three ways: (1) the time law a 98^p; (2) the measured
  W(t_reached) plus the integral of b <M>(t)^k from t_reached to 98 yr along the paper's
  fitted <M>(t) of the charge (Table 2, :func:`pyhybrid.paper.paper_mean_size`); (3) the
  measured W plus the latest window's rate held constant.  All three extrapolate from the
  first years of the run and say nothing certain about the end; (1) is the headline number;
* breakdown by event kind (the outcome classes of :mod:`pyhybrid.outcomes`, each its own row:
  pass-by without contact = ``miss``, which includes the events that never reached the DEM
  because of the Coulomb barrier; merge = ``sticking``; ``bouncing``; ``mass_transfer``;
  ``erosion``; ``fragmentation``): fraction of the events and of the wall time (wall of the
  whole KMC event: the collision and the bookkeeping after it);
* breakdown of the wall time by phase of a collision (physics.md section 7): rigid flight
  (the core's rigid-body phases, fast mode only: its own wall clock), soft approach (resolved
  DEM before the first contact between the two bodies; for a miss, the whole fly-by before
  t_r), contact (first contact to t_r), after t_r (t_r to the end, end factor x t_r), plus
  the wall outside these: the core call's own setup and outputs (initial and final energies,
  array marshalling, the trace buffer), the Python collision wrapper (impact parameter,
  orientations, fragments), and the KMC bookkeeping (rates, event log, topping up, the
  population's setup).  The rows add up to the measured total;
* ratios between the modes measured in the same run (paper / fast, per charge);
* the paper's Fig. 2 (DEM steps per collision against N_DEM, the particles of the two
  colliding agglomerates) from the same events, with :func:`pyhybrid.plots.fig2_steps`
  (``--figure``; one file per mode, the first mode at the given path, the others with
  ``_<mode>`` before the suffix; in fast mode the steps are the resolved DEM steps only).

How the phase split is obtained: the core reports only its total resolved wall time
(``wall_time_resolved``), its resolved step count, and the times of the first contact and of
t_r.  The collisions run with ``trace_every = K`` (``--trace-every``, default 64): the core
records the time of every K-th resolved step, and each such row stands for the K steps
ending there; a row earlier than the first contact counts as soft approach, one before t_r as
contact, the rest as after t_r (the fewer than K steps after the last row are split by time).
The resolved steps per phase are thus exact to K steps at each phase boundary.  The resolved
wall time is then apportioned to the three resolved phases by their share of the resolved
steps, assuming the same cost per step in every phase: this part is an estimate (a contact
step does a little more contact work than an approach step; the O(N^2) Coulomb sum of every
step is the same).  The trace costs one energy evaluation every K steps (about 1 / (4 K) of
the resolved time) and a fixed buffer per collision (in the "core setup/outputs" row).

``--compare A.json B.json`` runs nothing: for every charge and mode in both records (two
builds or settings run side by side) it prints the wall time [s] and the resolved steps of
each to every 10 yr and to the last time both reached, and A / B of each.

Nothing is asserted about timings.  The machine's load shows in every number: run it alone.

    python bench/population_cost.py                        # 3 charges x 2 modes x 600 s
    python bench/population_cost.py --compare before.json after.json
    python bench/population_cost.py --charges 1.1 0.9 --budget-s 300 \\
        --json population_cost.json --figure population_cost_fig2.png
    python bench/population_cost.py --quick --json cost.json --figure fig2.png
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import json
import math
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.integrate import trapezoid

import pyhybrid as ph
from pyhybrid import paper, plots
from pyhybrid.agglomerate import Agglomerate
from pyhybrid.config import KMCConfig, load_config, parse_config
from pyhybrid.core import core_build_hash
from pyhybrid.errors import NoCollision
from pyhybrid.kmc import YEAR_TAU, DemBackend, Outcome, Population, make_kernel, population_rng
from pyhybrid.outcomes import CLASSES

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_CONFIG = ROOT / "config" / "paper.yaml"
MODES = ("paper", "fast")
#: end time of the paper's populations [yr] (projection target)
T_PROJECT_YR = paper.T_END_YR
#: the phases of the wall-time split, in the order printed
PHASES = ("rigid_flight", "soft_approach", "contact", "after_recede", "core_setup",
          "collision_python", "kmc_bookkeeping")  # fmt: skip
PHASE_LABELS = {
    "rigid_flight": "rigid flight", "soft_approach": "soft approach", "contact": "contact",
    "after_recede": "after t_r", "core_setup": "core setup/outputs",
    "collision_python": "collision wrapper", "kmc_bookkeeping": "KMC bookkeeping",
}  # fmt: skip
#: the resolved phases, split by the trace
RESOLVED = ("soft_approach", "contact", "after_recede")
#: the outcome classes, in the order printed (unknown only shown when it occurs)
KINDS = ("miss", "sticking", "bouncing", "mass_transfer", "erosion", "fragmentation", "unknown")
KIND_LABELS = {
    "miss": "pass-by (miss)", "sticking": "merge", "bouncing": "bounce",
    "mass_transfer": "mass transfer", "erosion": "erosion", "fragmentation": "fragmentation",
    "unknown": "unknown",
}  # fmt: skip


# --------------------------------------------------------------------------------------------
# the recording backend
# --------------------------------------------------------------------------------------------


def _interval_split(t0: float, t1: float, t_fc: float, t_r: float) -> np.ndarray:
    """Lengths of [t0, t1] inside [0, t_fc), [t_fc, t_r) and [t_r, inf) [tau]."""
    edges = ((0.0, t_fc), (t_fc, t_r), (t_r, math.inf))
    return np.array([max(0.0, min(t1, hi) - max(t0, lo)) for lo, hi in edges])


def phase_steps(trace_t: np.ndarray, steps: int, every: int, t_fc: float, t_r: float,
                t_end: float) -> np.ndarray:  # fmt: skip
    """Resolved steps of one collision in soft approach, contact and after t_r.

    Parameters
    ----------
    trace_t : float array
        Times [tau] of the trace rows written at every ``every``-th resolved step (the row
        of the initial state at t = 0 excluded).
    steps : int
        Resolved steps of the collision.
    t_fc, t_r, t_end : float
        First contact between the bodies (NaN: never), t_r (NaN: not reached) and the end
        of the collision [tau] (physics.md section 7).

    Returns
    -------
    int array (3,)
        Steps per phase; they add up to ``steps``.  Each row stands for the ``every`` steps
        ending at it; the steps after the last row are split by the time each phase has in
        the interval from the last row to the end (an estimate for fewer than ``every``
        steps, or for all steps after the trace buffer filled up).
    """
    t_r = math.inf if math.isnan(t_r) else t_r
    t_fc = t_r if math.isnan(t_fc) else min(t_fc, t_r)
    # a row at t stands for the steps ending at t: it belongs to the phase that contains t
    # (a step that ends exactly at the first contact is the first contact step)
    rows = np.array([np.count_nonzero(trace_t < t_fc),
                     np.count_nonzero((trace_t >= t_fc) & (trace_t < t_r)),
                     np.count_nonzero(trace_t >= t_r)], np.int64)  # fmt: skip
    out = rows * every
    rest = steps - int(out.sum())
    if rest > 0:
        t_last = float(trace_t[-1]) if trace_t.size else 0.0
        share = _interval_split(t_last, max(t_end, t_last), t_fc, t_r)
        if share.sum() > 0:
            part = np.floor(rest * share / share.sum()).astype(np.int64)
            part[int(np.argmax(share))] += rest - int(part.sum())
        else:
            part = np.zeros(3, np.int64)
            part[int(np.searchsorted([t_fc, t_r], t_last, side="right"))] = rest
        out = out + part
    return out


@dataclass
class RecordingBackend:
    """:class:`pyhybrid.kmc.DemBackend` (the same collision, the same random numbers) that
    also records, per call, the core's statistics, the wall times of the call and the
    resolved steps per phase (from a trace every ``trace_every`` steps, :func:`phase_steps`).

    ``records`` gets one dict per call, NoCollision included (``status`` 1)."""

    dem: DemBackend
    trace_every: int = 64
    name: str = "dem"
    records: list[dict[str, Any]] = field(default_factory=list)

    def __call__(self, a: Agglomerate, b: Agglomerate, v: float,
                 rng: np.random.Generator) -> Outcome:  # fmt: skip
        t0 = time.perf_counter()
        rec: dict[str, Any] = {"n_dem": a.size + b.size, "status": 1, "steps": 0,
                               "rigid_steps": 0, "wall_core": 0.0, "wall_resolved": 0.0,
                               "wall_rigid": 0.0, "phase_steps": np.zeros(3, np.int64),
                               "capped": 0}  # fmt: skip
        try:
            res = self.dem.run(a, b, v, rng, trace_every=self.trace_every)
        except NoCollision:
            rec["wall_backend"] = time.perf_counter() - t0
            self.records.append(rec)
            raise
        s = res.stats
        trace_t = res.trace["t"].to_numpy()[1:] if res.trace is not None else np.zeros(0)
        rec.update(
            status=0, steps=int(s["resolved_steps"]), rigid_steps=int(s["rigid_steps"]),
            wall_core=float(s["wall_time"]), wall_resolved=float(s["wall_time_resolved"]),
            wall_rigid=float(s["wall_time_rigid"]), capped=int(s["capped"]),
            phase_steps=phase_steps(trace_t, int(s["resolved_steps"]), self.trace_every,
                                    float(s["first_contact_time"]), float(s["recede_time"]),
                                    float(s["simulated_time"])),
        )  # fmt: skip
        rec["wall_backend"] = time.perf_counter() - t0
        self.records.append(rec)
        return Outcome(res.fragments, res.stats)


# --------------------------------------------------------------------------------------------
# one population for a budget
# --------------------------------------------------------------------------------------------


@dataclass
class Run:
    """The measured run of one population: its events (with the wall time of each KMC event
    [s]), the backend records of the same events, the total wall time and why it stopped."""

    charge: float
    mode: str
    population: Population
    event_wall: np.ndarray
    records: list[dict[str, Any]]
    setup_s: float
    total_s: float
    stopped: str


def run_population(config: KMCConfig, charge: float, index: int, budget_s: float,
                   trace_every: int) -> Run:  # fmt: skip
    """Evolve population ``index`` of ``charge`` as :func:`pyhybrid.evolve` does (physics.md
    section 8), event by event, until ``config.t_end_yr`` or until ``budget_s`` seconds of
    wall time have passed (checked between events, so the last collision may overshoot)."""
    charge = config.check_run(charge, index)
    backend = RecordingBackend(DemBackend(config.contact, config.collision_mode,
                                          config.cross_section_extent), trace_every)  # fmt: skip
    t0 = time.perf_counter()
    rng = population_rng(config.seed, charge, index)
    times = [t * YEAR_TAU for t in config.output_times_yr]
    pop = Population.initial(config.n_dimers, charge, rng=rng, kernel=make_kernel(config),
                             backend=backend, gas=config.gas, contact=config.contact,
                             top_up=config.top_up, output_times_tau=times)  # fmt: skip
    setup = time.perf_counter() - t0
    t_end = config.t_end_yr * YEAR_TAU
    walls: list[float] = []
    stopped = "budget"
    while time.perf_counter() - t0 < budget_s:
        n_rec = len(backend.records)
        ts = time.perf_counter()
        happened = pop.step(t_end)
        dt = time.perf_counter() - ts
        if not happened:
            stopped = "t_end" if pop.gamma_zero_time is None else "zero_rate"
            break
        if len(backend.records) != n_rec + 1:
            raise RuntimeError("expected one backend call per KMC event")
        walls.append(dt)
    total = time.perf_counter() - t0
    return Run(charge, config.collision_mode, pop, np.array(walls), backend.records, setup,
               total, stopped)  # fmt: skip


# --------------------------------------------------------------------------------------------
# analysis of a run
# --------------------------------------------------------------------------------------------


def _finite(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def cost_windows(t: np.ndarray, w: np.ndarray, m: np.ndarray, w0: float,
                 n_windows: int) -> list[dict[str, Any]]:  # fmt: skip
    """Windows of equally many events: wall [s] over simulated time [yr] of each, and the
    mean <M> of its events.  ``t``, ``w``: time [yr] and cumulative wall [s] after each event;
    ``w0``: the wall before the first event."""
    n = t.size
    k = max(1, min(n_windows, n // 2))
    edges = np.linspace(0, n, k + 1).astype(int)
    out = []
    for i0, i1 in zip(edges[:-1], edges[1:], strict=True):
        if i1 <= i0:
            continue
        ta, wa = (t[i0 - 1], w[i0 - 1]) if i0 > 0 else (0.0, w0)
        dt, dw = float(t[i1 - 1] - ta), float(w[i1 - 1] - wa)
        out.append({"t_from_yr": float(ta), "t_to_yr": float(t[i1 - 1]), "events": int(i1 - i0),
                    "wall_s": dw, "s_per_yr": dw / dt if dt > 0 else math.nan,
                    "mean_size": float(np.mean(m[i0:i1]))})  # fmt: skip
    return out


def fit_time_law(t: np.ndarray, w: np.ndarray) -> dict[str, Any] | None:
    """W(t) = a t^p [s] fitted in log-log on 40 log-spaced times in [t_last / 10, t_last]
    (W interpolated between events); None with fewer than 10 events in that range."""
    if t.size < 2 or not t[-1] > 0:
        return None
    lo = max(t[-1] / 10.0, float(t[0]))
    if np.count_nonzero(t >= lo) < 10 or not t[-1] > lo:
        return None
    grid = np.geomspace(lo, t[-1], 40)
    wg = np.interp(grid, t, w)
    p, log_a = np.polyfit(np.log(grid), np.log(wg), 1)
    return {"law": "W(t) = a t^p", "a_s": float(math.exp(log_a)), "p": float(p),
            "fit_from_yr": float(lo), "fit_to_yr": float(t[-1])}  # fmt: skip


def fit_size_law(windows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """dW/dt = b <M>^k [s/yr] fitted in log-log to the windows; None with fewer than 3
    windows or a range of <M> below 5 %."""
    ok = [x for x in windows if x["s_per_yr"] > 0 and math.isfinite(x["s_per_yr"])]
    if len(ok) < 3:
        return None
    m = np.array([x["mean_size"] for x in ok])
    c = np.array([x["s_per_yr"] for x in ok])
    if m.max() < 1.05 * m.min():
        return None
    k, log_b = np.polyfit(np.log(m), np.log(c), 1)
    return {"law": "dW/dt = b <M>^k", "b_s_per_yr": float(math.exp(log_b)), "k": float(k),
            "mean_size_from": float(m.min()), "mean_size_to": float(m.max()),
            "windows": len(ok)}  # fmt: skip


def projections(charge: float, t_reached: float, wall: float, finished: bool,
                time_fit: dict[str, Any] | None, size_fit: dict[str, Any] | None,
                latest_rate: float) -> dict[str, Any]:  # fmt: skip
    """Projected wall time to :data:`T_PROJECT_YR` [h] (module docstring: the three ways)."""
    T = T_PROJECT_YR
    out: dict[str, Any] = {"t_project_yr": T}
    if finished or t_reached >= T:
        h = wall / 3600.0
        return {**out, "time_law_h": h, "size_law_h": h, "latest_rate_h": h,
                "note": "reached the end time: measured"}  # fmt: skip
    out["time_law_h"] = (time_fit["a_s"] * T ** time_fit["p"] / 3600.0) if time_fit else None
    if size_fit and paper.has_charge(charge):
        tt = np.linspace(t_reached, T, 2000)
        rate = size_fit["b_s_per_yr"] * paper.paper_mean_size(charge, tt) ** size_fit["k"]
        out["size_law_h"] = (wall + float(trapezoid(rate, tt))) / 3600.0
    else:
        out["size_law_h"] = None
    out["latest_rate_h"] = ((wall + latest_rate * (T - t_reached)) / 3600.0
                            if math.isfinite(latest_rate) else None)  # fmt: skip
    return out


def summarize(run: Run, n_windows: int) -> dict[str, Any]:
    """The record of one run (module docstring): cost, fits, projections, breakdowns."""
    pop = run.population
    ev = pop.events.arrays()
    n = len(pop.events)
    t = np.asarray(ev["time_yr"], np.float64)
    size = np.asarray(ev["n_particles"], np.float64) / np.asarray(ev["n_agglomerates"])
    w = run.setup_s + np.cumsum(run.event_wall)
    t_reached = pop.time / YEAR_TAU
    finished = run.stopped != "budget"
    status = np.asarray(ev["status"], np.int64)
    cls = np.asarray(ev["outcome_class"], np.int64)
    recs = run.records

    windows = cost_windows(t, w, size, run.setup_s, n_windows)
    latest = windows[-1] if windows else None
    latest_rate = latest["s_per_yr"] if latest else math.nan
    time_fit = fit_time_law(t, w)
    size_fit = fit_size_law(windows)

    # event kinds: share of the events and of the wall of their KMC events
    ev_wall = run.event_wall
    kinds: dict[str, Any] = {}
    for code, name in CLASSES.items():
        sel = cls == code
        kw = float(ev_wall[sel].sum())
        kinds[name] = {
            "events": int(sel.sum()), "fraction_events": float(sel.sum()) / n if n else 0.0,
            "wall_s": kw, "fraction_wall": kw / float(ev_wall.sum()) if n else 0.0,
            "mean_ms_per_event": 1e3 * kw / int(sel.sum()) if sel.any() else None,
        }  # fmt: skip
    kinds["miss"]["no_collision_events"] = int(np.sum(status == 1))

    # phases: the core's rigid wall, the resolved wall by step share, the rest outside
    phase_wall = dict.fromkeys(PHASES, 0.0)
    steps_ph = np.zeros(3, np.int64)
    cross = {name: dict.fromkeys(PHASES[:4], 0.0) for name in CLASSES.values()}
    for rec, code in zip(recs, cls, strict=True):
        ps = rec["phase_steps"]
        steps_ph += ps
        split = (rec["wall_resolved"] * ps / rec["steps"] if rec["steps"] > 0
                 else np.array([rec["wall_resolved"], 0.0, 0.0]))  # fmt: skip
        phase_wall["rigid_flight"] += rec["wall_rigid"]
        cross[CLASSES[int(code)]]["rigid_flight"] += rec["wall_rigid"]
        for ph_name, x in zip(RESOLVED, split, strict=True):
            phase_wall[ph_name] += float(x)
            cross[CLASSES[int(code)]][ph_name] += float(x)
        phase_wall["core_setup"] += rec["wall_core"] - rec["wall_resolved"] - rec["wall_rigid"]
        phase_wall["collision_python"] += rec["wall_backend"] - rec["wall_core"]
    backend_wall = sum(r["wall_backend"] for r in recs)
    phase_wall["kmc_bookkeeping"] = run.total_s - backend_wall
    rigid_steps = int(sum(r["rigid_steps"] for r in recs))
    phases = {p: {"wall_s": phase_wall[p], "fraction_wall": phase_wall[p] / run.total_s}
              for p in PHASES}  # fmt: skip
    for p, s in zip(RESOLVED, steps_ph, strict=True):
        phases[p]["steps"] = int(s)
    phases["rigid_flight"]["steps"] = rigid_steps

    dem = status == 0
    res_steps = np.array([r["steps"] for r in recs], np.int64)
    core = np.array([r["wall_core"] for r in recs])
    per_collision = {
        "dem_collisions": int(dem.sum()),
        "resolved_steps_mean": float(res_steps[dem].mean()) if dem.any() else None,
        "rigid_steps_mean": (float(np.mean([r["rigid_steps"] for r in recs if r["status"] == 0]))
                             if dem.any() else None),
        "core_ms_mean": float(1e3 * core[dem].mean()) if dem.any() else None,
        "n_dem_mean": float(np.mean((ev["size_i"] + ev["size_j"])[dem])) if dem.any() else None,
        "capped": int(sum(r["capped"] > 0 for r in recs)),
    }  # fmt: skip
    return {
        "charge": run.charge, "mode": run.mode, "stopped": run.stopped,
        "t_reached_yr": t_reached, "wall_s": run.total_s, "setup_s": run.setup_s,
        "events": n, "dem_collisions": int(dem.sum()), "no_collision_events": int((~dem).sum()),
        "top_ups": pop.n_top_ups, "n_agglomerates": pop.n_agglomerates,
        "n_particles": pop.n_particles, "mean_size": pop.mean_size,
        "cost": {
            "mean_s_per_yr": run.total_s / t_reached if t_reached > 0 else None,
            "latest_window": latest,
        },
        "windows": windows, "time_fit": time_fit, "size_fit": size_fit,
        "projection": projections(run.charge, t_reached, run.total_s, finished, time_fit,
                                  size_fit, latest_rate),
        "event_kinds": kinds, "phases": phases,
        "phase_wall_total_s": float(sum(phase_wall.values())),
        "phase_wall_by_kind_s": cross,
        "phase_split": (f"resolved steps per phase from a trace row every {recs_every(run)} "
                        "resolved steps; resolved wall apportioned by step share (estimate)"),
        "per_collision": per_collision,
        "events_table": {
            "time_yr": [round(float(x), 6) for x in t],
            "n_dem": [int(x) for x in ev["size_i"] + ev["size_j"]],
            "status": [int(x) for x in status],
            "steps": [int(x) for x in res_steps],
            "rigid_steps": [int(r["rigid_steps"]) for r in recs],
            "outcome_class": [int(x) for x in cls],
            "wall_s": [float(f"{x:.6g}") for x in ev_wall],
        },
    }  # fmt: skip


def recs_every(run: Run) -> int:
    be = run.population.backend
    return int(be.trace_every) if isinstance(be, RecordingBackend) else 0


def wall_at(r: dict[str, Any], tc: float) -> float:
    """Wall time [s] of run record ``r`` up to simulated time ``tc`` [yr] (its setup
    included), interpolated between events."""
    tt = np.asarray(r["events_table"]["time_yr"])
    ww = r["setup_s"] + np.cumsum(r["events_table"]["wall_s"])
    return float(np.interp(tc, np.concatenate([[0.0], tt]),
                           np.concatenate([[r["setup_s"]], ww])))  # fmt: skip


def steps_at(r: dict[str, Any], tc: float) -> int:
    """Resolved DEM steps of run record ``r`` in its events up to ``tc`` [yr]."""
    tt = np.asarray(r["events_table"]["time_yr"])
    return int(np.sum(np.asarray(r["events_table"]["steps"])[tt <= tc]))


def compare_records(a: dict[str, Any], b: dict[str, Any],
                    every_yr: float = 10.0) -> list[dict[str, Any]]:  # fmt: skip
    """Two ``--json`` records of the same charges and modes (e.g. two builds run side by
    side): per run, wall time and resolved steps of A and B to every ``every_yr`` and to
    the last time both reached, and A / B of each."""
    out = []
    runs_b = {(r["charge"], r["mode"]): r for r in b["runs"]}
    for ra in a["runs"]:
        rb = runs_b.get((ra["charge"], ra["mode"]))
        if rb is None:
            continue
        t_c = min(ra["t_reached_yr"], rb["t_reached_yr"])
        times = [float(t) for t in np.arange(every_yr, t_c, every_yr)] + [t_c]
        for t in times:
            wa, wb, sa, sb = wall_at(ra, t), wall_at(rb, t), steps_at(ra, t), steps_at(rb, t)
            out.append({"charge": ra["charge"], "mode": ra["mode"], "t_yr": t,
                        "wall_a_s": wa, "wall_b_s": wb, "wall_a_over_b": wa / wb,
                        "steps_a": sa, "steps_b": sb,
                        "steps_a_over_b": sa / sb if sb > 0 else None})  # fmt: skip
    return out


def mode_ratios(rows: list[dict[str, Any]], charges: list[float]) -> list[dict[str, Any]]:
    """paper / fast of the same charge, measured in this run."""
    out = []
    for q in charges:
        by = {r["mode"]: r for r in rows if r["charge"] == q}
        if not {"paper", "fast"} <= set(by):
            continue
        p, f = by["paper"], by["fast"]
        t_c = min(p["t_reached_yr"], f["t_reached_yr"])

        def ratio(a: Any, b: Any) -> float | None:
            return a / b if a is not None and b is not None and b > 0 else None

        wp, wf = wall_at(p, t_c), wall_at(f, t_c)
        out.append({
            "charge": q, "common_time_yr": t_c,
            "wall_to_common_time_s": {"paper": wp, "fast": wf, "paper_over_fast": ratio(wp, wf)},
            "mean_s_per_yr": {m: by[m]["cost"]["mean_s_per_yr"] for m in MODES}
            | {"paper_over_fast": ratio(p["cost"]["mean_s_per_yr"], f["cost"]["mean_s_per_yr"])},
            "core_ms_per_collision": {m: by[m]["per_collision"]["core_ms_mean"] for m in MODES}
            | {"paper_over_fast": ratio(p["per_collision"]["core_ms_mean"],
                                        f["per_collision"]["core_ms_mean"])},
            "resolved_steps_per_collision": {m: by[m]["per_collision"]["resolved_steps_mean"]
                                             for m in MODES}
            | {"paper_over_fast": ratio(p["per_collision"]["resolved_steps_mean"],
                                        f["per_collision"]["resolved_steps_mean"])},
            "projected_98yr_time_law_h": {m: by[m]["projection"]["time_law_h"] for m in MODES}
            | {"paper_over_fast": ratio(p["projection"]["time_law_h"],
                                        f["projection"]["time_law_h"])},
        })  # fmt: skip
    return out


# --------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------


def _f(x: Any, fmt: str = ".3g") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head),
            *("| " + " | ".join(r) + " |" for r in rows)]  # fmt: skip


def report(rows: list[dict[str, Any]], ratios: list[dict[str, Any]],
           args: argparse.Namespace) -> str:  # fmt: skip
    """The printed tables."""
    lines = [
        f"One population of {args.dimers} dimers per charge and mode (config "
        f"{args.config_name}, population {args.population}, seed {args.seed_used}), "
        f"wall budget {args.budget_s:g} s each, towards t = {T_PROJECT_YR:g} yr.",
        "",
        "Cost: W = wall time [s]; cost per simulated year [s/yr] as the mean over the run and in "
        "the latest window (the last of equally-many-event windows); fits W(t) = a t^p "
        "(t in yr) and dW/dt = b <M>^k; projected wall to 98 yr [h] by (1) a 98^p, "
        "(2) W + integral of b <M>(t)^k along the paper's Table 2 <M>(t), "
        "(3) W + latest rate x remaining years.",
        "",
    ]
    head = ["q", "mode", "t reached [yr]", "wall [s]", "events", "<M> [particles]",
            "mean [s/yr]", "latest [s/yr] (t [yr])", "p", "a [s]", "k", "b [s/yr]",
            "(1) 98 yr [h]", "(2) 98 yr [h]", "(3) 98 yr [h]"]  # fmt: skip
    body = []
    for r in rows:
        lw = r["cost"]["latest_window"] or {}
        tf, sf, pr = r["time_fit"] or {}, r["size_fit"] or {}, r["projection"]
        body.append([
            f"{r['charge']:g}", r["mode"], f"{r['t_reached_yr']:.3g}", f"{r['wall_s']:.0f}",
            str(r["events"]), f"{r['mean_size']:.3f}", _f(r["cost"]["mean_s_per_yr"]),
            f"{_f(lw.get('s_per_yr'))} ({_f(lw.get('t_from_yr'))}-{_f(lw.get('t_to_yr'))})",
            _f(tf.get("p")), _f(tf.get("a_s")), _f(sf.get("k")), _f(sf.get("b_s_per_yr")),
            _f(pr["time_law_h"]), _f(pr["size_law_h"]), _f(pr["latest_rate_h"]),
        ])  # fmt: skip
    lines += _table(head, body)

    shown = [k for k in KINDS if k != "unknown" or any(r["event_kinds"][k]["events"] for r in rows)]
    lines += ["", "Event kinds (outcome classes, each its own column): % of the events / % of "
              "the wall time of the KMC events; pass-by includes the events stopped by the "
              "Coulomb barrier before the DEM (count in brackets).", ""]  # fmt: skip
    body = []
    for r in rows:
        k = r["event_kinds"]
        cells = []
        for name in shown:
            c = f"{100 * k[name]['fraction_events']:.1f} / {100 * k[name]['fraction_wall']:.1f}"
            if name == "miss":
                c += f" ({k['miss']['no_collision_events']})"
            cells.append(c)
        body.append([f"{r['charge']:g}", r["mode"], *cells])
    lines += _table(["q", "mode", *(f"{KIND_LABELS[n]} [%ev / %wall]" for n in shown)], body)

    lines += ["", "Mean wall per event of each kind [ms]:", ""]
    body = [[f"{r['charge']:g}", r["mode"],
             *(_f(r["event_kinds"][n]["mean_ms_per_event"], ".1f") for n in shown)]
            for r in rows]  # fmt: skip
    lines += _table(["q", "mode", *(f"{KIND_LABELS[n]} [ms]" for n in shown)], body)

    lines += ["", "Phases: % of the total wall time (the rows add up to it); resolved phases "
              f"split by step share from a trace row every {args.trace_every} steps (estimate, "
              "module docstring); steps in brackets [10^6] (rigid: adaptive ODE steps).", ""]
    body = []
    for r in rows:
        ph_ = r["phases"]
        cells = []
        for p in PHASES:
            c = f"{100 * ph_[p]['fraction_wall']:.1f}"
            if "steps" in ph_[p]:
                c += f" ({ph_[p]['steps'] / 1e6:.3g})"
            cells.append(c)
        body.append([f"{r['charge']:g}", r["mode"], *cells,
                     f"{r['phase_wall_total_s']:.1f} = {r['wall_s']:.1f}"])  # fmt: skip
    lines += _table(["q", "mode", *(f"{PHASE_LABELS[p]} [%]" for p in PHASES),
                     "sum = total [s]"], body)  # fmt: skip

    lines += ["", "Per DEM collision (events that ran the core): mean N_DEM [particles], "
              "resolved steps, rigid steps, core wall [ms], capped collisions.", ""]
    body = []
    for r in rows:
        c = r["per_collision"]
        body.append([f"{r['charge']:g}", r["mode"], str(c["dem_collisions"]),
                     _f(c["n_dem_mean"], ".3g"), _f(c["resolved_steps_mean"], ".4g"),
                     _f(c["rigid_steps_mean"], ".3g"), _f(c["core_ms_mean"], ".3g"),
                     str(c["capped"])])  # fmt: skip
    lines += _table(["q", "mode", "collisions", "<N_DEM>", "resolved steps", "rigid steps",
                     "core [ms]", "capped"], body)  # fmt: skip

    if ratios:
        lines += ["", "Mode ratios paper / fast, same charge, this run (wall to the common "
                  "simulated time: both runs interpolated at the smaller t reached):", ""]
        body = []
        for x in ratios:
            for key, label in (("wall_to_common_time_s", f"wall to t = {x['common_time_yr']:.3g}"
                                                         " yr [s]"),
                               ("mean_s_per_yr", "mean cost [s/yr]"),
                               ("core_ms_per_collision", "core per collision [ms]"),
                               ("resolved_steps_per_collision", "resolved steps per collision"),
                               ("projected_98yr_time_law_h", "projected 98 yr, (1) [h]")):
                d = x[key]
                body.append([f"{x['charge']:g}", label, _f(d["paper"], ".4g"),
                             _f(d["fast"], ".4g"), _f(d["paper_over_fast"], ".3g")])  # fmt: skip
        lines += _table(["q", "quantity", "paper", "fast", "paper / fast"], body)
    return "\n".join(lines)


def write_figures(rows: list[dict[str, Any]], modes: list[str], path: str) -> dict[str, str]:
    """Fig. 2 per mode (module docstring); returns mode -> path."""
    out: dict[str, str] = {}
    base = Path(path)
    for k, mode in enumerate(modes):
        data = {}
        for r in rows:
            if r["mode"] != mode:
                continue
            e = r["events_table"]
            data[f"{r['charge']:g}"] = pd.DataFrame({"status": e["status"], "steps": e["steps"],
                                                     "n_dem": e["n_dem"]})  # fmt: skip
        if not data:
            continue
        p = base if k == 0 else base.with_name(f"{base.stem}_{mode}{base.suffix}")
        fig = plots.fig2_steps(data, [])
        what = "resolved DEM steps" if mode == "fast" else "DEM steps"
        fig.axes[0].set_title(f"{mode} mode: {what} per collision (one population per charge)",
                              fontsize=9)  # fmt: skip
        plots.save(fig, [p])
        out[mode] = str(p)
    return out


def _clean(x: Any) -> Any:
    """JSON-safe copy: NaN / inf -> None, numpy scalars and arrays -> Python."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return _finite(float(x))
    return x


def write_json(path: str, record: dict[str, Any]) -> None:
    """The record with indentation, each run's per-event arrays on one line each."""
    tables = {}
    for k, r in enumerate(record["runs"]):
        tables[k] = r["events_table"]
        r["events_table"] = f"@@events{k}@@"
    text = json.dumps(_clean(record), indent=1)
    for k, tab in tables.items():
        compact = "{" + ", ".join(f'"{name}": {json.dumps(_clean(col), separators=(",", ":"))}'
                                  for name, col in tab.items()) + "}"  # fmt: skip
        text = text.replace(f'"@@events{k}@@"', compact)
        record["runs"][k]["events_table"] = tab
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text + "\n")


# --------------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------------


def config_for(base: KMCConfig, charge: float, mode: str, args: argparse.Namespace) -> KMCConfig:
    """The base configuration with this charge, mode, size and seed (no checkpoints)."""
    data = base.to_dict()
    data.update(charges=[charge], collision_mode=mode, n_dimers=args.dimers,
                seed=args.seed_used, populations=max(base.populations, args.population + 1),
                checkpoint_every_collisions=0, checkpoint_every_seconds=0.0)  # fmt: skip
    return parse_config(data)


def _positive(text: str) -> float:
    v = float(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def _positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return v


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--charges", type=float, nargs="+", default=None,
                    help="charge factors q / q_ref (default 0.9 1.0 1.1; --quick: 1.1)")
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=MODES)
    ap.add_argument("--budget-s", type=_positive, default=600.0,
                    help="wall-clock budget per population [s] (default %(default)g)")
    ap.add_argument("--dimers", type=_positive_int, default=None,
                    help="N_A,init (default: the config's, 500 in the paper)")
    ap.add_argument("--seed", type=int, default=None, help="base seed (default: the config's)")
    ap.add_argument("--population", type=int, default=0, help="population index (seed part)")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG),
                    help="run configuration (its kmc section; default config/paper.yaml)")
    ap.add_argument("--trace-every", type=_positive_int, default=64,
                    help="trace row every K resolved steps for the phase split (default 64)")
    ap.add_argument("--windows", type=_positive_int, default=10,
                    help="windows of equally many events for the cost rate (default 10)")
    ap.add_argument("--quick", action="store_true",
                    help="a tiny size for the tests: 20 dimers, q = 1.1, 5 s per population")
    ap.add_argument("--json", help="write the full record here")
    ap.add_argument("--figure", help="Fig. 2 (PNG/PDF by suffix) here, one file per mode")
    ap.add_argument("--compare", nargs=2, metavar=("A.json", "B.json"),
                    help="run nothing: wall time and resolved steps of two records to the "
                         "same simulated times, and A / B")  # fmt: skip
    args = ap.parse_args(argv)
    if args.compare:
        a, b = (json.loads(Path(f).read_text()) for f in args.compare)
        rows_c = compare_records(a, b)
        if not rows_c:
            ap.error("the two records have no charge and mode in common")
        print(f"A = {args.compare[0]}, B = {args.compare[1]}")
        head = ["q", "mode", "t [yr]", "wall A [s]", "wall B [s]", "A / B", "steps A",
                "steps B", "A / B"]
        body = [[f"{r['charge']:g}", r["mode"], f"{r['t_yr']:.4g}", f"{r['wall_a_s']:.0f}",
                 f"{r['wall_b_s']:.0f}", f"{r['wall_a_over_b']:.2f}", str(r["steps_a"]),
                 str(r["steps_b"]), _f(r["steps_a_over_b"], ".2f")] for r in rows_c]
        print("\n".join(_table(head, body)))
        return 0
    if args.quick:
        args.dimers = args.dimers or 20
        args.charges = args.charges or [1.1]
        args.budget_s = min(args.budget_s, 5.0)
    base = load_config(args.config)
    args.charges = args.charges or [0.9, 1.0, 1.1]
    args.dimers = args.dimers or base.n_dimers
    args.seed_used = base.seed if args.seed is None else args.seed
    args.config_name = Path(args.config).name
    if args.population < 0:
        ap.error("--population must be >= 0")

    t0 = time.perf_counter()
    rows = []
    for q in args.charges:
        for mode in args.modes:
            cfg = config_for(base, q, mode, args)
            print(f"q = {q:g}, {mode} mode: {args.dimers} dimers, budget {args.budget_s:g} s ...",
                  flush=True)  # fmt: skip
            run = run_population(cfg, q, args.population, args.budget_s, args.trace_every)
            row = summarize(run, args.windows)
            rows.append(row)
            print(f"  t = {row['t_reached_yr']:.4g} yr after {row['events']} events, "
                  f"<M> = {row['mean_size']:.3f}, {row['wall_s']:.1f} s ({row['stopped']})",
                  flush=True)  # fmt: skip
    ratios = mode_ratios(rows, args.charges)
    text = report(rows, ratios, args)
    print()
    print(text, flush=True)
    figures = write_figures(rows, args.modes, args.figure) if args.figure else {}
    wall = time.perf_counter() - t0
    print(f"\ntotal wall time {wall:.0f} s", flush=True)
    if args.json:
        record = {
            "command": " ".join(["python", "bench/population_cost.py", *sys.argv[1:]]),
            "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "machine": platform.platform(), "python": platform.python_version(),
            "pyhybrid": ph.__version__, "core_build_hash": core_build_hash(),
            "settings": {"config": args.config_name, "dimers": args.dimers,
                         "seed": args.seed_used, "population": args.population,
                         "budget_s": args.budget_s, "trace_every": args.trace_every,
                         "windows": args.windows, "t_end_yr": base.t_end_yr,
                         "t_project_yr": T_PROJECT_YR, "contact": dataclasses.asdict(base.contact)},
            "methods": {
                "cost_mean": "total wall / simulated years reached [s/yr]",
                "cost_latest": "last window of equally many events: its wall / its years",
                "time_fit": "W(t) = a t^p, log-log least squares on 40 log-spaced times "
                            "in [t_last/10, t_last]",
                "size_fit": "dW/dt = b <M>^k, log-log least squares over the windows",
                "projection": "(1) time_law_h = a 98^p; (2) size_law_h = W + integral of "
                              "b <M>(t)^k from t_reached to 98 yr along the paper's Table 2 "
                              "<M>(t); (3) latest_rate_h = W + latest rate x (98 - t_reached)",
                "phases": "rigid_flight: core's rigid-phase wall; soft_approach / contact / "
                          "after_recede: core's resolved wall x share of the resolved steps "
                          "(steps per phase from the sampled trace; estimate); core_setup: "
                          "core call wall - resolved - rigid; collision_python: backend call "
                          "- core call; kmc_bookkeeping: total - backend calls",
                "event_kinds": "outcome classes of pyhybrid.outcomes; wall = wall of the "
                               "whole KMC event",
            },
            "wall_s": wall, "runs": rows, "mode_ratios": ratios, "figures": figures,
        }  # fmt: skip
        write_json(args.json, record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
