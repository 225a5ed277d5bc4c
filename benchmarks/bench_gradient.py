"""Cost of the full gradient of a peak-response objective vs a forward sweep vs finite differences.

Model: the turbo-chiller (``jaxrotor.examples.turbo_chiller``; 180 DOF, 2 harmonics, every
physical parameter a leaf: 179 scalars). Objective: the impeller's peak orbit radius over the
speed grid. Timed (median of ``--repeats`` runs after a warm-up call, compile time reported
separately):

* ``sweep``: one forward sweep, ``objectives.probe_radii`` (all 7 probes; the LU solves).
* ``objective``: the smooth peak ``peak_radius(method="pnorm")`` of one probe (a sweep + a
  reduction): the unit cost of one finite-difference evaluation.
* ``gradient (pnorm)``: value and gradient w.r.t. ALL parameters, one reverse pass through the
  whole sweep (``peak_radius_grad``).
* ``gradient (grid)`` / ``gradient (refine)``: the sampled / continuous peak: a forward search
  without gradients, then a reverse pass through the solve at the peak speed only.
* ``central FD``: ``2 n_params`` objective evaluations, the same parameters (timed on
  ``--fd-params`` of them and scaled linearly, or all with ``--fd-params all``).

Usage: ``python benchmarks/bench_gradient.py [--n-speeds 200] [--repeats 5] [--fd-params 24]``.
Prints a table; nothing is written.

``--model compressor``: the peak gradient on ROSS's ``compressor_example`` (280 DOF, speed
tables; imported with ``jaxrotor.io.ross.from_ross`` as in ``bench_ross.py``): first call and
median of ``peak_radius_grad`` for ``pnorm``, ``grid`` and ``refine`` at the unbalance node,
printed as one JSON line (``--json``) so that two jaxrotor checkouts can be compared in one
run: ``PYTHONPATH=<checkout> python benchmarks/bench_gradient.py --model compressor --json``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402
import jax  # noqa: E402
import numpy as np  # noqa: E402

import jaxrotor  # noqa: E402, F401  (enables float64)
from jaxrotor.design import objectives as ob  # noqa: E402
from jaxrotor.design.sensitivity import parameters  # noqa: E402
from jaxrotor.examples import turbo_chiller  # noqa: E402


def _block(x):
    return jax.block_until_ready(jax.tree_util.tree_leaves(x))


def timed(fn, repeats: int) -> tuple[float, float]:
    """(first-call time incl. compilation, median of ``repeats`` later calls), seconds."""
    t0 = time.perf_counter()
    _block(fn())
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _block(fn())
        runs.append(time.perf_counter() - t0)
    return first, statistics.median(runs)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-speeds", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--fd-params", default="24", help="parameters timed for FD, or 'all'")
    ap.add_argument("--probe", default="impeller")
    ap.add_argument("--model", choices=["turbo_chiller", "compressor"], default="turbo_chiller")
    ap.add_argument("--json", action="store_true", help="compressor: print one JSON line")
    ap.add_argument(
        "--compare",
        metavar="CHECKOUT",
        help="compressor: run this checkout and CHECKOUT (its project root) in alternating "
        "fresh processes and write the section 'Gradient cost before/after' of RESULTS.md",
    )
    ap.add_argument("--rounds", type=int, default=2, help="--compare: processes per side")
    args = ap.parse_args(argv)
    if args.compare:
        return compare(args)
    if args.model == "compressor":
        return compressor(args)

    model = turbo_chiller.build()
    system, unbalances = model.system, model.unbalances
    speeds = np.linspace(*model.speed_range, args.n_speeds)
    all_probes = [(p.shaft, p.node) for p in model.probes]
    probe = (model.probe(args.probe).shaft, model.probe(args.probe).node)
    every = parameters(system, unbalances)
    params = [p for p in every if p.kind != "skipped"]  # FD needs a non-zero scale
    n = len(params)
    leaves, treedef = jax.tree_util.tree_flatten((system, unbalances))
    leaves = [np.asarray(x, dtype=np.float64) for x in leaves]

    def objective(lv):
        return ob.peak_radius(
            *jax.tree_util.tree_unflatten(treedef, lv),
            speeds,
            probe,
            method="pnorm",
            temperature=0.01,
        )

    rows = []
    rows.append(
        (
            "sweep (7 probes)",
            *timed(lambda: ob.probe_radii(system, unbalances, speeds, all_probes), args.repeats),
            1,
        )
    )
    rows.append(("objective (pnorm, 1 probe)", *timed(lambda: objective(leaves), args.repeats), 1))
    for method in ("pnorm", "grid", "refine"):
        rows.append(
            (
                f"gradient ({method}), all {len(every)} leaves",
                *timed(
                    lambda m=method: ob.peak_radius_grad(
                        system, unbalances, speeds, probe, method=m
                    ),
                    args.repeats,
                ),
                1,
            )
        )

    k = n if args.fd_params == "all" else min(int(args.fd_params), n)
    chosen = np.random.default_rng(0).choice(n, size=k, replace=False)

    def fd_loop():
        out = []
        for j in chosen:
            p = params[j]
            h = 1e-6 * abs(p.scale)
            for sign in (1.0, -1.0):
                lv = [x.copy() for x in leaves]
                lv[p.leaf][p.index] += sign * h
                out.append(objective(lv))
        return out

    t0 = time.perf_counter()
    _block(fd_loop())
    fd = (time.perf_counter() - t0) * n / k
    rows.append((f"central FD, {n} params = {2 * n} sweeps", float("nan"), fd, 2 * n))

    sweep = rows[0][2]
    grad = rows[2][2]
    dev = jax.devices()[0]
    print(f"{C.machine_line(C.machine())} Device: {dev.platform}; load {C.load_average()}.")
    print(f"Date: {C.now()}")
    print(
        f"Model: turbo_chiller, {system.n_dof} DOF, {len(system.shafts)} harmonics, "
        f"{args.n_speeds} speeds, {len(every)} parameter leaves ({n} non-zero); probe "
        f"{args.probe!r}; median of {args.repeats} after a warm-up call; FD timed on {k} "
        f"parameters ({2 * k} sweeps) and scaled to {n}."
    )
    print()
    print(
        f"| {'operation':40} | {'first call (s)':>14} | {'median (s)':>10} | "
        f"{'/ sweep':>8} | {'/ gradient (pnorm)':>18} |"
    )
    print(f"|{'-' * 42}|{'-' * 16}|{'-' * 12}|{'-' * 10}|{'-' * 20}|")
    for name, first, med, _ in rows:
        first_s = f"{first:14.2f}" if np.isfinite(first) else f"{'-':>14}"
        print(f"| {name:40} | {first_s} | {med:10.4f} | {med / sweep:8.2f} | {med / grad:18.2f} |")


def compressor(args) -> None:
    """Peak gradient on ROSS's compressor_example (see the module docstring)."""
    import json
    import pickle
    import tempfile

    import bench_ross

    import jaxrotor as jr

    cache = Path(tempfile.gettempdir()) / "bench_gradient_compressor.pkl"
    if cache.exists():
        system = pickle.loads(cache.read_bytes())
    else:
        rs = C.quiet_ross()
        from jaxrotor.io.ross import from_ross

        factory, opts, *_ = bench_ross.CASES["compressor_example"]
        system = from_ross(getattr(rs, factory)(), **opts).system
        cache.write_bytes(pickle.dumps(system))
    _, _, node, mag, phase, span, _ = bench_ross.CASES["compressor_example"]
    unbalances = [jr.Unbalance("rotor", node, mag, phase)]
    speeds = np.linspace(*span, args.n_speeds)
    probe = ("rotor", node)
    out = {"n_dof": system.n_dof, "n_speeds": args.n_speeds, "jaxrotor": jr.__file__}
    for method in ("pnorm", "grid", "refine"):
        first, med = timed(
            lambda m=method: ob.peak_radius_grad(system, unbalances, speeds, probe, method=m),
            args.repeats,
        )
        g = ob.peak_radius_grad(system, unbalances, speeds, probe, method=method)
        out[method] = {"first": first, "median": med, "value": float(g.value)}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{C.machine_line(C.machine())} load {C.load_average()}; {C.now()}")
        for method in ("pnorm", "grid", "refine"):
            r = out[method]
            print(f"{method:7} first {r['first']:8.2f} s  median {r['median']:8.4f} s")


