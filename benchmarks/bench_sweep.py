"""Compiled unbalance-response sweep vs a numpy per-speed loop, on the same matrices.

Model: ``jaxrotor.examples.turbo_chiller.build()`` (geared two-shaft train, 180 DOFs, 2
harmonics), 1000 driving speeds over its speed range. Its Table 2 bearings are constant, so
``M``, ``K``, ``C`` do not depend on the speed and ``G(Omega) = Omega G_1``; both sides use
exactly these matrices (from ``jr.assemble``) and the same force vectors.

* numpy: ``for speed: for harmonic: np.linalg.solve(K - w^2 M + i w (C + G), w^2 F)``; the dense
  complex LU solve per speed and harmonic (LAPACK ``zgesv``), which is what a per-speed loop
  such as ROSS's ``run_unbalance_response`` does (ROSS also re-assembles at each speed; that
  cost is not counted here, so this is the numpy loop's best case).
* jaxrotor, first call: ``jr.unbalance_response`` after ``jax.clear_caches()`` (tracing and XLA
  compilation included; it also assembles the matrices at each speed and computes the error
  estimate and the singularity check).
* numpy, 1 BLAS thread: the same loop with OpenBLAS limited to one thread (``threadpoolctl``,
  if installed); on a small, shared machine that is often the faster numpy.
* jaxrotor, warm: the same call again (compiled), new values of the same shapes.

Medians of ``--repeats`` (default 5) runs; the warm and numpy runs are interleaved so that they
see the same machine load. The two results must agree to 1e-10 (relative, per
speed and harmonic). The numbers, the machine (CPU model and cores from /proc/cpuinfo, load
average, jax/numpy versions) and the date go to ``benchmarks/RESULTS.md`` under the heading
``## Compiled sweep vs numpy per-speed loop`` (that section only is replaced).

Run: ``.venv/bin/python benchmarks/bench_sweep.py [--repeats 5] [--n-speeds 1000] [--no-write]``
"""

from __future__ import annotations

import argparse
import datetime
import os
import pathlib
import platform
import statistics
import sys
import time

import jax
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from _common import RESULTS, timed, write_section  # noqa: E402

import jaxrotor as jr
from jaxrotor.analysis import harmonic
from jaxrotor.examples import turbo_chiller

try:  # optional: limits numpy's BLAS threads for the single-thread row
    from threadpoolctl import threadpool_info, threadpool_limits
except ImportError:  # pragma: no cover
    threadpool_info = threadpool_limits = None

HEADING = "## Compiled sweep vs numpy per-speed loop"


def machine() -> dict[str, str]:
    info = {"cpu": platform.processor() or "unknown", "cores": str(os.cpu_count())}
    try:
        text = pathlib.Path("/proc/cpuinfo").read_text()
        models = [
            ln.split(":", 1)[1].strip() for ln in text.splitlines() if ln.startswith("model name")
        ]
        if models:
            info["cpu"] = models[0]
            info["cores"] = str(len(models))
    except OSError:
        pass
    try:
        info["load"] = " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        info["load"] = "n/a"
    info["python"] = platform.python_version()
    info["jax"] = jax.__version__
    info["numpy"] = np.__version__
    info["backend"] = jax.default_backend()
    return info


