"""Tests of the collision kinetics (physics.md section 8).

Every test compares with a result obtained independently of the implementation: a number
quoted in physics.md, an asymptotic limit derived by hand from the closed forms, an exact
algebraic identity between the two relative-velocity forms, or the Coulomb orbit of
physics.md section 10. Natural units of physics.md section 0 throughout.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pyhybrid.kinetics import (
    GasParams,
    coulomb_cross_section,
    pair_rates,
    relative_velocity,
    relative_velocity_full,
    relative_velocity_intermediate,
    representative_volume,
    stokes_number,
    stopping_time,
    velocity_map,
)

GAS = GasParams()
A = GAS.Re**-0.5  # Re^(-1/2) = 2.08e-4
TAU_SI = 2.38e-3  # s, time unit of physics.md section 0
VEL_SI = 0.042  # m/s, velocity unit d/tau of physics.md section 0
R = 0.5

# radius of gyration of physics.md section 1: r_g^2 = (1/M) sum |x_k|^2 + (3/5) R^2
RG_MONOMER = math.sqrt(0.6 * R**2)
RG_DIMER = math.sqrt(0.25 + 0.6 * R**2)  # centres at +-0.5


def _st(mass: float, rg: float) -> float:
    return stokes_number(stopping_time(mass, rg, GAS), GAS)


ST_MONOMER = _st(1.0, RG_MONOMER)
ST_DIMER = _st(2.0, RG_DIMER)

MODELS = ("oc07_intermediate", "oc07_full")


def f_eps(eps: float, y_a: float = GAS.y_a) -> float:
    """Bracket of OC07 Eq. 28, written out by hand: dv^2 = v_g^2 St1 f(eps)."""
    return 2 * y_a - (1 + eps) + 2 / (1 + eps) * (1 / (1 + y_a) + eps**3 / (y_a + eps))


# --------------------------------------------------------------------------------------------
# GasParams
# --------------------------------------------------------------------------------------------


def test_gas_defaults_are_table_1():
    g = GasParams()
    assert (g.t_L, g.v_th, g.Re, g.v_g, g.rho_g, g.beta, g.y_a) == (
        1.33e10,
        3.59e4,
        2.32e7,
        4.39e2,
        7.69e-10,
        100.0,
        1.6,
    )
    # Table 1 says Re^-1/2 = 2e-4 (rounded)
    assert f"{g.Re**-0.5:.0e}" == "2e-04"


def test_gas_params_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        GAS.t_L = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(GasParams)])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "x", None])
def test_gas_params_rejects_bad_values(field, bad):
    with pytest.raises(ValueError, match=rf"\b{field}\b"):
        GasParams(**{field: bad})


# --------------------------------------------------------------------------------------------
# stopping time (physics.md section 8: monomer St = 4.3e-6 / 137 s, dimer 3.3e-6 / 103 s)
# --------------------------------------------------------------------------------------------


def test_monomer_stopping_time_matches_spec():
    tau_s = stopping_time(1.0, RG_MONOMER, GAS)
    assert round(tau_s * TAU_SI) == 137
    assert f"{tau_s / GAS.t_L:.1e}" == "4.3e-06"


def test_dimer_stopping_time_matches_spec():
    tau_s = stopping_time(2.0, RG_DIMER, GAS)
    assert round(tau_s * TAU_SI) == 103
    assert f"{tau_s / GAS.t_L:.1e}" == "3.3e-06"


def test_stopping_time_ratio_and_scaling():
    # tau_s ~ M / r_g^2: monomer/dimer = (1/0.15)/(2/0.40) = 4/3 exactly
    ratio = stopping_time(1.0, RG_MONOMER) / stopping_time(2.0, RG_DIMER)
    assert ratio == pytest.approx(4 / 3, rel=1e-14)
    # tau_s ~ 1/(rho_g v_th)
    g2 = dataclasses.replace(GAS, rho_g=2 * GAS.rho_g, v_th=3 * GAS.v_th)
    assert stopping_time(1.0, RG_MONOMER, g2) == pytest.approx(
        stopping_time(1.0, RG_MONOMER, GAS) / 6, rel=1e-14
    )


def test_stopping_time_vectorised():
    m = np.array([1.0, 2.0, 7.0])
    rg = np.array([[RG_MONOMER], [RG_DIMER]])
    out = stopping_time(m, rg, GAS)
    assert out.shape == (2, 3)
    for i in range(2):
        for j in range(3):
            assert out[i, j] == stopping_time(m[j], rg[i, 0], GAS)
    assert isinstance(stopping_time(1.0, RG_MONOMER), float)


@pytest.mark.parametrize(
    ("mass", "rg", "name"),
    [
        (0.0, 0.5, "mass"),
        (-1.0, 0.5, "mass"),
        (np.nan, 0.5, "mass"),
        (np.inf, 0.5, "mass"),
        (1.0, 0.0, "gyration_radius"),
        (1.0, [0.5, -0.1], "gyration_radius"),
    ],
)
def test_stopping_time_rejects_bad_input(mass, rg, name):
    with pytest.raises(ValueError, match=name):
        stopping_time(mass, rg, GAS)


def test_stokes_number_rejects_bad_input():
    with pytest.raises(ValueError, match="tau_s"):
        stokes_number(0.0, GAS)


def test_no_warning_for_table_1_agglomerates():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        st1 = _st(1000.0, 10.0)
        for model in MODELS:
            relative_velocity(ST_MONOMER, st1, GAS, model)


def test_warns_when_tau_s_reaches_t_L():
    # r_g so small that tau_s > t_L
    with pytest.warns(RuntimeWarning, match="t_L"):
        stopping_time(1.0, 1e-4, GAS)
    for model in MODELS:
        with pytest.warns(RuntimeWarning, match="t_L"):
            relative_velocity(1.0, 1e-3, GAS, model)
        with pytest.warns(RuntimeWarning, match="t_L"):
            relative_velocity(np.array([1e-3, 1e-3]), np.array([1e-4, 2.0]), GAS, model)


# --------------------------------------------------------------------------------------------
# intermediate form
# --------------------------------------------------------------------------------------------


def test_two_dimers_intermediate_matches_spec():
    dv = relative_velocity(ST_DIMER, ST_DIMER, GAS, "oc07_intermediate")
    assert round(dv, 3) == 1.111  # physics.md section 8
    assert round(dv * VEL_SI * 100, 1) == 4.7  # cm/s
    # eps = 1 written out by hand: dv^2 = v_g^2 St (2 y_a - 2 + 2/(1 + y_a))
    expected = GAS.v_g * math.sqrt(ST_DIMER * (2 * GAS.y_a - 2 + 2 / (1 + GAS.y_a)))
    assert dv == pytest.approx(expected, rel=1e-14)


def test_intermediate_small_eps_limit():
    # eps -> 0: dv^2 -> v_g^2 St1 (2 y_a - 1 + 2/(1 + y_a))
    st1 = 1e-3
    dv = relative_velocity_intermediate(st1, st1 * 1e-12, GAS)
    expected = GAS.v_g * math.sqrt(st1 * (2 * GAS.y_a - 1 + 2 / (1 + GAS.y_a)))
    assert dv == pytest.approx(expected, rel=1e-11)


def test_intermediate_scales_as_sqrt_st1_at_fixed_eps():
    st1 = np.array([1e-6, 1e-4, 1e-2])
    dv = relative_velocity_intermediate(st1, 0.3 * st1, GAS)
    np.testing.assert_allclose(dv / np.sqrt(st1), dv[0] / math.sqrt(st1[0]), rtol=1e-13)


# --------------------------------------------------------------------------------------------
# full form
# --------------------------------------------------------------------------------------------


def _full_literal(st1: float, st2: float, gas: GasParams = GAS) -> float:
    """The closed form of physics.md section 8 typed in literally (dv^2 / v_g^2)."""
    s1, s2 = max(st1, st2), min(st1, st2)
    a = gas.Re**-0.5
    ss = min(max(gas.y_a * s1, a), 1.0)
    return (s1 - s2) / (s1 + s2) * (
        s1**2 / (ss + s1) - s1**2 / (1 + s1) - s2**2 / (ss + s2) + s2**2 / (1 + s2)
    ) + (2 * (ss - a) + s1**2 / (s1 + ss) - s1**2 / (s1 + a) + s2**2 / (s2 + ss) - s2**2 / (s2 + a))


@settings(max_examples=300, deadline=None)
@given(
    x=st.floats(min_value=-10.0, max_value=math.log10(0.99)),
    y=st.floats(min_value=-10.0, max_value=math.log10(0.99)),
)
def test_full_matches_literal_closed_form(x, y):
    """The implementation evaluates a rearranged form; it must agree with the literal one
    to the literal form's own round-off, ~1e-16 of its largest term (<= St* + St1)."""
    s1, s2 = 10.0**x, 10.0**y
    got = relative_velocity_full(s1, s2, GAS) ** 2 / GAS.v_g**2
    ref = _full_literal(s1, s2)
    scale = min(max(GAS.y_a * max(s1, s2), A), 1.0) + max(s1, s2)
    assert got == pytest.approx(ref, rel=1e-12, abs=1e-14 * scale)


