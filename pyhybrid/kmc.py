"""Kinetic Monte Carlo population stepper (physics.md section 8).

A :class:`Population` holds the agglomerates of one representative volume, the symmetric
matrix of pair rates Gamma_ij = v_ij sigma_ij / V and one ``numpy.random.Generator`` that
supplies every random number of the population.  One KMC event:

1. total rate Gamma = sum over unordered pairs; Gamma = 0 leaves the population unchanged
   until the end time (logged);
2. waiting time dt ~ Exponential(mean 1/Gamma);
3. pair (i, j) with probability Gamma_ij / Gamma;
4. collision through a pluggable backend (``dem``: :func:`pyhybrid.collide`; ``merge``:
   perfect sticking); the fragments (each in its own CoM frame) replace the parents; a
   :class:`~pyhybrid.NoCollision` is recorded as a non-event; every event is classified
   (miss, sticking, bouncing, mass transfer, erosion, fragmentation: :mod:`pyhybrid.outcomes`)
   and the classes are counted;
5. rates of the new agglomerates only are computed (O(N_A) rate evaluations);
6. topping up (Liffman 1992): when N_A <= N_A,init / 2 every agglomerate is duplicated,
   N and V double and all rates are recomputed.

:func:`evolve` runs one population of a configuration to its end time, with checkpoints
(atomic, every K events or S seconds) from which a rerun of the same command resumes; the
resumed result is bitwise identical to an uninterrupted run except for wall-clock timings,
because the checkpoint stores the generator state, the agglomerates bit for bit, and the
rate matrix with the properties it was computed from (nothing is recomputed on resume).

Time is kept in tau internally (physics.md section 0); years appear only at the interfaces
(1 yr = 1.33e10 tau = t_L, Table 1).
"""

from __future__ import annotations

import contextlib
import copy
import json
import logging
import math
import signal
import threading
import time as _time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import h5py
import numpy as np
from numpy.typing import NDArray

from . import io as hio
from .agglomerate import Agglomerate, dimer
from .collision import CollisionResult, collide, random_rotation
from .config import KMCConfig, charge_key
from .errors import HybridError, NoCollision
from .kinetics import (
    GasParams,
    aerodynamic_radius,
    coulomb_cross_section,
    cross_section_radius,
    draw_collision_speed,
    maxwell_collision_flux,
    pair_rates,
    relative_velocity,
    representative_volume,
    stokes_number,
    stopping_time,
)
from .outcomes import CLASSES, class_counts, classify, format_counts, touched_flag
from .params import YEAR_TAU, ContactParams
from .structure import SNAPSHOT_COLUMNS, snapshot_columns

__all__ = [
    "YEAR_TAU",
    "ConstantKernel",
    "DemBackend",
    "Interrupted",
    "KMCError",
    "MergeBackend",
    "Outcome",
    "PhysicalKernel",
    "Population",
    "checkpoint_path",
    "evolve",
    "make_backend",
    "make_kernel",
    "merge_agglomerates",
    "population_rng",
    "population_seed",
]

log = logging.getLogger(__name__)

#: One year (the orbital period t_L of Table 1) in tau.

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class KMCError(HybridError):
    """The KMC cannot proceed (e.g. an infinite pair rate or a backend losing mass)."""


class Interrupted(HybridError):
    """:func:`evolve` stopped on SIGINT / SIGTERM after writing a checkpoint; rerunning the
    same command resumes.  ``signum`` is the signal number."""

    def __init__(self, signum: int, message: str) -> None:
        super().__init__(message)
        self.signum = signum


# --------------------------------------------------------------------------------------------
# seeding (architecture.md, Determinism)
# --------------------------------------------------------------------------------------------


