"""Fitting model parameters (being split into submodules; the whole module is in :mod:`.solver`)."""

from .solver import FitResult as FitResult
from .solver import Identifiability as Identifiability
from .solver import IdentifiabilityError as IdentifiabilityError
from .solver import Measurement as Measurement
from .solver import _analyse as _analyse
from .solver import fit as fit
from .solver import identifiability as identifiability
from .solver import predict as predict
from .solver import predict_unjitted as predict_unjitted
from .solver import select as select
from .solver import synthetic_measurement as synthetic_measurement
