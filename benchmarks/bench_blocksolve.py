"""The structured solve against its floor: small-block kernel variants side by side, the banded
LAPACK loop, and the fraction of the arithmetic floor.

Models: ROSS's ``compressor_example`` (``from_ross(..., layers="lump")``: 280 DOFs, 56 blocks of
5) and ``jaxrotor.examples.turbo_chiller`` (180 DOFs, 2 harmonics, 32 blocks of 10), 1000 speeds
each. In ONE process, interleaved per repeat, medians:

1. The block factorisation alone (``jaxrotor.solve.blocktri.factor`` under ``vmap`` over one
   sweep batch of speeds, random well-conditioned blocks of the model's size), with the
   small-block inverse done four ways:

   * ``lapack``: the library's (``lu_factor`` + ``lu_solve`` against the identity; XLA's CPU
     backend issues LAPACK calls per block and speed);
   * ``gauss-jordan``: unrolled Gauss-Jordan elimination with partial pivoting (LAPACK's pivot
     choice) in whole-batch elementwise operations, no LAPACK call;
   * ``real pairs``: the same with complex numbers as pairs of real arrays (the products, the
     Schur complements and the inverse);
   * ``batch innermost``: the same Gauss-Jordan with the speed batch moved to the innermost axis
     (``jax.custom_batching.custom_vmap`` on the factorisation, so that every elementwise loop
     runs over the batch).

2. The whole compiled sweep (``harmonic.response_sweep``: assembly, block LU, refinement, error
   estimate, status) with the library's factorisation and with the Gauss-Jordan one; the public
   ``jr.unbalance_response`` warm; the banded LAPACK loop (``scipy.linalg.solve_banded`` per
   speed and harmonic on precomputed matrices after reverse Cuthill-McKee, as ``bench_ross.py``;
   no assembly, no error estimate); and ``jr.unbalance_response``'s first call after
   ``jax.clear_caches()`` with the persistent compilation cache off (``JAXROTOR_CACHE=0``).

The arithmetic floor: the real flops of the block algorithm (per block and harmonic: ``W = S^-1
U`` and ``S = A - L W``, b^3 complex multiply-adds each, the inverse 2 b^3, the solves with 1 +
3 right-hand sides 3 b^2 each and 3 block matvecs; 8 real flops per complex multiply-add)
against the machine's measured float64 throughput (``numpy`` matmul 2000 x 2000, OpenBLAS, all
threads: a near-peak FMA rate).

Writes the section "## The structured solve (`bench_blocksolve.py`)" of RESULTS.md.
Run: ``python benchmarks/bench_blocksolve.py [--repeats 5] [--n-speeds 1000] [--no-write]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ["JAXROTOR_CACHE"] = "0"  # first calls compile (no persistent cache)
sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402
import numpy as np  # noqa: E402

HEADING = "## The structured solve (`bench_blocksolve.py`)"


# ----------------------------------------------------------------- the variants tried
def _cabs1(z):
    import jax.numpy as jnp

    return jnp.abs(z.real) + jnp.abs(z.imag)


def gj_inverse(s):
    """(s^-1, |pivots|) of one (b, b) block: Gauss-Jordan, partial pivoting, whole rows."""
    import jax.numpy as jnp

    b = s.shape[-1]
    rows = np.arange(b)
    aug = jnp.concatenate([s, jnp.eye(b, dtype=s.dtype)], axis=-1)
    piv = []
    for k in range(b):
        at_p = (rows == jnp.argmax(jnp.where(rows >= k, _cabs1(aug[:, k]), -1.0)))[:, None]
        row_p = jnp.sum(jnp.where(at_p, aug, 0.0), axis=0)
        row_k = aug[k]
        piv.append(row_p[k])
        aug = jnp.where(at_p, row_k[None, :], aug)
        prow = row_p / row_p[k]
        col = jnp.where(rows == k, 0.0, aug[:, k])
        aug = aug - col[:, None] * prow[None, :]
        aug = jnp.where((rows == k)[:, None], prow[None, :], aug)
    return aug[:, b:], jnp.abs(jnp.stack(piv))


def _factor_with(inverse, t):
    """``blocktri.factor`` with another small-block inverse."""
    import jax.numpy as jnp
    from jax import lax

    from jaxrotor.solve import blocktri

    t = lax.stop_gradient(t)
    upper_prev = jnp.concatenate([jnp.zeros_like(t[:1, 2]), t[:-1, 2]])

    def step(sinv_prev, xs):
        a, low, up = xs
        w = blocktri._mm(sinv_prev, up)
        sinv, d = inverse(a - blocktri._mm(low, w))
        return sinv, (sinv, w, jnp.min(d), jnp.max(d))

    _, (sinv, w, dmin, dmax) = lax.scan(
        step, jnp.zeros_like(t[0, 1]), (t[:, 1], t[:, 0], upper_prev)
    )
    return blocktri.Factors(sinv, w, t[:, 0], jnp.min(dmin), jnp.max(dmax))


def factor_gj(t):
    return _factor_with(gj_inverse, t)


def factor_pairs(t):
    """Gauss-Jordan factorisation with complex numbers as (real, imaginary) array pairs."""
    import jax.numpy as jnp
    from jax import lax

    from jaxrotor.solve import blocktri

    def mm(a, x):
        return jnp.sum(a[..., :, :, None] * x[..., None, :, :], axis=-2)

    def cmm(ar, ai, br, bi):
        return mm(ar, br) - mm(ai, bi), mm(ar, bi) + mm(ai, br)

    def inverse(sr, si):
        b = sr.shape[-1]
        rows = np.arange(b)
        ar = jnp.concatenate([sr, jnp.eye(b)], axis=-1)
        ai = jnp.concatenate([si, jnp.zeros((b, b))], axis=-1)
        piv = []
        for k in range(b):
            mag = jnp.where(rows >= k, jnp.abs(ar[:, k]) + jnp.abs(ai[:, k]), -1.0)
            sel = (rows == jnp.argmax(mag))[:, None]
            pr = jnp.sum(jnp.where(sel, ar, 0.0), axis=0)
            pi = jnp.sum(jnp.where(sel, ai, 0.0), axis=0)
            kr, ki = ar[k], ai[k]
            vr, vi = pr[k], pi[k]
            den = vr * vr + vi * vi
            piv.append(jnp.sqrt(den))
            ar, ai = jnp.where(sel, kr[None], ar), jnp.where(sel, ki[None], ai)
            ir, ii = vr / den, -vi / den
            qr, qi = pr * ir - pi * ii, pr * ii + pi * ir
            cr = jnp.where(rows == k, 0.0, ar[:, k])
            ci = jnp.where(rows == k, 0.0, ai[:, k])
            ar = ar - (cr[:, None] * qr[None] - ci[:, None] * qi[None])
            ai = ai - (cr[:, None] * qi[None] + ci[:, None] * qr[None])
            selk = (rows == k)[:, None]
            ar, ai = jnp.where(selk, qr[None], ar), jnp.where(selk, qi[None], ai)
        return ar[:, b:], ai[:, b:], jnp.stack(piv)

    t = lax.stop_gradient(t)
    upper_prev = jnp.concatenate([jnp.zeros_like(t[:1, 2]), t[:-1, 2]])

    def step(carry, xs):
        spr, spi = carry
        a, low, up = xs
        wr, wi = cmm(spr, spi, up.real, up.imag)
        lwr, lwi = cmm(low.real, low.imag, wr, wi)
        ir, ii, d = inverse(a.real - lwr, a.imag - lwi)
        return (ir, ii), (lax.complex(ir, ii), lax.complex(wr, wi), jnp.min(d), jnp.max(d))

    z = jnp.zeros(t.shape[-2:])
    _, (sinv, w, dmin, dmax) = lax.scan(step, (z, z), (t[:, 1], t[:, 0], upper_prev))
    return blocktri.Factors(sinv, w, t[:, 0], jnp.min(dmin), jnp.max(dmax))


def factor_batch_innermost():
    """The Gauss-Jordan factorisation with the vmapped speed batch as the innermost axis."""
    import jax.numpy as jnp
    from jax import lax
    from jax.custom_batching import custom_vmap

    from jaxrotor.solve import blocktri

    def inverse(s):  # (b, b, B)
        b = s.shape[0]
        rows = np.arange(b)
        eye = jnp.broadcast_to(jnp.eye(b, dtype=s.dtype)[:, :, None], s.shape)
        aug = jnp.concatenate([s, eye], axis=1)
        piv = []
        for k in range(b):
            mag = jnp.where((rows >= k)[:, None], _cabs1(aug[:, k, :]), -1.0)
            at_p = rows[:, None] == jnp.argmax(mag, axis=0)[None, :]
            row_p = jnp.sum(jnp.where(at_p[:, None, :], aug, 0.0), axis=0)
            row_k = aug[k]
            piv.append(row_p[k])
            aug = jnp.where(at_p[:, None, :], row_k[None], aug)
            prow = row_p / row_p[k][None]
            col = jnp.where((rows == k)[:, None], 0.0, aug[:, k, :])
            aug = aug - col[:, None, :] * prow[None]
            aug = jnp.where((rows == k)[:, None, None], prow[None], aug)
        return aug[:, b:, :], jnp.abs(jnp.stack(piv))

    def mm(a, x):
        return jnp.sum(a[:, :, None, :] * x[None, :, :, :], axis=1)

    def batched(t):  # (nb, 3, b, b, B)
        upper_prev = jnp.concatenate([jnp.zeros_like(t[:1, 2]), t[:-1, 2]])

        def step(sinv_prev, xs):
            a, low, up = xs
            w = mm(sinv_prev, up)
            sinv, d = inverse(a - mm(low, w))
            return sinv, (sinv, w, jnp.min(d, axis=0), jnp.max(d, axis=0))

        _, (sinv, w, dmin, dmax) = lax.scan(
            step, jnp.zeros_like(t[0, 1]), (t[:, 1], t[:, 0], upper_prev)
        )
        return sinv, w, jnp.min(dmin, axis=0), jnp.max(dmax, axis=0)

    @custom_vmap
    def fac(t):
        return factor_gj(t)

    @fac.def_vmap
    def rule(axis_size, in_batched, t):
        if not in_batched[0]:
            return factor_gj(t), blocktri.Factors(*(False,) * 5)
        sinv, w, pmin, pmax = batched(jnp.moveaxis(t, 0, -1))
        out = blocktri.Factors(
            jnp.moveaxis(sinv, -1, 0), jnp.moveaxis(w, -1, 0), t[:, :, 0], pmin, pmax
        )
        return out, blocktri.Factors(*(True,) * 5)

    return lambda t: fac(lax.stop_gradient(t))


def models(n_speeds: int):
    import bench_monte_carlo

    import jaxrotor as jr
    from jaxrotor.examples import turbo_chiller

    comp = bench_monte_carlo.compressor()
    tc = turbo_chiller.build()
    return {
        "compressor_example": (
            comp,
            [jr.Unbalance("rotor", 29, 1e-4, 0.0)],
            np.linspace(420.0, 1150.0, n_speeds),
        ),
        "turbo_chiller": (tc.system, list(tc.unbalances), np.linspace(*tc.speed_range, n_speeds)),
    }


def banded_setup(system, unb, speeds):
    """Banded storage of every (speed, harmonic) D and its right-hand side (not timed)."""
    import scipy.sparse
    import scipy.sparse.csgraph

    import jaxrotor as jr
    from jaxrotor.analysis import harmonic

    n = system.n_dof
    ratios = np.abs(np.asarray(system.speed_ratios()))
    forces = np.asarray(harmonic.force_vectors(system, unb))
    d = np.empty((len(speeds), len(ratios), n, n), dtype=complex)
    pattern = np.zeros((n, n), dtype=bool)
    for i, s in enumerate(speeds):
        m = jr.assemble(system, float(s))
        mm, kk, cg = (np.asarray(x) for x in (m.M, m.K, m.C + m.G))
        pattern |= (mm != 0) | (kk != 0) | (cg != 0)
        for k, r in enumerate(ratios):
            d[i, k] = kk - (r * s) ** 2 * mm + 1j * (r * s) * cg
    rhs = ((ratios[None, :, None] * speeds[:, None, None]) ** 2 * forces[None]).reshape(-1, n)
    d = d.reshape(-1, n, n)
    perm = scipy.sparse.csgraph.reverse_cuthill_mckee(
        scipy.sparse.csr_matrix(pattern), symmetric_mode=True
    )
    i, j = np.nonzero(pattern[np.ix_(perm, perm)])
    lo, up = int(np.max(i - j)), int(np.max(j - i))
    rows, cols = np.nonzero(
        (np.arange(n)[:, None] - np.arange(n) <= lo) & (np.arange(n) - np.arange(n)[:, None] <= up)
    )
    ab = np.zeros((d.shape[0], lo + up + 1, n), dtype=complex)
    for b in range(d.shape[0]):
        ab[b, up + rows - cols, cols] = d[b][np.ix_(perm, perm)][rows, cols]
    return ab, rhs[:, perm], np.argsort(perm), (lo, up)


def flops_per_speed(layout, n_h: int) -> float:
    """Real flops of the block algorithm per speed (module docstring)."""
    b, nb = layout.block, layout.n_blocks
    cmadd = 8.0
    factor = (1 + 1 + 2) * b**3 * cmadd
    solves = 3 * b**2 * (1 + 3) * cmadd + 3 * (3 * b**2) * cmadd + 3 * b**2 * 2.0
    return nb * n_h * (factor + solves)


def machine_flops() -> float:
    a = np.random.default_rng(0).standard_normal((2000, 2000))
    a @ a
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        a @ a
        ts.append(time.perf_counter() - t0)
    return 2 * 2000**3 / float(np.median(ts))


def factor_only(variants, block: int, n_blocks: int, batch: int, repeats: int) -> dict:
    """Median ms of each factorisation variant on one batch of random blocks, interleaved."""
    import jax
    import jax.numpy as jnp

    rng = np.random.default_rng(0)
    shape = (batch, n_blocks, 3, block, block)
    t = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    t = jnp.asarray(t) + 4.0 * jnp.eye(block)  # well conditioned Schur complements
    progs = {v: jax.jit(jax.vmap(lambda x, f=f: f(x).sinv)) for v, f in variants.items()}
    ref = np.asarray(progs["lapack"](t))
    agree = {}
    for v, p in progs.items():
        agree[v] = float(np.max(np.abs(np.asarray(p(t)) - ref)) / np.max(np.abs(ref)))
    times = {v: [] for v in progs}
    for _ in range(repeats):
        for v, p in progs.items():
            t0 = time.perf_counter()
            jax.block_until_ready(p(t))
            times[v].append(time.perf_counter() - t0)
    return {v: 1e3 * C.median(x) for v, x in times.items()}, agree


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--n-speeds", type=int, default=1000)
    ap.add_argument("--first", type=int, default=2, help="first calls (fresh caches)")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()

    import jax
    import jax.numpy as jnp
    import scipy.linalg

    import jaxrotor as jr
    from jaxrotor.analysis import harmonic
    from jaxrotor.solve import blocktri

    info, load0, t_start = C.machine(), C.load_average(), time.perf_counter()
    library = blocktri.factor
    variants = {
        "lapack": library,
        "gauss-jordan": factor_gj,
        "real pairs": factor_pairs,
        "batch innermost": factor_batch_innermost(),
    }
    rows = []
    for name, (system, unb, speeds) in models(args.n_speeds).items():
        layout = blocktri.block_layout(system)
        n_h = len(system.shafts)
        batch = harmonic.bucket_batch(
            len(speeds), harmonic.default_batch_size(system.n_dof, n_h, layout=layout)
        )
        fac_ms, fac_agree = factor_only(
            variants, layout.block, layout.n_blocks, batch, args.repeats
        )
        print(name, "factor only (ms per batch):", fac_ms, fac_agree)
        first = []
        for _ in range(args.first):  # the library's first call, caches cleared
            jax.clear_caches()
            t0 = time.perf_counter()
            np.asarray(jr.unbalance_response(system, unb, speeds).amplitudes)
            first.append(time.perf_counter() - t0)
        sp = jnp.asarray(speeds)
        progs, outs = {}, {}
        for v in ("lapack", "gauss-jordan"):  # one compiled sweep each (read at trace time)
            blocktri.factor = variants[v]
            progs[v] = jax.jit(
                lambda s, u, x, batch=batch: harmonic.response_sweep_unjitted(
                    s, u, x, batch, "block", False, 1e-6
                )
            )
            outs[v] = progs[v](system, unb, sp)
            jax.block_until_ready(outs[v])
        blocktri.factor = library
        za, zb = (np.asarray(outs[v].amplitudes) for v in ("lapack", "gauss-jordan"))
        diff = np.abs(za - zb).max(-1) / np.abs(za).max(-1)
        est = np.maximum(*(np.asarray(outs[v].error_estimate) for v in outs))
        agree, agree_est = float(np.max(diff)), float(np.max(diff / np.maximum(est, 1e-300)))
        ab, rhs_p, inv_perm, (lo, up) = banded_setup(system, unb, speeds)

        def banded(ab=ab, rhs_p=rhs_p, inv_perm=inv_perm, lo=lo, up=up):
            out = [
                scipy.linalg.solve_banded((lo, up), ab[b], rhs_p[b], check_finite=False)
                for b in range(len(ab))
            ]
            return np.stack(out)[:, inv_perm]

        times = {"lapack": [], "gauss-jordan": [], "public": [], "banded": []}
        for rep in range(args.repeats):
            for v in ("lapack", "gauss-jordan"):
                t0 = time.perf_counter()
                jax.block_until_ready(progs[v](system, unb, sp * (1 + 1e-13 * (rep + 1))))
                times[v].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            np.asarray(
                jr.unbalance_response(system, unb, speeds * (1 + 1e-13 * (rep + 1))).amplitudes
            )
            times["public"].append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            banded()
            times["banded"].append(time.perf_counter() - t0)
        rows.append(
            {
                "model": name,
                "n_dof": system.n_dof,
                "n_h": n_h,
                "block": (layout.n_blocks, layout.block),
                "batch": batch,
                "band": (lo, up),
                "med": {k: C.median(v) for k, v in times.items()},
                "times": times,
                "first": C.median(first),
                "first_runs": first,
                "flops": flops_per_speed(layout, n_h) * len(speeds),
                "agree": agree,
                "agree_est": agree_est,
                "factor_ms": fac_ms,
                "factor_agree": fac_agree,
            }
        )
        print(rows[-1])
    peak = machine_flops()
    load1 = C.load_average()
    names = list(variants)
    fac_table = [
        "| model (batch of speeds, blocks) | "
        + " | ".join(f"{v} (ms)" for v in names)
        + " | lapack / best other |",
        "|:---|" + "---:|" * (len(names) + 1),
    ]
    for r in rows:
        f = r["factor_ms"]
        best = min(f[v] for v in names[1:])
        fac_table.append(
            f"| `{r['model']}` ({r['batch']}, {r['block'][0]} x {r['block'][1]}) | "
            + " | ".join(f"{f[v]:.1f}" for v in names)
            + f" | **{f['lapack'] / best:.2f}** |"
        )
    table = [
        "| model | sweep, library LU (s) | sweep, Gauss-Jordan (s) | `unbalance_response` warm "
        "(s) | banded LAPACK loop (s) | banded / jaxrotor | first call (s) | algorithm GFLOP "
        "| fraction of floor |",
        "|:---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        m = r["med"]
        table.append(
            f"| `{r['model']}` ({r['n_dof']} DOFs x {r['n_h']} harm.; blocks "
            f"{r['block'][0]} x {r['block'][1]}) | {m['lapack']:.3f} | {m['gauss-jordan']:.3f} | "
            f"{m['public']:.3f} | {m['banded']:.3f} (band {r['band'][0]}/{r['band'][1]}) | "
            f"**{m['banded'] / m['public']:.2f}** | {r['first']:.2f} | {r['flops'] / 1e9:.3f} | "
            f"{r['flops'] / peak / m['lapack']:.3f} |"
        )
    runs = "; ".join(
        f"{r['model']}: "
        + ", ".join(f"{k} " + " ".join(f"{t:.3f}" for t in v) for k, v in r["times"].items())
        + ", first "
        + " ".join(f"{t:.2f}" for t in r["first_runs"])
        for r in rows
    )
    text = "\n".join(
        [
            HEADING,
            "",
            f"`python benchmarks/bench_blocksolve.py --repeats {args.repeats} --n-speeds "
            f"{args.n_speeds} --first {args.first}`, {C.now()}; total runtime "
            f"{(time.perf_counter() - t_start) / 60:.1f} min. {C.machine_line(info)} Load "
            f"average {load0} at the start, {load1} at the end: measured on a shared machine "
            "loaded by other jobs (load well above its 2 cores), so every absolute time here is "
            "pessimistic; the ratios are between runs interleaved in this one process (medians).",
            "",
            "The block factorisation alone, one sweep batch of speeds (`vmap`), the "
            "small-block inverse four ways (module docstring); median ms per batch:",
            "",
            *fac_table,
            "",
            "Largest difference of each variant's inverses from the library's, relative: "
            + "; ".join(
                f"{r['model']} " + ", ".join(f"{v} {r['factor_agree'][v]:.0e}" for v in names)
                for r in rows
            )
            + ".",
            "",
            "The whole sweep, 1000 speeds:",
            "",
            *table,
            "",
            f"Machine throughput (float64 matmul 2000 x 2000, OpenBLAS, all threads, median of "
            f"5, measured at the end of the run): {peak / 1e9:.1f} GFLOP/s. 'fraction of "
            "floor' = (algorithm flops / that throughput) / the library sweep's time: the share "
            "of the arithmetic peak the whole sweep reaches (its assembly, status and error "
            "estimate are not in the flop count). The library and Gauss-Jordan sweeps agree to "
            + ", ".join(f"{r['agree']:.1e}" for r in rows)
            + " (relative, per speed and harmonic; "
            + ", ".join(f"{r['agree_est']:.2f}" for r in rows)
            + " x the larger of their error estimates).",
            "",
            "Targets of issue 16 (on 2 cores): "
            + "; ".join(
                f"{r['model']} warm <= {lim} s: "
                f"{'met' if r['med']['public'] <= lim else 'not met'} "
                f"({r['med']['public']:.3f} s), "
                f"faster than the banded loop: "
                f"{'yes' if r['med']['public'] < r['med']['banded'] else 'no'}"
                for r, lim in zip(rows, (0.05, 0.25), strict=False)
            )
            + ". "
            + (
                "None of the three kernels without LAPACK calls pays on XLA's CPU backend "
                "(jaxlib 0.10.2): each unrolled column step becomes several small loop "
                "kernels (the pivot search, the row exchange by one-hot selects, the rank-1 "
                "update), each a pass over the batch in memory, which costs more than the "
                "per-matrix LAPACK call it replaces; so the library keeps the LU. What is left "
                "is a fused kernel written outside XLA's elementwise emitter (an XLA FFI "
                "custom call, or Pallas on a GPU)."
                if all(
                    r["factor_ms"]["lapack"] < min(r["factor_ms"][v] for v in names[1:])
                    for r in rows
                )
                else "A kernel without LAPACK calls was faster in this run for at least one "
                "model (table above): worth adopting after a quiet rerun."
            ),
            "",
            f"Runs (s): {runs}.",
            "",
        ]
    )
    print(text)
    if not args.no_write:
        C.write_section(HEADING, text)


if __name__ == "__main__":
    main()