def population_seed(seed: int, charge: float, index: int) -> np.random.SeedSequence:
    """SeedSequence of population ``index`` of charge factor ``charge``:
    entropy ``[seed, round(1000 charge), index]``."""
    for name, v in (("seed", seed), ("index", index)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
    key = charge_key(charge)
    if key < 0:
        raise ValueError(f"charge must be >= 0, got {charge!r}")
    return np.random.SeedSequence([int(seed), key, int(index)])


def population_rng(seed: int, charge: float, index: int) -> np.random.Generator:
    """The one Generator (PCG64) of a population, see :func:`population_seed`."""
    return np.random.Generator(np.random.PCG64(population_seed(seed, charge, index)))


# --------------------------------------------------------------------------------------------
# per-agglomerate properties and rate kernels (physics.md sections 1 and 8)
# --------------------------------------------------------------------------------------------


@dataclass
class Props:
    """Properties the rates depend on, one entry per agglomerate (struct of arrays).

    Attributes
    ----------
    size : int array, mass M [m]
    charge : total charge Q [q_ref]
    extent : maximal extent rho [d] (section 1)
    rg : aerodynamic radius [d]: the radius of gyration r_g of section 1 by default
    st : Stokes number St = tau_s / t_L (section 8)
    """

    size: IntArray
    charge: FloatArray
    extent: FloatArray
    rg: FloatArray
    st: FloatArray

    NAMES = ("size", "charge", "extent", "rg", "st")

    @classmethod
    def of(cls, aggs: Sequence[Agglomerate], gas: GasParams) -> Props:
        """Properties of ``aggs`` (stopping time from the aerodynamic radius of
        ``gas.aerodynamic_radius``, section 8)."""
        size = np.array([a.size for a in aggs], np.int64)
        reading = gas.aerodynamic_radius
        rg = np.array([a.gyration_radius if reading == "spheres"
                       else aerodynamic_radius(a.positions, reading) for a in aggs],
                      np.float64)  # fmt: skip
        st = (np.asarray(stokes_number(stopping_time(size.astype(np.float64), rg, gas), gas),
                         np.float64).reshape(size.shape)
              if size.size else np.zeros(0))  # fmt: skip
        return cls(size, np.array([a.charge for a in aggs], np.float64),
                   np.array([a.extent for a in aggs], np.float64), rg, st)  # fmt: skip

    def take(self, idx: Any) -> Props:
        """Entries ``idx`` (copies)."""
        return Props(*(np.asarray(getattr(self, n)[idx]).copy() for n in self.NAMES))

    def __len__(self) -> int:
        return int(self.size.shape[0])


class Kernel(Protocol):
    """Pair-rate model: ``rates(a, b, volume)`` is the (len(a), len(b)) matrix Gamma_ij
    [1/tau]; ``speed(a, b)`` the rms relative speeds v_ij [d/tau] (NaN if undefined);
    ``draw_speed(a, b, rng)`` the free speed of one collision of the single agglomerates
    ``a`` and ``b`` [d/tau]."""

    name: str

    def rates(self, a: Props, b: Props, volume: float) -> FloatArray: ...

    def speed(self, a: Props, b: Props) -> FloatArray: ...

    def draw_speed(self, a: Props, b: Props, rng: np.random.Generator) -> float: ...


@dataclass(frozen=True)
class PhysicalKernel:
    """Rates of physics.md section 8: Ormel & Cuzzi (2007) v_ij from the Stokes numbers,
    Coulomb-focused cross-section (rho = extent, Q = charge, m_red from sizes).

    ``cross_section_extent``: the radii rho of the cross-section (:func:`cross_section_radius`,
    ``"surface"`` by default).  ``collision_speed`` ``"rms"`` (default): every collision of a
    pair at its rms speed dv, Gamma_ij = dv sigma(dv) / V.  ``"maxwell"``: the speed of each
    collision drawn from the collision-weighted Maxwellian whose rms is dv
    (:func:`draw_collision_speed`), Gamma_ij = <v sigma(v)> / V
    (:func:`maxwell_collision_flux`)."""

    gas: GasParams = field(default_factory=GasParams)
    model: str = "oc07_intermediate"
    collision_speed: str = "rms"
    cross_section_extent: str = "surface"
    name: str = "physical"

    def _radii(self, p: Props) -> FloatArray:
        return cross_section_radius(p.extent, self.cross_section_extent)

    def speed(self, a: Props, b: Props) -> FloatArray:
        v = relative_velocity(a.st[:, None], b.st[None, :], self.gas, self.model)
        return np.asarray(v, np.float64)

    def rates(self, a: Props, b: Props, volume: float) -> FloatArray:
        v = self.speed(a, b)
        ma, mb = a.size[:, None].astype(np.float64), b.size[None, :].astype(np.float64)
        m_red = ma * mb / (ma + mb)
        args = (self._radii(a)[:, None], self._radii(b)[None, :], a.charge[:, None],
                b.charge[None, :], m_red)  # fmt: skip
        if self.collision_speed == "maxwell":
            flux = np.asarray(maxwell_collision_flux(v, *args), np.float64)
            return (flux / volume).reshape(len(a), len(b))
        sigma = coulomb_cross_section(*args, v)
        return np.asarray(pair_rates(v, sigma, volume), np.float64).reshape(len(a), len(b))

    def draw_speed(self, a: Props, b: Props, rng: np.random.Generator) -> float:
        v = float(self.speed(a, b)[0, 0])
        if self.collision_speed != "maxwell" or not v > 0.0:
            return v
        m_red = float(a.size[0] * b.size[0] / (a.size[0] + b.size[0]))
        return draw_collision_speed(v, float(self._radii(a)[0]), float(self._radii(b)[0]),
                                    float(a.charge[0]), float(b.charge[0]), m_red, rng)  # fmt: skip


@dataclass(frozen=True)
class ConstantKernel:
    """Constant kernel: Gamma_ij = K / V for every unordered pair, independent of sizes
    (physics.md section 10).  ``K`` in d^3/tau."""

    K: float = 1.0
    name: str = "constant"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.K) and self.K > 0):
            raise ValueError(f"constant kernel K must be finite and > 0, got {self.K!r}")

    def speed(self, a: Props, b: Props) -> FloatArray:
        return np.full((len(a), len(b)), np.nan)

    def rates(self, a: Props, b: Props, volume: float) -> FloatArray:
        return np.full((len(a), len(b)), self.K / volume)

    def draw_speed(self, a: Props, b: Props, rng: np.random.Generator) -> float:
        return math.nan


# --------------------------------------------------------------------------------------------
# collision backends
# --------------------------------------------------------------------------------------------


@dataclass
class Outcome:
    """Result of a backend: the agglomerates replacing the pair (each in its own CoM frame)
    and diagnostics (keys of :data:`pyhybrid.io.EVENT_COLUMNS` where available, and
    ``first_contact_time`` [tau], NaN if the bodies never touched, for the event's
    ``touched`` flag and outcome class; without it the flag is -1, unknown)."""

    fragments: list[Agglomerate]
    stats: dict[str, Any]


class Backend(Protocol):
    """Collision model: ``backend(a, b, v, rng)`` -> :class:`Outcome`; may raise
    :class:`~pyhybrid.NoCollision`.  It must draw random numbers from ``rng`` only."""

    name: str

    def __call__(self, a: Agglomerate, b: Agglomerate, v: float,
                 rng: np.random.Generator) -> Outcome: ...  # fmt: skip


