"""Population-level equivalence of collision-mode variants (not a test; README "Collision
modes", issue "a paper-parameter population in under 30 minutes").

One protocol for every variant of the collision core: run the same populations (same
config, same seeds, so population i of every variant starts from the same dimers and draws
the same first random numbers) in paper mode and in each variant, then compare the
ensembles observable by observable with the populations as the independent samples:

- at each time t of ``--times`` (the latest is the run's end): the mean size <M>(t) and the
  number of agglomerates N_A(t) of every population (state after its last event at or
  before t, physics.md section 9), the KMC events up to t and the collisions in which the
  bodies touched up to t;
- the number of top-ups by the end and the time of the first top-up [yr] (populations
  that topped up);
- the size distribution at the end, pooled over the populations of a variant (the paper's
  combined population): the Kolmogorov-Smirnov distance between the pooled distributions,
  with a permutation p-value that permutes whole populations between the two ensembles (the
  sizes within one population are not independent); and its exponential tail M*, Table 2's
  maximum-likelihood fit (physics.md section 9, ``pyhybrid.analysis.asd``) over M >= 2 <M>
  (the default run's Table 2 starts at 3 <M>; in 32 populations of <M> = 4.4 the tail then
  holds about 130 agglomerates instead of 50), with the permutation p-value of
  |M*_variant - M*_ref| from the same permutations;
- the structure of the agglomerates at the end (``pyhybrid.structure``, from the exact
  final state), per population: the fractal dimension D_f of M = k_f r_g^D_f fitted over
  its agglomerates of at least 4 particles, and the mean filling factor and mean
  coordination number of its agglomerates of at least 10 particles (NaN where a population
  has too few; such populations are left out of that test).

For every scalar observable: Mann-Whitney and Kolmogorov-Smirnov two-sample p-values, the
difference of the means with a 95 % bootstrap interval (populations resampled with
replacement, seeded) relative to paper mode, Hedges' g, and the smallest difference the
ensembles could detect (two-sided 5 % test at 80 % power: 2.80 standard errors of the
difference).  A variant *passes* when, after Holm's correction over all its tests, no
p-value is below 0.05; its effect bound is the largest |relative difference| of <M>(t) and
N_A(t) that their 95 % intervals still allow.  The per-population wall times of the same run
give the speed ratio of each variant to paper mode (a loaded machine inflates both alike).

    # run (resumable: finished populations are kept; a killed run continues) and compare
    python bench/compare_ensembles.py study runs/eq --config config/config.yaml \\
        --charges 1.0 --populations 32 --dimers 50 --t-end 5 --jobs 2 --json eq.json
    # compare two existing results directories (q~{q}/pop~{i}.h5), e.g. two workflow runs
    python bench/compare_ensembles.py compare results results_paper --times 5 10
    python bench/compare_ensembles.py study runs/quick --quick       # a minute, for the tests
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import platform
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

import pyhybrid as ph
from pyhybrid.analysis.asd import fit_exponential_tail, size_distribution
from pyhybrid.analysis.structure import fractal_fits
from pyhybrid.structure import structure_table
from pyhybrid.workflow import charge_labels

sys.path.insert(0, str(Path(__file__).resolve().parent))
from job_pool import map_jobs  # noqa: E402

#: Variant name -> (collision mode, ContactParams overrides).  ``paper`` is the reference;
#: ``fast_slider2`` is fast mode with its defaults (the KMC default: switch gap,
#: normal-speed step rule, every step bound x fast_dt_factor 2, the sliders' included,
#: Coulomb impulses every 4 steps, rigid fragments after t_r, relaxation by the contact laws
#: alone); ``fast_relax`` that one with separated fragments' internal motion damped at
#: 1 / tau (the default for a while, an option now: late agglomerates grew larger with it;
#: ``fast_relax_pb`` with pass-bys damped too); ``fast_split8`` that one with the
#: impulses every 8 steps, ``fast_gap15`` with a switch gap of 1.5 d, and the other variants
#: built on ``_SLIDER2`` (candidates tried against it); ``fast_rigid_tr`` the default
#: before it (the sliders' bound not scaled: largest step 1.67e-3 tau, as every older
#: variant); ``fast_split4_nc25`` the one before that (resolved after t_r down to the
#: refreeze gap, as every older variant); ``fast_split2`` the one
#: before that (every 2 steps, impacts at n_c = 50: steps_per_contact 100 /
#: fast_dt_factor 2), ``fast_dt2`` the one before that (Coulomb
#: inside every step), ``fast_gap_normal_dt`` the one before that (largest step dt_max),
#: ``fast`` the fast mode soft within the paper's freezing window with the paper's step
#: rule (the first default).
_DT1 = {"fast_dt_factor": 1.0, "fast_coulomb_every": 0, "fast_rigid_after_recede": False,
        "fast_relax_rate": 0.0}  # fmt: skip
_NC50 = {"fast_paper_thaw": False, "dt_normal_speed": True, "fast_dt_factor": 2.0,
         "steps_per_contact": 100.0, "fast_rigid_after_recede": False,
         "slider_dt_fraction": 0.25, "fast_relax_rate": 0.0}  # fmt: skip
_NC25 = {"fast_paper_thaw": False, "dt_normal_speed": True, "fast_dt_factor": 2.0,
         "fast_coulomb_every": 4, "slider_dt_fraction": 0.25, "fast_relax_rate": 0.0}  # fmt: skip
#: today's fast-mode default (fast_slider2), the base of the variants tried against it
_SLIDER2 = {**_NC25, "fast_rigid_after_recede": True, "slider_dt_fraction": 0.5}
#: it with separated fragments damped (fast_relax, not adopted)
_RELAX = {**_SLIDER2, "fast_relax_rate": 1.0, "fast_relax_passby": False}
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "paper": ("paper", {}),
    "fast": ("fast", {"fast_paper_thaw": True, "dt_normal_speed": False, **_DT1}),
    "fast_normal_dt": ("fast", {"fast_paper_thaw": True, "dt_normal_speed": True, **_DT1}),
    "fast_gap": ("fast", {"fast_paper_thaw": False, "dt_normal_speed": False, **_DT1}),
    "fast_gap_normal_dt": ("fast", {"fast_paper_thaw": False, "dt_normal_speed": True, **_DT1}),
    "fast_dt2": ("fast", {**_NC50, "fast_coulomb_every": 0}),
    "fast_split2": ("fast", {**_NC50, "fast_coulomb_every": 2}),
    "fast_split4": ("fast", {**_NC50, "fast_coulomb_every": 4}),
    "fast_split4_nc25": ("fast", {**_NC25, "fast_rigid_after_recede": False}),
    "fast_rigid_tr": ("fast", {**_NC25, "fast_rigid_after_recede": True}),
    "fast_slider2": ("fast", _SLIDER2),
    "fast_split8": ("fast", {**_SLIDER2, "fast_coulomb_every": 8}),
    "fast_gap15": ("fast", {**_SLIDER2, "switch_gap": 1.5}),
    # the step rule x 3: n_c / 3 = 16.7 steps per contact time, steps up to 3e-3 tau
    "fast_dt3": ("fast", {**_SLIDER2, "fast_dt_factor": 3.0}),
    # velocity Verlet (one force evaluation per step) at the default step rule and x 3
    "fast_verlet": ("fast", {**_SLIDER2, "fast_verlet": True}),
    "fast_verlet3": ("fast", {**_SLIDER2, "fast_dt_factor": 3.0, "fast_verlet": True}),
    # the internal motion of separated fragments damped at 1 / tau (not adopted)
    "fast_relax": ("fast", _RELAX),
    # and the bodies of pass-bys (heated by each other's tidal field) damped by the same rule
    "fast_relax_pb": ("fast", {**_RELAX, "fast_relax_passby": True}),
}
REFERENCE = "paper"
Z_DETECT = stats.norm.ppf(0.975) + stats.norm.ppf(0.80)  # 2.80: 5 % two-sided, 80 % power
ALPHA = 0.05
N_BOOT = 2000
N_PERM = 2000
#: Observables whose 95 % intervals give a variant's effect bound (the population sizes).
BOUND_OBSERVABLES = ("mean_size@", "n_agglomerates@")
#: Smallest agglomerates [particles] of the fractal fit and of the mean filling factor and
#: coordination number (smaller ones are dimers and chains whose values are set by M alone).
STRUCTURE_FIT_MIN, STRUCTURE_MEAN_MIN = 4, 10


# --------------------------------------------------------------------------------------------
# running the ensembles
# --------------------------------------------------------------------------------------------


def variant_config(base: ph.KMCConfig, name: str) -> ph.KMCConfig:
    """``base`` with the collision mode and contact overrides of variant ``name``."""
    if name not in VARIANTS:
        raise ValueError(f"unknown variant {name!r}; known: {sorted(VARIANTS)}")
    mode, overrides = VARIANTS[name]
    contact = dataclasses.replace(base.contact, **overrides)
    return dataclasses.replace(base, collision_mode=mode, contact=contact)


def _evolve_one(job: tuple[ph.KMCConfig, float, int, str]) -> tuple[str, float]:
    cfg, q, i, out = job
    t0 = time.perf_counter()
    ph.evolve(cfg, q, i, out)
    return out, time.perf_counter() - t0


def run_ensembles(root: Path, base: ph.KMCConfig, variants: Sequence[str], jobs: int) -> None:
    """Evolve ``base.populations`` populations per charge and variant into
    ``root/<variant>/q~<q>/pop~<i>.h5``; existing result files are kept (a rerun only adds
    the missing ones, and a killed population resumes from its checkpoint)."""
    todo = []
    for name in variants:
        cfg = variant_config(base, name)
        for label, q in charge_labels(cfg.charges).items():
            d = root / name / f"q~{label}"
            d.mkdir(parents=True, exist_ok=True)
            for i in range(cfg.populations):
                out = d / f"pop~{i}.h5"
                if not out.exists():
                    todo.append((cfg, q, i, str(out)))
    # interleave the variants so that a partial run has populations of every one
    todo.sort(key=lambda job: (job[2], job[1], list(VARIANTS).index(_variant_of(job[3]))))
    run_pool(_evolve_one, todo, jobs, "populations")


def run_pool(job: Callable[[Any], tuple[Any, float]], todo: Sequence[Any], jobs: int,
             what: str) -> None:  # fmt: skip
    """``job`` on every item of ``todo`` in ``jobs`` processes, a line per finished item
    (``job`` returns its output and wall time [s])."""
    print(f"{len(todo)} {what} to run ({jobs} jobs)", flush=True)
    t0 = time.perf_counter()
    done = 0

    def report(index: int, result: tuple[Any, float]) -> None:
        nonlocal done
        done += 1
        out, wall = result
        print(f"  [{done}/{len(todo)}] {out}: {wall:.1f} s (elapsed "
              f"{time.perf_counter() - t0:.0f} s)", flush=True)  # fmt: skip

    map_jobs(job, todo, jobs, report)


def _variant_of(path: str) -> str:
    return Path(path).parent.parent.name


# --------------------------------------------------------------------------------------------
# observables of one ensemble
# --------------------------------------------------------------------------------------------


def population_observables(rec: ph.PopulationRecord, times: Sequence[float]) -> dict[str, Any]:
    """Scalar observables of one population at ``times`` [yr], its top-ups, its final sizes
    and its wall time [s]."""
    ev = rec.events
    t_ev = ev["time_yr"].to_numpy()
    touched = ev["touched"].to_numpy() == 1
    out: dict[str, Any] = {}
    for t in times:
        s = rec.sizes_at(t)
        n = int(np.searchsorted(t_ev, t, side="right"))
        out[f"mean_size@{t:g}"] = float(s.mean())
        out[f"n_agglomerates@{t:g}"] = float(s.size)
        out[f"events@{t:g}"] = float(n)
        out[f"contact_collisions@{t:g}"] = float(np.count_nonzero(touched[:n]))
    tops = t_ev[ev["topped_up"].to_numpy() > 0]
    out["top_ups"] = float(ev["topped_up"].sum())
    out["first_top_up_yr"] = float(tops[0]) if tops.size else math.nan
    out.update(final_structure(rec))
    out["final_sizes"] = rec.sizes_at(rec.end_time_yr)
    out["wall_time_s"] = float(rec.attrs.get("wall_time_s", math.nan))
    return out


def final_structure(rec: ph.PopulationRecord) -> dict[str, float]:
    """:func:`structure_summary` of a population's final agglomerates."""
    return structure_summary(structure_table(rec.final_state()))


