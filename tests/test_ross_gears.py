"""Geared ROSS models without ROSS: ``load_ross_toml`` of ROSS 2.3.0's own two-shaft example
(``ross.multi_rotor.two_shaft_rotor_example``, Rao et al. 1998) from its rotors' files
(``tests/data/ross_two_shaft_*.toml``) and the ``RossMesh`` it was built with, against ROSS's
numbers for it (``tests/data/ross_two_shaft.json``; both written by
``tests/data/make_ross_two_shaft.py``); and ``GearMesh`` tooth counts. The checks that need ROSS
itself (``from_ross`` of the ``MultiRotor`` object: its matrices, the files against the object,
``to_ross`` round trips) are in tests/test_ross.py, which imports ROSS once for all of them.

Error models (each beside its check): the assembled matrices of the two codes agree entry by
entry to ``MATRIX_EPS`` of the largest entry (tests/test_ross.py: closed-form element formulas,
<= 3 contributions of ~10 roundings each); the mesh terms are products of the same factors
(``k r_b1 r_b2``, ``k cos(psi) r_b``) with ``cos(psi)`` from different formulas (1 ulp). The
eigenvalues then differ by the first-order perturbation ``kappa_i ||dA||`` of the state matrix
(``kappa_i``: the eigenvalue's condition number, from its left and right eigenvectors) plus the
rounding of the two backward-stable eigen-solves; the responses by ``cond(D) (dD / D + n EPS)``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import EPS, eigenvalue_error_bound, within

import jaxrotor as jr
from jaxrotor.elements.gear import TOOTH_RATIO_RTOL
from jaxrotor.io.ross import RossMesh, load_ross_toml

MATRIX_EPS = 64 * EPS  # as tests/test_ross.py
NAMES = ["generator", "turbine"]


# ============================================================================= without ROSS
def _pair(**kw) -> jr.System:
    steel = jr.Material(rho=7800.0, E=2.07e11, G=7.95e10)
    a = jr.Shaft("a", lengths=[0.2, 0.2], outer_diameters=[0.1, 0.1], material=steel)
    b = jr.Shaft("b", lengths=[0.1, 0.1], outer_diameters=[0.04, 0.04], material=steel)
    mesh = dict(
        driving_shaft="a",
        driving_node=1,
        driven_shaft="b",
        driven_node=1,
        driving_base_radius=0.5086,
        driven_base_radius=0.03567,
        stiffness=1e8,
    )
    mesh.update(kw)
    return jr.System(
        shafts=[a, b],
        bearings=[jr.Bearing(s, n, kxx=1e8, kyy=1e8) for s in "ab" for n in (0, 2)],
        gears=[jr.GearMesh(**mesh)],
    )


def test_tooth_counts_set_the_speed_ratio():
    # ROSS's example: base radii 0.5086 / 0.03567 = 14.25848, teeth 328 / 23 = 14.26087
    radii = np.asarray(_pair().speed_ratios())
    teeth = np.asarray(_pair(driving_teeth=328, driven_teeth=23).speed_ratios())
    assert radii[1] == -0.5086 / 0.03567
    assert teeth[1] == -328 / 23  # exactly the tooth ratio
    assert abs(teeth[1] / radii[1] - 1) == pytest.approx(1.676e-4, rel=1e-3)
    with pytest.raises(ValueError, match="both 'driving_teeth' and 'driven_teeth'"):
        _pair(driving_teeth=328)
    with pytest.raises(ValueError, match="positive integer"):
        _pair(driving_teeth=328.0, driven_teeth=23)
    # 329 / 23 is 3e-3 from the radii: beyond TOOTH_RATIO_RTOL
    assert abs((329 / 23) / (0.5086 / 0.03567) - 1) > TOOTH_RATIO_RTOL
    with pytest.raises(ValueError, match=r"z1/z2 = 329/23.*TOOTH_RATIO_RTOL"):
        _pair(driving_teeth=329, driven_teeth=23)


def test_tooth_counts_in_the_model_file():
    from jaxrotor import io

    model = jr.Model("m", _pair(driving_teeth=328, driven_teeth=23), ())
    text = io.dumps(model)
    assert "driving_teeth = 328" in text and "driven_teeth = 23" in text
    again = io.loads(text)
    assert io.differences(model, again) == []
    assert again.system.gears[0].driven_teeth == 23
    with pytest.raises(io.ModelFileError, match="driving_teeth"):
        io.loads(text.replace("driving_teeth = 328", "driving_teeth = 3280"))
    assert "teeth" not in io.dumps(jr.Model("m", _pair(), ()))


# ------------------------------------------------ ROSS's numbers (tests/data, no ROSS needed)
DATA = Path(__file__).parent / "data"
REF = json.loads((DATA / "ross_two_shaft.json").read_text())
FILES = [DATA / f"ross_two_shaft_{side}.toml" for side in ("driving", "driven")]


@pytest.fixture(scope="module")
def from_files():
    mesh = REF["mesh"]
    return load_ross_toml(
        FILES,
        meshes=[
            RossMesh(
                0,
                1,
                tuple(mesh["coupled_nodes"]),
                mesh["gear_mesh_stiffness"],
                mesh["orientation_angle"],
            )
        ],
        shaft_names=NAMES,
    )


def _twist_sign(system: jr.System) -> np.ndarray:
    """ROSS's DOFs from jaxrotor's: theta_z times the shaft's spin (docs/ross.md)."""
    spin = np.asarray(system.topology.spin, dtype=float)[system.topology.dof_shafts()]
    return np.where(system.dof_mask("torsional"), spin, 1.0)