@dataclass(frozen=True)
class DemBackend:
    """Collision by the DEM core, :func:`pyhybrid.collide` (physics.md section 7)."""

    params: ContactParams = field(default_factory=ContactParams)
    mode: str = "paper"
    cross_section_extent: str = "surface"
    name: str = "dem"

    def run(self, a: Agglomerate, b: Agglomerate, v: float, rng: np.random.Generator, *,
            trace_every: int = 0) -> CollisionResult:  # fmt: skip
        """The collision itself, with the energy trace every ``trace_every`` steps if asked
        (the trace does not change the collision)."""
        b_imp = None
        if self.cross_section_extent != "surface":
            # b = b_max sqrt(u) with the kernel's cross-section (section 7), drawn before the
            # orientations as collide draws it
            rho = cross_section_radius([a.extent, b.extent], self.cross_section_extent)
            m_red = a.size * b.size / (a.size + b.size)
            with np.errstate(over="ignore"):
                sigma = float(coulomb_cross_section(rho[0], rho[1], a.charge, b.charge, m_red, v))
            if not sigma > 0.0:
                raise NoCollision(f"zero cross-section for charges {a.charge}, {b.charge} at v={v}")
            b_imp = math.sqrt(sigma / math.pi) * math.sqrt(rng.random())
        return collide(a, b, v, rng=rng, impact_parameter=b_imp, params=self.params,
                       mode=self.mode, trace_every=trace_every)  # fmt: skip

    def __call__(self, a: Agglomerate, b: Agglomerate, v: float,
                 rng: np.random.Generator) -> Outcome:  # fmt: skip
        res = self.run(a, b, v, rng)
        return Outcome(res.fragments, res.stats)


def merge_agglomerates(a: Agglomerate, b: Agglomerate, rng: np.random.Generator) -> Agglomerate:
    """Perfect sticking without DEM: ``b`` approaches ``a`` head-on (CoM line) along a
    uniformly random direction and sticks where the first particle pair touches (a contact
    with zero springs is added); if that line misses every particle, ``b`` is placed at CoM
    distance rho_a + rho_b, which cannot overlap.  Internal state of both is kept."""
    u = rng.standard_normal(3)
    u /= np.linalg.norm(u)
    w = b.positions[None, :, :] - a.positions[:, None, :]  # (Ma, Mb, 3)
    wu = w @ u
    disc = wu**2 - np.einsum("klc,klc->kl", w, w) + 1.0
    extra = np.zeros((0, 2), np.int32)
    if np.any(disc >= 0):
        root = np.where(disc >= 0, -wu + np.sqrt(np.maximum(disc, 0.0)), -np.inf)
        k, l_ = np.unravel_index(int(np.argmax(root)), root.shape)
        dist = float(root[k, l_])
        extra = np.array([[k, a.size + l_]], np.int32)
    else:
        dist = a.extent + b.extent
    contacts = np.concatenate([a.contacts, b.contacts + a.size, extra]).astype(np.int32)
    springs = np.concatenate([a.springs, b.springs, np.zeros((extra.shape[0], a.springs.shape[1]))])
    return Agglomerate(np.concatenate([a.positions, b.positions + dist * u]),
                       np.concatenate([a.signs, b.signs]), a.q,
                       np.concatenate([a.velocities, b.velocities]),
                       np.concatenate([a.angular_velocities, b.angular_velocities]),
                       contacts, springs)  # fmt: skip


@dataclass(frozen=True)
class MergeBackend:
    """Perfect sticking: one agglomerate of the union (:func:`merge_agglomerates`)."""

    name: str = "merge"

    def __call__(self, a: Agglomerate, b: Agglomerate, v: float,
                 rng: np.random.Generator) -> Outcome:  # fmt: skip
        t0 = _time.perf_counter()
        merged = merge_agglomerates(a, b, rng)
        return Outcome([merged], {"wall_time": _time.perf_counter() - t0, "steps": 0,
                                  "simulated_time": 0.0, "first_contact_time": 0.0})  # fmt: skip


def make_kernel(config: KMCConfig) -> Kernel:
    """The rate kernel a configuration selects (``kernel``, ``relative_velocity``,
    ``collision_speed``, ``gas``)."""
    if config.kernel == "constant":
        return ConstantKernel(config.constant_kernel)
    return PhysicalKernel(config.gas, config.relative_velocity, config.collision_speed,
                          config.cross_section_extent)


def make_backend(config: KMCConfig) -> Backend:
    """The collision backend a configuration selects (``backend``, ``contact``,
    ``collision_mode``)."""
    if config.backend == "merge":
        return MergeBackend()
    return DemBackend(config.contact, config.collision_mode, config.cross_section_extent)


# --------------------------------------------------------------------------------------------
# event log
# --------------------------------------------------------------------------------------------


class EventLog:
    """Event table in memory, column lists in the order of :data:`pyhybrid.io.EVENT_COLUMNS`,
    plus the outcome sizes of every event and the running count of every outcome class
    (:attr:`class_counts`, by name, :mod:`pyhybrid.outcomes`)."""

    def __init__(self) -> None:
        self.columns: dict[str, list[Any]] = {name: [] for name in hio.EVENT_COLUMNS}
        self.outcomes: list[IntArray] = []
        self.class_counts: dict[str, int] = dict.fromkeys(CLASSES.values(), 0)

    def __len__(self) -> int:
        return len(self.outcomes)

    def append(self, row: dict[str, Any], outcome: IntArray) -> None:
        for name, col in self.columns.items():
            col.append(row[name])
        self.outcomes.append(outcome)
        self.class_counts[CLASSES[int(row["outcome_class"])]] += 1

    def arrays(self) -> dict[str, NDArray[Any]]:
        return {name: np.asarray(col, dtype=hio.EVENT_COLUMNS[name][0])
                for name, col in self.columns.items()}  # fmt: skip

    def write(self, group: h5py.Group) -> None:
        hio.write_events(group, self.arrays(), self.outcomes)

    @classmethod
    def read(cls, group: h5py.Group) -> EventLog:
        cols, flat, off = hio.read_events(group)
        out = cls()
        out.columns = {name: cols[name].tolist() for name in hio.EVENT_COLUMNS}
        out.outcomes = [flat[off[k] : off[k + 1]].copy() for k in range(off.shape[0] - 1)]
        out.class_counts = class_counts(cols["outcome_class"])
        return out


# --------------------------------------------------------------------------------------------
# the population
# --------------------------------------------------------------------------------------------


