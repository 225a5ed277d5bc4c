"""Write ROSS 2.3.0's two-shaft example (``ross.multi_rotor.two_shaft_rotor_example``) as the
fixtures of tests/test_ross_gears.py: each rotor's own ``Rotor.save`` file
(``ross_two_shaft_driving.toml``, ``ross_two_shaft_driven.toml``) and ROSS's numbers for the
train (``ross_two_shaft.json``): the mesh data ``ross.MultiRotor`` was given, the dense
eigenvalues (``Rotor._eigen(speed, sparse=False)``, the non-axial ones with Im > 0), ROSS's
whirl labels of those modes (``run_modal(...).shapes[i].whirl``) with each node's orbit
(``kappa``, ``major_axis``), the unbalance response of a driving-shaft unbalance
(``run_unbalance_response``) and of a driven-shaft (turbine, pinion) unbalance.

The driven-shaft unbalance. Its force turns with the turbine, at ``w_t = gear_ratio w`` about
-Z: ``f = m w_t^2 [cos(phi - w_t t), sin(phi - w_t t)] = Re(m w_t^2 e^{-i phi} [1, i]
e^{i w_t t})`` (``phi``: its angle at t = 0 from +X towards +Y, as ROSS's ``phase``). Its
response is ROSS's own frequency-domain solve at that frequency with the train at speed ``w``,
``Rotor.transfer_matrix(speed=w, frequency=w_t) @ f`` (``driven_response``). ROSS's
``run_unbalance_response`` of the same node is stored too (``driven_run_unbalance_response``):
ROSS 2.3.0 gives that force the magnitude ``m w_t^2`` but applies it at the driving frequency
``w`` and turning about +Z (``MultiRotor._unbalance_force`` scales only the magnitude;
``run_forced_response`` solves every force at ``w``), which is not the turbine's unbalance.

Run from the repository root with ROSS installed::

    python tests/data/make_ross_two_shaft.py
"""

from __future__ import annotations

import copy
import json
import pathlib

import numpy as np
import ross as rs
from ross.multi_rotor import two_shaft_rotor_example

HERE = pathlib.Path(__file__).parent
SPEEDS_MODAL = [0.0, 400.0]
N_MODES = 12
UNBALANCE = dict(node=2, magnitude=1e-3, phase=0.3)
SPEEDS_RESPONSE = [50.0, 200.0, 600.0]
DRIVEN_UNBALANCE = dict(node=3, magnitude=1e-4, phase=0.3)  # node on the turbine's numbering


def _modes(rotor, speed):
    lam, vec = rotor._eigen(speed, sparse=False)
    x = vec[: rotor.ndof]
    axial = (np.abs(x[2::6]) ** 2).sum(0) / (np.abs(x) ** 2).sum(0)
    keep = np.flatnonzero((lam.imag > 1e-3) & (axial < 0.5))
    keep = keep[np.argsort(lam.imag[keep])][:N_MODES]
    return lam[keep]


def _whirl(rotor, speed, ref):
    """ROSS's whirl label of each eigenvalue in ``ref`` (matched by value), and its per-node
    orbits: (kappa, major axis) of each node, kappa > 0 forward about +Z."""
    modal = rotor.run_modal(speed, num_modes=4 * N_MODES, sparse=False)
    lam = np.asarray(modal.evalues)
    labels, orbits = [], []
    for e in ref:
        i = int(np.argmin(np.abs(lam - e)))
        shape = modal.shapes[i]
        labels.append(str(shape.whirl))
        orbits.append(
            [[float(o.kappa), float(o.major_axis)] for o in (getattr(shape, "orbits", None) or [])]
        )
    return labels, orbits


def save_with_gears(rotor, path) -> None:
    """``rotor.save(path)`` on a copy whose gears ROSS 2.3.0 can save. Its ``GearElement``
    saves its ``__init__`` arguments by attribute, and for a gear that fails three ways: there
    is no ``base_diameter`` attribute (``AttributeError``), and ``pitch_diameter`` (a numpy
    scalar) and the default ``material`` are written as Python reprs, which is not valid TOML.
    So the copy's gears get ``base_diameter = 2 base_radius`` (what the constructor computes
    from), a float ``pitch_diameter`` and no material (it only sizes the gear's width when a
    bore is given); the file then has ROSS's layout and numbers."""
    rotor = copy.deepcopy(rotor)
    for d in rotor.disk_elements:
        if "GearElement" in type(d).__name__:
            d.base_diameter = 2 * float(d.base_radius)
            d.pitch_diameter = float(d.pitch_diameter)
            d.material = None
    rotor.save(path)


def main() -> None:
    rotor = two_shaft_rotor_example()
    for side in ("driving", "driven"):
        save_with_gears(rotor.rotors[side], HERE / f"ross_two_shaft_{side}.toml")
    modal = {}
    for w in SPEEDS_MODAL:
        lam = _modes(rotor, w)
        labels, orbits = _whirl(rotor, w, lam)
        modal[repr(w)] = {
            "eigenvalues": [[float(e.real), float(e.imag)] for e in lam],
            "whirl": labels,
            "orbits": orbits,
        }
    u = UNBALANCE
    resp = rotor.run_unbalance_response(
        u["node"], u["magnitude"], u["phase"], frequency=SPEEDS_RESPONSE
    ).forced_resp
    keep = [i for i in range(rotor.ndof) if i % 6 != 2]
    d_node = rotor.driven_nodes[0] - rotor.rotors["driven"].nodes[0]
    driven_gear = rotor.mesh.driven_gear.n - d_node  # on the driven rotor's own numbering
    out = {
        "ross_version": rs.__version__,
        "mesh": {
            "coupled_nodes": [int(rotor.mesh.driving_gear.n), int(driven_gear)],
            "gear_mesh_stiffness": float(rotor.mesh.stiffness),
            "orientation_angle": float(rotor.orientation_angle),
            "gear_ratio": float(rotor.mesh.gear_ratio),
        },
        "modal": modal,
        "unbalance": u,
        "response_speeds": SPEEDS_RESPONSE,
        # (speeds, DOFs without z), ROSS's DOF order and twist sign
        "response": [[[float(z.real), float(z.imag)] for z in resp[keep, j]] for j in range(3)],
    }
    u = DRIVEN_UNBALANCE
    node = u["node"] + d_node  # ROSS's global node of the turbine's node
    ratio = float(rotor.mesh.gear_ratio)
    driven, ross_api = [], []
    for w in SPEEDS_RESPONSE:
        w_t = ratio * w
        force = np.zeros(rotor.ndof, dtype=complex)
        force[6 * node : 6 * node + 2] = (
            u["magnitude"] * w_t**2 * np.exp(-1j * u["phase"]) * (np.array([1.0, 1j]))
        )
        driven.append(rotor.transfer_matrix(speed=w, frequency=w_t) @ force)
    api = rotor.run_unbalance_response(
        node, u["magnitude"], u["phase"], frequency=SPEEDS_RESPONSE
    ).forced_resp
    for j in range(len(SPEEDS_RESPONSE)):
        ross_api.append([[float(z.real), float(z.imag)] for z in api[keep, j]])
    out["driven_unbalance"] = u
    out["driven_response"] = [[[float(z.real), float(z.imag)] for z in x[keep]] for x in driven]
    out["driven_run_unbalance_response"] = ross_api
    path = HERE / "ross_two_shaft.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path} and the two rotors' files")


if __name__ == "__main__":
    main()
