"""jaxrotor: differentiable rotordynamics of geared and multi-shaft rotor trains, in JAX.

Importing jaxrotor enables float64 in JAX (``jax_enable_x64``): rotor models put stiffnesses of
1e9 N/m next to masses of 1 kg, and float32 gives wrong answers for them. All quantities are SI.
"""

from __future__ import annotations

import os

# XLA's CPU backend runs the many small LU factorisations of a batched sweep in parallel on its own
# thread pool, calling LAPACK from SciPy's OpenBLAS. OpenBLAS's own threads then compete with
# XLA's: on a busy 2-core machine a 400-speed sweep was measured 4x slower (366 s against 90 s).
# One BLAS thread per call is right for these small matrices; an explicit setting is respected.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from . import _xla  # noqa: E402

# XLA's classic CPU code generator only if asked (JAXROTOR_XLA_FAST_COMPILE=1): the CLI and the
# test suite ask for it (faster compiles), the library keeps XLA's defaults (``jaxrotor._xla``).
_xla.configure()

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

from . import _cache  # noqa: E402

# The persistent XLA compilation cache, per user, unless switched off or configured by the user
# (``jaxrotor._cache``: JAXROTOR_CACHE=off, JAXROTOR_CACHE_DIR, JAXROTOR_CACHE_MAX_MB).
_cache.configure()

from . import _compat  # noqa: E402
from . import bearings as bearings  # noqa: E402
from . import units as units  # noqa: E402
from ._validate import FieldError as FieldError  # noqa: E402
from ._version import __version__ as __version__  # noqa: E402
from .analysis import transient as transient  # noqa: E402
from .analysis.gear_excitation import GearResponse as GearResponse  # noqa: E402
from .analysis.gear_excitation import gear_response as gear_response  # noqa: E402
from .analysis.harmonic import Response as Response  # noqa: E402
from .analysis.harmonic import SingularResponseError as SingularResponseError  # noqa: E402
from .analysis.harmonic import unbalance_response as unbalance_response  # noqa: E402
from .analysis.harmonic import uncoupled as uncoupled  # noqa: E402
from .analysis.modal import Campbell as Campbell  # noqa: E402
from .analysis.modal import CriticalSpeed as CriticalSpeed  # noqa: E402
from .analysis.modal import Modes as Modes  # noqa: E402
from .analysis.modal import campbell as campbell  # noqa: E402
from .analysis.modal import critical_speeds as critical_speeds  # noqa: E402
from .analysis.modal import modal as modal  # noqa: E402
from .analysis.modal import torsional_frequencies as torsional_frequencies  # noqa: E402
from .analysis.statics import Statics as Statics  # noqa: E402
from .analysis.statics import static_analysis as static_analysis  # noqa: E402
from .analysis.statics import with_static_loads as with_static_loads  # noqa: E402
from .assembly import Matrices as Matrices  # noqa: E402
from .assembly import assemble as assemble  # noqa: E402
from .assembly import dynamic_stiffness as dynamic_stiffness  # noqa: E402
from .design import standards as standards  # noqa: E402
from .design import tolerance as tolerance  # noqa: E402
from .elements.coupling import Coupling as Coupling  # noqa: E402
from .elements.fluid_film_bearing import FluidFilmBearing as FluidFilmBearing  # noqa: E402
from .elements.fluid_film_bearing import tabulate_fluid_film as tabulate_fluid_film  # noqa: E402
from .io.toml import load as load  # noqa: E402
from .io.toml import save as save  # noqa: E402
from .model.case import Model as Model  # noqa: E402
from .model.case import Probe as Probe  # noqa: E402
from .model.components import STEEL as STEEL  # noqa: E402
from .model.components import Bearing as Bearing  # noqa: E402
from .model.components import Disk as Disk  # noqa: E402
from .model.components import GearMesh as GearMesh  # noqa: E402
from .model.components import InterShaftBearing as InterShaftBearing  # noqa: E402
from .model.components import Material as Material  # noqa: E402
from .model.components import Shaft as Shaft  # noqa: E402
from .model.components import Unbalance as Unbalance  # noqa: E402
from .model.excitations import GearRunout as GearRunout  # noqa: E402
from .model.excitations import TransmissionError as TransmissionError  # noqa: E402
from .model.system import DOF_NAMES as DOF_NAMES  # noqa: E402
from .model.system import System as System  # noqa: E402

# Old module paths (before the layered packages), importable with a DeprecationWarning.
_compat.install(
    {
        "jaxrotor.harmonic": "jaxrotor.analysis.harmonic",
        "jaxrotor.modal": "jaxrotor.analysis.modal",
        "jaxrotor.orbits": "jaxrotor.analysis.orbits",
        "jaxrotor.sweeps": "jaxrotor.analysis.sweeps",
        "jaxrotor.objectives": "jaxrotor.design.objectives",
        "jaxrotor.sensitivity": "jaxrotor.design.sensitivity",
        "jaxrotor.fit": "jaxrotor.design.fit",
        "jaxrotor.tolerance": "jaxrotor.design.tolerance",
        "jaxrotor.standards": "jaxrotor.design.standards",
        "jaxrotor.components": "jaxrotor.model.components",
        "jaxrotor.system": "jaxrotor.model.system",
    }
)


def __getattr__(name: str):
    # ``jaxrotor.harmonic`` etc. without an import of their own (they used to be imported here).
    if f"jaxrotor.{name}" in _compat.MOVED:
        import importlib

        return importlib.import_module(f"jaxrotor.{name}")
    raise AttributeError(f"module 'jaxrotor' has no attribute {name!r}")
