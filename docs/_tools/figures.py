"""The theory pages' figures, drawn from the current code at every ``make docs``.

Run by the MkDocs hook (``hooks.on_files``), or by hand to look at them::

    python docs/_tools/figures.py out/figures      # writes the PNGs there

* ``theory/figures/orbit_radius.png``: the worked example of the physics notes (3):
  ``A = diag(1, 0.5)``, ``B = diag(0.5, 1)``, the orbit traced over many revolutions at an
  incommensurate speed ratio, with the exact maximum radius (``orbits.max_radius``) and the
  paper's Eq. (26) (``orbits.closed_form_radii``); and Eq. (26)'s over-prediction over random
  orbits (A, B with standard normal entries).
* ``theory/figures/block_tridiagonal.png``: the non-zero pattern of the turbo-chiller's dynamic
  stiffness in the global DOF order and in the order of ``solve.blocktri.block_layout``.
"""

from __future__ import annotations

import io
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def orbit_radius() -> bytes:
    from jaxrotor.analysis import orbits

    A = np.diag([1.0, 0.5])
    B = np.diag([0.5, 1.0])
    exact = orbits.max_radius_phases(A, B)
    r_exact = float(exact.radius)
    r26 = float(orbits.closed_form_radii(A, B).r_max)
    ratio = 3.4634503  # the turbo-chiller's w2/w1 (incommensurate to the plotted resolution)
    th1 = np.linspace(0.0, 2 * np.pi * 300, 200_000)
    q = np.asarray(orbits.orbit_displacement(A, B, th1, ratio * th1))

    rng = np.random.default_rng(0)
    As = rng.standard_normal((4000, 2, 2))
    Bs = rng.standard_normal((4000, 2, 2))
    over = np.asarray(orbits.closed_form_radii(As, Bs).r_max) / np.asarray(
        orbits.max_radius(As, Bs)
    )
    over = over - 1.0

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.6))
    ax.plot(q[..., 0], q[..., 1], lw=0.15, color="0.55")
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(
        r_exact * np.cos(t),
        r_exact * np.sin(t),
        color="C0",
        lw=1.6,
        label=f"exact max radius {r_exact:.4f} (max_radius)",
    )
    ax.plot(
        r26 * np.cos(t),
        r26 * np.sin(t),
        "--",
        color="C3",
        lw=1.6,
        label=f"Eq. (26): {r26:.4f} (+{100 * (r26 / r_exact - 1):.1f} %)",
    )
    u = np.array([np.cos(float(exact.phi)), np.sin(float(exact.phi))])
    for s in (1, -1):
        ax.plot(*(s * r_exact * u), "o", color="C0")
    ax.set_aspect("equal")
    ax.set_title(
        "A = diag(1, 0.5), B = diag(0.5, 1)\norbit over 300 driver revolutions, w2/w1 = 3.46345",
        fontsize=10,
    )
    ax.set_xlabel("u")
    ax.set_ylabel("v")
    ax.legend(loc="upper center", fontsize=8, bbox_to_anchor=(0.5, -0.13))

    pos = np.clip(over, 1e-17, None)
    bins = np.logspace(-17, 0, 52)
    bx.hist(pos, bins=bins, color="C3", alpha=0.8)
    bx.set_xscale("log")
    med, p95 = np.median(over), np.quantile(over, 0.95)
    bx.axvline(med, color="k", lw=1, label=f"median {100 * med:.2f} %")
    bx.axvline(p95, color="k", lw=1, ls=":", label=f"95th percentile {100 * p95:.1f} %")
    bx.set_title(
        f"Eq. (26) / exact - 1 over {over.size} random orbits\n"
        f"(A, B with N(0, 1) entries; smallest {over.min():.1e})",
        fontsize=10,
    )
    bx.set_xlabel("relative over-prediction of the maximum radius")
    bx.set_ylabel("orbits")
    bx.legend(fontsize=8)
    return _png(fig)


def block_tridiagonal() -> bytes:
    import jaxrotor as jr
    from jaxrotor.examples import turbo_chiller
    from jaxrotor.solve import blocktri

    system = turbo_chiller.build().system
    mats = jr.assemble(system, jr.units.rpm_to_rad_s(3420.0))
    pattern = (
        np.abs(np.asarray(mats.K))
        + np.abs(np.asarray(mats.M))
        + np.abs(np.asarray(mats.C))
        + np.abs(np.asarray(mats.G))
    ) > 0
    layout = blocktri.block_layout(system)
    order = np.argsort(layout.position)
    permuted = pattern[np.ix_(order, order)]
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 5.0))
    axes[0].spy(pattern, markersize=0.6, color="C0")
    axes[0].set_title(f"global order (shaft by shaft): {system.n_dof} DOFs")
    axes[1].spy(permuted, markersize=0.6, color="C0")
    pos = np.sort(layout.position)
    edges = np.searchsorted(pos, np.arange(0, layout.size + 1, layout.block))
    for e in edges:
        axes[1].axhline(e - 0.5, color="0.8", lw=0.4)
        axes[1].axvline(e - 0.5, color="0.8", lw=0.4)
    axes[1].set_title(f"level order: {layout.n_blocks} blocks of b = {layout.block} DOFs")
    for ax in axes:
        ax.tick_params(labelsize=7)
    return _png(fig)


