"""Outcome maps: the probability of every outcome class against the two partners' sizes and
against the collision speed, per charge, pooled over populations (rule ``outcomes``).

Every KMC event of a population file (:func:`pyhybrid.read_population`) has an outcome class
(:mod:`pyhybrid.outcomes`: ``miss``, ``sticking``, ``bouncing``, ``mass_transfer``,
``erosion``, ``fragmentation``, ``unknown``), the sizes of its partners (M_1 >= M_2, in
particles, = masses in m) and the free relative speed v [d/tau] the collision was run with
(physics.md section 8).  The events of all populations of one charge are pooled (one large
sample, as the combined population of physics.md section 9) and binned two ways:

Sizes
    By the bin of the larger partner M_1 and the bin of the smaller partner M_2, on the same
    edges (configurable, by default powers of two: [1, 2), [2, 4), ... particles).  Only the
    pairs of bins with bin(M_1) >= bin(M_2) can hold events; all of them are listed.  All
    events count, also those without a speed (constant kernel).
Speed
    By v on configurable edges [d/tau].  Events with NaN v (the constant kernel has no
    speed) are left out of the speed map; their number is reported
    (:attr:`OutcomeMaps.n_no_speed`).

Bins are half-open, [lo, hi).  Events outside the first and last edge are left out of that
map and counted (:attr:`OutcomeMaps.n_outside_sizes`, :attr:`OutcomeMaps.n_outside_speed`).

Probabilities
    Per bin, n events and n_c of class c: p_c = n_c / n.  Every event of the KMC is counted,
    misses included: an event is a collision drawn at the rate Gamma_ij = v sigma_col / V of
    physics.md section 8, and a miss (the bodies never touched) is one of its outcomes.  So
    the probabilities of the seven classes add up to 1 in every bin with events, and a
    coagulation code that uses the same rate kernel gets the rate of class c as
    Gamma_ij p_c.  ``unknown`` (files of format version 1: a miss or a bounce) is a class of
    its own.  Bins without events have NaN probabilities.
Errors
    The Wilson score interval at 68.27 % (z = 1, one standard deviation,
    :func:`wilson_interval`), which stays inside [0, 1] and is not empty at p = 0 or 1.  It
    treats the events of a bin as independent draws; events of one population are drawn
    from the same (evolving) population, which the interval does not account for.

Kernel tables (CSV, one row per bin, written by :func:`write_kernels`; the charge factor in
every row, so the tables of all charges are one file each):

``kernel_sizes.csv`` (the outcome kernel of a coagulation code)
    ``q`` [1] charge factor q / q_ref; ``m1_lo_particles``, ``m1_hi_particles`` bin
    [lo, hi) of the larger partner's size M_1 [particles]; ``m2_lo_particles``,
    ``m2_hi_particles`` the same for the smaller partner M_2; then the columns of every bin
    (below).
``kernel_speed.csv``
    ``q``; ``v_lo_d_per_tau``, ``v_hi_d_per_tau`` bin [lo, hi) of the free relative speed v
    [d/tau] (1 d/tau = 4.2 cm/s, physics.md section 0); then the columns of every bin.
Columns of every bin
    ``n_events`` [1] events in the bin; ``m1_mean_particles``, ``m2_mean_particles`` mean
    M_1 and M_2 of those events [particles]; ``v_mean_d_per_tau`` their mean speed [d/tau]
    (events with a speed only; NaN if none); then for every class c in the order of
    :data:`CLASS_ORDER`: ``n_<c>`` [1] events of class c, ``p_<c>`` [1] their fraction
    n_c / n, ``p_<c>_lo`` and ``p_<c>_hi`` [1] the Wilson 68.27 % interval.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from ..io import PopulationRecord, read_population
from ..outcomes import CLASSES
from ..workflow import charge_label
from .common import FloatArray, IntArray

__all__ = [
    "CLASS_ORDER",
    "DEFAULT_SIZE_BINS",
    "DEFAULT_SPEED_BINS_D_PER_TAU",
    "MIN_EVENTS",
    "WILSON_CONFIDENCE",
    "WILSON_Z",
    "OutcomeMaps",
    "bin_columns",
    "check_bin_edges",
    "class_table",
    "group_by_charge",
    "kernel_table",
    "maps_from_events",
    "outcome_maps",
    "pool_events",
    "size_map",
    "speed_map",
    "wilson_interval",
    "write_kernels",
    "write_outcomes",
]

#: Class names in the order of the tables and the figure (``unknown`` last).
CLASS_ORDER: tuple[str, ...] = ("miss", "sticking", "bouncing", "mass_transfer", "erosion",
                                "fragmentation", "unknown")  # fmt: skip
#: Default size bin edges [particles]: powers of two, 1 to 2^14 (beyond the 8000 particles of
#: the paper's largest populations).
DEFAULT_SIZE_BINS: tuple[float, ...] = tuple(float(2**k) for k in range(15))
#: Default speed bin edges [d/tau]: 0 to 3 in steps of 0.2 (two dimers: 1.11 d/tau).
DEFAULT_SPEED_BINS_D_PER_TAU: tuple[float, ...] = tuple(round(0.2 * k, 10) for k in range(16))
#: Bins with fewer events are hatched in the figure (their probabilities are rough).
MIN_EVENTS = 10
#: z of the Wilson interval: one standard deviation ...
WILSON_Z = 1.0
#: ... i.e. a central 68.27 % interval.
WILSON_CONFIDENCE = math.erf(WILSON_Z / math.sqrt(2.0))

_CODE_POS = {code: CLASS_ORDER.index(name) for code, name in CLASSES.items()}
_EVENT_COLUMNS = ("population", "m1", "m2", "v", "outcome_class")


# --------------------------------------------------------------------------------------------
# bins and intervals
# --------------------------------------------------------------------------------------------


def check_bin_edges(edges: ArrayLike, name: str, *, positive: bool = False) -> FloatArray:
    """Bin edges as a float array, checked: at least two, finite, strictly increasing, the
    first >= 0 (``positive``: > 0, for logarithmic size bins).

    Raises
    ------
    ValueError
        Naming ``name`` and the offending value.
    """
    try:
        e = np.asarray(edges, np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of numbers, got {edges!r}") from None
    if e.ndim != 1 or e.size < 2:
        raise ValueError(f"{name} needs at least two bin edges in a flat list, got {edges!r}")
    bad = e[~np.isfinite(e)]
    if bad.size:
        raise ValueError(f"{name} must be finite, got {float(bad[0])!r} in {e.tolist()}")
    if positive and not e[0] > 0:
        raise ValueError(f"{name} must start above 0 (logarithmic bins), got {float(e[0])!r}")
    if e[0] < 0:
        raise ValueError(f"{name} must start at 0 or above, got {float(e[0])!r}")
    step = np.flatnonzero(np.diff(e) <= 0)
    if step.size:
        k = int(step[0])
        raise ValueError(f"{name} must increase strictly: {float(e[k + 1])!r} follows "
                         f"{float(e[k])!r} in {e.tolist()}")  # fmt: skip
    return e


def wilson_interval(k: ArrayLike, n: ArrayLike,
                    z: float = WILSON_Z) -> tuple[FloatArray, FloatArray]:  # fmt: skip
    """Wilson score interval of a binomial proportion k / n.

    (k + z^2/2) / (n + z^2) -+ z / (n + z^2) sqrt(k (n - k) / n + z^2 / 4); with the default
    z = 1 the central 68.27 % interval (:data:`WILSON_CONFIDENCE`).  NaN where n = 0.

    Parameters
    ----------
    k, n : array_like of int
        Successes and trials (0 <= k <= n).
    z : float
        Standard normal quantile of the interval (> 0).

    Returns
    -------
    lo, hi : float arrays
        Bounds of the interval [1].

    Raises
    ------
    ValueError
        If z <= 0, or some k is outside [0, n].
    """
    if not (z > 0 and math.isfinite(z)):
        raise ValueError(f"z must be > 0 and finite, got {z!r}")
    kk = np.asarray(k, np.float64)
    nn = np.asarray(n, np.float64)
    if np.any(kk < 0) or np.any(kk > nn):
        raise ValueError("need 0 <= k <= n for every proportion")
    z2 = z * z
    with np.errstate(invalid="ignore", divide="ignore"):
        centre = (kk + z2 / 2) / (nn + z2)
        half = z / (nn + z2) * np.sqrt(kk * (nn - kk) / nn + z2 / 4)
        lo = np.where(nn > 0, np.clip(centre - half, 0.0, 1.0), np.nan)
        hi = np.where(nn > 0, np.clip(centre + half, 0.0, 1.0), np.nan)
    return np.asarray(lo, np.float64), np.asarray(hi, np.float64)


def bin_columns() -> list[str]:
    """Columns of every bin of the tables, after the bin's own columns (module docstring)."""
    cols = ["n_events", "m1_mean_particles", "m2_mean_particles", "v_mean_d_per_tau"]
    for c in CLASS_ORDER:
        cols += [f"n_{c}", f"p_{c}", f"p_{c}_lo", f"p_{c}_hi"]
    return cols


