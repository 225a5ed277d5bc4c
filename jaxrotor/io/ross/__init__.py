"""ROSS rotor models in and out: a ``ross.Rotor`` or ``ross.MultiRotor`` object, or the TOML
file ``ross.Rotor.save`` writes; and ``to_ross``, a ROSS rotor from a jaxrotor model.

``from_ross(rotor)`` reads a ROSS 2.x ``Rotor`` or ``MultiRotor`` object by duck typing (ROSS
is never imported); ``load_ross_toml(path)`` parses ROSS's saved file with ``tomllib``, so it
needs no ROSS install. Both give a ``jaxrotor.model.case.Model`` with one shaft (named
``name``; one per rotor of a geared ``ross.MultiRotor``, and one more per coupling), its disks,
bearings, gear meshes and couplings, no unbalances and no probes. ROSS = ross-rotordynamics
(Timbó et al., JOSS 5 (2020) 2120), 2.3.0.

**DOFs and nodes.** ROSS 2.x has 6 DOFs per node ``[x, y, z, alpha, beta, theta]`` (alpha, beta:
rotations about X, Y; theta: twist). jaxrotor has 5, ``[u, v, theta_x, theta_y, theta_z]``: the
same quantities with the same signs, without the axial ``z``. In ROSS ``z`` couples to nothing
(axial bar terms, disk and point masses, bearing ``kzz, czz, mzz``), so dropping it changes no
lateral or torsional result. ROSS numbers element ``n`` from node ``n`` to ``n + 1``, from 0;
jaxrotor nodes keep those numbers (ROSS node 7 is jaxrotor node 7). For cylindrical elements the
assembled ``M``, ``K``, ``C``, ``G`` of ``rs.rotor_example()`` equal ROSS's (z rows removed) to
5e-16.

**Mapping** (anything else raises ``ValueError`` naming the element and the fix):

* ``ShaftElement`` -> one element of the ``Shaft``: ``L``, ``odl``, ``idl``; material ``rho``,
  ``E``, ``G_s`` (per element; ``Material`` leaves become arrays when they differ). Both codes use
  the exact two-node Timoshenko element (ROSS: the closed form of Genta & Gugliotta's 1988
  conical element, which for a cylinder is the usual one with ``phi = 12 E I/(kappa G A L^2)``;
  jaxrotor: the same interpolation, integrated), with the same Cowper (1966) hollow-tube shear
  coefficient and ``nu = E/(2G) - 1``. Flags: ``shear_effects`` -> ``Shaft.shear``;
  ``rotary_inertia`` and ``gyroscopic`` -> ``Shaft.rotary_inertia``, which switches both, so they
  must agree, and all elements must share the flags (jaxrotor's flags are per shaft).
* ``shear_method_calc="hutchinson"``: jaxrotor only has Cowper's coefficient. Error unless
  ``shear_coefficient="cowper"``. ROSS's branch computes
  ``6 (1+nu) r12 / (r12 (7+12nu+4nu^2) + 4 r^2 (5+6nu+2nu^2))``, one factor ``(1+nu)`` short of
  Hutchinson's (2001) ``6 (1+nu)^2 / (7+12nu+4nu^2)`` (solid): 0.712 there against Cowper's 0.886
  for nu = 0.3.
* Tapered (conical) elements (``idl != idr`` or ``odl != odr``, Genta & Gugliotta 1988 in ROSS):
  jaxrotor elements have constant diameters. Error unless ``tapered="mean"``: a cylinder of the
  mean outer and inner diameters (ROSS's own ``o_d``, ``i_d``). Its mass is low by
  ``(d_l - d_r)^2 / (4 (d_l^2 + d_l d_r + d_r^2))`` (solid), but the error in the modes is first
  order in the taper, as mass and stiffness shift towards the thick end: one 0.05 -> 0.06 m
  element in ``rotor_example`` moves its first 8 eigenvalues by up to 7.5e-3. Split tapers into
  short elements in ROSS where that matters.
* Layered elements (several ``ShaftElement``s with one ``n``, whose matrices ROSS adds; ROSS's
  ``compressor_example`` puts 1-psi "mass-only" sleeves over the shaft this way): one section per
  element in jaxrotor. Error unless ``layers="lump"``: the stiffest layer stays the element;
  every other layer must carry no stiffness to speak of (``E I`` and ``G J`` below
  ``MASS_ONLY_TOL`` = 1e-4 of that layer's; their stiffness is dropped) and its mass ``m`` goes
  half to each end node as a ``Disk`` with ``It = rho I L / 2 - m L^2 / 12`` and
  ``Ip = rho J L / 2``: the layer's total mass, its rigid-body rotary inertia about the
  element centre and its polar inertia are kept; its distribution along the element is not
  (on ``compressor_example`` at 4000-10000 rpm the eigenvalues of the first 12 modes move by up
  to 4.2e-3, the unbalance response amplitudes by up to 1e-3).
* ``axial_force``, ``torque`` (geometric stiffness) and ``alpha``, ``beta`` (proportional
  damping) must be 0; jaxrotor has neither.
* ``DiskElement(n, m, Id, Ip)`` -> ``Disk(mass=m, It=Id, Ip=Ip)``. ``PointMass`` on a shaft node
  with ``mx == my`` -> ``Disk`` with zero inertia (``mz`` is axial). A point mass on a node
  beyond the shaft (a support reached through a bearing's ``n_link``) has no equivalent.
* ``BearingElement`` and its subclasses (``SealElement``, ``BallBearingElement``,
  ``LabyrinthSeal``, ...) -> ``Bearing`` with ``kxx .. cyy`` (``f = -K q - C q'`` in both codes).
  ``frequency`` (rad/s) -> ``speeds``, rows sorted; no table or a one-row table -> constant
  coefficients. ``n_link`` (a bearing between two nodes) has no equivalent. ``kzz, czz, mzz`` are
  dropped (axial). A constant isotropic bearing mass (``mxx == myy``, ``mxy == myx == 0``) acts
  as a point mass and becomes a ``Disk``; any other bearing mass is an error.
* ``CouplingElement`` (a shaft element in slot ``n``, between nodes ``n`` and ``n + 1``) ->
  ``Coupling`` (``jaxrotor.elements.coupling``): the rotor is split there into two jaxrotor
  shafts, ``name`` and ``name_1`` (then ``name_2``, ...), which turn as one; ROSS node ``k``
  beyond a coupling in slot ``c`` is node ``k - c - 1`` of the next shaft, and the global DOF
  order stays ROSS's. ``m_l, Ip_l, Id_l`` -> ``mass_a, Ip_a, It_a`` (``Id = 0`` is ROSS's
  ``Ip / 2``), ``_r`` -> ``_b``; the axial ``kt_z``, ``ct_z`` are dropped (noted in
  ``Model.assumptions``). A coupling with no shaft element on one side is an error.
* ``min_w``, ``max_w`` -> ``Model.speed_range``; ``rated_w`` -> ``Model.rated_speed``.

**Bearing tables.** ROSS interpolates a table of 4 or more rows with
``scipy.interpolate.UnivariateSpline`` (a cubic *smoothing* spline with ``s = len(table)``,
i.e. a residual budget of about 1 N/m or 1 N s/m per row, absolute), 3 rows quadratically and 2
linearly, and extrapolates outside the table silently. ``interpolation="ross"`` (default)
reproduces that curve: 4+ rows take ROSS's spline values at the rows (ROSS's fitted object, or
refitted with scipy from a file exactly as ROSS does on loading it), interpolated by the
not-a-knot spline through them (``Bearing(interpolation="spline")``), which is ROSS's spline
whenever its knots are table speeds inside ``freq[2:-2]`` (checked; otherwise noted in
``Model.assumptions``); 2 and 3 rows are ROSS's line and parabola. ``"linear"`` and ``"spline"``
take the table as given. Outside the table jaxrotor refuses a speed unless ``clamp=True`` or
``extrapolate=True`` (ROSS's behaviour) is asked for. Both codes evaluate a bearing at its
shaft's speed in modal analysis and in the synchronous unbalance response; ROSS's
``run_freq_response`` uses the excitation frequency.

**Geared trains** (``.multi``). A ``ross.MultiRotor`` (two rotors and a spur mesh; nested for
more shafts) becomes one jaxrotor shaft per ROSS rotor (ROSS's order, ``shaft_names``), each
``GearElement`` a ``Disk`` and each mesh a ``GearMesh`` with ROSS's tooth counts (so the speed
ratio is ROSS's ``gear_ratio``), base radii, pressure angle and line of action
(``center_angle = orientation_angle``). ROSS's twist of a counter-rotating shaft is the negative
of jaxrotor's ``theta_z``; lateral results are identical. ``load_ross_toml([files],
meshes=[RossMesh(...)])`` reads the same train from one saved file per shaft. docs/ross.md has
the whole conventions table. ``to_ross`` (``.export``) goes the other way.

Example (no ROSS needed; the numbers are checked in tests/test_ross.py)::

    import jaxrotor as jr
    from jaxrotor.io.ross import load_ross_toml

    model = load_ross_toml("tests/data/ross_rotor_example.toml")  # rs.rotor_example().save
    jr.modal(model.system, 0.0).frequencies[:2]  # 91.7966, 96.2890 rad/s, as ROSS's wd

Submodules: ``records`` (ROSS objects and files -> plain records), ``shaft`` (shaft elements,
tapers, layers), ``multi`` (MultiRotor trains, gear meshes), ``build`` (``from_ross``,
``load_ross_toml``: the ``Model``), ``export`` (``to_ross``). Every ROSS element
other than the shaft elements is mapped by the ROSS hook of the element kind that claims it
(``ElementKind.ross``, ``jaxrotor.elements.ross_hook``): disks and point masses by the ``disk``
kind, bearings and seals by the ``bearing`` kind. A kind registered outside the package maps the
ROSS elements it claims the same way.
"""

from __future__ import annotations

from .build import from_ross as from_ross
from .build import load_ross_toml as load_ross_toml
from .export import ross_shaft_order as ross_shaft_order
from .export import to_ross as to_ross
from .multi import RossMesh as RossMesh
from .shaft import MASS_ONLY_TOL as MASS_ONLY_TOL
