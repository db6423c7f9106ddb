"""Peers used as independent checks (pin, exudyn, pint, cfunits, ...): test extras, so on CI
(env var CI set) a peer that cannot be imported is a failure; elsewhere its tests skip."""

from __future__ import annotations

import importlib
import os

import pytest


def require(module: str, load=None):
    """Import and return ``module`` (or what ``load()`` returns, for a peer that needs its own
    import steps); skip the calling test (or module, at import time) when it cannot be imported,
    except on CI, where the import error propagates."""
    try:
        return load() if load is not None else importlib.import_module(module)
    except Exception as exc:  # ImportError, or an OSError of a missing system library
        if os.environ.get("CI"):
            raise
        pytest.skip(f"{module} not usable (a test extra, required on CI): {exc}",
                    allow_module_level=True)
