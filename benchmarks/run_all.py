"""Run every benchmark script in benchmarks/ and print one table of the ratios they measured.

``make bench`` runs this. Each script runs in its own process, one after the other (they would
otherwise compete for the cores), with ``OPENBLAS_NUM_THREADS=1``: set before numpy loads, so
that numpy/SciPy loops and ROSS use one BLAS thread per call, as jaxrotor does for itself (on a
shared 2-core machine two BLAS threads per call were measured 3-10x slower). Known scripts get
their options (``--quick``: small grids, few repeats, nothing written to RESULTS.md); any other
``bench_*.py`` runs with its defaults. The scripts write their own sections of RESULTS.md.

Run: ``.venv/bin/python benchmarks/run_all.py [--quick] [--no-write]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402

HERE = Path(__file__).resolve().parent


def _options(name: str, quick: bool, no_write: bool, json_path: Path) -> list[str]:
    if name == "bench_sweep.py":  # another engineer's script: its own options
        opts = ["--repeats", "2", "--n-speeds", "200"] if quick else []
        return opts + (["--no-write"] if quick or no_write else [])
    if name in ("bench_ross.py", "bench_scaling.py"):
        return (
            (["--quick"] if quick else [])
            + (["--no-write"] if no_write else [])
            + ["--json", str(json_path)]
        )
    if name == "bench_gradient.py":  # prints a table, writes nothing
        return ["--n-speeds", "50", "--repeats", "2", "--fd-params", "4"] if quick else []
    if name == "bench_latency.py":
        return (["--quick"] if quick else []) + (["--no-write"] if quick or no_write else [])
    if name in ("bench_bearings.py", "bench_transient.py"):  # print only, write nothing
        return ["--quick"] if quick else []
    if name == "bench_bearing_chain.py":
        opts = ["--n-speeds", "20", "--repeats", "2"] if quick else []
        return opts + (["--no-write"] if quick or no_write else [])
    if name == "bench_api617.py":  # writes its section only when asked
        return ["--repeats", "1"] if quick else ([] if no_write else ["--write"])
    return []


def _run(script: Path, args: list[str]) -> tuple[int, str, float]:
    """Run a script, echoing its output as it comes; (exit code, output, seconds)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    env["PYTHONPATH"] = os.pathsep.join([str(C.ROOT), env.get("PYTHONPATH", "")])
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, str(script), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=C.ROOT,
    )
    lines = []
    for line in proc.stdout:
        if "REFPROP" in line or not line.strip() and lines and not lines[-1].strip():
            continue
        sys.stdout.write("    " + line)
        sys.stdout.flush()
        lines.append(line)
    return proc.wait(), "".join(lines), time.perf_counter() - t0


def _sweep_rows(out: str) -> list[list[str]]:
    """The Markdown table bench_sweep.py prints: its ratio columns ("... / this") per method."""
    rows, header = [], None
    for ln in out.splitlines():
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        if ln.strip().startswith("| method"):
            header = cells
        elif header and len(cells) == len(header) and not set(cells[0]) <= set("-:"):
            ratios = [f"{h} = {v}" for h, v in zip(header, cells, strict=True) if "/ this" in h]
            rows.append(
                ["bench_sweep (turbo-chiller)", cells[0], "; ".join(ratios), f"{cells[1]} s"]
            )
        elif header and not ln.strip().startswith("|"):
            header = None
    return rows