def structure_summary(table: pd.DataFrame) -> dict[str, float]:
    """Structure observables of one population (module docstring) from its
    :func:`pyhybrid.structure.structure_table`, by :func:`pyhybrid.analysis.structure.
    fractal_fits`: ``final_d_f`` over the agglomerates of at least STRUCTURE_FIT_MIN
    particles (NaN unless the fit has a standard error: three or more of them),
    ``final_filling_factor`` and ``final_coordination`` the means over those of at least
    STRUCTURE_MEAN_MIN (NaN if there are none)."""
    one_time = table.assign(time_yr=0.0)
    fit = fractal_fits(one_time, STRUCTURE_FIT_MIN).iloc[0]
    big = fractal_fits(one_time, STRUCTURE_MEAN_MIN).iloc[0]
    return {"final_d_f": float(fit["d_f"]) if math.isfinite(fit["d_f_err"]) else math.nan,
            "final_filling_factor": float(big["filling_factor_mean"]),
            "final_coordination": float(big["coordination_number_mean"])}  # fmt: skip


def ensemble(directory: Path, times: Sequence[float] | None = None,
             ) -> dict[str, tuple[list[dict[str, Any]], list[int], float]]:  # fmt: skip
    """Charge directory name -> (observables of every population, their indices, end time
    [yr]) for a results directory (``q~*/pop~*.h5``).  ``times`` default: quarters of the
    common end time."""
    out = {}
    for qdir in sorted(directory.glob("q~*")):
        recs = [ph.read_population(f) for f in sorted(qdir.glob("pop~*.h5"))]
        if not recs:
            continue
        t_end = min(r.end_time_yr for r in recs)
        ts = list(times) if times else [t_end * k / 4 for k in (1, 2, 3, 4)]
        if max(ts) > t_end:
            raise ValueError(f"{qdir}: times {ts} beyond the common end time {t_end:g} yr")
        obs = [population_observables(r, ts) for r in recs]
        idx = [int(r.attrs.get("population", -1)) for r in recs]
        out[qdir.name] = (obs, idx, t_end)
    return out


