"""Element kinds: one module per kind, each declaring everything the rest of jaxrotor needs.

Every kernel is written for ONE element and batched with ``jax.vmap``; element matrices are in
the element's DOF order, built from the per-node layout of ``jaxrotor.dofs``
(``[u, v, theta_x, theta_y, theta_z]``).

The element protocol
--------------------
A kind is a subclass of ``jaxrotor.elements.protocol.ElementKind``, registered once with
``register(kind)``. It declares:

* **the component** (``component``): an immutable pytree dataclass
  (``jaxrotor.elements.pytree_dataclass``, static fields named in ``meta``) whose ``__post_init__``
  validates the element on its own (ValueError naming the field and the fix); physical
  parameters are array leaves, topology (shaft names, node numbers, flags) is static.
* **where it attaches** (``nodes``: (shaft field, node field) pairs, one per node; ``ground``:
  whether it also attaches to ground). ``System`` checks every reference and the kind's own
  ``validate`` hook.
* **its kernel for one element** (``kernel``): contributions ``{"M", "K", "C", "G"}`` on the
  element's DOFs (``element_dofs``), as functions of the element's parameters (``params``,
  plus ``constants`` from the static structure, e.g. a flank sign), the signed speed ratios of
  the shafts it needs (``speed_shafts``) and, for a ``speed_dependent`` kind, the driving speed.
  ``G`` is per unit driving speed. Assembly batches each ``group`` of identical structure in
  one ``vmap`` and scatters the kind's blocks with static indices in one ``.at[].add``.
  Speed-independent kinds are assembled once per sweep (``assembly.constant_matrices``),
  speed-dependent ones at each speed (``assembly.bearing_matrices``).
* **frequency dependence** (``frequency_dependent``): a kind whose matrices depend on the
  excitation frequency (seals, squeeze-film dampers, condensed tilting pads, foundations from
  measured FRFs) takes a keyword ``frequency`` (rad/s) in its kernel; the solves evaluate it per
  (speed, harmonic) at the harmonic's frequency (``assembly.frequency_matrices``), the modal
  analyses by their ``frequency`` rule (``synchronous_ratio``: its synchronous frequency per
  unit driving speed).
* **a frequency correction** (``frequency_corrected``, ``frequency_correction``): a
  speed-dependent kind assembled at its synchronous frequency (in ``bearing_matrices``, as the
  modal analyses and the transient see it) whose harmonic responses at other frequencies need
  other values (the fluid-film kind's tilting pads) gives the change of its ``K``, ``C`` from
  the synchronous frequency to a harmonic's, added per harmonic by
  ``assembly.frequency_matrices``; exactly zero at the synchronous frequency.
* **DOFs of its own** (``own_dofs``, optional): the DOFs an element adds beyond its nodes' (a
  pedestal mass's ``u, v``), by local name of ``jaxrotor.dofs.NAMES`` (which gives their kind);
  ``System`` numbers them after the node DOFs (``System.own_dofs``) and ``element_dofs`` then
  takes their global indices as a second argument, so the kernel spans owned and node DOFs.
* **host-side speed checks** (``check_speeds``): a kind whose matrices do not exist at some
  speeds (a fluid film at zero speed or beyond its load capacity) raises ``FieldError`` there,
  called by ``assembly.check_speed_range`` before any computation at concrete speeds.
* **shafts that turn as one** (``same_speed``): a kind joining two shafts rigidly in rotation
  (a coupling) lets a shaft without a speed of its own take the other's in the speed plan.
* **the uncoupled model** (``uncoupled``: ``"keep"`` or ``"drop"``, or an ``uncouple`` hook
  returning a replacement); a kind that ``sets_speed_ratio`` (a gear mesh) leaves the shafts it
  joined with their ratios given explicitly.
* **its static load path** (``static_load``: carries its shaft's gravity load to ground, as a
  bearing does; ``static_mass``: mass it adds to its shaft for statics).
* **its model-file schema** (``schema``: ``Field``s with the file key, the unit at the edge
  (``mm``, ``rpm``, ``deg``, ``g_mm``, ``um``, ``cSt``, ``degC``, converted by
  ``jaxrotor.units.SUFFIXES`` only),
  required/optional with defaults, positivity checks and speed-table columns). The TOML reader
  and writer (``jaxrotor.io.toml``) are driven by it; ``from_file`` builds the component from
  the SI values (a hook for alternatives such as pitch instead of base radii).
* **its ROSS import** (``ross``, optional): ``RossHook``s naming the ROSS element classes the
  kind claims, how one is read (``record``, from a ROSS object or ROSS's saved file alike) and
  the components it becomes (``build``, of this kind or others). ``jaxrotor.io.ross`` sorts the
  ROSS elements by the hook that claims them (``jaxrotor.elements.ross_hook``).
* **its report label** (``label``) and the owner text of messages (``owner``).

Validation errors about one field raise ``FieldError`` (a ``ValueError`` with the field's Python
name in ``field``), so that the model-file reader places them at the file key of that field, with
the file and line; a kind written outside the package raises ``jaxrotor.FieldError`` too.

The shaft (Timoshenko beam, ``jaxrotor.elements.shaft``) is the one built-in that is not a
registered kind: shafts define the nodes the others attach to.

The built-in kinds, in assembly and file order: ``disk``, ``bearing``,
``inter_shaft_bearing``, ``gear``, ``fluid_film_bearing`` (coefficients from the bearing's
geometry, ``jaxrotor.bearings``), ``coupling`` (a shaft coupling; ``same_speed``: the shafts
it joins turn as one). A kind without its own ``System`` keyword (``field = None``)
is given through ``System(elements=[...])``.

Limits of the protocol today: a frequency-dependent kernel gives real M, K, C, G at a real
frequency; owned lateral DOFs come in pairs (``u`` with ``v``, ``theta_x`` with ``theta_y``).
"""

from __future__ import annotations

from .._pytree import pytree_dataclass as pytree_dataclass
from .._validate import FieldError as FieldError
from . import protocol as protocol
from .protocol import ElementKind as ElementKind
from .protocol import Field as Field
from .protocol import kind_of as kind_of
from .protocol import kinds as kinds
from .protocol import register as register
from .protocol import unregister as unregister
from .ross_hook import RossContext as RossContext
from .ross_hook import RossHook as RossHook

# Registration order is the assembly and file order.
# isort: off
from . import disk as disk
from . import bearing as bearing
from . import inter_shaft_bearing as inter_shaft_bearing
from . import gear as gear
from . import fluid_film_bearing as fluid_film_bearing
from . import coupling as coupling

# isort: on
