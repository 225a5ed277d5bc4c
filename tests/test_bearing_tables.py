"""Speed tables of 8-coefficient bearings (``jaxrotor.elements.bearing``): the ``"spline"``
interpolation against scipy's not-a-knot ``CubicSpline`` (the same spline: FITPACK's
interpolating spline, ROSS's curve), its extrapolation and clamping, its derivatives, the model
file, and a bearing with a spline table inside the compiled unbalance sweep.

Error model of the spline comparisons: both codes solve the same n x n system for the second
derivatives ``M`` (scipy: banded LU, jaxrotor: dense LU), each to ``cond(A) EPS |M|``; the
evaluation is ~10 correctly rounded operations on terms of size ``|y|`` and ``h^2 |M| / 6``:
``|S - S_ref| <= (cond(A) + 10) EPS (max|y| + h^2 max|M|)`` per unit of the weights, which grow
as ``(1 + |t|)^3`` outside the table (``t`` the position in the end segment).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_close_by_estimate, within
from scipy.interpolate import CubicSpline

import jaxrotor as jr
from jaxrotor import io
from jaxrotor.elements.bearing import interpolate_coefficients, spline_moments
from jaxrotor.units import rpm_to_rad_s

RNG = np.random.default_rng(17)
TABLES = {
    2: np.array([100.0, 400.0]),
    3: np.array([100.0, 250.0, 400.0]),
    6: np.array([100.0, 150.0, 230.0, 300.0, 380.0, 500.0]),
}


def _table(n: int) -> np.ndarray:
    """(8, n) coefficients of realistic size: stiffnesses ~1e8 N/m, dampings ~1e5 N s/m."""
    scale = np.array([1e8, 3e7, -3e7, 1.2e8, 1e5, 1e4, 1e4, 1.1e5])[:, None]
    return scale * (1.0 + 0.5 * RNG.standard_normal((8, n)))


@jax.jit
def _values(speeds, table, x):
    """All 8 coefficients at each x (spline; extrapolating), one compiled program per n."""
    m = spline_moments(speeds, table)

    def one(s):
        k, c = interpolate_coefficients(speeds, table, s, False, m, extrapolate=True)
        return jnp.concatenate([k.ravel(), c.ravel()])

    return jax.vmap(one)(x).T


def _bound(speeds, table, x) -> np.ndarray:
    """The module's error model, per coefficient row, for the points x."""
    ref = CubicSpline(speeds, table, axis=1, bc_type="not-a-knot")
    h = np.diff(speeds)
    moments = np.abs(ref(speeds, 2)).max(1)
    n = speeds.size
    cond = 1.0
    if n > 2:  # the not-a-knot system of the moments, as the module builds it
        a = np.zeros((n, n))
        for i in range(1, n - 1):
            a[i, i - 1 : i + 2] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        if n == 3:
            a[0, :2], a[2, 1:] = (1.0, -1.0), (1.0, -1.0)
        else:
            a[0, :3] = -h[1], h[0] + h[1], -h[0]
            a[-1, -3:] = -h[-1], h[-2] + h[-1], -h[-2]
        cond = np.linalg.cond(a)
    t = np.maximum(speeds[0] - x, x - speeds[-1]).clip(0) / h.min()
    scale = np.abs(table).max(1)[:, None] + h.max() ** 2 * moments[:, None]
    return (cond + 10.0) * EPS * scale * (1.0 + t) ** 3


@pytest.mark.parametrize("n", sorted(TABLES))
def test_spline_is_scipys_not_a_knot_spline(n):
    speeds, table = TABLES[n], _table(n)
    inside = np.sort(np.r_[speeds, RNG.uniform(speeds[0], speeds[-1], 40)])
    outside = np.r_[speeds[0] - 60.0, speeds[-1] + 90.0]
    x = np.r_[inside, outside]
    ours = np.asarray(_values(jnp.asarray(speeds), jnp.asarray(table), jnp.asarray(x)))
    ref = CubicSpline(speeds, table, axis=1, bc_type="not-a-knot", extrapolate=True)(x)
    within(np.abs(ours - ref), _bound(speeds, table, x), f"spline {n} rows")
    # at the rows the spline is the table
    at_rows = np.asarray(_values(jnp.asarray(speeds), jnp.asarray(table), jnp.asarray(speeds)))
    within(np.abs(at_rows - table), _bound(speeds, table, speeds), f"rows {n}")


def test_spline_derivatives_are_scipys():
    """The spline is linear in the table: d S(x) / d table[:, j] is the spline of the unit row
    e_j (exactly, to the module's bound), and d S / d x is the spline's slope."""
    speeds, table = TABLES[6], _table(6)
    x = 275.0
    s_j, t_j = jnp.asarray(speeds), jnp.asarray(table)

    def kxx(tab, at):
        return _values(s_j, tab, jnp.reshape(at, (1,)))[0, 0]

    d_table = np.asarray(jax.grad(kxx)(t_j, x))[0]
    ref = CubicSpline(speeds, np.eye(6), axis=1, bc_type="not-a-knot")(x)
    within(np.abs(d_table - ref), _bound(speeds, np.eye(6), np.array([x]))[:, 0], "d/d table")
    d_speed = float(jax.grad(kxx, argnums=1)(t_j, x))
    slope = CubicSpline(speeds, table[0], bc_type="not-a-knot")(x, 1)
    # the slope errs as the values, per unit of the smallest segment
    bound = _bound(speeds, table, np.array([x]))[0, 0] / np.diff(speeds).min() * 3
    within(abs(d_speed - slope), bound, "d/d speed")


