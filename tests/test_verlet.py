"""Fast mode's velocity Verlet (``fast_verlet``; README "Collision modes"): the equations of
physics.md sections 2-5 with one evaluation of the forces per step.  Checked against
conservation laws (momenta to round-off), analytic limits (the elastic Hertz impact, the
Pade restitution of the HKK law), the converged midpoint method (second order) and the
scheme's own linear step map (the ring-down of contact modes)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import (
    contact_duration,
    dimer_collision,
    elastic_contact_time,
    head_on,
    pade_restitution,
    restitution,
)

import pyhybrid as ph


def _head_on(g: float, **params: float) -> ph.CollisionResult:
    return head_on(g, "fast", fast_verlet=True, **params)


def _dimers(seed: int, **params: float) -> ph.CollisionResult:
    return dimer_collision(seed, ph.ContactParams(**params))  # type: ignore[arg-type]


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
    assert contact_duration(res) == pytest.approx(elastic_contact_time(g), rel=0.005)


@pytest.mark.parametrize("g", [0.1, 1.0, 3.0, 10.0])
def test_restitution_matches_pade_formula(g: float) -> None:
    """The dashpot's damping with Heun's predictor: the HKK restitution to 1 % at 50 steps
    per contact time (as test_contact_laws.py for the midpoint method at 50) and to 0.1 %
    at 200.  At fast mode's 25 (the step rule x 2) the errors are 0.15-1.0 % for g = 0.1-10,
    where the midpoint method stays within 0.8 % (bench/integrator_accuracy.py; README
    "Collision modes")."""
    e = restitution(_head_on(g, steps_per_contact=100.0, fast_coulomb_every=0), g)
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


def test_paper_mode_and_classic_sds_keep_the_midpoint_method_and_bad_input_raises() -> None:
    assert not ph.ContactParams(fast_verlet=True).resolved("paper").fast_verlet
    with pytest.raises(ValueError, match="fast_verlet"):
        ph.ContactParams(fast_verlet=True, classic_sds=True)
    with pytest.raises(ValueError, match="fast_verlet"):
        ph.ContactParams(fast_verlet=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dt"):
        ph.ContactParams().verlet_decay_errors(0.0, 1e-3)
    with pytest.raises(ValueError, match="overlap"):
        ph.ContactParams().verlet_decay_errors(1e-3, -1.0)


@pytest.mark.parametrize(("mode", "kw"), [("torsion", {"gamma_s": 4.0}),
                                          ("rolling", {"gamma_r": 40.0})])  # fmt: skip
def test_contact_modes_decay_as_the_step_map_says(mode: str, kw: dict) -> None:
    """The relative spin of a Coulomb-bound dimer given opposite spins (about the bond for
    torsion, across it for rolling; underdamped, damping ratio 0.26 and 0.49) rings down step
    by step as the eigenvalue mu of velocity Verlet's linear step map predicts
    (params.verlet_step_map, behind ContactParams.verlet_decay_errors): the sampled spins
    obey x_{k+1} = 2 Re(mu) x_k - |mu|^2 x_{k-1}, fitted by least squares, to 1e-5, where
    the exact exp(lambda dt) differs from mu by more than 1e-3."""
    from pyhybrid.params import verlet_step_map

    p = ph.ContactParams(d_init_factor=80.0, fast_verlet=True, fast_coulomb_every=0,
                         temperature=1e-30, **kw)  # fmt: skip
    d = ph.dimer(1.0)
    n = (d.positions[0] - d.positions[1]) / np.linalg.norm(d.positions[0] - d.positions[1])
    e = n if mode == "torsion" else np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else
                                             [1.0, 0.0, 0.0])  # fmt: skip
    e /= np.linalg.norm(e)
    a = ph.Agglomerate(d.positions, d.signs, 1.0, angular_velocities=[0.01 * e, -0.01 * e])
    x, dts = [], set()
    for k in range(1, 60):
        r = ph.collide(a, ph.monomer(1.0), 0.5, impact_parameter=30.0, params=p, mode="fast",
                       max_steps=k)  # fmt: skip
        (f,) = [f for f in r.fragments if len(f.positions) == 2]
        x.append((f.angular_velocities[0] - f.angular_velocities[1]) @ e)
        dts.add(round(r.stats["dt_min"], 12))
    (dt,) = dts  # one step throughout
    x = np.array(x[5:])  # after the start-up of the predictor's cache
    (A, B), *_ = np.linalg.lstsq(np.c_[x[1:-1], x[:-2]], x[2:], rcond=None)
    fitted = complex(A / 2, np.sqrt(-B - A * A / 4))  # mu from A = 2 Re mu, B = -|mu|^2
    m, c, kk = p._linear_modes(ph.static_overlap(1.0))[mode]
    eig = np.linalg.eigvals(verlet_step_map(m, c, kk, dt, spring=True))
    mu = eig[np.argmax(eig.imag)]
    exact = np.exp(complex(-c, np.sqrt(4 * m * kk - c * c)) / (2 * m) * dt)
    assert abs(fitted / mu - 1) < 1e-5  # 1e-7 and 1e-10 seen
    assert abs(exact / mu - 1) > 1e-3  # the step's own error: 3.8 % and 0.6 %
