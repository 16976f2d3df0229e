"""Two-body Coulomb dynamics against the analytic Kepler/Rutherford results
(physics.md section 10)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import asymptote

import pyhybrid as ph


@pytest.mark.parametrize(
    "q, v, b, theta_deg, r_min",
    [(1.0, 2.0, 1.0, 53.1301, 1.618), (1.1, 1.5, 2.0, 56.5408, 3.346)],
)
def test_rutherford_scattering_of_like_charged_monomers(q, v, b, theta_deg, r_min) -> None:
    # the worked cases of physics.md section 10 and their closed forms
    assert 2 * np.degrees(np.arctan(2 * q**2 / (v**2 * b))) == pytest.approx(theta_deg, abs=1e-4)
    assert 2 * q**2 / v**2 + np.sqrt(4 * q**4 / v**4 + b**2) == pytest.approx(r_min, abs=1e-3)
    res = ph.collide(ph.monomer(q), ph.monomer(q), v, impact_parameter=b)
    assert np.isnan(res.stats["first_contact_time"])
    a_, b_ = res.fragments
    k = q * q / 0.5
    r1, u1 = b_.position - a_.position, b_.velocity - a_.velocity
    d0 = res.stats["d_init"]
    u_in = np.array([-np.sqrt(res.stats["v_init"] ** 2 - (b * v / d0) ** 2), b * v / d0, 0.0])
    r0 = np.array([d0, 0.0, 0.0])
    # the initial state lies on the orbit with asymptotic speed v and impact parameter b
    assert np.linalg.norm(np.cross(r0, u_in)) == pytest.approx(b * v, rel=1e-12)
    in_dir = asymptote(r0, u_in, k, outgoing=False)
    out_dir = asymptote(r1, u1, k, outgoing=True)
    theta = np.arccos(np.clip(in_dir @ out_dir, -1, 1))
    assert abs(theta - np.radians(theta_deg)) < 1e-3
    assert res.stats["max_overlap"] == 0.0


def _free_fall(q: float, dt_max: float) -> tuple[ph.CollisionResult, float]:
    p = ph.ContactParams(dt_max=dt_max)
    res = ph.collide(ph.monomer(q, +1), ph.monomer(q, -1), 0.0, trace_every=1, params=p)
    tr = res.trace
    free = tr[tr.t < res.stats["first_contact_time"] - 2 * dt_max]
    e = free[["E_trans", "E_rot", "E_hertz", "E_spring", "E_coulomb"]].sum(axis=1)
    return res, float(np.abs(e).max())


def test_opposite_monomers_released_from_rest_conserve_energy_before_contact() -> None:
    """v = 0 at infinity: they fall onto each other; the total energy (0) is kept to the
    midpoint method's second order until they touch (physics.md section 5)."""
    q = 1.0
    res, err = _free_fall(q, 1e-3)
    _, err_half = _free_fall(q, 5e-4)
    assert res.stats["energy_initial"] == pytest.approx(0.0, abs=1e-15)  # at rest at infinity
    assert err < 1e-6 * q * q  # |U| reaches q^2 at contact
    assert 3.0 < err / err_half < 5.0  # second order
    # free fall from rest at infinity, r'' = -mu / r^2 with mu = 2 q^2 for the relative
    # coordinate: t(r) = sqrt(2 r^3 / (9 mu)), so from d_init to contact at r = 1
    d0, mu = res.stats["d_init"], 2 * q * q
    fall = np.sqrt(2 * d0**3 / (9 * mu)) - np.sqrt(2 / (9 * mu))
    assert res.stats["first_contact_time"] == pytest.approx(fall, abs=1e-3)
