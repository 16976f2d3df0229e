"""The DEM step size rule dt = min(t_c(g_max) / n_c, dt_max) (physics.md section 5) with g_max
from |v_ij| (the paper's rule) or from the normal speed (``dt_normal_speed``)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NEAR, head_on, pade_restitution, restitution

import pyhybrid as ph


@pytest.mark.parametrize("g", [0.01, 1.0])
def test_head_on_impacts_do_not_depend_on_the_rule(g: float) -> None:
    # head on, v_ij is normal: both rules see the same speed, step for step
    a, b = head_on(g), head_on(g, dt_normal_speed=True)
    assert np.array_equal(a.trace.to_numpy(), b.trace.to_numpy(), equal_nan=True)  # min_gap NaN


def spinning_dimer(omega: float, q: float = 1.0) -> ph.Agglomerate:
    """A +q/-q dimer along x rotating rigidly about z at ``omega`` [1/tau]."""
    d = ph.dimer(q)
    w = np.array([0.0, 0.0, omega])
    vel = np.cross(w, d.positions)
    return ph.Agglomerate(d.positions, d.signs, q, vel, np.tile(w, (2, 1)), d.contacts)


def test_rigid_rotation_shortens_dt_only_with_the_relative_speed() -> None:
    omega, p = 0.5, ph.ContactParams(d_init_factor=50.0)
    kw = {"impact_parameter": 40.0, "trace_every": 1, "max_steps": 3000}
    other = ph.dimer(1.0)  # passes 40 d away: its dipole field hardly torques the spinner
    rel = ph.collide(spinning_dimer(omega), other, 1.0, params=p, **kw)
    p_n = ph.ContactParams(d_init_factor=50.0, dt_normal_speed=True)
    nor = ph.collide(spinning_dimer(omega), other, 1.0, params=p_n, **kw)
    # |v_ij| of the touching pair is omega x its length (~1 d): t_c(omega) / n_c
    expected = p.contact_time(omega * (1.0 - ph.static_overlap(1.0))) / 50.0
    assert expected < 0.5 * p.dt_max
    assert np.allclose(rel.trace.dt.iloc[1:], expected, rtol=2e-2)
    # the normal speed is only the dimer's small centrifugal oscillation
    assert np.median(nor.trace.dt.iloc[1:]) == p.dt_max
    # the same physics either way: the spinner keeps its rate (rolling springs stay at rest)
    for r in (rel, nor):
        assert np.allclose(r.fragments[0].angular_velocities[:, 2], omega, rtol=1e-3)


def oblique(g: float, **params: object) -> tuple[float, float, ph.CollisionResult]:
    """Uncharged monomers at impact parameter b = 0.5 d: normal restitution, normal speed at
    the first touch (straight-line approach) and the result."""
    bimp = 0.5
    p = ph.ContactParams(**{**NEAR, **params})
    res = ph.collide(
        ph.monomer(0.0), ph.monomer(0.0), g, impact_parameter=bimp, params=p, trace_every=1
    )
    r0 = np.array([res.stats["d_init"], 0.0, 0.0])
    u0 = np.array([-np.sqrt(g**2 - (bimp * g / r0[0]) ** 2), bimp * g / r0[0], 0.0])
    # first touch on the line r0 + u0 t: |r| = 1
    t = (-(r0 @ u0) - np.sqrt((r0 @ u0) ** 2 - (u0 @ u0) * (r0 @ r0 - 1.0))) / (u0 @ u0)
    n = (r0 + u0 * t) / np.linalg.norm(r0 + u0 * t)
    g_n = -(u0 @ n)
    assert g_n == pytest.approx(g * np.sqrt(1 - bimp**2), rel=1e-6)
    a, b = res.fragments
    return float((b.velocity - a.velocity) @ n / g_n), float(g_n), res


@pytest.mark.parametrize("g", [0.1, 1.0])
def test_oblique_impact_gets_n_c_steps_at_its_normal_speed(g: float) -> None:
    e_n, g_n, res = oblique(g, dt_normal_speed=True)
    # dt in contact is set by the normal speed: t_c(g_n) / n_c at the first touching step
    tr = res.trace
    first = tr.index[tr.n_touching > 0][0]
    assert tr.dt[first] == pytest.approx(ph.ContactParams().contact_time(g_n) / 50.0, rel=2e-2)
    # both rules converge to the same restitution as n_c grows (n_c = 800: the limit)
    limit = [oblique(g, dt_normal_speed=r, steps_per_contact=800.0)[0] for r in (False, True)]
    assert limit[0] == pytest.approx(limit[1], abs=2e-5)
    # and at n_c = 50 the error stays that of head-on impacts (test_contact_laws: < 2.5e-3)
    assert abs(e_n - limit[1]) < 2.5e-3 * limit[1]
    assert abs(oblique(g)[0] - limit[0]) < 2.5e-3 * limit[0]
    # the oblique geometry itself moves e_n below the head-on (Pade) value by < 0.5 %
    assert limit[1] == pytest.approx(pade_restitution(g_n), rel=5e-3)


@pytest.mark.parametrize("gamma_t", [0.8, 500.0])
def test_stiff_sliders_get_a_stable_step(gamma_t: float) -> None:
    """A slider relaxes at k/gamma in slip and a dashpot damps at gamma/m_t (m_t = 1/7): the
    step stays at half the inverse of the fastest rate, so the explicit midpoint step is
    stable and energy only falls (Table 1 sliders leave dt_max in charge)."""
    p = ph.ContactParams(gamma_t=gamma_t, d_init_factor=3.0)
    limit = 0.5 * min(gamma_t / p.k_t, 1.0 / (7.0 * gamma_t))
    assert limit < 0.2 * p.dt_max
    r = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.111, rng=np.random.default_rng(3), params=p,
                   trace_every=20)  # fmt: skip
    assert r.stats["dt_min"] <= limit * (1 + 1e-12)
    total = r.trace[["E_trans", "E_rot", "E_hertz", "E_spring", "E_coulomb"]].sum(axis=1)
    assert np.all(np.diff(total.to_numpy()) < 1e-6)
    # Table 1: 0.5 min(gamma/k, m/gamma) = 1.7e-3 tau > dt_max, the rule is untouched
    quiet = ph.collide(ph.dimer(1.0), ph.dimer(1.0), 0.2, impact_parameter=30.0,
                       params=ph.ContactParams(d_init_factor=40.0), trace_every=1, max_steps=50)
    assert quiet.trace.dt.iloc[1:].max() == ph.ContactParams().dt_max


@pytest.mark.parametrize("factor", [0.5, 0.9, 1.05])
def test_slip_relaxation_is_stable_below_two_gamma_over_k(factor: float) -> None:
    """The basis of the bound: in slip the C-SDS spring obeys xi' = (F_c e - k xi)/gamma
    (the core's slider rate); explicit midpoint steps of it converge to the slip state for
    dt < 2 gamma / k and diverge above."""
    from pyhybrid import core

    k, gamma, f_c = 2400.0, 0.8, 0.1
    dt = factor * 2.0 * gamma / k
    xi = np.array([1e-3])
    for _ in range(400):
        _, d1 = core.slider(k, gamma, f_c, xi, [0.0])
        _, d2 = core.slider(k, gamma, f_c, xi + 0.5 * dt * d1, [0.0])
        xi = xi + dt * d2
    err = abs(xi[0] - f_c / k)
    assert (err < 1e-9) == (factor < 1.0)


def rolling_slider_bound(p: ph.ContactParams, fraction: float = 0.5) -> float:
    """The sliders' step bound with Table 1, fraction / (rolling dashpot rate gamma_r R_r^2 /
    I_eff), I_eff = 0.05 (test_stiff_sliders_get_a_stable_step): 1.67e-3 tau at 0.5."""
    return fraction / (p.gamma_r * p.rolling_radius**2 / 0.05)


def largest_step(mode: str, **params: object) -> float:
    """Largest step of a sticking monomer pair (the approach without candidate pairs runs at
    the largest step the rule allows)."""
    a, b = ph.monomer(1.0, +1), ph.monomer(1.0, -1)
    res = ph.collide(a, b, 0.3, params=ph.ContactParams(**params), mode=mode, trace_every=1)
    assert len(res.fragments) == 1  # they stick
    return float(res.trace.dt.iloc[1:].max())


def test_fast_mode_steps_up_to_fast_dt_factor_times_dt_max() -> None:
    """Fast mode's largest step is fast_dt_factor x dt_max, paper mode's dt_max (section 5;
    the other bound, t_c / n_c, in the next test)."""
    p = ph.ContactParams()
    assert p.fast_dt_factor == 2.0
    assert p.resolved("fast").dt_max == 2.0 * p.dt_max
    assert p.resolved("paper").dt_max == p.dt_max
    assert p.resolved("fast").resolved("fast") == p.resolved("fast")  # applied once
    assert largest_step("paper", fast_dt_factor=2.0) == p.dt_max
    assert largest_step("fast", fast_dt_factor=1.0) == p.dt_max
    assert largest_step("fast", fast_dt_factor=1.5) == 1.5 * p.dt_max
    # at 2 the sliders' bound scales too (2 x 1.67e-3 tau): dt_max x 2 is in charge
    assert rolling_slider_bound(p) < 2.0 * p.dt_max < 2.0 * rolling_slider_bound(p)
    assert largest_step("fast") == 2.0 * p.dt_max
    with pytest.raises(ValueError, match="fast_dt_factor"):
        ph.ContactParams(fast_dt_factor=0.5)
    with pytest.raises(ValueError, match="fast mode's n_c"):
        ph.ContactParams(steps_per_contact=1.5)  # n_c / fast_dt_factor = 0.75 < 1
    with pytest.raises(ValueError, match="mode must be"):
        p.resolved("fsat")


def test_the_sliders_bound_caps_dt_max_and_scales_with_fast_dt_factor() -> None:
    """dt x (fastest slider rate) <= slider_dt_fraction (0.5 by default, a factor 4 inside
    the midpoint step's stability limit 2, test_slip_relaxation_is_stable_below_two_gamma_
    over_k); fast mode multiplies it by fast_dt_factor like the other bounds; products of 2
    and more are rejected by the Python parameters and by the core."""
    from pyhybrid._hybcore import ffi, lib

    from pyhybrid import core

    p = ph.ContactParams(dt_max=4e-3)
    assert largest_step("paper", dt_max=4e-3) == pytest.approx(rolling_slider_bound(p), rel=1e-12)
    assert largest_step("paper", dt_max=4e-3, slider_dt_fraction=0.25) == pytest.approx(
        rolling_slider_bound(p, 0.25), rel=1e-12)  # fmt: skip
    assert largest_step("fast", dt_max=4e-3, fast_dt_factor=1.5) == pytest.approx(
        rolling_slider_bound(p, 1.5 * 0.5), rel=1e-12)  # fmt: skip
    with pytest.raises(ValueError, match="slider_dt_fraction x fast_dt_factor.* 0.8 x 2.5"):
        ph.ContactParams(slider_dt_fraction=0.8, fast_dt_factor=2.5)
    with pytest.raises(ValueError, match="slider_dt_fraction must be positive"):
        ph.ContactParams(slider_dt_fraction=0.0)
    msg = ffi.new("char[]", 256)
    for bad in (2.0, 0.0, float("nan")):
        s = core.params_struct(ph.ContactParams())
        s.slider_dt_fraction = bad
        assert lib.hyb_params_check(s, msg) == lib.HYB_ERR_INPUT
        assert "slider_dt_fraction" in ffi.string(msg).decode()


@pytest.mark.parametrize("g", [0.1, 1.0, 10.0])
def test_fast_mode_resolves_impacts_with_n_c_over_fast_dt_factor_steps(g: float) -> None:
    """Fast mode scales both bounds of the step rule (section 5): an impact takes
    t_c(g) / (n_c / fast_dt_factor), fast_dt_factor times paper mode's step, and
    its restitution stays within 1 % of the HKK law's Pade form (the analytic reference of
    test_contact_laws.py; measured 0.24-0.58 % below it, 0.07-0.25 % with n_c = 50)."""
    p = ph.ContactParams(**NEAR)
    assert p.resolved("fast").steps_per_contact == p.steps_per_contact / p.fast_dt_factor
    assert p.resolved("paper").steps_per_contact == p.steps_per_contact
    a, b = ph.monomer(0.0), ph.monomer(0.0)
    runs = {mode: ph.collide(a, b, g, impact_parameter=0.0, params=p, mode=mode)
            for mode in ("paper", "fast")}  # fmt: skip
    dt_paper, dt_fast = (runs[m].stats["dt_min"] for m in ("paper", "fast"))
    t_c = p.contact_time_coeff * g**-p.contact_time_exponent
    assert dt_paper == pytest.approx(min(t_c / 50, p.dt_max), rel=1e-12)
    assert dt_fast == pytest.approx(min(t_c / 25, 2.0 * p.dt_max), rel=1e-12)
    e = restitution(runs["fast"], g)
    assert e == pytest.approx(pade_restitution(g), rel=0.01)
