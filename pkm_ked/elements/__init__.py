"""Beam elements and cross-sections."""

from . import sections

__all__ = ["sections"]
