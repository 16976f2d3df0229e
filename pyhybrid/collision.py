"""One collision of two agglomerates (physics.md section 7) through the C core."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from . import core
from .agglomerate import Agglomerate
from .errors import NoCollision
from .kinetics import coulomb_cross_section
from .params import ContactParams

MODES = tuple(core.MODES)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random rotation matrix (normalised Gaussian quaternion)."""
    w, x, y, z = (qv := rng.standard_normal(4)) / np.linalg.norm(qv)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def max_impact_parameter(a: Agglomerate, b: Agglomerate, v: float) -> float:
    """b_max = sqrt(sigma_col / pi) with the Coulomb-focused cross-section (section 8) [d]."""
    m_red = a.size * b.size / (a.size + b.size)
    with np.errstate(over="ignore"):  # v**2 may overflow for absurd speeds: sigma -> geometric
        sigma = coulomb_cross_section(a.extent, b.extent, a.charge, b.charge, m_red, v)
    return math.sqrt(sigma / math.pi)


@dataclass
class CollisionResult:
    """Outcome of :func:`collide`.

    Attributes
    ----------
    fragments : list of Agglomerate
        The resulting agglomerates (connected components of the contact graph), each with
        ``position`` [d] and ``velocity`` [d/tau] of its CoM in the collision's CoM frame.
    stats : dict
        Diagnostics (natural units): ``steps``, ``simulated_time``, ``wall_time`` [s],
        ``first_contact_time`` (NaN if the bodies never touched), ``recede_time`` (t_r),
        ``impact_parameter``, ``v``, ``v_init``, ``d_init``, ``energy_initial``,
        ``energy_final``, ``energy_dissipated``, ``energies_initial`` / ``energies_final``
        (per kind), ``max_overlap``, ``dt_min``, ``capped`` (0, 1: t_cap, 2: max_steps),
        ``momentum_*`` and ``angular_momentum_*`` (3-vectors), ``mode``.
    trace : pandas.DataFrame or None
        Energies and momenta every ``trace_every`` steps, if requested.
    trace_positions : ndarray (rows, n_a + n_b, 3) or None
        Particle positions [d] (collision CoM frame, particles of a then b) at the rows of
        ``trace``, if requested; rows of the rigid phases of fast mode are not recorded.
    """

    fragments: list[Agglomerate]
    stats: dict[str, Any]
    trace: pd.DataFrame | None = field(default=None, repr=False)
    trace_positions: np.ndarray | None = field(default=None, repr=False)


def _rotations(rotations: Any) -> tuple[np.ndarray, np.ndarray]:
    try:
        ra, rb = (np.asarray(r, dtype=np.float64) for r in rotations)
    except (TypeError, ValueError) as exc:
        raise ValueError("rotations must be a pair of 3x3 rotation matrices") from exc
    for name, r in (("rotations[0]", ra), ("rotations[1]", rb)):
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise ValueError(f"{name} must be a finite 3x3 matrix")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) <= 0:
            raise ValueError(f"{name} is not a proper rotation matrix")
    return ra, rb


def _state(a: Agglomerate) -> core.State:
    return core.State(
        a.positions, a.velocities, a.angular_velocities, a.charges, a.contacts, a.springs
    )


