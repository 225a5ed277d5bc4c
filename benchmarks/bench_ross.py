"""jaxrotor against ROSS 2.3.0 (unbalance response over 1000 speeds), and against a raw solve.

Part 1, ROSS. ``ross.rotor_example()`` (7 nodes; ROSS 42 DOFs, jaxrotor 35) and
``ross.compressor_example()`` (56 nodes; ROSS 336 DOFs, jaxrotor 280; speed-dependent bearing
tables), imported with ``jaxrotor.io.ross.from_ross`` (the compressor with ``layers="lump"``:
its 1-psi mass-only sleeves become lumped disks, see that docstring). Both codes compute the
synchronous unbalance response at the same speeds:

* ROSS: ``rotor.run_unbalance_response(node, magnitude, phase, frequency=speeds)``. Per speed it
  assembles M, K(w), C(w) (bearing splines), factorises the dynamic stiffness and forms the full
  transfer matrix ``H = D^-1`` (``lu_solve`` with the identity), stored for every speed, then
  multiplies by the force. ``Rotor._run_freq_response`` is ``lru_cache``-d, so its cache is
  cleared before every timed call (a repeated call would otherwise return the cached result).
* jaxrotor: ``jr.unbalance_response(system, [Unbalance("rotor", node, magnitude, phase)],
  speeds)``, result copied to the host (``np.asarray``), singularity check included, with its
  default ``solver="auto"`` (the block-tridiagonal LU of ``jaxrotor.blocktri`` on both models);
  the same process then times ``solver="dense"`` (one dense LU per speed) for comparison.

"first call" is each code's first call in a fresh process (worker subprocesses; imports and
model building are not timed): for jaxrotor that includes tracing and XLA compilation. "warm"
is a later call in the same process (jaxrotor: compiled; ROSS: no cache). ROSS runs with the
OpenBLAS thread count (1 or 2) that ran its per-speed kernel (LU + inverse of a 336 x 336
complex matrix) faster in the same run; on this shared 2-core machine that depends on the load.
Agreement is checked in the same run on the complex response ``[x, y]`` at the unbalance node,
per speed relative to its larger component: rotor_example's matrices equal ROSS's to 1e-15, so
the solves agree to rounding (rtol 1e-8); the lumped compressor differs from ROSS's layered
model by the lumping (eigenvalues 4.2e-3, responses 1e-3 at three speeds in tests/test_ross.py;
rtol 2e-2 over the whole grid, which crosses resonance peaks where a 4e-3 frequency shift moves
the amplitude most; the measured value is reported).

Part 2, raw solve. On the compressor and on ``jaxrotor.examples.turbo_chiller.build()`` (180
DOFs, 2 harmonics), ``D = K - w^2 M + i w (C + G)`` is precomputed with numpy for every speed
and harmonic (``jr.assemble`` per speed, not timed), then timed: ``jax.jit(jnp.linalg.solve)``
on the stacked batch (against jaxrotor's ``solver="dense"`` sweep: what assembly and
bookkeeping cost on top of the bare dense solve; and against the default block solver), a numpy
per-speed ``np.linalg.solve`` loop, and a per-speed banded LAPACK solve
(``scipy.linalg.solve_banded``, after a reverse Cuthill-McKee ordering) to show what a banded
solver could reach. All must agree to 1e-10; timings interleaved per repeat, medians reported.

Medians of repeated runs; the ratios are between numbers measured in this one run. Writes the
section "## jaxrotor vs ROSS 2.3.0" of benchmarks/RESULTS.md (unless ``--no-write`` or
``--quick``). Runtime about 5-8 min (``--quick``: 200 speeds, fewer repeats, about 1.5 min).

Run: ``.venv/bin/python benchmarks/bench_ross.py [--quick] [--no-write] [--json PATH]``
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402
import numpy as np  # noqa: E402

HEADING = "## jaxrotor vs ROSS 2.3.0"
SCRIPT = str(Path(__file__).resolve())

#: name -> (ROSS factory, from_ross options, unbalance node, kg m, phase rad, speed range rad/s,
#: agreement rtol)
CASES = {
    "rotor_example": ("rotor_example", {}, 3, 2e-4, 0.5, (10.0, 1000.0), 1e-8),
    "compressor_example": (
        "compressor_example",
        {"layers": "lump"},
        29,
        1e-4,
        0.0,
        (420.0, 1150.0),
        2e-2,
    ),
}


def _speeds(case: str, n: int) -> np.ndarray:
    return np.linspace(*CASES[case][5], n)


# ============================================================================= workers
def worker_ross(args) -> None:
    t0 = time.perf_counter()
    rs = C.quiet_ross()
    t_import = time.perf_counter() - t0
    factory, _, node, mag, phase, _, _ = CASES[args.case]
    t0 = time.perf_counter()
    rotor = getattr(rs, factory)()
    t_build = time.perf_counter() - t0
    speeds = _speeds(args.case, args.n_speeds)
    C.reset_peak_rss()
    base = C.rss_bytes()
    times, z = [], None
    for i in range(args.repeats):
        rotor._run_freq_response.cache_clear()
        t0 = time.perf_counter()
        res = rotor.run_unbalance_response(node, mag, phase, frequency=speeds)
        times.append(time.perf_counter() - t0)
        if i == 0:
            z = np.array(res.forced_resp[6 * node : 6 * node + 2].T)
        del res
    peak = C.peak_rss_bytes() - base
    rotor._run_freq_response.cache_clear()
    np.save(args.out, z)
    C.emit(
        {
            "import_s": t_import,
            "build_s": t_build,
            "times": times,
            "peak_bytes": peak,
            "ndof": int(rotor.ndof),
        }
    )


def worker_jax(args) -> None:
    t0 = time.perf_counter()
    import jaxrotor as jr

    t_import = time.perf_counter() - t0
    with open(args.model, "rb") as f:
        system = pickle.load(f)
    _, _, node, mag, phase, _, _ = CASES[args.case]
    unb = [jr.Unbalance("rotor", node, mag, phase)]
    speeds = _speeds(args.case, args.n_speeds)

    solver = []

    def call(s, which="auto"):
        resp = jr.unbalance_response(system, unb, s, solver=which)
        solver.append(resp.solver)
        return np.asarray(resp.complex_amplitudes("rotor", node))[:, 0]

    C.reset_peak_rss()
    base = C.rss_bytes()
    t0 = time.perf_counter()
    z = call(speeds)
    first = time.perf_counter() - t0
    peak_first = C.peak_rss_bytes() - base
    C.reset_peak_rss()
    base = C.rss_bytes()
    warm = []
    for i in range(args.repeats):
        s = speeds * (1.0 + 1e-13 * (i + 1))  # new values, same shapes
        t0 = time.perf_counter()
        call(s)
        warm.append(time.perf_counter() - t0)
    peak_warm = C.peak_rss_bytes() - base
    # the dense LU path in the same process, for the block / dense ratio (compiled first)
    zd = call(speeds, "dense")
    dense_warm = []
    for i in range(max(2, args.repeats // 2)):
        s = speeds * (1.0 + 1e-13 * (i + 1))
        t0 = time.perf_counter()
        call(s, "dense")
        dense_warm.append(time.perf_counter() - t0)
    np.save(args.out, z)
    C.emit(
        {
            "import_s": t_import,
            "first": first,
            "warm": warm,
            "solver": solver[0],
            "dense_warm": dense_warm,
            "block_vs_dense": float(np.max(np.abs(z - zd)) / np.max(np.abs(zd))),
            "n_dof": int(system.n_dof),
            "peak_first_bytes": peak_first,
            "peak_warm_bytes": peak_warm,
        }
    )


def _rcm_band(pattern: np.ndarray) -> tuple[np.ndarray, int, int]:
    """Reverse Cuthill-McKee permutation of a sparsity pattern and its lower/upper bandwidth."""
    import scipy.sparse
    import scipy.sparse.csgraph

    perm = scipy.sparse.csgraph.reverse_cuthill_mckee(
        scipy.sparse.csr_matrix(pattern), symmetric_mode=True
    )
    i, j = np.nonzero(pattern[np.ix_(perm, perm)])
    return perm, int(np.max(i - j)), int(np.max(j - i))


def worker_raw(args) -> None:
    """jaxrotor's sweep vs raw solves of the same precomputed dynamic stiffness matrices."""
    import jax
    import jax.numpy as jnp
    import scipy.linalg

    import jaxrotor as jr
    from jaxrotor import blocktri
    from jaxrotor.analysis import harmonic

    if args.case == "turbo_chiller":
        from jaxrotor.examples import turbo_chiller

        model = turbo_chiller.build()
        system, unb = model.system, list(model.unbalances)
        speeds = np.linspace(*model.speed_range, args.n_speeds)
    else:
        with open(args.model, "rb") as f:
            system = pickle.load(f)
        _, _, node, mag, phase, _, _ = CASES[args.case]
        unb = [jr.Unbalance("rotor", node, mag, phase)]
        speeds = _speeds(args.case, args.n_speeds)
    n_dof, ratios = system.n_dof, np.abs(np.asarray(system.speed_ratios()))
    layout = blocktri.block_layout(system)
    forces = np.asarray(harmonic.force_vectors(system, unb))  # (n_h, n_dof), per unit w^2
    n_h = len(ratios)
    # D and the right-hand sides for every (speed, harmonic), not timed.
    d = np.empty((len(speeds), n_h, n_dof, n_dof), dtype=complex)
    pattern = np.zeros((n_dof, n_dof), dtype=bool)
    for i, s in enumerate(speeds):
        m = jr.assemble(system, float(s))
        mm, kk, cg = (np.asarray(x) for x in (m.M, m.K, m.C + m.G))
        pattern |= (mm != 0) | (kk != 0) | (cg != 0)
        for k, r in enumerate(ratios):
            w = r * s
            d[i, k] = kk - w**2 * mm + 1j * w * cg
    rhs = (ratios[None, :, None] * speeds[:, None, None]) ** 2 * forces[None]
    d_flat = d.reshape(-1, n_dof, n_dof)
    rhs_flat = rhs.reshape(-1, n_dof)
    perm, lo, up = _rcm_band(pattern)
    rows, cols = np.nonzero(np.abs(np.arange(n_dof)[:, None] - np.arange(n_dof)) <= max(lo, up))
    keep = (rows - cols <= lo) & (cols - rows <= up)
    rows, cols = rows[keep], cols[keep]
    ab_sp = np.zeros((d_flat.shape[0], lo + up + 1, n_dof), dtype=complex)
    for b in range(d_flat.shape[0]):
        dp = d_flat[b][np.ix_(perm, perm)]
        ab_sp[b, up + rows - cols, cols] = dp[rows, cols]  # scipy's solve_banded layout
    rhs_p = rhs_flat[:, perm]
    inv_perm = np.argsort(perm)

    solve = jax.jit(jnp.linalg.solve)
    d_dev, rhs_dev = jnp.asarray(d_flat), jnp.asarray(rhs_flat[..., None])

    def t_jaxrotor(s=speeds):
        return np.asarray(jr.unbalance_response(system, unb, s).amplitudes)

    def t_jaxrotor_dense(s=speeds):
        return np.asarray(jr.unbalance_response(system, unb, s, solver="dense").amplitudes)

    def t_raw():
        return np.asarray(solve(d_dev, rhs_dev))[..., 0]

    def t_numpy():
        return np.stack([np.linalg.solve(d_flat[b], rhs_flat[b]) for b in range(len(d_flat))])

    def t_banded():
        out = np.stack(
            [
                scipy.linalg.solve_banded((lo, up), ab_sp[b], rhs_p[b], check_finite=False)
                for b in range(len(d_flat))
            ]
        )
        return out[:, inv_perm]

    methods = {
        "jaxrotor": t_jaxrotor,
        "jaxrotor_dense": t_jaxrotor_dense,
        "raw": t_raw,
        "numpy": t_numpy,
        "banded": t_banded,
    }
    ref = t_numpy().reshape(len(speeds), n_h, n_dof)
    agree = {}
    for name, fn in methods.items():  # warm-up (compilation) and agreement
        z = fn().reshape(len(speeds), n_h, n_dof)
        agree[name] = float(np.max(np.abs(z - ref).max(-1) / np.abs(ref).max(-1)))
    times = {name: [] for name in methods}
    for rep in range(args.repeats):
        for name, fn in methods.items():
            t0 = time.perf_counter()
            fn() if not name.startswith("jaxrotor") else fn(speeds * (1.0 + 1e-13 * (rep + 1)))
            times[name].append(time.perf_counter() - t0)
    C.emit(
        {
            "case": args.case,
            "n_dof": n_dof,
            "n_h": n_h,
            "n_speeds": len(speeds),
            "band": [lo, up],
            "times": times,
            "agree": agree,
            "solver": harmonic.choose_solver(system),
            "block": [layout.block, layout.n_blocks],
            "batch": harmonic.default_batch_size(n_dof, n_h, layout=layout),
            "batch_dense": harmonic.default_batch_size(n_dof, n_h),
            "jax": jax.__version__,
        }
    )


