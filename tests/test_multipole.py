"""Multipole interaction of rigid bodies and rigid-body dynamics (physics.md sections 1, 4, 5,
6 and 10): moments, fields against closed forms and finite differences, force and torque
against the exact pairwise sum (convergence slopes), action-reaction, the torque-free top,
Kepler scattering of rigid charged bodies, freezing and unfreezing."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import asymptote

import pyhybrid as ph
from pyhybrid import multipole as mp
from pyhybrid.aggregation import ballistic_agglomerate

EPS = np.zeros((3, 3, 3))
EPS[0, 1, 2] = EPS[1, 2, 0] = EPS[2, 0, 1] = 1.0
EPS[0, 2, 1] = EPS[2, 1, 0] = EPS[1, 0, 2] = -1.0


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula."""
    K = _skew(np.asarray(axis, float) / np.linalg.norm(axis))
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _random_moments(rng: np.random.Generator, charged: bool = True) -> mp.Multipoles:
    x = rng.normal(size=(6, 3))
    q = rng.choice([-1.0, 1.0], 6)
    q[-1] = -q[:-1].sum() if not charged else q[-1]
    return mp.moments(x - x.mean(axis=0), q)


def _exact(xs, qs, xt, qt, x):
    """Exact Coulomb force on the target set and torque about its CoM (numpy reference)."""
    d = (x + xt)[:, None, :] - xs[None, :, :]
    r3 = np.linalg.norm(d, axis=2)[..., None] ** 3
    f = (qt[:, None, None] * qs[None, :, None] * d / r3).sum(1)
    return f.sum(0), np.cross(xt, f).sum(0)


# -- moments and fields -----------------------------------------------------------------------


