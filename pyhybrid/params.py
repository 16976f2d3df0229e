"""Physical and numerical parameters of a collision (physics.md Table 1, sections 2-7).

Everything is in the natural units of physics.md section 0: particle diameter d = 1, particle
mass m = 1, reference charge q_ref = 1, time tau = sqrt(m d^3 / q_ref^2).  ``SI`` holds the
conversion factors of section 0 for outputs that want SI units.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

#: Natural units in SI (physics.md section 0 and Table 1).
SI = {
    "time_s": 2.38e-3,  # tau
    "velocity_m_per_s": 0.042,  # d / tau
    "energy_J": 2.30e-12,  # m d^2 / tau^2
    "year_tau": 1.33e10,  # one year (the orbital period t_L) in tau
}

#: one year in tau (Table 1: t_L = 1 yr = 1.33e10 tau); the one definition all modules use
YEAR_TAU: float = SI["year_tau"]


#: end rules of a collision (physics.md section 7) and their codes in the C core
END_RULES = {"receding": 0, "unbound": 1, "settled": 2}

#: fields that must be strictly positive (the others only non-negative), and lower bounds
_POSITIVE = frozenset(
    "k_n k_t gamma_t k_r gamma_r k_s gamma_s rolling_radius dt_max slider_dt_fraction "
    "contact_time_coeff "
    "t_cap_factor temperature max_initial_overlap switch_gap ode_eps_rel ode_eps_abs".split()
)
_LOWER = {
    "steps_per_contact": 1.0,
    "fast_dt_factor": 1.0,
    "d_init_factor": 2.0,
    "end_factor": 1.0,
    "freeze_gap_factor": 1.0,
    "freeze_distance_factor": 1.0,
    "min_freeze_size": 1,
}
#: fields that must be integers
_INTEGER = frozenset({"min_freeze_size", "fast_coulomb_every"})


@dataclass(frozen=True)
class ContactParams:
    """Contact laws and integration settings of the collision core.

    Attributes (natural units)
    --------------------------
    k_n, gamma_n : Hertz stiffness and Kuwabara-Kono damping (section 2).
    k_t, gamma_t, mu_t : sliding spring, dashpot and friction coefficient (section 3).
    k_r, gamma_r, mu_r : rolling spring, dashpot and friction coefficient.
    k_s, gamma_s, mu_s : torsion (angular) spring, dashpot and friction coefficient.
    rolling_radius : R_r in v_r = R_r (w_i - w_j) x n; Choice R_eff = 1/4 [d].
    torsion_length : l_s in the torsion limit mu_s F_n l_s; Choice d = 1 [d].
    dt_max : largest DEM step [tau] (section 5).
    slider_dt_fraction : and dt <= slider_dt_fraction / (fastest rate of the sliders' ODEs
        of sections 3 and 5, the rolling dashpot's gamma_r R_r^2 / I_eff = 300 / tau with
        Table 1): the explicit midpoint step is stable below 2, and the default 0.5 keeps
        a factor 4 from that (1.67e-3 tau with Table 1, inactive below dt_max).  Fast mode
        multiplies it by fast_dt_factor, whose product must stay below 2.
    fast_dt_factor : fast mode: every bound of the step rule (section 5) is multiplied by
        it, dt = min(t_c(g_max) / (n_c / fast_dt_factor), fast_dt_factor * dt_max,
        fast_dt_factor * slider_dt_fraction / rate).  >= 1, and < 2 / slider_dt_fraction
        (the sliders' stability); paper mode always uses n_c, dt_max and
        slider_dt_fraction.  With the default 2 every contact oscillation of Table 1
        (periods 0.041-0.083 tau) still gets at least 20 steps per period and every impact
        25 steps per contact time (README "Collision modes").
    fast_coulomb_every : fast mode: the Coulomb forces between particles that are not near
        each other (near: in the Verlet list, closer than 1.2 d at its last rebuild) are
        summed once every fast_coulomb_every DEM steps and act as impulses at the ends of
        those steps; the midpoint steps in between integrate the contact forces and the
        near pairs' Coulomb forces (Strang splitting, impulse r-RESPA: second order, the
        impulses conserve linear and angular momentum exactly).  0: every force inside every
        midpoint step, as in paper mode (physics.md section 5), which always uses 0.
        Default 4 (README "Collision modes").
    steps_per_contact : n_c, steps per contact time: dt = t_c(g_max) / n_c (section 5;
        fast mode: n_c / fast_dt_factor).
    dt_normal_speed : True: take g_max as the largest normal speed |v_ij . r_ij| / r_ij of
        the candidate pairs, the impact speed that sets the HKK contact time, instead of the
        largest |v_ij| (section 5, the paper's rule: False).  Rigid rotation of touching
        pairs then no longer shortens dt; oblique impacts still get n_c steps per contact.
        None (default): the rule of the collision mode, the paper's in paper mode and the
        normal speed in fast mode (:meth:`resolved`; README "Collision modes").
    contact_time_coeff, contact_time_exponent : t_c(g) = coeff * g**(-exponent) [tau]
        (section 2 fit: 0.0179 g^-0.192).
    d_init_factor : initial CoM distance / extent of the larger agglomerate (section 7).
    end_factor : the collision runs until end_factor * t_r (section 7).
    end_rule : what t_r waits for (section 7).  ``"settled"`` (default): every pair of
        fragments receding and unbound, (1/2) m_red |V_1 - V_2|^2 plus their exact pairwise
        Coulomb energy > 0, and every fragment quiescent (the temperature condition) for
        temperature_window, so that neither a pair that its attraction will turn back nor a
        fragment still vibrating apart counts as the end state.  ``"unbound"``: receding and
        unbound only.  ``"receding"``: the paper's literal reading, every pair receding (the
        sign of the relative velocity).  A single fragment is always required to be
        quiescent.
    t_cap_factor : hard cap on the collision time, in units of d_init / v_init.
    temperature : quiescence threshold, largest particle kinetic energy (section 6).
    temperature_window : time the threshold must hold [tau] (section 6 Choice: 0.2).
    max_initial_overlap : inputs whose particles overlap more than this are rejected [d].
    classic_sds : use Luding's discrete reset instead of the continuous C-SDS (section 3).
    switch_gap : fast mode: below this particle gap between agglomerates the resolved DEM
        takes over from the rigid-body phase [d].
    freeze_gap_factor : fast mode: agglomerates freeze again only when every gap exceeds
        freeze_gap_factor * switch_gap (hysteresis).
    ode_eps_rel, ode_eps_abs : error tolerances of the adaptive rigid-body integrator.
    multipole_distance_factor : rigid bodies farther apart than this times the larger
        extent interact through multipoles, closer through the exact pairwise sum
        (physics.md section 4).
    fast_paper_thaw : fast mode: True: also hand over to the resolved DEM within
        freeze_distance_factor x the larger extent, and freeze again only beyond it, so that
        agglomerates are soft where the paper's freezing has them soft (collision by
        collision indistinguishable from paper mode).  False (default): soft only inside
        the switch gap; pass-bys dissipate a little less than in paper mode, and the
        populations cannot be told from paper mode's (README "Collision modes").
    fast_verlet : fast mode: True: the resolved phase by velocity Verlet (kick-drift-kick)
        with one evaluation of the forces per step, Heun's predictor for the dashpots and
        the trapezoidal rule for the springs: second order like the midpoint method, with
        about twice its errors at the same step (:meth:`verlet_decay_errors`), and the
        angular momentum conserved to round-off (README "Collision modes").  False
        (default): the explicit midpoint method of physics.md section 5, two evaluations per
        step.  Not with classic_sds; paper mode always uses the midpoint method.
    fast_relax_rate : fast mode: 0 (default): the contact laws alone.  > 0: once the
        outcome of a collision is decided (after the first contact, several fragments,
        every gap beyond the switch gap, every pair receding and unbound, section 7), the
        internal motion of every fragment
        (velocities and spins in its co-moving, co-rotating frame, section 6) decays at this
        rate [1/tau] on top of the contact laws, which keeps its momentum and angular
        momentum exactly, until the count of fragments changes.  An acceleration beyond the
        paper for the slow relaxation of hot fragments that the end rule waits for (README
        "Collision modes"); never for a single fragment, whose slow bounces it would turn
        into mergers, nor (unless fast_relax_passby) for a pass-by.  Not the default: whole
        98-yr populations grew larger late agglomerates with it (README "Collision
        modes").  Paper mode always uses 0.
    fast_relax_passby : fast mode, with fast_relax_rate > 0: True: the bodies of a pass-by
        (they never touched), heated by each other's tidal field, are damped by the same
        rule once they recede unbound beyond the switch gap.  False (default): a pass-by
        relaxes by the contact laws alone (README "Collision modes").
    fast_rigid_after_recede : fast mode: True (default): once t_r is found (physics.md
        section 7: every fragment quiescent, receding and unbound, so the outcome is
        settled), the fragments move as rigid bodies to end_factor x t_r as soon as every
        gap exceeds the switch gap, as they were rigid beyond it on the approach, and the
        resolved DEM takes over again below switch_gap / freeze_gap_factor (then for the
        rest of the collision as with False).  False: rigid again only beyond
        freeze_gap_factor x switch_gap.  No effect with fast_paper_thaw or with
        end_rule "receding", whose t_r does not mean unbound (README "Collision modes").
    freezing : paper mode: freeze quiescent agglomerates far from all others into rigid
        bodies (physics.md section 6, the paper's method); False: resolved DEM throughout.
    freeze_distance_factor : freeze beyond, unfreeze within, this times the extent of the
        larger agglomerate of a pair (Table 1: 3).
    min_freeze_size : smallest agglomerate that may freeze [particles] (Table 1: 3).
    """

    k_n: float = 5e5
    gamma_n: float = 2e3
    k_t: float = 2.4e3
    gamma_t: float = 40.0
    mu_t: float = 1.0
    k_r: float = 4.6e3
    gamma_r: float = 240.0
    mu_r: float = 1.0
    k_s: float = 1.2e3
    gamma_s: float = 15.0
    mu_s: float = 0.25
    rolling_radius: float = 0.25
    torsion_length: float = 1.0
    dt_max: float = 1e-3
    slider_dt_fraction: float = 0.5
    fast_dt_factor: float = 2.0
    fast_coulomb_every: int = 4
    steps_per_contact: float = 50.0
    dt_normal_speed: bool | None = None
    contact_time_coeff: float = 0.0179
    contact_time_exponent: float = 0.192
    d_init_factor: float = 10.0
    end_factor: float = 2.0
    end_rule: str = "settled"
    t_cap_factor: float = 20.0
    temperature: float = 1e-3
    temperature_window: float = 0.2
    max_initial_overlap: float = 0.1
    classic_sds: bool = False
    switch_gap: float = 2.0
    freeze_gap_factor: float = 1.5
    ode_eps_rel: float = 1e-10
    ode_eps_abs: float = 1e-12
    multipole_distance_factor: float = 3.0
    fast_paper_thaw: bool = False
    fast_rigid_after_recede: bool = True
    fast_verlet: bool = False
    fast_relax_rate: float = 0.0
    fast_relax_passby: bool = False
    freezing: bool = True
    freeze_distance_factor: float = 3.0
    min_freeze_size: int = 3

    def __post_init__(self) -> None:
        if self.end_rule not in END_RULES:
            raise ValueError(
                f"ContactParams.end_rule must be one of {sorted(END_RULES)}, got {self.end_rule!r}"
            )
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "end_rule":
                continue
            if f.type in ("bool", bool, "bool | None"):
                if not isinstance(value, bool) and not (value is None and f.type != "bool"):
                    raise ValueError(f"ContactParams.{f.name} must be a bool, got {value!r}")
                continue
            if f.name in _INTEGER and (isinstance(value, bool) or not isinstance(value, int)):
                raise ValueError(f"ContactParams.{f.name} must be an integer, got {value!r}")
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"ContactParams.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"ContactParams.{f.name} must be finite, got {value!r}")
            if value < 0 or (f.name in _POSITIVE and value == 0):
                raise ValueError(f"ContactParams.{f.name} must be positive, got {value!r}")
            low = _LOWER.get(f.name)
            if low is not None and value < low:
                raise ValueError(f"ContactParams.{f.name} must be >= {low}, got {value!r}")
        if self.steps_per_contact < self.fast_dt_factor:
            raise ValueError(
                f"ContactParams.steps_per_contact / fast_dt_factor (fast mode's n_c) must be "
                f">= 1, got {self.steps_per_contact} / {self.fast_dt_factor}"
            )
        if self.slider_dt_fraction * self.fast_dt_factor >= 2.0:
            raise ValueError(
                f"ContactParams.slider_dt_fraction x fast_dt_factor (fast mode's bound on dt x "
                f"the sliders' fastest rate) must be < 2, the midpoint step's stability limit, "
                f"got {self.slider_dt_fraction} x {self.fast_dt_factor}"
            )
        if self.fast_verlet and self.classic_sds:
            raise ValueError(
                "ContactParams.fast_verlet needs the continuous sliders (classic_sds False): "
                "classic SDS resets its springs from the midpoint step's state"
            )
        if self.max_initial_overlap >= 0.5:
            raise ValueError(
                f"ContactParams.max_initial_overlap must be < 0.5, got {self.max_initial_overlap}"
            )

    def resolved(self, mode: str) -> ContactParams:
        """These parameters with the mode defaults filled in: ``dt_normal_speed`` None
        becomes False in paper mode (the paper's step rule) and True in fast mode; in fast
        mode ``dt_max`` and ``slider_dt_fraction`` become ``fast_dt_factor`` times theirs and
        ``steps_per_contact`` becomes ``steps_per_contact / fast_dt_factor`` (and the factor
        1); in paper mode ``fast_coulomb_every`` and ``fast_relax_rate`` become 0 and
        ``fast_verlet`` False.

        Raises
        ------
        ValueError
            ``mode`` is not "paper" or "fast"."""
        if mode not in ("paper", "fast"):
            raise ValueError(f"mode must be 'paper' or 'fast', got {mode!r}")
        out = self
        if self.dt_normal_speed is None:
            out = replace(out, dt_normal_speed=mode == "fast")
        if mode == "fast" and self.fast_dt_factor != 1.0:
            out = replace(out, dt_max=self.fast_dt_factor * self.dt_max,
                          slider_dt_fraction=self.fast_dt_factor * self.slider_dt_fraction,
                          steps_per_contact=self.steps_per_contact / self.fast_dt_factor,
                          fast_dt_factor=1.0)  # fmt: skip
        if mode == "paper":
            out = replace(out, fast_coulomb_every=0, fast_verlet=False, fast_relax_rate=0.0)
        return out

    def as_dict(self) -> dict[str, float | bool | str | None]:
        """The parameters as a plain dict (for provenance in output files)."""
        return asdict(self)

    def _linear_modes(self, overlap: float) -> dict[str, tuple[float, float, float]]:
        """(inertia, damping, stiffness) of every linearised contact mode of two equal
        spheres (see :meth:`damping_ratios`)."""
        if not (math.isfinite(overlap) and overlap > 0):
            raise ValueError(f"overlap must be finite and > 0, got {overlap!r}")
        m_eff, i_eff, r_eff = 0.5, 0.05, 0.25
        rr2 = self.rolling_radius**2
        root = math.sqrt(r_eff * overlap)
        return {
            "sliding": (2.0 / 7.0 * m_eff, self.gamma_t, self.k_t),
            "rolling": (i_eff, self.gamma_r * rr2, self.k_r * rr2),
            "torsion": (i_eff, self.gamma_s, self.k_s),
            "normal": (m_eff, self.gamma_n * m_eff * root, 1.5 * self.k_n * root),
        }

    def damping_ratios(self, overlap: float) -> dict[str, float]:
        """Damping ratio zeta = c / (2 sqrt(k m)) of every contact mode of two equal spheres
        (physics.md sections 2-3, "Open": the paper calls all modes critically damped).

        sliding: k_t, gamma_t on the tangential mass m_t = (2/7) m_eff = 1/7 (translation
        and rotation of both spheres); rolling: angular stiffness k_r R_r^2 and damping
        gamma_r R_r^2 on the relative inertia I_eff = I/2 = 0.05; torsion: k_s, gamma_s on
        I_eff; normal: HKK linearised at ``overlap`` [d], k = (3/2) k_n sqrt(R_eff xi),
        c = gamma_n m_eff sqrt(R_eff xi), on m_eff = 1/2.  With Table 1: 1.08, 1.98
        (R_r = R_eff; 0.99 with R_eff/2), 0.97, and 0.073 at the static overlap of q = 1.
        """
        return {mode: c / (2.0 * math.sqrt(k * m))
                for mode, (m, c, k) in self._linear_modes(overlap).items()}  # fmt: skip

    def _mode_roots(self, overlap: float) -> dict[str, tuple[complex, complex]]:
        """Per linearised mode (:meth:`_linear_modes`), the roots lambda = (-c +- sqrt(c^2
        - 4 m k)) / (2 m) of m x'' + c x' + k x = 0 [1/tau]."""
        out = {}
        for mode, (m, c, k) in self._linear_modes(overlap).items():
            disc = complex(c * c - 4.0 * m * k) ** 0.5
            out[mode] = ((-c + disc) / (2.0 * m), (-c - disc) / (2.0 * m))
        return out

    def decay_rates(self, overlap: float) -> dict[str, float]:
        """Amplitude decay rate -Re lambda [1/tau] of the slower root of every linearised
        contact mode of physics.md sections 2-3 (:meth:`damping_ratios`): how fast the
        vibrations of a contact ring down.  With Table 1 at the static overlap of q = 1:
        normal 7.9 (underdamped, c / 2m), sliding 87.1, rolling 20.6, torsion 150.0;
        kinetic energy decays at twice these."""
        return {mode: min(-lam.real for lam in roots)
                for mode, roots in self._mode_roots(overlap).items()}  # fmt: skip

    def midpoint_decay_errors(self, dt: float, overlap: float) -> dict[str, float]:
        """Relative error of the explicit midpoint step (physics.md section 5) in the decay
        rate of every linearised contact mode (:meth:`damping_ratios`), at step ``dt`` [tau].

        A mode m x'' + c x' + k x = 0 has roots lambda = (-c +- sqrt(c^2 - 4 m k)) / (2 m);
        one midpoint step multiplies its amplitude by R(z) = 1 + z + z^2 / 2, z = lambda dt,
        so it decays at -ln|R(z)| / dt instead of -Re lambda.  Returned per mode: the root
        with the larger relative error, (numerical - exact) / exact (negative: the step
        damps too little).  With Table 1 at dt = 2e-3 and the static overlap of q = 1:
        normal +0.6 %, sliding -3.3 %, rolling -7.8 % (its fast root), torsion -1.4 %.
        """

        def amplification(mode: str, lam: complex) -> float:
            z = lam * dt
            return abs(1.0 + z + 0.5 * z * z)

        return self._decay_errors(dt, overlap, amplification)

    def verlet_decay_errors(self, dt: float, overlap: float) -> dict[str, float]:
        """As :meth:`midpoint_decay_errors`, for fast mode's velocity Verlet
        (``fast_verlet``, csrc/integrate.c): the eigenvalue mu of its linear step map
        (:func:`verlet_step_map`) nearest exp(lambda dt) decays at -ln|mu| / dt.  With
        Table 1 at dt = 2e-3 and the static overlap of q = 1: normal +2.4 %, sliding -6.7 %,
        rolling -13.2 % (its fast root), torsion -3.3 %, about twice the midpoint method's
        errors (README "Collision modes")."""
        modes = self._linear_modes(overlap)

        def amplification(mode: str, lam: complex) -> float:
            m, c, k = modes[mode]
            eig = np.linalg.eigvals(verlet_step_map(m, c, k, dt, spring=mode != "normal"))
            return float(abs(eig[np.argmin(np.abs(eig - np.exp(lam * dt)))]))

        return self._decay_errors(dt, overlap, amplification)

    def _decay_errors(self, dt: float, overlap: float,
                      amplification: Callable[[str, complex], float]) -> dict[str, float]:
        """Per linearised mode, the root lambda = (-c +- sqrt(c^2 - 4 m k)) / (2 m) with the
        larger relative error of the decay rate -ln(amplification per step) / dt against
        -Re lambda."""
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be finite and > 0, got {dt!r}")
        out = {}
        for mode, roots in self._mode_roots(overlap).items():
            errors = [-math.log(amplification(mode, lam)) / dt / -lam.real - 1.0
                      for lam in roots]  # fmt: skip
            out[mode] = max(errors, key=abs)
        return out

    def contact_time(self, g: float) -> float:
        """Contact duration t_c(g) of two monomers at impact speed g [tau] (section 2 fit)."""
        return self.contact_time_coeff * g ** (-self.contact_time_exponent)


def verlet_step_map(m: float, c: float, k: float, dt: float, spring: bool) -> np.ndarray:
    """The linear map of one step of fast mode's velocity Verlet (``fast_verlet``,
    csrc/integrate.c) on a contact mode m x'' + c x' + k x = 0 at step ``dt`` [tau].

    The accelerations a are evaluated once per step, at the end, with the predicted
    velocity v* = v + dt a (Heun) and carried to the next step.  ``spring`` False: the
    normal mode, whose coordinate x is the overlap, drifted with the half-step velocity v_h
    (state x, v, a).  True: a C-SDS mode in stick (physics.md section 3), whose coordinate
    is the spring xi with the rate g = v, xi* = xi + dt g at the evaluation and the
    trapezoidal xi + (dt/2) (g + g*) after it (state xi, v, a, g)."""
    h, dim = 0.5 * dt, 4 if spring else 3
    out = np.zeros((dim, dim))
    for j in range(dim):
        x, v, a, *g = np.eye(dim)[j]
        vh = v + h * a
        vs = vh + h * a
        if spring:
            a1 = -(k * (x + dt * g[0]) + c * vs) / m
            out[:, j] = (x + h * (g[0] + vs), vh + h * a1, a1, vs)
        else:
            x1 = x + dt * vh
            a1 = -(k * x1 + c * vs) / m
            out[:, j] = (x1, vh + h * a1, a1)
    return out