# --------------------------------------------------------------------------------------------
# pooling and binning
# --------------------------------------------------------------------------------------------


def _record(r: PopulationRecord | str | Path) -> PopulationRecord:
    return r if isinstance(r, PopulationRecord) else read_population(r)


def group_by_charge(records: Iterable[PopulationRecord | str | Path]
                    ) -> dict[str, list[PopulationRecord]]:  # fmt: skip
    """Population files (records or paths) by charge label (:func:`pyhybrid.workflow.
    charge_label` of the attribute ``charge``), in increasing charge."""
    out: dict[str, list[PopulationRecord]] = {}
    for r in records:
        rec = _record(r)
        out.setdefault(charge_label(float(rec.attrs["charge"])), []).append(rec)
    return {lab: out[lab] for lab in sorted(out, key=float)}


def pool_events(records: Sequence[PopulationRecord | str | Path]) -> tuple[float, pd.DataFrame]:
    """The events of the population files of one charge, pooled.

    Returns
    -------
    charge : float
        q / q_ref of the files.
    events : DataFrame
        One row per event: ``population`` (the file's attribute), ``m1`` >= ``m2`` the
        partners' sizes [particles], ``v`` [d/tau] (NaN: constant kernel) and
        ``outcome_class`` (codes of :mod:`pyhybrid.outcomes`).

    Raises
    ------
    ValueError
        If there is no file, or the files are of different charges (naming both).
    """
    recs = [_record(r) for r in records]
    if not recs:
        raise ValueError("no population files to pool")
    q = float(recs[0].attrs["charge"])
    parts = []
    for rec in recs:
        qr = float(rec.attrs["charge"])
        if charge_label(qr) != charge_label(q):
            raise ValueError(f"cannot pool charges: {rec.path} has q = {qr!r}, "
                             f"{recs[0].path} q = {q!r}")  # fmt: skip
        ev = rec.events
        si, sj = ev["size_i"].to_numpy(np.int64), ev["size_j"].to_numpy(np.int64)
        parts.append(pd.DataFrame({
            "population": np.full(si.size, int(rec.attrs.get("population", -1)), np.int64),
            "m1": np.maximum(si, sj), "m2": np.minimum(si, sj),
            "v": ev["v"].to_numpy(np.float64),
            "outcome_class": ev["outcome_class"].to_numpy(np.int64),
        }))  # fmt: skip
    return q, pd.concat(parts, ignore_index=True)