def _pick(weights: FloatArray, u: float) -> int:
    """Index k with probability weights[k] / sum(weights) for a uniform u in [0, 1)."""
    cum = np.cumsum(weights)
    k = int(np.searchsorted(cum, u * cum[-1], side="right"))
    if k >= weights.shape[0]:  # u * total rounded up to the total
        k = int(np.flatnonzero(weights > 0)[-1])
    return k


class Population:
    """Agglomerates of one representative volume with their pair rates (physics.md
    section 8).

    Parameters
    ----------
    agglomerates : sequence of Agglomerate
        Initial agglomerates (each in its own CoM frame); N = total number of particles.
    rng : numpy.random.Generator
        The population's only source of random numbers.
    kernel : Kernel
        Pair-rate model (:class:`PhysicalKernel` or :class:`ConstantKernel`).
    backend : Backend
        Collision model (:class:`DemBackend`, :class:`MergeBackend` or any callable with the
        :class:`Backend` signature).
    gas : GasParams
        Gas parameters (V = beta N m / rho_g and the stopping times).
    n_init : int, optional
        N_A,init for topping up; default ``len(agglomerates)``.
    top_up : bool
        Topping up when N_A <= N_A,init / 2 (Liffman 1992).
    output_times_tau : sequence of float
        Times [tau] at which the size list is recorded in :attr:`snapshots`.
    props : Props, optional
        Precomputed properties of ``agglomerates`` (default: computed from them).

    Attributes
    ----------
    agglomerates : list of Agglomerate
    time : float, current time [tau]
    n_particles : int, N
    volume : float, V [d^3]
    events : EventLog
    snapshots : list of (time [tau], sizes) pairs recorded so far
    snapshot_structure : list of dict
        The structure of the agglomerates at each snapshot
        (:func:`pyhybrid.structure.snapshot_columns`, population order)
    initial_sizes : int array
    """

    def __init__(self, agglomerates: Sequence[Agglomerate], *, rng: np.random.Generator,
                 kernel: Kernel, backend: Backend, gas: GasParams | None = None,
                 n_init: int | None = None, top_up: bool = True,
                 output_times_tau: Sequence[float] = (), props: Props | None = None,
                 ) -> None:  # fmt: skip
        if not agglomerates:
            raise ValueError("a population needs at least one agglomerate")
        qs = {a.q for a in agglomerates}
        if len(qs) != 1:
            raise ValueError(f"all agglomerates must share the charge magnitude q, got {qs}")
        self.rng = rng
        self.kernel = kernel
        self.backend = backend
        self.gas = gas or GasParams()
        self.top_up = bool(top_up)
        self.n_init = int(n_init if n_init is not None else len(agglomerates))
        if self.n_init < 2:
            raise ValueError(f"n_init must be >= 2, got {self.n_init}")
        out = np.asarray(output_times_tau, np.float64)
        if out.ndim != 1 or np.any(np.diff(out) <= 0) or np.any(out < 0):
            raise ValueError("output_times_tau must be strictly increasing times >= 0")
        self.output_times_tau = out
        self.agglomerates: list[Agglomerate] = list(agglomerates)
        self.initial_sizes = np.array([a.size for a in self.agglomerates], np.int64)
        self.n_particles = int(self.initial_sizes.sum())
        self.volume = float(representative_volume(self.n_particles, self.gas))
        self.time = 0.0
        self.events = EventLog()
        self.snapshots: list[tuple[float, IntArray]] = []
        self.snapshot_structure: list[dict[str, FloatArray]] = []
        self.n_top_ups = 0
        self.gamma_zero_time: float | None = None
        self._props = (
            props.take(slice(None)) if props is not None else Props.of(self.agglomerates, self.gas)
        )
        if len(self._props) != len(self.agglomerates):
            raise ValueError(f"props has {len(self._props)} entries for "
                             f"{len(self.agglomerates)} agglomerates")  # fmt: skip
        self._rates = np.zeros((0, 0))
        self._recompute_all()

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def initial(cls, n_dimers: int, q: float, *, rng: np.random.Generator, kernel: Kernel,
                backend: Backend, gas: GasParams | None = None,
                contact: ContactParams | None = None, top_up: bool = True,
                output_times_tau: Sequence[float] = ()) -> Population:  # fmt: skip
        """N_A,init neutral dimers (one +q, one -q particle at the static overlap, springs
        zero, at rest) in uniformly random orientations drawn from ``rng`` (section 8)."""
        if isinstance(n_dimers, bool) or not isinstance(n_dimers, (int, np.integer)) \
                or n_dimers < 2:  # fmt: skip
            raise ValueError(f"n_dimers must be an integer >= 2, got {n_dimers!r}")
        base = dimer(q, contact)
        aggs = [base.rotated(random_rotation(rng)) for _ in range(int(n_dimers))]
        # The properties are those of the unrotated dimer for all of them: rotation leaves
        # them unchanged, and round-off must not make identical dimers differ (with
        # oc07_full their relative velocity is exactly zero, section 8).
        props = Props.of([base], gas or GasParams()).take(np.zeros(len(aggs), np.int64))
        return cls(aggs, rng=rng, kernel=kernel, backend=backend, gas=gas, n_init=int(n_dimers),
                   top_up=top_up, output_times_tau=output_times_tau, props=props)  # fmt: skip

    # -- rates ---------------------------------------------------------------------------
    @property
    def n_agglomerates(self) -> int:
        """N_A."""
        return len(self.agglomerates)

    @property
    def mean_size(self) -> float:
        """<M> = N / N_A [particles]."""
        return self.n_particles / self.n_agglomerates

    @property
    def sizes(self) -> IntArray:
        """Sizes of the agglomerates in population order."""
        return self._props.size.copy()

    @property
    def rates(self) -> FloatArray:
        """The symmetric pair-rate matrix Gamma_ij [1/tau] (zero diagonal; a copy)."""
        n = self.n_agglomerates
        return self._rates[:n, :n].copy()

    def total_rate(self) -> float:
        """Gamma = sum over unordered pairs of Gamma_ij [1/tau]."""
        n = self.n_agglomerates
        return 0.5 * float(self._rates[:n, :n].sum())

    def brute_force_rates(self) -> FloatArray:
        """All pair rates recomputed from the agglomerates themselves (for checks)."""
        p = Props.of(self.agglomerates, self.gas)
        r = self.kernel.rates(p, p, self.volume)
        np.fill_diagonal(r, 0.0)
        return r

    def _checked(self, rows: FloatArray, what: str) -> FloatArray:
        if not np.all(np.isfinite(rows)) or np.any(rows < 0):
            raise KMCError(
                f"{what}: a pair rate is infinite, NaN or negative (v_ij = 0 between "
                "oppositely charged agglomerates gives an infinite Coulomb-focused rate; "
                "physics.md section 8)"
            )
        return rows

    def _ensure_capacity(self, n: int) -> None:
        cap = self._rates.shape[0]
        if n > cap:
            new = np.zeros((max(n, 2 * cap, 16),) * 2)
            new[:cap, :cap] = self._rates
            self._rates = new

    def _recompute_all(self) -> None:
        """Brute-force rate matrix of the current state (start and topping up)."""
        n = self.n_agglomerates
        self._rates = np.zeros((0, 0))
        self._ensure_capacity(n)
        full = self._checked(self.kernel.rates(self._props, self._props, self.volume),
                             "initial rates")  # fmt: skip
        np.fill_diagonal(full, 0.0)
        self._rates[:n, :n] = full

    def _update_rows(self, slots: Sequence[int]) -> None:
        """Rates of the agglomerates in ``slots`` with all others (O(N_A) per slot)."""
        n = self.n_agglomerates
        idx = np.asarray(slots, np.int64)
        rows = self._checked(self.kernel.rates(self._props.take(idx), self._props, self.volume),
                             f"rates of new agglomerates {idx.tolist()}")  # fmt: skip
        rows[np.arange(idx.size), idx] = 0.0
        self._rates[idx, :n] = rows
        self._rates[:n, idx] = rows.T

    def _move(self, src: int, dst: int) -> None:
        """Move agglomerate ``src`` (the last one) into slot ``dst`` with its rates."""
        self.agglomerates[dst] = self.agglomerates[src]
        for name in Props.NAMES:
            getattr(self._props, name)[dst] = getattr(self._props, name)[src]
        n = src + 1
        self._rates[dst, :n] = self._rates[src, :n]
        self._rates[:n, dst] = self._rates[:n, src]
        self._rates[dst, dst] = 0.0

    # -- structural changes ------------------------------------------------------------------
    def _replace(self, i: int, j: int, fragments: list[Agglomerate]) -> None:
        """Fragments replace the parents i < j: the first goes to slot i, the second to
        slot j, the rest are appended; with a single fragment the last agglomerate moves
        into slot j.  Then the rows of the new agglomerates are computed."""
        props = Props.of(fragments, self.gas)
        n = self.n_agglomerates
        if len(fragments) == 1:
            last = n - 1
            if j != last:
                self._move(last, j)
            self.agglomerates.pop()
            self._props = self._props.take(slice(0, last))
            slots = [i]
        else:
            extra = len(fragments) - 2
            slots = [i, j, *range(n, n + extra)]
            self.agglomerates.extend([None] * extra)  # type: ignore[list-item]
            self._props = Props(*(np.concatenate([getattr(self._props, k),
                                                  np.zeros(extra, getattr(self._props, k).dtype)])
                                  for k in Props.NAMES))  # fmt: skip
            self._ensure_capacity(n + extra)
        for s, frag, k in zip(slots, fragments, range(len(fragments)), strict=True):
            self.agglomerates[s] = frag
            for name in Props.NAMES:
                getattr(self._props, name)[s] = getattr(props, name)[k]
        self._update_rows(slots)

    def duplicate(self) -> None:
        """Topping up (Liffman 1992): every agglomerate duplicated, N and V doubled, all
        rates recomputed (each agglomerate-copy pair is a valid pair)."""
        self.agglomerates = self.agglomerates + [copy.deepcopy(a) for a in self.agglomerates]
        self._props = Props(*(np.concatenate([getattr(self._props, k)] * 2) for k in Props.NAMES))
        self.n_particles *= 2
        self.volume = float(representative_volume(self.n_particles, self.gas))
        self.n_top_ups += 1
        self._recompute_all()

    def _maybe_top_up(self) -> int:
        done = 0
        while self.top_up and 2 * self.n_agglomerates <= self.n_init:
            self.duplicate()
            done += 1
            log.info(
                "topping up at t = %.4g yr: N_A = %d, N = %d, V = %.4g d^3",
                self.time / YEAR_TAU,
                self.n_agglomerates,
                self.n_particles,
                self.volume,
            )
        return done

    # -- snapshots ---------------------------------------------------------------------------
    def _record_snapshots(self, until: float, inclusive: bool) -> None:
        """Record the current sizes at every pending output time < until (<= if inclusive)."""
        k = len(self.snapshots)
        structure = None  # the same state for every pending output time: computed once
        while k < self.output_times_tau.shape[0]:
            t = float(self.output_times_tau[k])
            if t > until or (t == until and not inclusive):
                break
            self.snapshots.append((t, self.sizes))
            if structure is None:
                structure = snapshot_columns(self.agglomerates)
            self.snapshot_structure.append(structure)
            k += 1

    # -- one event -------------------------------------------------------------------------
    def step(self, t_end: float) -> bool:
        """Advance by one KMC event, or to ``t_end`` [tau] if the next event would come
        later (or Gamma = 0).  Returns True if an event happened."""
        if self.time >= t_end:
            return False
        n = self.n_agglomerates
        rows = self._rates[:n, :n].sum(axis=1)
        total2 = float(np.cumsum(rows)[-1]) if n else 0.0
        gamma = 0.5 * total2
        if gamma == 0.0:
            if self.gamma_zero_time is None:
                self.gamma_zero_time = self.time
                log.warning(
                    "total collision rate is zero at t = %.4g yr (N_A = %d): the "
                    "population stays as it is until t_end",
                    self.time / YEAR_TAU,
                    n,
                )
            self._finish(t_end)
            return False
        t_new = self.time + float(self.rng.exponential(1.0 / gamma))
        if t_new > t_end:
            self._finish(t_end)
            return False
        self._record_snapshots(t_new, inclusive=False)
        self.time = t_new
        i = _pick(rows, float(self.rng.random()))
        j = _pick(self._rates[i, :n], float(self.rng.random()))
        i, j = min(i, j), max(i, j)
        self._collide(i, j, gamma)
        return True

    def _finish(self, t_end: float) -> None:
        self._record_snapshots(t_end, inclusive=True)
        self.time = t_end

    def _collide(self, i: int, j: int, gamma: float) -> None:
        a, b = self.agglomerates[i], self.agglomerates[j]
        v = self.kernel.draw_speed(self._props.take([i]), self._props.take([j]), self.rng)
        try:
            out = self.backend(a, b, v, self.rng)
        except NoCollision as exc:
            log.info(
                "no collision at t = %.4g yr between agglomerates %d (M = %d) and %d (M = %d): %s",
                self.time / YEAR_TAU,
                i,
                a.size,
                j,
                b.size,
                exc,
            )
            self._log_event(i, j, a, b, v, gamma, {}, [a.size, b.size], status=1, topped=0)
            return
        frags = list(out.fragments)
        if not frags or sum(f.size for f in frags) != a.size + b.size:
            sizes = [f.size for f in frags]
            raise KMCError(f"backend {self.backend.name!r} returned fragments of sizes {sizes} "
                           f"for parents {a.size} + {b.size}")  # fmt: skip
        for f in frags:  # each fragment lives in its own CoM frame from now on
            f.position = None
            f.velocity = None
        self._replace(i, j, frags)
        topped = self._maybe_top_up()
        self._log_event(i, j, a, b, v, gamma, out.stats, [f.size for f in frags], 0, topped)

    def _log_event(self, i: int, j: int, a: Agglomerate, b: Agglomerate, v: float,
                   gamma: float, stats: dict[str, Any], outcome: list[int], status: int,
                   topped: int) -> None:  # fmt: skip
        def stat(key: str, default: float) -> Any:
            val = stats.get(key, default)
            return default if val is None else val

        touched = 0 if status == 1 else touched_flag(stats)
        row = {
            "time_tau": self.time, "time_yr": self.time / YEAR_TAU, "i": i, "j": j,
            "size_i": a.size, "size_j": b.size, "n_outcome": len(outcome), "v": v,
            "impact_parameter": float(stat("impact_parameter", math.nan)),
            "steps": int(stat("steps", 0)),
            "simulated_time": float(stat("simulated_time", 0.0)),
            "wall_time": float(stat("wall_time", 0.0)),
            "capped": int(stat("capped", 0)),
            "energy_dissipated": float(stat("energy_dissipated", math.nan)),
            "status": status, "rate_total": gamma,
            "n_agglomerates": self.n_agglomerates, "n_particles": self.n_particles,
            "topped_up": topped, "touched": touched,
            "outcome_class": classify(a.size, b.size, outcome, touched, status),
        }  # fmt: skip
        self.events.append(row, np.asarray(outcome, np.int64))

    # -- run -------------------------------------------------------------------------------
    def run(self, t_end: float, callback: Callable[[Population], None] | None = None) -> None:
        """Step until ``t_end`` [tau]; ``callback(self)`` after every event."""
        while self.step(t_end):
            if callback is not None:
                callback(self)

    # -- checkpoint state ------------------------------------------------------------------
    def write_checkpoint_groups(self, f: h5py.File) -> None:
        """Everything needed to continue bit for bit (into an open HDF5 file)."""
        hio.write_state(f.create_group("state"), self.agglomerates)
        self.events.write(f.create_group("events"))
        hio.write_snapshots(f.create_group("snapshots"), [t for t, _ in self.snapshots],
                            [s for _, s in self.snapshots], self.snapshot_structure)  # fmt: skip
        f.create_dataset("initial_sizes", data=self.initial_sizes)
        g = f.create_group("kmc")
        n = self.n_agglomerates
        g.create_dataset("rates", data=self._rates[:n, :n])
        for name in Props.NAMES:
            g.create_dataset(f"props_{name}", data=getattr(self._props, name))
        g.create_dataset("output_times_tau", data=self.output_times_tau)
        g.attrs.update(
            rng_state=json.dumps(self.rng.bit_generator.state),
            rng_bit_generator=type(self.rng.bit_generator).__name__,
            time_tau=self.time, n_particles=self.n_particles, volume=self.volume,
            n_init=self.n_init, top_up=self.top_up, n_top_ups=self.n_top_ups,
            gamma_zero_time=math.nan if self.gamma_zero_time is None else self.gamma_zero_time,
        )  # fmt: skip

    @classmethod
    def from_checkpoint(cls, f: h5py.File, *, kernel: Kernel, backend: Backend,
                        gas: GasParams) -> Population:  # fmt: skip
        """Restore a population written by :meth:`write_checkpoint_groups` (nothing is
        recomputed, so the continuation is bitwise that of the original run)."""
        g = f["kmc"]
        self = cls.__new__(cls)
        bitgen = getattr(np.random, str(g.attrs["rng_bit_generator"]))()
        bitgen.state = json.loads(g.attrs["rng_state"])
        self.rng = np.random.Generator(bitgen)
        self.kernel, self.backend, self.gas = kernel, backend, gas
        self.top_up = bool(g.attrs["top_up"])
        self.n_init = int(g.attrs["n_init"])
        self.output_times_tau = g["output_times_tau"][()]
        self.agglomerates = hio.read_state(f["state"])
        self.initial_sizes = f["initial_sizes"][()]
        self.n_particles = int(g.attrs["n_particles"])
        self.volume = float(g.attrs["volume"])
        self.time = float(g.attrs["time_tau"])
        self.events = EventLog.read(f["events"])
        times, sizes = hio.read_snapshots(f["snapshots"])
        self.snapshots = [(float(t), s) for t, s in zip(times, sizes, strict=True)]
        structure = hio.read_snapshot_structure(f["snapshots"])
        if structure is None:  # a checkpoint of format version < 3: not recorded
            structure = [{name: np.full(len(z), math.nan) for name in SNAPSHOT_COLUMNS}
                         for z in sizes]  # fmt: skip
        self.snapshot_structure = structure
        self.n_top_ups = int(g.attrs["n_top_ups"])
        gz = float(g.attrs["gamma_zero_time"])
        self.gamma_zero_time = None if math.isnan(gz) else gz
        self._props = Props(*(g[f"props_{name}"][()] for name in Props.NAMES))
        n = len(self.agglomerates)
        self._rates = np.zeros((0, 0))
        self._ensure_capacity(n)
        self._rates[:n, :n] = g["rates"][()]
        return self


