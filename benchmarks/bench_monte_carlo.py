"""Monte Carlo over parameters on ROSS's compressor: ``sweeps.monte_carlo``, 1000 samples x 1000
speeds, against ROSS 2.3.0's ``ross.stochastic.ST_Rotor`` on a few samples.

Model: ``ross.compressor_example()`` imported with ``from_ross(..., layers="lump")`` (280 DOFs,
speed-table bearings; as ``bench_ross.py``), unbalance 1e-4 kg m at node 29, speeds 420-1150
rad/s. Uncertain parameters, independent uniform factors per sample: each bearing's stiffness
and damping tables +-10 % (one factor per bearing), every disk's mass and inertia +-5 %, the
unbalance magnitude 50-150 %. Output: the maximum orbit radius at node 29 (the unbalance node)
and at the two bearing nodes, mean / 5 / 50 / 95 % and the probability of exceeding a limit.

* jaxrotor: ``monte_carlo(build, samples, speeds, probes, limit=...)``, first call (tracing and
  compilation included) with the full sample count; the time per sample sweep and the samples'
  speed.
* ROSS: ``ST_Rotor`` (ROSS's stochastic rotor: random bearings as ``ST_BearingElement`` with the
  same factors on its coefficient tables) ``.run_unbalance_response`` on ``--ross-samples``
  samples x ``--ross-speeds`` speeds (ROSS loops ``Rotor.run_unbalance_response`` over the
  samples, so its cost is linear in both), scaled to the same samples x speeds for the ratio.
  Disk masses and the unbalance are kept nominal on the ROSS side (its ST_DiskElement is built
  from geometry), which does not change its cost.

Writes the section "## Monte Carlo over parameters (`bench_monte_carlo.py`)" of RESULTS.md
(``--no-write``: print only). Run: ``python benchmarks/bench_monte_carlo.py [--samples 1000]
[--speeds 1000] [--ross-samples 2] [--ross-speeds 100]``.
"""

from __future__ import annotations

import argparse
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

HEADING = "## Monte Carlo over parameters (`bench_monte_carlo.py`)"
NODE, MAG, SPAN = 29, 1e-4, (420.0, 1150.0)


def compressor():
    import bench_ross

    cache = Path(tempfile.gettempdir()) / "bench_gradient_compressor.pkl"
    if cache.exists():
        return pickle.loads(cache.read_bytes())
    from jaxrotor.io.ross import from_ross

    rs = bench_ross._quiet_ross()
    system = from_ross(rs.compressor_example(), layers="lump").system
    cache.write_bytes(pickle.dumps(system))
    return system


def factors(n: int, n_brg: int, n_disk: int, seed: int = 2026) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        "bearings": rng.uniform(0.9, 1.1, (n, n_brg)),
        "disks": rng.uniform(0.95, 1.05, (n, n_disk)),
        "unbalance": rng.uniform(0.5, 1.5, n),
    }


def run_jaxrotor(args) -> dict:
    import jaxrotor as jr
    from jaxrotor.analysis.sweeps import monte_carlo, scale_leaves

    system = compressor()
    unb = [jr.Unbalance("rotor", NODE, MAG, 0.0)]
    n_brg, n_disk = len(system.bearings), len(system.disks)
    speeds = np.linspace(*SPAN, args.speeds)
    probes = [("rotor", NODE)] + [(b.shaft, int(b.node)) for b in system.bearings[:2]]

    def build(s):
        # the coefficients only (".bearings[i]" alone would also scale the speed table)
        f = {f".bearings[{i}].{c}": s["bearings"][i] for i in range(n_brg) for c in "kc"}
        f |= {f".disks[{i}]": s["disks"][i] for i in range(n_disk)}
        return scale_leaves(system, f), scale_leaves(unb, {"[0].magnitude": s["unbalance"]})

    samples = factors(args.samples, n_brg, n_disk)
    nominal = jr.unbalance_response(system, unb, speeds)
    limit = 1.5 * float(np.max(nominal.max_radius("rotor", NODE)))
    marks = []
    t0 = time.perf_counter()
    stats = monte_carlo(
        build,
        samples,
        speeds,
        probes,
        limit=limit,
        sample_chunk=args.chunk,
        progress=lambda done, total: marks.append((done, time.perf_counter() - t0)),
    )
    total = time.perf_counter() - t0
    # the first chunk includes the compilation; the rest is the streaming rate
    (d0, t_first), (d1, t_last) = marks[0], marks[-1]
    rate = (t_last - t_first) / max(d1 - d0, 1)
    return {
        "n_dof": system.n_dof,
        "solver": jr.analysis.harmonic.choose_solver(system),
        "n_bearings": n_brg,
        "n_disks": n_disk,
        "total": total,
        "first_chunk": t_first,
        "per_sample": rate,
        "redone": stats.redone,
        "error": stats.error_estimate,
        "limit": limit,
        "peak_exceedance": [float(x) for x in stats.peak_exceedance],
        "median_peak": float(np.median(stats.peak[:, 0])),
        "p95_peak": float(np.percentile(stats.peak[:, 0], 95)),
    }


