"""Random Coulomb-bound agglomerates built by ballistic aggregation.

Test and benchmark inputs for the collision core (the KMC itself starts from dimers,
physics.md section 8).  Particles are the equal spheres of physics.md section 0 (diameter
d = 1, charge s_k q); each new particle is shot along a random straight line at the growing
agglomerate (ballistic particle-cluster aggregation) and sticks only if the first particle
it meets has the opposite charge sign, so every particle is bound to the agglomerate by the
Coulomb attraction of at least one contact partner.  It is placed at the static overlap
xi_eq of that pair (physics.md section 2), so each such contact starts in its static
equilibrium, with zero springs (section 3), at rest.
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import NDArray

from .agglomerate import Agglomerate, static_overlap
from .params import ContactParams

__all__ = ["MAX_PLACEMENT_OVERLAP", "ballistic_agglomerate"]

#: Placements that would overlap a particle other than the contact partner by more than
#: this are rejected and retried [d].
MAX_PLACEMENT_OVERLAP = 1e-3

#: Rays shot per vectorised batch, and the largest number of batches for one particle.
_RAYS_PER_BATCH = 16
_MAX_BATCHES = 10_000


def _unit_vectors(rng: np.random.Generator, k: int) -> NDArray[np.float64]:
    """``k`` directions drawn uniformly on the unit sphere (normalised Gaussians)."""
    u = rng.standard_normal((k, 3))
    norm = np.linalg.norm(u, axis=1, keepdims=True)
    # a zero Gaussian vector has probability 0; guard against it anyway
    norm[norm == 0.0] = 1.0
    return u / norm


def _next_sign(charge_sum: float, rng: np.random.Generator) -> float:
    """Sign of the next particle: opposite to the current total charge, random if neutral.

    With this rule the sum of signs alternates between 0 and +-1, so |Q| <= q always.
    """
    if charge_sum > 0:
        return -1.0
    if charge_sum < 0:
        return 1.0
    return 1.0 if rng.random() < 0.5 else -1.0


def _place(
    pos: NDArray[np.float64],
    signs: NDArray[np.float64],
    sign: float,
    contact_distance: float,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Position of one new particle of ``sign`` stuck to the agglomerate ``pos``.

    Rays are shot with a uniformly random direction u and an offset drawn uniformly over the
    disc of radius R_b + d perpendicular to u (R_b: largest centre distance from the centroid),
    starting outside every particle.  The first particle k a ray meets (centre distance d) is
    the contact partner; a ray that misses, meets a particle of the same sign, or whose
    placement overlaps another particle by more than :data:`MAX_PLACEMENT_OVERLAP` is rejected.
    The new centre is put on the line from x_k through the touching point, at the centre
    distance ``contact_distance`` = d - xi_eq from x_k.
    """
    centre = pos.mean(axis=0)
    r_b = float(np.sqrt(((pos - centre) ** 2).sum(axis=1)).max())
    disc = r_b + 1.0
    r_min = 1.0 - MAX_PLACEMENT_OVERLAP
    for _ in range(_MAX_BATCHES):
        m = _RAYS_PER_BATCH
        u = _unit_vectors(rng, m)  # (m, 3)
        # offset uniform over the disc: radius disc * sqrt(U), in-plane direction from a
        # random vector projected onto the plane normal to u
        e = _unit_vectors(rng, m)
        e -= np.einsum("ra,ra->r", e, u)[:, None] * u
        e_norm = np.linalg.norm(e, axis=1, keepdims=True)
        e = np.divide(e, e_norm, out=np.zeros_like(e), where=e_norm > 0)
        rad = disc * np.sqrt(rng.random(m))
        start = centre + rad[:, None] * e - (disc + 1.0) * u  # outside all spheres
        w = pos[None, :, :] - start[:, None, :]  # (m, n, 3)
        along = np.einsum("rna,ra->rn", w, u)
        perp2 = np.einsum("rna,rna->rn", w, w) - along**2
        hit = perp2 < 1.0
        t_hit = np.where(hit, along - np.sqrt(np.clip(1.0 - perp2, 0.0, None)), np.inf)
        first = np.argmin(t_hit, axis=1)  # (m,)
        for r in range(m):
            k = int(first[r])
            if not np.isfinite(t_hit[r, k]) or signs[k] == sign:
                continue
            touch = start[r] + t_hit[r, k] * u[r]
            nrm = touch - pos[k]
            nrm /= np.linalg.norm(nrm)
            new = pos[k] + contact_distance * nrm
            dist = np.sqrt(((pos - new) ** 2).sum(axis=1))
            dist[k] = np.inf
            if np.all(dist >= r_min):
                return new
    raise RuntimeError(  # pragma: no cover - needs an astronomically unlucky stream
        f"ballistic_agglomerate: no placement for particle {pos.shape[0]} after "
        f"{_MAX_BATCHES * _RAYS_PER_BATCH} rays"
    )