def collide(
    a: Agglomerate,
    b: Agglomerate,
    v: float,
    *,
    rng: np.random.Generator | None = None,
    impact_parameter: float | None = None,
    rotations: Any = None,
    params: ContactParams | None = None,
    mode: str = "paper",
    trace_every: int = 0,
    max_steps: int = 0,
    trace_positions: bool = False,
    trace_capacity: int = 100_000,
) -> CollisionResult:
    """Simulate one collision of ``a`` and ``b`` with the resolved DEM (physics.md section 7).

    Parameters
    ----------
    a, b : Agglomerate
        The colliding agglomerates (same charge magnitude q).
    v : float
        Free relative speed at infinite separation [d/tau] (section 8: the rms v_ij).
    rng : numpy.random.Generator, optional
        Source of the impact parameter (b = b_max sqrt(u)) and of the two orientations.
    impact_parameter : float, optional
        Asymptotic impact parameter [d]; overrides the draw.  Default without rng: 0.
    rotations : pair of 3x3 arrays, optional
        Orientations of a and b; overrides the draw.  Default without rng: identities.
    params : ContactParams
        Contact laws and integration settings (Table 1 defaults).
    mode : {"paper"}
        "paper": the paper's resolved DEM throughout.
    trace_every, max_steps : int
        Record energies and momenta every this many steps; stop after this many steps.
    trace_positions : bool
        Also record the particle positions at every trace row (for pictures of the
        collision, :mod:`pyhybrid.render`); needs ``trace_every`` > 0.
    trace_capacity : int
        Trace rows kept at most (later rows are dropped).

    Raises
    ------
    NoCollision
        The pair cannot collide (Coulomb barrier before d_init, or zero cross-section when
        the impact parameter is drawn).
    ValueError
        Invalid arguments (the message names them).
    """
    params = params or ContactParams()
    if not isinstance(a, Agglomerate) or not isinstance(b, Agglomerate):
        raise ValueError("a and b must be Agglomerate instances")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if a.q != b.q:
        raise ValueError(f"a and b must share the charge magnitude q, got {a.q} and {b.q}")
    v = float(v)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"v must be finite and >= 0, got {v!r}")
    for name, val in (("trace_every", trace_every), ("max_steps", max_steps),
                      ("trace_capacity", trace_capacity)):  # fmt: skip
        if not isinstance(val, (int, np.integer)) or val < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {val!r}")
    if trace_every > 0 and trace_capacity < 1:
        raise ValueError(f"trace_capacity must be >= 1 with a trace, got {trace_capacity!r}")
    if trace_positions and trace_every == 0:
        raise ValueError("trace_positions needs trace_every > 0 (the rows it records)")
    if impact_parameter is None:
        if rng is None:
            impact_parameter = 0.0
        else:
            b_max = max_impact_parameter(a, b, v)
            if b_max <= 0:
                raise NoCollision(f"zero cross-section for charges {a.charge}, {b.charge} at v={v}")
            impact_parameter = b_max * math.sqrt(rng.random())
    impact_parameter = float(impact_parameter)
    if not math.isfinite(impact_parameter) or impact_parameter < 0:
        raise ValueError(f"impact_parameter must be finite and >= 0, got {impact_parameter!r}")
    if rotations is not None:
        rot_a, rot_b = _rotations(rotations)
    elif rng is not None:
        rot_a, rot_b = random_rotation(rng), random_rotation(rng)
    else:
        rot_a = rot_b = np.eye(3)

    t0 = time.perf_counter()
    raw = core.collide_raw(
        params,
        _state(a),
        _state(b),
        v,
        impact_parameter,
        rot_a,
        rot_b,
        mode=mode,
        max_steps=max_steps,
        trace_every=trace_every,
        trace_capacity=int(trace_capacity),
        trace_positions=bool(trace_positions),
    )
    wall = time.perf_counter() - t0

    signs = np.concatenate([a.signs, b.signs])
    fragments = []
    for f in range(raw.stats["n_fragments"]):
        idx = np.flatnonzero(raw.label == f)
        local = np.full(raw.label.shape[0], -1, np.int32)
        local[idx] = np.arange(idx.size, dtype=np.int32)
        mine = raw.label[raw.pairs[:, 0]] == f
        frag = Agglomerate(
            raw.pos[idx],
            signs[idx],
            a.q,
            raw.vel[idx],
            raw.omega[idx],
            local[raw.pairs[mine]],
            raw.springs[mine],
        )
        frag.position = raw.pos[idx].mean(axis=0)
        frag.velocity = raw.vel[idx].mean(axis=0)
        fragments.append(frag)

    stats = raw.stats
    e0, e1 = sum(stats["energies_initial"].values()), sum(stats["energies_final"].values())
    stats.update(
        wall_time=wall,
        impact_parameter=impact_parameter,
        v=v,
        energy_initial=e0,
        energy_final=e1,
        energy_dissipated=e0 - e1,
        mode=mode,
    )
    trace = pd.DataFrame(raw.trace, columns=core.TRACE_COLUMNS) if trace_every else None
    return CollisionResult(fragments, stats, trace, raw.trace_positions)
