"""The selectable readings of the paper's model (physics.md section 8; issue "every reading
selectable"): each changes what it should and nothing else, checked against closed forms
and numerical quadrature."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, stats

import pyhybrid as ph
from pyhybrid.aggregation import ballistic_agglomerate
from pyhybrid.config import ConfigError, parse_config
from pyhybrid.kinetics import (
    GasParams,
    aerodynamic_radius,
    coulomb_cross_section,
    draw_collision_speed,
    maxwell_collision_flux,
    stopping_time,
)
from pyhybrid.kmc import PhysicalKernel, Props
from pyhybrid.validation import pair_speed

# --------------------------------------------------------------------------------------------
# aerodynamic radius (paper Eq. 10)
# --------------------------------------------------------------------------------------------


def test_aerodynamic_radius_readings_on_hand_built_agglomerates() -> None:
    mono = np.zeros((1, 3))
    dim = np.array([[0.0, 0.0, -0.5], [0.0, 0.0, 0.5]])
    line3 = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]) + 7.0  # any origin
    # <|x|^2> = 0, 1/4, 2/3
    for pos, x2 in ((mono, 0.0), (dim, 0.25), (line3, 2.0 / 3.0)):
        assert aerodynamic_radius(pos) == pytest.approx(math.sqrt(x2 + 0.15), rel=1e-14)
        assert aerodynamic_radius(pos, "points") == pytest.approx(max(math.sqrt(x2), 0.5))
        assert aerodynamic_radius(pos, "points_r2") == pytest.approx(math.sqrt(x2 + 0.25))
    with pytest.raises(ValueError, match="aerodynamic radius"):
        aerodynamic_radius(dim, "surface")
    with pytest.raises(ValueError, match="shape"):
        aerodynamic_radius(np.zeros((2, 2)))


def test_spheres_reading_is_the_agglomerate_gyration_radius() -> None:
    agg = ballistic_agglomerate(17, 1.0, np.random.default_rng(3))
    assert aerodynamic_radius(agg.positions) == pytest.approx(agg.gyration_radius, rel=1e-13)


def test_aerodynamic_radius_changes_only_the_stokes_numbers() -> None:
    aggs = [ph.monomer(1.0), ph.dimer(1.0), ballistic_agglomerate(
        9, 1.0, np.random.default_rng(1))]  # fmt: skip
    base = Props.of(aggs, GasParams())
    for reading in ("points", "points_r2"):
        p = Props.of(aggs, GasParams(aerodynamic_radius=reading))
        np.testing.assert_array_equal(p.size, base.size)
        np.testing.assert_array_equal(p.extent, base.extent)
        np.testing.assert_array_equal(p.charge, base.charge)
        r = np.array([aerodynamic_radius(a.positions, reading) for a in aggs])
        # St proportional to 1 / r_a^2 at fixed mass
        np.testing.assert_allclose(p.st / base.st, (base.rg / r) ** 2, rtol=1e-13)
    # the dimer speeds of physics.md section 1: 1.111 with the spheres' own r_g, 1.405 without
    assert pair_speed(ph.dimer(1.0), ph.dimer(1.0)) == pytest.approx(1.111, abs=5e-4)
    gas = GasParams(aerodynamic_radius="points")
    assert pair_speed(ph.dimer(1.0), ph.dimer(1.0), gas) == pytest.approx(1.405, abs=5e-4)


# --------------------------------------------------------------------------------------------
# Epstein prefactor
# --------------------------------------------------------------------------------------------


def test_epstein_prefactor_scales_stopping_time_and_speed_only() -> None:
    g1 = GasParams(epstein_prefactor=1.0)
    assert stopping_time(2.0, 0.6, g1) / stopping_time(2.0, 0.6) == pytest.approx(4.0 / 3.0)
    # intermediate regime: dv^2 proportional to St
    v0 = pair_speed(ph.dimer(1.0), ph.monomer(1.0))
    v1 = pair_speed(ph.dimer(1.0), ph.monomer(1.0), g1)
    assert v1 / v0 == pytest.approx(math.sqrt(4.0 / 3.0), rel=1e-12)
    assert dataclasses.replace(g1, epstein_prefactor=0.75) == GasParams()


# --------------------------------------------------------------------------------------------
# collision-weighted Maxwellian speeds
# --------------------------------------------------------------------------------------------

CASES = [  # dv, rho1, rho2, Q1, Q2, m_red
    (1.1, 1.0, 1.0, 0.0, 0.0, 1.0),  # neutral dimers
    (1.3, 0.5, 1.0, 1.0, 1.0, 2.0 / 3.0),  # barrier
    (1.3, 0.5, 1.0, -1.0, 1.0, 2.0 / 3.0),  # well
    (0.4, 0.5, 0.5, 1.0, 1.0, 0.5),  # high barrier, u_c = 18.75
]


def _weight(v: float, dv: float, *args: float) -> float:
    """v sigma(v) f(v), f the Maxwellian with <v^2> = dv^2 (unnormalised; -> 0 at v = 0)."""
    if v == 0.0:
        return 0.0
    s1 = dv / math.sqrt(3.0)
    f = v**2 * math.exp(-(v**2) / (2.0 * s1**2))
    return v * float(coulomb_cross_section(*args, v)) * f


def _norm(dv: float) -> float:
    s1 = dv / math.sqrt(3.0)
    return math.sqrt(2.0 / math.pi) / s1**3


@pytest.mark.parametrize("case", CASES)
def test_maxwell_flux_matches_quadrature(case) -> None:
    dv, r1, r2, q1, q2, mu = case
    args = (r1, r2, q1, q2, mu)
    quad, _ = integrate.quad(_weight, 0.0, 20.0 * dv, args=(dv, *args), limit=200)
    assert maxwell_collision_flux(dv, *args) == pytest.approx(_norm(dv) * quad, rel=1e-8)


def test_maxwell_flux_of_neutral_pairs_is_mean_speed_times_geometric() -> None:
    flux = maxwell_collision_flux(1.0, 1.0, 1.0, 0.0, 0.0, 1.0)
    assert flux == pytest.approx(math.sqrt(8.0 / (3.0 * math.pi)) * 4.0 * math.pi)
    assert maxwell_collision_flux(0.0, 1.0, 1.0, 1.0, -1.0, 1.0) == math.inf
    assert maxwell_collision_flux(0.0, 1.0, 1.0, 1.0, 1.0, 1.0) == 0.0


@pytest.mark.parametrize("case", CASES)
def test_drawn_speeds_follow_the_collision_weighted_maxwellian(case) -> None:
    dv, r1, r2, q1, q2, mu = case
    args = (r1, r2, q1, q2, mu)
    rng = np.random.default_rng(11)
    draws = np.array([draw_collision_speed(dv, *args, rng) for _ in range(4000)])
    grid = np.linspace(0.0, 8.0 * dv, 801)
    dens = np.array([_weight(v, dv, *args) for v in grid])
    cdf = integrate.cumulative_trapezoid(dens, grid, initial=0.0)
    cdf /= cdf[-1]
    p = stats.kstest(draws, lambda x: np.interp(x, grid, cdf)).pvalue
    assert p > 1e-3


def test_neutral_draws_have_the_analytic_mean() -> None:
    """Density proportional to v^3 exp(-3 v^2 / (2 dv^2)): <v> = sqrt(2/3) Gamma(5/2) dv."""
    rng = np.random.default_rng(5)
    draws = np.array([draw_collision_speed(1.0, 1.0, 1.0, 0.0, 0.0, 1.0, rng)
                      for _ in range(20000)])  # fmt: skip
    expected = math.sqrt(2.0 / 3.0) * math.gamma(2.5)  # 1.0854
    assert draws.mean() == pytest.approx(expected, abs=4 * draws.std() / math.sqrt(draws.size))


def test_maxwell_kernel_changes_rates_and_draws_only() -> None:
    aggs = [ph.dimer(1.0), ph.dimer(1.0), ph.monomer(1.0), ph.monomer(1.0, sign=-1)]
    props = Props.of(aggs, GasParams())
    rms, mx = PhysicalKernel(), PhysicalKernel(collision_speed="maxwell")
    np.testing.assert_array_equal(mx.speed(props, props), rms.speed(props, props))
    r_rms, r_mx = rms.rates(props, props, 1e9), mx.rates(props, props, 1e9)
    # neutral partners: the mean speed instead of the rms speed
    np.testing.assert_allclose(r_mx[0, 1] / r_rms[0, 1], math.sqrt(8.0 / (3.0 * math.pi)))
    # charged partners: the closed form
    sub = props.take([2])
    v = float(rms.speed(sub, props.take([3]))[0, 0])
    assert r_mx[2, 3] == pytest.approx(
        float(maxwell_collision_flux(v, 0.5, 0.5, 1.0, -1.0, 0.5)) / 1e9, rel=1e-12)
    rng = np.random.default_rng(1)
    assert rms.draw_speed(sub, sub, rng) == v  # the rms reading draws nothing
    assert rng.random() == np.random.default_rng(1).random()
    assert mx.draw_speed(sub, sub, rng) != v


def test_collision_speed_config_key() -> None:
    assert parse_config({"collision_speed": "maxwell"}).collision_speed == "maxwell"
    assert parse_config({}).collision_speed == "rms"
    with pytest.raises(ConfigError, match="kmc.collision_speed"):
        parse_config({"collision_speed": "fast"})
    with pytest.raises(ConfigError, match="kmc.gas.aerodynamic_radius"):
        parse_config({"gas": {"aerodynamic_radius": "surface"}})
    with pytest.raises(ConfigError, match="kmc.gas.aerodynamic_radius"):
        parse_config({"gas": {"aerodynamic_radius": 1.0}})
    assert parse_config({"gas": {"epstein_prefactor": 1.0}}).gas.epstein_prefactor == 1.0


# --------------------------------------------------------------------------------------------
# damping ratios of the contact modes (rolling radius and friction readings)
# --------------------------------------------------------------------------------------------


def test_damping_ratios_of_table_1() -> None:
    z = ph.ContactParams().damping_ratios(ph.static_overlap(1.0))
    assert z["sliding"] == pytest.approx(40.0 / (2.0 * math.sqrt(2400.0 / 7.0)))  # 1.08
    assert z["rolling"] == pytest.approx(1.978, abs=1e-3)
    assert z["torsion"] == pytest.approx(0.968, abs=1e-3)
    half = ph.ContactParams(rolling_radius=0.125).damping_ratios(ph.static_overlap(1.0))
    assert half["rolling"] == pytest.approx(z["rolling"] / 2.0)
    assert {k: v for k, v in half.items() if k != "rolling"} == {
        k: v for k, v in z.items() if k != "rolling"}  # fmt: skip
    with pytest.raises(ValueError, match="overlap"):
        ph.ContactParams().damping_ratios(0.0)


@pytest.mark.parametrize("mode", ["sliding", "rolling", "torsion", "normal"])
def test_decay_rates_are_the_late_ring_down_of_each_mode(mode: str) -> None:
    """ContactParams.decay_rates against m x'' + c x' + k x = 0 integrated by scipy from
    rest at x = 1: late in the ring-down the energy (m v^2 + k x^2) / 2 falls at twice the
    rate, over one whole period when the mode is underdamped (exactly), after the fast root
    has died out when it is overdamped."""
    params = ph.ContactParams()
    rate = params.decay_rates(ph.static_overlap(1.0))[mode]
    m, c, k = params._linear_modes(ph.static_overlap(1.0))[mode]
    omega2 = k / m - (c / (2.0 * m)) ** 2
    span = 2.0 * math.pi / math.sqrt(omega2) if omega2 > 0 else 2.0 / rate
    t1 = 10.0 / rate
    sol = integrate.solve_ivp(lambda t, u: [u[1], -(c * u[1] + k * u[0]) / m],
                              (0.0, t1 + span), [1.0, 0.0], method="DOP853", rtol=1e-12,
                              atol=1e-30, dense_output=True)  # atol far below x (> 1e-16)

    def energy(t: float) -> float:
        x, v = sol.sol(t)
        return 0.5 * (m * v * v + k * x * x)

    measured = -math.log(energy(t1 + span) / energy(t1)) / span / 2.0
    assert measured == pytest.approx(rate, rel=0.01)


def _midpoint_decay_rate(m: float, c: float, k: float, lam: complex, dt: float) -> float:
    """Decay rate [1/tau] of m x'' + c x' + k x = 0 stepped with the explicit midpoint
    method (physics.md section 5), started on the mode of root ``lam``."""
    u = np.array([1.0, lam], complex)  # (x, v): the eigenvector of the root

    def rhs(u: np.ndarray) -> np.ndarray:
        return np.array([u[1], -(c * u[1] + k * u[0]) / m])

    steps = 20
    for _ in range(steps):
        u = u + dt * rhs(u + 0.5 * dt * rhs(u))
    return -math.log(abs(u[0])) / (steps * dt)


@pytest.mark.parametrize("dt", [1e-3, 2e-3, 3e-3])
def test_midpoint_decay_errors_are_those_of_the_stepped_modes(dt: float) -> None:
    """ContactParams.midpoint_decay_errors against the midpoint method stepped in numpy on
    each root of each linearised mode; second order in dt."""
    p, xi = ph.ContactParams(), ph.static_overlap(1.0)
    errors = p.midpoint_decay_errors(dt, xi)
    for mode, (m, c, k) in p._linear_modes(xi).items():
        disc = complex(c * c - 4 * m * k) ** 0.5
        stepped = [_midpoint_decay_rate(m, c, k, lam, dt) / -lam.real - 1
                   for lam in ((-c + disc) / (2 * m), (-c - disc) / (2 * m))]  # fmt: skip
        assert errors[mode] == pytest.approx(max(stepped, key=abs), rel=1e-9, abs=1e-12)
    half = p.midpoint_decay_errors(dt / 2, xi)
    for mode in ("sliding", "rolling", "torsion"):  # damped near or beyond critical:
        assert 2.5 < errors[mode] / half[mode] < 5.5  # second order, 4x for half the step
    # the weakly damped normal mode: the step's anti-damping (omega dt)^4 / 8 competes
    # with second-order terms, so only the limit is checked
    assert abs(p.midpoint_decay_errors(dt / 10, xi)["normal"]) < 0.1 * abs(errors["normal"])
    assert p.midpoint_decay_errors(2e-3, xi)["rolling"] == pytest.approx(-0.078, abs=1e-3)
    with pytest.raises(ValueError, match="dt"):
        p.midpoint_decay_errors(0.0, xi)


def _relative_spin(params: ph.ContactParams, mode: str, steps: int) -> np.ndarray:
    """Relative angular velocity (w_0 - w_1).e of a Coulomb-bound dimer whose spheres were
    given opposite spins about e (torsion: the bond axis; rolling: perpendicular to it),
    every 2 DEM steps of a collision with a far-away monomer."""
    d = ph.dimer(1.0)
    n = d.positions[0] - d.positions[1]
    n /= np.linalg.norm(n)
    e = n if mode == "torsion" else np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else
                                             [0.0, 1.0, 0.0])  # fmt: skip
    e /= np.linalg.norm(e)
    spins = np.array([0.01 * e, -0.01 * e])
    a = ph.Agglomerate(d.positions, d.signs, 1.0, angular_velocities=spins)
    out = []
    for k in range(2, steps, 2):
        r = ph.collide(a, ph.monomer(1.0), 0.5, impact_parameter=30.0, params=params,
                       max_steps=k)  # fmt: skip
        (f,) = [f for f in r.fragments if f.size == 2]
        out.append((f.angular_velocities[0] - f.angular_velocities[1]) @ e)
    return np.array(out)


@pytest.mark.parametrize(("mode", "kw"), [
    ("rolling", {"gamma_r": 40.0}),
    ("rolling", {"gamma_r": 80.0, "rolling_radius": 0.125}),
    ("torsion", {"gamma_s": 4.0}),
])  # fmt: skip
def test_underdamped_modes_decay_as_their_damping_ratio_says(mode: str, kw: dict) -> None:
    """The ratio of successive extrema of a damped oscillator is exp(-pi z / sqrt(1 - z^2))."""
    params = ph.ContactParams(d_init_factor=80.0, freezing=False, **kw)
    z = params.damping_ratios(ph.static_overlap(1.0))[mode]
    assert 0.1 < z < 0.6
    x = _relative_spin(params, mode, 400)
    k = np.flatnonzero(np.diff(np.sign(np.diff(x))) != 0) + 1  # extrema
    peaks = np.abs(x[k])[:3]
    assert len(peaks) >= 2
    expected = math.exp(-math.pi * z / math.sqrt(1.0 - z * z))
    np.testing.assert_allclose(peaks[1:] / peaks[:-1], expected, rtol=0.04)


# --------------------------------------------------------------------------------------------
# radii of the cross-section
# --------------------------------------------------------------------------------------------


def test_cross_section_to_the_centres() -> None:
    from pyhybrid.kinetics import cross_section_radius
    from pyhybrid.kmc import DemBackend

    d, m = ph.dimer(1.0), ph.monomer(1.0)
    np.testing.assert_array_equal(cross_section_radius([d.extent]), [d.extent])
    np.testing.assert_allclose(cross_section_radius([d.extent, m.extent], "centres"),
                               [d.extent - 0.5, 1e-12])  # fmt: skip
    with pytest.raises(ValueError, match="cross-section extent"):
        cross_section_radius([1.0], "middle")
    props = Props.of([d, d, m], GasParams())
    surf, cen = PhysicalKernel(), PhysicalKernel(cross_section_extent="centres")
    ratio = cen.rates(props, props, 1e9)[0, 1] / surf.rates(props, props, 1e9)[0, 1]
    assert ratio == pytest.approx(((d.extent - 0.5) / d.extent) ** 2)  # 1/4 for dimers
    np.testing.assert_array_equal(cen.speed(props, props), surf.speed(props, props))
    # the DEM draws b = b_max sqrt(u) with the same u, from the kernel's cross-section
    out = {}
    for reading in ("surface", "centres"):
        backend = DemBackend(mode="fast", cross_section_extent=reading)
        out[reading] = backend(d, d, 1.111, np.random.default_rng(4)).stats["impact_parameter"]
    assert out["centres"] / out["surface"] == pytest.approx((d.extent - 0.5) / d.extent)
    assert parse_config({"cross_section_extent": "centres"}).cross_section_extent == "centres"
    with pytest.raises(ConfigError, match="kmc.cross_section_extent"):
        parse_config({"cross_section_extent": "middle"})