def test_files_give_rosss_speed_ratio(from_files):
    assert np.asarray(from_files.system.speed_ratios())[1] == -REF["mesh"]["gear_ratio"]


@pytest.mark.parametrize("speed", ["0.0", "400.0"])
def test_eigenvalues_match_ross(from_files, speed):
    ref = np.array([complex(*e) for e in REF["modal"][speed]["eigenvalues"]])
    modes = jr.modal(from_files.system, float(speed), n_modes=ref.size)
    rel = np.abs(modes.eigenvalues - ref) / np.abs(ref)
    bound = eigenvalue_error_bound(from_files.system, float(speed), ref, MATRIX_EPS)
    within(rel, bound, f"eig {speed}")
    assert np.max(rel) < 1e-9


def test_whirl_in_rosss_frame(from_files):
    """``Modes.whirl_global`` is ROSS's whirl wherever ROSS calls a mode Forward or Backward
    (ROSS: every node's orbit turns that way about +Z); ``Modes.whirl`` judges the turbine
    against its own (counter-) rotation, so it differs on turbine-dominated modes."""
    ref = REF["modal"]["400.0"]
    modes = jr.modal(from_files.system, 400.0, n_modes=len(ref["whirl"]))
    sign = {"Forward": 1, "Backward": -1}
    checked = [
        (i, sign[w]) for i, w in enumerate(ref["whirl"]) if w in sign and modes.whirl_global[i]
    ]
    assert checked  # ROSS calls most modes of this train Mixed; one Backward at 400 rad/s
    for i, s in checked:
        assert modes.whirl_global[i] == s, (i, ref["whirl"][i], modes.forward_share_global[i])
    assert np.any(modes.whirl != modes.whirl_global)


def test_driving_shaft_unbalance_response_matches_ross(from_files):
    system = from_files.system
    speeds = np.array(REF["response_speeds"])
    u = REF["unbalance"]
    resp = jr.unbalance_response(
        system, [jr.Unbalance("generator", u["node"], u["magnitude"], u["phase"])], speeds
    )
    z = np.asarray(resp.amplitudes)[:, 0]  # (speeds, n_dof)
    zr = np.array([[complex(*x) for x in row] for row in REF["response"]]) * _twist_sign(system)
    for i, w in enumerate(speeds):
        mats = jr.assemble(system, w)
        d = np.asarray(mats.K) - w**2 * np.asarray(mats.M) + 1j * w * np.asarray(mats.C + mats.G)
        # Error model: cond(D) (MATRIX_EPS + n EPS) of the largest amplitude (the matrices'
        # difference and the two solves' backward errors)
        bound = np.linalg.cond(d) * (MATRIX_EPS + d.shape[0] * EPS) * np.abs(zr[i]).max()
        err = np.abs(z[i] - zr[i]).max()
        within(err, bound, f"two-shaft response at {w}")
        assert err <= 1e-9 * np.abs(zr[i]).max()
