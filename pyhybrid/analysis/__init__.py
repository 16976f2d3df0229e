"""Ensemble analysis of population runs (physics.md section 9, the paper's section 3).

Every function here works on plain arrays or on the population files of
:func:`pyhybrid.evolve` (read with :func:`pyhybrid.read_population`); the Snakemake rules of
``analysis/rules/`` only call them.  Sizes M are in particles (= masses in m), times in
years (1 yr = 1.33e10 tau = t_L, Table 1).

One module per workflow stage, named like its rule in ``analysis/rules/``:

:mod:`~pyhybrid.analysis.combine` (rule ``combine``)
    The combined population of a charge at time t is, for each population, its state after
    its last collision before t, pooled over all populations (one large population):
    ``<M>(t) = sum N / sum N_A`` (:func:`pooled_mean_size`).  :func:`combine` tabulates
    N and N_A of every population on a time grid and the size counts of every population at
    the output times, and :func:`write_combined` / :func:`read_combined` store them
    (``results/q~{q}/combined.h5``).
:mod:`~pyhybrid.analysis.convergence` (rule ``fit_convergence``)
    ``<M>(t) = <M>_inf - (<M>_inf - <M>_0) exp(-t / t*)`` with <M>_0 = 2 fixed (the initial
    dimers), least squares (:func:`fit_convergence`); uncertainties by a seeded bootstrap
    over populations (:func:`bootstrap_convergence`).
:mod:`~pyhybrid.analysis.asd` (rules ``asd`` and ``fit_asd``)
    Probabilities from difference quotients of the empirical CDF of the sizes, using only
    sizes that occur (:func:`size_distribution`); a power-law fit of the head (slope about
    -1.5, :func:`fit_power_law`) and an exponential fit exp(-M/M*) of the tail
    (:func:`fit_exponential_tail`); both bootstrapped over populations
    (:func:`bootstrap_asd`); the rescaled collapse M -> M/M*, p -> M* p (:func:`rescale`).
:mod:`~pyhybrid.analysis.velocity_map` (rule ``velocity_map``)
    The relative-velocity map of Fig. 1 (:func:`velocity_grid`).
:mod:`~pyhybrid.analysis.table2` (rule ``table2``)
    :func:`table2` and :func:`table2_markdown`: our values with errors beside the paper's
    (:data:`PAPER_TABLE2`, from :mod:`pyhybrid.paper`).
:mod:`~pyhybrid.analysis.paper_comparison` (rule ``paper_comparison``)
    The fuller comparison with the paper (not re-exported here; import the module).
:mod:`~pyhybrid.analysis.outcomes` (rule ``outcomes``)
    Outcome class probabilities per bin of the partners' sizes and of the collision speed,
    pooled over populations, with Wilson intervals, and the kernel tables (not re-exported
    here; import the module).
:mod:`~pyhybrid.analysis.structure` (rules ``structure`` and ``fig_structure``)
    The structure of every agglomerate at every output time (:mod:`pyhybrid.structure`)
    over a charge's populations and the fractal dimension per time (not re-exported here).
:mod:`~pyhybrid.analysis.common`
    Shared helpers (<M>_0, array types, the seeded bootstrap generator and error).

Every public name of the stages is re-exported here.  The functions :func:`combine` and
:func:`table2` share their names with their modules and shadow them as attributes of this
package: reach the modules with ``from pyhybrid.analysis.combine import ...`` (or
``sys.modules``), not ``pyhybrid.analysis.combine.<name>``.
"""

from __future__ import annotations

from .asd import (
    AsdFit,
    LineFit,
    SizeDistribution,
    TailFit,
    asd_table,
    asds_from_table,
    bootstrap_asd,
    fit_exponential_tail,
    fit_power_law,
    rescale,
    size_distribution,
)
from .combine import (
    COMBINED_FORMAT,
    COMBINED_FORMAT_VERSION,
    Combined,
    combine,
    combine_files,
    pooled_mean_size,
    read_combined,
    state_counts,
    write_combined,
)
from .common import M0, FloatArray, IntArray
from .common import _half68 as _half68  # private helpers, importable here as before
from .common import _rng as _rng
from .convergence import (
    T_STAR_BOUND,
    ConvergenceFit,
    bootstrap_convergence,
    convergence_model,
    fit_convergence,
)
from .table2 import PAPER_TABLE2, format_pm, paper_values, table2, table2_markdown, table2_note
from .velocity_map import (
    read_velocity_map,
    reference_stopping_times,
    velocity_grid,
    write_velocity_map,
)

__all__ = [
    "COMBINED_FORMAT",
    "COMBINED_FORMAT_VERSION",
    "M0",
    "PAPER_TABLE2",
    "T_STAR_BOUND",
    "AsdFit",
    "Combined",
    "ConvergenceFit",
    "FloatArray",
    "IntArray",
    "LineFit",
    "SizeDistribution",
    "TailFit",
    "asd_table",
    "asds_from_table",
    "bootstrap_asd",
    "bootstrap_convergence",
    "combine",
    "combine_files",
    "convergence_model",
    "fit_convergence",
    "fit_exponential_tail",
    "fit_power_law",
    "format_pm",
    "paper_values",
    "pooled_mean_size",
    "read_combined",
    "read_velocity_map",
    "reference_stopping_times",
    "rescale",
    "size_distribution",
    "state_counts",
    "table2",
    "table2_markdown",
    "table2_note",
    "velocity_grid",
    "write_combined",
    "write_velocity_map",
]