COMPARE_HEADING = "## Gradient cost before/after (`bench_gradient.py --compare`)"


def compare(args) -> None:
    """Peak gradients on the compressor, this checkout against ``args.compare``, fresh processes
    alternating (``--rounds`` each), medians; writes ``COMPARE_HEADING`` of RESULTS.md."""
    import json
    import os
    import subprocess

    here = str(Path(__file__).resolve().parents[1])
    other = str(Path(args.compare).resolve())
    sides = {"before": other, "after": here}
    runs = {side: [] for side in sides}
    info, load0, t0 = C.machine(), C.load_average(), time.perf_counter()
    for _ in range(args.rounds):
        for side, root in sides.items():
            cmd = [sys.executable, str(Path(__file__).resolve()), "--model", "compressor"]
            cmd += ["--json", "--repeats", str(args.repeats), "--n-speeds", str(args.n_speeds)]
            env = {**os.environ, "PYTHONPATH": root, "JAXROTOR_CACHE": "0"}
            out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
            runs[side].append(json.loads(out.stdout.strip().splitlines()[-1]))
    load1 = C.load_average()
    rows = [
        "| method | first call before (s) | first call after (s) | warm before (s) "
        "| warm after (s) | warm after / before | value before | value after |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for m in ("pnorm", "grid", "refine"):
        fb = statistics.median(r[m]["first"] for r in runs["before"])
        fa = statistics.median(r[m]["first"] for r in runs["after"])
        wb = statistics.median(r[m]["median"] for r in runs["before"])
        wa = statistics.median(r[m]["median"] for r in runs["after"])
        vb, va = runs["before"][0][m]["value"], runs["after"][0][m]["value"]
        rows.append(
            f"| {m} | {fb:.2f} | {fa:.2f} | {wb:.4f} | {wa:.4f} | **{wa / wb:.2f}** | "
            f"{vb:.13e} | {va:.13e} |"
        )
    text = "\n".join(
        [
            COMPARE_HEADING,
            "",
            f"`python benchmarks/bench_gradient.py --compare {args.compare} --n-speeds "
            f"{args.n_speeds} --repeats {args.repeats} --rounds {args.rounds}`, {C.now()}; "
            f"total {(time.perf_counter() - t0) / 60:.1f} min. {C.machine_line(info)} Load "
            f"average {load0} at the start, {load1} at the end (shared, loaded machine). "
            f"`objectives.peak_radius_grad` on ROSS's compressor (280 DOFs, block solver), "
            f"{args.n_speeds} speeds; before = `{args.compare}`, after = this checkout; each "
            f"side {args.rounds} fresh processes alternating (no persistent compilation cache), "
            f"first call and median of {args.repeats} warm calls, medians over the processes.",
            "",
            *rows,
            "",
        ]
    )
    print(text)
    C.write_section(COMPARE_HEADING, text)


if __name__ == "__main__":
    main()
