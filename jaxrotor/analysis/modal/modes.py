"""``Modes`` and ``modal``: the damped (or undamped) modes at one speed, from one host
eigen-solve (``one_speed.solve_host``), with their damping measures and non-oscillating roots."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ...assembly import check_speed_range
from ...model.system import System
from .checks import check_frequency_rule, check_min_frequency, check_n_modes, raise_non_finite
from .labels import whirl_sign
from .one_speed import Host, solve_host
from .per_mode import describe, evaluation, solve_per_mode


class Modes(NamedTuple):
    """Modes at one speed, ordered by damped natural frequency (ascending).

    Attributes:
      eigenvalues: complex (m,) ``lambda`` (1/s), ``Im(lambda) > 0``.
      frequencies: damped natural frequencies ``w_d = Im(lambda)`` (rad/s).
      natural_frequencies: undamped natural frequencies ``w_n = |lambda|`` (rad/s).
      damping_ratios: ``zeta = -Re(lambda)/|lambda|``.
      log_decrements: ``delta = -2 pi Re(lambda)/Im(lambda) = 2 pi zeta / sqrt(1 - zeta^2)``
        (API 684 stability measure; negative means unstable).
      shapes: complex (n_dof, m) mode shapes, columns scaled to a largest entry of 1.
      torsional_share: (m,) kinetic-energy share in the theta_z DOFs.
      forward_share: (m,) share of the lateral kinetic energy whirling forward (own-shaft sense).
      whirl: (m,) +1 forward, -1 backward, 0 no lateral motion, each shaft judged against its
        own spin (a counter-rotating shaft's forward whirl is forward).
      real_roots: real parts of the non-oscillating roots (``|Im| <= tol``), ascending: rigid-body
        zeros (two per rigid-body mode) and the two real roots of each overdamped mode. A value
        clearly above 0 is a divergence instability.
      frequency_rule: how frequency-dependent elements were evaluated (package docstring,
        "Frequency-dependent elements"): ``None`` (the system has none), ``"synchronous"``,
        ``"mode"`` or the fixed frequency (rad/s).
      element_frequencies: (m,) the frequency (rad/s) at which the frequency-dependent elements
        were evaluated for each mode (``"mode"``: its converged frequency; a fixed rule: that
        frequency); ``None`` for ``"synchronous"`` (each element at its own shaft's speed) and
        without such elements.
      forward_share_global: (m,) share of the lateral kinetic energy whirling about the global
        +Z axis (the driving shaft's spin), whatever each shaft's own spin.
      whirl_global: (m,) +1 / -1 / 0 from ``forward_share_global``: the whirl in the global
        frame, as ROSS judges it (docs/ross.md). Equal to ``whirl`` on a single shaft and on
        co-rotating trains. ``None`` on results built without mode shapes.
    """

    eigenvalues: np.ndarray
    frequencies: np.ndarray
    natural_frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    shapes: np.ndarray
    torsional_share: np.ndarray
    forward_share: np.ndarray
    whirl: np.ndarray
    real_roots: np.ndarray = np.zeros(0)
    frequency_rule: str | float | None = None
    element_frequencies: np.ndarray | None = None
    forward_share_global: np.ndarray | None = None
    whirl_global: np.ndarray | None = None

    @property
    def kinds(self) -> list[str]:
        """'torsional' or 'lateral' for each mode."""
        return ["torsional" if s > 0.5 else "lateral" for s in self.torsional_share]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Damped natural frequencies in Hz."""
        return self.frequencies / (2 * np.pi)


def damping_measures(lam: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(natural frequency ``|lambda|``, damping ratio, log decrement) of each root ``lambda``."""
    lam = np.asarray(lam)
    wn = np.abs(lam)
    return wn, -lam.real / wn, -2 * np.pi * lam.real / lam.imag


def _real_roots(lam, tol, s, shifted) -> np.ndarray:
    """Non-oscillating roots; the rigid-body roots moved to +-2s are reported as exact zeros."""
    real = lam.real[np.abs(lam.imag) <= tol]
    for _ in range(int(np.sum(shifted))):
        for target in (2 * s, -2 * s):
            real = np.delete(real, np.argmin(np.abs(real - target)))
    return np.sort(np.concatenate([real, np.zeros(2 * int(np.sum(shifted)))]))


def modal(
    system: System,
    speed: float = 0.0,
    *,
    n_modes: int | None = None,
    damped: bool = True,
    min_frequency: float | None = None,
    frequency: str | float = "synchronous",
) -> Modes:
    """Damped (or undamped, ``damped=False``: C dropped, gyroscopics kept) modes at a speed.

    Args:
      system: the rotor train.
      speed: driving speed Omega (rad/s, >= 0).
      n_modes: keep the n_modes lowest modes (default: all).
      damped: include the damping matrix C.
      min_frequency: roots with ``Im(lambda) <= min_frequency`` (rad/s) do not count as modes
        (they go to ``Modes.real_roots`` when ``|Im| <= min_frequency``); default ``1e-6 s`` with
        ``s = sqrt(min_i K_ii / M_ii)`` the model's reference frequency (package docstring).
      frequency: where frequency-dependent elements (``ElementKind.frequency_dependent``) are
        evaluated: ``"synchronous"`` (default: each at its own shaft's running frequency),
        ``"mode"`` (each mode at its own frequency, iterated to ``w = Im(lambda)``) or a fixed
        frequency (rad/s); see the package docstring. Unused without such elements;
        ``Modes.frequency_rule`` says what was done.

    Solves ``(lambda^2 M + lambda (C + G(Omega)) + K(Omega)) phi = 0`` in shift-invert state
    space; see the package docstring for the selection of one root per conjugate pair and for the
    energy labels.

    Example (a 10 kg Jeffcott rotor on k = 1e6 N/m with zeta = 0.02, physics notes 5.1):
      >>> import jaxrotor as jr
      >>> light = jr.Material(rho=1e-6, E=200e9, G=79.3e9)
      >>> shaft = jr.Shaft("j", lengths=[0.2], outer_diameters=[0.05], material=light,
      ...                  rotary_inertia=False)
      >>> c = 2 * 0.02 * (1e6 * 10) ** 0.5
      >>> sys = jr.System(shafts=[shaft],
      ...     disks=[jr.Disk("j", n, mass=5.0, Ip=0.0, It=0.0) for n in (0, 1)],
      ...     bearings=[jr.Bearing("j", n, kxx=5e5, kyy=5e5, cxx=c / 2, cyy=c / 2)
      ...               for n in (0, 1)])
      >>> m = jr.modal(sys, 0.0, n_modes=2)
      >>> [round(float(x), 3) for x in m.natural_frequencies], round(float(m.damping_ratios[0]), 4)
      ([316.228, 316.228], 0.02)
    """
    if n_modes is not None:
        check_n_modes(n_modes, "modal")
    mf = check_min_frequency(min_frequency, "modal")
    rule = check_frequency_rule(frequency, "modal")
    check_speed_range(system, speed)
    host = Host(system)
    if host.by_frequency and rule == "mode":
        r = solve_per_mode(host, float(speed), mf, bool(damped), n_modes, "modal")
    else:
        r = solve_host(host, speed, mf, bool(damped), n_modes, evaluation(host, rule))
    return modes_from(r, n_modes, "modal", speed, describe(host, rule))


def modes_from(
    r: dict[str, Any],
    n_modes: int | None,
    where: str,
    speed: ArrayLike,
    rule: str | float | None = None,
) -> Modes:
    """``Modes`` from one ``solve_host`` (or ``per_mode.solve_per_mode``) result (the n_modes
    lowest; all if None); ``rule``: the ``frequency_rule`` to report."""
    if not np.all(np.isfinite(r["lam_all"])):
        raise_non_finite(where, speed)
    keep = np.flatnonzero(r["valid"])[:n_modes]
    lam = r["lam_all"][r["idx"][keep]]
    shapes = r["phi"][:, keep]
    if shapes.shape[1]:
        big = np.argmax(np.abs(shapes), axis=0)
        shapes = shapes / shapes[big, np.arange(shapes.shape[1])]
    wn, zeta, logdec = damping_measures(lam)
    real_roots = _real_roots(r["lam_all"], r["tol"], r["s"], r["shifted"])
    fs = r["fshare"][keep]
    fg = r["fshare_global"][keep] if "fshare_global" in r else None
    return Modes(
        eigenvalues=lam,
        frequencies=lam.imag,
        natural_frequencies=wn,
        damping_ratios=zeta,
        log_decrements=logdec,
        shapes=shapes,
        torsional_share=r["tors"][keep],
        forward_share=fs,
        whirl=whirl_sign(fs, r["lat"][keep]),
        real_roots=real_roots,
        frequency_rule=rule,
        element_frequencies=element_frequencies(r, rule, keep),
        forward_share_global=fg,
        whirl_global=None if fg is None else whirl_sign(fg, r["lat"][keep]),
    )


def element_frequencies(r: dict[str, Any], rule: str | float | None, keep: np.ndarray) -> Any:
    """``Modes.element_frequencies`` of the modes ``keep`` of one result (see ``Modes``)."""
    if rule is None or rule == "synchronous":
        return None
    if rule == "mode":
        return r["element_frequencies"][keep]
    return np.full(keep.shape, float(rule))
