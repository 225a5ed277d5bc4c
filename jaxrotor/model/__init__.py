"""The model layer: what a rotor train is, independent of any analysis.

* ``components``: the shaft and its material, and the unbalance (the element kinds' own
  components live with their kinds in ``jaxrotor.elements`` and are re-exported there);
* ``system``: ``System``, the shafts plus the elements that load and couple them, its DOF map
  and its speed plan (each shaft's signed speed ratio);
* ``case``: ``Model`` and ``Probe``, a complete analysis case (system, unbalances, probes,
  speed range, rated speed), which is what a model file holds.

Depends on ``jaxrotor.dofs`` and ``jaxrotor.elements`` only.
"""

from __future__ import annotations

from .case import Model as Model
from .case import Probe as Probe
from .system import System as System