def test_full_zero_for_identical_tightly_coupled():
    assert relative_velocity(ST_DIMER, ST_DIMER, GAS, "oc07_full") == 0.0
    st_same = np.array([1e-9, ST_MONOMER, 0.9 * A / GAS.y_a])
    np.testing.assert_array_equal(relative_velocity_full(st_same, st_same, GAS), 0.0)


@pytest.mark.parametrize("st1", [1e-9, 1e-8, 1e-7, ST_MONOMER])
@pytest.mark.parametrize("ratio", [0.0, 0.3, 0.9])
def test_full_tightly_coupled_limit(st1, ratio):
    """dv -> v_g Re^(1/4) |St1 - St2| for St1 < Re^(-1/2) / y_a.

    Expanding the closed form with St* = Re^(-1/2) = a for St << a gives
    dv^2 = v_g^2 (St1 - St2)^2 / a [1 - c + O(c^2)], c = (St1^2 + St1 St2 + St2^2)/((St1 + St2) a)
    + a, so the ratio deviates from 1 by about -c/2; the test checks both the bound and that
    this leading correction is the right one.
    """
    st2 = max(ratio * st1, 1e-300)
    dv = relative_velocity_full(st1, st2, GAS)
    limit = GAS.v_g * GAS.Re**0.25 * abs(st1 - st2)
    c = (st1**2 + st1 * st2 + st2**2) / ((st1 + st2) * A) + A
    assert abs(dv / limit - 1) <= c
    assert (dv / limit - 1) / (-c / 2) == pytest.approx(1.0, rel=0.03)


