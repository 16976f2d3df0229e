"""The fast collision mode: rigid-body phases far apart, the resolved DEM close in
(architecture.md "Collision phases"; physics.md sections 4-7)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import asymptote, dimer_angmom_error

import pyhybrid as ph


def test_rutherford_orbit_integrated_entirely_in_a_rigid_phase() -> None:
    q, v, b, theta_deg = 1.1, 1.5, 2.0, 56.5408  # r_min = 3.346: gap > switch gap throughout
    res = ph.collide(ph.monomer(q), ph.monomer(q), v, impact_parameter=b, mode="fast")
    s = res.stats
    assert s["resolved_steps"] == 0 and s["n_freeze"] == 1 and s["rigid_steps"] > 0
    a_, b_ = res.fragments
    d0 = s["d_init"]
    u_in = np.array([-np.sqrt(s["v_init"] ** 2 - (b * v / d0) ** 2), b * v / d0, 0.0])
    k = q * q / 0.5
    in_dir = asymptote(np.array([d0, 0.0, 0.0]), u_in, k, outgoing=False)
    out_dir = asymptote(b_.position - a_.position, b_.velocity - a_.velocity, k, outgoing=True)
    theta = np.arccos(np.clip(in_dir @ out_dir, -1, 1))
    assert abs(theta - np.radians(theta_deg)) < 1e-6  # adaptive, error-controlled
    e0, e1 = s["energy_initial"], s["energy_final"]
    assert e1 == pytest.approx(e0, rel=1e-8)


# exact pairwise sum at any distance, and the paper's step rule in both modes, so that only
# the rigid phases differ
EXACT = ph.ContactParams(multipole_distance_factor=1e6, dt_normal_speed=False)


@pytest.mark.parametrize("seed", range(6))
def test_fast_mode_with_the_exact_sum_reproduces_paper_mode(seed: int) -> None:
    """Quiescent dimers are rigid during the approach, so the rigid phase (error-controlled)
    and the resolved DEM follow the same orbit: same outcome, collision by collision."""
    runs = {
        mode: ph.collide(
            ph.dimer(1.0),
            ph.dimer(1.0),
            1.111,
            rng=np.random.default_rng(seed),
            mode=mode,
            params=EXACT,
        )
        for mode in ("paper", "fast")
    }
    paper, fast = runs["paper"].stats, runs["fast"].stats
    sizes = {m: sorted(f.size for f in r.fragments) for m, r in runs.items()}
    assert sizes["fast"] == sizes["paper"]
    assert fast["energy_dissipated"] == pytest.approx(paper["energy_dissipated"], abs=1e-3)
    assert fast["resolved_steps"] < paper["steps"]
    if np.isfinite(paper["first_contact_time"]):
        assert fast["first_contact_time"] == pytest.approx(paper["first_contact_time"], abs=2e-3)


def test_multipoles_beyond_three_extents_perturb_grazing_dimer_collisions() -> None:
    """Why the default fast mode differs in detail: at 3 rho_max the dipole-dipole force of
    two dimers is off by ~(s/r)^2 ~ 10 % (physics.md section 4), which shifts a grazing
    encounter (seed 5: b = 0.9 b_max); the exact sum removes the difference."""

    def run(mode: str, params: ph.ContactParams | None = None) -> dict:
        return ph.collide(
            ph.dimer(1.0),
            ph.dimer(1.0),
            1.111,
            rng=np.random.default_rng(5),
            mode=mode,
            params=params,
        ).stats

    paper, fast, exact = run("paper"), run("fast"), run("fast", EXACT)
    gap = abs(fast["first_contact_time"] - paper["first_contact_time"])
    assert gap > 10 * abs(exact["first_contact_time"] - paper["first_contact_time"])


def test_fast_mode_conserves_linear_momentum_and_angular_momentum() -> None:
    """With the paper's step rule (dt limited by |v_ij|, which includes rotation; n_c and
    dt_max: fast_dt_factor 1).  Fast mode's default rule, twice the step, has its own
    bounds (test_fast_mode_default_step_rule_converges_in_angular_momentum and
    test_coulomb_split.py)."""
    rng = np.random.default_rng(4)
    for _ in range(4):
        p = ph.ContactParams(dt_normal_speed=False, fast_dt_factor=1.0)
        res = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=rng, mode="fast", params=p)
        s = res.stats
        assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
        L0, L1 = s["angular_momentum_initial"], s["angular_momentum_final"]
        assert np.linalg.norm(L1 - L0) <= 1e-6 * np.linalg.norm(L0)


def test_fast_mode_default_step_rule_converges_in_angular_momentum() -> None:
    """With fast mode's default step rule (the normal speed, physics.md section 5, and both
    step bounds x fast_dt_factor) spinning pairs take larger steps, so the midpoint
    method's O(dt^2) angular momentum error is larger (up to a few 1e-6 relative for these
    dimers); it must still fall with the step, by more than 4x for 4x smaller steps (16x
    for a second-order error; fast_dt_factor 1, so that dt_max is the largest step).  The
    Coulomb forces inside every step (fast_coulomb_every 0), so that only the step rule is
    tested; the splitting has its own bounds (test_coulomb_split.py)."""

    for seed in (4, 5, 6):
        assert dimer_angmom_error(seed, ph.ContactParams(fast_coulomb_every=0)) < 1e-5
        err = [dimer_angmom_error(seed, ph.ContactParams(dt_max=dt_max, fast_dt_factor=1.0,
                                            fast_coulomb_every=0))
               for dt_max in (1e-3, 2.5e-4)]  # fmt: skip
        assert err[0] < 1e-5 and err[1] < err[0] / 4, (seed, err)


def test_fast_mode_reports_its_phases() -> None:
    res = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(1), mode="fast")
    s = res.stats
    assert s["n_freeze"] >= 1 and s["n_unfreeze"] >= 1
    assert 0 < s["rigid_time"] < s["simulated_time"]
    assert s["wall_time_rigid"] >= 0 and s["wall_time_resolved"] > 0
    assert s["mode"] == "fast"


def test_paper_thaw_window_hands_over_at_the_freezing_distance() -> None:
    """With fast_paper_thaw the agglomerates are soft inside 3 x the larger extent,
    as with the paper's freezing, so for extended agglomerates the rigid approach ends
    earlier than with the switch gap alone."""
    gap = 1.0 - ph.static_overlap(1.0)
    chain = ph.Agglomerate([[k * gap, 0.0, 0.0] for k in range(8)], [(-1.0) ** k for k in range(8)])
    kw = dict(impact_parameter=0.0, mode="fast")
    base = ph.collide(chain, chain, 1.0, params=ph.ContactParams(fast_paper_thaw=False), **kw)
    base = base.stats
    window = ph.collide(chain, chain, 1.0, params=ph.ContactParams(fast_paper_thaw=True), **kw)
    s = window.stats
    assert base["n_freeze"] >= 1 and s["n_freeze"] >= 1 and s["n_unfreeze"] >= 1
    # tip to tip at v = 1: the rigid approach ends at a CoM distance of 3 rho = 12 instead
    # of at a 2 d tip gap (CoM distance 10.1), about 2 tau earlier
    assert s["resolved_steps"] > base["resolved_steps"]
    assert 1.0 < base["rigid_time"] - s["rigid_time"] < 3.0
    assert s["first_contact_time"] == pytest.approx(base["first_contact_time"], abs=0.01)
    assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