# --------------------------------------------------------------------------------------------
# one population of a configuration, with checkpoints
# --------------------------------------------------------------------------------------------


def checkpoint_path(out: str | Path) -> Path:
    """The checkpoint beside an output file: ``<out>.ckpt``."""
    p = Path(out)
    return p.with_name(p.name + ".ckpt")


def provenance(config: KMCConfig, charge: float, index: int) -> dict[str, Any]:
    """The attributes every population file carries: format, seeds, charge, index, the config
    (YAML and JSON), package and core versions, the year in tau and the units note."""
    from . import __version__
    from .core import core_build_hash, core_version

    return {
        "format": hio.FORMAT, "format_version": hio.FORMAT_VERSION,
        "seed": config.seed, "seed_entropy": [config.seed, charge_key(charge), index],
        "charge": float(charge), "population": int(index),
        "config": config.to_yaml(), "config_json": config.to_json(),
        "package_version": __version__, "core_build_hash": core_build_hash(),
        "core_version": core_version(), "year_tau": YEAR_TAU, "units": hio.UNITS_NOTE,
    }  # fmt: skip


def _summary(pop: Population) -> dict[str, Any]:
    status = np.asarray(pop.events.columns["status"], np.int64)
    return {
        "time_tau": pop.time, "time_yr": pop.time / YEAR_TAU, "n_events": len(pop.events),
        "n_collisions": int(np.sum(status == 0)), "n_no_collision": int(np.sum(status == 1)),
        "n_top_ups": pop.n_top_ups, "n_particles": pop.n_particles,
        "n_agglomerates": pop.n_agglomerates, "volume": pop.volume,
        "gamma_zero_time_tau": math.nan if pop.gamma_zero_time is None else pop.gamma_zero_time,
        **{f"n_{name}": n for name, n in pop.events.class_counts.items()},
    }  # fmt: skip


