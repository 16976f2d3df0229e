"""Fast mode's velocity Verlet (``fast_verlet``; README "Collision modes"): the equations of
physics.md sections 2-5 with one evaluation of the forces per step.  Checked against
conservation laws (momenta to round-off), analytic limits (the elastic Hertz impact, the
Pade restitution of the HKK law) and the converged midpoint method (second order)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NEAR, contact_duration, pade_restitution, restitution

import pyhybrid as ph

M_EFF, RHO_H = 0.5, 5e5 * np.sqrt(0.25)


def _head_on(g: float, **params: float) -> ph.CollisionResult:
    p = ph.ContactParams(**{**NEAR, "fast_verlet": True, **params})
    return ph.collide(ph.monomer(0.0), ph.monomer(0.0), g, impact_parameter=0.0, params=p,
                      mode="fast", trace_every=1)  # fmt: skip


def _dimers(seed: int, **params: float) -> ph.CollisionResult:
    p = ph.ContactParams(**params)
    return ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(seed),
                      mode="fast", params=p)  # fmt: skip


@pytest.mark.parametrize("every", (0, 4))
@pytest.mark.parametrize("factor", (2.0, 3.0))
@pytest.mark.parametrize("seed", (4, 5, 6))
def test_momenta_to_round_off_at_any_step(seed: int, factor: float, every: int) -> None:
    """Every kick applies the forces and torques of one configuration, whose torques cancel
    the orbital ones pair by pair: the angular momentum is conserved to round-off, also at
    the step rule x 3 and with the Coulomb impulses (the midpoint method: O(dt^2), up to a
    few 1e-5 there, test_fast_mode.py and test_coulomb_split.py)."""
    res = _dimers(seed, fast_verlet=True, fast_dt_factor=factor, fast_coulomb_every=every)
    s = res.stats
    assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
    L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
    assert np.linalg.norm(L1 - L0) < 1e-12 * np.linalg.norm(L0)
    assert res.stats["max_overlap"] > 0  # the dimers touched


@pytest.mark.parametrize("g", [0.1, 1.0, 10.0])
def test_elastic_hertz_limit(g: float) -> None:
    """Without damping: e = 1 and t_c = 3.2181 (m_eff / rho_H)^(2/5) g^(-1/5).  (Not at
    g = 0.01 as test_contact_laws.py: there the touching pair is below the quiescence
    temperature, and fast mode freezes it as one rigid body, with either integrator.)"""
    res = _head_on(g, steps_per_contact=400, dt_max=1e-4, gamma_n=0.0, fast_dt_factor=1.0,
                   fast_coulomb_every=0)  # a trace row every step
    assert restitution(res, g) == pytest.approx(1.0, abs=1e-5)
    assert contact_duration(res) == pytest.approx(
        3.2181 * (M_EFF / RHO_H) ** 0.4 * g**-0.2, rel=0.005
    )


@pytest.mark.parametrize("g", [0.1, 1.0, 3.0])
def test_restitution_matches_pade_formula(g: float) -> None:
    """The dashpot's damping with Heun's predictor: the HKK restitution to 1 % at fast
    mode's step rule of every step (25 steps per contact time, as test_contact_laws.py at
    50 for the midpoint method) and to 0.1 % at 200.  (With the Coulomb splitting the step
    is fixed for an outer step from the normal speed at its start, which can be near the
    largest compression: 2.4 % at g = 1, the midpoint method 0.45 %; README "Collision
    modes".)"""
    e = restitution(_head_on(g, fast_coulomb_every=0), g)
    assert e == pytest.approx(pade_restitution(g), rel=0.01)
    fine = _head_on(g, steps_per_contact=400, dt_max=1e-4)
    assert restitution(fine, g) == pytest.approx(pade_restitution(g), rel=1e-3)


def test_second_order_against_the_converged_midpoint_method() -> None:
    """A dimer-dimer bounce with sliding, rolling and torsion (seed 5: two dimers out) at
    fixed steps dt: the final energy's error falls by more than 10x for 4x smaller steps
    (16x for second order, 4x for first, which is what the dashpots would give with the
    half-step velocities instead of Heun's predictor).  The reference is the midpoint
    method at dt = 2.5e-5, an independent integrator of the same equations."""

    def energy(verlet: bool, dt: float) -> float:
        res = _dimers(5, fast_verlet=verlet, fast_coulomb_every=0, fast_dt_factor=1.0,
                      steps_per_contact=2.0, dt_max=dt, slider_dt_fraction=1.9)  # fmt: skip
        assert [len(f.positions) for f in res.fragments] == [2, 2]
        return float(res.stats["energy_final"])

    ref = energy(False, 2.5e-5)
    err = [abs(energy(True, dt) - ref) for dt in (1e-3, 2.5e-4)]
    assert err[1] < err[0] / 10, err


def test_paper_mode_and_classic_sds_keep_the_midpoint_method() -> None:
    assert not ph.ContactParams(fast_verlet=True).resolved("paper").fast_verlet
    with pytest.raises(ValueError, match="fast_verlet"):
        ph.ContactParams(fast_verlet=True, classic_sds=True)
    with pytest.raises(ValueError, match="fast_verlet"):
        ph.ContactParams(fast_verlet=1)  # type: ignore[arg-type]
