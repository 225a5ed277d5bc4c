"""Write a ROSS 2.3.0 rotor with a ``CouplingElement`` as the fixtures of
tests/test_ross_coupling.py: the rotor's own ``Rotor.save`` file (``ross_coupling.toml``) and
ROSS's numbers for it (``ross_coupling.json``): the assembled ``M``, ``K``, ``C`` and
``speed G`` at ``SPEED`` without the axial (z) DOFs, and the dense eigenvalues
(``Rotor._eigen(speed, sparse=False)``, the non-axial ones with Im > 0) at ``SPEEDS_MODAL``.

The rotor: a motor shaft (3 elements, a rotor disk, two bearings) and a pump shaft (3 elements,
an impeller disk, two bearings) joined by a flexible coupling with every stiffness and damping
ROSS has, different in x and y, and hubs of different mass and inertia on its two sides.

Run from the repository root with ROSS installed::

    python tests/data/make_ross_coupling.py
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import ross as rs

HERE = pathlib.Path(__file__).parent
SPEED = 300.0
SPEEDS_MODAL = [0.0, 600.0]
N_MODES = 10


def coupled_rotor() -> rs.Rotor:
    steel = rs.Material(name="steel", rho=7810.0, E=211e9, G_s=81.2e9)
    motor = [rs.ShaftElement(L=0.25, idl=0.0, odl=0.06, material=steel) for _ in range(3)]
    coupling = rs.CouplingElement(
        m_l=4.0,
        m_r=2.5,
        Ip_l=0.012,
        Ip_r=0.008,
        Id_l=0.007,
        Id_r=0.0,  # ROSS: Ip_r / 2
        kt_x=2.0e7,
        kt_y=1.5e7,
        kt_z=1.0e7,
        kr_x=4.0e4,
        kr_y=3.0e4,
        kr_z=2.5e5,
        ct_x=150.0,
        ct_y=120.0,
        ct_z=50.0,
        cr_x=2.0,
        cr_y=1.5,
        cr_z=8.0,
    )
    pump = [rs.ShaftElement(L=0.2, idl=0.01, odl=0.045, material=steel) for _ in range(3)]
    disks = [
        rs.DiskElement(n=1, m=25.0, Id=0.18, Ip=0.32),  # motor rotor
        rs.DiskElement(n=6, m=8.0, Id=0.05, Ip=0.09),  # impeller
    ]
    bearings = [
        rs.BearingElement(n=0, kxx=5e7, kyy=4e7, kxy=2e6, cxx=600.0, cyy=500.0),
        rs.BearingElement(n=3, kxx=5e7, kyy=4e7, cxx=600.0, cyy=500.0),
        rs.BearingElement(n=4, kxx=3e7, kyy=2.5e7, cxx=400.0, cyy=350.0),
        rs.BearingElement(n=7, kxx=3e7, kyy=2.5e7, kyx=-1e6, cxx=400.0, cyy=350.0),
    ]
    return rs.Rotor([*motor, coupling, *pump], disks, bearings)


def _modes(rotor, speed):
    lam, vec = rotor._eigen(speed, sparse=False)
    x = vec[: rotor.ndof]
    axial = (np.abs(x[2::6]) ** 2).sum(0) / (np.abs(x) ** 2).sum(0)
    keep = np.flatnonzero((lam.imag > 1e-3) & (axial < 0.5))
    keep = keep[np.argsort(lam.imag[keep])][:N_MODES]
    return lam[keep]


def main() -> None:
    rotor = coupled_rotor()
    rotor.save(HERE / "ross_coupling.toml")
    keep = np.array([i for i in range(rotor.ndof) if i % 6 != 2])
    ix = np.ix_(keep, keep)
    mats = {
        "M": rotor.M(SPEED)[ix],
        "K": rotor.K(SPEED)[ix],
        "C": rotor.C(SPEED)[ix],
        "G": SPEED * rotor.G()[ix],
    }
    out = {
        "ross_version": rs.__version__,
        "speed": SPEED,
        # dense (n, n) matrices on ROSS's DOFs without z: [x, y, alpha, beta, theta] per node
        "matrices": {k: v.tolist() for k, v in mats.items()},
        "modal": {
            repr(w): [[float(e.real), float(e.imag)] for e in _modes(rotor, w)]
            for w in SPEEDS_MODAL
        },
    }
    path = HERE / "ross_coupling.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path} and the rotor's file")


if __name__ == "__main__":
    main()
