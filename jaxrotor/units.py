"""Unit conversions between SI (used everywhere inside jaxrotor) and engineering units.

Inside the package every quantity is SI: m, kg, s, rad, rad/s, N/m, N·s/m, kg·m (unbalance).
Engineering units (rpm, mm, g·mm, µm, cpm, Hz) appear only at the edges (model files, the command
line, reports and plots) and are converted here, in one place.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

#: 1 rpm in rad/s.
RPM = 2.0 * math.pi / 60.0
#: 1 mm in m.
MM = 1.0e-3
#: 1 µm in m.
UM = 1.0e-6
#: 1 g·mm in kg·m.
G_MM = 1.0e-6
#: 1 degree in rad.
DEG = math.pi / 180.0


def _arr(x):
    """Lists and tuples become numpy arrays; scalars and arrays (numpy or JAX) pass through."""
    return np.asarray(x, dtype=np.float64) if isinstance(x, list | tuple) else x


def rpm_to_rad_s(rpm):
    """Shaft speed in rpm -> rad/s."""
    return _arr(rpm) * RPM


def rad_s_to_rpm(omega):
    """Angular speed in rad/s -> rpm (also rad/s -> cpm for frequencies)."""
    return _arr(omega) / RPM


def hz_to_cpm(f_hz):
    """Frequency in Hz -> cycles per minute (cpm)."""
    return _arr(f_hz) * 60.0


def rad_s_to_hz(omega):
    """Angular frequency in rad/s -> Hz."""
    return _arr(omega) / (2.0 * math.pi)


def mm_to_m(x):
    return _arr(x) * MM


def m_to_mm(x):
    return _arr(x) / MM


def m_to_um(x):
    return _arr(x) / UM


def um_to_m(x):
    return _arr(x) * UM


def gmm_to_kgm(u):
    """Unbalance in g·mm -> kg·m."""
    return _arr(u) * G_MM


def kgm_to_gmm(u):
    """Unbalance in kg·m -> g·mm."""
    return _arr(u) / G_MM


def deg_to_rad(a):
    return _arr(a) * DEG


def rad_to_deg(a):
    return _arr(a) / DEG


class Suffix(NamedTuple):
    """A model-file unit: key suffix ``_<code>``, label, and the conversions to and from SI."""

    label: str
    to_si: Callable[[Any], Any]
    from_si: Callable[[Any], Any]


#: The units of model-file keys (``jaxrotor.elements.Field.unit``), by suffix code.
SUFFIXES: dict[str, Suffix] = {
    "mm": Suffix("mm", mm_to_m, m_to_mm),
    "rpm": Suffix("rpm", rpm_to_rad_s, rad_s_to_rpm),
    "deg": Suffix("deg", deg_to_rad, rad_to_deg),
    "g_mm": Suffix("g mm", gmm_to_kgm, kgm_to_gmm),
}
