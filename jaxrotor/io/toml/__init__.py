"""TOML model files: read and write a ``jaxrotor.model.case.Model`` (format: docs/model-format.md).

A model file holds engineering units (mm, rpm, deg, g mm, µm, cSt, degC; every key without a unit
suffix is SI: kg, kg m^2, N/m, N s/m, Pa, Pa s, kg/m^3) and 0-based node numbers, exactly as the
Python API numbers them. Values are converted to SI only through ``jaxrotor.units``.

* ``load(path)`` / ``loads(text)`` -> ``Model``: reads with the standard-library ``tomllib`` and
  validates everything before building the model. A mistake raises ``ModelFileError`` (a
  ``ValueError``) naming the file, the line, the table and the key, e.g.
  ``chiller.toml:57: 2nd [[bearing]], key 'speeds_rpm': must be strictly increasing ...``.
  Unknown tables and keys are errors, with a did-you-mean suggestion.
* ``dumps(model)`` / ``save(model, path)``: a small writer of our own. Floats are written with
  ``repr`` of the engineering value whose conversion gives back the model's SI value bit for bit
  (the shortest such value among the neighbours of ``value / unit``), so ``loads(dumps(m))``
  equals ``m`` exactly (``differences`` is empty). Every SI value that came from engineering
  units (a file, or ``units.mm_to_m`` & co. in Python) has such a value. A few SI values have
  none (multiplying by 1e-3 skips ~2 % of the doubles, by 2 pi/60 ~40 %); those are written to
  the nearest double (a relative change below 2.3e-16) with a warning, or ``strict=True``
  raises instead.
* ``differences(a, b)``: every field where two models differ (floats compared bit for bit).

Submodules: ``locate`` (``ModelFileError`` and the line locator), ``sections`` (the tables of the
format and their keys, element tables from the element kinds' schemas), ``fields`` (reading one
table's values), ``read`` (``load``, ``loads``, the model-level sections), ``write`` (``dumps``,
``save``), ``compare`` (``differences``), ``api617`` (the ``[api617]`` tables of the API 617
analysis: ``load_api617``, ``loads_api617``, ``dumps_api617``), ``gear_excitation`` (the
``[gear_excitation]``, ``[[gear_runout]]``, ``[[transmission_error]]`` and
``[[mesh_stiffness_variation]]`` tables, which ``load`` reads into ``Model.gear_excitations`` and
``dumps`` writes back; ``load_gear_excitations``, ``loads_gear_excitations``,
``dumps_gear_excitations``).
"""

from __future__ import annotations

from .api617 import dumps_api617 as dumps_api617
from .api617 import load_api617 as load_api617
from .api617 import loads_api617 as loads_api617
from .compare import differences as differences
from .gear_excitation import GearExcitations as GearExcitations
from .gear_excitation import dumps_gear_excitations as dumps_gear_excitations
from .gear_excitation import load_gear_excitations as load_gear_excitations
from .gear_excitation import loads_gear_excitations as loads_gear_excitations
from .locate import ModelFileError as ModelFileError
from .read import MAX_NESTING as MAX_NESTING
from .read import load as load
from .read import loads as loads
from .sections import FORMAT_VERSION as FORMAT_VERSION
from .write import dumps as dumps
from .write import save as save