def ballistic_agglomerate(
    n: int,
    q: float,
    rng: np.random.Generator,
    *,
    params: ContactParams | None = None,
) -> Agglomerate:
    """A random Coulomb-bound agglomerate of ``n`` particles by ballistic aggregation.

    Particles are added one at a time (ballistic particle-cluster aggregation with
    sign-selective sticking):

    1. the sign s of the new particle is opposite to the current total charge, or random
       (+1 / -1 with equal probability) when the agglomerate is neutral, so the total charge
       stays within [-q, q] (0 for even ``n``, +-q for odd ``n``);
    2. it travels along a random straight line (uniform direction, uniform offset over the
       agglomerate's cross-section) and the first particle it would touch is its partner; a
       line that misses, or whose partner has the same sign, is discarded and a new one drawn
       (like charges repel, so the particle is assumed not to stick there);
    3. it is placed at the centre distance d - xi_eq(q) from the partner, xi_eq the static
       overlap of a Coulomb-bound +q/-q pair (physics.md section 2), on the line from the
       partner through the touching point; placements closer than d - 1e-3 to any other
       particle are rejected and retried (by construction of the first hit, other particles
       can only come within xi_eq of contact).

    The result is at rest (zero velocities and angular velocities), its contacts are the pairs
    with centre distance < d (physics.md section 0: contact iff xi > 0) with zero springs
    (section 3), and its positions are relative to its centre of mass (section 1).  Every
    particle touches at least one particle of the opposite sign, and the contact graph is
    connected, for q > 0.  For q = 0 there is no Coulomb binding and xi_eq = 0: the spheres
    are tangent (centre distance d to round-off), so the contact list is not meaningful.

    The agglomerate is not in many-body mechanical equilibrium: xi_eq balances the pair
    attraction only, while the other particles add forces of the same order (like-signed
    neighbours push, unbonded opposite-signed ones pull), and the model has no adhesion
    (physics.md sections 2-4).  For n of 10 to 500 about 7 to 21 % of the contacts start with
    a net separating Coulomb force.  Simulated on its own it rattles for some tau (contacts
    open and close again, opposite-signed neighbours snap together) before settling, and it
    can lose a particle.  Relax it first where a quiescent agglomerate is needed.

    Parameters
    ----------
    n : int
        Number of particles, >= 1.
    q : float
        Charge magnitude in units of q_ref (physics.md section 0), finite and >= 0.
    rng : numpy.random.Generator
        Source of all random numbers; the same generator state gives the same agglomerate
        (bit for bit).
    params : ContactParams, optional
        Contact parameters for the static overlap (k_n; Table 1 defaults).

    Returns
    -------
    Agglomerate
        ``n`` particles with charges s_k q.

    Raises
    ------
    ValueError
        If ``n`` is not an integer >= 1, ``q`` is not a finite number >= 0, or ``rng`` is not
        a ``numpy.random.Generator`` (the message names the argument).
    """
    if isinstance(n, bool) or not isinstance(n, numbers.Integral):
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if isinstance(q, bool) or not isinstance(q, numbers.Real):
        raise ValueError(f"q must be a finite number >= 0, got {q!r}")
    if not math.isfinite(q) or q < 0:
        raise ValueError(f"q must be a finite number >= 0, got {q!r}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    n, q = int(n), float(q)
    contact_distance = 1.0 - static_overlap(q, params)

    pos = np.zeros((n, 3))
    signs = np.zeros(n)
    signs[0] = _next_sign(0.0, rng)
    for k in range(1, n):
        signs[k] = _next_sign(float(signs[:k].sum()), rng)
        pos[k] = _place(pos[:k], signs[:k], signs[k], contact_distance, rng)
    return Agglomerate(pos, signs, q)