def numpy_loop(mats, ratios, forces, speeds) -> np.ndarray:
    """Z (n_speeds, n_h, n_dof): one np.linalg.solve per speed and harmonic."""
    M, K, C, G1 = mats
    out = np.empty((len(speeds), len(ratios), M.shape[0]), dtype=complex)
    for i, speed in enumerate(speeds):
        cg = C + speed * G1
        for k, r in enumerate(ratios):
            w = abs(r) * speed
            out[i, k] = np.linalg.solve(K - w**2 * M + 1j * w * cg, w**2 * forces[k])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--n-speeds", type=int, default=1000)
    ap.add_argument("--no-write", action="store_true", help="do not update RESULTS.md")
    args = ap.parse_args()

    model = turbo_chiller.build()
    system, unbalances = model.system, model.unbalances
    speeds = np.linspace(*model.speed_range, args.n_speeds)
    m0, m1 = jr.assemble(system, float(speeds[0])), jr.assemble(system, 1.0)
    for name, a, b in (("M", m0.M, m1.M), ("K", m0.K, m1.K), ("C", m0.C, m1.C)):
        if not np.array_equal(np.asarray(a), np.asarray(b)):
            raise SystemExit(
                f"{name} depends on the speed: this benchmark needs constant "
                f"bearings so that both sides use the same matrices."
            )
    mats = tuple(np.asarray(x) for x in (m1.M, m1.K, m1.C, m1.G))  # G at unit driving speed
    ratios = np.asarray(system.speed_ratios())
    forces = np.asarray(harmonic.force_vectors(system, unbalances))
    n_h, n_dof = len(ratios), system.n_dof
    info = machine()
    blas_threads = (
        "n/a"
        if threadpool_info is None
        else ", ".join(
            f"{i['internal_api']} {i['num_threads']}"
            for i in threadpool_info()
            if i.get("user_api") == "blas"
        )
        or "n/a"
    )
    print(
        f"turbo-chiller: {n_dof} DOFs, {n_h} harmonics, {len(speeds)} speeds "
        f"({n_h * len(speeds)} complex {n_dof}x{n_dof} solves); {info['cpu']}, "
        f"{info['cores']} cores, load {info['load']}; jax {info['jax']}, numpy {info['numpy']}"
    )

    solver_used = []

    def jax_call(s=speeds, solver="auto"):
        resp = jr.unbalance_response(system, unbalances, s, solver=solver)
        solver_used.append(resp.solver)
        return np.asarray(resp.amplitudes)  # blocks until the result is there

    # First calls: a new structure each time (caches cleared), then the warm runs interleaved
    # with the numpy loops so that all three see the same (shared-machine) conditions.
    t_first, ts_first, z_first = timed(jax_call, args.repeats, setup=jax.clear_caches)
    print(f"jaxrotor first:    median {t_first:8.3f} s  {[round(t, 3) for t in ts_first]}")
    jax_call()
    jax_call(solver="dense")
    ts_np, ts_np1, ts_warm, ts_dense = [], [], [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        z_np = numpy_loop(mats, ratios, forces, speeds)
        ts_np.append(time.perf_counter() - t0)
        if threadpool_limits is not None:
            with threadpool_limits(limits=1, user_api="blas"):
                t0 = time.perf_counter()
                numpy_loop(mats, ratios, forces, speeds)
                ts_np1.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        jax_call(speeds * (1 + 1e-12))
        ts_warm.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        jax_call(speeds * (1 + 2e-12), solver="dense")
        ts_dense.append(time.perf_counter() - t0)
    t_np, t_warm = statistics.median(ts_np), statistics.median(ts_warm)
    t_dense = statistics.median(ts_dense)
    solver = solver_used[0]
    t_np1 = statistics.median(ts_np1) if ts_np1 else float("inf")
    print(f"numpy loop:        median {t_np:8.3f} s  {[round(t, 3) for t in ts_np]}")
    print(f"numpy, 1 thread:   median {t_np1:8.3f} s  {[round(t, 3) for t in ts_np1]}")
    print(f"jaxrotor warm:     median {t_warm:8.3f} s  {[round(t, 3) for t in ts_warm]}")
    print(f"jaxrotor dense LU: median {t_dense:8.3f} s  {[round(t, 3) for t in ts_dense]}")
    z_warm = jax_call()
    z_dense = jax_call(solver="dense")
    load_end = machine()["load"]
    err = np.abs(z_warm - z_np).max(axis=-1) / np.abs(z_np).max(axis=-1)
    err_first = np.abs(z_first - z_np).max(axis=-1) / np.abs(z_np).max(axis=-1)
    err_dense = np.abs(z_dense - z_np).max(axis=-1) / np.abs(z_np).max(axis=-1)
    worst = float(max(err.max(), err_first.max(), err_dense.max()))
    print(f"agreement: max relative difference {worst:.2e} (per speed and harmonic)")
    if not worst <= 1e-10:
        raise SystemExit(f"the compiled sweep and the numpy loop disagree ({worst:.2e} > 1e-10)")
    n_solve = n_h * len(speeds)
    best_np = min(t_np, t_np1)
    rows = [
        (f"numpy loop, default BLAS threads ({blas_threads})", t_np),
        ("numpy loop, 1 BLAS thread", t_np1),
        (f"jaxrotor ({solver} solver), first call (trace + compile + run)", t_first),
        (f"jaxrotor ({solver} solver), warm (compiled)", t_warm),
        ("jaxrotor (dense LU), warm (compiled)", t_dense),
    ]
    rows = [r for r in rows if np.isfinite(r[1])]
    table = [
        "| method | median time (s) | per solve (ms) | numpy default / this "
        "| faster numpy / this |",
        "|---|---:|---:|---:|---:|",
    ]
    table += [
        f"| {name} | {t:.3f} | {1e3 * t / n_solve:.3f} | {t_np / t:.2f} | {best_np / t:.2f} |"
        for name, t in rows
    ]
    print("\n".join(table))
    date = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    text = "\n".join(
        [
            HEADING,
            "",
            f"`benchmarks/bench_sweep.py`, {date}. Turbo-chiller example "
            f"(`jaxrotor.examples.turbo_chiller.build()`): {n_dof} DOFs, {n_h} harmonics, "
            f"{len(speeds)} driving speeds = {n_solve} complex dense solves. Both sides use the "
            f"same matrices (`jr.assemble`; constant bearings, `G = Omega G_1`) and the same "
            f"forces; medians of {args.repeats} runs; the results agree to {worst:.1e} "
            f"(relative, per speed and harmonic; required 1e-10).",
            "",
            f"Machine: {info['cpu']}, {info['cores']} cores (/proc/cpuinfo); load average "
            f"{info['load']} at the start and {load_end} at the end of the run (other jobs shared "
            f"the cores, which is why the numpy runs scatter); Python "
            f"{info['python']}, jax {info['jax']} ({info['backend']}), numpy {info['numpy']}.",
            "",
            *table,
            "",
            "Runs (s): numpy "
            + ", ".join(f"{t:.3f}" for t in ts_np)
            + "; numpy 1 thread "
            + ", ".join(f"{t:.3f}" for t in ts_np1)
            + "; first "
            + ", ".join(f"{t:.3f}" for t in ts_first)
            + "; warm "
            + ", ".join(f"{t:.3f}" for t in ts_warm)
            + "; warm dense LU "
            + ", ".join(f"{t:.3f}" for t in ts_dense)
            + ".",
            "",
            "The jaxrotor times include, per speed, the assembly of M, K, C, G (bearing tables, "
            "gyroscopics at each shaft's speed), the error estimate (one extra solve with 3 "
            "right-hand sides) and the host-side singularity check; the numpy loop gets its "
            'matrices for free. "first call" is after `jax.clear_caches()`, so it is the cost of a '
            "new model structure or grid length; a new parameter value of the same shapes runs at "
            "the warm speed.",
            "",
            f"Reading: warm, the compiled sweep with its default solver ({solver}: the "
            "block-tridiagonal LU of `jaxrotor.blocktri`, blocks of 10 DOFs here because the "
            "gear mesh joins two nodes) takes "
            f"{t_warm / best_np:.2f} x the time of the faster numpy loop and "
            f"{t_warm / t_np:.2f} x that of the default-threaded one; the first call costs "
            f"{t_first / t_warm:.1f} warm calls. With the dense LU (`solver='dense'`) it takes "
            f"{t_dense / best_np:.2f} x the faster numpy loop: both then spend most of their "
            "time in the same LAPACK LU (zgetrf), so the dense per-solve cost is close to "
            "numpy's at best, and the structure is what makes the difference. On top of the "
            "solve, the compiled sweep does the per-speed assembly (speed tables, gyroscopics) "
            "and the accuracy check in the same call, gives gradients through it (jax.grad), "
            "has no Python loop over speeds, and runs unchanged on an accelerator.",
            "",
        ]
    )
    if not args.no_write:
        write_section(HEADING, text)
        print(f"wrote the section '{HEADING}' of {RESULTS}")


if __name__ == "__main__":
    main()