def test_full_tightly_coupled_limit_monomer_dimer():
    dv = relative_velocity(ST_MONOMER, ST_DIMER, GAS, "oc07_full")
    limit = GAS.v_g * GAS.Re**0.25 * (ST_MONOMER - ST_DIMER)
    assert dv / limit == pytest.approx(1.0, abs=0.02)  # St/a = 0.02


def _full_from_intermediate(st1, st2, gas):
    """Exact rewrite of the full form for Re^(-1/2) <= y_a St1 <= 1 (derived by hand).

    With St* = y_a St1 and the identity St^2/(St + a) = St - a + a^2/(St + a):
    dv_full^2 = dv_int^2 - v_g^2 [(1-eps)/(1+eps) (St1^2/(1+St1) - St2^2/(1+St2))
                                   + a^2/(St1 + a) + a^2/(St2 + a)].
    """
    a = gas.Re**-0.5
    eps = st2 / st1
    corr = (1 - eps) / (1 + eps) * (st1**2 / (1 + st1) - st2**2 / (1 + st2)) + a**2 * (
        1 / (st1 + a) + 1 / (st2 + a)
    )
    return gas.v_g**2 * (st1 * f_eps(eps, gas.y_a) - corr)


@pytest.mark.parametrize("st1", [2 * A / GAS.y_a, 1e-3, 1e-2, 0.1, 0.5, 0.62])
@pytest.mark.parametrize("eps", [1e-4, 0.05, 0.3, 1.0])
def test_full_equals_intermediate_minus_exact_correction(st1, eps):
    st2 = eps * st1
    dv = relative_velocity_full(st1, st2, GAS)
    assert dv**2 == pytest.approx(_full_from_intermediate(st1, st2, GAS), rel=1e-10)


