"""Multipoles and rigid bodies: thin wrappers of the C core's primitives (csrc/multipole.c,
csrc/rigid.c; physics.md sections 1, 4, 5, 6 and 10).

Natural units (physics.md section 0).  Quaternions are (w, x, y, z) with the scalar first and
map body-frame vectors to the lab frame, ``v_lab = quat_to_matrix(q) @ v_body``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._hybcore import ffi, lib
from .errors import raise_for_status

Array = NDArray[np.float64]

RIGID_BODY_DOF = lib.HYB_RIGID_BODY_DOF


def _vec(a: Any, n: int, name: str) -> Array:
    arr = np.ascontiguousarray(a, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} components, got shape {np.shape(a)}")
    return arr


def _points(a: Any, name: str) -> Array:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {arr.shape}")
    return arr


def _dbuf(a: Array) -> Any:
    return ffi.from_buffer("double[]", a)


def _msg() -> Any:
    return ffi.new("char[]", lib.HYB_MSG_LEN)


@dataclass(frozen=True)
class Multipoles:
    """Total charge Q, dipole p (3,) and traceless quadrupole theta (3, 3) about a body's CoM
    (physics.md section 1)."""

    Q: float
    p: Array
    theta: Array

    def rotated(self, rotation: Any) -> Multipoles:
        """Moments of the body rotated by ``rotation``: p = R p_b, Theta = R Theta_b R^T."""
        R = _vec(rotation, 9, "rotation")
        out = ffi.new("hyb_multipole *")
        lib.hyb_multipole_rotate(ffi.from_buffer("double[]", R), _to_c(self), out)
        return _from_c(out[0])

    def to_cdata(self) -> Any:
        """A newly allocated ``hyb_multipole *`` holding these moments."""
        return _to_c(self)


def _to_c(m: Multipoles) -> Any:
    return ffi.new(
        "hyb_multipole *",
        {
            "Q": float(m.Q),
            "p": _vec(m.p, 3, "p").tolist(),
            "theta": _vec(m.theta, 9, "theta").tolist(),
        },
    )


def _from_c(c: Any) -> Multipoles:
    return Multipoles(float(c.Q), np.array(list(c.p)), np.array(list(c.theta)).reshape(3, 3))


def moments(positions: Any, charges: Any) -> Multipoles:
    """Q, p and Theta_ab = sum q_k (3 x_a x_b - |x|^2 delta_ab) of point charges about the
    origin of ``positions`` (pass CoM-relative positions), physics.md section 1."""
    x = _points(positions, "positions")
    q = _vec(charges, x.shape[0], "charges")
    Q = ffi.new("double *")
    p, theta = np.empty(3), np.empty(9)
    st = lib.hyb_moments(x.shape[0], _dbuf(x), _dbuf(q), Q, _dbuf(p), _dbuf(theta))
    raise_for_status(st, "moments: non-finite positions or charges")
    return Multipoles(float(Q[0]), p, theta.reshape(3, 3))


def field(src: Multipoles, x: Any) -> tuple[Array, Array, Array]:
    """Field E (3,), gradient G[g, d] = dE_g/dx_d and second derivatives
    H[g, d, e] = d2E_g/dx_d dx_e of a source at displacement ``x`` from its CoM (section 4)."""
    xx = _vec(x, 3, "x")
    E, G, H = np.empty(3), np.empty(9), np.empty(27)
    lib.hyb_multipole_field(_to_c(src), _dbuf(xx), _dbuf(E), _dbuf(G), _dbuf(H))
    return E, G.reshape(3, 3), H.reshape(3, 3, 3)


def interaction(src: Multipoles, tgt: Multipoles, x: Any) -> tuple[Array, Array]:
    """Multipole force on the target and torque about its CoM, x = X_target - X_source
    (physics.md section 4, all nine order combinations)."""
    xx = _vec(x, 3, "x")
    F, J = np.empty(3), np.empty(3)
    lib.hyb_multipole_interaction(_to_c(src), _to_c(tgt), _dbuf(xx), _dbuf(F), _dbuf(J))
    return F, J


def interaction_energy(src: Multipoles, tgt: Multipoles, x: Any) -> float:
    """Interaction energy of the same nine terms (F = -dU/dx)."""
    return float(lib.hyb_multipole_energy(_to_c(src), _to_c(tgt), _dbuf(_vec(x, 3, "x"))))


def field_on_charges(
    src: Multipoles, center: Any, positions: Any, charges: Any
) -> tuple[Array, Array, Array]:
    """Forces F_k = q_k E(x_k - X) of a rigid source with CoM ``center`` on point charges, and
    the reaction force and torque (about X) on the source (physics.md section 4)."""
    X = _vec(center, 3, "center")
    x = _points(positions, "positions")
    q = _vec(charges, x.shape[0], "charges")
    f, Fs, Js = np.empty_like(x), np.empty(3), np.empty(3)
    lib.hyb_multipole_charges(
        _to_c(src), _dbuf(X), x.shape[0], _dbuf(x), _dbuf(q), _dbuf(f), _dbuf(Fs), _dbuf(Js)
    )
    return f, Fs, Js


def pairwise_interaction(
    pos_src: Any, q_src: Any, pos_tgt: Any, q_tgt: Any, x: Any
) -> tuple[Array, Array]:
    """Exact Coulomb force on a target body and torque about its CoM from a source body;
    positions relative to each CoM (lab frame), x = X_target - X_source."""
    ps, pt = _points(pos_src, "pos_src"), _points(pos_tgt, "pos_tgt")
    qs, qt = _vec(q_src, ps.shape[0], "q_src"), _vec(q_tgt, pt.shape[0], "q_tgt")
    F, J = np.empty(3), np.empty(3)
    lib.hyb_pairwise_interaction(
        ps.shape[0], _dbuf(ps), _dbuf(qs), pt.shape[0], _dbuf(pt), _dbuf(qt),
        _dbuf(_vec(x, 3, "x")), _dbuf(F), _dbuf(J),
    )  # fmt: skip
    return F, J


def quat_to_matrix(q: Any) -> Array:
    """Rotation matrix of the quaternion (w, x, y, z) (normalised first)."""
    R = np.empty(9)
    lib.hyb_quat_to_matrix(_dbuf(_vec(q, 4, "q")), _dbuf(R))
    return R.reshape(3, 3)


def quat_derivative(q: Any, omega: Any) -> Array:
    """dq/dt = (1/2) (0, omega) (x) q for a lab-frame angular velocity (physics.md section 5)."""
    dq = np.empty(4)
    lib.hyb_quat_derivative(_dbuf(_vec(q, 4, "q")), _dbuf(_vec(omega, 3, "omega")), _dbuf(dq))
    return dq


@dataclass
class RigidBody:
    """State of a rigid (frozen) agglomerate (physics.md sections 5-6): mass M, CoM position X
    and velocity V, unit quaternion q, angular momentum L about the CoM (lab frame), body-frame
    inertia tensor and its inverse, body-frame moments."""

    mass: float
    position: Array
    velocity: Array
    quaternion: Array
    angular_momentum: Array
    inertia_body: Array
    inertia_body_inv: Array
    moments_body: Multipoles = dataclasses.field(
        default_factory=lambda: Multipoles(0.0, np.zeros(3), np.zeros((3, 3)))
    )

    def to_cdata(self, c: Any = None) -> Any:
        """Fill (or allocate) a ``hyb_rigid_body``."""
        c = ffi.new("hyb_rigid_body *") if c is None else c
        c.M = float(self.mass)
        for name, attr, n in (
            ("X", self.position, 3),
            ("V", self.velocity, 3),
            ("q", self.quaternion, 4),
            ("L", self.angular_momentum, 3),
            ("I_b", self.inertia_body, 9),
            ("I_b_inv", self.inertia_body_inv, 9),
        ):
            setattr(c, name, _vec(attr, n, name).tolist())
        c.moments_b = _to_c(self.moments_body)[0]
        return c

    @classmethod
    def from_cdata(cls, c: Any) -> RigidBody:
        return cls(
            float(c.M),
            np.array(list(c.X)),
            np.array(list(c.V)),
            np.array(list(c.q)),
            np.array(list(c.L)),
            np.array(list(c.I_b)).reshape(3, 3),
            np.array(list(c.I_b_inv)).reshape(3, 3),
            _from_c(c.moments_b),
        )

    @property
    def rotation(self) -> Array:
        return quat_to_matrix(self.quaternion)

    @property
    def omega(self) -> Array:
        """omega = R I_b^-1 R^T L (lab frame)."""
        w = np.empty(3)
        lib.hyb_rigid_body_omega(self.to_cdata(), _dbuf(w))
        return w

    @property
    def kinetic_energy(self) -> float:
        """M V^2 / 2 + L.omega / 2."""
        return float(lib.hyb_rigid_body_energy(self.to_cdata()))

    @property
    def moments(self) -> Multipoles:
        """Lab-frame moments (body-frame moments rotated by R(q))."""
        out = ffi.new("hyb_multipole *")
        lib.hyb_rigid_body_moments(self.to_cdata(), out)
        return _from_c(out[0])


def freeze(
    positions: Any, velocities: Any, angular_velocities: Any, charges: Any = None
) -> tuple[RigidBody, Array]:
    """Freeze unit-mass spheres into a rigid body (physics.md section 6); returns the body
    (q = identity: body frame = lab frame) and the body-frame offsets s_k (n, 3)."""
    x = _points(positions, "positions")
    n = x.shape[0]
    v = _points(velocities, "velocities")
    w = _points(angular_velocities, "angular_velocities")
    if v.shape != x.shape or w.shape != x.shape:
        raise ValueError("positions, velocities and angular velocities must have equal shapes")
    q = None if charges is None else _vec(charges, n, "charges")
    body, offsets, msg = ffi.new("hyb_rigid_body *"), np.empty_like(x), _msg()
    st = lib.hyb_rigid_body_freeze(
        n, _dbuf(x), _dbuf(v), _dbuf(w), ffi.NULL if q is None else _dbuf(q), body,
        _dbuf(offsets), msg,
    )  # fmt: skip
    raise_for_status(st, ffi.string(msg).decode())
    return RigidBody.from_cdata(body), offsets


def unfreeze(body: RigidBody, offsets: Any) -> tuple[Array, Array, Array]:
    """Particle positions X + R s_k, velocities V + omega x R s_k and angular velocities omega
    of a rigid body (physics.md section 6)."""
    s = _points(offsets, "offsets")
    x, v, w = np.empty_like(s), np.empty_like(s), np.empty_like(s)
    st = lib.hyb_rigid_body_unfreeze(
        body.to_cdata(), s.shape[0], _dbuf(s), _dbuf(x), _dbuf(v), _dbuf(w)
    )
    raise_for_status(st, "unfreeze: invalid body state")
    return x, v, w


def free_top(
    inertia_body: Any, angular_momentum: Any, dt: float, steps: int
) -> tuple[Array, Array, Array]:
    """Torque-free rigid top from q = identity (physics.md section 10): energy history
    (steps + 1,), lab-frame angular momentum history (steps + 1, 3) and the final quaternion."""
    I_b = _vec(inertia_body, 9, "inertia_body")
    L0 = _vec(angular_momentum, 3, "angular_momentum")
    e, L, q, msg = np.empty(steps + 1), np.empty((steps + 1, 3)), np.empty(4), _msg()
    st = lib.hyb_rigid_free_top(
        _dbuf(I_b), _dbuf(L0), float(dt), int(steps), _dbuf(e), _dbuf(L), _dbuf(q), msg
    )
    raise_for_status(st, ffi.string(msg).decode())
    return e, L, q


def evolve(
    bodies: list[RigidBody], dt: float, steps: int, *, interact: bool = True
) -> list[RigidBody]:
    """``steps`` explicit midpoint steps (physics.md section 5) of rigid bodies, free or under
    their mutual multipole interaction (section 4).  Returns the new states."""
    nb = len(bodies)
    c = ffi.new("hyb_rigid_body[]", max(nb, 1))
    for k, b in enumerate(bodies):
        b.to_cdata(c + k)
    msg = _msg()
    st = lib.hyb_rigid_body_evolve(nb, c, float(dt), int(steps), int(bool(interact)), msg)
    raise_for_status(st, ffi.string(msg).decode())
    return [RigidBody.from_cdata(c[k]) for k in range(nb)]
