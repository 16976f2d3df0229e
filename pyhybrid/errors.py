"""Exceptions of pyhybrid: one root, one class per status of the C core (csrc/hyb.h)."""

from __future__ import annotations


class HybridError(Exception):
    """Root of every error raised by pyhybrid."""


class InputError(HybridError, ValueError):
    """An argument or parameter is invalid (the message names it)."""


class NoCollision(HybridError):
    """The pair cannot collide: a Coulomb barrier keeps it from reaching d_init (physics.md
    section 7) or its Coulomb-focused cross-section is zero (section 8)."""


class CoreMemoryError(HybridError, MemoryError):
    """The C core could not allocate its workspace."""


class CapacityError(HybridError):
    """An output buffer handed to the C core was too small."""


class NumericalError(HybridError, FloatingPointError):
    """The integration produced a non-finite value."""


_BY_STATUS: dict[int, type[HybridError]] = {
    1: InputError,
    2: CoreMemoryError,
    3: NoCollision,
    4: CapacityError,
    5: NumericalError,
}


def raise_for_status(status: int, message: str) -> None:
    """Raise the exception class of a non-zero core status with the core's message."""
    if status != 0:
        raise _BY_STATUS.get(status, HybridError)(message or f"core status {status}")
