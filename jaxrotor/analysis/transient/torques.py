r"""Driving and load torques of a start-up: induction and synchronous motors, compressor loads.

Every model is a pytree dataclass (its numbers are differentiable leaves) called as
``model(omega, angle, t)`` with the speed ``omega`` (rad/s) and angle (rad) of its node measured
in its shaft's own spin sense (``omega > 0`` turning forwards); it returns the torque (N m)
in that sense: a motor's is positive when it drives, a load's is the torque it absorbs
(positive when it brakes a forward rotation). ``startup`` applies them about the global axis.

Motors:

* ``InductionMotor(synchronous_speed, breakdown_torque, breakdown_slip)``: Kloss's
  steady-state torque-speed curve ``T = 2 T_k s s_k / (s^2 + s_k^2)``, ``s = 1 - omega /
  omega_s`` (the equivalent circuit with the stator resistance neglected, as in the induction
  machine chapters of Fitzgerald, Kingsley & Umans, "Electric Machinery", McGraw-Hill; the
  same as ``2 T_k / (s/s_k + s_k/s)`` but smooth at ``s = 0``). ``InductionMotor.from_rating`` finds
  ``s_k`` from the rated slip and the breakdown-to-rated torque ratio ``lambda``: Kloss at the
  rated point gives ``s_k = s_r (lambda + sqrt(lambda^2 - 1))``. Electromagnetic transients
  (the decaying line-frequency torque of the first cycles) are not modelled.
* ``TableMotor(speeds, torques)``: a measured or vendor torque-speed curve, linear between
  points (held beyond the ends).
* ``SynchronousMotor(synchronous_speed, speeds, average, pulsating, pole_pairs)``: during the
  asynchronous start of a salient-pole synchronous motor the torque is an average part plus a
  part pulsating at twice the slip frequency (the transient torsional analysis API RP 684
  asks for synchronous-motor trains; Szenasi & von Nimitz, "Transient analysis of synchronous
  motor trains", Proc. 7th Turbomachinery Symposium, Texas A&M, 1978)::

      T = T_avg(omega) + T_p(omega) sin(2 p (omega_s t - angle))

  the phase ``2 p int (omega_s - omega) dt``: the electrical slip frequency is ``p (omega_s -
  omega)`` rad/s, so the pulsation falls from ``2 f_line`` at standstill to 0 at synchronism.
  ``T_avg``, ``T_p`` are tables against speed.

Loads:

* ``QuadraticLoad(torque, speed)``: a compressor or fan, ``T = torque (omega / speed) |omega /
  speed|`` (it brakes either direction of rotation; C^1 at rest).
* ``TableLoad(speeds, torques)``: linear between points; odd in the speed (``-T(-omega)``
  below zero).
* ``ConstantTorque(torque)``: a constant torque (a step when applied from t = 0), for motors or
  loads alike; the closed-form test case.
"""

from __future__ import annotations

import math
from typing import Any

import jax.numpy as jnp
import numpy as np
from jax.typing import ArrayLike

from ..._pytree import pytree_dataclass
from ..._validate import float_array, is_traced, positive


def _scalar(obj, field: str, *, allow_zero: bool = False, unit: str = "") -> None:
    v = positive(getattr(obj, field), field, type(obj).__name__, allow_zero=allow_zero, unit=unit)
    if np.shape(v) != ():
        raise ValueError(f"{type(obj).__name__}: field '{field}' must be a scalar ({unit}).")
    object.__setattr__(obj, field, v)


def _table(obj, x: str, ys: tuple[str, ...], *, nonneg: bool = False) -> None:
    owner = type(obj).__name__
    sx = float_array(getattr(obj, x), x, owner)
    if np.ndim(sx) != 1 or np.shape(sx)[0] < 2:
        raise ValueError(f"{owner}: field '{x}' must be a 1-D table of at least 2 speeds (rad/s).")
    if not is_traced(sx) and np.any(np.diff(np.asarray(sx)) <= 0):
        raise ValueError(f"{owner}: field '{x}' must increase strictly (rad/s).")
    object.__setattr__(obj, x, sx)
    for y in ys:
        v = float_array(getattr(obj, y), y, owner)
        if np.shape(v) != np.shape(sx):
            raise ValueError(
                f"{owner}: field '{y}' has shape {np.shape(v)}; give one value per speed of "
                f"'{x}' {np.shape(sx)}."
            )
        if nonneg and not is_traced(v) and np.any(np.asarray(v) < 0):
            raise ValueError(f"{owner}: field '{y}' must be >= 0 (N m).")
        object.__setattr__(obj, y, v)


