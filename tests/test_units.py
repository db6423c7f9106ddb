"""Quantities with units: parsing to SI and dimension checks (pkm_ked.units)."""

from __future__ import annotations

import math

import pytest

from pkm_ked import units as U
from pkm_ked.errors import ModelError


@pytest.mark.parametrize("text, dim, si", [
    # the examples of docs/robot_file.md; SI values by the SI prefix definitions
    ("23 N/um", U.STIFFNESS, 23e6),
    ("875 mm", U.LENGTH, 0.875),
    ("20 MN*m/rad", U.ROT_STIFFNESS, 20e6),
    ("40 deg", U.ANGLE, 40 * math.pi / 180),
    ("7.9 g/cm^3", U.DENSITY, 7900.0),
    ("20 kPa", U.PRESSURE, 20e3),
    ("1.96e11 Pa", U.PRESSURE, 1.96e11),
    ("9.81 m/s^2", U.ACCELERATION, 9.81),
    ("1.2 kg*m^2", U.INERTIA, 1.2),
    ("178.65 kg", U.MASS, 178.65),
    ("210 GPa", U.PRESSURE, 210e9),
    ("5 µm", U.LENGTH, 5e-6),      # U+00B5 micro sign
    ("5 μm", U.LENGTH, 5e-6),      # U+03BC Greek mu
    ("3 nm", U.LENGTH, 3e-9),
    ("2 cm", U.LENGTH, 0.02),
    ("1 m²", U.LENGTH**2, 1.0),
    ("1 mm^4", U.LENGTH**4, 1e-12),
    ("1 N·m/rad", U.ROT_STIFFNESS, 1.0),
    ("2 mrad", U.ANGLE, 2e-3),
    ("-9.81 m/s^2", U.ACCELERATION, -9.81),
    ("+.5 m", U.LENGTH, 0.5),
    ("6 Hz", U.FREQUENCY, 6.0),
    ("1 kN/mm", U.STIFFNESS, 1e6),
])
def test_parse_to_si(text, dim, si):
    assert U.to_si(text, dim) == pytest.approx(si, rel=1e-15)


def test_decimal_prefixes_are_exact():
    # 7.9 g/cm^3 is exactly 7900 kg/m^3 and 0.1 mm exactly 1e-4 m: prefixes are powers of ten
    assert U.to_si("7.9 g/cm^3", U.DENSITY) == 7900.0
    assert U.to_si("0.1 mm", U.LENGTH) == 1e-4


@pytest.mark.parametrize("value", [3, 3.5, 0, -2])
def test_bare_numbers_are_si(value):
    assert U.to_si(value, U.LENGTH) == value
    assert U.to_si(value, U.ANGLE) == value


@pytest.mark.parametrize("text, dim, expected_words", [
    ("20 MN*m/rad", U.STIFFNESS, "N/m"),     # rotational where translational is wanted
    ("23 N/um", U.ROT_STIFFNESS, "N*m/rad"),
    ("20 MN*m", U.ROT_STIFFNESS, "N*m/rad"),  # forgot the /rad
    ("40 mm", U.ANGLE, "angle"),
    ("40 deg", U.LENGTH, "length"),
    ("9.81 m/s", U.ACCELERATION, "m/s^2"),
])
def test_wrong_dimension(text, dim, expected_words):
    with pytest.raises(U.UnitError) as info:
        U.to_si(text, dim)
    err = info.value
    assert isinstance(err, ModelError)
    assert expected_words in err.expected
    assert text in err.got
    assert "wrong dimension" in str(err)


def test_hints_for_rad():
    with pytest.raises(U.UnitError) as info:
        U.to_si("20 MN*m", U.ROT_STIFFNESS)
    assert "/rad" in info.value.hint
    with pytest.raises(U.UnitError) as info:
        U.to_si("20 N/mm/rad", U.STIFFNESS)
    assert "drop" in info.value.hint


@pytest.mark.parametrize("value", ["abc", "3 furlong", "3 mdeg", "3 m^x", "", "3 N m", True,
                                   [1], None, "nan m", "1e400 m"])
def test_unreadable(value):
    with pytest.raises(U.UnitError):
        U.to_si(value, U.LENGTH)


def test_format_dim():
    assert U.format_dim(U.STIFFNESS) == "translational stiffness (N/m)"
    assert U.format_dim(U.Dim(m=1, s=-1)) == "m/s"
    assert U.format_dim(U.Dim(kg=1, m=2, s=-1)) == "m^2*kg/s"
