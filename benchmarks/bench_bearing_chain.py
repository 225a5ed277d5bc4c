"""The gradient of a peak response with respect to one bearing's clearance, through the whole
chain (issue 13, item 7): geometry -> journal equilibrium (Newton, implicit differentiation) ->
K, C by ``jax.jacfwd`` -> the compiled sweep -> the peak radius. Its cost against the forward.

Model: a 9-node steel rotor (1.2 m, 60 mm) with a 25 kg disk at mid-span on two plain
journals (D = 60 mm, L = 30 mm, c = 60 um, 0.02 Pa s, 48 x 6 film mesh) carrying half the
rotor's weight each; an unbalance on the disk; the largest orbit radius at the disk over
``--n-speeds`` speeds (``design.objectives.peak_radius``: ``method="grid"``, the grid's peak
differentiated there, and ``"pnorm"``, a smooth maximum of the whole sweep), the bearings'
coefficients computed in the sweep at every speed (``FluidFilmBearing``).

Timed in one process: the forward objective and ``jax.value_and_grad`` of it with respect to
bearing 0's clearance, both jitted; first call (trace + compile + run) and the median of warm
calls. The gradient is checked against a central difference of the forward objective (relative
step 1e-4: the truncation error ~1e-8 relative, the rounding ~1e-12 / 1e-4).

Run: ``python benchmarks/bench_bearing_chain.py [--n-speeds N] [--repeats R] [--no-write]``;
writes the section "## Gradient through a fluid-film bearing (`bench_bearing_chain.py`)".
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402

HEADING = "## Gradient through a fluid-film bearing (`bench_bearing_chain.py`)"


def build(clearance):
    import jaxrotor as jr
    from jaxrotor.bearings import PlainJournal

    shaft = jr.Shaft("rotor", lengths=[0.15] * 8, outer_diameters=[0.06] * 8)
    disk = jr.Disk("rotor", 4, mass=25.0, Ip=0.2, It=0.1)
    weight = 9.81 * (25.0 + 7850 * math.pi * 0.03**2 * 1.2)  # disk + shaft (N)

    def journal(c):
        return PlainJournal(
            diameter=0.06, length=0.03, clearance=c, viscosity=0.02, n_theta=48, n_z=6
        )

    bearings = [
        jr.FluidFilmBearing("rotor", n, geometry=journal(c), load=(0.0, -weight / 2))
        for n, c in ((0, clearance), (8, 60e-6))
    ]
    return jr.System(shafts=[shaft], disks=[disk], elements=tuple(bearings))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n-speeds", type=int, default=60)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    load0 = C.load_average()

    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxrotor as jr
    from jaxrotor.design.objectives.peaks import peak_radius_unjitted

    speeds = jnp.linspace(150.0, 1500.0, args.n_speeds)
    unb = [jr.Unbalance("rotor", 4, 1e-4)]

    def objective(c, method):
        system = build(c)
        value, _speed, _status = peak_radius_unjitted(
            system, unb, speeds, (("rotor", 4),), method=method
        )
        return value[0]

    c0 = jnp.asarray(60e-6)
    rows, notes, met = [], [], True
    for method in ("grid", "pnorm"):
        fwd = jax.jit(lambda c, m=method: objective(c, m))
        both = jax.jit(jax.value_and_grad(lambda c, m=method: objective(c, m)))
        t0 = time.perf_counter()
        v = float(fwd(c0))
        first_fwd = time.perf_counter() - t0
        t0 = time.perf_counter()
        v2, g = (float(x) for x in both(c0))
        first_grad = time.perf_counter() - t0
        warm_fwd, _, _ = C.timed(lambda f=fwd: jax.block_until_ready(f(c0)), args.repeats)
        warm_grad, _, _ = C.timed(lambda f=both: jax.block_until_ready(f(c0)), args.repeats)
        h = 1e-4 * 60e-6
        fd = (float(fwd(c0 + h)) - float(fwd(c0 - h))) / (2 * h)
        rel = abs(g - fd) / max(abs(fd), 1e-300)
        assert np.isfinite([v, v2, g]).all() and abs(v - v2) <= 1e-12 * abs(v), (v, v2)
        met &= warm_grad <= 5 * warm_fwd
        rows += [
            [f"{method}: forward", f"{first_fwd:.2f}", f"{warm_fwd:.4f}", "1"],
            [
                f"{method}: value and d/d(clearance)",
                f"{first_grad:.2f}",
                f"{warm_grad:.4f}",
                f"**{warm_grad / warm_fwd:.2f}**",
            ],
        ]
        notes.append(
            f"{method}: peak {v:.6g} m, d/d(clearance) {g:.6g} (central difference {fd:.6g}, "
            f"relative difference {rel:.1e})"
        )

    info = C.machine()
    text = (
        f"{HEADING}\n\n"
        f"`python benchmarks/bench_bearing_chain.py --n-speeds {args.n_speeds}`, {C.now()}. "
        f"{C.machine_line(info)} Load average {load0} at the start, {C.load_average()} at "
        f"the end.\n\n"
        "The largest orbit radius at the disk of a 9-node rotor on two plain fluid-film "
        f"journals (48 x 6 film mesh), coefficients computed in the sweep at each of "
        f"{args.n_speeds} speeds; its gradient with respect to bearing 0's clearance through "
        "the equilibrium, the coefficients and the sweep (`jax.value_and_grad`). Medians of "
        f"{args.repeats} warm calls; first = trace + compile + run in this process.\n\n"
        + C.table(
            ["call", "first (s)", "warm (s)", "warm / forward warm"],
            rows,
        )
        + "\n\n"
        + "; ".join(notes)
        + ". `grid` differentiates the radius at the grid's peak speed only (envelope theorem); "
        "`pnorm` (a smooth maximum) differentiates the whole sweep. Target (issue 13): the "
        f"gradient in <= 5x the forward time: {'met' if met else '**not met**'}.\n"
    )
    print(text)
    if not args.no_write:
        C.write_section(HEADING, text)


if __name__ == "__main__":
    main()
