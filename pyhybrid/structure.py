"""Structure of agglomerates: size, compactness, contacts and Coulomb binding.

Natural units (physics.md section 0): lengths in d (particle diameter; sphere radius
R = 1/2), charges in q_ref, energies in m d^2 / tau^2 = q_ref^2 / d.  Positions are the
particle centres; every function takes plain arrays, :func:`agglomerate_structure` and
:func:`structure_table` take :class:`~pyhybrid.Agglomerate` objects.

Radius of gyration
    r_g^2 = (1/M) sum_k |x_k - x_cm|^2 + (3/5) R^2 with R = 1/2 (physics.md section 1: each
    sphere's own mass distribution is included, so a monomer has r_g = sqrt(3/20) d);
    ``spheres=False`` gives the centres-only r_g.
Characteristic radius and filling factor
    R_c = sqrt(5/3) r_g, the radius of the homogeneous sphere with the same r_g; the filling
    factor is the volume of the M spheres over the volume of that sphere,
    phi = M R^3 / R_c^3 = M / (8 R_c^3).  With the sphere term in r_g a monomer has R_c = R
    and phi = 1 exactly.
Fractal dimension
    D_f from M = k_f r_g^D_f over a population: least squares of ln M against ln r_g, with
    the standard error of the slope (:func:`fractal_dimension`).
Mean coordination number
    Touching pairs K per particle, 2 K / M: from an agglomerate's contact list, or from the
    geometry (centre distance <= d, within a relative tolerance).
Coulomb binding energy
    The energy needed to disperse the particles to infinite separation,
    E_b = -sum_{k<l} q_k q_l / |x_k - x_l| (Gaussian units, physics.md section 0); positive
    for a Coulomb-bound agglomerate.  Contact (adhesion, spring) energies are not included.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.distance import pdist

if TYPE_CHECKING:
    from .agglomerate import Agglomerate

FloatArray = NDArray[np.float64]

__all__ = [
    "SPHERE_RADIUS",
    "FractalFit",
    "Structure",
    "agglomerate_structure",
    "characteristic_radius",
    "coordination_number",
    "coulomb_binding_energy",
    "filling_factor",
    "fractal_dimension",
    "gyration_radius",
    "SNAPSHOT_COLUMNS",
    "snapshot_columns",
    "structure_table",
]

#: Particle radius R [d] (physics.md section 0).
SPHERE_RADIUS = 0.5
#: Relative tolerance on the contact distance d of the geometric coordination number.
TOUCH_RTOL = 1e-9


def _positions(positions: ArrayLike) -> FloatArray:
    x = np.asarray(positions, np.float64)
    if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 1:
        raise ValueError(f"positions must have shape (M, 3) with M >= 1, got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("positions must be finite")
    return x


def gyration_radius(positions: ArrayLike, spheres: bool = True) -> float:
    """Radius of gyration r_g [d] of equal spheres at ``positions`` [d] (module docstring).

    Parameters
    ----------
    positions : array_like (M, 3)
        Particle centres [d] (any origin).
    spheres : bool
        Include each sphere's own (3/5) R^2 (physics.md section 1, the package's r_g);
        False: centres only.
    """
    x = _positions(positions)
    r2 = float(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1)))
    return math.sqrt(r2 + (0.6 * SPHERE_RADIUS**2 if spheres else 0.0))


def characteristic_radius(positions: ArrayLike) -> float:
    """R_c = sqrt(5/3) r_g [d]: radius of the homogeneous sphere with the agglomerate's r_g
    (sphere term included)."""
    return math.sqrt(5.0 / 3.0) * gyration_radius(positions)


def filling_factor(positions: ArrayLike) -> float:
    """phi = M R^3 / R_c^3: volume of the spheres over the volume of the sphere of radius
    R_c = sqrt(5/3) r_g (module docstring; 1 for a monomer)."""
    x = _positions(positions)
    return float(x.shape[0] * SPHERE_RADIUS**3 / characteristic_radius(x) ** 3)


def coordination_number(positions: ArrayLike, contacts: ArrayLike | None = None,
                        rtol: float = TOUCH_RTOL) -> float:  # fmt: skip
    """Mean coordination number 2 K / M (touching pairs K per particle).

    Parameters
    ----------
    positions : array_like (M, 3)
        Particle centres [d].
    contacts : array_like (K, 2) of int, optional
        Contact list (e.g. :attr:`Agglomerate.contacts`); each distinct unordered pair counts
        once.  Default: the pairs whose centre distance is at most d (1 + ``rtol``).
    rtol : float
        Relative tolerance of the geometric contact test.
    """
    x = _positions(positions)
    m = x.shape[0]
    if contacts is not None:
        c = np.asarray(contacts, np.int64).reshape(-1, 2)
        if np.any(c < 0) or np.any(c >= m) or np.any(c[:, 0] == c[:, 1]):
            raise ValueError("contacts must be pairs of distinct particle indices < M")
        k = np.unique(np.sort(c, axis=1), axis=0).shape[0]
    else:
        k = int(np.count_nonzero(pdist(x) <= 1.0 + rtol)) if m > 1 else 0
    return 2.0 * k / m


def coulomb_binding_energy(positions: ArrayLike, charges: ArrayLike) -> float:
    """E_b = -sum_{k<l} q_k q_l / |x_k - x_l| [m d^2/tau^2]: the energy that disperses the
    particles to infinity against their Coulomb interaction (module docstring).

    Parameters
    ----------
    positions : array_like (M, 3)
        Particle centres [d] (distinct).
    charges : array_like (M,)
        Particle charges q_k = s_k q [q_ref].
    """
    x = _positions(positions)
    q = np.asarray(charges, np.float64).ravel()
    if q.shape[0] != x.shape[0] or not np.all(np.isfinite(q)):
        raise ValueError("charges must be M finite numbers")
    if x.shape[0] < 2:
        return 0.0
    r = pdist(x)
    if np.any(r <= 0):
        raise ValueError("two particles share a position")
    i, j = np.triu_indices(x.shape[0], 1)  # the pair order of pdist
    return float(-np.sum(q[i] * q[j] / r))


@dataclass
class Structure:
    """Structure of one agglomerate (module docstring for the definitions and units)."""

    size: int
    gyration_radius: float
    characteristic_radius: float
    filling_factor: float
    coordination_number: float
    binding_energy: float

    def to_row(self) -> dict[str, Any]:
        """The values as one table row."""
        return asdict(self)


def agglomerate_structure(agg: Agglomerate) -> Structure:
    """:class:`Structure` of an agglomerate; the coordination number from its contact list
    (the contacts the DEM keeps, physics.md section 3)."""
    x = agg.positions
    return Structure(
        size=int(agg.size),
        gyration_radius=gyration_radius(x),
        characteristic_radius=characteristic_radius(x),
        filling_factor=filling_factor(x),
        coordination_number=coordination_number(x, agg.contacts),
        binding_energy=coulomb_binding_energy(x, agg.charges),
    )


#: Structure values stored per agglomerate with every snapshot of a population file
#: (:mod:`pyhybrid.io`): name -> (unit, description).  R_c follows from r_g.
SNAPSHOT_COLUMNS: dict[str, tuple[str, str]] = {
    "gyration_radius": ("d", "radius of gyration r_g, each sphere's own (3/5) R^2 included"),
    "filling_factor": ("1", "M R^3 / R_c^3 with R_c = sqrt(5/3) r_g"),
    "coordination_number": ("1", "2 K / M, K the contacts of the DEM contact list"),
    "binding_energy": ("m d^2/tau^2", "Coulomb energy to disperse the particles to infinity"),
}


def snapshot_columns(agglomerates: Sequence[Agglomerate]) -> dict[str, FloatArray]:
    """The :data:`SNAPSHOT_COLUMNS` of ``agglomerates`` as arrays (one entry per
    agglomerate, in their order)."""
    rows = [agglomerate_structure(a) for a in agglomerates]
    return {name: np.array([getattr(r, name) for r in rows], np.float64)
            for name in SNAPSHOT_COLUMNS}  # fmt: skip


def structure_table(agglomerates: Sequence[Agglomerate]) -> pd.DataFrame:
    """One row of :class:`Structure` per agglomerate (e.g. a population's final state,
    :meth:`pyhybrid.PopulationRecord.final_state`)."""
    cols = list(Structure.__dataclass_fields__)
    return pd.DataFrame([agglomerate_structure(a).to_row() for a in agglomerates], columns=cols)


@dataclass
class FractalFit:
    """M = k_f r_g^D_f over a population (:func:`fractal_dimension`).

    Attributes
    ----------
    d_f, d_f_err : float
        Fractal dimension and the standard error of the fitted slope (NaN with fewer than
        three agglomerates).
    k_f : float
        Prefactor (r_g in d).
    n : int
        Agglomerates in the fit.
    m_min : int
        Smallest size used [particles].
    """

    d_f: float
    d_f_err: float
    k_f: float
    n: int
    m_min: int


def fractal_dimension(sizes: ArrayLike, gyration_radii: ArrayLike, m_min: int = 2) -> FractalFit:
    """Fractal dimension D_f from r_g against M: least squares of ln M = ln k_f + D_f ln r_g
    over the agglomerates of at least ``m_min`` particles.

    Parameters
    ----------
    sizes : array_like of int (N,)
        Agglomerate sizes M [particles].
    gyration_radii : array_like (N,)
        Their r_g [d] (:func:`gyration_radius`).
    m_min : int
        Smallest size in the fit (monomers have no structure).

    Raises
    ------
    ValueError
        If the arrays differ in shape, or fewer than two distinct radii remain.
    """
    m = np.asarray(sizes, np.float64).ravel()
    rg = np.asarray(gyration_radii, np.float64).ravel()
    if m.shape != rg.shape:
        raise ValueError("sizes and gyration_radii must have the same length")
    sel = (m >= m_min) & np.isfinite(rg) & (rg > 0)
    x, y = np.log(rg[sel]), np.log(m[sel])
    if np.unique(x).size < 2:
        raise ValueError(f"the fractal fit needs >= 2 distinct r_g of M >= {m_min}")
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    slope = float(np.sum((x - xm) * (y - ym)) / sxx)
    icpt = float(ym - slope * xm)
    dof = x.size - 2
    err = math.sqrt(float(np.sum((y - icpt - slope * x) ** 2)) / dof / sxx) if dof > 0 else math.nan
    return FractalFit(slope, err, math.exp(icpt), int(x.size), int(m_min))
