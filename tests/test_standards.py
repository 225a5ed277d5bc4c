"""Tests for jaxrotor.design.standards: API 617/684, ISO 21940-11, ISO 20816-3 / 7919-3 formulas.

Reference numbers are from the physics notes (sections 0, 4 and 5.1): the seed's test unbalances
(2 x 6350 W/N), the chiller A1 limits, the G2.5 totals and the Jeffcott half-power AF.

Tolerances (tests/helpers.py, "tolerances"): every formula is a handful of correctly rounded
operations on exact inputs, so the comparisons with the same formula written out use
``rtol = 1e-15`` (one or two operations) or ``1e-14`` (up to ~40 EPS: a chain of unit
conversions, a sqrt); numbers printed in the standards or the notes are compared by rounding
to the printed digits (exact), or to half a unit of the last printed digit. Root finding
(brentq) uses xtol 1e-15, so the half-power frequencies and the amplification factor are
limited by rounding only (1e-12: the peak formula's sqrt(1 - zeta^2) and the root's
conditioning 1/zeta). Exact equality for table values returned as given.
"""

import math

import jax
import numpy as np
import pytest
from scipy.optimize import brentq

import jaxrotor  # noqa: F401  (enables float64)
from jaxrotor import units
from jaxrotor.design import standards as st

DRIVER_KG, DRIVER_RPM = 308.35, 3420.0
DRIVEN_KG, DRIVEN_RPM = 18.37, 11845.0


# ----------------------------------------------------------------------------- API unbalance
def test_api_test_unbalance_reproduces_the_seed():
    # Notes section 0: U_M1 - U_M2 = 1145.5 and U_I = 19.7 g mm are 2 x 6350 W/N.
    u1 = st.api_unbalance_gmm(DRIVER_KG, DRIVER_RPM, multiplier=st.API_TEST_MULTIPLIER)
    u2 = st.api_unbalance_gmm(DRIVEN_KG, DRIVEN_RPM, multiplier=st.API_TEST_MULTIPLIER)
    assert round(float(u1), 1) == 1145.0
    assert round(float(u2), 2) == 19.70
    np.testing.assert_allclose(float(u1), 2 * 6350 * DRIVER_KG / DRIVER_RPM, rtol=1e-14)


def test_api_unbalance_si_form():
    omega = units.rpm_to_rad_s(DRIVER_RPM)
    u = st.api_unbalance(DRIVER_KG, omega)
    np.testing.assert_allclose(float(u), 6350e-6 * DRIVER_KG / DRIVER_RPM, rtol=1e-14)  # kg m
    # 6350 W/N is e Omega = 0.665 mm/s: ISO grade G0.67 for W = the rotor mass.
    np.testing.assert_allclose(st.API_UNBALANCE_VELOCITY, 6350e-6 * 2 * math.pi / 60, rtol=1e-15)
    np.testing.assert_allclose(float(u), st.API_UNBALANCE_VELOCITY * DRIVER_KG / omega, rtol=1e-15)
    # broadcasting, and a gradient that is U / W.
    us = st.api_unbalance(np.array([1.0, 2.0]), np.array([100.0, 200.0]), multiplier=4.0)
    np.testing.assert_allclose(np.asarray(us), 4 * st.API_UNBALANCE_VELOCITY / 100.0 * np.ones(2))
    g = jax.grad(lambda m: st.api_unbalance(m, omega))(DRIVER_KG)
    np.testing.assert_allclose(float(g), float(u) / DRIVER_KG, rtol=1e-14)


def test_api_unbalance_speed_cap():
    # ROSS's floor max(6350 W/N, 0.254 W) g mm = N capped at 25 000 rpm.
    w = 10.0
    capped = st.api_unbalance_gmm(w, 30000.0, speed_cap_rpm=25000.0)
    np.testing.assert_allclose(float(capped), 0.254 * w, rtol=1e-14)
    below = st.api_unbalance_gmm(w, 12000.0, speed_cap_rpm=25000.0)
    np.testing.assert_allclose(float(below), 6350 * w / 12000.0, rtol=1e-14)
    np.testing.assert_allclose(st.API_UNBALANCE_SPEED_CAP, units.rpm_to_rad_s(25000.0))


