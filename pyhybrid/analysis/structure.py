"""Structure of the grown agglomerates over a charge's populations (rule ``structure``).

The per-agglomerate quantities and their definitions are those of :mod:`pyhybrid.structure`
(radius of gyration r_g [d] with each sphere's own term, R_c = sqrt(5/3) r_g, filling factor
phi = M R^3 / R_c^3, mean coordination number 2 K / M from the DEM contact list, Coulomb
binding energy E_b [m d^2/tau^2]).  Population files of format version 3 store them for
every agglomerate at every output time (:mod:`pyhybrid.io`); for older files only the final
state is used.  The fractal dimension D_f at each output time is the slope of ln M against
ln r_g over the pooled agglomerates of at least ``m_min`` particles, with its standard error
(:func:`pyhybrid.structure.fractal_dimension`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import read_population
from ..structure import SNAPSHOT_COLUMNS, fractal_dimension, structure_table

__all__ = ["STRUCTURE_COLUMNS", "fractal_fits", "population_structure"]

#: Columns of :func:`population_structure` -> unit.
STRUCTURE_COLUMNS: dict[str, str] = {
    "population": "1", "time_yr": "yr", "size": "particles", "gyration_radius": "d",
    "characteristic_radius": "d", "filling_factor": "1", "coordination_number": "1",
    "binding_energy": "m d^2/tau^2", "binding_energy_per_particle": "m d^2/tau^2",
}  # fmt: skip


def population_structure(paths: Sequence[str | Path]) -> pd.DataFrame:
    """One row per agglomerate and output time of the population files ``paths`` (columns
    :data:`STRUCTURE_COLUMNS`; the output times of files without stored structure are
    replaced by their final state at the end time).

    Raises
    ------
    ValueError
        If ``paths`` is empty or a file is not a population file.
    """
    if not paths:
        raise ValueError("population_structure needs at least one population file")
    frames = []
    for path in paths:
        rec = read_population(path)
        index = int(rec.attrs.get("population", -1))
        if rec.snapshot_structure is not None:
            parts = [t.assign(time_yr=float(ty))
                     for ty, t in zip(rec.snapshot_times_yr, rec.snapshot_structure,
                                      strict=True)]  # fmt: skip
        else:
            parts = [structure_table(rec.final_state()).assign(time_yr=rec.end_time_yr)]
        for part in parts:
            frames.append(part.assign(population=index))
    out = pd.concat(frames, ignore_index=True)
    out["characteristic_radius"] = math.sqrt(5.0 / 3.0) * out["gyration_radius"]
    out["binding_energy_per_particle"] = out["binding_energy"] / out["size"]
    return out[list(STRUCTURE_COLUMNS)]


def fractal_fits(table: pd.DataFrame, m_min: int = 4) -> pd.DataFrame:
    """D_f at every output time of a :func:`population_structure` table, and the mean
    structure of the agglomerates of at least ``m_min`` particles.

    Returns
    -------
    pandas.DataFrame
        One row per ``time_yr``: ``d_f``, ``d_f_err`` (standard error of the slope; NaN
        where fewer than three agglomerates or two distinct radii), ``k_f`` (r_g in d),
        ``n`` (agglomerates in the fit), ``m_min``, and over the same agglomerates
        ``filling_factor_mean``, ``coordination_number_mean`` and
        ``binding_energy_per_particle_mean`` [m d^2/tau^2].
    """
    if not isinstance(m_min, (int, np.integer)) or m_min < 2:
        raise ValueError(f"m_min must be an integer >= 2, got {m_min!r}")
    missing = {"time_yr", "size", *SNAPSHOT_COLUMNS} - set(table.columns)
    if missing:
        raise ValueError(f"the structure table lacks the columns {sorted(missing)}")
    rows = []
    for t, group in table.groupby("time_yr", sort=True):
        big = group[group["size"] >= m_min]
        try:
            fit = fractal_dimension(big["size"], big["gyration_radius"], m_min=m_min)
            d_f, err, k_f = fit.d_f, fit.d_f_err, fit.k_f
        except ValueError:  # fewer than two distinct radii this early
            d_f = err = k_f = math.nan
        rows.append({
            "time_yr": float(t), "d_f": d_f, "d_f_err": err, "k_f": k_f, "n": len(big),
            "m_min": int(m_min),
            "filling_factor_mean": big["filling_factor"].mean(),
            "coordination_number_mean": big["coordination_number"].mean(),
            "binding_energy_per_particle_mean": (big["binding_energy"] / big["size"]).mean(),
        })  # fmt: skip
    return pd.DataFrame(rows)