def run_ross(args, n_brg: int) -> dict:
    import bench_ross

    rs = bench_ross._quiet_ross()
    import ross.stochastic as srs

    rotor = rs.compressor_example()
    f = factors(args.ross_samples, n_brg, 1)["bearings"]
    st_brgs = []
    coefs = ("kxx", "kyy", "kxy", "kyx", "cxx", "cyy", "cxy", "cyx")
    for i, b in enumerate(rotor.bearing_elements):
        j = min(i, n_brg - 1)
        kw = {c: [np.asarray(getattr(b, c)) * f[s, j] for s in range(len(f))] for c in coefs}
        st_brgs.append(
            srs.ST_BearingElement(
                n=b.n, frequency=b.frequency, tag=b.tag, is_random=list(coefs), **kw
            )
        )
    st_rotor = srs.ST_Rotor(
        rotor.shaft_elements,
        rotor.disk_elements,
        st_brgs,
        point_mass_elements=getattr(rotor, "point_mass_elements", None),
    )
    speeds = np.linspace(*SPAN, args.ross_speeds)
    t0 = time.perf_counter()
    st_rotor.run_unbalance_response(NODE, MAG, 0.0, frequency_range=speeds)
    return {"time": time.perf_counter() - t0, "samples": len(f), "speeds": len(speeds)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--speeds", type=int, default=1000)
    ap.add_argument("--chunk", type=int, default=8)
    ap.add_argument("--ross-samples", type=int, default=2)
    ap.add_argument("--ross-speeds", type=int, default=100)
    ap.add_argument("--no-ross", action="store_true")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args()
    info = C.machine()
    load0 = C.load_average()
    jr_out = run_jaxrotor(args)
    print(jr_out)
    ross_out, ross_err = None, None
    if not args.no_ross:
        try:
            ross_out = run_ross(args, jr_out["n_bearings"])
            print(ross_out)
        except Exception as exc:  # reported, not hidden: the table says why ROSS is missing
            ross_err = f"{type(exc).__name__}: {str(exc)[:200]}"
            print("ROSS stochastic failed:", ross_err)
    load1 = C.load_average()
    n = args.samples * args.speeds
    lines = [
        HEADING,
        "",
        f"`python benchmarks/bench_monte_carlo.py --samples {args.samples} --speeds "
        f"{args.speeds}`, {C.now()}. {C.machine_line(info)} Load average {load0} at the start, "
        f"{load1} at the end (a shared, loaded machine: other jobs ran on the same 2 cores).",
        "",
        f"ROSS's `compressor_example` (`from_ross(..., layers='lump')`, {jr_out['n_dof']} DOFs, "
        f"{jr_out['solver']} solver), {args.samples} samples x {args.speeds} speeds "
        f"({SPAN[0]:.0f}-{SPAN[1]:.0f} rad/s); per sample, uniform factors on each of the "
        f"{jr_out['n_bearings']} bearings' stiffness and damping (+-10 %), the "
        f"{jr_out['n_disks']} disks' mass and inertia (+-5 %) and the unbalance (50-150 %); "
        f"outputs the max orbit radius at 3 probes, mean, percentiles, exceedance of "
        f"{jr_out['limit'] * 1e6:.2f} um (1.5 x the nominal peak).",
        "",
        "| code | samples x speeds | time (s) | per sample sweep (s) | "
        "per (sample, speed) (us) |",
        "|---|---:|---:|---:|---:|",
        f"| jaxrotor `monte_carlo`, total incl. compilation | {args.samples} x {args.speeds} | "
        f"{jr_out['total']:.1f} | {jr_out['total'] / args.samples:.3f} | "
        f"{1e6 * jr_out['total'] / n:.1f} |",
        f"| jaxrotor, streaming (after the first chunk of {args.chunk}) | | | "
        f"{jr_out['per_sample']:.3f} | {1e6 * jr_out['per_sample'] / args.speeds:.1f} |",
    ]
    if ross_out is not None:
        per = ross_out["time"] / (ross_out["samples"] * ross_out["speeds"])
        lines.append(
            f"| ROSS 2.3.0 `ST_Rotor.run_unbalance_response` | {ross_out['samples']} x "
            f"{ross_out['speeds']} | {ross_out['time']:.1f} | {per * args.speeds:.2f} "
            f"(scaled) | {1e6 * per:.0f} |"
        )
    lines += [
        "",
        f"Target: 1000 x 1000 within 60 s on 2 cores: "
        f"{'met' if jr_out['total'] <= 60 and n >= 1e6 else 'not met'} "
        f"({jr_out['total']:.1f} s for {args.samples} x {args.speeds}). First chunk (trace + "
        f"compile + {args.chunk} samples) {jr_out['first_chunk']:.1f} s. Samples redone with "
        f"the dense LU (a block solve failed its check): {jr_out['redone']}; largest estimated "
        f"relative error {jr_out['error']:.1e}. P(peak > limit) at the 3 probes: "
        + ", ".join(f"{p:.3f}" for p in jr_out["peak_exceedance"])
        + f"; median / 95 % peak at node {NODE}: {jr_out['median_peak'] * 1e6:.2f} / "
        f"{jr_out['p95_peak'] * 1e6:.2f} um.",
    ]
    if ross_out is not None:
        per = ross_out["time"] / (ross_out["samples"] * ross_out["speeds"])
        lines.append(
            f"ROSS per (sample, speed) / jaxrotor streaming per (sample, speed): "
            f"**{per / (jr_out['per_sample'] / args.speeds):.0f}x** (ROSS: random bearings "
            f"only, its per-speed LU + inverse of the full matrix, one sample after another)."
        )
    elif ross_err is not None:
        lines.append(f"ROSS's `ST_Rotor` did not run on this case: {ross_err}.")
    text = "\n".join(lines) + "\n"
    print(text)
    if not args.no_write:
        C.write_section(HEADING, text)


if __name__ == "__main__":
    main()
