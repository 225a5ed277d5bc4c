"""Time and peak memory of the jaxrotor sweep against the number of DOFs and of speeds.

Model: one uniform steel shaft (1.5 m, 80 mm) of ``n`` equal Timoshenko elements
(``5 (n + 1)`` DOFs: 50 to 2000), a 20 kg disk at mid-span and two damped bearings at the ends
(constant coefficients, so every speed grid is valid); one harmonic. Each case runs in a fresh
subprocess: build, first call (trace + compile + run), then warm calls. Peak memory is the peak
resident set (``VmHWM`` from /proc/self/status, reset through /proc/self/clear_refs) during a
warm call, minus the resident set just before it; so it is what the sweep itself needs: the
result (complex amplitudes, ``16 speeds n_dof`` bytes, plus 3 diagnostics of 8 bytes per speed)
and the working set of one batch (``harmonic.default_batch_size``: ``batch (32 n_h + 64)
n_dof^2`` bytes, the complex D and its LU factors per harmonic and eight real matrices).

ROSS (``Rotor.run_unbalance_response``) keeps, for every speed, the full complex transfer matrix
three times (displacement, velocity, acceleration: ``3 x 16 ndof^2`` bytes per speed, ndof =
6 per node): it is estimated from that formula, not run (bench_ross.py measures it on the
compressor).

Two series: DOFs 50..2000 (fewer speeds for the large models: a dense complex LU of 2000 DOFs
is ~2e10 flops per speed), and speeds 100..100000 at 50 DOFs, the largest also through
``jaxrotor.analysis.sweeps.chunked_unbalance_response``. Medians of repeated warm calls. Writes the
section "## Scaling with DOFs and speeds" of benchmarks/RESULTS.md (unless ``--no-write`` or
``--quick``). Runtime about 5 min (``--quick``: up to 500 DOFs and 10000 speeds, about 1 min).

Run: ``.venv/bin/python benchmarks/bench_scaling.py [--quick] [--no-write] [--json PATH]``
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402
import numpy as np  # noqa: E402

HEADING = "## Scaling with DOFs and speeds"
SCRIPT = str(Path(__file__).resolve())
MIB = 2.0**20

#: (elements, speeds, warm repeats): DOFs = 5 (elements + 1).
DOF_SERIES = [(9, 200, 3), (19, 200, 3), (39, 200, 3), (99, 100, 3), (199, 20, 2), (399, 8, 2)]
SPEED_SERIES = [(9, 100, 5), (9, 1000, 5), (9, 10000, 3), (9, 100000, 2)]
QUICK_DOF = [(9, 100, 2), (39, 100, 2), (99, 50, 2)]
QUICK_SPEED = [(9, 100, 2), (9, 1000, 2), (9, 10000, 2)]


def build(n_elements: int):
    import jaxrotor as jr

    shaft = jr.Shaft(
        "shaft",
        lengths=np.full(n_elements, 1.5 / n_elements),
        outer_diameters=np.full(n_elements, 0.08),
    )
    mid = (n_elements + 1) // 2
    system = jr.System(
        shafts=[shaft],
        disks=[jr.Disk("shaft", mid, mass=20.0, Ip=0.2, It=0.1)],
        bearings=[
            jr.Bearing("shaft", node, kxx=5e7, kyy=7e7, kxy=2e6, kyx=-2e6, cxx=5e3, cyy=6e3)
            for node in (0, n_elements)
        ],
    )
    return system, [jr.Unbalance("shaft", mid, 1e-4, 0.0)]


def worker(args) -> None:
    import jaxrotor as jr
    from jaxrotor import blocktri
    from jaxrotor.analysis import harmonic, sweeps

    system, unb = build(args.n_elements)
    speeds = np.linspace(10.0, 2000.0, args.n_speeds)
    n_dof, n_h = system.n_dof, 1
    solver = harmonic.choose_solver(system, args.solver)
    if args.chunk:

        def call(s):
            return sweeps.chunked_unbalance_response(
                system, unb, s, chunk=args.chunk, solver=solver
            ).amplitudes
    else:

        def call(s):
            return np.asarray(jr.unbalance_response(system, unb, s, solver=solver).amplitudes)

    gc.collect()
    C.reset_peak_rss()
    base = C.rss_bytes()
    t0 = time.perf_counter()
    z = call(speeds)
    first = time.perf_counter() - t0
    peak_first = C.peak_rss_bytes() - base
    assert z.shape == (args.n_speeds, n_h, n_dof)
    del z
    warm, peaks = [], []
    for i in range(args.repeats):
        gc.collect()
        C.reset_peak_rss()
        base = C.rss_bytes()
        t0 = time.perf_counter()
        z = call(speeds * (1.0 + 1e-13 * (i + 1)))
        warm.append(time.perf_counter() - t0)
        peaks.append(C.peak_rss_bytes() - base)
        del z
    per_call = args.chunk or args.n_speeds
    layout = blocktri.block_layout(system) if solver == "block" else None
    batch = min(harmonic.default_batch_size(n_dof, n_h, layout=layout), per_call)
    C.emit(
        {
            "solver": solver,
            "n_dof": n_dof,
            "n_speeds": args.n_speeds,
            "chunk": args.chunk,
            "batch": batch,
            "first": first,
            "warm": warm,
            "peak_first": peak_first,
            "peak_warm": peaks,
            "result_bytes": args.n_speeds * n_h * (16 * n_dof + 3 * 8),
            "working_bytes": batch * harmonic.working_bytes_per_speed(n_dof, n_h, layout),
            "ross_bytes": 3 * 16 * (6 * n_dof // 5) ** 2 * args.n_speeds,
        }
    )


def run_case(
    n_elements: int, n_speeds: int, repeats: int, chunk: int = 0, solver: str = "auto"
) -> dict:
    args = [
        SCRIPT,
        "--worker",
        "--n-elements",
        str(n_elements),
        "--n-speeds",
        str(n_speeds),
        "--repeats",
        str(repeats),
        "--chunk",
        str(chunk),
        "--solver",
        solver,
    ]
    r = C.run_worker(args, env=C.MALLOC_ENV, timeout=900)
    r["warm_median"] = C.median(r["warm"])
    r["peak_warm_max"] = max(r["peak_warm"])
    print(
        f"  {r['solver']:5s} {r['n_dof']:5d} DOFs x {n_speeds:6d} speeds"
        f"{f' (chunk {chunk})' if chunk else ''}:"
        f" first {r['first']:.2f} s, warm {r['warm_median']:.3f} s, peak "
        f"{r['peak_warm_max'] / MIB:.1f} MiB (predicted result "
        f"{r['result_bytes'] / MIB:.1f} + working {r['working_bytes'] / MIB:.1f})",
        flush=True,
    )
    return r


def _mib(x: float) -> str:
    return f"{x / MIB:.1f}" if x < 100 * MIB else f"{x / MIB:.0f}"


def _ross(x: float) -> str:
    return f"{x / MIB:.0f} MiB" if x < 2**30 else f"{x / 2**30:.1f} GiB"


def _rows(cases: list[dict]) -> list[list[str]]:
    rows = []
    for r in cases:
        pred = r["result_bytes"] + r["working_bytes"]
        rows.append(
            [
                r["solver"],
                f"{r['n_dof']}",
                f"{r['n_speeds']}" + (f" (chunk {r['chunk']})" if r["chunk"] else ""),
                f"{r['batch']}",
                f"{r['first']:.2f}",
                f"{r['warm_median']:.3f}",
                f"{1e3 * r['warm_median'] / r['n_speeds']:.3f}",
                _mib(r["peak_warm_max"]),
                _mib(r["result_bytes"]),
                _mib(r["working_bytes"]),
                f"{r['peak_warm_max'] / pred:.2f}",
                _ross(r["ross_bytes"]),
                f"{r['ross_bytes'] / max(r['peak_warm_max'], 1):.0f}",
            ]
        )
    return rows


HEADER = [
    "solver",
    "DOFs",
    "speeds",
    "batch",
    "first call (s)",
    "warm (s)",
    "warm per speed (ms)",
    "peak, warm (MiB)",
    "result (MiB)",
    "batch working set (MiB)",
    "peak / (result + working)",
    "ROSS estimate",
    "ROSS / jaxrotor",
]


def _size(x: float) -> str:
    for unit, f in (("GiB", 2**30), ("MiB", MIB), ("KiB", 1024)):
        if x >= f:
            return f"{x / f:.1f} {unit}"
    return f"{x:.0f} B"


def projection() -> list[list[str]]:
    """Predicted peak bytes of jaxrotor and ROSS for 1000 and 10000 speeds, one harmonic."""

    def batch(n: int) -> int:  # harmonic.default_batch_size, without importing jax
        return int(max(1, min(256, 64e6 // ((32 + 64) * n**2))))

    rows = []
    for n in (50, 200, 500, 1000, 2000):
        for speeds in (1000, 10000):
            ours = speeds * (16 * n + 24) + batch(n) * 96 * n**2
            ross = 3 * 16 * (6 * n // 5) ** 2 * speeds
            rows.append([str(n), str(speeds), _size(ours), _size(ross), f"{ross / ours:.0f}"])
    return rows


def _slope(xs, ys) -> float:
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def report(s: dict) -> str:
    dofs, spd = s["dofs"], s["speeds"]
    dense = [r for r in dofs if r["solver"] == "dense"]
    block = [r for r in dofs if r["solver"] == "block"]
    big = [r for r in dense if r["n_dof"] >= 500]
    big = big if len(big) >= 2 else [r for r in dense if r["n_dof"] >= 200]

    def slope_of(rows):
        if len(rows) < 2:
            return float("nan")
        return _slope([r["n_dof"] for r in rows], [r["warm_median"] / r["n_speeds"] for r in rows])

    slope_t = slope_of(big)
    big_b = [r for r in block if r["n_dof"] >= 200]
    slope_b = slope_of(big_b if len(big_b) >= 2 else block)
    gain = {
        r["n_dof"]: (r["warm_median"] / r["n_speeds"]) / (b["warm_median"] / b["n_speeds"])
        for r in dense
        for b in block
        if b["n_dof"] == r["n_dof"]
    }
    plain = [r for r in spd if not r["chunk"]]
    slope_s = _slope([r["n_speeds"] for r in plain], [r["warm_median"] for r in plain])
    unchunked = [r for r in spd if not r["chunk"]][-1]
    chunked = [r for r in spd if r["chunk"]][-1]
    n50 = spd[0]["n_dof"]
    ross50 = 3 * 16 * (6 * n50 // 5) ** 2
    lines = [
        HEADING,
        "",
        f"`benchmarks/bench_scaling.py`, {s.get('date') or C.now()}; total runtime "
        f"{s['elapsed_s'] / 60:.1f} min. "
        f"{C.machine_line(s['machine'])} Load average {s['load_start']} at the start, "
        f"{s['load_end']} at the end.",
        "",
        "One uniform shaft of n Timoshenko elements (5 (n + 1) DOFs), a disk, two damped "
        "bearings, one harmonic; speeds 10..2000 rad/s. Each row is a fresh process; warm = "
        "median of repeated compiled calls; peak = largest rise of the resident set (VmHWM) "
        "during a warm call. Predicted: result = `speeds x (16 n_dof + 24)` bytes (amplitudes "
        "and 3 diagnostics), batch working set = `batch x harmonic.working_bytes_per_speed` "
        "(dense: `(32 n_h + 64) n_dof^2` bytes; block: `(32 n_h + 64) 3 n_blocks b^2 + 32 n_h "
        "n_blocks b^2`), the budget behind `harmonic.default_batch_size`, 64 MB unless one "
        "speed needs more. "
        "ROSS estimate = `3 x 16 (6 n_nodes)^2 x speeds` bytes (its stored transfer "
        "matrices; not run).",
        "",
        "Against DOFs:",
        "",
        C.table(HEADER, _rows(dofs)),
        "",
        f"With the dense LU, time per speed grows as n_dof^{slope_t:.2f} from "
        f"{big[0]['n_dof'] if big else '?'} DOFs up (n^3); with the block-tridiagonal solver "
        f"(blocks of 5 DOFs on a single shaft) as n_dof^{slope_b:.2f} "
        f"({', '.join(f'{k}: {v:.0f}x' for k, v in sorted(gain.items()))} faster per speed "
        "than the dense LU, at the DOFs above). The dense peak follows the working set once a "
        "single speed exceeds the 64 MB batch budget (batch 1 from ~820 DOFs: 96 n_dof^2 "
        "bytes, 384 MB at 2000 DOFs); the block solver's working set is linear in the DOFs "
        "(`harmonic.working_bytes_per_speed`), while ROSS's grows with n_dof^2 x speeds.",
        "",
        "Against speeds (50 DOFs):",
        "",
        C.table(HEADER, _rows(spd)),
        "",
        f"Default solver ({spd[0]['solver']}). Time grows as speeds^{slope_s:.2f}. The peak "
        "approaches the result (16 bytes per speed and DOF) once that exceeds the fixed batch "
        f"working set. Without chunking, {unchunked['n_speeds']} speeds peak at "
        f"{unchunked['peak_warm_max'] / unchunked['result_bytes']:.1f}x the result (the "
        "device result, its copy without the padded speeds, and the host copy); "
        f"`chunked_unbalance_response` (chunk {chunked['chunk']}) peaks at "
        f"{chunked['peak_warm_max'] / chunked['result_bytes']:.1f}x: the host result plus "
        "one chunk. ROSS's estimate is "
        f"`3 x 16 x {6 * n50 // 5}^2` = {ross50 / 1e3:.0f} kB per speed here, "
        f"{ross50 / (16 * n50):.0f}x the result's {16 * n50} bytes per speed.",
        "",
        "Projected for larger grids (jaxrotor with the dense solver, an upper bound for the "
        "block one: result + `harmonic.default_batch_size` working set, which bounds the "
        "measured dense peaks above within 1.2x; ROSS: its stored transfer matrices):",
        "",
        C.table(["DOFs", "speeds", "jaxrotor", "ROSS", "ROSS / jaxrotor"], projection()),
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller cases; no write")
    ap.add_argument("--no-write", action="store_true", help="do not update RESULTS.md")
    ap.add_argument("--json", help="write a machine-readable summary here (for run_all.py)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--n-elements", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--n-speeds", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--repeats", type=int, default=3, help=argparse.SUPPRESS)
    ap.add_argument("--chunk", type=int, default=0, help=argparse.SUPPRESS)
    ap.add_argument("--solver", default="auto", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args)
        return

    info = C.machine()
    load_start = C.load_average()
    t_start = time.perf_counter()
    print(f"bench_scaling: {info['cpu']}, {info['cores']} cores, load {load_start}", flush=True)
    print("against DOFs:", flush=True)
    dof_series = QUICK_DOF if args.quick else DOF_SERIES
    dofs = [run_case(n, max(s, 200), r, solver="block") for n, s, r in dof_series]
    dofs += [run_case(*c, solver="dense") for c in dof_series]
    print("against speeds:", flush=True)
    series = QUICK_SPEED if args.quick else SPEED_SERIES
    speeds = [run_case(*c) for c in series]
    last = series[-1]
    speeds.append(run_case(last[0], last[1], last[2], chunk=last[1] // 10))
    summary = {
        "date": C.now(),
        "dofs": dofs,
        "speeds": speeds,
        "machine": info,
        "load_start": load_start,
        "load_end": C.load_average(),
        "elapsed_s": time.perf_counter() - t_start,
    }
    text = report(summary)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=1))
    if not (args.quick or args.no_write):
        C.write_section(HEADING, text)
        print(f"wrote the section '{HEADING}' of {C.RESULTS}")


if __name__ == "__main__":
    main()