def worker_blas(args) -> None:
    """LU + inverse of a 336 x 336 complex matrix (ROSS's per-speed kernel), median time."""
    import scipy.linalg

    rng = np.random.default_rng(0)
    a = rng.standard_normal((336, 336)) + 1j * rng.standard_normal((336, 336))
    eye = np.eye(336)
    ts = []
    for _ in range(40):
        t0 = time.perf_counter()
        scipy.linalg.lu_solve(scipy.linalg.lu_factor(a), eye)
        ts.append(time.perf_counter() - t0)
    C.emit({"threads": os.environ.get("OPENBLAS_NUM_THREADS"), "median": C.median(ts)})


# ============================================================================= parent
def _worker(kind: str, **kw) -> dict:
    args = [SCRIPT, "--worker", kind]
    for k, v in kw.items():
        if k != "env":
            args += [f"--{k.replace('_', '-')}", str(v)]
    return C.run_worker(args, env=kw.get("env"), timeout=1200)


def _agreement(z: np.ndarray, ref: np.ndarray) -> float:
    """Largest difference per speed, relative to the larger of |x|, |y| of the reference."""
    return float(np.max(np.abs(z - ref).max(-1) / np.abs(ref).max(-1)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200 speeds, fewer repeats; no write")
    ap.add_argument("--no-write", action="store_true", help="do not update RESULTS.md")
    ap.add_argument("--json", help="write a machine-readable summary here (for run_all.py)")
    ap.add_argument("--worker", choices=["ross", "jax", "raw", "blas"], help=argparse.SUPPRESS)
    ap.add_argument("--case", help=argparse.SUPPRESS)
    ap.add_argument("--n-speeds", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3, help=argparse.SUPPRESS)
    ap.add_argument("--model", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        {"ross": worker_ross, "jax": worker_jax, "raw": worker_raw, "blas": worker_blas}[
            args.worker
        ](args)
        return

    if C.version("ross-rotordynamics") == "not installed":
        print(
            "bench_ross: ROSS is not installed (pip install 'ross-rotordynamics==2.3.0' "
            "'plotly<7', or the project's [test] extra); skipped."
        )
        return
    n = 200 if args.quick else args.n_speeds
    write = not (args.quick or args.no_write)
    info = C.machine()
    load_start = C.load_average()
    t_start = time.perf_counter()
    print(
        f"bench_ross: {n} speeds; {info['cpu']}, {info['cores']} cores, load {load_start}",
        flush=True,
    )

    # Models: from_ross in this process (timed once), pickled for the fresh jax workers.
    rs = C.quiet_ross()
    from jaxrotor.io.ross import from_ross

    tmp = Path(tempfile.mkdtemp(prefix="bench_ross_"))
    convert = {}
    for case, (factory, opts, *_rest) in CASES.items():
        rotor = getattr(rs, factory)()
        t0 = time.perf_counter()
        model = from_ross(rotor, **opts)
        convert[case] = time.perf_counter() - t0
        with open(tmp / f"{case}.pkl", "wb") as f:
            pickle.dump(model.system, f)

    blas = {t: _worker("blas", env={"OPENBLAS_NUM_THREADS": t})["median"] for t in ("1", "2")}
    print(
        f"ROSS kernel (LU + inverse, 336 complex): 1 thread {blas['1'] * 1e3:.1f} ms, "
        f"2 threads {blas['2'] * 1e3:.1f} ms",
        flush=True,
    )

    # ROSS gets whichever OpenBLAS thread count ran its per-speed kernel faster in this run
    ross_threads = min(blas, key=blas.get)
    results = {}
    for case in CASES:
        heavy = case == "compressor_example"
        ross_rep = (1 if args.quick else 3) if heavy else (2 if args.quick else 5)
        jax_fresh, jax_rep = (1, 2) if args.quick else (3, 4)
        rout = tmp / f"{case}_ross.npy"
        ross = _worker(
            "ross",
            case=case,
            n_speeds=n,
            repeats=ross_rep,
            out=rout,
            env={"OPENBLAS_NUM_THREADS": ross_threads},
        )
        print(f"{case}: ROSS {[round(t, 2) for t in ross['times']]} s", flush=True)
        jaxs = []
        for i in range(jax_fresh):
            jout = tmp / f"{case}_jax{i}.npy"
            jaxs.append(
                _worker(
                    "jax",
                    case=case,
                    n_speeds=n,
                    repeats=jax_rep,
                    model=tmp / f"{case}.pkl",
                    out=jout,
                )
            )
            print(
                f"{case}: jaxrotor first {jaxs[-1]['first']:.2f} s, warm "
                f"{[round(t, 3) for t in jaxs[-1]['warm']]} s",
                flush=True,
            )
        cache = tmp / f"{case}_xla_cache"  # jaxrotor's persistent compilation cache: fill, hit
        cache_env = {"JAXROTOR_CACHE_DIR": str(cache)}
        cached = [
            _worker(
                "jax",
                case=case,
                n_speeds=n,
                repeats=0,
                model=tmp / f"{case}.pkl",
                out=tmp / f"{case}_cache{i}.npy",
                env=cache_env,
            )["first"]
            for i in range(2)
        ]
        print(
            f"{case}: jaxrotor first with a persistent compilation cache: empty "
            f"{cached[0]:.2f} s, filled {cached[1]:.2f} s",
            flush=True,
        )
        z_ross = np.load(rout)
        agree = max(
            _agreement(np.load(tmp / f"{case}_jax{i}.npy"), z_ross) for i in range(jax_fresh)
        )
        rtol = CASES[case][6]
        if not agree <= rtol:
            raise SystemExit(f"{case}: jaxrotor and ROSS disagree: {agree:.2e} > {rtol:.0e}")
        ross_first, ross_warm = ross["times"][0], ross["times"][1:] or ross["times"][:1]
        results[case] = {
            "n_speeds": n,
            "ross_ndof": ross["ndof"],
            "jax_ndof": jaxs[0]["n_dof"],
            "ross_first": ross_first,
            "ross_warm": C.median(ross_warm),
            "ross_times": ross["times"],
            "ross_peak_bytes": ross["peak_bytes"],
            "jax_first": C.median([j["first"] for j in jaxs]),
            "jax_first_all": [j["first"] for j in jaxs],
            "jax_warm": C.median([t for j in jaxs for t in j["warm"]]),
            "jax_warm_all": [t for j in jaxs for t in j["warm"]],
            "jax_peak_first_bytes": max(j["peak_first_bytes"] for j in jaxs),
            "jax_peak_warm_bytes": max(j["peak_warm_bytes"] for j in jaxs),
            "from_ross_s": convert[case],
            "agreement": agree,
            "rtol": rtol,
            "jax_first_cache_cold": cached[0],
            "jax_first_cache_hit": cached[1],
            "jax_solver": jaxs[0]["solver"],
            "jax_dense_warm": C.median([t for j in jaxs for t in j["dense_warm"]]),
            "block_vs_dense": max(j["block_vs_dense"] for j in jaxs),
        }
        r = results[case]
        r["speedup_warm"] = r["ross_warm"] / r["jax_warm"]
        r["speedup_first"] = r["ross_first"] / r["jax_first"]
        r["speedup_first_cached"] = r["ross_first"] / r["jax_first_cache_hit"]
        print(
            f"{case}: warm {r['speedup_warm']:.1f}x, first {r['speedup_first']:.2f}x, "
            f"agreement {agree:.1e}",
            flush=True,
        )

    raw = {}
    for case in ("compressor_example", "turbo_chiller"):
        raw[case] = _worker(
            "raw",
            case=case,
            n_speeds=n,
            repeats=2 if args.quick else 3,
            model=tmp / "compressor_example.pkl",
        )
        t = {k: C.median(v) for k, v in raw[case]["times"].items()}
        print(
            f"raw {case}: "
            + ", ".join(f"{k} {v:.3f} s" for k, v in t.items())
            + f"; agreement {raw[case]['agree']}",
            flush=True,
        )
        bad = {k: v for k, v in raw[case]["agree"].items() if not v <= 1e-10}
        if bad:
            raise SystemExit(f"raw {case}: solves disagree: {bad}")

    elapsed = time.perf_counter() - t_start
    summary = {
        "results": results,
        "raw": raw,
        "blas": blas,
        "ross_threads": ross_threads,
        "machine": info,
        "load_start": load_start,
        "load_end": C.load_average(),
        "elapsed_s": elapsed,
    }
    text = report(summary)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1))
    if write:
        C.write_section(HEADING, text)
        print(f"wrote the section '{HEADING}' of {C.RESULTS}")


def _fmt(t: float) -> str:
    return f"{t:.3f}" if t < 10 else f"{t:.1f}"


def report(s: dict) -> str:
    res, raw, info = s["results"], s["raw"], s["machine"]
    n = next(iter(res.values()))["n_speeds"]
    rows = []
    for case, r in res.items():
        rows.append(
            [
                f"`{case}` ({r['ross_ndof']} / {r['jax_ndof']} DOFs)",
                r["jax_solver"],
                _fmt(r["ross_first"]),
                _fmt(r["ross_warm"]),
                _fmt(r["jax_first"]),
                _fmt(r["jax_warm"]),
                f"**{r['speedup_first']:.2f}x**",
                f"**{r['speedup_warm']:.0f}x**",
                f"{_fmt(r['jax_first_cache_hit'])} ({r['speedup_first_cached']:.0f}x)",
                f"{_fmt(r['jax_dense_warm'])} ({r['ross_warm'] / r['jax_dense_warm']:.0f}x)",
                f"{r['agreement']:.1e} ({r['rtol']:.0e})",
            ]
        )
    t1 = C.table(
        [
            "model (ROSS / jaxrotor DOFs)",
            "jaxrotor solver",
            "ROSS first (s)",
            "ROSS warm (s)",
            "jaxrotor first (s)",
            "jaxrotor warm (s)",
            "first: ROSS / jaxrotor",
            "warm: ROSS / jaxrotor",
            "jaxrotor first, XLA cache hit (s) (ROSS / it)",
            "jaxrotor warm, dense LU (s) (ROSS / it)",
            "agreement (rtol)",
        ],
        rows,
    )
    comp = res["compressor_example"]
    met_w = comp["speedup_warm"] >= 100
    met_f = comp["speedup_first"] >= 10
    mib = lambda b: f"{b / 2**20:.0f}"  # noqa: E731
    mem_rows = [
        [
            f"`{c}`",
            mib(r["ross_peak_bytes"]),
            mib(3 * 16 * r["ross_ndof"] ** 2 * r["n_speeds"]),
            mib(r["jax_peak_first_bytes"]),
            mib(r["jax_peak_warm_bytes"]),
        ]
        for c, r in res.items()
    ]
    t_mem = C.table(
        [
            "model",
            "ROSS peak (MiB)",
            "ROSS 3 x 16 ndof^2 x speeds (MiB)",
            "jaxrotor first call peak (MiB)",
            "jaxrotor warm peak (MiB)",
        ],
        mem_rows,
    )
    raw_rows = []
    for case, r in raw.items():
        t = {k: C.median(v) for k, v in r["times"].items()}
        times = r["times"]
        per_rep = [a / b for a, b in zip(times["jaxrotor_dense"], times["raw"], strict=True)]
        raw_rows.append(
            [
                f"`{case}` ({r['n_dof']} DOFs x {r['n_h']} harm.; blocks {r['block'][1]} x "
                f"{r['block'][0]})",
                _fmt(t["jaxrotor_dense"]),
                _fmt(t["raw"]),
                f"**{t['jaxrotor_dense'] / t['raw']:.2f}** ({min(per_rep):.2f}-{max(per_rep):.2f})",
                _fmt(t["numpy"]),
                f"{_fmt(t['banded'])} (band {r['band'][0]}/{r['band'][1]})",
                f"{_fmt(t['jaxrotor'])} ({r['solver']})",
                f"**{t['raw'] / t['jaxrotor']:.0f}x**",
                f"{t['banded'] / t['jaxrotor']:.2f}",
                f"{max(r['agree'].values()):.0e}",
            ]
        )
    t2 = C.table(
        [
            "model",
            "jaxrotor sweep, dense LU (s)",
            "raw jit(jnp.linalg.solve) (s)",
            "jaxrotor dense / raw (per-repeat range)",
            "numpy loop (s)",
            "banded LAPACK loop (s)",
            "jaxrotor sweep, default solver (s)",
            "raw / jaxrotor default",
            "banded LAPACK / jaxrotor default",
            "agreement",
        ],
        raw_rows,
    )
    rraw = raw["compressor_example"]
    med = lambda r, k: C.median(r["times"][k])  # noqa: E731
    comp_ratio = med(rraw, "jaxrotor_dense") / med(rraw, "raw")
    tc = raw["turbo_chiller"]
    tc_ratio = med(tc, "jaxrotor_dense") / med(tc, "raw")
    verdict = lambda ok: "met" if ok else "**not met**"  # noqa: E731
    lines = [
        HEADING,
        "",
        f"`benchmarks/bench_ross.py`, {C.now()}; {n} speeds; total runtime "
        f"{s['elapsed_s'] / 60:.1f} min. {C.machine_line(info)} Load average "
        f"{s['load_start']} at the start, {s['load_end']} at the end.",
        "",
        "Unbalance response over the speed grid, medians (ROSS: first call in a fresh process, "
        f"warm = the median of {len(comp['ross_times']) - 1 or 1} further call(s) on the "
        f"compressor and {len(res['rotor_example']['ross_times']) - 1} on rotor_example, each "
        "after clearing ROSS's lru_cache; jaxrotor: first call in each of "
        f"{len(comp['jax_first_all'])} fresh processes, {len(comp['jax_warm_all'])} warm calls). "
        "Agreement: largest per-speed difference of the complex [x, y] response at the "
        "unbalance node, relative to the larger component (required rtol in brackets).",
        "",
        t1,
        "",
        f"Targets (compressor): warm >= 100x faster than ROSS: {verdict(met_w)} "
        f"({comp['speedup_warm']:.0f}x); first call >= 10x: {verdict(met_f)} "
        f"({comp['speedup_first']:.2f}x; of jaxrotor's first call, "
        f"{comp['jax_first'] - comp['jax_warm']:.1f} s is tracing and XLA compilation). With "
        "jaxrotor's persistent compilation cache (on by default, `JAXROTOR_CACHE_DIR`, filled "
        "by an earlier process) a fresh process's first call skips the XLA compilation: "
        f"{comp['speedup_first_cached']:.0f}x (last column). "
        f"`from_ross` took {comp['from_ross_s']:.2f} s "
        f"(compressor) and {res['rotor_example']['from_ross_s']:.2f} s (rotor_example), once per "
        f"model. ROSS's per-speed kernel (LU + inverse of a 336 x 336 complex matrix) took "
        f"{s['blas']['1'] * 1e3:.1f} ms with 1 OpenBLAS thread and {s['blas']['2'] * 1e3:.1f} ms "
        f"with 2 in this run, so ROSS ran with {s['ross_threads']} (the faster). Runs (s): "
        + "; ".join(
            f"{c}: ROSS {', '.join(_fmt(t) for t in r['ross_times'])}, jaxrotor first "
            f"{', '.join(_fmt(t) for t in r['jax_first_all'])}, warm "
            f"{', '.join(_fmt(t) for t in r['jax_warm_all'])}"
            for c, r in res.items()
        )
        + ".",
        "",
        "Memory (peak resident set above the process's level before the call; VmHWM). ROSS "
        "stores the full transfer matrix for every speed three times (displacement, velocity, "
        "acceleration), `3 x 16 ndof^2 x speeds` bytes; jaxrotor keeps `speeds x n_dof` "
        "amplitudes plus one batch of matrices:",
        "",
        t_mem,
        "",
        "Against a raw batched dense solve of the same matrices (D precomputed with numpy for "
        "every speed and harmonic; timings interleaved, medians of "
        f"{len(rraw['times']['raw'])}; agreement of all four to the numpy solve, relative per "
        "speed and harmonic):",
        "",
        t2,
        "",
        f"Target jaxrotor within 1.3x of the raw solve (the same dense LU algorithm, so the "
        f"ratio is what assembly and bookkeeping cost): {verdict(comp_ratio <= 1.3)} on the "
        f"compressor ({comp_ratio:.2f}x), {verdict(tc_ratio <= 1.3)} on the turbo-chiller "
        f"({tc_ratio:.2f}x). jaxrotor's time includes, per speed, assembly (bearing "
        "interpolation, gyroscopics), the error estimate and the host-side singularity check; "
        "the raw solve gets its matrices for free, in one (n_speeds x n_h) batch (jaxrotor's "
        f"dense path: lax.map over batches of {rraw['batch_dense']} speeds on the compressor, "
        f"{tc['batch_dense']} on the turbo-chiller). The default solver (`solver='auto'`) is "
        "the block-tridiagonal LU of `jaxrotor.blocktri` on both models (blocks of "
        f"{rraw['block'][0]} DOFs on the compressor, {tc['block'][0]} on the geared "
        "turbo-chiller, whose gear mesh puts two nodes in a block): it does the same "
        "assembly, refines each solve once, checks its backward error and runs the same error "
        "estimate, and is "
        f"{med(rraw, 'raw') / med(rraw, 'jaxrotor'):.0f}x (compressor) and "
        f"{med(tc, 'raw') / med(tc, 'jaxrotor'):.0f}x (turbo-chiller) faster than the raw "
        "dense solve that gets its matrices for free. The banded LAPACK column "
        "(`scipy.linalg.solve_banded` after reverse Cuthill-McKee, a per-speed Python loop "
        "over precomputed matrices, no error estimate) is the structured floor of a loop that "
        "gets its matrices for free.",
        "",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