def readme_train(pinion_k: float = 2e8, pinion_c: float = 2e4):
    """The two-shaft train of the README (driver 6 elements, pinion 6 elements, ratio -3.6),
    with the pinion bearings' stiffness and damping as arguments."""
    import jaxrotor as jr

    steel = jr.Material(rho=7833.0, E=200e9, G=79.3e9)
    driver = jr.Shaft("driver", lengths=[0.1] * 6, outer_diameters=[0.08] * 6, material=steel)
    pinion = jr.Shaft("pinion", lengths=[0.05] * 6, outer_diameters=[0.05] * 6, material=steel)
    return jr.System(
        shafts=[driver, pinion],
        disks=[
            jr.Disk("driver", 5, mass=30.0, Ip=0.6, It=0.3),
            jr.Disk("pinion", 5, mass=2.0, Ip=4e-3, It=2e-3),
        ],
        bearings=[jr.Bearing("driver", n, kxx=2e8, kyy=2e8, cxx=2e4, cyy=2e4) for n in (0, 4)]
        + [
            jr.Bearing("pinion", n, kxx=pinion_k, kyy=pinion_k, cxx=pinion_c, cyy=pinion_c)
            for n in (0, 4)
        ],
        gears=[
            jr.GearMesh.from_pitch(
                driving_shaft="driver",
                driving_node=5,
                driven_shaft="pinion",
                driven_node=2,
                driving_pitch_radius=0.18,
                driven_pitch_radius=0.05,
                stiffness=8e8,
            )
        ],
    )


def multi_frequency() -> bytes:
    """A pinion unbalance solved at the pinion's frequency (right) and at the driver's (wrong).

    Both curves come from the same dense solve ``D(Omega, w) Z = F(w)`` of the assembled
    dynamic stiffness; only w differs. The right one is checked against
    ``jaxrotor.unbalance_response`` (its pinion harmonic) before it is drawn.
    """
    import jaxrotor as jr
    from jaxrotor.units import gmm_to_kgm, rad_s_to_rpm, rpm_to_rad_s

    system = readme_train(pinion_k=5e6, pinion_c=300.0)  # a pinion critical in range
    ratio = float(system.speed_ratios()[1])
    sigma = np.sign(ratio)
    me = gmm_to_kgm(20.0)
    speeds = rpm_to_rad_s(np.linspace(200.0, 20000.0, 400))
    iu, iv = system.dof("pinion", 5, "u"), system.dof("pinion", 5, "v")
    ou, ov = system.dof("pinion", 4, "u"), system.dof("pinion", 4, "v")

    def pp(w_of):
        out = []
        for om in speeds:
            w = w_of(om)
            f = np.zeros(system.n_dof, complex)
            f[iu] = me * w**2
            f[iv] = -1j * sigma * me * w**2
            z = np.linalg.solve(np.asarray(jr.dynamic_stiffness(system, om, w)), f)
            out.append(z[[ou, ov]])
        z = np.array(out)
        # exact peak-to-peak of a one-frequency orbit: 2 x semi-major axis
        coef = np.stack([z.real, -z.imag], axis=-1)
        return 2 * np.linalg.svd(coef, compute_uv=False)[:, 0]

    right = pp(lambda om: abs(ratio) * om)
    wrong = pp(lambda om: om)
    resp = jr.unbalance_response(system, [jr.Unbalance("pinion", 5, me, angle=0.0)], speeds)
    ref = np.asarray(resp.peak_to_peak("pinion", 4))
    if not np.allclose(right, ref, rtol=1e-8, atol=1e-12 * ref.max()):
        raise AssertionError("figure: the dense solve disagrees with unbalance_response")

    rpm = rad_s_to_rpm(speeds)
    fig, ax = plt.subplots(figsize=(8.5, 4.2))
    ax.semilogy(
        rpm,
        right * 1e6,
        color="C0",
        lw=1.8,
        label=f"pinion unbalance at its own frequency |r| Omega = {abs(ratio):.1f} Omega",
    )
    ax.semilogy(
        rpm,
        wrong * 1e6,
        "--",
        color="C3",
        lw=1.5,
        label="the same unbalance solved at the driver's frequency Omega (wrong)",
    )
    ax.set_xlabel("driver speed (rpm)")
    ax.set_ylabel("peak-to-peak at pinion node 4 (µm)")
    ax.set_title(
        "README train, pinion bearings 5e6 N/m, 300 N s/m: 20 g mm on the pinion disk", fontsize=10
    )
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    return _png(fig)


def all_figures() -> dict[str, bytes]:
    return {
        "theory/figures/multi_frequency.png": multi_frequency(),
        "theory/figures/orbit_radius.png": orbit_radius(),
        "theory/figures/block_tridiagonal.png": block_tridiagonal(),
    }


if __name__ == "__main__":
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/figures")
    out.mkdir(parents=True, exist_ok=True)
    for uri, content in all_figures().items():
        (out / pathlib.Path(uri).name).write_bytes(content)
        print(out / pathlib.Path(uri).name)
