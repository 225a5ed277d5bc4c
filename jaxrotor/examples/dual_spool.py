r"""Dual-spool engine rotor: two coaxial spools at a fixed speed ratio, joined by an inter-shaft
bearing (no gears).

Layout (jaxrotor nodes are 0-based; x is the axial position, for orientation only: jaxrotor
couples the spools only through the components below)::

    LP (inner shaft, 8 elements of 0.2 m, d 50 mm, spins at Omega about +Z)
      node   0     1     2     3     4     5     6     7     8
      x (m)  0    0.2   0.4   0.6   0.8   1.0   1.2   1.4   1.6
             B1   FAN                           ISB   LPT   B2
    HP (outer tube, 4 elements of 0.125 m, 120/90 mm, spins at n Omega, n = 1.4 by default)
      node               0     1     2     3     4
      x (m)             0.6  0.725 0.85  0.975  1.1
                         B3   HPC               HPT/B4, ISB to LP node 6 (x 1.2)

* ``B1, B2``: LP bearings to ground; ``B3, B4``: HP bearings to ground (squeeze-film-damped
  rolling bearings: isotropic stiffness and damping).
* ``ISB``: the inter-shaft bearing between HP node 4 and LP node 6, acting on the relative
  lateral motion; its coefficients refer to the relative speed ``|Omega_HP - Omega_LP|``
  (a rolling bearing between two shafts turns at their speed difference).
* Disks: fan (LP node 1), LP turbine (LP node 7), HP compressor (HP node 1), HP turbine (HP node
  4). Unbalances on the fan and LP turbine (LP) and on the HP compressor and HP turbine (HP).

Speed ratio. The HP spool co-rotates at ``n = +1.4`` times the LP spool, the usual arrangement
in civil two-spool turbofans (e.g. CFM56, V2500; counter-rotation, ``n < 0``, is found in some
military and three-spool engines and is available through ``hp_ratio``). Co-rotation keeps the
inter-shaft bearing at the small relative speed ``0.4 Omega`` (counter-rotation would run it at
``2.4 Omega``), and, with these isotropic bearings and axisymmetric spools, both harmonics whirl
forward in circles: each shaft's unbalance drives the WHOLE train at that shaft's own frequency
(``Omega`` for the LP unbalances, ``1.4 Omega`` for the HP ones), through the inter-shaft bearing.
With ``hp_ratio < 0`` the HP harmonic whirls backward in global axes.

Numbers are representative of a small two-spool engine, not of a particular one (assumptions
are in ``Model.assumptions``). All SI.

Example::

    >>> import numpy as np, jaxrotor as jr
    >>> from jaxrotor.examples import dual_spool
    >>> m = dual_spool.build()
    >>> [s.name for s in m.system.shafts], [float(r) for r in m.system.speed_ratios()]
    (['LP', 'HP'], [1.0, 1.4])
    >>> resp = jr.unbalance_response(m.system, m.unbalances, [m.rated_speed])
    >>> resp.amplitudes.shape   # (speeds, harmonics: LP at Omega and HP at 1.4 Omega, DOFs)
    (1, 2, 70)
"""

from __future__ import annotations

from ..model.case import Model, Probe
from ..model.components import Bearing, Disk, InterShaftBearing, Material, Shaft, Unbalance
from ..model.system import System

#: Titanium-like spool material: rho (kg/m^3), E, G (Pa).
MATERIAL = Material(rho=4430.0, E=114e9, G=44e9)
LP_LENGTHS = (0.2,) * 8
LP_DIAMETER = 0.05
HP_LENGTHS = (0.125,) * 4
HP_OUTER, HP_INNER = 0.12, 0.09
#: Disks: (shaft, node, mass kg, Ip kg m^2, It kg m^2).
DISKS = (
    ("LP", 1, 30.0, 1.2, 0.65),
    ("LP", 7, 18.0, 0.45, 0.25),
    ("HP", 1, 12.0, 0.18, 0.10),
    ("HP", 4, 15.0, 0.25, 0.14),
)
#: Bearings to ground: (shaft, node, stiffness N/m, damping N s/m), isotropic.
BEARINGS = (
    ("LP", 0, 2.0e7, 3.0e3),
    ("LP", 8, 1.5e7, 2.5e3),
    ("HP", 0, 5.0e7, 4.0e3),
    ("HP", 4, 3.0e7, 3.0e3),
)
#: Inter-shaft bearing HP node 4 <-> LP node 6: stiffness (N/m), damping (N s/m), isotropic.
ISB_NODES = (4, 6)
ISB_STIFFNESS = 1.0e7
ISB_DAMPING = 500.0
#: Unbalances (kg m) and angles (rad): fan, LP turbine, HP compressor, HP turbine.
UNBALANCES = (
    ("LP", 1, 60e-6, 0.0),
    ("LP", 7, 30e-6, 1.0),
    ("HP", 1, 20e-6, 0.5),
    ("HP", 4, 25e-6, 2.5),
)
HP_RATIO = 1.4
#: LP speed range and rated LP speed (rad/s): about 950-11500 rpm, rated 9550 rpm.
SPEED_RANGE = (100.0, 1200.0)
RATED_SPEED = 1000.0


