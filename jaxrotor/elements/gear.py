"""Spur gear mesh coupling lateral and torsional motion (Lee, Ha & Choi 2003; seed Eq. A.4).

DOFs coupled (global axes, both twists positive about the same global +Z axis)::

    q = [u1, v1, u2, v2, theta_z1, theta_z2]

gear 1 = driving gear (on the driving shaft), gear 2 = driven gear. With the line-of-action unit
vector n = (cos psi, sin psi), the mesh compression is ``delta = h . q`` with::

    h = [cos psi, sin psi, -cos psi, -sin psi, s r_b1, s r_b2]

and ``K = k_m h h^T``, ``C = c_m h h^T`` (rank one). Geometry: with the line of centres from gear 1
to gear 2 at angle gamma from +X and pressure angle alpha, ``psi = gamma + s (pi/2 - alpha)``,
where ``s = +1`` if the driving gear spins about +Z and ``s = -1`` if it spins about -Z (the loaded
flank is mirrored). Derivation: the line of action is tangent to base circle 1 at T1 with
``(T1 x n)_z = s r_b1`` and to base circle 2 at T2 with ``((T2 - O2) x n)_z = -s r_b2``, so
``delta = n.(x1 - x2) + s (r_b1 theta_z1 + r_b2 theta_z2)``. For psi = 90 deg, s = +1 this is the
paper's pressure-line matrix (A.4) exactly. A rigid mesh (delta = 0, no lateral motion) gives
``r_b1 theta_z1 = -r_b2 theta_z2``: the shafts counter-rotate with speed ratio r_b1/r_b2.
The tilts theta_x, theta_y do not couple for spur gears.
"""

from __future__ import annotations

import jax.numpy as jnp


def line_of_action_angle(pressure_angle, center_angle, flank_sign):
    """psi = gamma + s (pi/2 - alpha) (rad)."""
    return center_angle + flank_sign * (jnp.pi / 2 - pressure_angle)


def mesh_vector(base_radius_1, base_radius_2, pressure_angle, center_angle, flank_sign):
    """The mesh vector h (6,) on ``[u1, v1, u2, v2, theta_z1, theta_z2]``."""
    psi = line_of_action_angle(pressure_angle, center_angle, flank_sign)
    c, s_ = jnp.cos(psi), jnp.sin(psi)
    return jnp.stack([c, s_, -c, -s_, flank_sign * base_radius_1, flank_sign * base_radius_2])


def gear_mesh_element(
    base_radius_1, base_radius_2, pressure_angle, center_angle, stiffness, damping, flank_sign
):
    """``(K, C)`` (6 x 6 each) of ONE spur mesh on ``[u1, v1, u2, v2, theta_z1, theta_z2]``."""
    h = mesh_vector(base_radius_1, base_radius_2, pressure_angle, center_angle, flank_sign)
    hh = jnp.outer(h, h)
    return stiffness * hh, damping * hh
