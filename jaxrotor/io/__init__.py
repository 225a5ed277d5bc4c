"""Model files: ``jaxrotor.io.toml``, the human-editable TOML format (docs/model-format.md), and
``jaxrotor.io.ross``, import of ROSS rotors (objects and ROSS's saved TOML) and export to ROSS
(``to_ross``).

Not imported by ``import jaxrotor``; import ``jaxrotor.io`` when you read or write files.
"""

from __future__ import annotations

from .ross import from_ross as from_ross
from .ross import load_ross_toml as load_ross_toml
from .ross import to_ross as to_ross
from .toml import ModelFileError as ModelFileError
from .toml import differences as differences
from .toml import dumps as dumps
from .toml import dumps_api617 as dumps_api617
from .toml import load as load
from .toml import load_api617 as load_api617
from .toml import loads as loads
from .toml import loads_api617 as loads_api617
from .toml import save as save
