"""The tilting-pad bearing's geometry (``TiltingPad``: fields, checks, pivots, lever, force
scale) and its result (``TiltingEquilibrium``); the physics is in ``jaxrotor.bearings.tilting``."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ... import _validate
from ..._pytree import pytree_dataclass
from .. import _common

_OWNER = "TiltingPad"


@pytree_dataclass(meta=("n_pads", "n_theta", "n_z", "cavitation", "pinned", "min_film"))
class TiltingPad:
    """A tilting-pad journal bearing of ``n_pads`` identical, evenly spaced pads.

    Attributes (SI; angles in rad from x in the direction of rotation):
      diameter: journal diameter D (m).
      length: pad (bearing) length L (m).
      clearance: assembled radial clearance c (m): the film at a pivot with the journal
        centred; the pads' own clearance is ``c / (1 - preload)``.
      viscosity: dynamic viscosity of the film (Pa s), e.g. from
        ``jaxrotor.bearings.walther_viscosity`` at an effective temperature.
      n_pads: number of pads (static).
      pad_arc: angle spanned by each pad (rad); the pads may not overlap
        (``n_pads pad_arc <= 2 pi``).
      pivot_angle: pivot of the first pad (rad); pad k's pivot is at
        ``pivot_angle + 2 pi k / n_pads``.
      preload: ``m = 1 - c / c_p``, in [0, 1).
      offset: fraction of the arc from the leading edge to the pivot, in (0, 1); 0.5 =
        centrally pivoted.
      pad_inertia: each pad's moment of inertia about its pivot (kg m^2, >= 0; default 0). It
        enters only the frequency-dependent condensation.
      pad_thickness: radial distance from the pad surface to the pivot (m, >= 0): the lever arm
        of a tilt is ``R + c_p + pad_thickness``. Without pad inertia the coefficients do not
        depend on it (it only scales the tilt coordinate).
      n_theta: grid intervals along each pad (static).
      n_z: grid intervals along the half length (static).
      cavitation: "reynolds" (default) or "gumbel", see ``jaxrotor.bearings.reynolds``.
      pinned: hold the pads at zero tilt (a fixed-pad, preloaded multi-lobe bearing; static).
      min_film: equilibria with a pad film thinner than ``min_film c`` anywhere are reported as
        loads the film cannot carry (the film is then thinner than the mesh resolves).

    Example (4 pads, load between pads):
      >>> import math
      >>> import numpy as np
      >>> from jaxrotor.bearings import TiltingPad, coefficients
      >>> b = TiltingPad(diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02,
      ...                n_pads=4, pad_arc=math.radians(80), pivot_angle=math.radians(45),
      ...                preload=0.3)
      >>> b.load_arrangement([0.0, -5000.0])
      'load between pads'
      >>> r = coefficients(b, 300.0, [0.0, -5000.0])
      >>> round(float(r.eccentricity[0]), 3), r.loaded[0].tolist()  # the top pads swing open
      (0.608, [False, False, True, True])
      >>> np.round(r.K[0] / 1e8, 3) + 0.0  # kxx = kyy, no cross-coupling (symmetry)
      array([[1.513, 0.   ],
             [0.   , 1.513]])
    """

    diameter: Any
    length: Any
    clearance: Any
    viscosity: Any
    n_pads: int
    pad_arc: Any
    pivot_angle: Any
    preload: Any
    offset: Any = 0.5
    pad_inertia: Any = 0.0
    pad_thickness: Any = 0.0
    n_theta: int = 32
    n_z: int = 8
    cavitation: str = "reynolds"
    pinned: bool = False
    min_film: float = 0.05

    def __post_init__(self) -> None:
        _common.check_film(self, _OWNER)
        for name, unit in (("pad_inertia", "kg m^2"), ("pad_thickness", "m")):
            object.__setattr__(
                self,
                name,
                _validate.positive(getattr(self, name), name, _OWNER, allow_zero=True, unit=unit),
            )
        for name in ("pad_arc", "pivot_angle", "preload", "offset"):
            object.__setattr__(
                self, name, _validate.float_array(getattr(self, name), name, _OWNER, shape=())
            )
        _common.check_counts(self, _OWNER, (("n_pads", 1), ("n_theta", 8), ("n_z", 2)))
        if not self.pinned and self.n_pads < 3:
            raise _validate.FieldError(
                f"{_OWNER}: field 'n_pads' is {self.n_pads}; a tilting-pad bearing needs at "
                f"least 3 pads: each pad's force passes through its pivot, so with 1 or 2 "
                f"(opposite) pads nothing holds the journal across the pivot line (its "
                f"equilibrium is not unique). Use pinned=True for fixed pads.",
                field="n_pads",
            )
        _common.check_cavitation(self, _OWNER)
        if not isinstance(self.pinned, bool):
            raise _validate.FieldError(
                f"{_OWNER}: field 'pinned' must be True or False, got {self.pinned!r}.",
                field="pinned",
            )
        if not 0.0 < float(self.min_film) < 1.0:
            raise _validate.FieldError(
                f"{_OWNER}: field 'min_film' must be in (0, 1) (a fraction of the clearance), "
                f"got {self.min_film!r}.",
                field="min_film",
            )
        self._check_values()

    def _check_values(self) -> None:
        """Range checks of the concrete geometry (skipped for traced values)."""
        if not _validate.is_traced(self.preload):
            m = float(np.asarray(self.preload))
            if not 0.0 <= m < 1.0:
                raise _validate.FieldError(
                    f"{_OWNER}: field 'preload' is {m}; the preload m = 1 - c / c_p must be in "
                    f"[0, 1) (0: pads concentric with the bearing; typical 0.2-0.5).",
                    field="preload",
                )
        if not _validate.is_traced(self.offset):
            o = float(np.asarray(self.offset))
            if not 0.0 < o < 1.0:
                raise _validate.FieldError(
                    f"{_OWNER}: field 'offset' is {o}; the pivot must lie on the pad, as the "
                    f"fraction (0, 1) of the arc from its leading edge (0.5: central pivot, "
                    f"0.6: offset pivot).",
                    field="offset",
                )
        if not _validate.is_traced(self.pad_arc):
            arc = float(np.asarray(self.pad_arc))
            if not 0.0 < arc < 2 * math.pi:
                raise _validate.FieldError(
                    f"{_OWNER}: field 'pad_arc' is {arc} rad; give the angle each pad spans in "
                    f"radians, in (0, 2 pi) (e.g. math.radians(60)).",
                    field="pad_arc",
                )
            if self.n_pads * arc > 2 * math.pi * (1 + 1e-12):
                raise _validate.FieldError(
                    f"{_OWNER}: field 'pad_arc' is {math.degrees(arc):.6g} deg: {self.n_pads} "
                    f"pads of that arc span {math.degrees(self.n_pads * arc):.6g} deg > 360 deg, "
                    f"so the pads overlap; give pad_arc <= 2 pi / n_pads "
                    f"({math.degrees(2 * math.pi / self.n_pads):.6g} deg).",
                    field="pad_arc",
                )
        if not any(_validate.is_traced(v) for v in (self.clearance, self.diameter, self.preload)):
            cp = float(np.asarray(self.clearance)) / (1 - float(np.asarray(self.preload)))
            ratio = cp / (0.5 * float(np.asarray(self.diameter)))
            if ratio >= 0.05:
                _common.raise_thick_film(
                    _OWNER,
                    f"{float(np.asarray(self.clearance)):.3g} m (pad clearance c / (1 - preload) "
                    f"= {cp:.3g} m, {ratio:.3g} of the journal radius)",
                )

    def scale(self, speed: Any) -> jax.Array:
        """The force scale ``mu speed R L (R/c)^2`` (N) of the dimensionless pad forces."""
        return _common.force_scale(self, speed)

    def pivots(self) -> jax.Array:
        """(n_pads,) pivot angles (rad)."""
        k = jnp.arange(self.n_pads, dtype=jnp.float64)
        return self.pivot_angle + 2 * jnp.pi * k / self.n_pads

    def lever(self) -> jax.Array:
        """``r_p = R + c_p + pad_thickness`` (m): the pivot's distance from a pad's centre."""
        cp = self.clearance / (1 - self.preload)
        return 0.5 * self.diameter + cp + self.pad_thickness

    def load_arrangement(self, load: Any) -> str:
        """ "load on pad", "load between pads" or "oblique load": where the (concrete) load
        direction points relative to the pivots (within 1e-9 rad)."""
        w = np.asarray(load, dtype=np.float64)
        ang = math.atan2(w[1], w[0])
        piv = np.asarray(self.pivots())
        d = np.abs(np.mod(piv - ang + math.pi, 2 * math.pi) - math.pi)
        if d.min() < 1e-9:
            return "load on pad"
        mid = piv + math.pi / self.n_pads
        d = np.abs(np.mod(mid - ang + math.pi, 2 * math.pi) - math.pi)
        return "load between pads" if self.n_pads > 1 and d.min() < 1e-9 else "oblique load"


class TiltingEquilibrium(NamedTuple):
    """The static equilibrium and the coefficients of a tilting-pad bearing at one or more
    speeds. The first eight fields are those of ``jaxrotor.bearings.Equilibrium``.

    Attributes (leading axis: speeds; n = n_pads):
      K: (..., 2, 2) synchronous stiffness (N/m): the pad tilts condensed at w = speed.
      C: (..., 2, 2) synchronous damping (N s/m).
      x, y: journal centre (m).
      eccentricity: ``|(x, y)| / c`` (it can exceed 1: the pads tilt away).
      attitude: angle (rad) from the load direction to the journal's displacement.
      sommerfeld: ``mu N L D (R/c)^2 / W``.
      converged: Newton's method and every cavitation solve converged, every pad is loaded
        and its film is above ``min_film c`` (``coefficients`` raises otherwise).
      tilt: (..., n) pad tilts alpha_k (rad, counter-clockwise about the pivot).
      K_full: (..., 2 + n, 2 + n) stiffness ``-d(F_x, F_y, M_1..M_n)/d(x, y, alpha_1..alpha_n)``
        (N/m, N/rad, N m/m, N m/rad).
      C_full: (..., 2 + n, 2 + n) damping, the same with respect to the rates.
      loaded: (..., n) whether each pad carries load. An unloaded pad has no tilt
        equilibrium (a centrally pivoted pad the journal has moved away from swings open and
        carries nothing): zero force and coefficients, tilt reported as 0.
      min_film: (..., n) each loaded pad's thinnest film (units of c; +inf when unloaded).
    """

    K: jax.Array
    C: jax.Array
    x: jax.Array
    y: jax.Array
    eccentricity: jax.Array
    attitude: jax.Array
    sommerfeld: jax.Array
    converged: jax.Array
    tilt: jax.Array
    K_full: jax.Array
    C_full: jax.Array
    loaded: jax.Array
    min_film: jax.Array