@pytree_dataclass()
class InductionMotor:
    """Kloss's torque-speed curve (module docstring); SI: rad/s, N m, slip (-)."""

    synchronous_speed: Any
    breakdown_torque: Any
    breakdown_slip: Any

    def __post_init__(self):
        _scalar(self, "synchronous_speed", unit="rad/s")
        _scalar(self, "breakdown_torque", unit="N m")
        _scalar(self, "breakdown_slip")

    @classmethod
    def from_rating(
        cls,
        *,
        rated_power: float,
        rated_speed: float,
        synchronous_speed: float,
        breakdown_ratio: float = 2.5,
    ) -> InductionMotor:
        """From the nameplate: power (W), rated and synchronous speed (rad/s) and the
        breakdown-to-rated torque ratio ``lambda`` (> 1): ``T_r = P / omega_r``, ``s_r = 1 -
        omega_r / omega_s``, ``s_k = s_r (lambda + sqrt(lambda^2 - 1))``, ``T_k = lambda T_r``."""
        if not 0 < rated_speed < synchronous_speed:
            raise ValueError(
                f"InductionMotor.from_rating: need 0 < rated_speed < synchronous_speed (rad/s), "
                f"got {rated_speed} and {synchronous_speed}."
            )
        if not breakdown_ratio > 1:
            raise ValueError(
                f"InductionMotor.from_rating: breakdown_ratio must be > 1, got {breakdown_ratio}."
            )
        t_r = rated_power / rated_speed
        s_r = 1.0 - rated_speed / synchronous_speed
        s_k = s_r * (breakdown_ratio + math.sqrt(breakdown_ratio**2 - 1.0))
        return cls(synchronous_speed, breakdown_ratio * t_r, s_k)

    def __call__(self, omega, angle, t):
        s = 1.0 - omega / self.synchronous_speed
        sk = self.breakdown_slip
        return 2.0 * self.breakdown_torque * s * sk / (s * s + sk * sk)


@pytree_dataclass()
class TableMotor:
    """Torque (N m) against speed (rad/s), linear between points, held beyond the ends."""

    speeds: Any
    torques: Any

    def __post_init__(self):
        _table(self, "speeds", ("torques",))

    def __call__(self, omega, angle, t):
        return jnp.interp(omega, self.speeds, self.torques)


@pytree_dataclass()
class SynchronousMotor:
    """Average + twice-slip-frequency pulsating torque of an asynchronous start (module
    docstring): tables ``average``, ``pulsating`` (N m) against ``speeds`` (rad/s)."""

    synchronous_speed: Any
    speeds: Any
    average: Any
    pulsating: Any
    pole_pairs: Any = 1.0

    def __post_init__(self):
        _scalar(self, "synchronous_speed", unit="rad/s")
        _scalar(self, "pole_pairs")
        _table(self, "speeds", ("average", "pulsating"))

    def __call__(self, omega, angle, t):
        avg = jnp.interp(omega, self.speeds, self.average)
        amp = jnp.interp(omega, self.speeds, self.pulsating)
        return avg + amp * jnp.sin(2.0 * self.pole_pairs * (self.synchronous_speed * t - angle))

    def pulsation_frequency(self, omega: ArrayLike) -> ArrayLike:
        """The pulsating torque's frequency ``2 p (omega_s - omega)`` (rad/s)."""
        return 2.0 * self.pole_pairs * (self.synchronous_speed - omega)


@pytree_dataclass()
class QuadraticLoad:
    """``torque (omega / speed) |omega / speed|``: ``torque`` (N m) at ``speed`` (rad/s)."""

    torque: Any
    speed: Any

    def __post_init__(self):
        _scalar(self, "torque", allow_zero=True, unit="N m")
        _scalar(self, "speed", unit="rad/s")

    def __call__(self, omega, angle, t):
        x = omega / self.speed
        return self.torque * x * jnp.abs(x)


@pytree_dataclass()
class TableLoad:
    """Absorbed torque (N m, >= 0) against speed (rad/s, from 0), odd in the speed."""

    speeds: Any
    torques: Any

    def __post_init__(self):
        _table(self, "speeds", ("torques",), nonneg=True)

    def __call__(self, omega, angle, t):
        return jnp.sign(omega) * jnp.interp(jnp.abs(omega), self.speeds, self.torques)


@pytree_dataclass()
class ConstantTorque:
    """A constant torque (N m), in the spin sense."""

    torque: Any

    def __post_init__(self):
        v = float_array(self.torque, "torque", "ConstantTorque")
        if np.shape(v) != ():
            raise ValueError("ConstantTorque: field 'torque' must be a scalar (N m).")
        object.__setattr__(self, "torque", v)

    def __call__(self, omega, angle, t):
        return self.torque + 0.0 * omega


MOTORS = (InductionMotor, TableMotor, SynchronousMotor, ConstantTorque)
LOADS = (QuadraticLoad, TableLoad, ConstantTorque)