@jax.jit
def _clamped_and_strict(speeds, table, x):
    """kxx at x (clamp=True, then clamp=False) of a spline table, one compiled program."""
    m = spline_moments(speeds, table)
    clamped = interpolate_coefficients(speeds, table, x, True, m)[0][0, 0]
    strict = interpolate_coefficients(speeds, table, x, False, m)[0][0, 0]
    return clamped, strict


def test_clamp_holds_and_outside_is_nan():
    speeds, table = jnp.asarray(TABLES[6]), jnp.asarray(_table(6))
    lo, strict_lo = _clamped_and_strict(speeds, table, 0.0)
    hi, strict_hi = _clamped_and_strict(speeds, table, 900.0)
    assert float(lo) == float(table[0, 0]) and float(hi) == float(table[0, -1])
    assert np.isnan(float(strict_lo)) and np.isnan(float(strict_hi))


def _system(**bearing) -> jr.System:
    steel = jr.Material(rho=7800.0, E=2.1e11, G=8.1e10)
    shaft = jr.Shaft("s", lengths=[0.3, 0.3], outer_diameters=[0.05, 0.05], material=steel)
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("s", 1, mass=20.0, Ip=0.1, It=0.05)],
        bearings=[jr.Bearing("s", n, **bearing) for n in (0, 2)],
    )


SPEEDS = rpm_to_rad_s(np.array([1000.0, 2000.0, 3000.0, 4500.0, 6000.0]))  # exact in the file
KXX = np.array([2.0e7, 2.6e7, 3.5e7, 3.9e7, 4.2e7])
CXX = np.array([3.0e3, 2.5e3, 2.2e3, 2.1e3, 2.0e3])
TABLE = dict(speeds=SPEEDS, kxx=KXX, kyy=1.1 * KXX, cxx=CXX, cyy=CXX, kxy=0.1 * KXX)


def test_options_are_checked():
    with pytest.raises(ValueError, match="'interpolation' = 'cubic'"):
        jr.Bearing("s", 0, **TABLE, interpolation="cubic")
    with pytest.raises(ValueError, match="'clamp'.*'extrapolate'.*choose one"):
        jr.Bearing("s", 0, **TABLE, clamp=True, extrapolate=True)
    system = _system(**TABLE, interpolation="spline")
    with pytest.raises(ValueError, match="speed table covers 104.72..628.319 rad/s"):
        jr.assemble(system, 50.0)
    ext = _system(**TABLE, interpolation="spline", extrapolate=True)
    ref = CubicSpline(SPEEDS, KXX, bc_type="not-a-knot")(50.0)
    k00 = float(jr.assemble(ext, 50.0).K[0, 0])
    k = k00 - float(jr.assemble(_system(kxx=0.0), 0.0).K[0, 0])
    # K[0, 0] = shaft entry + kxx: the sum and the difference round at EPS of |K[0, 0]| each,
    # on top of the spline's own error (the module's bound)
    bound = 4 * EPS * abs(k00) + _bound(SPEEDS, KXX[None, :], np.array([50.0]))[0, 0]
    within(abs(k - ref), bound, "extrapolated")


def test_spline_table_in_the_compiled_sweep():
    """The sweep (one compiled program) evaluates the spline at every speed: its response
    equals that of constant bearings with scipy's spline values at each speed, to the two
    solves' error estimates (the coefficients agree to the module's bound, ~1e-15 relative,
    far below the estimates' floor)."""
    speeds = np.array([150.0, 275.0, 520.0])
    unb = [jr.Unbalance("s", 1, 1e-4, 0.0)]
    resp = jr.unbalance_response(_system(**TABLE, interpolation="spline"), unb, speeds)
    for i, w in enumerate(speeds):
        const = {
            k: float(CubicSpline(SPEEDS, v, bc_type="not-a-knot")(w))
            for k, v in TABLE.items()
            if k != "speeds"
        }
        one = jr.unbalance_response(_system(**const), unb, [w])
        assert_close_by_estimate(
            np.asarray(resp.amplitudes)[i],
            np.asarray(one.amplitudes)[0],
            np.asarray(resp.error_estimate)[i],
            np.asarray(one.error_estimate)[0],
            f"sweep spline at {w}",
        )


def test_model_file_round_trip():
    model = jr.Model("m", _system(**TABLE, interpolation="spline", extrapolate=True), ())
    text = io.dumps(model)
    assert 'interpolation = "spline"' in text and "extrapolate = true" in text
    again = io.loads(text)
    assert io.differences(model, again) == []
    b = again.system.bearings[0]
    assert b.interpolation == "spline" and b.extrapolate and not b.clamp
    with pytest.raises(io.ModelFileError, match="interpolation"):
        io.loads(text.replace('interpolation = "spline"', 'interpolation = "pchip"', 1))
