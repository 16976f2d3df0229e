"""Agglomerates of equal charged spheres and their derived properties (physics.md section 1).

An agglomerate keeps everything the collision core needs between collisions: particle
positions relative to its centre of mass (CoM), velocities in its CoM frame, angular
velocities, charge signs, and its internal contacts with their spring history (section 1:
dropping the springs would unbalance loaded contacts at the start of every collision).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .params import ContactParams

Array = NDArray[np.float64]

RADIUS = 0.5  #: particle radius R [d] (physics.md section 0)
SPRING_LEN = 7  #: xi_t (3), xi_r (3), xi_s (1) per contact (section 3)


def _finite_array(value: Any, shape: tuple[int, ...], name: str) -> Array:
    try:
        arr = np.array(value, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {type(value).__name__}") from exc
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return arr


def _pair_distances(pos: Array) -> tuple[NDArray[np.intp], NDArray[np.intp], Array]:
    i, j = np.triu_indices(pos.shape[0], k=1)
    return i, j, np.linalg.norm(pos[i] - pos[j], axis=1)


class Agglomerate:
    """An agglomerate of M equal spheres (diameter 1, mass 1) with charges s_k q.

    Parameters
    ----------
    positions : (M, 3) array
        Particle centres [d]; stored relative to the centre of mass.
    signs : (M,) array of +1 / -1
        Charge signs s_k.
    q : float
        Charge magnitude in units of q_ref (>= 0), the same for every particle.
    velocities : (M, 3) array, optional
        Particle velocities [d/tau]; stored in the CoM frame (the mean is removed).
    angular_velocities : (M, 3) array, optional
        Particle angular velocities [1/tau].
    contacts : (K, 2) int array, optional
        Internal contacts as particle index pairs.  ``None`` detects them from overlaps
        (centre distance < d) with zero springs.
    springs : (K, 7) array, optional
        Spring history of each contact (xi_t, xi_r, xi_s; physics.md section 3) in the
        agglomerate's frame, for the force on ``contacts[k, 0]`` from ``contacts[k, 1]``.
    max_overlap : float
        Particles closer than 1 - max_overlap are rejected as overlapping [d].

    Attributes
    ----------
    position, velocity : (3,) arrays or None
        CoM position [d] and velocity [d/tau] in the collision's CoM frame, for agglomerates
        that come out of :func:`pyhybrid.collide`; ``None`` otherwise.
    """

    def __init__(
        self,
        positions: Any,
        signs: Any,
        q: float = 1.0,
        velocities: Any = None,
        angular_velocities: Any = None,
        contacts: Any = None,
        springs: Any = None,
        *,
        max_overlap: float = ContactParams.max_initial_overlap,
    ) -> None:
        pos = np.asarray(positions) if not isinstance(positions, np.ndarray) else positions
        if pos.ndim != 2 or pos.shape[1:] != (3,) or pos.shape[0] < 1:
            raise ValueError(f"positions must have shape (M, 3) with M >= 1, got {pos.shape}")
        m = pos.shape[0]
        pos = _finite_array(pos, (m, 3), "positions")
        sg = _finite_array(signs, (m,), "signs")
        if not np.all(np.abs(sg) == 1.0):
            raise ValueError("signs must all be +1 or -1")
        if isinstance(q, bool) or not isinstance(q, (int, float, np.floating, np.integer)):
            raise ValueError(f"q must be a number, got {q!r}")
        if not math.isfinite(q) or q < 0:
            raise ValueError(f"q must be finite and >= 0, got {q!r}")
        vel = (
            np.zeros((m, 3))
            if velocities is None
            else _finite_array(velocities, (m, 3), "velocities")
        )
        om = (
            np.zeros((m, 3))
            if angular_velocities is None
            else _finite_array(angular_velocities, (m, 3), "angular_velocities")
        )
        self.positions: Array = pos - pos.mean(axis=0)
        self.velocities: Array = vel - vel.mean(axis=0)
        self.angular_velocities: Array = om
        self.signs: Array = sg
        self.q = float(q)
        i, j, r = _pair_distances(self.positions)
        close = r < 1.0 - max_overlap
        if np.any(close):
            k = int(np.argmax(close))
            raise ValueError(
                f"particles {i[k]} and {j[k]} overlap by {1.0 - r[k]:.3g} d "
                f"(more than max_overlap = {max_overlap})"
            )
        if contacts is None:
            if springs is not None:
                raise ValueError("springs given without contacts")
            touching = r < 1.0
            self.contacts = np.stack([i[touching], j[touching]], axis=1).astype(np.int32)
            self.springs: Array = np.zeros((self.contacts.shape[0], SPRING_LEN))
        else:
            c = np.asarray(contacts)
            if c.size == 0:
                c = c.reshape(0, 2)
            if c.ndim != 2 or c.shape[1] != 2 or not np.issubdtype(c.dtype, np.integer):
                raise ValueError(
                    f"contacts must be an integer array of shape (K, 2), got {c.shape} {c.dtype}"
                )
            if np.any((c < 0) | (c >= m)) or np.any(c[:, 0] == c[:, 1]):
                raise ValueError("contacts must name two different particles in 0..M-1")
            self.contacts = c.astype(np.int32)
            k = c.shape[0]
            self.springs = (
                np.zeros((k, SPRING_LEN))
                if springs is None
                else _finite_array(springs, (k, SPRING_LEN), "springs")
            )
        self.position: Array | None = None
        self.velocity: Array | None = None

    # -- derived properties (physics.md section 1) -------------------------------------
    @property
    def size(self) -> int:
        """Number of particles M (= mass in units of m)."""
        return int(self.positions.shape[0])

    @property
    def charges(self) -> Array:
        """Particle charges q_k = s_k q [q_ref]."""
        return self.signs * self.q

    @property
    def charge(self) -> float:
        """Total charge Q = sum q_k [q_ref]."""
        return float(self.charges.sum())

    @property
    def dipole(self) -> Array:
        """Dipole moment p = sum q_k x_k about the CoM [q_ref d]."""
        return self.charges @ self.positions

    @property
    def quadrupole(self) -> Array:
        """Traceless quadrupole Theta_ab = sum q_k (3 x_a x_b - |x|^2 delta_ab) [q_ref d^2]."""
        x, qk = self.positions, self.charges
        r2 = np.einsum("ka,ka->k", x, x)
        return 3.0 * np.einsum("k,ka,kb->ab", qk, x, x) - np.eye(3) * (qk @ r2)

    @property
    def extent(self) -> float:
        """Maximal extent rho = max_k |x_k| + R [d] (section 1 Choice)."""
        return float(np.linalg.norm(self.positions, axis=1).max() + RADIUS)

    @property
    def gyration_radius(self) -> float:
        """r_g with r_g^2 = mean |x_k|^2 + (3/5) R^2 [d] (section 1 Choice)."""
        return math.sqrt(float(np.mean(np.sum(self.positions**2, axis=1))) + 0.6 * RADIUS**2)

    @property
    def inertia(self) -> Array:
        """Inertia tensor about the CoM including each sphere's own inertia [m d^2]."""
        x = self.positions
        r2 = np.sum(x**2, axis=1)
        return np.eye(3) * float(np.sum(r2 + 0.4 * RADIUS**2)) - x.T @ x

    def rotated(self, rotation: Any) -> Agglomerate:
        """A copy rotated by the 3x3 matrix ``rotation`` (positions, velocities, angular
        velocities and springs; the torsion spring is a scalar)."""
        R = _finite_array(rotation, (3, 3), "rotation")
        s = self.springs.copy()
        s[:, 0:3] = s[:, 0:3] @ R.T
        s[:, 3:6] = s[:, 3:6] @ R.T
        out = Agglomerate(
            self.positions @ R.T,
            self.signs,
            self.q,
            self.velocities @ R.T,
            self.angular_velocities @ R.T,
            self.contacts.copy(),
            s,
        )
        return out

    def __repr__(self) -> str:
        return (
            f"Agglomerate(size={self.size}, q={self.q}, charge={self.charge:g}, "
            f"contacts={self.contacts.shape[0]})"
        )


