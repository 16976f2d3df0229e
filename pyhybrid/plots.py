"""Figures 1-6 of the paper from the workflow's results (physics.md section 9).

Matplotlib's object-oriented interface with the Agg canvas: no display is needed and
nothing changes the backend of the calling program.  Every function takes data (from
:mod:`pyhybrid.analysis`) and the paths to write (``.png``, ``.pdf``, ...).  Sizes M are in
particles, times in years, stopping times in s and velocities in m/s (physics.md section 0),
except the collision speeds of the outcome maps (:func:`outcome_maps`), in d/tau as stored.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure
from numpy.typing import NDArray

from . import paper
from .analysis import M0, SizeDistribution, convergence_model, rescale

if TYPE_CHECKING:
    from .analysis.outcomes import OutcomeMaps

__all__ = [
    "charge_colors",
    "fig1_velocity_map",
    "fig2_steps",
    "fig3_collisions",
    "fig4_convergence",
    "fig5_asd_evolution",
    "fig6_rescaled_asd",
    "outcome_maps",
    "paper_comparison",
    "save",
    "structure_figure",
]

FloatArray = NDArray[np.float64]
DPI = 150
#: Line style of the paper's fitted <M>(t) (Table 2): long dashes, to tell it from our fits.
PAPER_FIT_STYLE: dict[str, Any] = {"ls": (0, (6, 2.5)), "lw": 1.6, "alpha": 0.6}
PAPER_FIT_LABEL = "paper fit (Table 2)"


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, paths: Sequence[str | Path], dpi: int = DPI) -> None:
    """Write ``fig`` to every path (format from the suffix), creating directories."""
    for p in paths:
        path = Path(p)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=dpi, metadata={"Software": None} if path.suffix == ".png" else None)


def charge_colors(labels: Sequence[str]) -> dict[str, Any]:
    """One colour per charge label, in increasing charge order (tab10)."""
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return {lab: cmap(k % 10) for k, lab in enumerate(sorted(labels, key=float))}


def _plain_log_axis(axis: Any) -> None:
    """Log axis labelled with plain numbers at 1, 2, 5 x 10^k."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def _q(label: str) -> str:
    return f"$q = {label}\\,q_\\mathrm{{ref}}$"


# --------------------------------------------------------------------------------------------
# Fig. 1
# --------------------------------------------------------------------------------------------


def fig1_velocity_map(tau_s: FloatArray, dv: FloatArray, model: str,
                      paths: Sequence[str | Path], marks: Mapping[str, float] | None = None,
                      dpi: int = DPI) -> Figure:  # fmt: skip
    """Fig. 1: rms relative velocity dv(tau_s1, tau_s2) [m/s] over the stopping times [s]
    of the two partners (physics.md section 8) for the configured model; ``marks`` draws
    named stopping times (e.g. monomer, dimer) as dashed lines."""
    fig = _figure(5.6, 4.6)
    ax = fig.add_subplot()
    data = np.ma.masked_less_equal(np.asarray(dv, np.float64).T, 0.0)  # rows: tau_s2
    vmin = float(data.min()) if data.count() else 1e-6
    norm = LogNorm(vmin=max(vmin, float(data.max()) * 1e-6), vmax=float(data.max()))
    mesh = ax.pcolormesh(tau_s, tau_s, data, norm=norm, shading="auto", cmap="viridis",
                         rasterized=True)  # fmt: skip
    levels = 10.0 ** np.arange(math.floor(math.log10(norm.vmin)),
                               math.ceil(math.log10(norm.vmax)) + 1)  # fmt: skip
    cs = ax.contour(tau_s, tau_s, data, levels=levels, colors="white", linewidths=0.6)
    ax.clabel(cs, fmt=lambda v: f"{v:g} m/s", fontsize=7)
    for k, (name, t) in enumerate((marks or {}).items()):
        ax.axvline(t, color="0.9", ls="--", lw=0.8)
        ax.axhline(t, color="0.9", ls="--", lw=0.8)
        ax.text(t, tau_s[-1], f" {name}", rotation=90, va="top", ha="right" if k else "left",
                color="white", fontsize=7)  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"stopping time $\tau_{s,1}$ [s]")
    ax.set_ylabel(r"stopping time $\tau_{s,2}$ [s]")
    ax.set_title(f"turbulent relative velocity ({model})", fontsize=10)
    fig.colorbar(mesh, ax=ax, label=r"$\Delta v$ [m/s]")
    save(fig, paths, dpi)
    return fig


