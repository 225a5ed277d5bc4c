"""The turbo-chiller's gear excitations (assumed: the seed paper gives none): gear runout and
the static transmission error of its mesh, and the rated torque (``gear_excitations``; also
``jaxrotor.examples.turbo_chiller.gear_excitations``); and the example ``turbo-chiller-gears``
(``build``): the turbo-chiller with its tooth counts on the mesh and these excitations in the
model, shipped as ``turbo_chiller_gears.toml`` (``TOML_PATH``; ``jaxrotor run
turbo-chiller-gears`` reports the dynamic mesh force, the dynamic factor, the bearing forces and
the orbits with the tooth-mesh harmonics)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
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


#: The assumptions of ``build()`` that replace the turbo-chiller's constant-mesh one.
GEAR_ASSUMPTIONS = (
    "Gear mesh: one spur mesh (no helix, no axial or tilt coupling), mean stiffness k_m, at the "
    "gear nodes, with the tooth counts 142/41 on the mesh (the speed ratio is exactly 142/41 and "
    "the transmission error's tooth count is the mesh's); the bull gear's mass and inertia are G1 "
    "only, the pinion's are its shaft elements.",
    "Gear runout (assumed; the seed gives none): eccentricity 8 um at 0 deg on the bull gear "
    "(d = 384 mm) and 5 um at 90 deg on the pinion (d = 111 mm), i.e. radial runouts (2 e) of 16 "
    "and 10 um: of the order of ISO 1328-2 grade 4-5 for these diameters at m_t 2.7 mm [std, from "
    "memory, not re-read]; the angles are arbitrary.",
    "Static transmission error (assumed): 0.5, 0.15, 0.05 um zero to peak at phases 0, 40, 80 deg "
    "for the tooth-mesh harmonics 1-3 (142 x 57 Hz = 8094 Hz at rated speed): a ground spur mesh "
    "with profile relief has a loaded TE of about 1 um peak to peak, falling by about 3x per "
    "harmonic [assume]. No mesh-stiffness variation is given.",
    "Driving torque 1675 N m on the bull gear: the rated 600 kW at the rated 3420 rpm (constant "
    "torque; the static mesh force W_s = T / r_b1 of the dynamic factor).",
)

#: ``build()`` as a model file (``jaxrotor.io.load(TOML_PATH)`` gives it exactly). Regenerate
#: with ``python -m jaxrotor.examples.turbo_chiller_gears``.
TOML_PATH = Path(__file__).with_suffix(".toml")


def build() -> Model:
    """The example ``turbo-chiller-gears``: ``turbo_chiller.build()`` with the tooth counts
    ``TEETH`` on its mesh and ``gear_excitations`` in the model (the transmission error takes
    the mesh's tooth count), named ``turbo_chiller_gears``; the gear assumptions
    (``GEAR_ASSUMPTIONS``) replace the constant-mesh one.

    Example:
      >>> from jaxrotor.examples import turbo_chiller_gears
      >>> m = turbo_chiller_gears.build()
      >>> m.system.gears[0].driving_teeth, m.gear_excitations.transmission_errors[0].teeth
      (142, 142)
    """
    from ..model.excitations import TransmissionError
    from .turbo_chiller import TEETH
    from .turbo_chiller import build as build_chiller

    base = build_chiller()
    mesh = dataclasses.replace(base.system.gears[0], driving_teeth=TEETH[0], driven_teeth=TEETH[1])
    system = base.system.replace_components({"gear": (mesh,)})
    ex = gear_excitations(base)
    te = TransmissionError(
        0, None, ex.transmission_errors[0].amplitudes, ex.transmission_errors[0].phases
    )
    kept = tuple(a for a in base.assumptions if not a.startswith("Gear mesh: one spur mesh"))
    return dataclasses.replace(
        base,
        name="turbo_chiller_gears",
        system=system,
        description=base.description
        + " With the gear excitations: gear runout and static transmission error.",
        assumptions=kept + GEAR_ASSUMPTIONS,
        gear_excitations=ex._replace(transmission_errors=(te,)),
    )


if __name__ == "__main__":  # pragma: no cover
    from ..io import save

    save(build(), TOML_PATH, strict=True)
    print(f"wrote {TOML_PATH}")
