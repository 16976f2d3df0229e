"""pyhybrid: hybrid kinetic Monte Carlo + discrete element simulation of the growth of
charged dust agglomerates ("A hybrid simulation method for protoplanetary dust evolution",
A&A 694, A191, 2025).  Natural units throughout (physics.md section 0)."""

from __future__ import annotations

from .agglomerate import Agglomerate, dimer, monomer, static_overlap
from .collision import CollisionResult, collide, max_impact_parameter, random_rotation
from .config import ConfigError, KMCConfig, load_config
from .core import core_build_hash, core_version
from .errors import (
    CapacityError,
    CoreMemoryError,
    HybridError,
    InputError,
    NoCollision,
    NumericalError,
)
from .io import PopulationRecord, read_population
from .kmc import KMCError, Population, evolve
from .params import SI, ContactParams

__version__ = "0.1.0"

__all__ = [
    "SI",
    "Agglomerate",
    "CapacityError",
    "CollisionResult",
    "ContactParams",
    "CoreMemoryError",
    "HybridError",
    "InputError",
    "NoCollision",
    "NumericalError",
    "__version__",
    "collide",
    "core_build_hash",
    "core_version",
    "dimer",
    "max_impact_parameter",
    "monomer",
    "random_rotation",
    "static_overlap",
    "ConfigError",
    "KMCConfig",
    "KMCError",
    "Population",
    "PopulationRecord",
    "evolve",
    "load_config",
    "read_population",
]