# --------------------------------------------------------------------------------------------
# Fig. 2 and 3
# --------------------------------------------------------------------------------------------


def fig2_steps(collisions: Mapping[str, pd.DataFrame], paths: Sequence[str | Path],
               max_points: int = 900, reference_slopes: Sequence[float] = (0.5, 1.0),
               seed: int = 0, dpi: int = DPI) -> Figure:  # fmt: skip
    """Fig. 2: DEM steps per collision against N_DEM, the particles in the collision, for
    every charge (at most ``max_points`` randomly chosen collisions each, seeded; events
    without a DEM run are left out), with reference power laws N_DEM^s through the
    geometric mean of the points."""
    fig = _figure(5.6, 4.3)
    ax = fig.add_subplot()
    colors = charge_colors(list(collisions))
    rng = np.random.default_rng(seed)
    all_n, all_s = [], []
    for label in sorted(collisions, key=float):
        df = collisions[label]
        df = df[(df["status"] == 0) & (df["steps"] > 0)]
        if len(df) > max_points:
            df = df.iloc[np.sort(rng.choice(len(df), max_points, replace=False))]
        if df.empty:
            continue
        n = df["n_dem"].to_numpy(np.float64)
        s = df["steps"].to_numpy(np.float64)
        jitter = np.exp(rng.uniform(-0.04, 0.04, n.size))  # separate the integer columns
        ax.scatter(n * jitter, s, s=6, alpha=0.5, color=colors[label], lw=0,
                   label=f"{_q(label)} ({len(df)} collisions)")  # fmt: skip
        all_n.append(n)
        all_s.append(s)
    if all_n:
        n, s = np.concatenate(all_n), np.concatenate(all_s)
        grid = np.geomspace(n.min(), n.max(), 50)
        for k, slope in enumerate(reference_slopes):
            c = float(np.exp(np.mean(np.log(s) - slope * np.log(n))))
            ax.plot(grid, c * grid**slope, color="0.2", ls=("--", ":", "-.")[k % 3], lw=1,
                    label=f"$\\propto N_\\mathrm{{DEM}}^{{{slope:g}}}$")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    _plain_log_axis(ax.xaxis)
    ax.set_xlabel(r"particles in the collision $N_\mathrm{DEM}$")
    ax.set_ylabel("DEM time steps per collision")
    ax.legend(fontsize=7)
    save(fig, paths, dpi)
    return fig


def fig3_collisions(summaries: Mapping[str, pd.DataFrame], paths: Sequence[str | Path],
                    dpi: int = DPI) -> Figure:  # fmt: skip
    """Fig. 3: number of collisions against the number of agglomerates N_A at the end, one
    point per population, coloured by charge; the marker tells the number of particles N at
    the end (how often the population was topped up)."""
    fig = _figure(5.6, 4.3)
    ax = fig.add_subplot()
    colors = charge_colors(list(summaries))
    markers = "os^Dv<>p*h"
    ns = sorted({int(n) for df in summaries.values() for n in df["n_particles"]})
    for label in sorted(summaries, key=float):
        df = summaries[label]
        for k, n in enumerate(ns):
            d = df[df["n_particles"] == n]
            if d.empty:
                continue
            ax.scatter(d["n_agglomerates"], d["n_collisions"], color=colors[label],
                       marker=markers[k % len(markers)], s=22, alpha=0.8,
                       label=f"{_q(label)}, $N = {n}$")  # fmt: skip
    ax.set_xlabel(r"agglomerates at the end $N_A$")
    ax.set_ylabel("collisions simulated")
    ax.legend(fontsize=7)
    save(fig, paths, dpi)
    return fig


# --------------------------------------------------------------------------------------------
# Fig. 4
# --------------------------------------------------------------------------------------------


