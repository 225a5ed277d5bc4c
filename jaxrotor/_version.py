"""The package version, in one place (read by ``jaxrotor.__version__`` and the XLA cache key)."""

from __future__ import annotations

__version__ = "0.1.0"