def static_overlap(q: float, params: ContactParams | None = None) -> float:
    """Overlap xi_eq of a Coulomb-bound +q/-q pair: k_n sqrt(R_eff) xi^(3/2) = q^2/(d - xi)^2
    (physics.md section 2) [d]."""
    p = params or ContactParams()
    if not (math.isfinite(q) and q >= 0):
        raise ValueError(f"q must be finite and >= 0, got {q!r}")
    if q == 0:
        return 0.0
    rho_h = p.k_n * math.sqrt(0.25)
    return brentq(
        lambda x: rho_h * x**1.5 - q**2 / (1.0 - x) ** 2, 0.0, 0.5, xtol=1e-16, rtol=1e-15
    )


def monomer(q: float = 1.0, sign: int = +1) -> Agglomerate:
    """A single particle of charge sign * q at rest."""
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    return Agglomerate(np.zeros((1, 3)), [float(sign)], q)


def dimer(q: float = 1.0, params: ContactParams | None = None) -> Agglomerate:
    """A neutral +q/-q pair at the static overlap of physics.md section 2 (in contact), at rest,
    along x, with zero springs."""
    half = 0.5 * (1.0 - static_overlap(q, params))
    return Agglomerate([[half, 0, 0], [-half, 0, 0]], [1.0, -1.0], q, contacts=[[0, 1]])
