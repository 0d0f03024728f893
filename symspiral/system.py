"""The spline's system (kept as an import path): see :mod:`symspiral.core.system`."""

from .core.system import Block, System

__all__ = ["System", "Block"]