def fig4_convergence(mean_sizes: Mapping[str, tuple[FloatArray, FloatArray]],
                     fits: Mapping[str, Mapping[str, float]], paths: Sequence[str | Path],
                     m0: float = M0, dpi: int = DPI) -> Figure:  # fmt: skip
    """Fig. 4: the collapsed mean size (<M> - <M>_0)/(<M>_inf - <M>_0) against t/t* for
    every charge, with 1 - exp(-t/t*) (dashed); right panel: <M>(t) [particles] against
    t [yr] with the fitted curves (short dashes) and, for the charges the paper simulated,
    the paper's fitted curves of Table 2 over the same times (long dashes, same colour;
    :func:`pyhybrid.paper.paper_mean_size`) (physics.md section 9).

    ``mean_sizes[label] = (t_yr, <M>)``, ``fits[label]`` has ``m_inf`` and ``t_star_yr``.
    """
    fig = _figure(9.0, 3.9)
    ax, raw = fig.subplots(1, 2)
    colors = charge_colors(list(mean_sizes))
    xmax = 0.0
    has_paper = False
    for label in sorted(mean_sizes, key=float):
        t, m = mean_sizes[label]
        fit = fits.get(label, {})
        m_inf, t_star = float(fit.get("m_inf", math.nan)), float(fit.get("t_star_yr", math.nan))
        linear = bool(fit.get("at_bound", False))
        raw.plot(t, m, color=colors[label], lw=1.2,
                 label=_q(label) + (" (linear growth, no fit)" if linear else ""))  # fmt: skip
        if math.isfinite(m_inf) and math.isfinite(t_star) and m_inf != m0 and not linear:
            x = t / t_star
            xmax = max(xmax, float(x.max()))
            ax.plot(x, (m - m0) / (m_inf - m0), color=colors[label], lw=1.2,
                    label=f"{_q(label)}: $\\langle M\\rangle_\\infty$ = {m_inf:.3g}, "
                          f"$t^*$ = {t_star:.3g} yr")  # fmt: skip
            raw.plot(t, convergence_model(t, m_inf, t_star, m0), color=colors[label], lw=0.8,
                     ls="--")  # fmt: skip
        has_paper = _draw_paper_fit(raw, label, t, colors[label]) or has_paper
    x = np.linspace(0, max(xmax, 1.0), 200)
    ax.plot(x, 1 - np.exp(-x), color="0.2", ls="--", lw=1, label=r"$1 - e^{-t/t^*}$")
    ax.set_xlabel(r"$t / t^*$")
    ax.set_ylabel(r"$(\langle M\rangle - \langle M\rangle_0) / "
                  r"(\langle M\rangle_\infty - \langle M\rangle_0)$")  # fmt: skip
    ax.legend(fontsize=7)
    raw.set_xlabel("time $t$ [yr]")
    raw.set_ylabel(r"mean size $\langle M\rangle$ [particles]")
    if has_paper:
        _paper_fit_legend_entry(raw)
    raw.legend(fontsize=7, title="data (solid), our fit (dashed)", title_fontsize=7)
    save(fig, paths, dpi)
    return fig


def _draw_paper_fit(ax: Any, label: str, t: FloatArray, color: Any) -> bool:
    """The paper's fitted <M>(t) of charge ``label`` over the times ``t`` [yr] in the style
    :data:`PAPER_FIT_STYLE`; False (nothing drawn) for a charge the paper did not simulate."""
    q = float(label)
    if not paper.has_charge(q):
        return False
    tt = np.asarray(t, np.float64)
    ax.plot(tt, paper.paper_mean_size(q, tt), color=color, **PAPER_FIT_STYLE)
    return True


def _paper_fit_legend_entry(ax: Any) -> None:
    """A grey line in :data:`PAPER_FIT_STYLE` labelled :data:`PAPER_FIT_LABEL` (one legend
    entry for the paper's curves of all charges)."""
    ax.plot([], [], color="0.35", label=PAPER_FIT_LABEL, **PAPER_FIT_STYLE)


# --------------------------------------------------------------------------------------------
# comparison with the paper
# --------------------------------------------------------------------------------------------


