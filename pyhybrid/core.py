"""Typed wrapper of the compiled collision core (csrc/hyb.h) through cffi.

Arrays cross the boundary as flat float64 / int32 buffers shared with numpy
(``ffi.from_buffer``); Python owns all memory; each core status becomes an exception of
:mod:`pyhybrid.errors`.  Higher-level code uses :func:`pyhybrid.collide`.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import raise_for_status
from .params import END_RULES, ContactParams

try:
    from ._hybcore import ffi, lib
except ImportError as exc:  # pragma: no cover - exercised only on a broken install
    raise ImportError(
        "pyhybrid's compiled core is not built: run `make test` (or `pip install -e .`) "
        "from the repository; it needs GSL (Debian: apt-get install libgsl-dev pkg-config)"
    ) from exc

SPRING_LEN = lib.HYB_SPRING_LEN
N_ENERGY = lib.HYB_N_ENERGY
ENERGY_NAMES = ("translational", "rotational", "hertz", "spring", "coulomb")
TRACE_COLUMNS = (
    "t",
    "E_trans",
    "E_rot",
    "E_hertz",
    "E_spring",
    "E_coulomb",
    "Px",
    "Py",
    "Pz",
    "Lx",
    "Ly",
    "Lz",
    "n_touching",
    "dt",
    "n_fragments",
    "T_max",
    "min_gap",
    "n_hot",
)
if len(TRACE_COLUMNS) != lib.HYB_TRACE_COLS:  # the names must follow csrc/hyb.h
    raise ImportError(f"trace columns {len(TRACE_COLUMNS)} != HYB_TRACE_COLS {lib.HYB_TRACE_COLS}")

Array = NDArray[np.float64]

#: collision modes of the core (csrc/hyb.h hyb_mode)
MODES = {"paper": lib.HYB_MODE_PAPER, "fast": lib.HYB_MODE_FAST}


def core_version() -> str:
    return ffi.string(lib.hyb_version()).decode()


def core_build_hash() -> str:
    """Hash of the C sources the loaded core was built from (stored in every output)."""
    return ffi.string(lib.hyb_build_hash()).decode()


def _source_hash() -> str | None:
    csrc = Path(__file__).resolve().parent.parent / "csrc"
    if not (csrc / "hyb.h").exists():
        return None
    files = sorted(list(csrc.glob("*.c")) + [csrc / n for n in ("hyb.h", "internal.h", "vec.h")])
    h = hashlib.sha256()
    for p in files:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


if (_src := _source_hash()) is not None and _src != core_build_hash():
    warnings.warn(
        "pyhybrid's compiled core is older than csrc/: rebuild with `make core`",
        RuntimeWarning,
        stacklevel=2,
    )


def params_struct(params: ContactParams, mode: str = "paper") -> Any:
    """A ``hyb_params`` struct holding ``params`` with the defaults of collision ``mode``
    (:meth:`ContactParams.resolved`; validated once more by the core)."""
    p = ffi.new("hyb_params *")
    for name, value in params.resolved(mode).as_dict().items():
        if name == "contact_time_exponent":
            p.tc_exponent = -float(value)
        elif name == "contact_time_coeff":
            p.tc_coeff = float(value)
        elif name == "end_rule":
            p.end_rule = END_RULES[str(value)]
        elif name == "fast_dt_factor":
            continue  # folded into dt_max by resolved()
        elif name == "steps_per_contact":
            p.steps_per_contact = float(value)
        elif isinstance(value, bool) or name in ("min_freeze_size", "fast_coulomb_every"):
            setattr(p, name, int(value))
        else:
            setattr(p, name, float(value))
    return p


def _dbuf(a: Array) -> Any:
    return ffi.from_buffer("double[]", a)


def _ibuf(a: NDArray[np.int32]) -> Any:
    return ffi.from_buffer("int[]", a)


def _f64(a: Any, shape: tuple[int, ...], name: str) -> Array:
    arr = np.ascontiguousarray(a, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    return arr


@dataclass
class State:
    """Particle state as the core sees it (natural units, physics.md section 0)."""

    pos: Array
    vel: Array
    omega: Array
    charge: Array
    pairs: NDArray[np.int32]
    springs: Array

    @classmethod
    def make(
        cls, pos: Any, vel: Any, omega: Any, charge: Any, pairs: Any = None, springs: Any = None
    ) -> State:
        p = np.ascontiguousarray(pos, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"positions must have shape (n, 3), got {p.shape}")
        n = p.shape[0]
        pr = np.zeros((0, 2), np.int32) if pairs is None else np.ascontiguousarray(pairs, np.int32)
        k = pr.shape[0] if pr.ndim == 2 else -1
        if pr.ndim != 2 or pr.shape[1] != 2:
            raise ValueError(f"pairs must have shape (k, 2), got {pr.shape}")
        sp = np.zeros((k, SPRING_LEN)) if springs is None else springs
        return cls(
            p,
            _f64(vel, (n, 3), "velocities"),
            _f64(omega, (n, 3), "angular velocities"),
            _f64(charge, (n,), "charges"),
            pr,
            _f64(sp, (k, SPRING_LEN), "springs"),
        )


def _state_args(params: ContactParams, state: State) -> list[Any]:
    """The leading arguments of hyb_forces / hyb_energies: parameters and the state arrays."""
    return [params_struct(params), state.pos.shape[0], _dbuf(state.pos), _dbuf(state.vel),
            _dbuf(state.omega), _dbuf(state.charge), state.pairs.shape[0], _ibuf(state.pairs),
            _dbuf(state.springs)]  # fmt: skip


def forces(params: ContactParams, state: State) -> tuple[Array, Array, Array]:
    """Forces, torques and C-SDS spring rates of a state (Coulomb + listed contact pairs)."""
    n, k = state.pos.shape[0], state.pairs.shape[0]
    F, T, ds = np.empty((n, 3)), np.empty((n, 3)), np.empty((k, SPRING_LEN))
    msg = ffi.new("char[]", lib.HYB_MSG_LEN)
    st = lib.hyb_forces(*_state_args(params, state), _dbuf(F), _dbuf(T), _dbuf(ds), msg)
    raise_for_status(st, ffi.string(msg).decode())
    return F, T, ds


def energies(params: ContactParams, state: State) -> dict[str, float]:
    """Energies of a state (physics.md section 5): kinetic, rotational, Hertz, springs, Coulomb."""
    e = np.empty(N_ENERGY)
    msg = ffi.new("char[]", lib.HYB_MSG_LEN)
    st = lib.hyb_energies(*_state_args(params, state), _dbuf(e), msg)
    raise_for_status(st, ffi.string(msg).decode())
    return dict(zip(ENERGY_NAMES, e.tolist(), strict=True))


def slider(k: float, gamma: float, f_c: float, xi: Any, v: Any) -> tuple[Array, Array]:
    """Reaction and C-SDS spring rate of one spring-dashpot-slider (physics.md section 3)."""
    x, vv = np.atleast_1d(np.asarray(xi, np.float64)), np.atleast_1d(np.asarray(v, np.float64))
    dim = x.shape[0]
    if dim not in (1, 3) or vv.shape != x.shape:
        raise ValueError("xi and v must both have 1 or 3 components")
    f, dx = np.empty(dim), np.empty(dim)
    lib.hyb_slider(k, gamma, f_c, dim, _dbuf(x), _dbuf(vv), _dbuf(f), _dbuf(dx))
    return f, dx


def slider_reset(k: float, gamma: float, f_c: float, xi: Any, v: Any) -> Array:
    """Luding's classic SDS reset of a spring (physics.md section 3)."""
    x = np.array(np.atleast_1d(xi), np.float64)
    vv = np.ascontiguousarray(np.atleast_1d(v), np.float64)
    if x.shape[0] not in (1, 3) or vv.shape != x.shape:
        raise ValueError("xi and v must both have 1 or 3 components")
    lib.hyb_slider_reset(k, gamma, f_c, x.shape[0], _dbuf(x), _dbuf(vv))
    return x