def _check_events(events: pd.DataFrame) -> None:
    missing = [c for c in _EVENT_COLUMNS[1:] if c not in events.columns]
    if missing:
        raise ValueError(f"the event table lacks the columns {missing} (pool_events makes them)")
    bad = ~events["outcome_class"].isin(list(CLASSES))
    if bad.any():
        raise ValueError("unknown outcome class codes "
                         f"{sorted(set(events['outcome_class'][bad].tolist()))}")  # fmt: skip


def _bin_index(x: NDArray[np.float64], edges: FloatArray) -> IntArray:
    """Bin of every value on half-open bins [e_k, e_k+1); -1 outside (and for NaN)."""
    idx = np.searchsorted(edges, x, side="right").astype(np.int64) - 1
    idx[~((x >= edges[0]) & (x < edges[-1]))] = -1
    return idx


def class_table(codes: ArrayLike, group: ArrayLike, n_groups: int, *,
                m1: ArrayLike | None = None, m2: ArrayLike | None = None,
                v: ArrayLike | None = None) -> pd.DataFrame:  # fmt: skip
    """Counts, probabilities and Wilson intervals of the classes per group.

    Parameters
    ----------
    codes : array_like of int (E,)
        Outcome class codes.
    group : array_like of int (E,)
        Group (bin) of every event, 0 to ``n_groups - 1``; events with a negative group are
        left out.
    n_groups : int
        Number of groups (rows of the result).
    m1, m2, v : array_like (E,), optional
        Sizes [particles] and speeds [d/tau] of the events, for the mean columns (NaN
        speeds are left out of the mean).

    Returns
    -------
    DataFrame
        ``n_groups`` rows, columns :func:`bin_columns`.
    """
    c = np.asarray(codes, np.int64).ravel()
    g = np.asarray(group, np.int64).ravel()
    if g.size != c.size:
        raise ValueError(f"{c.size} codes need {c.size} groups, got {g.size}")
    keep = g >= 0
    if np.any(g[keep] >= n_groups):
        raise ValueError(f"group index {int(g[keep].max())} >= n_groups = {n_groups}")
    ck = c[keep]
    known = np.isin(ck, list(CLASSES))
    if not np.all(known):
        raise ValueError(f"unknown outcome class codes {sorted(set(ck[~known].tolist()))}")
    lookup = np.zeros(max(CLASSES) - min(CLASSES) + 1, np.int64)
    for code, p in _CODE_POS.items():
        lookup[code - min(CLASSES)] = p
    pos = lookup[ck - min(CLASSES)]
    nc = len(CLASS_ORDER)
    counts = np.bincount(g[keep] * nc + pos, minlength=n_groups * nc).reshape(n_groups, nc)
    n = counts.sum(axis=1)
    out: dict[str, NDArray[np.generic]] = {"n_events": n}

    def mean(x: ArrayLike | None) -> FloatArray:
        if x is None:
            return np.full(n_groups, np.nan)
        xx = np.asarray(x, np.float64).ravel()[keep]
        ok = np.isfinite(xx)
        s = np.bincount(g[keep][ok], weights=xx[ok], minlength=n_groups)
        m = np.bincount(g[keep][ok], minlength=n_groups)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(m > 0, s / m, np.nan)

    out["m1_mean_particles"] = mean(m1)
    out["m2_mean_particles"] = mean(m2)
    out["v_mean_d_per_tau"] = mean(v)
    nz = np.maximum(n, 1)
    for k, name in enumerate(CLASS_ORDER):
        lo, hi = wilson_interval(counts[:, k], n)
        out[f"n_{name}"] = counts[:, k]
        out[f"p_{name}"] = np.where(n > 0, counts[:, k] / nz, np.nan)
        out[f"p_{name}_lo"] = lo
        out[f"p_{name}_hi"] = hi
    return pd.DataFrame(out, columns=bin_columns())