def _write_checkpoint(path: Path, pop: Population, prov: dict[str, Any], wall: float,
                      resumes: int) -> None:  # fmt: skip
    with hio.atomic_h5(path) as f:
        hio.write_attrs(f, {**prov, "kind": "checkpoint", **_summary(pop), "wall_time_s": wall,
                            "resumes": resumes})  # fmt: skip
        pop.write_checkpoint_groups(f)


def write_result(path: Path, pop: Population, prov: dict[str, Any], wall: float,
                 resumes: int) -> None:  # fmt: skip
    """Write the population file of ``pop`` (atomically): ``prov`` and the run summary as
    attributes, the initial sizes, the events, the snapshots and the final state."""
    with hio.atomic_h5(path) as f:
        hio.write_attrs(f, {**prov, "kind": "population", **_summary(pop), "wall_time_s": wall,
                            "resumes": resumes})  # fmt: skip
        f.create_dataset("initial_sizes", data=pop.initial_sizes).attrs["units"] = "particles"
        pop.events.write(f.create_group("events"))
        hio.write_snapshots(f.create_group("snapshots"), [t for t, _ in pop.snapshots],
                            [s for _, s in pop.snapshots], pop.snapshot_structure)  # fmt: skip
        hio.write_state(f.create_group("final"), pop.agglomerates)


