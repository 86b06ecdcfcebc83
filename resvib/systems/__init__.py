"""Builders that turn physical descriptions into :class:`resvib.LinearModel` objects."""

from .chain import Chain

__all__ = ["Chain"]