@pytest.mark.parametrize(
    "kwargs",
    [dict(mass=-1.0, speed=10.0), dict(mass=1.0, speed=0.0), dict(mass=1.0, speed=float("nan"))],
)
def test_api_unbalance_rejects_bad_input(kwargs):
    with pytest.raises(ValueError, match="api_unbalance"):
        st.api_unbalance(**kwargs)


# ----------------------------------------------------------------------------- API A1
def test_api_vibration_limit_chiller():
    a_driver = st.api_vibration_limit_um(DRIVER_RPM)
    a_driven = st.api_vibration_limit_um(DRIVEN_RPM)
    assert round(float(a_driver), 1) == 47.6
    assert round(float(a_driven), 1) == 25.6
    np.testing.assert_allclose(float(a_driver), 25.4 * math.sqrt(12000 / DRIVER_RPM), rtol=1e-14)
    si = st.api_vibration_limit(units.rpm_to_rad_s(DRIVEN_RPM))
    np.testing.assert_allclose(float(si), float(a_driven) * 1e-6, rtol=1e-14)
    # At 12000 rpm A1 is exactly 1 mil.
    np.testing.assert_allclose(float(st.api_vibration_limit_um(12000.0)), 25.4, rtol=1e-15)


def test_api_vibration_limit_cap():
    capped = st.api_vibration_limit_um(np.array([DRIVER_RPM, DRIVEN_RPM, 20000.0]), cap_um=25.4)
    np.testing.assert_allclose(
        np.asarray(capped), [25.4, 25.4, 25.4 * math.sqrt(12000 / 20000.0)], rtol=1e-14
    )
    np.testing.assert_allclose(st.API_A1_CAP, 25.4e-6)


# ----------------------------------------------------------------------------- AF and SM
def _jeffcott(r, zeta):
    return r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


def _jeffcott_af(zeta):
    """Exact half-power AF of the Jeffcott curve |X|/e (notes 5.1), by root finding."""
    r_peak = 1.0 / math.sqrt(1 - 2 * zeta**2)
    peak = _jeffcott(r_peak, zeta)
    f = lambda r: _jeffcott(r, zeta) - peak / math.sqrt(2)  # noqa: E731
    r1, r2 = brentq(f, 0.5, r_peak, xtol=1e-15), brentq(f, r_peak, 2.0, xtol=1e-15)
    return r_peak / (r2 - r1), r_peak, peak


def test_amplification_factor_jeffcott():
    zeta = 0.02
    af_exact, r_peak, peak = _jeffcott_af(zeta)
    assert round(af_exact, 2) == 24.96  # notes 5.1
    np.testing.assert_allclose(peak, 1 / (2 * zeta * math.sqrt(1 - zeta**2)), rtol=1e-12)
    wn = 316.228  # rad/s; AF does not depend on the unit
    r = np.linspace(0.5, 1.5, 2001)  # 80 samples across the half-power band
    res = st.amplification_factor(wn * r, 100e-6 * _jeffcott(r, zeta))
    # Discretisation model of the sampled curve (dr = 5e-4, half-power band 2 zeta = 0.04 wide):
    # a raw sample lies within dr/2 of r_peak, low by at most ~(dr/2)^2 / (2 zeta^2) = 8e-5
    # relative (rtol 1e-4 on the peak; the library's parabola through the sampled maximum and
    # its neighbours does better), the parabola's vertex is within ~dr^2 / zeta = 1e-5 of the
    # critical speed (rtol 1e-5), and AF = r_peak / (band width) inherits the linearly
    # interpolated half-power crossings' error, dr^2 / (8 zeta) / 0.04 ~ 2e-5, plus the peak's
    # error through the level peak / sqrt(2): ~1e-4 relative (rtol 2e-4)
    np.testing.assert_allclose(res.factor, af_exact, rtol=2e-4)
    np.testing.assert_allclose(res.critical_speed, wn * r_peak, rtol=1e-5)
    np.testing.assert_allclose(res.peak, 100e-6 * peak, rtol=1e-4)
    assert res.lower < res.critical_speed < res.upper
    # A coarse, non-uniform grid still gives the AF to a few 1e-3.
    rng = np.random.default_rng(3)
    rc = np.sort(np.concatenate([np.linspace(0.5, 1.5, 201), rng.uniform(0.9, 1.1, 60)]))
    coarse = st.amplification_factor(rc, _jeffcott(rc, zeta))
    np.testing.assert_allclose(coarse.factor, af_exact, rtol=5e-3)


