"""Shared helpers of the test suite (natural units, physics.md section 0)."""

from __future__ import annotations

import numpy as np

import pyhybrid as ph

#: start uncharged monomers just apart: same physics as d_init = 10 rho, far fewer steps
NEAR = {"d_init_factor": 2.05}


#: effective mass and k_n sqrt(R_eff) of two equal spheres with Table 1 (section 2)
M_EFF, RHO_H = 0.5, 5e5 * 0.5


def head_on(g: float, mode: str = "paper", **params: float | bool) -> ph.CollisionResult:
    """Head-on collision of two uncharged monomers at relative speed g, traced every step."""
    p = ph.ContactParams(**{**NEAR, **params})  # type: ignore[arg-type]
    return ph.collide(ph.monomer(0.0), ph.monomer(0.0), g, impact_parameter=0.0, params=p,
                      mode=mode, trace_every=1)  # fmt: skip


def elastic_contact_time(g: float) -> float:
    """Contact time of the undamped Hertz impact, 3.2181 (m_eff / rho_H)^(2/5) g^(-1/5)."""
    return 3.2181 * (M_EFF / RHO_H) ** 0.4 * g**-0.2


def restitution(res: ph.CollisionResult, g: float) -> float:
    """Normal restitution from the outcome of :func:`head_on` (body b starts at +x)."""
    a, b = res.fragments
    return float((b.velocity - a.velocity)[0] / g)


def contact_duration(res: ph.CollisionResult) -> float:
    """Time with overlap > 0, from a trace recorded every step."""
    tr = res.trace
    return float(tr.loc[tr.n_touching > 0, "dt"].sum())


def pade_restitution(g: float, k_n: float = 5e5, gamma_n: float = 2e3) -> float:
    """Restitution of the HKK law, Pade form of Mueller & Poeschel 2011 (physics.md section 2)."""
    m_eff, rho_h = 0.5, k_n * np.sqrt(0.25)
    A = gamma_n * m_eff / k_n
    x = np.sqrt(A * (rho_h / m_eff) ** 0.4 * g**0.2)
    num = 1 + 1.07232 * x + 0.574198 * x**2 + 0.141552 * x**3
    den = (
        1
        + 1.07232 * x
        + 1.72765 * x**2
        + 1.37842 * x**3
        + 1.19449 * x**4
        + 0.467273 * x**5
        + 0.235585 * x**6
    )
    return float(num / den)


def asymptote(r: np.ndarray, u: np.ndarray, k: float, outgoing: bool) -> np.ndarray:
    """Direction of the incoming / outgoing asymptote of the hyperbolic orbit through the
    relative state (r, u) with k = Q1 Q2 / m_red (physics.md section 10)."""
    h = np.cross(r, u)
    A = np.cross(u, h) + k * r / np.linalg.norm(r)
    e = np.linalg.norm(A) / abs(k)
    side = np.sqrt(1 - 1 / e**2) * np.cross(h, A) / (np.linalg.norm(h) * np.linalg.norm(A))
    lead = A / (np.linalg.norm(A) * e)
    return lead + side if outgoing else -lead + side


def dimer_collision(seed: int, params: ph.ContactParams) -> ph.CollisionResult:
    """A fast-mode collision of two Coulomb-bound dimers at v = 1.111, drawn with ``seed``."""
    return ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(seed),
                      mode="fast", params=params)  # fmt: skip


def dimer_angmom_error(seed: int, params: ph.ContactParams) -> float:
    """Relative angular momentum error of a fast-mode dimer-dimer collision at v = 1.111
    (linear momentum checked to round-off on the way; physics.md section 5)."""
    s = dimer_collision(seed, params).stats
    assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
    L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
    return float(np.linalg.norm(L1 - L0) / np.linalg.norm(L0))
