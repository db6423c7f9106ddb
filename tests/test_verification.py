"""The element verification table: complete, and its errors at honest (failable) bounds."""

from __future__ import annotations

import math

import pytest

from pkm_ked.elements import KINDS
from pkm_ked.validation.elements_table import (VerificationRow, element_verification,
                                  euler_bernoulli_cantilever_beta_l, format_verification_table)


@pytest.fixture(scope="module")
def rows():
    return element_verification()


def test_rows_for_every_kind(rows):
    assert all(isinstance(r, VerificationRow) for r in rows)
    for kind in KINDS:
        mine = [r for r in rows if r.kind == kind]
        statics = [r for r in mine if r.n_elements == 1]
        freqs = [r for r in mine if r.quantity.startswith("omega_")]
        assert len(statics) == 4
        assert {r.n_elements for r in freqs} == {8, 16}
        assert len([r for r in freqs if "beta L" in r.quantity]) == 8
    for r in rows:
        assert math.isfinite(r.computed) and r.closed_form != 0
        assert r.relative_error == pytest.approx(abs(r.computed - r.closed_form) / abs(r.closed_form), rel=1e-12)


def test_static_rows_are_exact(rows):
    """One element reproduces the closed forms (P L^3/3EI [+ P L/kGA], M L/EI, P L/EA, T L/GJ)."""
    for r in rows:
        if r.n_elements == 1:
            assert r.relative_error < 1e-12, r


def test_frequency_rows(rows):
    """Bounds from the measured table (see the docstring of test_elements_convergence):
    16-element fundamentals: EB 1.3e-7, Timoshenko slender rod 6.3e-8, curvature-18 6.5e-13;
    Timoshenko on the thick tube vs its own frequency equation 4.4e-5 (h^2)."""
    f = {(r.kind, r.n_elements, r.quantity.split(",")[0], "Timoshenko frequency" in r.quantity): r
         for r in rows if r.quantity.startswith("omega_")}
    assert f[("euler-bernoulli", 16, "omega_1", False)].relative_error < 2e-7
    assert f[("timoshenko", 16, "omega_1", False)].relative_error < 2e-7
    assert f[("curvature-18", 16, "omega_1", False)].relative_error < 1e-11
    assert f[("timoshenko", 16, "omega_1", True)].relative_error < 1e-4
    # refinement 8 -> 16 helps every mode of every kind, except where both meshes are at the
    # ~1e-12 round-off floor (curvature-18 fundamental: 2.8e-13 and 6.5e-13)
    for (kind, n, mode, tim), r in f.items():
        coarse = f[(kind, 8, mode, tim)].relative_error
        if n == 16 and coarse > 1e-11:
            assert r.relative_error < coarse
    # the fourth mode on 16 elements: EB 1.5e-4, curvature-18 1.1e-9
    assert f[("euler-bernoulli", 16, "omega_4", False)].relative_error < 2e-4
    assert f[("curvature-18", 16, "omega_4", False)].relative_error < 2e-9


def test_beta_l_are_the_textbook_roots():
    # beta_n L to 4 decimals: 1.8751, 4.6941, 7.8548, 10.9955 (e.g. Blevins, table 8-1)
    assert [round(b, 4) for b in euler_bernoulli_cantilever_beta_l(4)] == [1.8751, 4.6941, 7.8548, 10.9955]


def test_format(rows):
    text = format_verification_table(rows)
    lines = text.splitlines()
    assert len([ln for ln in lines if ln.startswith(KINDS)]) == len(rows)
    assert "slender" in text and "kappa G A" in text