def _ross_rows(s: dict) -> list[list[str]]:
    rows = []
    for case, r in s["results"].items():
        src = f"bench_ross ({case}, {r['n_speeds']} speeds)"
        rows += [
            [
                src,
                "warm sweep",
                f"ROSS / jaxrotor = {r['speedup_warm']:.1f}",
                f"{r['ross_warm']:.3f} s / {r['jax_warm']:.3f} s",
            ],
            [
                src,
                "first call (fresh process)",
                f"ROSS / jaxrotor = {r['speedup_first']:.1f}",
                f"{r['ross_first']:.3f} s / {r['jax_first']:.3f} s",
            ],
            [
                src,
                "first call, XLA cache hit",
                f"ROSS / jaxrotor = {r['speedup_first_cached']:.1f}",
                f"{r['ross_first']:.3f} s / {r['jax_first_cache_hit']:.3f} s",
            ],
            [
                src,
                "peak memory",
                f"ROSS / jaxrotor = "
                f"{r['ross_peak_bytes'] / max(r['jax_peak_warm_bytes'], 1):.0f}",
                f"{r['ross_peak_bytes'] / 2**20:.0f} / {r['jax_peak_warm_bytes'] / 2**20:.0f} MiB",
            ],
        ]
    for case, r in s["raw"].items():
        t = {k: C.median(v) for k, v in r["times"].items()}
        src = f"bench_ross ({case}, same D)"
        rows += [
            [
                src,
                "dense-LU sweep vs raw jit(jnp.linalg.solve)",
                f"jaxrotor dense / raw = {t['jaxrotor_dense'] / t['raw']:.2f}",
                f"{t['jaxrotor_dense']:.3f} s / {t['raw']:.3f} s",
            ],
            [
                src,
                f"default ({r.get('solver', '?')}) sweep vs raw jit(jnp.linalg.solve)",
                f"raw / jaxrotor = {t['raw'] / t['jaxrotor']:.1f}",
                f"{t['raw']:.3f} s / {t['jaxrotor']:.3f} s",
            ],
            [
                src,
                "default sweep vs numpy loop",
                f"numpy / jaxrotor = {t['numpy'] / t['jaxrotor']:.1f}",
                f"{t['numpy']:.3f} s / {t['jaxrotor']:.3f} s",
            ],
            [
                src,
                "default sweep vs banded LAPACK loop",
                f"banded / jaxrotor = {t['banded'] / t['jaxrotor']:.2f}",
                f"{t['banded']:.3f} s / {t['jaxrotor']:.3f} s",
            ],
        ]
    return rows


def _scaling_rows(s: dict) -> list[list[str]]:
    rows = []
    for series in ("dofs", "speeds"):
        for r in s[series]:
            tag = f"{r.get('solver', '?')}, {r['n_dof']} DOFs x {r['n_speeds']} speeds" + (
                f", chunk {r['chunk']}" if r["chunk"] else ""
            )
            rows.append(
                [
                    f"bench_scaling ({tag})",
                    "peak memory",
                    f"ROSS estimate / jaxrotor = "
                    f"{r['ross_bytes'] / max(r['peak_warm_max'], 1):.0f}",
                    f"warm {r['warm_median']:.3f} s, peak {r['peak_warm_max'] / 2**20:.1f} MiB",
                ]
            )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids, few repeats, no writes")
    ap.add_argument("--no-write", action="store_true", help="scripts do not update RESULTS.md")
    args = ap.parse_args()
    scripts = sorted(HERE.glob("bench_*.py"))
    order = {"bench_sweep.py": 0, "bench_ross.py": 1, "bench_scaling.py": 2}
    scripts.sort(key=lambda p: (order.get(p.name, 9), p.name))
    info = C.machine()
    print(
        f"run_all{' --quick' if args.quick else ''}: {len(scripts)} scripts; {info['cpu']}, "
        f"{info['cores']} cores, {info['memory']}, load {info['load']}; jax {info['jax']}, "
        f"numpy {info['numpy']}, ROSS {info['ross']}",
        flush=True,
    )
    tmp = Path(tempfile.mkdtemp(prefix="run_all_"))
    rows, status = [], []
    t_all = time.perf_counter()
    for script in scripts:
        json_path = tmp / f"{script.stem}.json"
        opts = _options(script.name, args.quick, args.no_write, json_path)
        print(f"\n== {script.name} {' '.join(opts)}", flush=True)
        code, out, secs = _run(script, opts)
        status.append(
            [script.name, "ok" if code == 0 else f"FAILED (exit {code})", f"{secs / 60:.1f} min"]
        )
        if code != 0:
            continue
        if script.name == "bench_sweep.py":
            rows += _sweep_rows(out)
        elif json_path.exists():
            data = json.loads(json_path.read_text())
            rows += _ross_rows(data) if script.name == "bench_ross.py" else _scaling_rows(data)
    print(
        f"\n== summary ({(time.perf_counter() - t_all) / 60:.1f} min, {C.now()}, load "
        f"{C.load_average()})\n"
    )
    print(C.table(["script", "result", "time"], status, "lll"))
    print()
    print(C.table(["benchmark", "measured", "ratio", "times"], rows, "llll"))
    if any(s[1] != "ok" for s in status):
        sys.exit(1)


if __name__ == "__main__":
    main()
