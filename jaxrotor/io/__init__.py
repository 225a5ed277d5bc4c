"""Model files. ``jaxrotor.io.toml``: the human-editable TOML format (docs/model-format.md).

Not imported by ``import jaxrotor``; import ``jaxrotor.io`` when you read or write files.
"""

from .toml import ModelFileError as ModelFileError
from .toml import differences as differences
from .toml import dumps as dumps
from .toml import load as load
from .toml import loads as loads
from .toml import save as save