def _result_config(config_json: Any) -> dict[str, Any] | None:
    """The config keys that influence the result (all but the checkpoint intervals)."""
    try:
        cfg = json.loads(config_json)
    except (TypeError, ValueError):
        return None
    return {k: v for k, v in cfg.items() if not k.startswith("checkpoint_every_")}


def _try_resume(ckpt: Path, prov: dict[str, Any], config: KMCConfig, kernel: Kernel,
                backend: Backend) -> tuple[Population, float, int] | None:  # fmt: skip
    """The population of a matching checkpoint, or None (a checkpoint of another
    configuration, charge, population or core build is ignored with a warning)."""
    try:
        with h5py.File(ckpt, "r") as f:
            keys = ("config", "charge", "population", "core_build_hash", "format_version")
            stored = {k: hio.attr_value(f.attrs.get(k)) for k in keys[1:]}
            stored["config"] = _result_config(hio.attr_value(f.attrs.get("config_json")))
            want = {**{k: prov[k] for k in keys[1:]}, "config": _result_config(prov["config_json"])}
            if stored != want:
                diff = [k for k in keys if stored[k] != want[k]]
                log.warning("ignoring checkpoint %s: it differs in %s", ckpt, ", ".join(diff))
                return None
            pop = Population.from_checkpoint(f, kernel=kernel, backend=backend, gas=config.gas)
            wall, resumes = float(f.attrs["wall_time_s"]), int(f.attrs["resumes"]) + 1
    except (OSError, KeyError) as exc:
        log.warning("ignoring unreadable checkpoint %s: %s", ckpt, exc)
        return None
    log.info("resuming from checkpoint %s at t = %.4g yr after %d events", ckpt,
             pop.time / YEAR_TAU, len(pop.events))  # fmt: skip
    return pop, wall, resumes