def size_map(events: pd.DataFrame, size_bins: ArrayLike = DEFAULT_SIZE_BINS) -> pd.DataFrame:
    """Classes against the partners' sizes (module docstring, "Sizes").

    Parameters
    ----------
    events : DataFrame
        :func:`pool_events` output (``m1``, ``m2``, ``v``, ``outcome_class``).
    size_bins : array_like
        Bin edges [particles], > 0, strictly increasing.

    Returns
    -------
    DataFrame
        One row per pair of bins with bin(M_1) >= bin(M_2) (bin of M_1 outer, ascending):
        ``m1_lo_particles``, ``m1_hi_particles``, ``m2_lo_particles``, ``m2_hi_particles``,
        then :func:`bin_columns`.  Events with M_2 below the first or M_1 at or above the
        last edge are left out.
    """
    e = check_bin_edges(size_bins, "size_bins", positive=True)
    _check_events(events)
    nb = e.size - 1
    i1 = _bin_index(events["m1"].to_numpy(np.float64), e)
    i2 = _bin_index(events["m2"].to_numpy(np.float64), e)
    g = np.where((i1 >= 0) & (i2 >= 0), i1 * nb + i2, -1)
    table = class_table(events["outcome_class"], g, nb * nb, m1=events["m1"], m2=events["m2"],
                        v=events["v"])  # fmt: skip
    a1, a2 = np.divmod(np.arange(nb * nb), nb)
    rows = a1 >= a2
    head = pd.DataFrame({"m1_lo_particles": e[a1[rows]], "m1_hi_particles": e[a1[rows] + 1],
                         "m2_lo_particles": e[a2[rows]], "m2_hi_particles": e[a2[rows] + 1]})
    return pd.concat([head, table[rows].reset_index(drop=True)], axis=1)


