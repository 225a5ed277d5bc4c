"""Gear excitations in the model file (jaxrotor.io.toml.gear_excitation, ``Model.gear_excitations``)
and the tooth count a transmission error takes from its mesh (``model.excitations.
with_mesh_teeth``); the report of them is tested with the CLI (tests/test_cli.py).

The small geared train of the CLI tests with the tooth counts 72/20 on its mesh
(``helpers.small_toothed_system``) and ``helpers.small_gear_excitations``: two runouts, a
transmission error without its own tooth count, a mesh-stiffness variation and a torque. No
computation: round trips are exact (``differences``, floats bit for bit).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import SMALL_TEETH, small_gear_excitations, small_geared_system, small_toothed_system

import jaxrotor as jr
from jaxrotor import cli, units
from jaxrotor.analysis import gear_excitation as gx
from jaxrotor.io import toml as model_toml
from jaxrotor.model.case import Model
from jaxrotor.model.excitations import (
    GearExcitations,
    MeshStiffnessVariation,
    TransmissionError,
    with_mesh_teeth,
)

Z1, Z2 = SMALL_TEETH
TORQUE = 1000.0  # N m on the driving gear


def gear_model(system: jr.System | None = None, teeth: int | None = None) -> Model:
    return Model(
        "small-gears",
        system or small_toothed_system(),
        [
            jr.Unbalance("driver", 5, units.gmm_to_kgm(500.0)),
            jr.Unbalance("pinion", 5, units.gmm_to_kgm(20.0), angle=0.5),
        ],
        probes=[("driver bearing", "driver", 4), ("pinion end", "pinion", 5)],
        speed_range=(units.rpm_to_rad_s(500.0), units.rpm_to_rad_s(3000.0)),
        rated_speed=units.rpm_to_rad_s(2500.0),
        gear_excitations=small_gear_excitations(teeth, TORQUE),
    )


# ------------------------------------------------------------------ the tooth count
def test_transmission_error_takes_the_mesh_tooth_count():
    system = small_toothed_system()
    te = TransmissionError(0, amplitudes=[1e-6])
    assert te.teeth is None
    assert with_mesh_teeth(system, te).teeth == Z1
    _, (got,) = gx.check_excitations(system, (), [te])
    assert got.teeth == Z1
    assert gx.check_excitations(system, (), [TransmissionError(0, Z1, [1e-6])])[1][0].teeth == Z1
    with pytest.raises(ValueError, match=r"'teeth' = 71 but its GearMesh has driving_teeth = 72"):
        gx.check_excitations(system, (), [TransmissionError(0, 71, [1e-6])])
    # a mesh without tooth counts: an explicit count is used as before, none is an error
    plain = small_geared_system()
    assert gx.check_excitations(plain, (), [TransmissionError(0, 71, [1e-6])])[1][0].teeth == 71
    with pytest.raises(ValueError, match="no tooth count: give 'teeth'"):
        gx.check_excitations(plain, (), [te])
    var = MeshStiffnessVariation(0, None, [1e7])
    assert with_mesh_teeth(system, var).teeth == Z1
    with pytest.raises(ValueError, match="no tooth count"):
        gear_model(system=plain)
    assert gear_model().gear_excitations.transmission_errors[0].teeth == Z1


# ------------------------------------------------------------------ the model file
def test_model_file_round_trip(tmp_path):
    m = gear_model()
    text = model_toml.dumps(m)
    for header in ("[gear_excitation]", "[[gear_runout]]", "[[transmission_error]]"):
        assert text.count(header) == (2 if header == "[[gear_runout]]" else 1)
    assert "[[mesh_stiffness_variation]]" in text
    assert "\nteeth =" not in text  # the mesh's own count is left to the reader's default
    back = model_toml.loads(text)
    assert model_toml.differences(back, m) == []
    assert back.gear_excitations.transmission_errors[0].teeth == Z1
    path = tmp_path / "gears.toml"
    model_toml.save(m, path)
    assert model_toml.differences(model_toml.load(path), m) == []
    got_model, got = model_toml.load_gear_excitations(path)
    assert got == got_model.gear_excitations and got.torque == TORQUE
    # a count given in the file, equal to the mesh's, reads the same
    same = text.replace(
        "[[transmission_error]]\nmesh = 0", "[[transmission_error]]\nmesh = 0\nteeth = 72"
    )
    assert model_toml.differences(model_toml.loads(same), m) == []
    # a model without gear tables reads as None; dumps writes none
    bare = dataclasses.replace(m, gear_excitations=None)
    assert "[gear_" not in model_toml.dumps(bare)
    assert model_toml.loads(model_toml.dumps(bare)).gear_excitations is None
    assert model_toml.loads_gear_excitations(model_toml.dumps(bare))[1] == GearExcitations()


TEXT = model_toml.dumps(gear_model())


def _edit(old: str, new: str) -> str:
    assert old in TEXT, old
    return TEXT.replace(old, new, 1)


def _line_of(text: str, fragment: str) -> int:
    return text[: text.index(fragment)].count("\n") + 1


@pytest.mark.parametrize(
    "old, new, table, key, match",
    [
        (
            "[[transmission_error]]\nmesh = 0",
            "[[transmission_error]]\nmesh = 0\nteeth = 71",
            "1st [[transmission_error]]",
            "teeth",
            "'teeth' = 71 but its GearMesh has driving_teeth = 72.*Give the same count",
        ),
        (
            "[[gear_runout]]\nmesh = 0",
            "[[gear_runout]]\nmesh = 2",
            "1st [[gear_runout]]",
            "mesh",
            r"2 is not a \[\[gear\]\] index 0..0",
        ),
        (
            'gear = "driven"',
            'gear = "pinion"',
            "2nd [[gear_runout]]",
            "gear",
            "must be 'driving' or 'driven'",
        ),
        (
            "eccentricity_um = 20.0",
            "eccentricity_um = -20.0",
            "1st [[gear_runout]]",
            "eccentricity_um",
            "must be >= 0 um",
        ),
        (
            "phases_deg = [0.0, 45.0]",
            "phases_deg = [0.0]",
            "1st [[transmission_error]]",
            "phases_deg",
            r"has 1 entries; give one phase per amplitude \(2\)",
        ),
        (
            "amplitudes_um = [1.0, 0.3]",
            "amplitudes_um = [1.0, -0.3]",
            "1st [[transmission_error]]",
            "amplitudes_um",
            "must be >= 0 um; entry 1",
        ),
        (
            "amplitudes = [8.0e7]",
            "amplitude = [8.0e7]",
            "1st [[mesh_stiffness_variation]]",
            "amplitude",
            "unknown key 'amplitude'.*did you mean 'amplitudes'",
        ),
        ("torque = 1000.0", "torque = 0.0", "[gear_excitation]", "torque", "must be > 0 N m"),
    ],
)
def test_model_file_errors_name_line_table_key(old, new, table, key, match):
    bad = _edit(old, new)
    with pytest.raises(model_toml.ModelFileError, match=match) as err:
        model_toml.loads(bad, path="g.toml")
    e = err.value
    assert e.key == key
    assert str(e).startswith(f"g.toml:{e.line}: {table}, key '{key}': ")
    assert e.line == _line_of(bad, new.splitlines()[-1])


def test_model_file_errors_without_a_key_line():
    # no tooth count on the mesh nor in the table: the table's header line, naming both fixes
    plain = model_toml.dumps(
        dataclasses.replace(gear_model(), system=small_geared_system(), gear_excitations=None)
    )
    bad = plain + "\n[[transmission_error]]\nmesh = 0\namplitudes_um = [1.0]\n"
    with pytest.raises(model_toml.ModelFileError, match="no tooth count: give 'teeth'") as err:
        model_toml.loads(bad, path="g.toml")
    assert err.value.table == "transmission_error"
    assert err.value.line == _line_of(bad, "[[transmission_error]]")
    # two variations of one mesh
    twice = TEXT + "\n[[mesh_stiffness_variation]]\nmesh = 0\namplitudes = [1.0]\n"
    with pytest.raises(model_toml.ModelFileError, match="mesh 0 already has") as err:
        model_toml.loads(twice, path="g.toml")
    assert err.value.index == 1 and err.value.key == "mesh"


def test_shipped_turbo_chiller_gears_file_is_build_exactly(capsys):
    from jaxrotor.examples import load_example, turbo_chiller_gears

    model = model_toml.load(turbo_chiller_gears.TOML_PATH)
    built = turbo_chiller_gears.build()
    assert model_toml.differences(model, built) == []
    # and it is up to date (regenerate: python -m jaxrotor.examples.turbo_chiller_gears)
    assert turbo_chiller_gears.TOML_PATH.read_text(encoding="utf-8") == model_toml.dumps(built)
    ex = model.gear_excitations
    assert ex.transmission_errors[0].teeth == 142 and len(ex.runouts) == 2
    assert any(a.startswith("Static transmission error (assumed)") for a in model.assumptions)
    assert model_toml.differences(load_example("turbo-chiller-gears"), built) == []
    assert cli.main(["examples"]) == 0
    assert "turbo-chiller-gears" in capsys.readouterr().out.split()


def test_a_variation_alone_is_listed_not_analysed():
    """A model whose only gear excitation is a mesh-stiffness variation: the report's gear part
    lists it (no sweep, nothing compiled; its stability check is a large eigen-solve)."""
    from jaxrotor.report import gear_results

    ex = GearExcitations(variations=(MeshStiffnessVariation(0, None, [8e7, 2e7]),))
    m = dataclasses.replace(gear_model(), gear_excitations=ex)
    assert m.gear_excitations.variations[0].teeth == Z1
    g = gear_results.analyse_gears(m, np.linspace(*m.speed_range, 4), m.rated_speed)
    assert g.meshes == () and g.variations == {0: {"amplitudes_N_per_m": [8e7, 2e7], "teeth": Z1}}
    assert gear_results.mesh_campbell_modes(m) == 0  # no transmission error: no mesh lines
    (line,) = gear_results.gear_headline(g)
    assert line.startswith("mesh 0 stiffness variation (2 harmonic(s)): not analysed here")
    assert gear_results.gear_summary(g)["mesh_stiffness_variations"]["0"]["teeth"] == Z1
    assert any("k_n = 8e+07, 2e+07 N/m" in ln for ln in gear_results.gear_markdown(g))
    # nothing at all: no gear part
    bare = dataclasses.replace(m, gear_excitations=None)
    assert gear_results.analyse_gears(bare, np.zeros(2), 1.0) is None
    assert gear_results.mesh_campbell_modes(gear_model()) == gear_model().system.n_dof // 2