# --------------------------------------------------------------------------------------------
# comparison
# --------------------------------------------------------------------------------------------


def _boot_diff(x: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """95 % bootstrap interval of mean(y) - mean(x)."""
    bx = x[rng.integers(0, x.size, (N_BOOT, x.size))].mean(axis=1)
    by = y[rng.integers(0, y.size, (N_BOOT, y.size))].mean(axis=1)
    lo, hi = np.percentile(by - bx, [2.5, 97.5])
    return float(lo), float(hi)


def compare_scalar(x: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> dict[str, float]:
    """Two-sample comparison of a scalar observable, reference ``x`` against variant ``y``
    (module docstring); NaNs are left out (e.g. populations that never topped up)."""
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    row: dict[str, float] = {"n_ref": x.size, "n_var": y.size}
    if x.size < 2 or y.size < 2:
        return {**row, "mw_p": math.nan, "ks_p": math.nan}
    mx, my = float(x.mean()), float(y.mean())
    sx, sy = float(x.std(ddof=1)), float(y.std(ddof=1))
    se = math.sqrt(sx**2 / x.size + sy**2 / y.size)
    pooled = math.sqrt(((x.size - 1) * sx**2 + (y.size - 1) * sy**2) / (x.size + y.size - 2))
    corr = 1 - 3 / (4 * (x.size + y.size) - 9)  # Hedges' small-sample correction
    same = bool(np.all(x == x[0]) and np.all(y == x[0]))
    lo, hi = _boot_diff(x, y, rng)
    scale = abs(mx) if mx != 0 else math.nan
    row.update(
        mean_ref=mx, mean_var=my, diff=my - mx, diff_lo=lo, diff_hi=hi,
        rel_diff=(my - mx) / scale, rel_lo=lo / scale, rel_hi=hi / scale,
        hedges_g=(my - mx) / pooled * corr if pooled > 0 else 0.0,
        detectable_rel=Z_DETECT * se / scale,
        mw_p=1.0 if same else float(stats.mannwhitneyu(x, y).pvalue),
        ks_p=float(stats.ks_2samp(x, y).pvalue),
    )  # fmt: skip
    return row


def _ks_distance(a: np.ndarray, b: np.ndarray) -> float:
    return float(stats.ks_2samp(a, b).statistic)


def tail_m_star(sizes: np.ndarray) -> float:
    """M* [particles] of the exponential tail M >= 2 <M> of pooled sizes (Table 2's
    maximum-likelihood fit, physics.md section 9,
    :func:`pyhybrid.analysis.asd.fit_exponential_tail`; NaN for fewer than 10 tail
    agglomerates)."""
    u, c = np.unique(sizes, return_counts=True)
    asd = size_distribution(u, c)
    return fit_exponential_tail(asd, 2.0 * asd.mean_size).m_star


def compare_pooled_sizes(
    x: Sequence[np.ndarray], y: Sequence[np.ndarray], rng: np.random.Generator
) -> tuple[dict[str, float], dict[str, float]]:
    """KS distance of the pooled final size distributions, and the difference of their tail
    M*, each with a permutation p-value over whole populations (module docstring)."""
    both = list(x) + list(y)
    pooled_x, pooled_y = np.concatenate(x), np.concatenate(y)
    d0 = _ks_distance(pooled_x, pooled_y)
    mx, my = tail_m_star(pooled_x), tail_m_star(pooled_y)
    dm0 = abs(my - mx)
    hits = hits_m = 0
    for _ in range(N_PERM):
        perm = rng.permutation(len(both))
        px = np.concatenate([both[k] for k in perm[: len(x)]])
        py = np.concatenate([both[k] for k in perm[len(x) :]])
        hits += _ks_distance(px, py) >= d0 - 1e-12
        hits_m += bool(abs(tail_m_star(py) - tail_m_star(px)) >= dm0 - 1e-12)
    dist = {"ks_distance": d0, "perm_p": (hits + 1) / (N_PERM + 1),
            "mean_ref": float(pooled_x.mean()), "mean_var": float(pooled_y.mean()),
            "n_ref": float(pooled_x.size), "n_var": float(pooled_y.size)}  # fmt: skip
    tail = {"m_star_ref": mx, "m_star_var": my, "rel_m_star": (my - mx) / mx,
            "perm_p": (hits_m + 1) / (N_PERM + 1) if math.isfinite(dm0) else math.nan}
    return dist, tail


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-adjusted p-values (NaN stays NaN)."""
    p = np.asarray(pvalues, np.float64)
    ok = np.flatnonzero(np.isfinite(p))
    adj = np.full(p.shape, math.nan)
    order = ok[np.argsort(p[ok])]
    running = 0.0
    for rank, k in enumerate(order):
        running = max(running, min(1.0, (ok.size - rank) * p[k]))
        adj[k] = running
    return adj.tolist()


def compare_ensembles(ref: dict[str, Any], var: dict[str, Any], seed: int = 1) -> dict[str, Any]:
    """Every observable of every charge of ``var`` against ``ref`` (outputs of
    :func:`ensemble`, matched by charge and population index), the verdict and the effect
    bound."""
    rng = np.random.default_rng(seed)
    charges = {}
    for q in sorted(set(ref) & set(var)):
        (ox, ix, _), (oy, iy, _) = ref[q], var[q]
        common = sorted(set(ix) & set(iy))
        ox = [o for o, i in zip(ox, ix, strict=True) if i in common]
        oy = [o for o, i in zip(oy, iy, strict=True) if i in common]
        names = [k for k in ox[0] if k not in ("final_sizes", "wall_time_s")]
        rows = {k: compare_scalar(np.array([o[k] for o in ox]), np.array([o[k] for o in oy]),
                                  rng) for k in names}  # fmt: skip
        rows["final_size_distribution"], rows["final_tail_m_star"] = compare_pooled_sizes(
            [o["final_sizes"] for o in ox], [o["final_sizes"] for o in oy], rng)
        wx = np.array([o["wall_time_s"] for o in ox])
        wy = np.array([o["wall_time_s"] for o in oy])
        charges[q] = {"populations": len(common), "observables": rows,
                      "wall_ratio_ref_over_var": float(np.sum(wx) / np.sum(wy))}  # fmt: skip
    tests = [(q, k, p) for q, c in charges.items() for k, r in c["observables"].items()
             for p in (r.get("mw_p", math.nan), r.get("ks_p", math.nan),
                       r.get("perm_p", math.nan)) if math.isfinite(p)]  # fmt: skip
    adjusted = holm([p for _, _, p in tests])
    worst = min(zip(adjusted, tests, strict=True), default=(math.nan, None), key=lambda t: t[0])
    bound = max((max(abs(r["rel_lo"]), abs(r["rel_hi"])) for c in charges.values()
                 for k, r in c["observables"].items() if k.startswith(BOUND_OBSERVABLES)
                 and math.isfinite(r.get("rel_lo", math.nan))), default=math.nan)  # fmt: skip
    return {"charges": charges, "n_tests": len(tests), "holm_min_p": worst[0],
            "holm_min_test": list(worst[1][:2]) if worst[1] else None,
            "passes": bool(not tests or worst[0] >= ALPHA), "effect_bound_rel": bound}


# --------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------


def print_comparison(name: str, cmp: dict[str, Any], ref: str = REFERENCE) -> None:
    """One table per charge: observable, means, relative difference with its 95 % interval,
    detectable difference, Hedges' g, p-values (against ``ref``)."""
    print(f"\n== {name} vs {ref}: {'PASS' if cmp['passes'] else 'FAIL'} "
          f"(Holm-adjusted smallest p = {cmp['holm_min_p']:.3g} of {cmp['n_tests']} tests, "
          f"{cmp['holm_min_test']}; <M>, N_A differ by at most "
          f"{cmp['effect_bound_rel']:.1%})")
    for q, c in cmp["charges"].items():
        print(f"-- {q}: {c['populations']} populations per ensemble; wall time "
              f"{ref}/{name} = {c['wall_ratio_ref_over_var']:.2f}")  # fmt: skip
        print(f"{'observable':28s} {'ref':>9s} {'variant':>9s} {'rel. diff [95 % CI]':>26s} "
              f"{'detect.':>8s} {'g':>6s} {'MW p':>6s} {'KS p':>6s}")
        for k, r in c["observables"].items():
            if "m_star_ref" in r:
                print(f"{'final tail M* (pooled)':28s} {r['m_star_ref']:9.3f} "
                      f"{r['m_star_var']:9.3f} {format(r['rel_m_star'], '+.1%'):>26s} {'':8s} "
                      f"{'':6s} {'perm':>6s} {r['perm_p']:6.3f}")  # fmt: skip
                continue
            if "ks_distance" in r:
                print(f"{'final sizes (pooled)':28s} {r['mean_ref']:9.3f} {r['mean_var']:9.3f} "
                      f"{'KS distance ' + format(r['ks_distance'], '.3f'):>26s} {'':8s} "
                      f"{'':6s} {'perm':>6s} {r['perm_p']:6.3f}")  # fmt: skip
                continue
            if "mean_ref" not in r:
                print(f"{k:28s} (fewer than two values)")
                continue
            ci = f"{r['rel_diff']:+.1%} [{r['rel_lo']:+.1%}, {r['rel_hi']:+.1%}]"
            print(f"{k:28s} {r['mean_ref']:9.3f} {r['mean_var']:9.3f} {ci:>26s} "
                  f"{r['detectable_rel']:8.1%} {r['hedges_g']:+6.2f} {r['mw_p']:6.3f} "
                  f"{r['ks_p']:6.3f}")  # fmt: skip


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def write_results(path: str, results: dict[str, Any]) -> None:
    """The comparisons of every variant, with the command and versions, as JSON."""
    meta = {"command": " ".join(sys.argv), "python": platform.python_version(),
            "pyhybrid": ph.__version__, "core_build_hash": ph.core_build_hash(),
            "machine": platform.machine()}  # fmt: skip
    Path(path).write_text(json.dumps(_jsonable({"meta": meta, "variants": results}), indent=1))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    st = sub.add_parser("study", help="run paper mode and the variants, then compare")
    st.add_argument("root", type=Path, help="directory of the runs (<variant>/q~<q>/pop~<i>.h5)")
    st.add_argument("--config", default="config/config.yaml", help="base config (kmc section)")
    st.add_argument("--variants", nargs="+", default=[v for v in VARIANTS if v != REFERENCE],
                    choices=list(VARIANTS))  # fmt: skip
    st.add_argument("--reference", default=REFERENCE, choices=list(VARIANTS),
                    help="the ensemble the variants are compared with (default: paper mode)")
    st.add_argument("--charges", type=float, nargs="+", help="charge factors (default: config)")
    st.add_argument("--populations", type=int, default=32, help="per variant and charge")
    st.add_argument("--dimers", type=int, help="N_A,init (default: config)")
    st.add_argument("--t-end", type=float, help="end time [yr] (default: config)")
    st.add_argument("--times", type=float, nargs="+", help="comparison times [yr] (default: "
                    "quarters of the end time)")  # fmt: skip
    st.add_argument("--jobs", type=int, default=1, help="populations run in parallel")
    st.add_argument("--no-run", action="store_true", help="compare what is there")
    st.add_argument("--quick", action="store_true",
                    help="4 populations of 12 dimers to 1 yr, variant fast_dt2")
    st.add_argument("--seed", type=int, default=1, help="bootstrap and permutation seed")
    st.add_argument("--json", help="write the comparison here")
    cp = sub.add_parser("compare", help="compare two results directories")
    cp.add_argument("a", type=Path, help="reference results directory (q~*/pop~*.h5)")
    cp.add_argument("b", type=Path, help="the other results directory")
    cp.add_argument("--times", type=float, nargs="+", help="[yr] (default: quarters of the end)")
    cp.add_argument("--seed", type=int, default=1)
    cp.add_argument("--json", help="write the comparison here")
    args = ap.parse_args(argv)
    warnings.filterwarnings("ignore", message="ks_2samp: Exact calculation unsuccessful")

    if args.command == "compare":
        for d in (args.a, args.b):
            if not d.is_dir():
                ap.error(f"{d} is not a directory")
        ref, var = ensemble(args.a, args.times), ensemble(args.b, args.times)
        if not set(ref) & set(var):
            ap.error(f"no charge directory (q~*) with populations in both {args.a} and {args.b}")
        results = {args.b.name: compare_ensembles(ref, var, args.seed)}
        print_comparison(args.b.name, results[args.b.name], args.a.name)
    else:
        base = ph.load_config(args.config)
        over: dict[str, Any] = {"populations": args.populations}
        if args.quick:
            over.update(n_dimers=12, t_end_yr=1.0, populations=4, output_times_yr=4)
            args.variants = ["fast_dt2"]
        if args.charges:
            over["charges"] = args.charges
        elif args.quick:
            over["charges"] = [1.0]
        if args.dimers and not args.quick:
            over["n_dimers"] = args.dimers
        if args.t_end and not args.quick:
            over.update(t_end_yr=args.t_end, output_times_yr=max(4, int(round(args.t_end * 2))))
        base = dataclasses.replace(base, checkpoint_every_collisions=100,
                                   checkpoint_every_seconds=60.0, **over)  # fmt: skip
        if args.reference in args.variants:
            ap.error(f"--reference {args.reference} is also among --variants")
        names = [args.reference, *args.variants]
        if not args.no_run:
            run_ensembles(args.root, base, names, max(1, args.jobs))
        ref = ensemble(args.root / args.reference, args.times)
        results = {}
        for name in args.variants:
            results[name] = compare_ensembles(ref, ensemble(args.root / name, args.times),
                                              args.seed)  # fmt: skip
            print_comparison(name, results[name], args.reference)
    if args.json:
        write_results(args.json, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