def paper_comparison(mean_sizes: Mapping[str, tuple[FloatArray, FloatArray]],
                     early_slopes: pd.DataFrame, paths: Sequence[str | Path],
                     t_early_yr: float | None = None, dpi: int = DPI) -> Figure:  # fmt: skip
    """Our results beside the paper's (:mod:`pyhybrid.analysis.paper_comparison`).

    Left: <M>(t) [particles] against t [yr] per charge (solid) with the paper's fitted
    curves of Table 2 (long dashes, same colour) over the same times; the early-growth
    window 0 - ``t_early_yr`` shaded.  Right: the early slope s of <M> - 2 = s t
    [particles/yr] against q / q_ref: ours with bootstrap error bars, the paper's initial
    slopes (<M>_inf - 2)/t* and the paper's curves fitted over the same window as markers.

    ``mean_sizes[label] = (t_yr, <M>)``; ``early_slopes`` has the columns ``label``,
    ``charge``, ``slope``, ``slope_err``, ``paper_initial_slope``, ``paper_window_slope``
    (:func:`pyhybrid.analysis.paper_comparison.early_slope_row`).
    """
    fig = _figure(9.0, 3.9)
    ax, sl = fig.subplots(1, 2)
    colors = charge_colors(list(mean_sizes))
    has_paper = False
    for label in sorted(mean_sizes, key=float):
        t, m = mean_sizes[label]
        ax.plot(t, m, color=colors[label], lw=1.2, label=_q(label))
        has_paper = _draw_paper_fit(ax, label, t, colors[label]) or has_paper
    t_max = max((float(np.max(t)) for t, _ in mean_sizes.values()), default=0.0)
    if t_early_yr is not None and t_max > 0:
        ax.axvspan(0.0, min(t_early_yr, t_max), color="0.9", zorder=0,
                   label="early-slope window")  # fmt: skip
    if has_paper:
        _paper_fit_legend_entry(ax)
    ax.set_xlim(left=0.0)
    ax.set_xlabel("time $t$ [yr]")
    ax.set_ylabel(r"mean size $\langle M\rangle$ [particles]")
    ax.legend(fontsize=7, title="ours (solid)", title_fontsize=7)
    d = early_slopes.sort_values("charge")
    q = d["charge"].to_numpy(np.float64)
    for row in d.itertuples():
        sl.errorbar(row.charge, row.slope, yerr=row.slope_err if math.isfinite(row.slope_err)
                    else None, fmt="o", color=colors.get(row.label, "k"), capsize=3,
                    ms=5)  # fmt: skip
    sl.plot([], [], "o", color="0.3", ms=5, label="ours (bootstrap error)")
    sl.plot(q, d["paper_initial_slope"], "s", color="k", mfc="none", ms=8,
            label=r"paper $(\langle M\rangle_\infty - 2)/t^*$")  # fmt: skip
    sl.plot(q, d["paper_window_slope"], "k+", ms=9, label="paper curve, same window")
    sl.set_xticks(q, [str(lab) for lab in d["label"]])
    sl.margins(x=0.15)
    sl.set_xlabel(r"charge $q / q_\mathrm{ref}$")
    sl.set_ylabel(r"early slope $s$ [particles/yr]")
    title = "slope of $\\langle M\\rangle - 2 = s\\,t$"
    if t_early_yr is not None:  # the window ends with the run where that is shorter
        window = min(t_early_yr, t_max) if t_max > 0 else t_early_yr
        title += f" over $0 < t \\leq {window:.3g}$ yr"
    sl.set_title(title, fontsize=9)
    sl.set_ylim(bottom=0.0)
    sl.legend(fontsize=7)
    save(fig, paths, dpi)
    return fig


# --------------------------------------------------------------------------------------------
# Fig. 5 and 6
# --------------------------------------------------------------------------------------------


def fig5_asd_evolution(asds: Mapping[str, Sequence[tuple[float, SizeDistribution]]],
                       paths: Sequence[str | Path],
                       mean_sizes: Mapping[str, tuple[FloatArray, FloatArray]] | None = None,
                       n_sizes: int = 120, dpi: int = DPI) -> Figure:  # fmt: skip
    """Fig. 5: time evolution of the ASD, one panel per charge: the probability per unit
    size p(M, t) (frequencies normalised by the number of agglomerates at that time) as
    colour over time [yr] and size M [particles], interpolated log-log between the sizes
    that occur (sizes beyond them: the colour of the smallest value); the white line is
    <M>(t)."""
    labels = sorted(asds, key=float)
    fig = _figure(3.6 * len(labels) + 1.0, 3.8)
    axes = np.atleast_1d(fig.subplots(1, len(labels), sharey=True, squeeze=False)[0])
    m_max = max(float(d.size.max()) for lab in labels for _, d in asds[lab])
    p_all = np.concatenate([d.p for lab in labels for _, d in asds[lab]])
    norm = Normalize(vmin=math.floor(np.log10(p_all[p_all > 0].min())), vmax=0.0)
    grid = np.geomspace(1.0, max(m_max, 2.0), n_sizes)
    mesh = None
    for ax, label in zip(axes, labels, strict=True):
        series = sorted(asds[label], key=lambda td: td[0])
        times = np.array([t for t, _ in series])
        z = np.full((grid.size, times.size), np.nan)
        for k, (_, d) in enumerate(series):
            lx, lp = np.log(d.x), np.log10(d.p)
            inside = (np.log(grid) >= lx[0] - 1e-9) & (np.log(grid) <= lx[-1] + 1e-9)
            z[inside, k] = np.interp(np.log(grid[inside]), lx, lp) if lx.size > 1 else lp[0]
        mesh = ax.pcolormesh(times, grid, z, norm=norm, shading="nearest", cmap="magma",
                             rasterized=True)  # fmt: skip
        ax.set_facecolor(mesh.cmap(0.0))  # no agglomerates of that size: p = 0
        if mean_sizes and label in mean_sizes:
            t, m = mean_sizes[label]
            ax.plot(t, m, color="white", lw=1.0)
        ax.set_yscale("log")
        _plain_log_axis(ax.yaxis)
        ax.set_xlabel("time $t$ [yr]")
        ax.set_title(_q(label), fontsize=10)
    axes[0].set_ylabel("agglomerate size $M$ [particles]")
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes), label=r"$\log_{10}$ p(M) [1/particle]")
    save(fig, paths, dpi)
    return fig


