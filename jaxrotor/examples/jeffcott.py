r"""Jeffcott rotors (physics notes 5.1 and 5.2) as jaxrotor models, with their closed forms.

A Jeffcott rotor is a point mass m on a massless elastic shaft, with stiffness k and viscous
damping c acting on its centre. Its unbalance ``m e`` at angle 0 gives, with ``r = w / w_n``,
``w_n = sqrt(k/m)``, ``zeta = c / (2 sqrt(k m))`` (Jeffcott 1919; Friswell et al., "Dynamics of
Rotating Machines", CUP 2010, section 3.3)::

    m x'' + c x' + k_x x = m e w^2 cos(w t),   m y'' + c y' + k_y y = m e w^2 sin(w t),
    X = m e w^2 / (k_x - m w^2 + i c w),       Y = -i m e w^2 / (k_y - m w^2 + i c w),

with ``x = Re(X e^{iwt})``, ``y = Re(Y e^{iwt})``. Isotropic (``k_x = k_y = k``): a forward
circle of radius ``|X| = e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)`` lagging the unbalance by
``atan2(2 zeta r, 1 - r^2)``. Anisotropic: an ellipse with semi-axes ``R+ + R-`` and
``|R+ - R-|``, ``R+- = |X -+ iY|/2``, whirling backward between the two criticals.

The jaxrotor model. jaxrotor builds every system on shafts, so the rotor is a rigid disk (mass
``m``) at node 0 of a one-element stub shaft, and the Jeffcott shaft's stiffness and damping are
one ``Bearing`` at the same node (``kxx = k_x``, ``kyy = k_y``, ``cxx = cyy = c``). The stub
must not perturb the disk's translation:

* its density is ``1e-9 kg/m^3`` (stub mass ~2e-15 kg, 1e-16 of the disk), so its inertia
  couples nothing;
* its far end (node 1) is free, so statically the stub adds no stiffness to node 0 (a cantilever
  with an unloaded tip), and it is thin and long (5 mm x 100 mm, ``12 E I / L^3 = 7e4 N/m``) so
  that the cancellation of its stiffness costs no digits;
* the disk's tilt and twist (``theta_x, theta_y, theta_z``) have no stiffness, but the disk
  mass matrix is diagonal, so they do not couple to ``u, v``; a thin-disk inertia
  (``I_p = 2 I_t``) keeps them well away from a gyroscopic resonance (a free tilt would resonate
  with a synchronous force only for ``I_p = I_t``) and keeps the solve well conditioned.

The jaxrotor response then equals the closed form to ~1e-15 (``tests/test_harmonic.py`` checks
1e-9). Example::

    >>> import numpy as np, jaxrotor as jr
    >>> from jaxrotor.examples import jeffcott
    >>> m = jeffcott.build()
    >>> wn = jeffcott.natural_frequency()
    >>> round(wn, 3), round(jr.units.rad_s_to_rpm(wn), 2)
    (316.228, 3019.75)
    >>> resp = jr.unbalance_response(m.system, m.unbalances, [wn])
    >>> round(float(resp.max_radius("rotor", 0)[0]) * 1e6, 3)   # e / (2 zeta) at r = 1, in um
    2500.0
"""

from __future__ import annotations

import math

from jax.typing import ArrayLike

from ..model.case import Model, Probe
from ..model.components import Bearing, Disk, Material, Shaft, Unbalance
from ..model.system import System

#: Notes 5.1: disk mass (kg), stiffness (N/m), damping ratio, eccentricity (m).
MASS = 10.0
STIFFNESS = 1e6
ZETA = 0.02
ECCENTRICITY = 100e-6
#: Notes 5.2: the anisotropic case's vertical stiffness (N/m); horizontal is ``STIFFNESS``.
STIFFNESS_Y_ANISOTROPIC = 1.5e6

#: The near-massless stub shaft: density (kg/m^3), length and diameter (m), steel moduli.
STUB_MATERIAL = Material(rho=1e-9, E=200e9, G=200e9 / 2.6)
STUB_LENGTH = 0.1
STUB_DIAMETER = 0.005
#: Disk radius (m) used only for the (decoupled) tilt and twist inertia of a thin disk.
DISK_RADIUS = 0.1


