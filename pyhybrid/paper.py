"""The published numbers of the paper as data.

"A hybrid simulation method for protoplanetary dust evolution", A&A 694, A191 (2025).
Every number here cites where in the paper it comes from; physics.md section 9
restates the targets.  Sizes M are in primary particles, times in years (t_L = 1 yr,
Table 1), charges as q / q_ref.

Only the three charge factors the paper simulated (0.9, 1.0, 1.1) have values; asking for
any other raises :class:`ValueError` naming the charge (:func:`check_charge`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config import charge_key

__all__ = [
    "ASD_HEAD_SLOPE",
    "CHARGES",
    "FIG3_END_STATES",
    "M0",
    "M_STAR_ABOVE_FINAL_MEAN_SIZE",
    "N_DIMERS_INIT",
    "N_POPULATIONS",
    "PUBLISHED_ASYMPTOTIC_AGGLOMERATES",
    "T_END_YR",
    "TABLE2",
    "Fig3EndState",
    "Table2Row",
    "asymptotic_agglomerates",
    "check_charge",
    "fig3_end_states",
    "has_charge",
    "initial_slope",
    "paper_mean_size",
    "slope_ratio",
    "table2_row",
]

#: <M>_0 of the convergence fit: every population starts as neutral dimers (Sect. 3, first
#: paragraph; fixed in the fit of Fig. 4 / Table 2).
M0: float = 2.0
#: Populations per charge (Sect. 3: "an ensemble of 56 systems ... for each studied particle
#: charge"; Fig. 3 caption: "3 x 56 populations").
N_POPULATIONS: int = 56
#: Initial agglomerates per population, N_A,init (Fig. 3 caption: "All populations started
#: with N_A,init = 500 dimers"; Sect. 3: "Each population started off with 1000 particles").
N_DIMERS_INIT: int = 500
#: End time of every population [yr] (Fig. 3 caption and Sect. 3.2: t = 98 yr).
T_END_YR: float = 98.0
#: Slope of the power-law head of the ASD (Sect. 3.2: "the exponent of -1.5 produced in our
#: simulations (see Fig. 6)").
ASD_HEAD_SLOPE: float = -1.5
#: Sect. 3.2: "this characteristic size M* is larger than the average size <M>(t = 98 yrs)
#: in Fig. 4" (the power-law head skews the mean towards small agglomerates).
M_STAR_ABOVE_FINAL_MEAN_SIZE: bool = True


@dataclass(frozen=True)
class Table2Row:
    """One column of the paper's Table 2 ("Fit parameters included in Figs. 4 and 6").

    Attributes
    ----------
    q : float
        Charge factor q / q_ref.
    m_inf : float
        Asymptotic mean size <M>_inf [particles] of the fit
        <M>(t) = <M>_inf - (<M>_inf - <M>_0) exp(-t / t*) (Fig. 4).
    t_star_yr : float
        Convergence time t* [yr] of the same fit.
    m_star : float
        Characteristic size M* [particles] of the exponential tail exp(-M / M*) of the ASD
        at 98 yr (Fig. 6).
    """

    q: float
    m_inf: float
    t_star_yr: float
    m_star: float


#: Table 2 of the paper, keyed by charge factor.  No uncertainties are published.
TABLE2: dict[float, Table2Row] = {
    0.9: Table2Row(q=0.9, m_inf=8.0, t_star_yr=100.0, m_star=50.0),  # Table 2, column 0.9
    1.0: Table2Row(q=1.0, m_inf=10.5, t_star_yr=37.0, m_star=62.0),  # Table 2, column 1.0
    1.1: Table2Row(q=1.1, m_inf=14.7, t_star_yr=25.0, m_star=90.0),  # Table 2, column 1.1
}
#: The charge factors the paper simulated (Sect. 3, Table 2).
CHARGES: tuple[float, ...] = tuple(TABLE2)


def has_charge(q: float) -> bool:
    """Whether the paper simulated charge factor ``q`` (compared as round(1000 q))."""
    return any(charge_key(p) == charge_key(q) for p in TABLE2)


def check_charge(q: float) -> float:
    """The paper's charge factor equal to ``q`` (compared as round(1000 q)).

    Raises
    ------
    ValueError
        If the paper did not simulate ``q``; the message names it.
    """
    for p in TABLE2:
        if charge_key(p) == charge_key(q):
            return p
    raise ValueError(f"the paper did not simulate charge factor q/q_ref = {q!r}; it has "
                     f"{', '.join(f'{p:.1f}' for p in TABLE2)}")  # fmt: skip


def table2_row(q: float) -> Table2Row:
    """Table 2 of the paper for charge factor ``q`` (:class:`ValueError` if not simulated)."""
    return TABLE2[check_charge(q)]


def paper_mean_size(q: float, t_yr: ArrayLike) -> NDArray[np.float64]:
    """The paper's fitted mean size <M>(t) = <M>_inf - (<M>_inf - 2) exp(-t / t*) [particles]
    (Fig. 4 with the parameters of Table 2, <M>_0 = 2) at times ``t_yr`` [yr].

    Raises
    ------
    ValueError
        If the paper did not simulate ``q``.
    """
    row = table2_row(q)
    t = np.asarray(t_yr, np.float64)
    return np.asarray(row.m_inf - (row.m_inf - M0) * np.exp(-t / row.t_star_yr), np.float64)


def initial_slope(q: float) -> float:
    """d<M>/dt at t = 0 of the paper's fitted curve, (<M>_inf - 2) / t* [particles/yr]
    (Table 2): 0.060, 0.230, 0.508 for q = 0.9, 1.0, 1.1.

    Raises
    ------
    ValueError
        If the paper did not simulate ``q``.
    """
    row = table2_row(q)
    return (row.m_inf - M0) / row.t_star_yr


def slope_ratio(q_high: float = 1.1, q_low: float = 0.9) -> float:
    """Ratio of the paper's initial slopes (:func:`initial_slope`) of two charges; about 8.5
    for 1.1 : 0.9 (Table 2).

    Raises
    ------
    ValueError
        If the paper did not simulate one of the charges.
    """
    return initial_slope(q_high) / initial_slope(q_low)


# --------------------------------------------------------------------------------------------
# Fig. 3 and Sect. 3.1: topping up and the end state of the populations
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Fig3EndState:
    """A set of the paper's populations at t = 98 yr, as the caption of Fig. 3 describes them.

    Attributes
    ----------
    n_top_ups : int
        Times every population of the set was duplicated by topping up.
    n_particles : int
        N at the end [particles] (2 x 500 x 2^n_top_ups for N_A,init = 500 dimers).
    n_agglomerates_below, n_agglomerates_above : float
        The set's populations have N_A below / above this [agglomerates] at the end (NaN:
        no bound stated), for N_A,init = 500.
    """

    n_top_ups: int
    n_particles: int
    n_agglomerates_below: float = math.nan
    n_agglomerates_above: float = math.nan

    def holds_n_agglomerates(self, n_agglomerates: float,
                             n_dimers_init: int = N_DIMERS_INIT) -> bool:  # fmt: skip
        """Whether an end state with ``n_agglomerates`` lies within the set's N_A bounds,
        scaled by ``n_dimers_init / 500`` for populations of another initial size."""
        scale = n_dimers_init / N_DIMERS_INIT
        below = math.isnan(self.n_agglomerates_below) or (
            n_agglomerates < self.n_agglomerates_below * scale
        )
        above = math.isnan(self.n_agglomerates_above) or (
            n_agglomerates > self.n_agglomerates_above * scale
        )
        return below and above


#: Fig. 3 caption: "The populations with q = 0.9 q_ref finished with N = 2000 particles
#: (duplicated once) and the populations with q = 1.0 q_ref finished with N = 4000 particles
#: (duplicated twice).  Two distinct sets of populations with q = 1.1 q_ref are visible, with
#: (N_A < 325, N = 4000) and (N_A > 475, N = 8000), respectively.  The populations with
#: N = 8000 are duplicated three times."
FIG3_END_STATES: dict[float, tuple[Fig3EndState, ...]] = {
    0.9: (Fig3EndState(n_top_ups=1, n_particles=2000),),
    1.0: (Fig3EndState(n_top_ups=2, n_particles=4000),),
    1.1: (Fig3EndState(n_top_ups=2, n_particles=4000, n_agglomerates_below=325.0),
          Fig3EndState(n_top_ups=3, n_particles=8000, n_agglomerates_above=475.0)),
}  # fmt: skip

#: Sect. 3.1: "we get N_A,inf ~ 272 and N_A,inf ~ 544 for N = 4000 and N = 8000,
#: respectively, for the populations with particle charges q = 1.1 q_ref" (= N / <M>_inf);
#: keyed by (charge factor, N [particles]).
PUBLISHED_ASYMPTOTIC_AGGLOMERATES: dict[tuple[float, int], float] = {
    (1.1, 4000): 272.0,
    (1.1, 8000): 544.0,
}


def fig3_end_states(q: float) -> tuple[Fig3EndState, ...]:
    """The sets of end states of the paper's populations of charge ``q`` at 98 yr (Fig. 3).

    Raises
    ------
    ValueError
        If the paper did not simulate ``q``.
    """
    return FIG3_END_STATES[check_charge(q)]


def asymptotic_agglomerates(q: float, n_particles: float) -> float:
    """Ensemble-mean number of agglomerates in the stationary state, N_A,inf = N / <M>_inf
    (Sect. 3.1 with <M>_inf of Table 2), for a population of ``n_particles`` [particles].

    Raises
    ------
    ValueError
        If the paper did not simulate ``q``.
    """
    return float(n_particles) / table2_row(q).m_inf
