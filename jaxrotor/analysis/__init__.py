"""The analyses: what an engineer asks of a model, each built on ``jaxrotor.assembly`` and
``jaxrotor.solve``.

* ``harmonic``: the multi-frequency unbalance response over a speed grid (``Response``);
* ``gear_excitation``: gear runout and static transmission error with unbalances, as more
  harmonics of the same solve (``gear_response``: mesh force, dynamic factor, bearing forces);
* ``orbits``: exact orbit radii of multi-harmonic responses;
* ``modal``: damped modes, Campbell diagram, critical speeds, torsional frequencies;
* ``statics``: the static state (gravity, gear-mesh loads; deflections, reactions, journal
  loads and eccentricities of fluid-film bearings, nonlinear for 3+ supports);
* ``sweeps``: chunked, sharded and Monte Carlo sweeps over large grids and unbalance sets;
* ``transient``: run-up and coast-down through the criticals, torsional start-up, time response
  (a compiled implicit integrator).
"""

from __future__ import annotations
