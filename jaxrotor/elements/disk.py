"""Rigid disk at a node: mass, transverse and polar inertia, gyroscopic coupling.

DOF order (one node): ``[u, v, theta_x, theta_y, theta_z]`` (m, m, rad, rad, rad).

Kinetic energy of a thin rigid disk spinning at Omega about +Z with small tilts (Lalanne &
Ferraris, "Rotordynamics Prediction in Engineering", 2nd ed., Wiley 1998, ch. 2)::

    M = diag(m, m, I_t, I_t, I_p)
    G = I_p [[0, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 0, 0, 1, 0], [0, 0, -1, 0, 0], [0, 0, 0, 0, 0]]

so that the moments are ``M_x = I_t theta_x'' + I_p Omega theta_y'`` and
``M_y = I_t theta_y'' - I_p Omega theta_x'``; ``G`` multiplies the signed spin (rad/s). The polar
inertia also enters the torsional DOF ``theta_z``.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

_GYRO = np.zeros((5, 5))
_GYRO[2, 3], _GYRO[3, 2] = 1.0, -1.0


def disk_element(mass, polar_inertia, transverse_inertia):
    """``(M, G)`` (5 x 5 each) of ONE rigid disk; ``G`` per rad/s of signed spin."""
    m = jnp.diag(jnp.stack([mass, mass, transverse_inertia, transverse_inertia, polar_inertia]))
    g = polar_inertia * jnp.asarray(_GYRO)
    return m, g
