"""Timoshenko shaft element: bending in two planes, shear, rotary inertia, gyroscopics, torsion.

DOF order (10 per element, 5 per node, SI units)::

    [u1, v1, theta_x1, theta_y1, theta_z1, u2, v2, theta_x2, theta_y2, theta_z2]

``u``, ``v``: lateral displacements along global X and Y (m); ``theta_x``, ``theta_y``: rotations
about X and Y (rad); ``theta_z``: twist about the shaft axis Z (rad). The shaft spins about +Z.
In the X-Z plane the bending slope is ``theta_y`` (= du/dz for a thin beam); in the Y-Z plane it is
``-theta_x`` (= dv/dz). So the plane vectors are ``qx = [u1, theta_y1, u2, theta_y2]`` and
``qy = [v1, -theta_x1, v2, -theta_x2]``.

Bending uses the interdependent interpolation element (IIE) of Friedman & Kosmatka (1993),
"An improved two-node Timoshenko beam finite element", Computers & Structures 47, 473-481, with
xi = z/L and shear parameter Phi = 12 E I / (kappa G A L^2)::

    N_w   = 1/(1+Phi) [2xi^3 - 3xi^2 - Phi xi + 1 + Phi,  L(xi^3 - (2+Phi/2)xi^2 + (1+Phi/2)xi),
                       -2xi^3 + 3xi^2 + Phi xi,          L(xi^3 - (1-Phi/2)xi^2 - (Phi/2)xi)]
    N_psi = 1/(1+Phi) [6(xi^2 - xi)/L,  3xi^2 - (4+Phi)xi + 1 + Phi,  -6(xi^2 - xi)/L,
                       3xi^2 - (2-Phi)xi]

These are the exact static solutions of the Timoshenko beam, so the stiffness is exact and the
consistent mass matrices follow from the kinetic energy (Nelson 1980, "A finite rotating shaft
element using Timoshenko beam theory", J. Mech. Des. 102, 793-803)::

    M = int rho A (N_u^T N_u + N_v^T N_v) + rho I (N_tx^T N_tx + N_ty^T N_ty) + rho J N_tz^T N_tz dz
    K = int E I (N_tx'^T N_tx' + N_ty'^T N_ty') + kappa G A (g_x^T g_x + g_y^T g_y)
            + G J N_tz'^T N_tz' dz
    G = int rho J (N_tx^T N_ty - N_ty^T N_tx) dz          (gyroscopic, per rad/s of spin)

with shear strains g_x = N_u' - N_ty and g_y = N_v' + N_tx, and J = 2 I the polar moment. The
equation of motion of a shaft spinning at Omega (rad/s, signed about +Z) is
``M q'' + Omega G q' + K q = f``; for a rigid disk the same G gives the familiar
``I_p Omega [[0, 1], [-1, 0]]`` on ``[theta_x, theta_y]``. The integrands are polynomials of
degree <= 6 in xi, so 4-point Gauss-Legendre quadrature is exact.

Torsion: linear twist, ``M_t = rho J L / 6 [[2, 1], [1, 2]]``, ``K_t = G J / L [[1, -1], [-1, 1]]``.

Switches: ``shear=False`` gives Phi = 0 and no shear energy (Euler-Bernoulli/Rayleigh stiffness);
``rotary_inertia=False`` drops the rho I terms and the gyroscopic matrix (Euler-Bernoulli mass).

Shear coefficient (Cowper 1966, "The shear coefficient in Timoshenko's beam theory", J. Appl.
Mech. 33, 335-340) for a circular tube with m = d_i/d_o and nu = E/(2G) - 1::

    kappa = 6 (1 + nu)(1 + m^2)^2 / ((7 + 6 nu)(1 + m^2)^2 + (20 + 12 nu) m^2)

which is 6(1+nu)/(7+6nu) for a solid section.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

# 4-point Gauss-Legendre on [0, 1].
_GP, _GW = np.polynomial.legendre.leggauss(4)
_XI = 0.5 * (_GP + 1.0)
_WXI = 0.5 * _GW

# Plane selection matrices: qx = PX q, qy = PY q (local 10-DOF q).
PX = np.zeros((4, 10))
PX[0, 0], PX[1, 3], PX[2, 5], PX[3, 8] = 1.0, 1.0, 1.0, 1.0
PY = np.zeros((4, 10))
PY[0, 1], PY[1, 2], PY[2, 6], PY[3, 7] = 1.0, -1.0, 1.0, -1.0
PZ = np.zeros((2, 10))
PZ[0, 4], PZ[1, 9] = 1.0, 1.0


def section_properties(
    d_outer: ArrayLike, d_inner: ArrayLike
) -> tuple[ArrayLike, ArrayLike, ArrayLike]:
    """Area A (m^2), second moment I (m^4) and polar moment J = 2 I (m^4) of a circular tube."""
    area = jnp.pi * (d_outer**2 - d_inner**2) / 4.0
    inertia = jnp.pi * (d_outer**4 - d_inner**4) / 64.0
    return area, inertia, 2.0 * inertia


def shear_coefficient(
    d_outer: ArrayLike, d_inner: ArrayLike, young: ArrayLike, shear_modulus: ArrayLike
) -> ArrayLike:
    """Cowper's shear coefficient of a circular tube (solid: 6(1+nu)/(7+6nu))."""
    nu = young / (2.0 * shear_modulus) - 1.0
    m2 = (d_inner / d_outer) ** 2
    a = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m2)