@pytest.mark.parametrize("eps", [0.05, 0.1, 0.3, 0.5, 1.0])
def test_full_approaches_intermediate_in_intermediate_regime(eps):
    """At St1 = 1e-2 the two forms agree to better than St1 = 1e-2 in dv.

    From the exact rewrite above, the relative difference in dv^2 is at most
    [St1 (1-eps)^2 + (a^2/St1) (1/St1 + 1/St2)] / f(eps) (the 1/(1+St) factors only make it
    smaller), with f(eps) >= 1.97; for eps >= 0.05 this is <= 6.3e-3 (eps = 0.05), i.e.
    <= 3.2e-3 in dv. Both terms are checked to scale as claimed in the next two tests.
    """
    st1 = 1e-2
    st2 = eps * st1
    full = relative_velocity_full(st1, st2, GAS)
    inter = relative_velocity_intermediate(st1, st2, GAS)
    bound = (st1 * (1 - eps) ** 2 + A**2 / st1 * (1 / st1 + 1 / st2)) / f_eps(eps)
    assert full <= inter
    assert 1 - (full / inter) ** 2 <= bound
    assert 1 - full / inter < 1e-2


@pytest.mark.parametrize("eps", [0.05, 0.3, 0.7])
def test_full_minus_intermediate_scales_linearly_in_st1(eps):
    """With Re -> infinity (a -> 0) the difference is St1 (1-eps)^2/f(eps) + O(St1^2)."""
    gas = dataclasses.replace(GAS, Re=1e30)
    st1 = np.array([1e-2, 1e-3, 1e-4])
    st2 = eps * st1
    ratio = relative_velocity_full(st1, st2, gas) / relative_velocity_intermediate(st1, st2, gas)
    rel = 1 - ratio**2
    slope = rel / st1
    expected = (1 - eps) ** 2 / f_eps(eps)
    # next order: St^2/(1+St) = St^2 - St^3 + ..., a relative slope correction <= 1.5 St1
    assert np.all(np.abs(slope / expected - 1) <= 3 * st1)
    assert rel[0] / rel[1] == pytest.approx(10.0, rel=0.05)


def test_full_minus_intermediate_scales_as_inverse_re():
    """For eps = 1 only the a^2 term is left: dv_int^2 - dv_full^2 = 2 v_g^2 a^2/(St1 + a)."""
    st1 = 1e-2
    diffs = []
    for re in (1e8, 1e10, 1e12):
        gas = dataclasses.replace(GAS, Re=re)
        a = re**-0.5
        d = (
            relative_velocity_intermediate(st1, st1, gas) ** 2
            - relative_velocity_full(st1, st1, gas) ** 2
        )
        assert d == pytest.approx(2 * gas.v_g**2 * a**2 / (st1 + a), rel=1e-6)
        diffs.append(d)
    # d ~ 2 v_g^2 a^2 / St1 ~ 1/Re while a << St1 (a = 1e-4 .. 1e-6 here)
    assert diffs[0] / diffs[1] == pytest.approx(100.0, rel=0.02)
    assert diffs[1] / diffs[2] == pytest.approx(100.0, rel=0.002)


@pytest.mark.parametrize("st1", [1 / 1.6, 0.8, 0.99])
@pytest.mark.parametrize("st2", [1e-7, 1e-3, 0.1, 0.6])
def test_full_heavy_regime(st1, st2):
    """For y_a St1 >= 1 (St* = 1) the class-I/II term vanishes identically and
    dv^2/v_g^2 = 1/(1+St1) + 1/(1+St2) - a^2/(St1+a) - a^2/(St2+a) (OC07 heavy limit)."""
    dv = relative_velocity_full(st1, st2, GAS)
    expected = GAS.v_g**2 * (1 / (1 + st1) + 1 / (1 + st2) - A**2 / (st1 + A) - A**2 / (st2 + A))
    assert dv**2 == pytest.approx(expected, rel=1e-12)


