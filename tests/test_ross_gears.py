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
rounding of the two backward-stable eigen-solves; the responses by ``cond(D) (dD / D + n EPS)``
(plus jaxrotor's own error estimate where its solve is compared with ROSS's).

A driven-shaft unbalance is compared with ROSS's frequency-domain solve at the driven shaft's
frequency (``transfer_matrix``), not with ROSS's ``run_unbalance_response``, which excites a
driven rotor's node at the driving frequency (docs/ross.md; shown by the last test).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import EPS, SCE_FACTOR, eigenvalue_error_bound, within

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


@pytest.fixture(scope="module")
def responses(from_files):
    """One sweep for both unbalance tests: the generator's unbalance excites harmonic 0 only,
    the turbine's harmonic 1 only (each shaft's unbalances, its own harmonic)."""
    u, v = REF["unbalance"], REF["driven_unbalance"]
    return jr.unbalance_response(
        from_files.system,
        [
            jr.Unbalance("generator", u["node"], u["magnitude"], u["phase"]),
            jr.Unbalance("turbine", v["node"], v["magnitude"], v["phase"]),
        ],
        np.array(REF["response_speeds"]),
    )


def test_driving_shaft_unbalance_response_matches_ross(from_files, responses):
    system = from_files.system
    speeds = np.array(REF["response_speeds"])
    z = np.asarray(responses.amplitudes)[:, 0]  # (speeds, n_dof)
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


def _ross_driven_force(system: jr.System, w_t: float) -> np.ndarray:
    """The turbine unbalance's force as ROSS's stored references apply it (see below)."""
    u = REF["driven_unbalance"]
    f = np.zeros(system.n_dof, dtype=complex)
    iu, iv = system.dof("turbine", u["node"], "u"), system.dof("turbine", u["node"], "v")
    f[iu], f[iv] = u["magnitude"] * w_t**2 * np.exp(1j * u["phase"]) * np.array([1.0, -1j])
    return f


def test_driven_shaft_unbalance_response_matches_ross(from_files, responses):
    """A turbine (driven, counter-rotating) unbalance: its force turns with the turbine at
    ``w_t = 14.26 w`` about -Z, ``Re(m w_t^2 e^{-i phi} [1, i] e^{i w_t t})``; ROSS's own
    frequency-domain solve of it, ``transfer_matrix(speed=w, frequency=w_t) @ f``
    (tests/data/make_ross_two_shaft.py), is jaxrotor's turbine harmonic after the twist sign.
    jaxrotor's amplitude convention (``Response.amplitudes``: ``Re(Z e^{i w_t t})``) is ROSS's,
    so no conjugation."""
    system = from_files.system
    speeds = np.array(REF["response_speeds"])
    resp = responses
    z = np.asarray(resp.amplitudes)  # (speeds, harmonics: generator, turbine, n_dof)
    zr = np.array([[complex(*x) for x in row] for row in REF["driven_response"]])
    zr = zr * _twist_sign(system)
    ratio = abs(float(np.asarray(system.speed_ratios())[1]))
    for i, w in enumerate(speeds):
        w_t = ratio * w
        mats = jr.assemble(system, w)
        d = np.asarray(mats.K) - w_t**2 * np.asarray(mats.M)
        d = d + 1j * w_t * np.asarray(mats.C + mats.G)  # G at the train's speed w
        # Error model: ROSS's LU solve of its D (equal to ours to MATRIX_EPS) errs by
        # cond(D) (MATRIX_EPS + n EPS) of the largest amplitude; jaxrotor's solve by its own
        # error estimate (SCE_FACTOR times it bounds the lateral error, tests/helpers.py)
        e_ours = SCE_FACTOR * float(np.asarray(resp.error_estimate)[i, 1])
        scale = np.abs(zr[i]).max()
        bound = (np.linalg.cond(d) * (MATRIX_EPS + d.shape[0] * EPS) + e_ours) * scale
        within(np.abs(z[i, 1] - zr[i]).max(), bound, f"turbine unbalance at {w}")


def test_rosss_run_unbalance_response_of_a_driven_shaft(from_files):
    """What ROSS 2.3.0's ``run_unbalance_response`` returns for the same turbine node: the force
    ``m w_t^2 e^{i phi} [1, -i]`` (a forward whirl about +Z) applied at the *driving* frequency
    ``w``, the solve of ``D(w)``; that is not the turbine's unbalance (docs/ross.md), whose
    response (previous test) differs from it at every speed by more than its own size."""
    system = from_files.system
    speeds = np.array(REF["response_speeds"])
    api = np.array([[complex(*x) for x in row] for row in REF["driven_run_unbalance_response"]])
    api = api * _twist_sign(system)
    phys = np.array([[complex(*x) for x in row] for row in REF["driven_response"]])
    phys = phys * _twist_sign(system)
    ratio = abs(float(np.asarray(system.speed_ratios())[1]))
    for i, w in enumerate(speeds):
        mats = jr.assemble(system, w)
        d = np.asarray(mats.K) - w**2 * np.asarray(mats.M) + 1j * w * np.asarray(mats.C + mats.G)
        x = np.linalg.solve(d, _ross_driven_force(system, ratio * w))
        # Error model: as above, both solves of D(w) (numpy's and ROSS's LU)
        bound = np.linalg.cond(d) * (MATRIX_EPS + 2 * d.shape[0] * EPS) * np.abs(api[i]).max()
        within(np.abs(x - api[i]).max(), bound, f"ROSS's driven unbalance at {w}")
        assert np.abs(phys[i] - api[i]).max() > np.abs(phys[i]).max() / 2


def test_campbell_whirl_in_rosss_frame(from_files):
    """``Campbell.whirl_global`` is ROSS's whirl where ROSS decides it (Forward / Backward) and
    the global-frame whirl of ``modal`` at every speed; ``Campbell.whirl`` (the default, each
    shaft against its own spin) is ``Modes.whirl``. ``plot.campbell_diagram(whirl_frame=
    "global")`` marks the modes by ``whirl_global``."""
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    from jaxrotor import plot

    speeds = [0.0, 400.0]
    n = len(REF["modal"]["400.0"]["whirl"])
    camp = jr.campbell(from_files.system, speeds, n_modes=n)
    sign = {"Forward": 1, "Backward": -1}
    for i, w in enumerate(speeds):
        modes = jr.modal(from_files.system, w, n_modes=n)
        np.testing.assert_array_equal(camp.whirl_global[i], modes.whirl_global)
        np.testing.assert_array_equal(camp.whirl[i], modes.whirl)
        labels = REF["modal"][repr(w)]["whirl"]
        for j, label in enumerate(labels):
            if label in sign:  # one Backward mode at 400 rad/s; ROSS calls the rest Mixed
                assert camp.whirl_global[i, j] == sign[label], (w, j)
    lateral = camp.torsional_share <= 0.5
    backward = [np.sum(lateral & (w < 0)) for w in (camp.whirl, camp.whirl_global)]
    assert backward[0] != backward[1]  # the frames differ on this train's lateral modes

    def marked(fig, marker):
        return sum(
            len(line.get_xdata()) for line in fig.axes[0].lines if line.get_marker() == marker
        )

    names = [s.name for s in from_files.system.shafts]
    for frame, whirl in (("shaft", camp.whirl), ("global", camp.whirl_global)):
        fig = plot.campbell_diagram(camp, names, whirl_frame=frame)
        assert marked(fig, "v") == np.sum(lateral & (whirl < 0)), frame
        matplotlib.pyplot.close(fig)
    with pytest.raises(ValueError, match="whirl_frame"):
        plot.campbell_diagram(camp, names, whirl_frame="ross")