def test_moments_of_known_configurations() -> None:
    # linear quadrupole +1, -2, +1 along z: Q = 0, p = 0, Theta = diag(-2, -2, 4)
    m = mp.moments([[0, 0, 1.0], [0, 0, 0], [0, 0, -1.0]], [1.0, -2.0, 1.0])
    assert m.Q == 0.0
    np.testing.assert_array_equal(m.p, 0.0)
    np.testing.assert_allclose(m.theta, np.diag([-2.0, -2.0, 4.0]), atol=1e-15)
    # +q at x = +a and -q at x = -a: p = 2 q a e_x, Theta = 0
    m = mp.moments([[0.7, 0, 0], [-0.7, 0, 0]], [1.1, -1.1])
    assert m.Q == 0.0
    np.testing.assert_allclose(m.p, [2 * 1.1 * 0.7, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(m.theta, 0.0, atol=1e-15)
    # a random agglomerate: same as the Agglomerate properties (section 1), traceless, symmetric
    agg = ballistic_agglomerate(11, 1.1, np.random.default_rng(3))
    m = mp.moments(agg.positions, agg.charges)
    assert m.Q == pytest.approx(agg.charge, abs=1e-14)
    np.testing.assert_allclose(m.p, agg.dipole, atol=1e-13)
    np.testing.assert_allclose(m.theta, agg.quadrupole, atol=1e-12)
    assert np.trace(m.theta) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_array_equal(m.theta, m.theta.T)


def test_moments_rotate_with_the_body() -> None:
    rng = np.random.default_rng(5)
    x, q = rng.normal(size=(7, 3)), rng.choice([-1.0, 1.0], 7)
    R = ph.random_rotation(rng)
    m, mr = mp.moments(x, q), mp.moments(x @ R.T, q)
    rot = m.rotated(R)
    assert rot.Q == mr.Q
    np.testing.assert_allclose(rot.p, mr.p, atol=1e-13)
    np.testing.assert_allclose(rot.theta, mr.theta, atol=1e-12)


def test_field_of_monopole_dipole_quadrupole_closed_forms() -> None:
    x = np.array([1.3, -2.1, 0.7])
    r = np.linalg.norm(x)
    zero3, zero33 = np.zeros(3), np.zeros((3, 3))
    E, G, H = mp.field(mp.Multipoles(1.7, zero3, zero33), x)
    np.testing.assert_allclose(E, 1.7 * x / r**3, rtol=1e-14)
    np.testing.assert_allclose(G, 1.7 * (r**2 * np.eye(3) - 3 * np.outer(x, x)) / r**5, atol=1e-15)
    p = np.array([0.4, 0.9, -0.3])
    E, G, H = mp.field(mp.Multipoles(0.0, p, zero33), x)
    np.testing.assert_allclose(E, (3 * (p @ x) * x - r**2 * p) / r**5, rtol=1e-13)
    T = np.array([[1.0, 0.3, -0.2], [0.3, -0.4, 0.5], [-0.2, 0.5, -0.6]])
    E, G, H = mp.field(mp.Multipoles(0.0, zero3, T), x)
    np.testing.assert_allclose(E, (5 * (x @ T @ x) * x - 2 * r**2 * T @ x) / (2 * r**7), rtol=1e-13)
    # the field of point charges far away is the multipole field to (s/r)^3
    rng = np.random.default_rng(0)
    xs, qs = rng.normal(size=(5, 3)), rng.choice([-1.0, 1.0], 5)
    xs -= xs.mean(axis=0)
    X = 300.0 * np.array([0.6, -0.8, 0.0])
    d = X - xs
    Ee = (qs[:, None] * d / np.linalg.norm(d, axis=1)[:, None] ** 3).sum(0)
    E, _, _ = mp.field(mp.moments(xs, qs), X)
    assert np.linalg.norm(E - Ee) / np.linalg.norm(Ee) < 30 * (2.5 / 300) ** 3


def test_field_derivatives_match_finite_differences() -> None:
    m = _random_moments(np.random.default_rng(1))
    x = np.array([4.0, -3.0, 2.5])
    E, G, H = mp.field(m, x)
    h = 1e-5
    Gn = np.stack(
        [(mp.field(m, x + h * e)[0] - mp.field(m, x - h * e)[0]) / (2 * h) for e in np.eye(3)],
        axis=1,
    )
    Hn = np.stack(
        [(mp.field(m, x + h * e)[1] - mp.field(m, x - h * e)[1]) / (2 * h) for e in np.eye(3)],
        axis=2,
    )
    np.testing.assert_allclose(G, Gn, atol=1e-9 * np.abs(G).max())
    np.testing.assert_allclose(H, Hn, atol=1e-9 * np.abs(H).max())
    # curl-free and divergence-free: G symmetric and traceless, H fully symmetric and traceless
    np.testing.assert_allclose(G, G.T, atol=1e-16)
    assert np.trace(G) == pytest.approx(0.0, abs=1e-14 * np.abs(G).max())
    for perm in ((1, 0, 2), (0, 2, 1), (2, 1, 0)):
        np.testing.assert_allclose(H, H.transpose(perm), atol=1e-16)
    np.testing.assert_allclose(np.einsum("gdd->g", H), 0.0, atol=1e-14 * np.abs(H).max())


# -- force and torque --------------------------------------------------------------------------


def test_interaction_is_the_contraction_of_the_field_and_derives_from_the_energy() -> None:
    rng = np.random.default_rng(2)
    src, tgt = _random_moments(rng), _random_moments(rng)
    x = np.array([5.0, 2.0, -3.0])
    F, J = mp.interaction(src, tgt, x)
    E, G, H = mp.field(src, x)
    # F_g = Q' E_g + p'_d dE_g/dx_d + (1/6) Theta'_de d2E_g/dx_d dx_e (section 4)
    Fc = tgt.Q * E + G @ tgt.p + np.einsum("de,gde->g", tgt.theta, H) / 6
    # J_a = (p' x E)_a + (1/3) eps_abg Theta'_bd dE_g/dx_d
    Jc = np.cross(tgt.p, E) + np.einsum("abg,bd,gd->a", EPS, tgt.theta, G) / 3
    np.testing.assert_allclose(F, Fc, rtol=1e-13)
    np.testing.assert_allclose(J, Jc, rtol=1e-13, atol=1e-16)
    # F = -dU/dx and J = -dU/d(rotation angle of the target's moments)
    h = 1e-5
    U = lambda y, t=tgt: mp.interaction_energy(src, t, y)  # noqa: E731
    Fn = -np.array([(U(x + h * e) - U(x - h * e)) / (2 * h) for e in np.eye(3)])
    Jn = -np.array([
        (U(x, tgt.rotated(_rotation(e, h))) - U(x, tgt.rotated(_rotation(e, -h)))) / (2 * h)
        for e in np.eye(3)
    ])  # fmt: skip
    np.testing.assert_allclose(F, Fn, rtol=1e-8)
    np.testing.assert_allclose(J, Jn, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_reaction_on_the_source_equals_the_swapped_formulas(seed) -> None:
    rng = np.random.default_rng(seed)
    src, tgt = _random_moments(rng, charged=seed % 2 == 0), _random_moments(rng, seed < 2)
    x = rng.normal(size=3) * 6
    F, J = mp.interaction(src, tgt, x)
    Fs, Js = mp.interaction(tgt, src, -x)
    # F_src = -F, J_src = -J - (X_t - X_s) x F (section 4), to round-off
    np.testing.assert_allclose(Fs, -F, rtol=1e-12, atol=1e-15 * np.abs(F).max())
    np.testing.assert_allclose(Js, -J - np.cross(x, F), rtol=1e-11, atol=1e-14 * np.abs(J).max())


@pytest.mark.parametrize("n_src", [5, 8, 21, 64])
def test_pairwise_interaction_matches_numpy(n_src: int) -> None:
    """The exact sum between rigid bodies; from 8 source charges on it runs in vector lanes
    with the Newton-step 1/|r| of the all-pairs loop (csrc/internal.h)."""
    rng = np.random.default_rng(4)
    xs, qs, xt, qt = (
        rng.normal(size=(n_src, 3)),
        rng.normal(size=n_src),
        rng.normal(size=(4, 3)),
        rng.normal(size=4),
    )
    x = np.array([3.0, 1.0, -2.0])
    F, J = mp.pairwise_interaction(xs, qs, xt, qt, x)
    Fe, Je = _exact(xs, qs, xt, qt, x)
    np.testing.assert_allclose(F, Fe, rtol=1e-13)
    np.testing.assert_allclose(J, Je, rtol=1e-13)


def _errors(na: int, nb: int, seed: int, ratios: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Relative force and torque errors of the multipole interaction against the exact sum
    for two ballistic agglomerates at CoM distances ratios x s, summed over 16 directions (so
    an accidentally small leading term in one direction does not dominate)."""
    rng = np.random.default_rng(seed)
    A, B = ballistic_agglomerate(na, 1.0, rng), ballistic_agglomerate(nb, 1.0, rng)
    xa, qa, xb, qb = A.positions, A.charges, B.positions, B.charges
    ma, mb = mp.moments(xa, qa), mp.moments(xb, qb)
    s = max(A.extent, B.extent)
    dirs = rng.normal(size=(16, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    ef, ej = [], []
    for r in ratios * s:
        acc = np.zeros(4)
        for d in dirs:
            F, J = mp.interaction(ma, mb, r * d)
            Fe, Je = _exact(xa, qa, xb, qb, r * d)
            acc += [
                np.linalg.norm(F - Fe),
                np.linalg.norm(Fe),
                np.linalg.norm(J - Je),
                np.linalg.norm(Je),
            ]
        ef.append(acc[0] / acc[1])
        ej.append(acc[2] / acc[3])
    return np.array(ef), np.array(ej)


@pytest.mark.parametrize(
    "na, nb, force_slope",
    [(9, 7, 3.0), (8, 7, 2.0), (9, 8, 2.0), (8, 10, 2.0)],
    ids=["charged-charged", "neutral-charged", "charged-neutral", "neutral-neutral"],
)
@pytest.mark.parametrize("seed", [0, 1])
def test_multipole_convergence_slopes(na, nb, force_slope, seed) -> None:
    # section 4: relative force error ~ (s/r)^3 if both are charged (monopole-octupole first
    # neglected), ~ (s/r)^2 if one or both are neutral; torque error ~ (s/r)^2 in every case.
    # Odd ballistic agglomerates carry +-q, even ones are neutral.  The asymptotic range
    # starts where the lowest non-zero moments dominate, r >~ 30 s.
    ratios = np.geomspace(30.0, 1000.0, 8)
    ef, ej = _errors(na, nb, seed, ratios)
    slope_f = -np.polyfit(np.log(ratios), np.log(ef), 1)[0]
    slope_j = -np.polyfit(np.log(ratios), np.log(ej), 1)[0]
    assert slope_f == pytest.approx(force_slope, abs=0.3)
    assert slope_j == pytest.approx(2.0, abs=0.3)
    assert ef[0] < 0.01 and ej[0] < 0.01  # already accurate at 30 s


def test_field_on_point_charges() -> None:
    rng = np.random.default_rng(6)
    A = ballistic_agglomerate(9, 1.0, rng)
    X = np.array([1.0, -2.0, 0.5])
    src = mp.moments(A.positions, A.charges)
    pts = X + rng.normal(size=(20, 3)) * 3 + np.array([60.0, 0, 0])
    qk = rng.choice([-1.0, 1.0], 20)
    f, Fs, Js = mp.field_on_charges(src, X, pts, qk)
    for k in range(20):
        E, _, _ = mp.field(src, pts[k] - X)
        np.testing.assert_allclose(f[k], qk[k] * E, rtol=1e-14)
    # the reaction on the rigid body: -sum F_k and -sum (x_k - X) x F_k (section 4)
    np.testing.assert_allclose(Fs, -f.sum(0), rtol=1e-13)
    np.testing.assert_allclose(Js, -np.cross(pts - X, f).sum(0), rtol=1e-12)
    # against the exact field of the particles: a charged source is exact to (s/r)^3
    d = pts[:, None, :] - (X + A.positions)[None, :, :]
    fe = qk[:, None] * (
        A.charges[None, :, None] * d / np.linalg.norm(d, axis=2)[..., None] ** 3
    ).sum(1)
    rel = np.linalg.norm(f - fe, axis=1) / np.linalg.norm(fe, axis=1)
    assert rel.max() < 10 * (A.extent / 50.0) ** 3
    # a pure monopole source is exact
    f1, _, _ = mp.field_on_charges(mp.Multipoles(-1.3, np.zeros(3), np.zeros((3, 3))), X, pts, qk)
    d1 = pts - X
    np.testing.assert_allclose(
        f1, -1.3 * qk[:, None] * d1 / np.linalg.norm(d1, axis=1)[:, None] ** 3, rtol=1e-14
    )


# -- rigid bodies -------------------------------------------------------------------------------


def test_quaternion_rotation_and_derivative() -> None:
    rng = np.random.default_rng(7)
    q = rng.normal(size=4)
    R = mp.quat_to_matrix(q)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    # 90 degrees about z
    Rz = mp.quat_to_matrix([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    np.testing.assert_allclose(Rz @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-15)
    # dq/dt = (1/2) (0, omega) (x) q gives dR/dt = [omega]x R (omega in the lab frame)
    q /= np.linalg.norm(q)
    w = np.array([0.3, -1.2, 0.7])
    dq = mp.quat_derivative(q, w)
    assert dq @ q == pytest.approx(0.0, abs=1e-15)  # keeps |q| = 1
    h = 1e-6
    dR = (mp.quat_to_matrix(q + h * dq) - mp.quat_to_matrix(q - h * dq)) / (2 * h)
    np.testing.assert_allclose(dR, _skew(w) @ R, atol=1e-9)


def test_torque_free_asymmetric_top_conserves_energy_and_angular_momentum() -> None:
    # physics.md section 10: I_b = diag(1, 2, 3.5), energy drift ~5e-11 over 20 tau at dt = 1e-3
    I_b = np.diag([1.0, 2.0, 3.5])
    L0 = np.array([1.0, 0.5, 0.3])
    e, L, q = mp.free_top(I_b, L0, 1e-3, 20_000)
    drift20 = np.abs(e - e[0]).max() / e[0]
    assert drift20 < 2e-10
    np.testing.assert_array_equal(L, np.broadcast_to(L0, L.shape))  # torque-free: L exactly
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    assert not np.allclose(q, [1, 0, 0, 0])  # it did rotate
    # the target: 1e-8 over 100 tau
    e, _, _ = mp.free_top(I_b, L0, 1e-3, 100_000)
    assert np.abs(e - e[0]).max() / e[0] < 1e-8
    # integration error, not a bias: halving dt reduces the drift at least 4x
    e2, _, _ = mp.free_top(I_b, L0, 5e-4, 40_000)
    assert np.abs(e2 - e2[0]).max() / e2[0] < drift20 / 4


def test_symmetric_top_follows_the_analytic_precession() -> None:
    # I1 = I2: R(t) = Rot(L, |L| t / I1) Rot(e3, (1/I3 - 1/I1) L3 t) from R(0) = 1
    I1, I3, T = 1.5, 2.5, 10.0
    L0 = np.array([0.4, -0.3, 0.9])
    exact = _rotation(L0, np.linalg.norm(L0) * T / I1) @ _rotation(
        [0, 0, 1.0], (1 / I3 - 1 / I1) * L0[2] * T
    )
    errs = []
    for dt in (2e-3, 1e-3):
        _, _, q = mp.free_top(np.diag([I1, I1, I3]), L0, dt, int(round(T / dt)))
        errs.append(np.abs(mp.quat_to_matrix(q) - exact).max())
    assert errs[1] < 1e-5
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.15)  # second order


def _monomer_body(X, V, q: float) -> mp.RigidBody:
    body, _ = mp.freeze([X], [V], [[0.0, 0.0, 0.0]], [q])
    return body


def test_rigid_charged_monomers_follow_the_rutherford_orbit() -> None:
    # physics.md section 10: q = 1, v = 2, b = 1 gives theta = 53.1301 deg
    q, v, b, r0 = 1.0, 2.0, 1.0, 40.0
    k = q * q / 0.5
    u0 = np.sqrt(v**2 - 2 * k / r0)
    ut = b * v / r0
    r, u = np.array([r0, 0, 0]), np.array([-np.sqrt(u0**2 - ut**2), ut, 0])
    bodies = [_monomer_body(-r / 2, -u / 2, q), _monomer_body(r / 2, u / 2, q)]
    out = mp.evolve(bodies, 1e-3, 50_000)
    r1 = out[1].position - out[0].position
    u1 = out[1].velocity - out[0].velocity
    assert np.linalg.norm(r1) > r0  # flew out again
    theta = np.degrees(np.arccos(asymptote(r, u, k, False) @ asymptote(r1, u1, k, True)))
    assert theta == pytest.approx(53.1301, abs=1e-3)
    assert theta == pytest.approx(np.degrees(2 * np.arctan(k / (v**2 * b))), abs=1e-5)
    E = lambda rr, uu: 0.25 * uu @ uu + q * q / np.linalg.norm(rr)  # noqa: E731
    assert E(r1, u1) == pytest.approx(E(r, u), rel=1e-9)
    np.testing.assert_allclose(out[0].velocity + out[1].velocity, 0.0, atol=1e-15)


def test_two_rigid_agglomerates_conserve_energy_momentum_and_angular_momentum() -> None:
    rng = np.random.default_rng(11)
    A, B = ballistic_agglomerate(7, 1.0, rng), ballistic_agglomerate(6, 1.0, rng)
    sign = 1.0 if A.charge > 0 else -1.0
    ba, _ = mp.freeze(
        A.positions + [-6.0, 0, 0],
        A.velocities + [0.05, 0.01, 0],
        A.positions * 0,
        sign * A.charges,
    )
    bb, _ = mp.freeze(
        B.positions + [6.0, 1.0, 0], B.velocities + [-0.05, 0, 0.02], B.positions * 0, B.charges
    )
    ba.angular_momentum = np.array([0.3, -0.2, 0.5])
    bb.angular_momentum = np.array([-0.4, 0.1, 0.2])

    def totals(bs):
        x = bs[1].position - bs[0].position
        e = sum(b.kinetic_energy for b in bs) + mp.interaction_energy(
            bs[0].moments, bs[1].moments, x
        )
        P = sum(b.mass * b.velocity for b in bs)
        L = sum(np.cross(b.position, b.mass * b.velocity) + b.angular_momentum for b in bs)
        return e, P, L

    e0, P0, L0 = totals([ba, bb])
    errs = []
    for dt in (2e-3, 1e-3):
        out = mp.evolve([ba, bb], dt, int(round(20.0 / dt)))
        e1, P1, L1 = totals(out)
        np.testing.assert_allclose(P1, P0, atol=1e-14)
        errs.append((abs(e1 - e0), np.linalg.norm(L1 - L0)))
        # the interaction did something: spins and momenta changed
        assert np.linalg.norm(out[0].angular_momentum - ba.angular_momentum) > 1e-4
    (de2, dl2), (de1, dl1) = errs
    assert de1 < 1e-9 and dl1 < 1e-9
    assert de2 / de1 > 3.0 and dl2 / dl1 > 3.0


def test_freeze_then_unfreeze_reproduces_a_rigidly_rotating_agglomerate() -> None:
    rng = np.random.default_rng(8)
    A = ballistic_agglomerate(12, 1.0, rng)
    X0, V0, w0 = np.array([3.0, -1.0, 2.0]), np.array([0.2, 0.1, -0.3]), np.array([0.5, -0.7, 1.1])
    s = A.positions
    pos, vel, om = X0 + s, V0 + np.cross(w0, s), np.tile(w0, (12, 1))
    body, offsets = mp.freeze(pos, vel, om, A.charges)
    assert body.mass == 12.0
    np.testing.assert_allclose(body.position, X0, atol=1e-14)
    np.testing.assert_allclose(body.velocity, V0, atol=1e-15)
    np.testing.assert_array_equal(body.quaternion, [1.0, 0, 0, 0])
    np.testing.assert_allclose(offsets, s, atol=1e-14)
    # body-frame inertia including each sphere's own 0.1 (section 1), L = I omega
    np.testing.assert_allclose(body.inertia_body, A.inertia, atol=1e-12)
    np.testing.assert_allclose(body.inertia_body @ body.inertia_body_inv, np.eye(3), atol=1e-13)
    np.testing.assert_allclose(body.angular_momentum, A.inertia @ w0, atol=1e-12)
    np.testing.assert_allclose(body.omega, w0, atol=1e-13)
    m = body.moments_body
    assert m.Q == pytest.approx(A.charge, abs=1e-14)
    np.testing.assert_allclose(m.p, A.dipole, atol=1e-13)
    np.testing.assert_allclose(m.theta, A.quadrupole, atol=1e-12)
    # unfreezing gives the particle state back (section 6)
    x2, v2, w2 = mp.unfreeze(body, offsets)
    np.testing.assert_allclose(x2, pos, atol=1e-14)
    np.testing.assert_allclose(v2, vel, atol=1e-13)
    np.testing.assert_allclose(w2, om, atol=1e-13)
    # kinetic energy and angular momentum of the particles equal those of the body
    ke = 0.5 * np.sum(vel**2) + 0.5 * 0.1 * np.sum(om**2)
    assert body.kinetic_energy == pytest.approx(ke, rel=1e-13)
    # after free motion: rigid displacement, same energy and angular momentum
    (moved,) = mp.evolve([body], 1e-3, 3000, interact=False)
    x3, v3, w3 = mp.unfreeze(moved, offsets)
    R = moved.rotation
    np.testing.assert_allclose(x3 - moved.position, s @ R.T, atol=1e-13)
    np.testing.assert_allclose(moved.position, X0 + 3.0 * V0, atol=1e-12)
    ke3 = 0.5 * np.sum(v3**2) + 0.5 * 0.1 * np.sum(w3**2)
    assert ke3 == pytest.approx(ke, rel=1e-8)
    L3 = np.cross(x3 - moved.position, v3 - moved.velocity).sum(0) + 0.1 * w3.sum(0)
    np.testing.assert_allclose(L3, body.angular_momentum, atol=1e-12)
    # lab-frame moments follow the rotation
    np.testing.assert_allclose(moved.moments.p, R @ A.dipole, atol=1e-12)


def test_freeze_angular_momentum_of_a_soft_state() -> None:
    # L = sum [s_k x (v_k - V) + (2/5) m R^2 w_k] for arbitrary (non-rigid) velocities
    rng = np.random.default_rng(9)
    x, v, w = rng.normal(size=(5, 3)), rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    body, s = mp.freeze(x, v, w)
    V = v.mean(axis=0)
    np.testing.assert_allclose(body.velocity, V, atol=1e-15)
    np.testing.assert_allclose(
        body.angular_momentum, np.cross(s, v - V).sum(0) + 0.1 * w.sum(0), atol=1e-14
    )
    assert body.moments_body.Q == 0.0  # no charges given


def test_invalid_inputs_raise() -> None:
    with pytest.raises(ph.InputError):
        mp.moments([[0.0, 0, np.nan]], [1.0])
    with pytest.raises(ph.InputError):
        mp.free_top(np.zeros((3, 3)), [1.0, 0, 0], 1e-3, 10)
    with pytest.raises(ph.InputError):
        mp.free_top(np.eye(3), [1.0, 0, 0], 0.0, 10)
    with pytest.raises(ph.InputError):
        mp.freeze([[np.inf, 0, 0]], [[0.0, 0, 0]], [[0.0, 0, 0]])
    with pytest.raises(ValueError):
        mp.freeze(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3)))
    body = _monomer_body([0.0, 0, 0], [0.0, 0, 0], 1.0)
    body.mass = 0.0
    with pytest.raises(ph.InputError):
        mp.evolve([body], 1e-3, 1)