def test_full_very_heavy_partner_sees_gas_velocity():
    # St1 >> 1 (outside the formula's domain, hence the warning): from the heavy-regime
    # expression above, dv -> v_g sqrt(1/(1 + St2) - a^2/(St2 + a)) ~ v_g
    with pytest.warns(RuntimeWarning):
        dv = relative_velocity_full(1e8, 1e-3, GAS)
    assert dv == pytest.approx(GAS.v_g * math.sqrt(1 / (1 + 1e-3) - A**2 / (1e-3 + A)), rel=1e-7)
    assert dv == pytest.approx(GAS.v_g, rel=1e-3)
    with pytest.warns(RuntimeWarning):
        dv_both = relative_velocity_full(1e8, 1e8, GAS)
    assert dv_both == pytest.approx(GAS.v_g * math.sqrt(2e-8), rel=1e-6)


@pytest.mark.parametrize("switch", [A / GAS.y_a, 1 / GAS.y_a])
def test_full_continuous_at_regime_switches(switch):
    lo = relative_velocity_full(switch * (1 - 1e-9), 0.5 * switch, GAS)
    hi = relative_velocity_full(switch * (1 + 1e-9), 0.5 * switch, GAS)
    assert lo == pytest.approx(hi, rel=1e-7)


# --------------------------------------------------------------------------------------------
# symmetry, vectorisation, dispatch
# --------------------------------------------------------------------------------------------

