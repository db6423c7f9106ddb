"""Workspace sweeps (placeholder until the driver lands)."""