def evolve(config: KMCConfig, charge: float, population: int, out: str | Path | None = None,
           *, progress: bool = False, backend: Backend | None = None,
           kernel: Kernel | None = None) -> Population:  # fmt: skip
    """Evolve population ``population`` of charge factor ``charge`` to ``config.t_end_yr``
    (physics.md section 8).

    Parameters
    ----------
    config : KMCConfig
        Validated ``kmc`` configuration.
    charge : float
        Charge factor q / q_ref; must be one of ``config.charges``.
    population : int
        Population index in 0 .. ``config.populations`` - 1 (part of the seed).
    out : path, optional
        Result file (HDF5, :mod:`pyhybrid.io`).  With it, checkpoints are written to
        ``<out>.ckpt`` (atomically) every ``checkpoint_every_collisions`` events or
        ``checkpoint_every_seconds`` seconds; an existing matching checkpoint is resumed;
        the result is written to a temporary name and renamed, then the checkpoint removed.
    progress : bool
        Show a tqdm progress bar (simulated years; collisions, N_A, <M>).
    backend, kernel : optional
        Override the backend / rate kernel the configuration selects.

    Returns
    -------
    Population
        The population at the end time (with its event log and snapshots).
    """
    charge = config.check_run(charge, population)
    kernel = kernel or make_kernel(config)
    backend = backend or make_backend(config)
    prov = provenance(config, charge, population)
    t_end = config.t_end_yr * YEAR_TAU
    ckpt = checkpoint_path(out) if out is not None else None
    resumed = _try_resume(ckpt, prov, config, kernel, backend) if ckpt and ckpt.exists() else None
    if resumed is None:
        rng = population_rng(config.seed, charge, population)
        times = [t * YEAR_TAU for t in config.output_times_yr]
        pop = Population.initial(config.n_dimers, charge, rng=rng, kernel=kernel, backend=backend,
                                 gas=config.gas, contact=config.contact, top_up=config.top_up,
                                 output_times_tau=times)  # fmt: skip
        wall0, resumes = 0.0, 0
        log.info("population %d, q = %g: %d dimers to t = %g yr (backend %s, kernel %s, "
                 "Gamma = %.4g /yr)", population, charge, config.n_dimers, config.t_end_yr,
                 backend.name, kernel.name, pop.total_rate() * YEAR_TAU)  # fmt: skip
    else:
        pop, wall0, resumes = resumed
    start = last_ckpt = _time.perf_counter()
    every_n, every_s = config.checkpoint_every_collisions, config.checkpoint_every_seconds
    bar = _progress_bar(config.t_end_yr, pop) if progress else None

    stop = _SignalFlag()

    def after_event(p: Population) -> None:
        nonlocal last_ckpt
        if bar is not None:
            bar.update(p.time / YEAR_TAU - bar.n)
            bar.set_postfix_str(f"collisions={len(p.events)}, N_A={p.n_agglomerates}, "
                                f"<M>={p.mean_size:.3f}, "
                                f"{format_counts(p.events.class_counts, short=True)}",
                                refresh=False)  # fmt: skip
        now = _time.perf_counter()
        if ckpt is not None and ((every_n and len(p.events) % every_n == 0)
                                 or (every_s and now - last_ckpt >= every_s)):  # fmt: skip
            _write_checkpoint(ckpt, p, prov, wall0 + now - start, resumes)
            last_ckpt = now
            log.debug("checkpoint at t = %.4g yr, %d events", p.time / YEAR_TAU, len(p.events))
        if stop.signum is not None and ckpt is not None:
            _write_checkpoint(ckpt, p, prov, wall0 + now - start, resumes)
            msg = (
                f"stopped by signal {stop.signum} at t = {p.time / YEAR_TAU:.4g} yr after "
                f"{len(p.events)} events; checkpoint {ckpt} written: rerun to resume"
            )
            log.warning(msg)
            raise Interrupted(stop.signum, msg)

    try:
        with stop.installed(active=ckpt is not None):
            pop.run(t_end, after_event)
    finally:
        if bar is not None:
            bar.update(pop.time / YEAR_TAU - bar.n)
            bar.close()
    wall = wall0 + _time.perf_counter() - start
    if out is not None:
        write_result(Path(out), pop, prov, wall, resumes)
        if ckpt is not None and ckpt.exists():
            ckpt.unlink()
    log.info("done: t = %g yr, %d events (%s), N_A = %d, N = %d, <M> = %.3f, %.1f s wall",
             pop.time / YEAR_TAU, len(pop.events), format_counts(pop.events.class_counts),
             pop.n_agglomerates, pop.n_particles, pop.mean_size, wall)  # fmt: skip
    return pop


class _SignalFlag:
    """Turns SIGINT / SIGTERM into a flag checked between events (so that a checkpoint of a
    consistent state can be written; a collision in progress is finished first)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def _handle(self, signum: int, frame: Any) -> None:
        self.signum = signum
        log.warning("signal %d received: stopping after the current collision", signum)

    @contextlib.contextmanager
    def installed(self, active: bool) -> Iterator[None]:
        if not active or threading.current_thread() is not threading.main_thread():
            yield
            return
        old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            for s, h in old.items():
                signal.signal(s, h)


def _progress_bar(t_end_yr: float, pop: Population) -> Any:
    from tqdm.auto import tqdm

    return tqdm(total=t_end_yr, initial=pop.time / YEAR_TAU, unit="yr", dynamic_ncols=True,
                bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} yr [{elapsed}<{remaining}"
                           "{postfix}]")  # fmt: skip
