"""Fast mode's Coulomb splitting (``ContactParams.fast_coulomb_every``; README "Collision
modes"): the Coulomb forces act as impulses at the ends of K midpoint steps of the contact
forces (Strang splitting).  Checked against independent results: exact momentum
conservation of central pair impulses, second-order convergence of the energy of a Coulomb
free fall and of the angular momentum of collisions (physics.md section 5), energy that
never rises beyond integration error; and paper mode untouched."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import dimer_angmom_error

import pyhybrid as ph
from pyhybrid.aggregation import ballistic_agglomerate

ENERGY_COLUMNS = ["E_trans", "E_rot", "E_hertz", "E_spring", "E_coulomb"]
K = 4


def test_paper_mode_ignores_the_splitting() -> None:
    assert ph.ContactParams(fast_coulomb_every=K).resolved("paper").fast_coulomb_every == 0
    runs = [ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(2),
                       params=ph.ContactParams(fast_coulomb_every=k)) for k in (0, K)]  # fmt: skip
    a, b = (np.concatenate([f.positions for f in r.fragments]) for r in runs)
    assert np.array_equal(a, b) and runs[0].stats["steps"] == runs[1].stats["steps"]


def _free_fall(every: int, dt_max: float) -> tuple[ph.CollisionResult, float]:
    """Opposite monomers released from rest at infinity, resolved throughout (switch gap
    beyond d_init): the relative motion is pure Coulomb, integrated by the split step."""
    p = ph.ContactParams(dt_max=dt_max, fast_dt_factor=1.0, switch_gap=10.0,
                         fast_coulomb_every=every)  # fmt: skip
    res = ph.collide(ph.monomer(1.0, +1), ph.monomer(1.0, -1), 0.0, trace_every=1,
                     params=p, mode="fast")  # fmt: skip
    tr = res.trace
    free = tr[tr.t < res.stats["first_contact_time"] - 2 * every * dt_max]
    e = free[ENERGY_COLUMNS].sum(axis=1)
    return res, float(np.abs(e).max())


def test_free_fall_is_second_order_in_energy_and_times_the_contact() -> None:
    res, err = _free_fall(K, 1e-3)
    _, err_half = _free_fall(K, 5e-4)
    assert res.stats["energy_initial"] == pytest.approx(0.0, abs=1e-15)
    # |U| reaches q^2 = 1 at contact; the unsplit midpoint stays below 1e-6 at dt
    # (test_coulomb_orbits.py), the split integrates the Coulomb forces with K dt
    assert err < 1e-6 * K**2
    assert 3.0 < err / err_half < 5.0  # second order in the outer step K dt
    # t(r) = sqrt(2 r^3 / (9 mu)), mu = 2 q^2, from d_init to contact at r = 1
    d0, mu = res.stats["d_init"], 2.0
    fall = np.sqrt(2 * d0**3 / (9 * mu)) - np.sqrt(2 / (9 * mu))
    assert res.stats["first_contact_time"] == pytest.approx(fall, abs=K * 1e-3)
    # resolved from the start, and every trace row a synchronised state, one outer step apart
    free = res.trace[res.trace.t < fall]
    assert free.t.iloc[0] == 0.0 and np.diff(free.t).max() == pytest.approx(K * 1e-3)


@pytest.mark.parametrize("seed", (4, 5, 6))
def test_split_collisions_keep_momentum_and_converge_in_angular_momentum(seed: int) -> None:
    """The impulses conserve linear and angular momentum exactly, but they perturb the
    contacts' midpoint steps: while the two spinning dimers pass within a gap of 0.7 d after
    their bounce (seed 5) the error grows 10x faster than without the splitting, and ends
    at 1.6e-5 against 3.4e-6 (seeds 4 and 6: 4e-6 each, against 6e-7 and 1e-6; the same
    for K = 1, 2 and 4).  It is still second order: > 4x smaller for 4x smaller steps."""
    assert dimer_angmom_error(seed, ph.ContactParams(fast_coulomb_every=K)) < 3e-5
    err = [dimer_angmom_error(seed, ph.ContactParams(dt_max=dt, fast_dt_factor=1.0,
                                                     fast_coulomb_every=K))
           for dt in (1e-3, 2.5e-4)]  # fmt: skip
    assert err[0] < 1e-5 and err[1] < err[0] / 4, err


def _agglomerate_cases(seed: int, count: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a = ballistic_agglomerate(int(rng.integers(2, 30)), 1.0, rng)
        b = ballistic_agglomerate(int(rng.integers(2, 30)), 1.0, rng)
        rot = (ph.random_rotation(rng), ph.random_rotation(rng))
        yield a, b, rot, 0.5 * ph.max_impact_parameter(a, b, 2.0) * np.sqrt(rng.random())


def test_split_energy_never_rises_beyond_integration_error() -> None:
    """Agglomerate collisions resolved throughout (d_init = 2.05 rho, switch gap beyond it):
    the total energy of the synchronised states may fall but rise only by integration error,
    which falls as dt^2 (physics.md section 5)."""
    for a, b, rot, bb in _agglomerate_cases(4, 3):
        rises = []
        for refine in (1, 2):
            p = ph.ContactParams(d_init_factor=2.05, dt_max=1e-3 / refine, fast_dt_factor=1.0,
                                 steps_per_contact=50 * refine, switch_gap=50.0,
                                 fast_coulomb_every=K)  # fmt: skip
            res = ph.collide(a, b, 2.0, rotations=rot, impact_parameter=bb, params=p,
                             mode="fast", max_steps=4000 * refine, trace_every=1)  # fmt: skip
            e = res.trace[ENERGY_COLUMNS].sum(axis=1).to_numpy()
            scale = np.abs(res.trace[ENERGY_COLUMNS].to_numpy()).max()
            rises.append(np.max(e - np.minimum.accumulate(e)) / scale)
            assert e[-1] < e[0]  # something was dissipated
        assert rises[0] <= 1e-6, rises
        assert rises[1] <= rises[0] / 3 or rises[0] <= 1e-12, rises


@pytest.mark.parametrize("bad", (-1, 1.5, True, "4"))
def test_bad_fast_coulomb_every_is_rejected(bad: object) -> None:
    with pytest.raises(ValueError, match="fast_coulomb_every"):
        ph.ContactParams(fast_coulomb_every=bad)  # type: ignore[arg-type]
