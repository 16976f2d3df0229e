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


# exact pairwise sum at any distance, and the paper's step rule and Coulomb sums in both
# modes (fast mode's step factor and impulses off), so that only the rigid phases differ
EXACT = ph.ContactParams(multipole_distance_factor=1e6, dt_normal_speed=False,
                         fast_dt_factor=1.0, fast_coulomb_every=0)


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


def _internal_kinetic_energy(frags: list[ph.Agglomerate]) -> float:
    """Kinetic energy of the fragments' internal motion, which freezing removes: the total in
    the CoM frames minus that of rigid rotation, (1/2) L . I^-1 L (physics.md section 6;
    particles of mass 1 and moment of inertia 1/10)."""
    e = 0.0
    for f in frags:
        s, v, w = f.positions, f.velocities, f.angular_velocities
        L = np.cross(s, v).sum(0) + 0.1 * w.sum(0)
        e += 0.5 * np.sum(v * v) + 0.05 * np.sum(w * w) - 0.5 * L @ np.linalg.solve(f.inertia, L)
    return e


def test_fast_mode_moves_settled_fragments_rigidly_after_t_r() -> None:
    """After t_r (two dimers bounced: quiescent, receding, unbound) fast mode freezes the
    fragments once every gap exceeds the switch gap, not only beyond freeze_gap_factor x
    switch_gap (fast_rigid_after_recede).  The outcome and t_r are those of the resolved
    departure; with exact pairwise Coulomb sums the rigid phase conserves the energy of
    rigid motion at the freeze (section 6) and the momentum."""
    exact = dict(multipole_distance_factor=1e3)  # no switch to multipoles: one potential

    def bounce(**kw: object) -> ph.CollisionResult:
        return ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(0),
                          mode="fast", **kw)  # type: ignore[arg-type]  # fmt: skip

    new = bounce(params=ph.ContactParams(**exact))
    old = bounce(params=ph.ContactParams(fast_rigid_after_recede=False, **exact))
    s, s_old = new.stats, old.stats
    assert sorted(f.size for f in new.fragments) == sorted(f.size for f in old.fragments) == [2, 2]
    assert s["recede_time"] == s_old["recede_time"]
    assert s["simulated_time"] == pytest.approx(s_old["simulated_time"], rel=1e-12)
    assert s["resolved_steps"] < 0.9 * s_old["resolved_steps"]
    assert s["n_freeze"] == s_old["n_freeze"] == 2 and s["n_unfreeze"] == 1  # never back
    # the state at the freeze: the run stopped at the step that froze it
    at = bounce(params=ph.ContactParams(**exact), max_steps=s["resolved_steps"])
    assert at.stats["capped"] == 2 and at.stats["simulated_time"] >= s["recede_time"]
    a, b = at.fragments
    centres = [f.positions + f.position for f in (a, b)]
    gap = np.linalg.norm(centres[0][:, None] - centres[1][None], axis=2).min() - 1.0
    p = ph.ContactParams()
    assert p.switch_gap < gap < p.freeze_gap_factor * p.switch_gap
    e_rigid = at.stats["energy_final"] - _internal_kinetic_energy(at.fragments)
    assert abs(s["energy_final"] - e_rigid) < 1e-10 * abs(e_rigid)
    assert np.abs(s["momentum_final"] - s["momentum_initial"]).max() < 1e-12
    # what the resolved departure from 2 to 3 d adds: a tiny exchange with the vibrations
    assert abs(s_old["energy_final"] - e_rigid) < 1e-5 * abs(e_rigid)


@pytest.mark.parametrize("other", [dict(end_rule="receding"), dict(fast_paper_thaw=True)])
def test_rigid_after_recede_needs_unbound_fragments_and_the_switch_gap(other: dict) -> None:
    """The paper's literal end rule finds t_r while a pair may still be bound, and the
    paper's thaw window is soft far beyond the switch gap: neither uses the rule."""
    runs = [ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(0),
                       mode="fast", params=ph.ContactParams(fast_rigid_after_recede=f, **other))
            for f in (False, True)]  # fmt: skip
    assert runs[0].stats["resolved_steps"] == runs[1].stats["resolved_steps"]
    for fa, fb in zip(runs[0].fragments, runs[1].fragments, strict=True):
        assert np.array_equal(fa.positions, fb.positions)
        assert np.array_equal(fa.velocities, fb.velocities)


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
