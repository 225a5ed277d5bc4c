"""The element protocol: what an element kind declares, and the registry of kinds.

See the package docstring (``jaxrotor.elements``) for the contract in prose. This module holds
the base class ``ElementKind``, the model-file field description ``Field`` and the registry
(``register``, ``kinds``, ``kind_of``). It imports nothing else from jaxrotor but the DOF layout
and the ROSS hook's description (``ross_hook``), so that element modules can import it without
cycles.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Hashable, Mapping
from typing import Any, ClassVar, Literal, NoReturn

import jax
import numpy as np

from .. import dofs
from .ross_hook import RossHook

#: File value types of ``Field.type``: str, shaft (a shaft name), node (a node number), int,
#: bool, num, nums (array of numbers), num_or_nums (a number, or a column of a speed table).
FIELD_TYPES = ("str", "shaft", "node", "int", "bool", "num", "nums", "num_or_nums")
#: Unit codes of ``Field.unit``: the file key gets the suffix ``_<unit>``; the conversion is
#: ``jaxrotor.units.SUFFIXES[unit]``. "" is SI as is.
UNIT_CODES = ("", "mm", "rpm", "deg", "g_mm", "um", "cSt", "degC")


@dataclasses.dataclass(frozen=True)
class Field:
    """One model-file key of an element kind, and the component field it fills.

    Attributes:
      name: the component's dataclass field (SI inside).
      type: one of ``FIELD_TYPES``.
      unit: one of ``UNIT_CODES``; the file key is ``name + "_" + unit`` unless ``key`` is given.
      required: the key must be present.
      default: the value when the key is absent (in file units; ``None``: leave the
        component's own default).
      check: ``"positive"`` (> 0), ``"nonneg"`` (>= 0) or ``None``, checked on the file value
        with a message naming the key and the unit.
      table: for a ``num_or_nums`` column of a speed table, the ``name`` of the table's axis
        field (a ``nums`` field, strictly increasing, at least two rows); an array column then
        has one value per row.
      write: ``False`` for a file-only alternative key (read by the kind's ``from_file``, never
        written).
      key: explicit file key.
      doc: one line for docs/model-format.md.
    """

    name: str
    type: str
    unit: str = ""
    required: bool = False
    default: Any = None
    check: str | None = None
    table: str | None = None
    write: bool = True
    key: str | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        if self.type not in FIELD_TYPES:
            raise ValueError(
                f"Field {self.name!r}: type {self.type!r} is not one of {FIELD_TYPES}."
            )
        if self.unit not in UNIT_CODES:
            raise ValueError(f"Field {self.name!r}: unit {self.unit!r} is not one of {UNIT_CODES}.")
        if self.check not in (None, "positive", "nonneg"):
            raise ValueError(f"Field {self.name!r}: check must be None, 'positive' or 'nonneg'.")

    @property
    def file_key(self) -> str:
        if self.key is not None:
            return self.key
        return f"{self.name}_{self.unit}" if self.unit else self.name


class ElementKind:
    """Base class of an element kind; subclass it, fill the class attributes, register an
    instance with ``register``. See ``jaxrotor.elements`` for the contract.

    Class attributes:
      name: the kind's name and model-file table (``[[name]]``), e.g. ``"bearing"``.
      component: the component dataclass (a ``jaxrotor._pytree.pytree_dataclass``; its
        ``__post_init__`` is the kind's validation).
      field: the ``System`` keyword holding these components (``"bearings"``), or ``None`` for
        a kind given through the generic ``System(elements=...)``.
      label: plural label for reports (``"bearings"``).
      nodes: the (shaft field, node field) pairs of the nodes the element attaches to.
      ground: the element also attaches to ground (fixed space).
      speed_dependent: its matrices depend on the driving speed (computed per speed);
        otherwise once per sweep.
      frequency_dependent: its matrices depend on the excitation frequency as well (seals,
        squeeze-film dampers, condensed tilting pads, measured foundations): ``kernel`` takes a
        keyword ``frequency`` (rad/s) and is evaluated per (speed, harmonic) at the harmonic's
        frequency, and per mode by the modal analyses (``jaxrotor.analysis.modal``, option
        ``frequency``). It also receives the driving speed, whatever ``speed_dependent`` says.
      uncoupled: ``"keep"`` or ``"drop"`` in the uncoupled model (``jaxrotor.uncoupled``).
      sets_speed_ratio: it fixes the speed ratio of the shafts it joins (a gear mesh); the
        uncoupled model then gives those shafts their ratio explicitly.
      same_speed: it joins two shafts that turn as one (a shaft coupling): the speed plan
        gives a shaft without a speed of its own (no ``speed_ratio``, no gear mesh) the speed of
        the shaft it is coupled to; its first two ``nodes`` name the two shafts. Where both
        shafts have speeds of their own, the kind's ``check_speeds`` checks that they agree.
      static_load: it carries its shaft's static (gravity) load to ground
        (``tolerance.journal_loads``).
      schema: the model-file fields (``Field``), in the order the writer writes them.
      join: text between the node descriptions in the writer's header comment.
      ross: the ROSS import hooks (``jaxrotor.elements.ross_hook.RossHook``): the ROSS
        elements the kind claims and what they become (``jaxrotor.io.ross``); default none.
    """

    name: ClassVar[str]
    component: ClassVar[type]
    field: ClassVar[str | None] = None
    label: ClassVar[str]
    nodes: ClassVar[tuple[tuple[str, str], ...]]
    ground: ClassVar[bool] = False
    speed_dependent: ClassVar[bool] = False
    frequency_dependent: ClassVar[bool] = False
    uncoupled: ClassVar[Literal["keep", "drop"]] = "keep"
    sets_speed_ratio: ClassVar[bool] = False
    same_speed: ClassVar[bool] = False
    static_load: ClassVar[bool] = False
    schema: ClassVar[tuple[Field, ...]] = ()
    join: ClassVar[str] = " - "
    ross: ClassVar[tuple[RossHook, ...]] = ()

    # ------------------------------------------------------------------ topology
    def node_refs(self, item: Any) -> tuple[tuple[str, int], ...]:
        """``(shaft name, node)`` of each attached node, in ``nodes`` order."""
        return tuple((getattr(item, s), int(getattr(item, n))) for s, n in self.nodes)

    def owner(self, item: Any) -> str:
        """How error messages name the element."""
        refs = ", ".join(f"{s!r} node {n}" for s, n in self.node_refs(item))
        return f"{type(item).__name__}({refs})"

    def validate(self, item: Any, shaft_index: Callable[[str, str, str], int]) -> None:
        """Cross-checks against the system beyond the node references (default: none).
        ``shaft_index(name, owner, field)`` raises the usual error for an unknown shaft."""

    def element_dofs(self, first: tuple[int, ...]) -> np.ndarray:
        """Global DOFs of the kernel's matrices, in kernel order, from the first global DOF of
        each attached node (``jaxrotor.dofs`` names the local positions); default: every DOF
        of each node, node by node. A kind that owns DOFs (``own_dofs``) takes a second
        argument, ``own``: the global indices of the element's owned DOFs, in ``own_dofs``
        order (``def element_dofs(self, first, own)``)."""
        return np.concatenate([dofs.node_dofs(f) for f in first])

    # ------------------------------------------------------------------ owned DOFs
    def own_dofs(self, item: Any) -> tuple[str, ...]:
        """The DOFs the element owns beyond those of the shaft nodes it attaches to (a pedestal
        mass's ``("u", "v")``), by local name (``jaxrotor.dofs.NAMES``: the name gives its kind,
        lateral translation, rotation or twist; lateral DOFs in pairs); default none.

        The system numbers them after all the node DOFs, element by element in kind and item
        order (``System.own_dofs``); ``element_dofs`` receives their global indices, so the
        kernel's matrices span owned and node DOFs alike. Per element: elements of one
        ``group`` must own the same DOFs (one vmapped kernel). The block-tridiagonal solver
        keeps them in the block of the element's first node; the mode labels count them by
        kind, each whirling in the sense of the first node's shaft.
        """
        return ()

    def owns_dofs(self) -> bool:
        """Whether the kind can own DOFs (it overrides ``own_dofs``; static)."""
        return type(self).own_dofs is not ElementKind.own_dofs

    def speed_shafts(self, item: Any) -> tuple[str, ...]:
        """The shafts whose signed speed ratios the kernel receives (default: the attached
        shafts). Kinds whose groups differ in this count put it in ``group``."""
        return tuple(s for s, _ in self.node_refs(item))

    # ------------------------------------------------------------------ numerics
    def group(self, item: Any) -> Hashable:
        """Elements of one group share parameter shapes and static flags and are batched in
        one ``vmap`` of ``kernel``; default: one group."""
        return ()

    def params(self, item: Any) -> Mapping[str, Any]:
        """The element's differentiable parameters (array leaves) as kernel inputs."""
        raise NotImplementedError

    def constants(self, item: Any, spin: Mapping[str, int]) -> Mapping[str, float]:
        """Numbers the kernel needs from the system's static structure (``spin``: the static
        spin direction +-1 of each shaft by name); default none."""
        return {}

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        """Contributions of ONE element: a dict with any of ``"M"``, ``"K"``, ``"C"``, ``"G"``,
        each (m, m) on the element's DOFs (``element_dofs``).

        ``p``: ``params`` and ``constants`` of the element; ``ratios``: signed speed ratios of
        ``speed_shafts`` (per unit driving speed); ``speed``: the driving speed (rad/s) for a
        ``speed_dependent`` or ``frequency_dependent`` kind, ``None`` otherwise. ``G`` is per
        unit driving speed (the assembled ``G`` is ``speed`` times the sum), so a gyroscopic
        element returns its own shaft's ratio times its unit-spin matrix.

        A ``frequency_dependent`` kind's kernel has one more keyword argument, ``frequency``:
        the excitation frequency w >= 0 (rad/s, a traced scalar) at which the contributions are
        wanted; they enter the dynamic stiffness as ``K - w^2 M + i w (C + speed G)``.
        """
        raise NotImplementedError

    def frequency_corrected(self, group: Hashable) -> bool:
        """Whether the elements of ``group`` of a ``speed_dependent`` (not
        ``frequency_dependent``) kind also depend on the excitation frequency, about their
        synchronous values (a tilting-pad bearing: its pad tilts condensed at the harmonic's
        frequency): the harmonic solves then add ``frequency_correction`` per harmonic
        (``assembly.frequency_matrices``); default False. Static."""
        return False

    def frequency_correction(
        self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable, frequency: Any
    ) -> dict:
        """For a ``frequency_corrected`` group: the change of the element's ``K`` and ``C``
        (a dict, (m, m) each, as ``kernel``) from ``kernel``'s values at ``speed`` (the
        synchronous frequency of its own shaft) to those at the excitation ``frequency``
        (rad/s, traced), exactly zero at the synchronous frequency."""
        raise NotImplementedError

    def synchronous_ratio(self, ratios: Any) -> Any:
        """A ``frequency_dependent`` element's synchronous excitation frequency per unit driving
        speed, from its ``speed_shafts`` ratios: ``|r|`` of its first (own) shaft. The modal
        analyses evaluate the element there by default (``frequency="synchronous"``)."""
        return abs(ratios[0])

    def check_speeds(self, item: Any, speeds: np.ndarray, ratios: np.ndarray) -> None:
        """Host-side check before a computation at concrete driving ``speeds`` (rad/s, numpy);
        ``ratios``: the signed speed ratios of ``speed_shafts`` (numpy). Raise ``FieldError``
        where the element has no matrices (a fluid film at zero speed); default: none. Called
        by ``assembly.check_speed_range`` (so by every public entry point), never on traced
        speeds."""

    def speed_table(self, item: Any) -> tuple[Any, bool]:
        """``(table speeds (rad/s) or None, clamp)`` for the host-side range check."""
        return None, True

    def table_speed(self, ratios: Any) -> Any:
        """The element's table speed per unit driving speed from its ``speed_shafts`` ratios:
        ``|r|`` for one shaft, ``|r_a - r_b|`` (relative) for two."""
        if len(ratios) == 1:
            return abs(ratios[0])
        return abs(ratios[0] - ratios[1])

    # ------------------------------------------------------------------ model edges
    def uncouple(self, item: Any) -> Any | None:
        """The element in the uncoupled model, or ``None`` to drop it (from ``uncoupled``)."""
        return item if self.uncoupled == "keep" else None

    def zeroed(self, item: Any) -> Any:
        """The element with the same structure but zero matrices (the uncoupled model with the
        coupled structure, ``report.without_meshes``); default: every array leaf times 0."""
        return jax.tree_util.tree_map(lambda x: x * 0.0, item)

    def static_mass(self, item: Any) -> float:
        """Mass (kg) the element adds to its shaft for statics (default 0)."""
        return 0.0

    def from_file(
        self,
        values: dict[str, Any],
        raw: dict[str, Any],
        fail: Callable[[str | None, str], NoReturn],
    ) -> Any:
        """The component from a model file's SI ``values`` (by field name; absent optional
        keys without a default are left out); ``raw``: the file's values by key, in file units.
        ``fail(key, reason)`` raises a located ``ModelFileError``."""
        return self.component(**values)

    def file_comment(self, item: Any, at: Callable[[str, int], str]) -> str:
        """The writer's header comment; ``at(shaft, node)`` describes a node."""
        return self.join.join(at(s, n) for s, n in self.node_refs(item))


_REGISTRY: dict[str, ElementKind] = {}


def register(kind: ElementKind) -> ElementKind:
    """Add an element kind (an instance of an ``ElementKind`` subclass) to the registry.

    Registering a kind of the same ``name`` again replaces it (a reloaded module). Raises
    ``ValueError`` if the name, component class or System field is taken by another kind.
    """
    if not isinstance(kind, ElementKind):
        raise ValueError(f"register: expected an ElementKind instance, got {type(kind).__name__}.")
    for other in _REGISTRY.values():
        if other.name == kind.name:
            continue
        if other.component is kind.component or (kind.field and other.field == kind.field):
            raise ValueError(
                f"register: kind {kind.name!r} uses the component or System field of kind "
                f"{other.name!r}; each kind has its own."
            )
    if not kind.nodes:
        raise ValueError(f"register: kind {kind.name!r} attaches to no node; give 'nodes'.")
    if kind.same_speed and len(kind.nodes) < 2:
        raise ValueError(
            f"register: kind {kind.name!r} is same_speed, so it joins two shafts: give two "
            f"(shaft field, node field) pairs in 'nodes'."
        )
    if kind.uncoupled not in ("keep", "drop"):
        raise ValueError(f"register: kind {kind.name!r}: uncoupled must be 'keep' or 'drop'.")
    if kind.frequency_dependent and "frequency" not in inspect.signature(kind.kernel).parameters:
        raise ValueError(
            f"register: kind {kind.name!r} is frequency_dependent, so its kernel must take a "
            f"keyword argument 'frequency' (the excitation frequency, rad/s): "
            f"def kernel(self, p, ratios, speed, group, frequency)."
        )
    if kind.owns_dofs() and len(inspect.signature(kind.element_dofs).parameters) < 2:
        raise ValueError(
            f"register: kind {kind.name!r} owns DOFs (own_dofs), so its element_dofs must take "
            f"their global indices too: def element_dofs(self, first, own)."
        )
    _REGISTRY[kind.name] = kind
    return kind


def unregister(name: str) -> None:
    """Remove a kind from the registry (tests that define their own kind)."""
    _REGISTRY.pop(name, None)


def kinds() -> tuple[ElementKind, ...]:
    """The registered kinds, in registration order (the assembly and file order)."""
    return tuple(_REGISTRY.values())


def kind_of(item: Any) -> ElementKind | None:
    """The registered kind of a component, or None."""
    for k in _REGISTRY.values():
        if type(item) is k.component:
            return k
    return None