def speed_map(events: pd.DataFrame,
              speed_bins: ArrayLike = DEFAULT_SPEED_BINS_D_PER_TAU) -> pd.DataFrame:  # fmt: skip
    """Classes against the collision speed (module docstring, "Speed").

    Parameters
    ----------
    events : DataFrame
        :func:`pool_events` output.
    speed_bins : array_like
        Bin edges of v [d/tau], >= 0, strictly increasing.

    Returns
    -------
    DataFrame
        One row per speed bin: ``v_lo_d_per_tau``, ``v_hi_d_per_tau``, then
        :func:`bin_columns`.  Events with NaN v (constant kernel) or v outside the edges are
        left out.
    """
    e = check_bin_edges(speed_bins, "speed_bins_d_per_tau")
    _check_events(events)
    g = _bin_index(events["v"].to_numpy(np.float64), e)
    table = class_table(events["outcome_class"], g, e.size - 1, m1=events["m1"],
                        m2=events["m2"], v=events["v"])  # fmt: skip
    head = pd.DataFrame({"v_lo_d_per_tau": e[:-1], "v_hi_d_per_tau": e[1:]})
    return pd.concat([head, table], axis=1)


# --------------------------------------------------------------------------------------------
# one charge, and the tables of all
# --------------------------------------------------------------------------------------------


@dataclass
class OutcomeMaps:
    """The outcome maps of one charge (:func:`outcome_maps`).

    Attributes
    ----------
    label : str
        Charge label (``"1.0"``).
    charge : float
        q / q_ref.
    n_populations : int
        Population files pooled.
    n_events : int
        Events pooled (all classes).
    n_no_speed : int
        Events with NaN v (constant kernel): in the size map, not in the speed map.
    n_outside_sizes, n_outside_speed : int
        Events outside the size bins (M_2 below the first edge or M_1 at or above the
        last) and events with a speed outside the speed bins.
    size_bins, speed_bins : float arrays
        The bin edges [particles], [d/tau].
    sizes, speed : DataFrame
        :func:`size_map` and :func:`speed_map`.
    """

    label: str
    charge: float
    n_populations: int
    n_events: int
    n_no_speed: int
    n_outside_sizes: int
    n_outside_speed: int
    size_bins: FloatArray
    speed_bins: FloatArray
    sizes: pd.DataFrame
    speed: pd.DataFrame

    def summary(self) -> str:
        """One line for logs."""
        return (f"q = {self.label}: {self.n_events} events of {self.n_populations} "
                f"populations; {self.n_no_speed} without a speed (not in the speed map), "
                f"{self.n_outside_sizes} outside the size bins, {self.n_outside_speed} outside "
                "the speed bins")  # fmt: skip


