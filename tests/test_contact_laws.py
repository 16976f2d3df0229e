"""Contact laws of the core against independent results (physics.md sections 2, 3, 5)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from conftest import (
    contact_duration,
    elastic_contact_time,
    head_on,
    pade_restitution,
    restitution,
)

import pyhybrid as ph
from pyhybrid import core


@pytest.mark.parametrize("g", [1e-3, 1e-2, 1e-1, 1.0, 10.0])
def test_restitution_matches_pade_formula(g: float) -> None:
    e = restitution(head_on(g), g)
    assert e == pytest.approx(pade_restitution(g), rel=0.01)


def test_restitution_reference_values_show_the_clamp() -> None:
    # physics.md section 2: 0.897, 0.768, 0.666, 0.542 with the clamp; 0.8966, 0.7627,
    # 0.6535, 0.5127 without (the signature of a missing clamp).
    for g, clamped, unclamped in [
        (1e-3, 0.897, 0.8966),
        (1e-1, 0.768, 0.7627),
        (1.0, 0.666, 0.6535),
        (10.0, 0.542, 0.5127),
    ]:
        e = restitution(head_on(g, steps_per_contact=200), g)
        assert abs(e - clamped) < abs(e - unclamped)
        assert e == pytest.approx(clamped, abs=1.5e-3)


@pytest.mark.parametrize("g", [1e-2, 1e-1, 1.0, 10.0])
def test_contact_time_follows_the_fitted_power_law(g: float) -> None:
    tc = contact_duration(head_on(g, steps_per_contact=400, dt_max=1e-4))
    assert tc == pytest.approx(0.0179 * g**-0.192, rel=0.015)


@pytest.mark.parametrize("g", [1e-2, 1.0, 10.0])
def test_elastic_hertz_limit(g: float) -> None:
    """Without damping: e = 1 and t_c = 3.2181 (m_eff / rho_H)^(2/5) g^(-1/5)."""
    res = head_on(g, steps_per_contact=400, dt_max=1e-4, gamma_n=0.0)
    assert restitution(res, g) == pytest.approx(1.0, abs=1e-5)
    assert contact_duration(res) == pytest.approx(elastic_contact_time(g), rel=0.005)


def test_restitution_converges_in_steps_per_contact() -> None:
    errs = [
        abs(restitution(head_on(1.0, steps_per_contact=nc), 1.0) - pade_restitution(1.0))
        for nc in (25, 50, 100, 200)
    ]
    assert all(b < a for a, b in zip(errs, errs[1:], strict=False))
    assert errs[0] / errs[2] > 4.0  # at least first order, measured ~8x per factor 4


@pytest.mark.parametrize("q, expected", [(0.9, 2.19e-4), (1.0, 2.52e-4), (1.1, 2.86e-4)])
def test_static_overlap_of_a_dimer_is_in_equilibrium(q: float, expected: float) -> None:
    assert ph.static_overlap(q) == pytest.approx(expected, rel=5e-3)
    d = ph.dimer(q)
    F, T, _ = core.forces(
        ph.ContactParams(),
        core.State.make(
            d.positions, d.velocities, d.angular_velocities, d.charges, d.contacts, d.springs
        ),
    )
    assert np.abs(F).max() < 1e-9 * q**2
    assert np.abs(T).max() == 0.0


def _random_contact_state(rng: np.random.Generator, n_pairs: int) -> core.State:
    """Disjoint touching pairs with random velocities, spins and springs."""
    pos, pairs = [], []
    for k in range(n_pairs):
        centre = np.array([5.0 * k, 0.0, 0.0])
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        half = 0.5 * (1.0 - rng.uniform(1e-4, 3e-3))
        pos += [centre + half * u, centre - half * u]
        pairs.append((2 * k, 2 * k + 1))
    n = 2 * n_pairs
    return core.State.make(
        np.array(pos),
        rng.normal(size=(n, 3)),
        rng.normal(size=(n, 3)),
        rng.choice([-1.0, 1.0], n),
        np.array(pairs),
        rng.normal(scale=1e-3, size=(n_pairs, 7)),
    )


@pytest.mark.parametrize("classic", [False, True])
def test_contact_forces_obey_newton_and_total_torque_vanishes(classic: bool) -> None:
    """Linear momentum and angular momentum balance of every contact, identically
    (section 3: lever a = R - xi/2 in both v_t and the torque)."""
    st = _random_contact_state(np.random.default_rng(7), 20)
    st.charge[:] = 0.0  # contacts only
    F, T, _ = core.forces(ph.ContactParams(classic_sds=classic), st)
    loaded = 0
    for i, j in st.pairs:
        scale = np.abs(F[i]).max()
        loaded += scale > 0  # pairs pulled apart by their velocities carry no force (clamp)
        assert np.abs(F[i] + F[j]).max() <= 1e-12 * scale
        total = np.cross(st.pos[i], F[i]) + np.cross(st.pos[j], F[j]) + T[i] + T[j]
        assert np.abs(total).max() <= 1e-12 * (1 + scale * np.abs(st.pos[i]).max())
    assert loaded >= 5


def _contact_reference(params: ph.ContactParams, st: core.State) -> dict[str, Any]:
    """Forces, torques and C-SDS spring rates of disjoint listed pairs from physics.md
    sections 2-3, in Python (each slider through the core's scalar hyb_slider); zero for
    pairs that do not touch.  Also the numbers of sliding springs that stick and slip."""
    F, T = np.zeros_like(st.pos), np.zeros_like(st.pos)
    rates = np.zeros_like(st.springs)
    stick = slip = 0
    for c, (i, j) in enumerate(st.pairs):
        r_ij, v_ij = st.pos[i] - st.pos[j], st.vel[i] - st.vel[j]
        r = np.linalg.norm(r_ij)
        xi = 1.0 - r
        if not xi > 0:
            continue
        n = r_ij / r
        vn = v_ij @ n
        f_n = max(0.0, np.sqrt(0.25 * xi) * (params.k_n * xi - params.gamma_n * 0.5 * vn))
        a = 0.5 - 0.5 * xi
        v_t = v_ij - n * vn + np.cross(n, a * (st.omega[i] + st.omega[j]))
        wd = st.omega[i] - st.omega[j]
        v_r = params.rolling_radius * np.cross(wd, n)
        s = st.springs[c]
        f_t, d_t = core.slider(params.k_t, params.gamma_t, params.mu_t * f_n, s[:3], v_t)
        sticks = np.linalg.norm(params.k_t * s[:3] + params.gamma_t * v_t) <= params.mu_t * f_n
        stick, slip = stick + sticks, slip + (not sticks)
        f_r, d_r = core.slider(params.k_r, params.gamma_r, params.mu_r * f_n, s[3:6], v_r)
        f_s = params.mu_s * f_n * params.torsion_length
        tau_s, d_s = core.slider(params.k_s, params.gamma_s, f_s, s[6:], [n @ wd])
        rates[c, :3] = d_t - (s[:3] @ v_ij) / r * n  # kept in the rotating tangent plane
        rates[c, 3:6] = d_r - (s[3:6] @ v_ij) / r * n
        rates[c, 6] = d_s[0]
        # section 3, "Application"
        F[i], F[j] = f_n * n + f_t, -(f_n * n + f_t)
        common = -a * np.cross(n, f_t)
        roll = params.rolling_radius * np.cross(n, f_r)
        T[i] = common + roll + tau_s[0] * n
        T[j] = common - roll - tau_s[0] * n
    return {"F": F, "T": T, "rates": rates, "stick": stick, "slip": slip}


def test_all_pairs_contact_kernel_matches_the_single_pair_laws() -> None:
    """The contact laws run vectorised over all pairs (contact.c): forces, torques and
    spring rates match sections 2-3 evaluated pair by pair; classic SDS has the same
    reactions and no spring rates.  Stick and slip, loaded, clamped and separated pairs
    all occur."""
    rng = np.random.default_rng(11)
    st = _random_contact_state(rng, 40)
    st.charge[:] = 0.0  # contacts only
    st.springs[:] = rng.normal(scale=rng.choice([1e-5, 1e-3, 1e-1], (40, 1)), size=(40, 7))
    st.pos[1::2][:4] += 0.01 * (st.pos[1::2][:4] - st.pos[::2][:4])  # 4 pairs apart
    st.vel[40:] *= 1e-3  # slow pairs stick, fast ones slip
    st.omega[40:] *= 1e-3
    params = ph.ContactParams()
    F, T, ds = core.forces(params, st)
    ref = _contact_reference(params, st)
    for got, want in ((F, ref["F"]), (T, ref["T"]), (ds, ref["rates"])):
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    assert np.all(ds[:4] == 0.0) and np.all(F[:8] == 0.0) and np.all(T[:8] == 0.0)
    assert ref["stick"] >= 5 and ref["slip"] >= 5
    F_c, T_c, ds_c = core.forces(ph.ContactParams(classic_sds=True), st)
    assert np.array_equal(F, F_c) and np.array_equal(T, T_c) and np.all(ds_c == 0.0)


def test_coulomb_force_is_the_pairwise_inverse_square_law() -> None:
    rng = np.random.default_rng(3)
    pos = rng.uniform(-5, 5, size=(12, 3))
    q = rng.choice([-1.1, 1.1], 12)
    st = core.State.make(pos, np.zeros((12, 3)), np.zeros((12, 3)), q)
    F, _, _ = core.forces(ph.ContactParams(), st)
    d = pos[:, None, :] - pos[None, :, :]
    r = np.linalg.norm(d, axis=2) + np.eye(12)
    ref = np.sum((q[:, None] * q[None, :] / r**3)[:, :, None] * d, axis=1)
    np.testing.assert_allclose(F, ref, rtol=1e-12, atol=1e-14)
    e = core.energies(ph.ContactParams(), st)["coulomb"]
    assert e == pytest.approx(np.sum(np.triu(q[:, None] * q[None, :] / r, 1)), rel=1e-13)


def test_coulomb_force_keeps_double_precision_over_twelve_decades_of_distance() -> None:
    """The all-pairs loop's vector lanes take 1/|r| from a bit-level guess and four Newton
    steps instead of sqrt and a division (csrc/internal.h): every pair force stays within a
    few ulp of the inverse-square law at separations from 1e-3 to 1e9 d, on every row
    length (lanes and remainders), against numpy's correctly rounded sqrt."""
    rng = np.random.default_rng(5)
    n = 41
    pos = rng.normal(size=(n, 3))
    pos *= (10.0 ** rng.uniform(-3, 9, n) / np.linalg.norm(pos, axis=1))[:, None]
    q = rng.choice([-1.0, 0.7, 1.3], n)
    F, _, _ = core.forces(ph.ContactParams(), core.State.make(pos, np.zeros((n, 3)),
                                                             np.zeros((n, 3)), q))  # fmt: skip
    d = pos[:, None, :] - pos[None, :, :]
    r = np.linalg.norm(d, axis=2) + np.eye(n)
    pair = (q[:, None] * q[None, :] / r**3)[:, :, None] * d
    scale = np.sum(np.abs(pair), axis=1)  # no cancellation can hide an error below this
    assert np.all(np.abs(F - pair.sum(axis=1)) <= 4e-15 * scale)


# -- the discriminating test of section 3: constant F_n, gamma |v| > mu F_n initially ------


def _slider_energy_history(f_n: float, classic: bool, dt: float = 1e-5, t_end: float = 0.05):
    """A mass m_eff = 1/2 sliding at v0 = 1 on a sliding C-SDS (Table 1 k_t, gamma_t, mu_t)
    under constant F_n, midpoint-integrated; returns E(t) / E(0) with E = m v^2/2 + k xi^2/2."""
    k, gam, mu, m = 2.4e3, 40.0, 1.0, 0.5
    fc = mu * f_n
    v, xi = np.array([1.0, 0.0, 0.0]), np.zeros(3)
    e0, out = 0.5 * m, []
    for _ in range(int(round(t_end / dt))):
        if classic:  # springs fixed within a step, then xi += v(t+dt/2) dt and Luding's reset

            def force(vv: np.ndarray, xi: np.ndarray = xi) -> np.ndarray:
                ftr = k * xi + gam * vv
                s = np.linalg.norm(ftr)
                return -ftr if s <= fc else -fc * ftr / s

            vh = v + 0.5 * dt * force(v) / m
            v = v + dt * force(vh) / m
            xi = core.slider_reset(k, gam, fc, xi + vh * dt, vh)
        else:
            f1, d1 = core.slider(k, gam, fc, xi, v)
            f2, d2 = core.slider(k, gam, fc, xi + 0.5 * dt * d1, v + 0.5 * dt * f1 / m)
            v, xi = v + dt * f2 / m, xi + dt * d2
        out.append((0.5 * m * v @ v + 0.5 * k * xi @ xi) / e0)
    return np.array(out)


@pytest.mark.parametrize("f_n, expected", [(0.1, 2.33), (1.0, 2.27), (10.0, 1.75)])
def test_classic_sds_gains_energy_csds_does_not(f_n: float, expected: float) -> None:
    classic = _slider_energy_history(f_n, classic=True)
    # analytic: the first reset stores (gamma v0 - mu F_n)^2 / (2 k) from nothing
    analytic = 1.0 + (40.0 - f_n) ** 2 / (2 * 2.4e3) / 0.25
    assert classic.max() == pytest.approx(analytic, rel=5e-3)
    assert classic.max() == pytest.approx(expected, abs=0.01)
    csds = _slider_energy_history(f_n, classic=False)
    assert csds.max() <= 1.0
    assert np.all(np.diff(csds) <= 1e-15)  # never gains, step by step