def fig6_rescaled_asd(asds: Mapping[str, SizeDistribution], fits: Mapping[str, Mapping[str, float]],
                      paths: Sequence[str | Path], t_yr: float | None = None,
                      dpi: int = DPI) -> Figure:  # fmt: skip
    """Fig. 6: the ASDs at the end time rescaled with their M* (M/M*, M* p), logarithmic
    (top) and linear (bottom) abscissa; guides: exp(-M/M*) and the power law of the head
    (mean slope), both through the geometric mean of the charges' fitted amplitudes.
    Charges without a tail fit (M* NaN) are left out and named in the title."""
    fig = _figure(5.6, 7.4)
    top, bottom = fig.subplots(2, 1)
    colors = charge_colors(list(asds))
    tails, heads, slopes, skipped = [], [], [], []
    xmin, xmax, head_end, tail_start = math.inf, 0.0, 0.0, math.inf
    for label in sorted(asds, key=float):
        fit = fits.get(label, {})
        m_star = float(fit.get("m_star", math.nan))
        if not (math.isfinite(m_star) and m_star > 0):
            skipped.append(label)
            continue
        x, y = rescale(asds[label], m_star)
        xmin, xmax = min(xmin, float(x.min())), max(xmax, float(x.max()))
        for ax in (top, bottom):
            ax.scatter(x, y, s=8, color=colors[label], alpha=0.7, lw=0,
                       label=f"{_q(label)}, $M^*$ = {m_star:.3g}")  # fmt: skip
        amp = float(fit.get("tail_amplitude", math.nan))
        if math.isfinite(amp) and amp > 0:
            tails.append(math.log(amp * m_star))
            tail_start = min(tail_start, float(fit.get("tail_min", 0.0)) / m_star)
        slope, icpt = float(fit.get("head_slope", math.nan)), float(fit.get("head_intercept",
                                                                            math.nan))  # fmt: skip
        if math.isfinite(slope) and math.isfinite(icpt):
            slopes.append(slope)
            heads.append(icpt + (1 + slope) * math.log(m_star))
            head_end = max(head_end, float(fit.get("head_max", 0.0)) / m_star)
    if xmax > 0:
        for ax in (top, bottom):
            if tails:  # over the fitted tail
                xs = np.linspace(min(tail_start, xmax), xmax, 100)
                ax.plot(xs, math.exp(float(np.mean(tails))) * np.exp(-xs), "k--", lw=1,
                        label=r"$\propto e^{-M/M^*}$")  # fmt: skip
            if heads:  # over the fitted head
                s = float(np.mean(slopes))
                xs = np.geomspace(xmin, max(min(head_end, xmax), xmin * 1.01), 100)
                ax.plot(xs, math.exp(float(np.mean(heads))) * xs**s, "k:", lw=1,
                        label=f"$\\propto (M/M^*)^{{{s:.2f}}}$")  # fmt: skip
            ax.set_yscale("log")
            ax.set_ylabel(r"$M^* p(M)$")
        top.set_xscale("log")
        bottom.set_xlim(0, xmax * 1.05)
    top.set_xlabel(r"rescaled size $M / M^*$")
    bottom.set_xlabel(r"rescaled size $M / M^*$")
    title = "ASD" + (f" at t = {t_yr:g} yr" if t_yr is not None else "")
    if skipped:
        title += f" (no tail fit: q = {', '.join(skipped)})"
    top.set_title(title, fontsize=10)
    top.legend(fontsize=7)
    save(fig, paths, dpi)
    return fig