def outcome_maps(records: Sequence[PopulationRecord | str | Path],
                 size_bins: ArrayLike = DEFAULT_SIZE_BINS,
                 speed_bins: ArrayLike = DEFAULT_SPEED_BINS_D_PER_TAU) -> OutcomeMaps:  # fmt: skip
    """The size and speed maps of the population files of one charge, pooled.

    Parameters
    ----------
    records : sequence of PopulationRecord or path
        Population files of one charge.
    size_bins : array_like
        Edges of the bins of M_1 and M_2 [particles] (> 0, strictly increasing).
    speed_bins : array_like
        Edges of the bins of v [d/tau] (>= 0, strictly increasing).

    Raises
    ------
    ValueError
        For bad bin edges (naming the value), no files, or files of different charges.
    """
    se = check_bin_edges(size_bins, "size_bins", positive=True)
    ve = check_bin_edges(speed_bins, "speed_bins_d_per_tau")
    q, ev = pool_events(records)
    return maps_from_events(ev, q, se, ve)


def maps_from_events(events: pd.DataFrame, charge: float,
                     size_bins: ArrayLike = DEFAULT_SIZE_BINS,
                     speed_bins: ArrayLike = DEFAULT_SPEED_BINS_D_PER_TAU,
                     ) -> OutcomeMaps:  # fmt: skip
    """:func:`outcome_maps` of a pooled event table (:func:`pool_events`; without a
    ``population`` column it counts as one population) of charge factor ``charge``."""
    se = check_bin_edges(size_bins, "size_bins", positive=True)
    ve = check_bin_edges(speed_bins, "speed_bins_d_per_tau")
    ev = events
    q = float(charge)
    sizes = size_map(ev, se)
    speed = speed_map(ev, ve)
    v = ev["v"].to_numpy(np.float64)
    finite = np.isfinite(v)
    return OutcomeMaps(
        label=charge_label(q), charge=q,
        n_populations=int(ev["population"].nunique()) if "population" in ev else 1,
        n_events=len(ev), n_no_speed=int(np.count_nonzero(~finite)),
        n_outside_sizes=len(ev) - int(sizes["n_events"].sum()),
        n_outside_speed=int(np.count_nonzero(finite)) - int(speed["n_events"].sum()),
        size_bins=se, speed_bins=ve, sizes=sizes, speed=speed,
    )  # fmt: skip


def kernel_table(maps: Sequence[OutcomeMaps], binning: str = "sizes") -> pd.DataFrame:
    """The size (``binning="sizes"``) or speed (``"speed"``) tables of several charges as
    one table, ``q`` [1] in the first column, in increasing charge (module docstring)."""
    if binning not in ("sizes", "speed"):
        raise ValueError(f"binning must be 'sizes' or 'speed', got {binning!r}")
    parts = []
    for m in sorted(maps, key=lambda m: m.charge):
        t = getattr(m, binning).copy()
        t.insert(0, "q", m.charge)
        parts.append(t)
    if not parts:
        raise ValueError("no outcome maps")
    return pd.concat(parts, ignore_index=True)


def write_kernels(maps: Sequence[OutcomeMaps], sizes_csv: str | Path,
                  speed_csv: str | Path | None = None) -> None:  # fmt: skip
    """Write :func:`kernel_table` of the sizes (``kernel_sizes.csv``) and of the speeds
    (``kernel_speed.csv``), columns in the module docstring."""
    for path, binning in ((sizes_csv, "sizes"), (speed_csv, "speed")):
        if path is None:
            continue
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        kernel_table(maps, binning).to_csv(p, index=False)


def write_outcomes(maps: Sequence[OutcomeMaps], sizes_csv: str | Path,
                   speed_csv: str | Path | None = None,
                   figure_paths: Sequence[str | Path] = (), *, min_events: int = MIN_EVENTS,
                   dpi: int = 150) -> None:  # fmt: skip
    """Write the kernel tables (:func:`write_kernels`) and the figure
    (:func:`pyhybrid.plots.outcome_maps`; bins with fewer than ``min_events`` events
    hatched)."""
    write_kernels(maps, sizes_csv, speed_csv)
    if figure_paths:
        from ..plots import outcome_maps as figure

        figure(maps, list(figure_paths), min_events=min_events, dpi=dpi)