def build(
    *,
    hp_ratio: float = HP_RATIO,
    isb_stiffness: float = ISB_STIFFNESS,
    isb_damping: float = ISB_DAMPING,
) -> Model:
    """The dual-spool model (SI; see the module docstring).

    Args:
      hp_ratio: signed HP speed per unit LP speed (> 0 co-rotating, < 0 counter-rotating).
      isb_stiffness, isb_damping: inter-shaft bearing stiffness (N/m) and damping (N s/m),
        isotropic; 0 decouples the spools.

    Shafts ``"LP"`` (the driving shaft: "the speed" is the LP speed) and ``"HP"``; probes
    ``fan``, ``LP turbine``, ``HP compressor``, ``HP turbine``, ``ISB (LP side)``.
    """
    if hp_ratio == 0:
        raise ValueError("dual_spool.build: hp_ratio must be non-zero (signed HP/LP speed).")
    lp = Shaft(
        "LP",
        lengths=list(LP_LENGTHS),
        outer_diameters=[LP_DIAMETER] * len(LP_LENGTHS),
        material=MATERIAL,
    )
    hp = Shaft(
        "HP",
        lengths=list(HP_LENGTHS),
        outer_diameters=[HP_OUTER] * len(HP_LENGTHS),
        inner_diameters=[HP_INNER] * len(HP_LENGTHS),
        material=MATERIAL,
        speed_ratio=float(hp_ratio),
    )
    system = System(
        shafts=[lp, hp],
        disks=[Disk(s, n, mass=m, Ip=ip, It=it) for s, n, m, ip, it in DISKS],
        bearings=[Bearing(s, n, kxx=k, kyy=k, cxx=c, cyy=c) for s, n, k, c in BEARINGS],
        inter_shaft_bearings=[
            InterShaftBearing(
                "HP",
                ISB_NODES[0],
                "LP",
                ISB_NODES[1],
                kxx=isb_stiffness,
                kyy=isb_stiffness,
                cxx=isb_damping,
                cyy=isb_damping,
            )
        ],
    )
    sense = "co-rotating" if hp_ratio > 0 else "counter-rotating"
    return Model(
        name="dual_spool",
        system=system,
        unbalances=tuple(Unbalance(s, n, me, a) for s, n, me, a in UNBALANCES),
        probes=(
            Probe("fan", "LP", 1),
            Probe("LP turbine", "LP", 7),
            Probe("HP compressor", "HP", 1),
            Probe("HP turbine", "HP", 4),
            Probe("ISB (LP side)", "LP", ISB_NODES[1]),
        ),
        speed_range=SPEED_RANGE,
        rated_speed=RATED_SPEED,
        description=(
            f"Dual-spool engine rotor: LP inner shaft and HP outer tube, HP {sense} at "
            f"{hp_ratio:g} x LP, joined by an inter-shaft bearing (HP node 4 - LP node "
            f"6), four bearings to ground."
        ),
        assumptions=(
            "Representative dimensions and masses of a small two-spool engine, not a specific "
            "engine; titanium-like material (rho 4430 kg/m^3, E 114 GPa, G 44 GPa).",
            "Isotropic, speed-independent bearing stiffness and damping (squeeze-film-damped "
            "rolling bearings); casing and mounts rigid.",
            "The inter-shaft bearing acts on the relative lateral motion of HP node 4 and LP "
            "node 6 only (no moment stiffness).",
            f"The HP spool turns at a fixed {hp_ratio:g} x the LP speed (a speed schedule is a "
            f"sequence of such analyses).",
        ),
    )
