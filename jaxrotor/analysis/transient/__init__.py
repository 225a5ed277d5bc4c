r"""Transient analyses: run-up and coast-down through the criticals, torsional start-up.

* ``run_up(system, unbalances, profile, probes)``: the lateral-torsional train driven at a
  prescribed speed ``Omega(t)`` (``Ramp``, ``Table``), every shaft at ``r_s Omega``, gyroscopics
  at the instantaneous speed plus the angular-acceleration term ``Omega' G q``, speed-table
  bearings at each shaft's instantaneous speed, unbalance forces from the shaft angles with
  the tangential term (``runup``). ``RunUp``: probe orbits, the envelope against speed (run-up
  Bode), the peak and its speed, waterfalls, gear-mesh forces.
* ``start_up(system, motor, loads, duration)``: the torsional train from rest under a motor's
  torque-speed curve (``InductionMotor`` (Kloss), ``TableMotor``, ``SynchronousMotor`` with its
  twice-slip pulsation) against its loads (``QuadraticLoad``, ``TableLoad``); the speed comes
  from the equations of motion (``startup``). ``StartUp``: torque in every shaft element and
  gear mesh, peaks and ratios to rated, resonance passages.

Both run one compiled implicit integrator (``integrator``, a ``lax.scan``): Newmark's average
acceleration or Chung & Hulbert's generalised-alpha (``schemes``), a fixed step from the
highest retained frequency (``schemes.step_size``: relative period error <= ``period_error``),
samples saved every ``decimate`` steps, the effective matrix inverted once per segment and each
step's exact matrix solved by residual corrections written as products with the segment's
precomputed matrices (``c + 2`` products a step), ``jax.checkpoint`` on the scan bodies so
reverse-mode gradients need memory for the saved samples, not for every step. Both take the
full model or a modal reduction (``reduction``: the first N modes plus the static correction of
the loads; the reduction's steady-response error is reported).
"""

from __future__ import annotations

from . import integrator as integrator
from . import operators as operators
from . import profiles as profiles
from . import reduction as reduction
from . import response as response
from . import schemes as schemes
from . import signals as signals
from . import torques as torques
from .profiles import Ramp as Ramp
from .profiles import Table as Table
from .reduction import Reduction as Reduction
from .reduction import modal_basis as modal_basis
from .reduction import reduction_error as reduction_error
from .response import TimeResponse as TimeResponse
from .response import time_response as time_response
from .runup import RunUp as RunUp
from .runup import run_up as run_up
from .schemes import GeneralizedAlpha as GeneralizedAlpha
from .schemes import Newmark as Newmark
from .schemes import step_size as step_size
from .startup import StartUp as StartUp
from .startup import start_up as start_up
from .torques import ConstantTorque as ConstantTorque
from .torques import InductionMotor as InductionMotor
from .torques import QuadraticLoad as QuadraticLoad
from .torques import SynchronousMotor as SynchronousMotor
from .torques import TableLoad as TableLoad
from .torques import TableMotor as TableMotor
