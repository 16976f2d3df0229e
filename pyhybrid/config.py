"""Configuration of a population run: the ``kmc`` section of the workflow's YAML config.

The same YAML file drives the Snakemake workflow and ``python -m pyhybrid evolve``; this
module validates only its ``kmc`` section (other top-level sections belong to the workflow
and are not looked at here) into a frozen :class:`KMCConfig`.  Every bad value raises a
:class:`ConfigError` (a ``ValueError``) whose message names the key path, e.g.
``config key 'kmc.n_dimers' must be an integer >= 2, got -3``; unknown keys are errors too.

Keys of the ``kmc`` section (all optional; defaults are the paper's run, physics.md
sections 8-9).  Natural units of physics.md section 0 unless stated otherwise.

``seed`` : int >= 0, default 1
    Base seed.  Population ``i`` of charge ``q`` draws every random number from one
    ``numpy.random.Generator`` seeded with ``SeedSequence([seed, round(1000 q), i])``
    (architecture.md, Determinism).
``charges`` : list of numbers > 0, default [0.9, 1.0, 1.1]
    Charge factors q / q_ref of the ensembles (physics.md section 9); their seed keys
    ``round(1000 q)`` must be distinct.
``populations`` : int >= 1, default 56
    Independent populations per charge (indices 0 .. populations - 1).
``n_dimers`` : int >= 2, default 500
    N_A,init, the number of neutral dimers a population starts with (section 8).
``t_end_yr`` : number > 0 [yr], default 98
    Simulated end time (1 yr = 1.33e10 tau = t_L, Table 1).
``output_times_yr`` : list of numbers in [0, t_end_yr] [yr], or int >= 1, default 20
    Times at which the size list is stored.  A list must be strictly increasing; an integer
    n means the n equally spaced times k t_end_yr / n, k = 1 .. n.
``relative_velocity`` : "oc07_intermediate" | "oc07_full", default "oc07_intermediate"
    Relative-velocity model of physics.md section 8 (**Choice**).
``collision_speed`` : "rms" | "maxwell", default "rms"
    Free speed of each collision: the pair's rms speed dv (physics.md section 8), or drawn
    per collision from the collision-weighted Maxwellian whose rms is dv, the pair rate
    then being <v sigma(v)> / V.
``cross_section_extent`` : "surface" | "centres", default "surface"
    Radii in the Coulomb-focused cross-section: the maximal extent to the particle surfaces
    (max |x_k| + R; physics.md section 1), or to the centres (max |x_k|).
``backend`` : "dem" | "merge", default "dem"
    Collision model: the DEM core (``pyhybrid.collide``) or perfect sticking (one
    agglomerate of the union, no DEM; for tests and quick looks).
``kernel`` : "physical" | "constant", default "physical"
    Pair rates: the physical rates of section 8, or a constant kernel K / V per unordered
    pair (physics.md section 10; only with ``backend: merge``).
``constant_kernel`` : number > 0 [d^3/tau], default 1.0
    K of the constant kernel (used only with ``kernel: constant``).
``top_up`` : bool, default true
    Duplicate the population when N_A <= N_A,init / 2 (Liffman 1992, section 8).  Switching
    it off is meant for tests against the fixed-volume analytic solution.
``collision_mode`` : str, default "fast"
    Mode of the collision core (``pyhybrid.collide(mode=...)``, architecture.md): "fast"
    (rigid-body phases down to the switch gap, the normal-speed step rule and the largest
    step 2 x dt_max by default, whose populations bench/compare_ensembles.py cannot tell
    from paper mode's) or "paper" (the paper's method).
``checkpoint_every_collisions`` : int >= 0, default 1000
    Write a checkpoint after this many KMC events (0: never on a count).
``checkpoint_every_seconds`` : number >= 0 [s wall clock], default 600
    Write a checkpoint when this much wall time passed since the last one (0: never on time).
``gas`` : mapping, default {}
    Overrides of :class:`pyhybrid.kinetics.GasParams` fields (t_L [tau], v_th [d/tau], Re [1],
    v_g [d/tau], rho_g [m/d^3], beta [1], y_a [1]; Table 1 defaults).
``contact`` : mapping, default {}
    Overrides of :class:`pyhybrid.ContactParams` fields (contact laws and integration
    settings of the collision core, Table 1 defaults; see its docstring for units).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .collision import MODES as COLLISION_MODES
from .errors import InputError
from .kinetics import (
    COLLISION_SPEEDS,
    CROSS_SECTION_EXTENTS,
    RELATIVE_VELOCITY_MODELS,
    GasParams,
)
from .params import ContactParams

__all__ = [
    "BACKENDS",
    "KERNELS",
    "ConfigError",
    "KMCConfig",
    "charge_key",
    "load_config",
    "parse_config",
]

#: Collision backends of the KMC stepper (physics.md section 8).
BACKENDS: tuple[str, ...] = ("dem", "merge")
#: Rate kernels: the physical rates of section 8 or a constant kernel (section 10).
KERNELS: tuple[str, ...] = ("physical", "constant")
#: Name of the config section validated here.
SECTION = "kmc"


class ConfigError(InputError):
    """An invalid configuration value; the message names the key path."""


def charge_key(q: float) -> int:
    """Integer key of a charge factor in the seed sequence: ``round(1000 q)``."""
    return int(round(float(q) * 1000.0))


@dataclass(frozen=True)
class KMCConfig:
    """Validated ``kmc`` section of the run configuration (see the module docstring for the
    meaning and units of every key; physics.md sections 8-9).

    Attributes
    ----------
    seed : int
        Base seed (>= 0).
    charges : tuple of float
        Charge factors q / q_ref.
    populations : int
        Populations per charge.
    n_dimers : int
        N_A,init, initial number of neutral dimers.
    t_end_yr : float
        End time [yr].
    output_times_yr : tuple of float
        Times of the stored size lists [yr], strictly increasing, within [0, t_end_yr].
    relative_velocity : str
        ``oc07_intermediate`` or ``oc07_full``.
    cross_section_extent : str
        ``surface`` (radii to the particle surfaces) or ``centres`` (physics.md section 8).
    collision_speed : str
        ``rms`` (every collision at the pair's rms speed) or ``maxwell`` (drawn per
        collision from the collision-weighted Maxwellian; physics.md section 8).
    backend : str
        ``dem`` or ``merge``.
    kernel : str
        ``physical`` or ``constant``.
    constant_kernel : float
        K of the constant kernel [d^3/tau].
    top_up : bool
        Liffman topping up on or off.
    collision_mode : str
        Mode of the collision core.
    checkpoint_every_collisions : int
        Events between checkpoints (0: off).
    checkpoint_every_seconds : float
        Wall-clock seconds between checkpoints (0: off).
    gas : GasParams
        Gas parameters.
    contact : ContactParams
        Collision-core parameters.
    """

    seed: int = 1
    charges: tuple[float, ...] = (0.9, 1.0, 1.1)
    populations: int = 56
    n_dimers: int = 500
    t_end_yr: float = 98.0
    output_times_yr: tuple[float, ...] | int = 20  # normalised to a tuple of times
    relative_velocity: str = "oc07_intermediate"
    collision_speed: str = "rms"
    cross_section_extent: str = "surface"
    backend: str = "dem"
    kernel: str = "physical"
    constant_kernel: float = 1.0
    top_up: bool = True
    collision_mode: str = "fast"
    checkpoint_every_collisions: int = 1000
    checkpoint_every_seconds: float = 600.0
    gas: GasParams = field(default_factory=GasParams)
    contact: ContactParams = field(default_factory=ContactParams)

    def __post_init__(self) -> None:
        # Route direct construction through the same checks as a YAML file.
        checked = parse_config(self.to_dict(), _recheck=False)
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, getattr(checked, f.name))

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain YAML/JSON-serialisable data (all keys, defaults filled
        in); ``parse_config(c.to_dict()) == c``."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (GasParams, ContactParams)):
                value = dataclasses.asdict(value)
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
        return out

    def to_json(self) -> str:
        """Canonical JSON text of :meth:`to_dict` (sorted keys; for provenance and for
        checking that a checkpoint belongs to this configuration)."""
        return json.dumps(self.to_dict(), sort_keys=True)

    def to_yaml(self) -> str:
        """YAML text of :meth:`to_dict` under the ``kmc`` key (a valid config file)."""
        return yaml.safe_dump({SECTION: self.to_dict()}, sort_keys=False)

    def check_run(self, charge: float, population: int) -> float:
        """Check that ``charge`` is one of :attr:`charges` (to 1e-9 relative) and
        ``population`` one of the indices 0 .. populations - 1; return the configured
        charge factor.

        Raises
        ------
        ConfigError
            Naming the key the value does not belong to.
        """
        match = [q for q in self.charges if math.isclose(q, float(charge), rel_tol=1e-9)]
        if not match:
            raise ConfigError(f"charge {charge!r} is not in config key '{SECTION}.charges' "
                              f"{list(self.charges)}")  # fmt: skip
        if isinstance(population, bool) or not isinstance(population, int):
            raise ConfigError(f"population index must be an integer, got {population!r}")
        if not 0 <= population < self.populations:
            raise ConfigError(f"population index {population} is outside 0 .. "
                              f"{self.populations - 1} (config key '{SECTION}.populations' "
                              f"= {self.populations})")  # fmt: skip
        return match[0]


# --------------------------------------------------------------------------------------------
# value checks: each names the key path
# --------------------------------------------------------------------------------------------


def _fail(path: str, what: str, value: Any) -> ConfigError:
    return ConfigError(f"config key '{path}' must be {what}, got {value!r}")


def _int(value: Any, path: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise _fail(path, f"an integer >= {low}", value)
    return int(value)


def _number(value: Any, path: str, *, low: float = -math.inf, strict: bool = False) -> float:
    what = "a finite number" + (f" > {low:g}" if strict else f" >= {low:g}" if low > -math.inf
                                else "")  # fmt: skip
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(path, what, value)
    x = float(value)
    if not math.isfinite(x) or x < low or (strict and x == low):
        raise _fail(path, what, value)
    return x


def _choice(value: Any, path: str, options: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in options:
        raise _fail(path, "one of " + ", ".join(repr(o) for o in options), value)
    return value


def _bool(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise _fail(path, "true or false", value)
    return value


def _charges(value: Any, path: str) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise _fail(path, "a non-empty list of charge factors", value)
    out = tuple(_number(q, f"{path}[{k}]", low=0.0, strict=True) for k, q in enumerate(value))
    keys = [charge_key(q) for q in out]
    if len(set(keys)) != len(keys):
        raise _fail(path, "a list of charge factors with distinct round(1000 q)", value)
    return out


def _output_times(value: Any, path: str, t_end: float) -> tuple[float, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        n = _int(value, path, 1)
        # the last is t_end itself: t_end * n / n may round above it and never be recorded
        return tuple(t_end * k / n if k < n else t_end for k in range(1, n + 1))
    if not isinstance(value, list) or not value:
        raise _fail(path, "a count >= 1 or a non-empty list of times in years", value)
    out = tuple(_number(t, f"{path}[{k}]", low=0.0) for k, t in enumerate(value))
    for k, t in enumerate(out):
        if t > t_end:
            raise ConfigError(f"config key '{path}[{k}]' must be <= t_end_yr = {t_end:g}, "
                              f"got {value[k]!r}")  # fmt: skip
        if k and t <= out[k - 1]:
            raise _fail(path, "strictly increasing", value)
    return out


def _params(value: Any, path: str, cls: type[Any]) -> Any:
    if isinstance(value, cls):
        return value
    if not isinstance(value, Mapping):
        raise _fail(path, f"a mapping of {cls.__name__} fields", value)
    names = {f.name: f for f in dataclasses.fields(cls)}
    for key, v in value.items():
        if key not in names:
            raise ConfigError(f"unknown config key '{path}.{key}' (known: {', '.join(names)})")
        if isinstance(names[key].default, bool) or names[key].type == "bool | None":
            if v is not None or names[key].type != "bool | None":  # None: the mode's default
                _bool(v, f"{path}.{key}")
        elif isinstance(names[key].default, str):
            if not isinstance(v, str):
                raise _fail(f"{path}.{key}", "a string", v)
        else:
            _number(v, f"{path}.{key}")
    try:
        return cls(**dict(value))
    except ValueError as exc:
        # the dataclass names its own field; restate the message with the key path
        bad = next((k for k in value if f".{k} " in str(exc)), None)
        where = f"{path}.{bad}" if bad else path
        raise ConfigError(f"config key '{where}': {exc}") from exc


_DEFAULTS = {f.name: f for f in dataclasses.fields(KMCConfig)}


def parse_config(data: Any, *, prefix: str = SECTION, _recheck: bool = True) -> KMCConfig:
    """Validate the ``kmc`` section (a mapping) into a :class:`KMCConfig`.

    Parameters
    ----------
    data : mapping or None
        The section's contents (``None``: all defaults).
    prefix : str
        Key path prefix used in error messages.

    Raises
    ------
    ConfigError
        On any unknown key or bad value; the message names the key path.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise _fail(prefix, "a mapping", data)
    for key in data:
        if key not in _DEFAULTS:
            raise ConfigError(f"unknown config key '{prefix}.{key}' "
                              f"(known: {', '.join(_DEFAULTS)})")  # fmt: skip

    def get(name: str) -> Any:
        if name in data:
            return data[name]
        f = _DEFAULTS[name]
        return f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default

    def key(name: str) -> str:
        return f"{prefix}.{name}"

    t_end = _number(get("t_end_yr"), key("t_end_yr"), low=0.0, strict=True)
    out_times = get("output_times_yr")
    if isinstance(out_times, tuple):
        out_times = list(out_times)
    values: dict[str, Any] = {
        "seed": _int(get("seed"), key("seed"), 0),
        "charges": _charges(
            list(get("charges")) if isinstance(get("charges"), tuple) else get("charges"),
            key("charges"),
        ),  # fmt: skip
        "populations": _int(get("populations"), key("populations"), 1),
        "n_dimers": _int(get("n_dimers"), key("n_dimers"), 2),
        "t_end_yr": t_end,
        "output_times_yr": _output_times(out_times, key("output_times_yr"), t_end),
        "relative_velocity": _choice(
            get("relative_velocity"), key("relative_velocity"), RELATIVE_VELOCITY_MODELS
        ),  # fmt: skip
        "collision_speed": _choice(
            get("collision_speed"), key("collision_speed"), COLLISION_SPEEDS
        ),  # fmt: skip
        "cross_section_extent": _choice(
            get("cross_section_extent"), key("cross_section_extent"), CROSS_SECTION_EXTENTS
        ),  # fmt: skip
        "backend": _choice(get("backend"), key("backend"), BACKENDS),
        "kernel": _choice(get("kernel"), key("kernel"), KERNELS),
        "constant_kernel": _number(
            get("constant_kernel"), key("constant_kernel"), low=0.0, strict=True
        ),  # fmt: skip
        "top_up": _bool(get("top_up"), key("top_up")),
        "collision_mode": _choice(
            get("collision_mode"), key("collision_mode"), tuple(COLLISION_MODES)
        ),  # fmt: skip
        "checkpoint_every_collisions": _int(
            get("checkpoint_every_collisions"), key("checkpoint_every_collisions"), 0
        ),  # fmt: skip
        "checkpoint_every_seconds": _number(
            get("checkpoint_every_seconds"), key("checkpoint_every_seconds"), low=0.0
        ),  # fmt: skip
        "gas": _params(get("gas"), key("gas"), GasParams),
        "contact": _params(get("contact"), key("contact"), ContactParams),
    }
    if values["kernel"] == "constant" and values["backend"] != "merge":
        raise ConfigError(f"config key '{key('kernel')}' = 'constant' needs "
                          f"'{key('backend')}' = 'merge', got {values['backend']!r}")  # fmt: skip
    if not _recheck:
        cfg = object.__new__(KMCConfig)
        for name, v in values.items():
            object.__setattr__(cfg, name, v)
        return cfg
    return KMCConfig(**values)


def load_config(path: str | Path) -> KMCConfig:
    """Read a YAML config file and validate its ``kmc`` section (module docstring).

    Raises
    ------
    ConfigError
        If the file cannot be read or parsed, its top level is not a mapping, or the
        ``kmc`` section is invalid (the message names the key).
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f"cannot read config file {str(p)!r}: {exc.strerror}") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"config file {str(p)!r} is not valid YAML: {exc}") from exc
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"config file {str(p)!r} must hold a mapping at the top level, "
                          f"got {type(data).__name__}")  # fmt: skip
    return parse_config(data.get(SECTION))
