"""Eight-coefficient bearings: constant or tabulated against shaft speed, to ground or inter-shaft.

A bearing acts on the lateral DOFs ``[u, v]`` (m) of a node with the force on the shaft::

    f = -[[kxx, kxy], [kyx, kyy]] [u, v]^T - [[cxx, cxy], [cyx, cyy]] [u', v']^T

(N/m and N·s/m). An inter-shaft bearing between node a and node b acts on the relative motion
``[u_a - u_b, v_a - v_b]``, so its 4 x 4 matrices on ``[u_a, v_a, u_b, v_b]`` are
``[[k, -k], [-k, k]]`` (Hibner 1975, "Dynamic response of viscous-damped multi-shaft jet
engines", J. Aircraft 12, 305-312).

Speed tables: each coefficient is given at strictly increasing speeds (rad/s, magnitude of the
speed the table refers to) and interpolated (``interpolation``, per bearing):

* ``"linear"`` (default): piecewise linear.
* ``"spline"``: the cubic spline through the rows with not-a-knot ends (C2; the cubic between
  the first and the last two interior rows is one polynomial), a parabola through 3 rows and a
  line through 2. It is the interpolating spline FITPACK (``scipy.interpolate.UnivariateSpline``
  with ``s=0``) and ``scipy.interpolate.CubicSpline`` build, and the spline ROSS uses: ROSS fits
  ``UnivariateSpline(frequency, coefficient)`` (cubic, smoothing ``s = n_rows``) to 4 or more
  rows and ``interp1d(kind=2 / 1)`` to 3 / 2 rows (``jaxrotor.io.ross`` imports ROSS's fitted
  values at the rows, so the spline through them is ROSS's curve).

Both are differentiable with respect to the table values and speeds (the spline's second
derivatives solve an n x n linear system, one batched solve per group of bearings).
A speed outside the table is an error unless the bearing was built with ``clamp=True`` (the end
values are held) or ``extrapolate=True`` (the end pieces, the line or the cubic, are continued,
as ROSS does). Inside traced code the out-of-range check cannot raise, so out-of-range entries
become NaN there and the public entry points report them.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from .. import dofs
from .._pytree import pytree_dataclass
from .._validate import FieldError, float_array, is_traced, positive
from .disk import Disk
from .protocol import ElementKind, Field, register
from .ross_hook import Getter, RossContext, RossHook

COEFFICIENTS = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")
#: Bearing mass and axial coefficients of ROSS bearings (jaxrotor bearings have neither).
ROSS_MASSES = ("mxx", "mxy", "myx", "myy")
ROSS_AXIAL = ("kzz", "czz", "mzz")


#: ``Bearing.interpolation`` choices (module docstring).
INTERPOLATIONS = ("linear", "spline")


def spline_moments(speeds: jax.Array, table: jax.Array) -> jax.Array:
    """Second derivatives ``(rows, n)`` of the not-a-knot cubic spline through each row of
    ``table`` ``(rows, n)`` at ``speeds`` ``(n,)``; a parabola for n = 3, a line for n = 2.

    The interior rows are the C2 conditions ``h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i +
    h_i M_{i+1} = 6 (d_i - d_{i-1})`` (``d_i``: slope of segment i); the first and last rows make
    the third derivative continuous at the second and last-but-one speeds (not-a-knot), or for
    n = 3 make ``M`` constant (the parabola). ``n`` is static, the system is dense n x n.
    """
    n = speeds.shape[0]
    if n == 2:
        return jnp.zeros_like(table)
    h = jnp.diff(speeds)
    d = jnp.diff(table, axis=-1) / h
    rhs = jnp.zeros_like(table).at[:, 1:-1].set(6.0 * jnp.diff(d, axis=-1))
    a = jnp.zeros((n, n), dtype=speeds.dtype)
    i = np.arange(1, n - 1)
    a = a.at[i, i - 1].set(h[:-1]).at[i, i].set(2.0 * (h[:-1] + h[1:])).at[i, i + 1].set(h[1:])
    if n == 3:
        a = a.at[0, :2].set(jnp.array([1.0, -1.0])).at[2, 1:].set(jnp.array([1.0, -1.0]))
    else:
        a = a.at[0, :3].set(jnp.stack([-h[1], h[0] + h[1], -h[0]]))
        a = a.at[n - 1, n - 3 :].set(jnp.stack([-h[-1], h[-2] + h[-1], -h[-2]]))
    return jnp.linalg.solve(a, rhs.T).T


def interpolate_coefficients(
    speeds: jax.Array,
    table: jax.Array,
    speed: ArrayLike,
    clamp: bool,
    moments: jax.Array | None = None,
    extrapolate: bool = False,
) -> tuple[jax.Array, jax.Array]:
    """Coefficients at ``speed`` from a table.

    Args:
      speeds: (n,) strictly increasing table speeds (rad/s); n = 1 means constant coefficients.
      table: (8, n) coefficients in the order of ``COEFFICIENTS``.
      speed: scalar speed (rad/s, >= 0).
      clamp: hold the end values outside the table (static bool); otherwise NaN there.
      moments: (8, n) spline second derivatives (``spline_moments``) for the cubic spline;
        None: linear interpolation.
      extrapolate: continue the end pieces outside the table (static bool; wins over NaN).

    Returns:
      ``(K, C)``, each 2 x 2.
    """
    n = speeds.shape[0]
    if n == 1:
        values = table[:, 0]
    else:
        # One segment search for all 8 rows (a compare and sum over the n - 2 interior knots;
        # cheaper to compile than n-row searchsorted); the end segments serve outside.
        x = jnp.clip(speed, speeds[0], speeds[-1]) if clamp else speed
        i = jnp.sum(x >= speeds[1:-1])
        x0, x1 = speeds[i], speeds[i + 1]
        hseg = x1 - x0
        t = (x - x0) / hseg
        if not extrapolate:
            t = jnp.clip(t, 0.0, 1.0)
        values = table[:, i] * (1.0 - t) + table[:, i + 1] * t
        if moments is not None:
            # S = linear part - h^2/6 [M_i t (1-t)(2-t) + M_{i+1} t (1-t)(1+t)]
            w0 = t * (1.0 - t) * (2.0 - t)
            w1 = t * (1.0 - t) * (1.0 + t)
            values = values - hseg**2 / 6.0 * (moments[:, i] * w0 + moments[:, i + 1] * w1)
        if not clamp and not extrapolate:
            tol = 1e-9 * jnp.maximum(jnp.abs(speeds[-1]), 1.0)
            outside = (speed < speeds[0] - tol) | (speed > speeds[-1] + tol)
            values = jnp.where(outside, jnp.nan, values)
    k = values[:4].reshape(2, 2)
    c = values[4:].reshape(2, 2)
    return k, c


def relative(k: jax.Array) -> jax.Array:
    """4 x 4 inter-shaft matrix on ``[u_a, v_a, u_b, v_b]`` from a 2 x 2 coefficient matrix."""
    return jnp.block([[k, -k], [-k, k]])


def check_coefficient_table(obj: Any, owner: str) -> None:
    """Validate the 8 coefficients and the optional speed table of a bearing in place."""
    speeds = obj.speeds
    if speeds is None:
        n = None
    else:
        speeds = positive(speeds, "speeds", owner, allow_zero=True, unit="rad/s")
        if np.ndim(speeds) != 1 or np.shape(speeds)[0] < 2:
            raise FieldError(
                f"{owner}: field 'speeds' must be a 1-D table of at least two speeds (rad/s); "
                f"for constant coefficients leave it None.",
                field="speeds",
            )
        if not is_traced(speeds) and np.any(np.diff(np.asarray(speeds)) <= 0):
            raise FieldError(
                f"{owner}: field 'speeds' must be strictly increasing, got "
                f"{np.asarray(speeds).tolist()}; sort the table rows by speed and remove repeats.",
                field="speeds",
            )
        n = np.shape(speeds)[0]
    for f in COEFFICIENTS:
        v = float_array(getattr(obj, f), f, owner)
        if n is None and np.shape(v) != ():
            raise FieldError(
                f"{owner}: field '{f}' has shape {np.shape(v)} but no 'speeds' table was given; "
                f"give a scalar, or a 'speeds' table of the same length.",
                field=f,
            )
        if n is not None and np.shape(v) not in ((), (n,)):
            raise FieldError(
                f"{owner}: field '{f}' has shape {np.shape(v)}; with a speed table of {n} rows "
                f"give a scalar or shape ({n},).",
                field=f,
            )
        if n is not None and np.shape(v) == ():
            v = np.full(n, float(v)) if not is_traced(v) else v
        object.__setattr__(obj, f, v)
    object.__setattr__(obj, "speeds", speeds)
    if not isinstance(obj.clamp, bool):
        raise FieldError(f"{owner}: field 'clamp' must be True or False.", field="clamp")
    if not isinstance(obj.extrapolate, bool):
        raise FieldError(
            f"{owner}: field 'extrapolate' must be True or False.", field="extrapolate"
        )
    if obj.clamp and obj.extrapolate:
        raise FieldError(
            f"{owner}: 'clamp' (hold the end values) and 'extrapolate' (continue the end "
            f"pieces) are both set; choose one.",
            field="extrapolate",
        )
    if obj.interpolation not in INTERPOLATIONS:
        raise FieldError(
            f"{owner}: field 'interpolation' = {obj.interpolation!r}; choose one of "
            f"{list(INTERPOLATIONS)}.",
            field="interpolation",
        )


@pytree_dataclass(meta=("shaft", "node", "clamp", "interpolation", "extrapolate"))
class Bearing:
    """Bearing (or seal) to ground with 8 coefficients on the lateral DOFs of a node.

    Stiffnesses in N/m, damping in N·s/m, acting as ``f = -K [u, v] - C [u', v']``. Give scalars
    for constant coefficients, or arrays over ``speeds`` (rad/s, strictly increasing, the speed
    magnitude of the bearing's own shaft), interpolated ``"linear"`` (default) or ``"spline"``
    (``interpolation``; the module says how). Outside the table: error, unless ``clamp=True``
    (hold the end values) or ``extrapolate=True`` (continue the end pieces, as ROSS does).
    """

    shaft: str
    node: int
    kxx: Any = 0.0
    kxy: Any = 0.0
    kyx: Any = 0.0
    kyy: Any = 0.0
    cxx: Any = 0.0
    cxy: Any = 0.0
    cyx: Any = 0.0
    cyy: Any = 0.0
    speeds: Any = None
    clamp: bool = False
    interpolation: str = "linear"
    extrapolate: bool = False

    def __post_init__(self):
        check_coefficient_table(self, f"Bearing(shaft='{self.shaft}', node={self.node})")


def coefficient_fields() -> tuple[Field, ...]:
    """Model-file fields of the 8 coefficients, the speed table and ``clamp``."""
    return (
        *(
            Field(
                c, "num_or_nums", default=0.0, table="speeds", doc="N/m" if c[0] == "k" else "N s/m"
            )
            for c in COEFFICIENTS
        ),
        Field("speeds", "nums", unit="rpm", doc="speed table"),
        Field("clamp", "bool", default=False),
        Field("interpolation", "str", default="linear", doc='"linear" or "spline"'),
        Field("extrapolate", "bool", default=False),
    )


class CoefficientKind(ElementKind):
    """Shared numerics of the 8-coefficient kinds: grouped by (table rows, clamp, shafts,
    interpolation, extrapolate) so each group is one vmapped interpolation; matrices at the
    table speed of the element."""

    speed_dependent = True

    def group(self, item: Any) -> Hashable:
        n = 1 if item.speeds is None else int(np.shape(item.speeds)[0])
        spline = item.interpolation == "spline" and n > 2
        return (n, item.clamp, len(self.speed_shafts(item)), spline, item.extrapolate)

    def params(self, item: Any) -> Mapping[str, Any]:
        """Table speeds (n,) and coefficients (8, n); n = 1 for constant coefficients."""
        if item.speeds is None:
            return {
                "speeds": jnp.zeros((1,)),
                "table": jnp.stack([jnp.reshape(getattr(item, f), (1,)) for f in COEFFICIENTS]),
            }
        return {
            "speeds": jnp.asarray(item.speeds),
            "table": jnp.stack([jnp.asarray(getattr(item, f)) for f in COEFFICIENTS]),
        }

    def coefficients(
        self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable
    ) -> tuple[jax.Array, jax.Array]:
        """``(K, C)`` (2 x 2) of ONE element at driving speed ``speed``. A spline's moments do
        not depend on the speed: vmapped over a group's elements they are one batched solve,
        and a speed grid's vmap leaves them unbatched (solved once)."""
        own = self.table_speed(ratios) * speed
        moments = spline_moments(p["speeds"], p["table"]) if group[3] else None
        f = partial(interpolate_coefficients, clamp=group[1], extrapolate=group[4])
        return f(p["speeds"], p["table"], own, moments=moments)

    def speed_table(self, item: Any) -> tuple[Any, bool]:
        """``(speeds, no range check)``: ``clamp`` or ``extrapolate`` accept any speed."""
        return item.speeds, item.clamp or item.extrapolate


# ------------------------------------------------------------------ ROSS import (io.ross)
def _ross_record(get: Getter, owner: str, cls: str) -> dict[str, Any]:
    rec = {"owner": owner, "class": cls, "n": get("n"), "n_link": get("n_link")}
    defaults = {"kyy": "kxx", "cyy": "cxx", "myy": "mxx"}  # ROSS's constructor defaults
    for k in (*COEFFICIENTS, *ROSS_MASSES, *ROSS_AXIAL):
        v = get(k)
        if v is None and k in defaults:
            v = get(defaults[k])
        rec[k] = np.atleast_1d(np.asarray(0.0 if v is None else v, dtype=np.float64))
    f = get("frequency")
    rec["frequency"] = None if f is None else np.atleast_1d(np.asarray(f, dtype=np.float64))
    # a ROSS object's fitted curves (``kxx_interpolated``, ...); a saved file has none
    rec["curves"] = {k: get(f"{k}_interpolated") for k in COEFFICIENTS}
    return rec


def _ross_curve(freq: np.ndarray, v: np.ndarray, curve: Any, owner: str, k: str) -> tuple:
    """ROSS's curve of coefficient ``k`` over the sorted table ``freq``: its values at the rows,
    and a note if the spline through them is not ROSS's curve, or ``None``.

    ROSS 2.3.0 (``BearingElement._process_coefficient``) fits 4 or more rows with
    ``scipy.interpolate.UnivariateSpline(frequency, coefficient)``: cubic, smoothing
    ``s = n_rows``, extrapolating with its end pieces. Its knots are table speeds; when its
    interior knots are among ``freq[2:-2]`` the not-a-knot spline through its values at the rows
    is the same cubic spline (``interpolation="spline"``). ``curve``: ROSS's fitted object (from a
    ``ross`` object), else refitted here with scipy exactly as ROSS fits it (from a file).
    """
    if curve is None:
        try:
            from scipy.interpolate import UnivariateSpline
        except ImportError:  # pragma: no cover - scipy is installed with ROSS and the tests
            raise ValueError(
                f"{owner}: interpolation='ross' fits ROSS's smoothing spline to the {k} table "
                f"with scipy (scipy.interpolate.UnivariateSpline, as ROSS does); install scipy, "
                f"or pass interpolation='spline' (the spline through the table rows, which "
                f"misses ROSS's curve by its smoothing, ~1 N/m) or 'linear'."
            ) from None
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            curve = UnivariateSpline(freq, v)
    values = np.asarray(curve(freq), dtype=np.float64)
    knots = getattr(curve, "get_knots", None)
    interior = np.asarray(knots())[1:-1] if knots is not None else np.array([])
    if not np.all(np.isin(interior, freq[2:-2])):
        return values, f"{k}: ROSS's spline has knots {interior.tolist()}"
    return values, None


def _ross_bearing(b: dict, ctx: RossContext) -> tuple[Any, ...]:
    """A ROSS bearing or seal -> ``Bearing``, its ``frequency`` table sorted; a constant
    isotropic bearing mass -> also a ``Disk`` (a point mass); ``kzz, czz, mzz`` dropped."""
    owner = f"{b['owner']} ({b['class']})"
    n = ctx.on_shaft(b)
    if b["n_link"] is not None:
        raise ValueError(
            f"{owner}: n_link={b['n_link']} (a bearing between two nodes, e.g. to a support mass); "
            f"jaxrotor bearings act between a shaft node and ground. Replace the chain by one "
            f"equivalent bearing to ground."
        )
    freq = b["frequency"]
    rows = {k: b[k] for k in (*COEFFICIENTS, *ROSS_MASSES, *ROSS_AXIAL)}
    if freq is not None and freq.size > 1:
        for k, v in rows.items():
            if v.size == 1:
                rows[k] = np.full(freq.size, v[0])
            elif v.size != freq.size:
                raise ValueError(
                    f"{owner}: coefficient {k} has {v.size} values but the frequency "
                    f"table has {freq.size} rows."
                )
        order = np.argsort(freq, kind="stable")
        freq = freq[order]
        rows = {k: v[order] for k, v in rows.items()}
        if np.any(np.diff(freq) <= 0):
            raise ValueError(f"{owner}: the frequency table repeats a speed ({freq.tolist()}).")
        if freq[0] < 0:
            raise ValueError(f"{owner}: negative table speed {freq[0]} rad/s.")
    else:
        for k, v in rows.items():
            if v.size != 1:
                raise ValueError(
                    f"{owner}: coefficient {k} has {v.size} values but no frequency "
                    f"table (or a table of one row)."
                )
        freq = None
    m = {k: rows[k] for k in ROSS_MASSES}
    mass = None
    if any(np.any(v != 0) for v in m.values()):
        if (
            np.any(m["mxy"] != 0)
            or np.any(m["myx"] != 0)
            or np.any(m["mxx"] != m["myy"])
            or np.any(m["mxx"] != m["mxx"][0])
            or m["mxx"][0] <= 0
        ):
            raise ValueError(
                f"{owner}: bearing mass coefficients (mxx, mxy, myx, myy); jaxrotor bearings have "
                f"none. Only a constant isotropic positive mass (mxx == myy, mxy == myx == 0) "
                f"is imported, as a point mass."
            )
        mass = float(m["mxx"][0])
        ctx.assume(f"{owner}: bearing mass mxx = myy = {mass} kg imported as a Disk.")
    coeffs = {k: (rows[k] if freq is not None else float(rows[k][0])) for k in COEFFICIENTS}
    if freq is not None and freq.size >= 4 and ctx.interpolation == "ross":
        notes = []
        for k in COEFFICIENTS:
            curve = b["curves"][k] if _sorted(b) else None
            coeffs[k], note = _ross_curve(freq, coeffs[k], curve, owner, k)
            if note:
                notes.append(note)
        ctx.assume(
            f"ROSS {b['class']} on node {n}: table values replaced by ROSS's smoothing spline at "
            f"the rows (up to "
            f"{max(np.max(np.abs(coeffs[k] - rows[k])) for k in COEFFICIENTS):.3g} N/m or N s/m "
            f"from the table), interpolated by the spline through them"
            + (
                "."
                if not notes
                else f", which is not ROSS's curve between the rows ({'; '.join(notes)})."
            )
        )
    bearing = Bearing(
        ctx.shaft,
        n,
        speeds=freq,
        clamp=ctx.clamp,
        interpolation="linear" if ctx.interpolation == "linear" else "spline",
        extrapolate=ctx.extrapolate,
        **coeffs,
    )
    if mass is None:
        return (bearing,)
    return bearing, Disk(ctx.shaft, bearing.node, mass=mass, Ip=0.0, It=0.0)


def _sorted(b: dict) -> bool:
    """ROSS fitted its curves to the table as given: usable if that order was increasing."""
    f = b["frequency"]
    return f is not None and bool(np.all(np.diff(f) > 0))


class BearingKind(CoefficientKind):
    """The ``bearing`` kind: one shaft node to ground on ``[u, v]``; carries static load."""

    name = "bearing"
    component = Bearing
    field = "bearings"
    label = "bearings"
    nodes = (("shaft", "node"),)
    ground = True
    static_load = True
    schema = (
        Field("shaft", "shaft", required=True),
        Field("node", "node", required=True),
        *coefficient_fields(),
    )
    ross = (
        RossHook(
            ("BearingElement",),
            _ross_record,
            _ross_bearing,
            "bearings/seals",
            keys=("kxx",),
            describe="bearing/seal elements with coefficient tables",
        ),
    )

    def owner(self, item: Bearing) -> str:
        return f"Bearing(shaft={item.shaft!r}, node={item.node})"

    def element_dofs(self, first: tuple[int, ...]) -> np.ndarray:
        return dofs.node_dofs(first[0])[dofs.TRANSLATION]

    def kernel(self, p: Mapping[str, Any], ratios: Any, speed: Any, group: Hashable) -> dict:
        k, c = self.coefficients(p, ratios, speed, group)
        return {"K": k, "C": c}


BEARING = register(BearingKind())