log_st = st.floats(min_value=-10.0, max_value=math.log10(0.99), allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(x=log_st, y=log_st, model=st.sampled_from(MODELS))
def test_symmetric_under_swap(x, y, model):
    s1, s2 = 10.0**x, 10.0**y
    a = relative_velocity(s1, s2, GAS, model)
    b = relative_velocity(s2, s1, GAS, model)
    assert a == b
    assert math.isfinite(a) and a >= 0.0


@settings(max_examples=200, deadline=None)
@given(x=log_st, y=log_st)
def test_full_never_exceeds_intermediate_in_its_domain(x, y):
    # the exact rewrite shows dv_full^2 = dv_int^2 - (non-negative terms) for St* = y_a St1
    s1, s2 = max(10.0**x, 10.0**y), min(10.0**x, 10.0**y)
    if GAS.y_a * s1 < A or GAS.y_a * s1 > 1:
        return
    full = relative_velocity_full(s1, s2, GAS)
    inter = relative_velocity_intermediate(s1, s2, GAS)
    assert full <= inter * (1 + 1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_broadcasting(model):
    st1 = np.array([[1e-8], [1e-5], [1e-3]])
    st2 = np.array([1e-9, 1e-6, 1e-4, 1e-2])
    out = relative_velocity(st1, st2, GAS, model)
    assert out.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert out[i, j] == relative_velocity(float(st1[i, 0]), float(st2[j]), GAS, model)
    assert isinstance(relative_velocity(1e-5, 1e-6, GAS, model), float)


def test_default_model_is_intermediate():
    assert relative_velocity(1e-5, 2e-6) == relative_velocity_intermediate(1e-5, 2e-6, GAS)
    assert relative_velocity(1e-5, 2e-6, GAS, "oc07_full") == relative_velocity_full(
        1e-5, 2e-6, GAS
    )


def test_bad_model_named():
    with pytest.raises(ValueError, match="oc07_bogus"):
        relative_velocity(1e-5, 1e-6, GAS, model="oc07_bogus")


@pytest.mark.parametrize("func", [relative_velocity_intermediate, relative_velocity_full])
@pytest.mark.parametrize(
    ("s1", "s2", "name"),
    [(0.0, 1e-6, "st1"), (1e-6, -1.0, "st2"), (np.nan, 1e-6, "st1"), (1e-6, np.inf, "st2")],
)
def test_relative_velocity_rejects_bad_input(func, s1, s2, name):
    with pytest.raises(ValueError, match=name):
        func(s1, s2, GAS)


@pytest.mark.parametrize("model", MODELS)
def test_velocity_map(model):
    tau = np.logspace(0, 8, 9)  # tau, all with St < 1
    vm = velocity_map(tau, tau[:5], GAS, model)
    assert vm.shape == (9, 5)
    for i in range(9):
        for j in range(5):
            assert vm[i, j] == relative_velocity(tau[i] / GAS.t_L, tau[j] / GAS.t_L, GAS, model)
    square = velocity_map(tau, tau, GAS, model)
    np.testing.assert_array_equal(square, square.T)


def test_velocity_map_rejects_bad_input():
    with pytest.raises(ValueError, match="tau_s1"):
        velocity_map(np.ones((2, 2)), np.ones(3), GAS)
    with pytest.raises(ValueError, match="tau_s2"):
        velocity_map(np.ones(2), np.array([1.0, 0.0]), GAS)
    with pytest.raises(ValueError, match="nope"):
        velocity_map(np.ones(2), np.ones(2), GAS, "nope")


# --------------------------------------------------------------------------------------------
# cross-section with Coulomb focusing
# --------------------------------------------------------------------------------------------


def test_cross_section_neutral_is_geometric():
    assert coulomb_cross_section(0.5, 1.0, 0.0, 0.0, 2 / 3, 1.3) == pytest.approx(
        math.pi * 1.5**2, rel=1e-15
    )
    # one partner neutral, any speed including 0
    for v in (0.0, 1e-3, 5.0):
        assert coulomb_cross_section(0.5, 0.5, 3.0, 0.0, 0.5, v) == pytest.approx(math.pi)


def test_cross_section_barrier_exactly_zero():
    # like-charged monomers q = 1, m_red = 1/2, rho1 + rho2 = 1: barrier at v^2 = 4
    assert coulomb_cross_section(0.5, 0.5, 1.0, 1.0, 0.5, 2.0) == 0.0
    v = np.array([0.0, 0.5, 1.0, 1.99])
    np.testing.assert_array_equal(coulomb_cross_section(0.5, 0.5, 1.0, 1.0, 0.5, v), 0.0)
    assert coulomb_cross_section(0.5, 0.5, 1.0, 1.0, 0.5, 2.01) > 0.0


def test_cross_section_opposite_charges_enhance():
    geo = math.pi
    v = np.array([0.1, 1.0, 10.0])
    sig = coulomb_cross_section(0.5, 0.5, 1.0, -1.0, 0.5, v)
    assert np.all(sig > geo)
    assert np.all(np.diff(sig) < 0)  # focusing weakens with speed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert coulomb_cross_section(0.5, 0.5, 1.0, -1.0, 0.5, 0.0) == math.inf
        assert coulomb_cross_section(0.5, 0.5, 1.0, 1.0, 0.5, 0.0) == 0.0


def test_cross_section_hand_computed():
    # monomers +1/-1, m_red = 1/2, v = 2: pi * 1 * (1 + 2/(0.5*4*1)) = 2 pi
    assert coulomb_cross_section(0.5, 0.5, 1.0, -1.0, 0.5, 2.0) == pytest.approx(2 * math.pi)
    # dimer (rho = 1) + monomer, like charges 1, m_red = 2/3, v = 4:
    # s = 1.5, focusing = 2/(2/3 * 16 * 1.5) = 1/8 -> pi * 2.25 * 7/8
    assert coulomb_cross_section(1.0, 0.5, 1.0, 1.0, 2 / 3, 4.0) == pytest.approx(
        math.pi * 2.25 * 0.875, rel=1e-14
    )


@settings(max_examples=200, deadline=None)
@given(
    rho1=st.floats(0.5, 20.0),
    rho2=st.floats(0.5, 20.0),
    q1=st.floats(-30.0, 30.0),
    q2=st.floats(-30.0, 30.0),
    m_red=st.floats(0.5, 50.0),
    v=st.floats(0.05, 20.0),
)
def test_cross_section_matches_coulomb_orbit(rho1, rho2, q1, q2, m_red, v):
    """b_max = sqrt(sigma/pi) is the impact parameter whose orbit just touches.

    Closest approach of the Coulomb orbit (physics.md section 10), k = Q1 Q2 / m_red:
    r_min = k/v^2 + sqrt(k^2/v^4 + b^2); it must equal rho1 + rho2 at b = b_max, and a
    repulsive pair with sigma = 0 must stay outside contact even head-on (b = 0).
    """
    sig = coulomb_cross_section(rho1, rho2, q1, q2, m_red, v)
    s = rho1 + rho2
    k = q1 * q2 / m_red
    b = math.sqrt(sig / math.pi)
    r_min = k / v**2 + math.sqrt(k**2 / v**4 + b**2)
    if sig > 0.0:
        assert r_min == pytest.approx(s, rel=1e-9, abs=1e-9)
    else:
        assert r_min >= s * (1 - 1e-12)


def test_cross_section_vectorised():
    rho = np.array([0.5, 1.0, 2.0])
    q = np.array([[-1.0], [0.0], [1.0]])
    out = coulomb_cross_section(rho, 0.5, q, 1.0, 0.5, 3.0)
    assert out.shape == (3, 3)
    for i in range(3):
        for j in range(3):
            assert out[i, j] == coulomb_cross_section(rho[j], 0.5, q[i, 0], 1.0, 0.5, 3.0)


@pytest.mark.parametrize(
    ("args", "name"),
    [
        ((0.0, 0.5, 1, 1, 0.5, 1.0), "rho1"),
        ((0.5, -0.5, 1, 1, 0.5, 1.0), "rho2"),
        ((0.5, 0.5, np.nan, 1, 0.5, 1.0), "q1"),
        ((0.5, 0.5, 1, np.inf, 0.5, 1.0), "q2"),
        ((0.5, 0.5, 1, 1, 0.0, 1.0), "m_red"),
        ((0.5, 0.5, 1, 1, 0.5, -1.0), "v must"),
    ],
)
def test_cross_section_rejects_bad_input(args, name):
    with pytest.raises(ValueError, match=name):
        coulomb_cross_section(*args)


# --------------------------------------------------------------------------------------------
# representative volume and rates
# --------------------------------------------------------------------------------------------


def test_representative_volume():
    assert representative_volume(1000, GAS) == pytest.approx(100 * 1000 / 7.69e-10, rel=1e-15)
    np.testing.assert_allclose(
        representative_volume(np.array([1, 2]), GAS),
        [100 / 7.69e-10, 200 / 7.69e-10],
        rtol=1e-15,
    )
    for bad in (0, -5, np.nan):
        with pytest.raises(ValueError, match="n_particles"):
            representative_volume(bad, GAS)


def test_pair_rates():
    assert pair_rates(2.0, 3.0, 4.0) == 1.5
    out = pair_rates(np.array([1.0, 2.0]), np.array([[1.0], [3.0]]), 2.0)
    np.testing.assert_array_equal(out, [[0.5, 1.0], [1.5, 3.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pair_rates(0.0, np.inf, 1.0) == math.inf
        assert pair_rates(0.0, 0.0, 1.0) == 0.0
    with pytest.raises(ValueError, match="v_rel"):
        pair_rates(-1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="sigma"):
        pair_rates(1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="volume"):
        pair_rates(1.0, 1.0, 0.0)


def test_sanity_rate_of_500_dimers():
    """physics.md section 8: 500 neutral dimers, oc07_intermediate: ~178 collisions per year.

    Dimers taken as touching (rho = 1; the static overlap changes rho by ~1e-4).
    """
    n_a = 500
    dv = relative_velocity(ST_DIMER, ST_DIMER, GAS, "oc07_intermediate")
    sigma = coulomb_cross_section(1.0, 1.0, 0.0, 0.0, 1.0, dv)
    gamma_pair = pair_rates(dv, sigma, representative_volume(2 * n_a, GAS))
    per_year = n_a * (n_a - 1) / 2 * gamma_pair * GAS.t_L
    assert round(per_year) == 178
    # one collision per dimer every ~1.4 yr: each collision involves two dimers
    assert round(n_a / (2 * per_year), 1) == 1.4
    # the full model has zero rate for identical dimers
    assert relative_velocity(ST_DIMER, ST_DIMER, GAS, "oc07_full") == 0.0