def _shape(xi, length, phi):
    """N_w, N_psi and their z-derivatives at xi, each shape (4,)."""
    L = length
    f = 1.0 / (1.0 + phi)
    nw = f * jnp.array(
        [
            2 * xi**3 - 3 * xi**2 - phi * xi + 1 + phi,
            L * (xi**3 - (2 + phi / 2) * xi**2 + (1 + phi / 2) * xi),
            -2 * xi**3 + 3 * xi**2 + phi * xi,
            L * (xi**3 - (1 - phi / 2) * xi**2 - (phi / 2) * xi),
        ]
    )
    dnw = (f / L) * jnp.array(
        [
            6 * xi**2 - 6 * xi - phi,
            L * (3 * xi**2 - (4 + phi) * xi + (1 + phi / 2)),
            -6 * xi**2 + 6 * xi + phi,
            L * (3 * xi**2 - (2 - phi) * xi - phi / 2),
        ]
    )
    npsi = f * jnp.array(
        [
            6 * (xi**2 - xi) / L,
            3 * xi**2 - (4 + phi) * xi + 1 + phi,
            -6 * (xi**2 - xi) / L,
            3 * xi**2 - (2 - phi) * xi,
        ]
    )
    dnpsi = (f / L) * jnp.array(
        [
            6 * (2 * xi - 1) / L,
            6 * xi - (4 + phi),
            -6 * (2 * xi - 1) / L,
            6 * xi - (2 - phi),
        ]
    )
    return nw, dnw, npsi, dnpsi


def shaft_element(
    length: ArrayLike,
    d_outer: ArrayLike,
    d_inner: ArrayLike,
    rho: ArrayLike,
    young: ArrayLike,
    shear_modulus: ArrayLike,
    *,
    shear: bool = True,
    rotary_inertia: bool = True,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """Mass, stiffness and unit-speed gyroscopic matrices (10 x 10) of ONE shaft element.

    Args:
      length: element length L (m).
      d_outer, d_inner: outer and inner diameters (m); ``d_inner = 0`` for a solid section.
      rho, young, shear_modulus: density (kg/m^3), Young's modulus E and shear modulus G (Pa).
      shear: include shear deformation (Timoshenko); ``False`` for Euler-Bernoulli/Rayleigh.
      rotary_inertia: include rotary inertia and gyroscopics; ``False`` for Euler-Bernoulli.

    Returns:
      ``(M, K, G)`` in the DOF order of the module docstring; ``G`` multiplies the signed spin
      speed (rad/s) and is skew-symmetric.
    """
    area, inertia, polar = section_properties(d_outer, d_inner)
    if shear:
        kappa = shear_coefficient(d_outer, d_inner, young, shear_modulus)
        phi = 12.0 * young * inertia / (kappa * shear_modulus * area * length**2)
    else:
        kappa = 0.0
        phi = 0.0 * length

    def integrand(xi):
        nw, dnw, npsi, dnpsi = _shape(xi, length, phi)
        nu, nv = nw @ PX, nw @ PY
        nty, ntx = npsi @ PX, -(npsi @ PY)
        dnty, dntx = dnpsi @ PX, -(dnpsi @ PY)
        m = rho * area * (jnp.outer(nu, nu) + jnp.outer(nv, nv))
        k = young * inertia * (jnp.outer(dntx, dntx) + jnp.outer(dnty, dnty))
        g = jnp.zeros((10, 10))
        if rotary_inertia:
            m = m + rho * inertia * (jnp.outer(ntx, ntx) + jnp.outer(nty, nty))
            g = rho * polar * (jnp.outer(ntx, nty) - jnp.outer(nty, ntx))
        if shear:
            gx = dnw @ PX - nty
            gy = dnw @ PY + ntx
            k = k + kappa * shear_modulus * area * (jnp.outer(gx, gx) + jnp.outer(gy, gy))
        return m, k, g

    ms, ks, gs = jax.vmap(integrand)(jnp.asarray(_XI))
    w = jnp.asarray(_WXI)[:, None, None] * length
    m, k, g = (w * ms).sum(0), (w * ks).sum(0), (w * gs).sum(0)

    tm = rho * polar * length / 6.0 * jnp.array([[2.0, 1.0], [1.0, 2.0]])
    tk = shear_modulus * polar / length * jnp.array([[1.0, -1.0], [-1.0, 1.0]])
    m = m + PZ.T @ tm @ PZ
    k = k + PZ.T @ tk @ PZ
    return m, k, g


def shaft_elements(
    lengths: ArrayLike,
    d_outer: ArrayLike,
    d_inner: ArrayLike,
    rho: ArrayLike,
    young: ArrayLike,
    shear_modulus: ArrayLike,
    *,
    shear: bool = True,
    rotary_inertia: bool = True,
) -> tuple[jax.Array, jax.Array, jax.Array]:
    """``shaft_element`` batched over a leading element axis: three arrays of shape (n, 10, 10)."""
    n = jnp.shape(lengths)[0]
    b = lambda x: jnp.broadcast_to(x, (n,))  # noqa: E731
    return jax.vmap(lambda *a: shaft_element(*a, shear=shear, rotary_inertia=rotary_inertia))(
        b(lengths), b(d_outer), b(d_inner), b(rho), b(young), b(shear_modulus)
    )