# --------------------------------------------------------------------------------------------
# outcome maps
# --------------------------------------------------------------------------------------------

#: Colour of every outcome class in :func:`outcome_maps`, in the order of the legend.
OUTCOME_COLORS: dict[str, str] = {"miss": "0.45", "sticking": "tab:blue", "bouncing": "tab:orange",
                                  "mass_transfer": "tab:green", "erosion": "tab:purple",
                                  "fragmentation": "tab:red", "unknown": "tab:brown"}  # fmt: skip


def _speed_panel(ax: Any, m: OutcomeMaps, classes: Sequence[str], min_events: int) -> None:
    """Class probabilities against v with Wilson errors; events per bin as grey steps."""
    d = m.speed
    n = d["n_events"].to_numpy(np.int64)
    edges = m.speed_bins
    occupied = np.flatnonzero(n > 0)
    counts = ax.twinx()
    counts.stairs(n, edges, color="0.88", fill=True)
    counts.set_ylim(0.0, max(1.0, float(n.max(initial=0))) * 1.05)
    counts.set_ylabel("events per bin (grey)", fontsize=8, color="0.45")
    counts.tick_params(labelsize=7, colors="0.45")
    ax.set_zorder(counts.get_zorder() + 1)  # the probabilities in front of the counts
    ax.patch.set_visible(False)
    if occupied.size == 0:
        ax.text(0.5, 0.5, "no events with a speed\n(constant kernel)", transform=ax.transAxes,
                ha="center", va="center", fontsize=8)  # fmt: skip
    else:
        mid = 0.5 * (edges[:-1] + edges[1:])
        vm = d["v_mean_d_per_tau"].to_numpy(np.float64)
        x = np.where(np.isfinite(vm), vm, mid)[occupied]
        rough = n[occupied] < min_events
        for name in classes:
            p = d[f"p_{name}"].to_numpy(np.float64)[occupied]
            err = np.vstack([p - d[f"p_{name}_lo"].to_numpy(np.float64)[occupied],
                             d[f"p_{name}_hi"].to_numpy(np.float64)[occupied] - p])  # fmt: skip
            color = OUTCOME_COLORS[name]
            ax.errorbar(x, p, yerr=err, color=color, lw=1.1, capsize=2, elinewidth=0.8,
                        marker="o", ms=3.5, label=name.replace("_", " "))  # fmt: skip
            if rough.any():  # few events: open markers
                ax.plot(x[rough], p[rough], "o", ms=3.5, mfc="white", mec=color, ls="none")
        ax.set_xlim(edges[int(occupied[0])], edges[int(occupied[-1]) + 1])
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel(r"collision speed $v$ [$d/\tau$]")
    ax.set_ylabel("probability of the class")
    note = f", {m.n_no_speed} without a speed" if m.n_no_speed else ""
    ax.set_title(f"{_q(m.label)}: {int(n.sum())} events{note}", fontsize=9)