@dataclass
class RawResult:
    """Arrays and diagnostics of one hyb_collide call (global particle indices)."""

    pos: Array
    vel: Array
    omega: Array
    label: NDArray[np.int32]
    pairs: NDArray[np.int32]
    springs: Array
    stats: dict[str, Any]
    trace: Array
    trace_positions: Array | None = None


def collide_raw(
    params: ContactParams,
    a: State,
    b: State,
    v: float,
    impact_parameter: float,
    rot_a: Array,
    rot_b: Array,
    *,
    mode: str = "paper",
    max_steps: int = 0,
    trace_every: int = 0,
    trace_capacity: int = 100_000,
    trace_positions: bool = False,
) -> RawResult:
    """Call hyb_collide on two bodies (physics.md section 7).  With ``trace_positions``
    (and ``trace_every`` > 0) the particle positions of every trace row are kept as well
    (``trace_capacity`` x n x 3 doubles, allocated here once)."""
    n = a.pos.shape[0] + b.pos.shape[0]
    bodies = []
    for s in (a, b):
        body = ffi.new("hyb_body *")
        body.n = s.pos.shape[0]
        keep = [
            _dbuf(s.pos),
            _dbuf(s.vel),
            _dbuf(s.omega),
            _dbuf(s.charge),
            _ibuf(s.pairs),
            _dbuf(s.springs),
        ]
        body.pos, body.vel, body.omega, body.charge = keep[:4]
        body.n_contacts = s.pairs.shape[0]
        body.pairs, body.springs = keep[4], keep[5]
        bodies.append((body, keep))
    setup = ffi.new("hyb_setup *")
    setup.v, setup.b = float(v), float(impact_parameter)
    for k in range(9):
        setup.rot_a[k] = float(rot_a.flat[k])
        setup.rot_b[k] = float(rot_b.flat[k])
    setup.mode = MODES[mode]
    setup.max_steps = int(max_steps)
    trace = np.zeros((trace_capacity if trace_every > 0 else 0, len(TRACE_COLUMNS)))
    setup.trace_every = int(trace_every)
    setup.trace_capacity = trace.shape[0]
    setup.trace = _dbuf(trace) if trace_every > 0 else ffi.NULL
    xtrace = np.zeros((trace.shape[0], n, 3)) if trace_positions and trace_every > 0 else None
    setup.trace_pos = _dbuf(xtrace) if xtrace is not None else ffi.NULL
    cap = 6 * n + 64  # equal spheres with small overlaps touch at most 12 neighbours each
    pos, vel, omega = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    label = np.empty(n, np.int32)
    pairs, springs = np.empty((cap, 2), np.int32), np.empty((cap, SPRING_LEN))
    out = ffi.new("hyb_result *")
    out.pos, out.vel, out.omega = _dbuf(pos), _dbuf(vel), _dbuf(omega)
    out.label = _ibuf(label)
    out.contact_capacity = cap
    out.pairs, out.springs = _ibuf(pairs), _dbuf(springs)
    st = lib.hyb_collide(params_struct(params, mode), bodies[0][0], bodies[1][0], setup, out)
    raise_for_status(st, ffi.string(out.message).decode())
    nc = out.n_contacts
    stats: dict[str, Any] = {
        "steps": int(out.steps),
        "simulated_time": out.simulated_time,
        "first_contact_time": out.first_contact_time,
        "recede_time": out.recede_time,
        "d_init": out.d_init,
        "v_init": out.v_init,
        "n_fragments": int(out.n_fragments),
        "max_overlap": out.max_overlap,
        "dt_min": out.dt_min,
        "capped": int(out.capped),
        "resolved_steps": int(out.steps),
        "rigid_steps": int(out.rigid_steps),
        "n_freeze": int(out.n_freeze),
        "n_unfreeze": int(out.n_unfreeze),
        "rigid_time": out.rigid_time,
        "relax_time": out.relax_time,
        "wall_time_resolved": out.wall_dem,
        "wall_time_rigid": out.wall_rigid,
        "energies_initial": dict(zip(ENERGY_NAMES, list(out.energy_initial), strict=True)),
        "energies_final": dict(zip(ENERGY_NAMES, list(out.energy_final), strict=True)),
        "momentum_initial": np.array(list(out.momentum_initial)),
        "momentum_final": np.array(list(out.momentum_final)),
        "angular_momentum_initial": np.array(list(out.angmom_initial)),
        "angular_momentum_final": np.array(list(out.angmom_final)),
    }
    return RawResult(
        pos,
        vel,
        omega,
        label,
        pairs[:nc].copy(),
        springs[:nc].copy(),
        stats,
        trace[: out.n_trace].copy(),
        xtrace[: out.n_trace].copy() if xtrace is not None else None,
    )
