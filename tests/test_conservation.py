"""Conservation laws in random agglomerate-agglomerate collisions (physics.md section 5):
linear momentum to round-off, angular momentum to the midpoint method's second order, total
energy never rising beyond integration error."""

from __future__ import annotations

import numpy as np
import pytest

import pyhybrid as ph
from pyhybrid.aggregation import ballistic_agglomerate

V = 2.0  # relative speed [d/tau]: fast enough to reach the impact within the step cap
ENERGY_COLUMNS = ["E_trans", "E_rot", "E_hertz", "E_spring", "E_coulomb"]


def _random_cases(seed: int, count: int, max_size: int = 50):
    """Pairs of Coulomb-bound agglomerates with random orientations and impact parameters
    (b up to half of b_max so that most of them touch)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a = ballistic_agglomerate(int(rng.integers(2, max_size)), 1.0, rng)
        b = ballistic_agglomerate(int(rng.integers(2, max_size)), 1.0, rng)
        rot = (ph.random_rotation(rng), ph.random_rotation(rng))
        bb = 0.5 * ph.max_impact_parameter(a, b, V) * np.sqrt(rng.random())
        yield a, b, rot, bb


def _run(a, b, rot, bb, refine: int = 1, steps: int = 12000, trace_every: int = 0):
    # start almost touching (d_init = 2.05 rho) so that the capped window holds the impact;
    # halving dt_max and doubling n_c halves every step, so 2x steps cover the same time
    p = ph.ContactParams(d_init_factor=2.05, dt_max=1e-3 / refine, steps_per_contact=50 * refine)
    return ph.collide(
        a,
        b,
        V,
        rotations=rot,
        impact_parameter=bb,
        params=p,
        max_steps=steps * refine,
        trace_every=trace_every,
    )


def _angmom_error(res: ph.CollisionResult) -> float:
    s = res.stats
    L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
    return float(np.linalg.norm(L1 - L0) / np.linalg.norm(L0))


def test_momenta_in_random_collisions() -> None:
    errors, touched = [], 0
    for a, b, rot, bb in _random_cases(3, 8):
        coarse, fine = _run(a, b, rot, bb), _run(a, b, rot, bb, refine=2)
        touched += np.isfinite(coarse.stats["first_contact_time"])
        for res in (coarse, fine):
            s = res.stats
            scale = a.size * b.size / (a.size + b.size) * V  # m_red * v
            assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-10 * scale
        errors.append((_angmom_error(coarse), _angmom_error(fine)))
    err = np.array(errors)
    assert touched >= 6
    assert err[:, 0].max() <= 1e-6  # default settings
    # second order: ~4x per halving for smooth motion; contact onsets (damping ~ sqrt(xi))
    # scatter single collisions, so judge the median over the sample
    assert np.median(err[:, 0] / err[:, 1]) > 3.0


def test_total_energy_never_rises() -> None:
    """E = kinetic + rotational + Hertz + springs + Coulomb may fall (dissipation) but rise
    only by integration error, here below 1e-9 of the energy scale, at every step."""
    for a, b, rot, bb in _random_cases(4, 3, max_size=30):
        res = _run(a, b, rot, bb, steps=4000, trace_every=1)
        e = res.trace[ENERGY_COLUMNS].sum(axis=1).to_numpy()
        rise = np.max(e - np.minimum.accumulate(e))
        scale = np.abs(res.trace[ENERGY_COLUMNS].to_numpy()).max()
        assert rise <= 1e-9 * scale
        assert e[-1] < e[0]  # something was dissipated


def test_energy_balance_of_a_dimer_dimer_merger() -> None:
    """Energy dissipated = E_initial - E_final >= 0 and the final state is Coulomb-bound."""
    res = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(1))
    s = res.stats
    assert s["energy_dissipated"] == pytest.approx(s["energy_initial"] - s["energy_final"])
    assert s["energy_dissipated"] > 0
    assert [f.size for f in res.fragments] == [4]
