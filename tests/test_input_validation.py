"""Bad input gets a clear exception naming it; nothing crashes the interpreter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import pyhybrid as ph

GOOD = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"positions": [[0, 0, math.nan], [1, 0, 0]]}, "non-finite"),
        ({"positions": [[0, 0], [1, 0]]}, "shape"),
        ({"positions": np.zeros((0, 3))}, "M >= 1"),
        ({"positions": [["a", "b", "c"], [1, 0, 0]]}, "numeric"),
        ({"positions": [[0, 0, 0], [0.5, 0, 0]]}, "overlap"),
        ({"signs": [1, 0]}, "signs"),
        ({"signs": [1]}, "shape"),
        ({"q": -1.0}, "q must be"),
        ({"q": math.inf}, "q must be"),
        ({"q": "1"}, "q must be"),
        ({"velocities": [[0, 0, 0]]}, "velocities"),
        ({"angular_velocities": [[0, 0, math.inf], [0, 0, 0]]}, "angular_velocities"),
        ({"contacts": [[0, 0]]}, "contacts"),
        ({"contacts": [[0, 5]]}, "contacts"),
        ({"contacts": [[0.0, 1.0]]}, "integer"),
        ({"contacts": [[0, 1]], "springs": np.zeros((1, 6))}, "springs"),
        ({"springs": np.zeros((1, 7))}, "without contacts"),
    ],
)
def test_bad_agglomerate_input_names_the_problem(kwargs: dict, match: str) -> None:
    args = {"positions": GOOD, "signs": [1, -1], **kwargs}
    with pytest.raises(ValueError, match=match):
        ph.Agglomerate(**args)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"v": math.nan}, "v must be"),
        ({"v": -1.0}, "v must be"),
        ({"impact_parameter": -0.5}, "impact_parameter"),
        ({"impact_parameter": 1e3}, "too large"),
        ({"rotations": (np.eye(3), 2 * np.eye(3))}, "rotation"),
        ({"rotations": (np.eye(3), -np.eye(3))}, "rotation"),
        ({"rotations": np.eye(3)}, "rotation"),
        ({"mode": "warp"}, "mode"),
        ({"max_steps": -1}, "max_steps"),
        ({"trace_every": 1.5}, "trace_every"),
    ],
)
def test_bad_collide_input_names_the_problem(kwargs: dict, match: str) -> None:
    args = {"v": 1.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        ph.collide(ph.dimer(1.0), ph.dimer(1.0), **args)


def test_errors_share_one_root() -> None:
    for exc in (
        ph.InputError,
        ph.NoCollision,
        ph.CoreMemoryError,
        ph.CapacityError,
        ph.NumericalError,
    ):
        assert issubclass(exc, ph.HybridError)
    with pytest.raises(ph.HybridError):
        ph.collide(ph.dimer(1.0), ph.dimer(1.0), 1.0, impact_parameter=1e3)


def test_mismatched_charge_magnitudes_are_rejected() -> None:
    with pytest.raises(ValueError, match="charge magnitude"):
        ph.collide(ph.dimer(1.0), ph.dimer(0.9), 1.0)


@pytest.mark.parametrize("field", ["k_n", "gamma_t", "mu_s", "dt_max", "temperature"])
@pytest.mark.parametrize("value", [-1.0, math.nan, math.inf])
def test_contact_params_reject_bad_values_naming_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        ph.ContactParams(**{field: value})


def test_contact_params_lower_bounds() -> None:
    with pytest.raises(ValueError, match="d_init_factor"):
        ph.ContactParams(d_init_factor=1.5)
    with pytest.raises(ValueError, match="classic_sds"):
        ph.ContactParams(classic_sds=1)  # type: ignore[arg-type]


def test_the_core_validates_on_its_own() -> None:
    """The C core checks its inputs too (for callers that bypass the Python layer)."""
    from pyhybrid import core

    st_ = core.State.make(
        np.array(GOOD), np.zeros((2, 3)), np.zeros((2, 3)), [1.0, 1.0], np.array([[0, 7]])
    )
    with pytest.raises(ph.InputError, match="invalid particles"):
        core.forces(ph.ContactParams(), st_)
    bad = core.State.make(
        np.array([[0, 0, 0], [0.5, 0, 0]]), np.zeros((2, 3)), np.zeros((2, 3)), [1.0, 1.0]
    )
    with pytest.raises(ph.InputError, match="overlap"):
        core.collide_raw(ph.ContactParams(), bad, bad, 1.0, 0.0, np.eye(3), np.eye(3))
    nan = core.State.make(np.array([[0, 0, math.nan]]), np.zeros((1, 3)), np.zeros((1, 3)), [1.0])
    with pytest.raises(ph.InputError, match="not finite"):
        core.collide_raw(ph.ContactParams(), nan, nan, 1.0, 0.0, np.eye(3), np.eye(3))


# -- random input never crashes the interpreter ------------------------------------------

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
arrays = hnp.arrays(
    np.float64, hnp.array_shapes(min_dims=1, max_dims=3, max_side=5), elements=floats
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    pos=arrays,
    signs=arrays,
    q=floats,
    vel=st.one_of(st.none(), arrays),
    contacts=st.one_of(
        st.none(),
        hnp.arrays(
            np.int64, (st.integers(0, 3).map(lambda k: (k, 2))), elements=st.integers(-2, 6)
        ),
    ),
)
def test_random_arrays_never_crash_agglomerate(pos, signs, q, vel, contacts) -> None:
    try:
        ph.Agglomerate(pos, signs, q, velocities=vel, contacts=contacts)
    except ValueError:
        pass


@st.composite
def agglomerates(draw):
    m = draw(st.integers(1, 4))
    pos = draw(hnp.arrays(np.float64, (m, 3), elements=st.floats(-30, 30)))
    signs = draw(hnp.arrays(np.float64, (m,), elements=st.sampled_from([-1.0, 1.0])))
    vel = draw(hnp.arrays(np.float64, (m, 3), elements=st.floats(-1e3, 1e3)))
    om = draw(hnp.arrays(np.float64, (m, 3), elements=st.floats(-1e3, 1e3)))
    try:
        return ph.Agglomerate(pos, signs, 1.0, vel, om)
    except ValueError:
        return ph.dimer(1.0)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    a=agglomerates(),
    b=agglomerates(),
    v=floats,
    bb=st.one_of(st.none(), floats),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_collisions_never_crash(a, b, v, bb, seed) -> None:
    try:
        res = ph.collide(
            a, b, v, rng=np.random.default_rng(seed), impact_parameter=bb, max_steps=200
        )
    except (ValueError, ph.HybridError):
        return
    assert sum(f.size for f in res.fragments) == a.size + b.size
