"""The ``FluidFilmBearing`` element with a tilting-pad geometry (model-file ``type = "tilting"``):
its coefficients inside the compiled assembly against ``jaxrotor.bearings.coefficients`` of the
same ``TiltingPad`` (the synchronously reduced K and C: pad tilts condensed at the journal's own
speed), on a shaft spinning about +Z and, against a hand-mirrored geometry, on one spinning about
-Z; the model file round trip; and the errors (a key of the other type). The static analysis with
tilting pads: test_statics_tilting.

Error model (``FILM_NOISE``, as in test_fluid_film_element): two compiled computations of the
same film coefficients (the element's kernel inside the assembly, ``coefficients`` in its own
program) agree to the relative noise of one film solution, ~1e-11: the Reynolds solves round to
~cond eps ~1e-13, amplified by the equilibrium's cond(K) ~1e2 (the pads' condensation adds
cond(Z_pp) eps ~1e-13, see ``frequency_coefficients``); Newton's stopping rule at 1e-9 c and
the pad-tilt rule at 1e-13 contribute ~(step)^2, far less.

One geometry (4 pads, 16 x 4 intervals per pad, as in test_bearings_tilting), one compiled
assembly for both shafts (one element group), one compiled ``coefficients`` for both
geometries (the same tree structure).
"""

from __future__ import annotations

import math

import jax
import numpy as np
import pytest
from helpers import within

import jaxrotor as jr
from jaxrotor import io
from jaxrotor.assembly import bearing_matrices
from jaxrotor.bearings import TiltingPad, coefficients

FILM_NOISE = 1e-11
GEOMETRY = dict(
    diameter=0.1, length=0.05, clearance=75e-6, viscosity=0.02, n_pads=4,
    pad_arc=math.radians(80), pivot_angle=math.radians(45), preload=0.3, n_theta=16, n_z=4,
)  # fmt: skip
#: an offset pivot at an angle without symmetry, so that the mirror image is another bearing
MIRRORED = dict(GEOMETRY, pivot_angle=math.radians(30), offset=0.6)
#: oblique load (N) with every pad loaded at these speeds (test_bearings_tilting)
LOAD = (800.0, -2000.0)
SPEEDS = (600.0, 900.0)
S = np.diag([1.0, -1.0])


def _system() -> jr.System:
    """Two independent one-element shafts, "ccw" (about +Z) and "cw" (about -Z, speed ratio -1),
    each on a tilting-pad element at node 0 and a linear bearing at node 1."""
    shafts = [
        jr.Shaft("ccw", lengths=[0.2], outer_diameters=[0.05]),
        jr.Shaft("cw", lengths=[0.2], outer_diameters=[0.05], speed_ratio=-1.0),
    ]
    return jr.System(
        shafts=shafts,
        bearings=[jr.Bearing(s.name, 1, kxx=1e8, kyy=1e8) for s in shafts],
        elements=[
            jr.FluidFilmBearing("ccw", 0, geometry=TiltingPad(**GEOMETRY), load=LOAD),
            jr.FluidFilmBearing("cw", 0, geometry=TiltingPad(**MIRRORED), load=LOAD),
        ],
    )


@pytest.fixture(scope="module")
def system() -> jr.System:
    return _system()


@pytest.fixture(scope="module")
def assembled(system):
    """``(K, C)`` of the speed-dependent elements at each speed: one compiled program."""
    run = jax.jit(lambda s, w: bearing_matrices(s, w))
    return [tuple(np.asarray(x) for x in run(system, w)) for w in SPEEDS]


def _block(system, shaft: str, M: np.ndarray) -> np.ndarray:
    i = [system.dof(shaft, 0, "u"), system.dof(shaft, 0, "v")]
    return M[np.ix_(i, i)]


def test_element_gives_the_synchronous_coefficients(system, assembled):
    """Shaft about +Z: the element's K and C at the node are ``coefficients``' K and C (the pad
    tilts condensed at w = speed) of the same geometry and load."""
    ref = coefficients(TiltingPad(**GEOMETRY), SPEEDS, LOAD)
    assert ref.loaded.all()
    for j, (K, C) in enumerate(assembled):
        for name, M, R in (("K", K, ref.K[j]), ("C", C, ref.C[j])):
            a = _block(system, "ccw", M)
            within(np.abs(a - R).max(), FILM_NOISE * np.abs(R).max(), f"{name} at {SPEEDS[j]}")


def test_counter_rotating_shaft_solves_the_mirror_image(system, assembled):
    """Shaft about -Z: the element's coefficients are ``S K' S`` (S = diag(1, -1)) of the mirror
    image built by hand: pivots at -pivot_angle, the same offset (measured from the leading edge
    in the direction of rotation), load ``S W``. The offset pivot makes the mirror image a
    different bearing (its coefficients differ from the unmirrored one's by far more than
    rounding), so a wrong mirror would fail."""
    mirror = TiltingPad(**dict(MIRRORED, pivot_angle=-MIRRORED["pivot_angle"]))
    ref = coefficients(mirror, SPEEDS, S @ np.asarray(LOAD))
    plain = coefficients(TiltingPad(**MIRRORED), SPEEDS, S @ np.asarray(LOAD))
    for j, (K, C) in enumerate(assembled):
        for name, M, R, P in (("K", K, ref.K[j], plain.K[j]), ("C", C, ref.C[j], plain.C[j])):
            a, b = _block(system, "cw", M), S @ R @ S
            within(np.abs(a - b).max(), FILM_NOISE * np.abs(b).max(), f"mirror {name}")
            assert np.abs(S @ P @ S - b).max() > 1e-3 * np.abs(b).max()


def test_model_file_round_trip_and_errors(system, tmp_path):
    rpm = jr.units.rpm_to_rad_s  # engineering values: the file gives them back exactly
    model = jr.Model("tilting", system, (), speed_range=(rpm(5000.0), rpm(9000.0)))
    path = tmp_path / "tp.toml"
    jr.save(model, path)
    text = path.read_text(encoding="utf-8")
    assert text.count('type = "tilting"') == 2 and "pad_arc_deg = 80.0" in text
    assert "offset = 0.6" in text and "max_eccentricity" not in text and "arcs_deg" not in text
    assert io.differences(model, jr.load(path)) == []
    for bad, key, words in (
        (text.replace("n_pads = 4", "n_pads = 4\narcs_deg = [0.0, 90.0]", 1), "arcs_deg", "plain"),
        (text.replace("preload = 0.3", "preload = 1.3", 1), "preload", r"\[0, 1\)"),
        (text.replace("n_pads = 4\n", "", 1), None, "needs the key 'n_pads'"),
    ):
        with pytest.raises(io.ModelFileError, match=words) as e:
            io.loads(bad, path="tp.toml")
        assert (e.value.table, e.value.index, e.value.key) == ("fluid_film_bearing", 0, key)