def test_amplification_factor_window_and_errors():
    r = np.linspace(0.2, 3.0, 1401)
    two = _jeffcott(r, 0.05) + 0.5 * _jeffcott(r / 2.0, 0.03)  # peaks near 1 and 2
    hi = st.amplification_factor(r, two, window=(1.6, 2.4))
    assert 1.9 < hi.critical_speed < 2.1
    with pytest.raises(ValueError, match="end of the curve"):
        st.amplification_factor(r[r < 0.9], _jeffcott(r[r < 0.9], 0.02))
    rising_then_flat = np.r_[np.linspace(0.1, 1.0, 100), np.linspace(1.0, 0.9, 100)[1:]]
    with pytest.raises(ValueError, match="does not fall to 0.707 x peak above"):
        st.amplification_factor(np.arange(199.0), rising_then_flat)
    with pytest.raises(ValueError, match="increasing"):
        st.amplification_factor(r[::-1], two)


def test_required_separation_margin():
    assert st.required_separation_margin(2.4, "below") == 0.0
    assert st.required_separation_margin(2.4, "above") == 0.0
    shape = 0.17 * (1 - 1 / (10.0 - 1.5))
    np.testing.assert_allclose(st.required_separation_margin(10.0, "below"), shape, rtol=1e-15)
    np.testing.assert_allclose(
        st.required_separation_margin(10.0, "above"), 0.10 + shape, rtol=1e-15
    )
    assert st.required_separation_margin(1e6, "below") == 0.16
    assert st.required_separation_margin(1e6, "above") == 0.26
    with pytest.raises(ValueError, match="side"):
        st.required_separation_margin(10.0, "inside")


def test_separation_margin():
    below = st.separation_margin(2000.0, 10.0, 3000.0, 3600.0)
    assert below.side == "below"
    np.testing.assert_allclose(below.actual, 0.5)
    assert below.passes
    above = st.separation_margin(3800.0, 10.0, 3000.0, 3600.0)
    assert above.side == "above" and not above.passes  # 5.6 % < 25 %
    np.testing.assert_allclose(above.actual, 200.0 / 3600.0)
    inside = st.separation_margin(3300.0, 2.0, 3000.0, 3600.0)
    assert inside.side == "inside" and inside.passes  # AF < 2.5: critically damped
    assert not st.separation_margin(3300.0, 5.0, 3000.0, 3600.0).passes


# ----------------------------------------------------------------------------- ISO 21940-11
def test_iso_permissible_unbalance_chiller():
    u1 = st.iso_permissible_unbalance_gmm("G2.5", DRIVER_KG, DRIVER_RPM)
    u2 = st.iso_permissible_unbalance_gmm("G2.5", DRIVEN_KG, DRIVEN_RPM)
    assert round(float(u1)) == 2152
    assert round(float(u2), 1) == 37.0
    # 1000 G m / Omega = 9549 G m / n (g mm, G in mm/s).
    np.testing.assert_allclose(
        float(u1), 1000 * 2.5 * DRIVER_KG / (DRIVER_RPM * math.pi / 30), rtol=1e-14
    )
    np.testing.assert_allclose(float(u1), 9549.3 * 2.5 * DRIVER_KG / DRIVER_RPM, rtol=1e-5)
    same = st.iso_permissible_unbalance_gmm(2.5, DRIVER_KG, DRIVER_RPM)  # G in mm/s
    np.testing.assert_allclose(float(same), float(u1), rtol=1e-15)
    omega = units.rpm_to_rad_s(DRIVER_RPM)
    si = st.iso_permissible_unbalance(2.5e-3, DRIVER_KG, omega)  # G in m/s
    np.testing.assert_allclose(float(si), float(u1) * 1e-6, rtol=1e-15)
    e = st.iso_permissible_eccentricity("G2.5", omega)
    np.testing.assert_allclose(float(e), float(si) / DRIVER_KG, rtol=1e-15)


