"""The API 617 / API 684 lateral analysis: undamped critical speed map, damped unbalance
response with amplification factors, separation margins, vibration limits and the
close-clearance check, Level I stability, for every bearing case, with the margins' gradients.

``api617(model, spec)`` runs it (``analysis``); ``spec.Api617Spec`` holds what the rotor model
does not (operating range, stages, clearances, bearing cases; the model file's ``[api617]``
tables, ``jaxrotor.io.toml.api617``). The formulas and their sources are in
``jaxrotor.design.standards``; every number is SI, speeds are driver speeds (each shaft on its
own scale ``|r_s|`` times them).

Submodules (one concept each):

* ``spec``: the inputs (``Api617Spec``, ``Stage``, ``Clearance``, ``BearingCase``);
* ``cases``: the bearing cases as one stacked pytree (``vmap`` over cases);
* ``ucs``: the undamped critical speed map (one ``vmap``-ed symmetric eigen-solve over the
  support stiffness grid), bearing curves, intersections and their mode shapes;
* ``eigenpair``: Newton refinement of one eigenpair in the solver's storage, with implicit
  derivatives; ``pairs``: the same for whole systems, batched over cases;
* ``tracking``: the lateral modes followed over the speed range, their critical speeds;
* ``response``: the one-harmonic unbalance response at chosen locations (compiled sweeps);
* ``placement``: the API test unbalance of a critical speed (antinodes, W, angles);
* ``unbalance``: the response analysis of every critical speed of every case; ``checks``: the
  API checks of each (AF, separation margin, vibration limit, clearances); ``local``: the
  response on local grids around the peaks, and the largest values of sampled curves;
* ``roots``: the Illinois method on many brackets at once (crossings, ``Q_0``, intersections);
* ``stability``: Level I (``Q_A``, log decrement against cross-coupling, ``Q_0``, screening);
* ``sensitivity``: the margins as differentiable functions, their gradients and ranking;
* ``analysis``: ``api617`` and ``Api617Results`` (with the PASS/FAIL verdicts).
"""

from __future__ import annotations

from .analysis import Api617Results as Api617Results
from .analysis import Verdict as Verdict
from .analysis import api617 as api617
from .spec import Api617Spec as Api617Spec
from .spec import BearingCase as BearingCase
from .spec import Clearance as Clearance
from .spec import Stage as Stage
from .stability import LevelI as LevelI
from .stability import level1 as level1
from .ucs import UCSMap as UCSMap
from .ucs import ucs_map as ucs_map
from .unbalance import ModeResult as ModeResult
from .unbalance import analyse_response as analyse_response
