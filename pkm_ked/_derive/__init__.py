"""Symbolic derivation of the beam elements (sympy) and generation of their numpy code.

``python -m pkm_ked._derive`` writes :mod:`pkm_ked.elements._generated`; :func:`generate`
returns the same text in-process. Only the derivation tools import sympy; the library at
run time uses the generated module.
"""

from __future__ import annotations

__all__ = ["generate"]


def generate() -> str:
    """Derive every element kind and return the source of ``_generated.py``."""
    from .codegen import module_source
    from .elements import all_elements

    return module_source(all_elements())
