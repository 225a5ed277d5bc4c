"""The ``coupling`` element kind (``jaxrotor.elements.coupling``) and its ROSS import, without
ROSS: ``load_ross_toml`` of a ROSS 2.3.0 rotor with a ``CouplingElement``
(``tests/data/ross_coupling.toml``) against ROSS's matrices and eigenvalues for it
(``tests/data/ross_coupling.json``; both written by ``tests/data/make_ross_coupling.py``).

Error models (each beside its check): ROSS's coupling matrices are the parameters themselves
(no arithmetic), so the assembled matrices differ only by the shaft elements' rounding, to
``MATRIX_EPS`` of the largest entry as in tests/test_ross.py; the eigenvalues then by the
first-order bound of ``helpers.eigenvalue_error_bound`` (Tisseur 2000), as in
tests/test_ross_gears.py.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_matches_central_difference, eigenvalue_error_bound, within

import jaxrotor as jr
from jaxrotor import io
from jaxrotor.assembly import dynamic_stiffness_unjitted
from jaxrotor.elements.coupling import RATIO_RTOL, coupling_element
from jaxrotor.io.ross import load_ross_toml, ross_shaft_order
from jaxrotor.model.system import SpeedPlanError

MATRIX_EPS = 64 * EPS  # as tests/test_ross.py
DATA = Path(__file__).parent / "data"
REF = json.loads((DATA / "ross_coupling.json").read_text())
FILE = DATA / "ross_coupling.toml"
VALUES = dict(
    kt_x=2e7, kt_y=1.5e7, kr_x=4e4, kr_y=3e4, kr_z=2.5e5, ct_x=150.0, ct_y=120.0, cr_x=2.0,
    cr_y=1.5, cr_z=8.0, mass_a=4.0, Ip_a=0.012, It_a=0.007, mass_b=2.5, Ip_b=0.008, It_b=0.004,
)  # fmt: skip


def _pair(coupling=None, ratio_b=None) -> jr.System:
    motor = jr.Shaft("motor", lengths=[0.3] * 2, outer_diameters=[0.08] * 2)
    pump = jr.Shaft("pump", lengths=[0.2] * 2, outer_diameters=[0.06] * 2, speed_ratio=ratio_b)
    return jr.System(
        shafts=[motor, pump],
        bearings=[jr.Bearing(s, n, kxx=1e8, kyy=1e8) for s in ("motor", "pump") for n in (0, 2)],
        elements=[coupling or jr.Coupling("motor", 2, "pump", 0, **VALUES)],
    )


# ============================================================================= the element
def test_kernel_is_relative_stiffness_plus_two_rigid_hubs():
    p = {k: np.float64(v) for k, v in VALUES.items()}
    out = {k: np.asarray(v) for k, v in coupling_element(p, np.array([1.0, 1.0])).items()}
    k = np.diag([VALUES[f] for f in ("kt_x", "kt_y", "kr_x", "kr_y", "kr_z")])
    c = np.diag([VALUES[f] for f in ("ct_x", "ct_y", "cr_x", "cr_y", "cr_z")])
    np.testing.assert_array_equal(out["K"], np.block([[k, -k], [-k, k]]))
    np.testing.assert_array_equal(out["C"], np.block([[c, -c], [-c, c]]))
    m = np.diag([4.0, 4.0, 0.007, 0.007, 0.012, 2.5, 2.5, 0.004, 0.004, 0.008])
    np.testing.assert_array_equal(out["M"], m)
    g = np.zeros((10, 10))
    g[2, 3], g[3, 2], g[7, 8], g[8, 7] = 0.012, -0.012, 0.008, -0.008
    np.testing.assert_array_equal(out["G"], g)


def test_coupled_shaft_turns_with_its_driver():
    system = _pair()
    assert system.topology.plan == (("driver", 0), ("same", 1, 0))
    np.testing.assert_array_equal(np.asarray(system.speed_ratios()), [1.0, 1.0])
    # the uncoupled model gives the pump its ratio explicitly and keeps the coupling
    free = jr.uncoupled(system)
    assert free.topology.plan == (("driver", 0), ("explicit", 1)) and len(free.elements) == 1
    mats = jr.assemble(system, 100.0)
    i, j = system.dof("motor", 2, "theta_z"), system.dof("pump", 0, "theta_z")
    assert float(mats.K[i, j]) == -VALUES["kr_z"]


def test_coupling_errors():
    with pytest.raises(ValueError, match="joins two different shafts"):
        jr.Coupling("motor", 1, "motor", 2, kt_x=1.0)
    with pytest.raises(jr.FieldError, match="'kr_z' must be >= 0 N m/rad"):
        jr.Coupling("motor", 2, "pump", 0, kr_z=-1.0)
    with pytest.raises(SpeedPlanError, match="opposite directions"):
        _pair(ratio_b=-1.0)
    # an explicit ratio that differs beyond RATIO_RTOL is refused at the analysis
    system = _pair(ratio_b=1.0 + 10 * RATIO_RTOL)
    with pytest.raises(ValueError, match="coupled shafts turn as one"):
        jr.assemble(system, 100.0)
    jr.assemble(_pair(ratio_b=1.0 + RATIO_RTOL / 2), 0.0)  # within: accepted


def test_model_file_round_trip():
    model = jr.Model("m", _pair(), ())
    text = io.dumps(model)
    assert "[[coupling]]" in text and "kr_z = 250000.0" in text
    assert io.differences(model, io.loads(text)) == []
    with pytest.raises(io.ModelFileError, match="ct_y"):
        io.loads(text.replace("ct_y = 120.0", "ct_y = -120.0"))


# ============================================================================= ROSS's numbers
@pytest.fixture(scope="module")
def imported():
    return load_ross_toml(FILE)


def test_import_splits_the_rotor_at_the_coupling(imported):
    system = imported.system
    assert [s.name for s in system.shafts] == ["rotor", "rotor_1"]
    assert [s.n_elements for s in system.shafts] == [3, 3]
    (c,) = system.elements
    assert (c.shaft_a, c.node_a, c.shaft_b, c.node_b) == ("rotor", 3, "rotor_1", 0)
    assert float(c.It_b) == 0.008 / 2  # ROSS: Id_r = 0 means Ip_r / 2
    # ROSS nodes 4..7 are the pump's 0..3
    assert [(b.shaft, b.node) for b in system.bearings][2:] == [("rotor_1", 0), ("rotor_1", 3)]
    assert any("kt_z" in a for a in imported.assumptions)


def test_matrices_equal_ross(imported):
    ours = jr.assemble(imported.system, REF["speed"])
    for name, ref in REF["matrices"].items():
        ref = np.array(ref)
        err = np.abs(np.asarray(getattr(ours, name)) - ref).max()
        # ROSS's DOF order without z is jaxrotor's (the split shafts follow each other);
        # each entry sums <= 3 element contributions of ~10 roundings each, in both codes
        within(err, MATRIX_EPS * max(np.abs(ref).max(), 1e-300), f"coupled {name}")


@pytest.mark.parametrize("speed", ["0.0", "600.0"])
def test_eigenvalues_match_ross(imported, speed):
    ref = np.array([complex(*e) for e in REF["modal"][speed]])
    modes = jr.modal(imported.system, float(speed), n_modes=ref.size)
    rel = np.abs(modes.eigenvalues - ref) / np.abs(ref)
    bound = eigenvalue_error_bound(imported.system, float(speed), ref, MATRIX_EPS)
    within(rel, bound, f"coupled eig {speed}")


def test_coupling_at_the_rotor_end_is_refused(tmp_path):
    text = FILE.read_text()
    # renumber: the coupling into slot 0 and the motor's first element into slot 3
    text = text.replace('n = 3\ntag = "Coupling 3"', 'n = 99\ntag = "Coupling 3"')
    text = text.replace("n = 0\naxial_force", "n = 3\naxial_force", 1)
    text = text.replace("n = 99\ntag", "n = 0\ntag")
    path = tmp_path / "end.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match="no shaft element before it"):
        load_ross_toml(path)


def test_coupling_parameters_are_differentiable():
    """The coupling's stiffnesses, dampings and hub masses are leaves that reach the dynamic
    stiffness: ``d/dp Re(v^H D v)`` by ``jax.grad`` against central differences
    (``helpers.assert_matches_central_difference``; D is linear in each of them, so only the
    differences' rounding counts: f is a sum of ~n^2 products, noise 64 EPS of |f|, on the
    scale of the parameter itself)."""
    system = _pair()
    (c0,) = system.elements
    names = ("kt_x", "kr_z", "ct_y", "mass_b", "Ip_a")
    v = np.cos(np.arange(system.n_dof) * 0.7) + 1j * np.sin(np.arange(system.n_dof) * 0.3)

    @jax.jit
    def f(p):
        c = dataclasses.replace(c0, **dict(zip(names, p, strict=True)))
        d = dynamic_stiffness_unjitted(system.with_items({"coupling": (c,)}), 200.0, 300.0)
        return jnp.real(jnp.conj(v) @ d @ v)

    p0 = np.array([float(getattr(c0, n)) for n in names])
    grad = np.asarray(jax.grad(f)(jnp.asarray(p0)))
    for i, name in enumerate(names):
        e = np.zeros(len(names))
        e[i] = 1.0
        assert_matches_central_difference(
            grad[i : i + 1], lambda x: np.asarray(f(jnp.asarray(x))), p0, e[None],
            scale=p0[i], noise=64 * EPS, label=name,
        )  # fmt: skip


def test_export_order_and_what_ross_cannot_couple():
    """``to_ross`` puts shafts coupled end to start in one ROSS rotor (``ross_shaft_order``);
    a coupling elsewhere has no ROSS equivalent (ROSS's joins consecutive nodes of a rotor)."""
    assert ross_shaft_order(_pair()) == ["motor", "pump"]
    mid = _pair(jr.Coupling("motor", 1, "pump", 0, kt_x=1e7))
    with pytest.raises(ValueError, match="last node of one shaft to the first node of another"):
        ross_shaft_order(mid)