def test_iso_grades():
    assert list(st.ISO_GRADES)[-3:] == ["G2.5", "G1", "G0.4"]
    assert st.iso_grade("G6.3") == 6.3e-3 and st.iso_grade("g0.4") == 0.4e-3
    assert st.iso_grade("2.5") == 2.5e-3
    assert set(st.ISO_GRADE_EXAMPLES) == set(st.ISO_GRADES)
    assert "turbo-compressors" in st.ISO_GRADE_EXAMPLES["G2.5"]
    # ratios of successive grades are 2.5 (the series of the standard)
    g = np.array(list(st.ISO_GRADES.values()))
    # the standard's grades are rounded preferred numbers (6.3 / 2.5 = 2.52): 3 %, not rounding
    np.testing.assert_allclose(g[:-1] / g[1:], 2.5, rtol=0.03)
    with pytest.raises(ValueError, match="unknown grade"):
        st.iso_grade("G3")


def test_allocation():
    np.testing.assert_allclose(np.asarray(st.allocate(10.0, [1.0, 3.0])), [2.5, 7.5])
    a, b = st.iso_bearing_allocation(100.0, 0.5, 0.5)
    np.testing.assert_allclose([float(a), float(b)], [50.0, 50.0])
    a, b = st.iso_bearing_allocation(100.0, 0.2, 0.8)  # centre of mass nearer A: A carries more
    np.testing.assert_allclose([float(a), float(b)], [70.0, 30.0])  # 80 % clipped to 70 %
    a, b = st.iso_bearing_allocation(100.0, 0.2, 0.8, limits=None)
    np.testing.assert_allclose([float(a), float(b)], [80.0, 20.0])
    with pytest.raises(ValueError, match="shares"):
        st.allocate(1.0, [0.0, 0.0])


# ----------------------------------------------------------------------------- ISO 20816 / 7919
def test_iso20816_3_zones():
    z = lambda v: st.iso20816_3_zone(v * 1e-3, group=1, support="rigid")  # noqa: E731
    assert [z(v) for v in (1.0, 2.2, 3.0, 4.4, 5.0, 7.0, 9.0)] == list("AABBCCD")
    bounds = st.ISO20816_3_VELOCITY_BOUNDARIES[(1, "rigid")]
    assert [st.iso20816_3_zone(b) for b in bounds] == list("BCD")  # boundary: upper zone
    assert st.iso20816_3_zone(3.0e-3, 1, "flexible") == "A"
    assert st.iso20816_3_zone(3.0e-3, 2, "rigid") == "C"
    with pytest.raises(ValueError, match="group"):
        st.iso20816_3_zone(1e-3, 3, "rigid")


def test_iso7919_3_shaft_displacement():
    b = [float(x) for x in st.iso7919_3_boundaries_um(DRIVEN_RPM)]
    assert [round(x) for x in b] == [44, 83, 121]  # notes section 4
    np.testing.assert_allclose(b, np.array([4800, 9000, 13200]) / math.sqrt(DRIVEN_RPM), rtol=1e-14)
    omega = units.rpm_to_rad_s(DRIVEN_RPM)
    assert st.iso7919_3_zone(30e-6, omega) == "A"
    assert st.iso7919_3_zone(60e-6, omega) == "B"
    assert st.iso7919_3_zone(100e-6, omega) == "C"
    assert st.iso7919_3_zone(200e-6, omega) == "D"