def _size_panel(ax: Any, m: OutcomeMaps, min_events: int) -> Any:
    """P(sticking) over the size bins of M_1 (x) and M_2 (y), the events of every cell
    written in it, cells with fewer than ``min_events`` hatched; returns the mesh (None
    without events)."""
    from matplotlib.patches import Rectangle

    d = m.sizes
    e = m.size_bins
    nb = e.size - 1
    i1 = np.searchsorted(e, d["m1_lo_particles"].to_numpy(np.float64))
    i2 = np.searchsorted(e, d["m2_lo_particles"].to_numpy(np.float64))
    n = np.zeros((nb, nb), np.int64)
    p = np.full((nb, nb), np.nan)
    n[i2, i1] = d["n_events"].to_numpy(np.int64)  # rows: M_2, columns: M_1
    p[i2, i1] = d["p_sticking"].to_numpy(np.float64)
    occupied = np.argwhere(n > 0)
    ax.set_xlabel(r"larger partner $M_1$ [particles]")
    ax.set_ylabel(r"smaller partner $M_2$ [particles]")
    ax.set_title(f"P(sticking); hatched: < {min_events} events", fontsize=9)
    if occupied.size == 0:
        ax.text(0.5, 0.5, "no events in the size bins", transform=ax.transAxes, ha="center",
                va="center", fontsize=8)  # fmt: skip
        return None
    lo1, top1 = int(occupied[:, 1].min()), int(occupied[:, 1].max()) + 1
    lo2, top2 = int(occupied[:, 0].min()), int(occupied[:, 0].max()) + 1
    mesh = ax.pcolormesh(e[lo1 : top1 + 1], e[lo2 : top2 + 1],
                         np.ma.masked_invalid(p[lo2:top2, lo1:top1]), cmap="viridis",
                         norm=Normalize(vmin=0.0, vmax=1.0), edgecolors="0.95",
                         linewidth=0.4)  # fmt: skip
    size = 7.0 if top1 - lo1 <= 8 else 5.5
    for r, c in occupied:
        xc, yc = math.sqrt(e[c] * e[c + 1]), math.sqrt(e[r] * e[r + 1])
        ax.text(xc, yc, str(n[r, c]), ha="center", va="center", fontsize=size,
                color="white" if p[r, c] < 0.6 else "black")  # fmt: skip
        if n[r, c] < min_events:
            ax.add_patch(Rectangle((e[c], e[r]), e[c + 1] - e[c], e[r + 1] - e[r], fill=False,
                                   hatch="////", edgecolor="0.75", lw=0))  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_facecolor("0.97")  # no events
    ax.set_xlim(e[lo1], e[top1])
    ax.set_ylim(e[lo2], e[top2])
    for axis, lo, top in ((ax.xaxis, lo1, top1), (ax.yaxis, lo2, top2)):
        axis.set_ticks(e[lo : top + 1], [f"{v:g}" for v in e[lo : top + 1]], fontsize=7)
        axis.set_ticks([], minor=True)
    return mesh


def outcome_maps(maps: Sequence[OutcomeMaps], paths: Sequence[str | Path],
                 min_events: int = 10, dpi: int = DPI) -> Figure:  # fmt: skip
    """Outcome maps (:mod:`pyhybrid.analysis.outcomes`), one row per charge.

    Left: the probability of every class that occurs for that charge against the collision
    speed v [d/tau] (markers at the mean v of the bin's events, error bars the Wilson 68 %
    intervals, open markers bins of fewer than ``min_events`` events) and the events per
    speed bin (grey, right axis), over the same speeds for every charge.  Right:
    P(sticking) over the size bins of the larger (M_1) and the smaller partner (M_2)
    [particles], the number of events written in every cell, cells of fewer than
    ``min_events`` events hatched.  The other classes of the size map are in the kernel
    table.
    """
    from matplotlib.lines import Line2D

    ms = sorted(maps, key=lambda m: m.charge)
    if not ms:
        raise ValueError("no outcome maps to plot")
    fig = _figure(10.0, 3.4 * len(ms) + 0.6)
    axes = fig.subplots(len(ms), 2, squeeze=False, width_ratios=[1.15, 1.0])
    mesh = None
    shown: set[str] = set()
    for (sp, sz), m in zip(axes, ms, strict=True):
        present = [c for c in OUTCOME_COLORS
                   if int(m.speed[f"n_{c}"].sum()) > 0 or int(m.sizes[f"n_{c}"].sum()) > 0]
        _speed_panel(sp, m, present, min_events)
        shown.update(present)
        mesh = _size_panel(sz, m, min_events) or mesh
    limits = [ax.get_xlim() for ax, m in zip(axes[:, 0], ms, strict=True)
              if int(m.speed["n_events"].sum()) > 0]
    if limits:  # the same speeds for every charge
        for ax in axes[:, 0]:
            ax.set_xlim(min(lo for lo, _ in limits), max(hi for _, hi in limits))
    handles = [Line2D([], [], color=OUTCOME_COLORS[c], marker="o", ms=3.5, lw=1.1,
                      label=c.replace("_", " ")) for c in OUTCOME_COLORS if c in shown]
    if handles:
        fig.legend(handles=handles, loc="outside upper center", ncols=len(handles), fontsize=8,
                   title="outcome class (Wilson 68 % errors; open markers: < "
                         f"{min_events} events)", title_fontsize=8)  # fmt: skip
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes[:, 1]), label="P(sticking)", shrink=0.7)
    save(fig, paths, dpi)
    return fig


# --------------------------------------------------------------------------------------------
# structure of the grown agglomerates (pyhybrid.analysis.structure)
# --------------------------------------------------------------------------------------------