def natural_frequency(mass: float = MASS, stiffness: float = STIFFNESS) -> float:
    """Undamped natural frequency ``sqrt(k/m)`` (rad/s)."""
    return math.sqrt(stiffness / mass)


def damping(mass: float = MASS, stiffness: float = STIFFNESS, zeta: float = ZETA) -> float:
    """Viscous damping ``c = 2 zeta sqrt(k m)`` (N s/m)."""
    return 2.0 * zeta * math.sqrt(stiffness * mass)


def closed_form(
    w: ArrayLike,
    *,
    mass: float = MASS,
    kx: float = STIFFNESS,
    ky: float | None = None,
    zeta: float = ZETA,
    eccentricity: float = ECCENTRICITY,
) -> tuple[ArrayLike, ArrayLike]:
    """Complex amplitudes ``(X, Y)`` (m) at speed ``w`` (rad/s), module-docstring formulas.

    The damping is ``c = 2 zeta sqrt(k_x m)`` in both directions (notes 5.2: same m, c, e).
    """
    ky = kx if ky is None else ky
    c = damping(mass, kx, zeta)
    f = mass * eccentricity * w**2
    return f / (kx - mass * w**2 + 1j * c * w), -1j * f / (ky - mass * w**2 + 1j * c * w)


def build(
    *,
    mass: float = MASS,
    kx: float = STIFFNESS,
    ky: float | None = None,
    zeta: float = ZETA,
    eccentricity: float = ECCENTRICITY,
    speed_range: tuple[float, float] | None = None,
) -> Model:
    """The Jeffcott rotor as a ``Model`` (SI): shaft ``"rotor"``, disk, bearing and unbalance at
    node 0, probe ``"disk"``.

    Args:
      mass: disk mass m (kg).
      kx, ky: stiffness (N/m) along X and Y; ``ky=None`` is isotropic (``ky = kx``);
        ``ky=STIFFNESS_Y_ANISOTROPIC`` is notes case 5.2.
      zeta: damping ratio; ``c = 2 zeta sqrt(kx m)`` in both directions.
      eccentricity: e (m); the unbalance is ``m e`` at angle 0 (+X at t = 0).
      speed_range: (lo, hi) rad/s; default 0.2..3 ``w_n``. The rated speed is ``w_n``.
    """
    ky = kx if ky is None else ky
    c = damping(mass, kx, zeta)
    wn = natural_frequency(mass, kx)
    stub = Shaft(
        "rotor", lengths=[STUB_LENGTH], outer_diameters=[STUB_DIAMETER], material=STUB_MATERIAL
    )
    it = mass * DISK_RADIUS**2 / 4.0
    system = System(
        shafts=[stub],
        disks=[Disk("rotor", 0, mass=mass, Ip=2.0 * it, It=it)],
        bearings=[Bearing("rotor", 0, kxx=kx, kyy=ky, cxx=c, cyy=c)],
    )
    iso = kx == ky
    return Model(
        name="jeffcott" if iso else "jeffcott_anisotropic",
        system=system,
        unbalances=(Unbalance("rotor", 0, mass * eccentricity, 0.0),),
        probes=(Probe("disk", "rotor", 0),),
        speed_range=speed_range if speed_range is not None else (0.2 * wn, 3.0 * wn),
        rated_speed=wn,
        description=(
            f"{'Isotropic' if iso else 'Anisotropic'} Jeffcott rotor (physics notes "
            f"{'5.1' if iso else '5.2'}): m = {mass:g} kg, kx = {kx:g} N/m, ky = {ky:g} N/m, "
            f"zeta = {zeta:g}, e = {eccentricity * 1e6:g} um."
        ),
        assumptions=(
            "The Jeffcott shaft's stiffness and damping are one bearing at the disk node.",
            "A 5 mm x 100 mm stub shaft of density 1e-9 kg/m^3 carries the disk; it is free at "
            "its far end, so it adds neither mass nor stiffness to the disk's translation.",
            "Thin-disk tilt and twist inertia (Ip = 2 It, radius 0.1 m); they do not couple to "
            "the translation.",
        ),
    )
