"""The turbo-chiller's gear excitations (assumed: the seed paper gives none): gear runout and
the static transmission error of its mesh, and the rated torque (``gear_excitations``; also
``jaxrotor.examples.turbo_chiller.gear_excitations``)."""

from __future__ import annotations

from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from .. import units

if TYPE_CHECKING:
    from ..model.case import Model


#: Rated power (W) of the seed's turbo-chiller ("600 kW").
RATED_POWER = 600e3
#: Gear runout of the default model (assumed; the seed gives none): eccentricity (um) and its
#: angle (deg) at t = 0 per gear. 8 um on the bull gear (d = 384 mm) and 5 um on the pinion
#: (d = 111 mm) are radial runouts (2 e) of 16 and 10 um: of the order of ISO 1328-2 grade 4-5
#: for these diameters at m_t 2.7 mm [std, from memory, not re-read]; the angles are arbitrary.
GEAR_RUNOUT_UM = MappingProxyType({"driving": (8.0, 0.0), "driven": (5.0, 90.0)})
#: Static transmission error of the default model (assumed): zero-to-peak amplitudes (um) and
#: phases (deg) of the tooth-mesh harmonics 1-3 (142 x 57 Hz = 8094 Hz at rated speed). A
#: ground spur mesh with profile relief has a loaded TE of about 1 um peak to peak, falling by
#: about 3x per harmonic [assume].
TRANSMISSION_ERROR_UM = (0.5, 0.15, 0.05)
TRANSMISSION_ERROR_PHASES_DEG = (0.0, 40.0, 80.0)


def gear_excitations(model: Model | None = None) -> Any:
    """The default runouts and transmission error of the turbo-chiller's mesh (``GEAR_RUNOUT_UM``,
    ``TRANSMISSION_ERROR_UM``), with the rated torque ``RATED_POWER / Omega_rated`` = 1675 N m
    on the bull gear, as a ``jaxrotor.io.toml.GearExcitations`` (inputs of
    ``jaxrotor.gear_response``; ``torque`` for ``GearResponse.dynamic_factor``).

    Example:
      >>> from jaxrotor.examples import turbo_chiller
      >>> ex = turbo_chiller.gear_excitations()
      >>> round(ex.torque, 1), ex.transmission_errors[0].teeth
      (1675.3, 142)
    """
    from ..io.toml.gear_excitation import GearExcitations
    from ..model.excitations import GearRunout, TransmissionError
    from .turbo_chiller import TEETH, build  # here: turbo_chiller imports this module

    model = build() if model is None else model
    runouts = tuple(
        GearRunout(0, gear, units.um_to_m(e), units.deg_to_rad(a))
        for gear, (e, a) in GEAR_RUNOUT_UM.items()
    )
    te = TransmissionError(
        0,
        TEETH[0],
        units.um_to_m(list(TRANSMISSION_ERROR_UM)),
        units.deg_to_rad(list(TRANSMISSION_ERROR_PHASES_DEG)),
    )
    torque = RATED_POWER / float(model.rated_speed)
    return GearExcitations(runouts, (te,), torque)