def _binned_median(ax: Any, size: FloatArray, value: FloatArray, color: Any, label: str) -> None:
    """Median and interquartile range of ``value`` in logarithmic size bins (>= 3 points)."""
    edges = np.unique(np.round(np.geomspace(1, max(size.max(), 2) + 1, 14)))
    k = np.digitize(size, edges) - 1
    xs, med, lo, hi = [], [], [], []
    for b in np.unique(k):
        v = value[k == b]
        if v.size >= 3:
            xs.append(float(np.exp(np.mean(np.log(size[k == b])))))
            q1, q2, q3 = np.percentile(v, [25, 50, 75])
            med.append(q2)
            lo.append(q2 - q1)
            hi.append(q3 - q2)
    if xs:
        ax.errorbar(xs, med, yerr=[lo, hi], color=color, marker="o", ms=3, lw=1, capsize=2,
                    label=label)  # fmt: skip


def structure_figure(tables: Mapping[str, pd.DataFrame], fits: Mapping[str, pd.DataFrame],
                     paths: Sequence[str | Path], dpi: int = DPI) -> Figure:  # fmt: skip
    """Structure of the grown agglomerates per charge: at the latest output time r_g, the
    filling factor, the coordination number and the binding energy per particle against
    the size M (medians and interquartile ranges in logarithmic size bins; r_g as points with
    the fitted M = k_f r_g^D_f), and D_f and the mean filling factor against time
    (:func:`pyhybrid.analysis.structure.fractal_fits`).  Units: r_g in d, energies in
    m d^2 / tau^2, times in yr."""
    if not tables:
        raise ValueError("no structure tables to plot")
    fig = _figure(11.0, 6.6)
    axes = fig.subplots(2, 3)
    colors = charge_colors(list(tables))
    panels = [("filling_factor", r"filling factor $\phi$"),
              ("coordination_number", "mean coordination number"),
              ("binding_energy_per_particle", r"$E_\mathrm{b} / M$ [$m\,d^2/\tau^2$]")]  # fmt: skip
    for label in sorted(tables, key=float):
        tab, fit, color = tables[label], fits[label], colors[label]
        t_last = float(tab["time_yr"].max())
        last = tab[tab["time_yr"] == t_last]
        m = last["size"].to_numpy(np.float64)
        ax = axes[0, 0]
        ax.scatter(m, last["gyration_radius"], s=5, lw=0, alpha=0.4, color=color)
        row = fit[fit["time_yr"] == t_last]
        if len(row) and np.isfinite(row["d_f"].iloc[0]):
            d_f, err, k_f = (float(row[c].iloc[0]) for c in ("d_f", "d_f_err", "k_f"))
            grid = np.geomspace(max(float(row["m_min"].iloc[0]), 1.0), m.max(), 20)
            ax.plot(grid, (grid / k_f) ** (1 / d_f), color=color, lw=1.2,
                    label=f"{_q(label)}: $D_f = {d_f:.2f} \\pm {err:.2f}$")  # fmt: skip
        for ax, (col, _) in zip(axes[0, 1:].tolist() + [axes[1, 0]], panels, strict=True):
            _binned_median(ax, m, last[col].to_numpy(np.float64), color, _q(label))
        ok = np.isfinite(fit["d_f"])
        axes[1, 1].errorbar(fit["time_yr"][ok], fit["d_f"][ok], yerr=fit["d_f_err"][ok],
                            color=color, marker="o", ms=3, lw=1, capsize=2,
                            label=_q(label))  # fmt: skip
        axes[1, 2].plot(fit["time_yr"], fit["filling_factor_mean"], color=color, marker="o",
                        ms=3, lw=1, label=_q(label))  # fmt: skip
    ax = axes[0, 0]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylabel(r"radius of gyration $r_g$ [$d$]")
    for ax, (_, name) in zip(axes[0, 1:].tolist() + [axes[1, 0]], panels, strict=True):
        ax.set_xscale("log")
        ax.set_ylabel(name)
    for ax in [*axes[0], axes[1, 0]]:
        _plain_log_axis(ax.xaxis)
        ax.set_xlabel("size $M$ [particles] (latest output time)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    m_min = int(next(iter(fits.values()))["m_min"].iloc[0]) if fits else 2
    axes[1, 1].set_ylabel(r"fractal dimension $D_f$")
    axes[1, 2].set_ylabel(rf"mean $\phi$ ($M \geq {m_min}$)")
    for ax in axes[1, 1:]:
        ax.set_xlabel("t [yr]")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    save(fig, paths, dpi)
    return fig
