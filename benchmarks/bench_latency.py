"""Latency of a new user's first answers: ``jaxrotor run jeffcott`` and ``jaxrotor demo``.

Each figure is the wall time of the whole command in a fresh process (interpreter start and
``import jaxrotor`` included), the median of several runs:

* **empty cache**: each run gets a new, empty persistent compilation cache folder
  (``JAXROTOR_CACHE_DIR``), so everything is traced and compiled (and written to the cache);
* **warm cache**: the runs share one folder that a first, untimed run filled (a user's second
  run of the day).

A third pass runs each command once more with an empty cache and ``JAX_LOG_COMPILES=1`` and
tables, for every jitted function, how often it was compiled (distinct shapes) and the time its
tracing, lowering to MLIR and XLA compilation took. ``--checkout PATH`` measures another checkout
of the project (e.g. the previous commit, for a before/after table in the same run).

Usage: ``python benchmarks/bench_latency.py [--quick] [--no-write] [--checkout PATH]``.
"""

from __future__ import annotations

import argparse
import collections
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common as C  # noqa: E402

HEADING = "## Latency: first answers in a fresh process (`bench_latency.py`)"
COMMANDS = {
    "jaxrotor run jeffcott": ["run", "jeffcott"],
    "jaxrotor demo": ["demo"],
}
TARGETS = {  # (empty cache, warm cache) upper bounds in seconds, from issue 10
    "jaxrotor run jeffcott": (8.0, 4.0),
    "jaxrotor demo": (20.0, 8.0),
}
_LOG = re.compile(
    r"Finished (tracing (?:\+ transforming )?(?P<t>\S+) for p?jit"
    r"|jaxpr to MLIR module conversion jit\((?P<l>[^)]+)\)"
    r"|XLA compilation of jit\((?P<c>[^)]+)\)) in (?P<s>[0-9.e+-]+) sec"
)


def _run(
    argv: list[str], root: pathlib.Path, cache: pathlib.Path, out: pathlib.Path, log: bool = False
) -> tuple[float, str]:
    env = dict(os.environ)
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    env.pop("JAXROTOR_CACHE", None)
    env["JAXROTOR_CACHE_DIR"] = str(cache)
    env["PYTHONPATH"] = os.pathsep.join([str(root), env.get("PYTHONPATH", "")])
    if log:
        env["JAX_LOG_COMPILES"] = "1"
    cmd = [sys.executable, "-m", "jaxrotor.cli", *argv, "--out", str(out)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900, cwd=root)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")
    return wall, proc.stderr


def compile_table(stderr: str) -> list[tuple[str, int, float, float, float]]:
    """(function, compilations, trace s, lower s, XLA compile s) from a JAX_LOG_COMPILES log."""
    acc: dict[str, list[float]] = collections.defaultdict(lambda: [0, 0.0, 0.0, 0.0])
    for m in _LOG.finditer(stderr):
        sec = float(m.group("s"))
        if m.group("t"):
            acc[m.group("t")][1] += sec
        elif m.group("l"):
            acc[m.group("l")][2] += sec
        else:
            acc[m.group("c")][0] += 1
            acc[m.group("c")][3] += sec
    rows = [(name, int(v[0]), v[1], v[2], v[3]) for name, v in acc.items()]
    return sorted(rows, key=lambda r: -(r[2] + r[3] + r[4]))


def measure(root: pathlib.Path, repeats: int) -> dict:
    res: dict = {}
    with tempfile.TemporaryDirectory(prefix="jaxrotor-latency-") as tmp:
        tmp = pathlib.Path(tmp)
        for label, argv in COMMANDS.items():
            cold = []
            for i in range(repeats):
                wall, _ = _run(argv, root, tmp / f"cold{i}-{argv[-1]}", tmp / "out")
                cold.append(wall)
                print(f"{label}: empty cache {wall:.2f} s", flush=True)
            warm_dir = tmp / f"warm-{argv[-1]}"
            _run(argv, root, warm_dir, tmp / "out")  # fills the cache (untimed)
            warm = []
            for _ in range(repeats):
                wall, _ = _run(argv, root, warm_dir, tmp / "out")
                warm.append(wall)
                print(f"{label}: warm cache {wall:.2f} s", flush=True)
            _, log = _run(argv, root, tmp / f"log-{argv[-1]}", tmp / "out", log=True)
            res[label] = {
                "cold": cold,
                "warm": warm,
                "table": compile_table(log),
            }
            shutil.rmtree(tmp / "out", ignore_errors=True)
    return res


def report(new: dict, old: dict | None, info: dict, old_label: str) -> str:
    rows = []
    for label, r in new.items():
        cold, warm = statistics.median(r["cold"]), statistics.median(r["warm"])
        t_cold, t_warm = TARGETS[label]
        row = [label, f"{cold:.1f}", f"{warm:.1f}"]
        if old is not None:
            oc, ow = statistics.median(old[label]["cold"]), statistics.median(old[label]["warm"])
            row += [f"{oc:.1f}", f"{ow:.1f}", f"{oc / cold:.2f}x", f"{ow / warm:.2f}x"]
        row += [
            f"<= {t_cold:.0f}: {'met' if cold <= t_cold else 'NOT met'}",
            f"<= {t_warm:.0f}: {'met' if warm <= t_warm else 'NOT met'}",
        ]
        rows.append(row)
    header = ["command", "empty cache (s)", "warm cache (s)"]
    if old is not None:
        header += [
            f"{old_label} empty (s)",
            f"{old_label} warm (s)",
            "empty: before / after",
            "warm: before / after",
        ]
    header += ["target empty", "target warm"]
    n = len(next(iter(new.values()))["cold"])
    n_old = len(next(iter(old.values()))["cold"]) if old else 0
    parts = [
        HEADING,
        "",
        f"{C.now()}. {C.machine_line(info)} Load average at the start: {info['load']}.",
        "",
        f"Wall time of the whole command in a fresh process (interpreter start and import "
        f"included), median of {n} runs each; 'empty cache': a new, empty persistent "
        "compilation cache folder per run; 'warm cache': one folder that a first, untimed run "
        "filled."
        + (
            f" '{old_label}': the same measurements of that checkout in the same run (median "
            f"of {n_old})."
            if old
            else ""
        ),
        "",
        C.table(header, rows),
    ]
    for label, r in new.items():
        tab = r["table"]
        total = [sum(x[i] for x in tab) for i in (1, 2, 3, 4)]
        parts += [
            "",
            f"Compiled functions of `{label}` (empty cache, `JAX_LOG_COMPILES=1`; eager "
            "single-operation dispatches such as `stack` or `convert_element_type` included): "
            f"{len(tab)} functions, {int(total[0])} compilations, tracing {total[1]:.2f} s, "
            f"lowering {total[2]:.2f} s, XLA {total[3]:.2f} s.",
            "",
            C.table(
                ["function", "compilations", "trace (s)", "lower (s)", "XLA compile (s)"],
                [
                    [f"`{name}`", c, f"{t:.3f}", f"{lo:.3f}", f"{x:.3f}"]
                    for name, c, t, lo, x in tab[:12]
                ],
            ),
        ]
        if old is not None:
            otab = old[label]["table"]
            ototal = [sum(x[i] for x in otab) for i in (1, 2, 3, 4)]
            parts += [
                "",
                f"{old_label}: {len(otab)} functions, {int(ototal[0])} compilations, tracing "
                f"{ototal[1]:.2f} s, lowering {ototal[2]:.2f} s, XLA {ototal[3]:.2f} s.",
            ]
    return "\n".join(parts) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one run per figure")
    ap.add_argument("--no-write", action="store_true", help="do not update RESULTS.md")
    ap.add_argument("--checkout", help="another checkout of the project to measure alongside")
    ap.add_argument("--checkout-label", default="before")
    ap.add_argument("--checkout-repeats", type=int, default=2, help="runs per figure there")
    args = ap.parse_args()
    repeats = 1 if args.quick else 3
    info = C.machine()
    new = measure(C.ROOT, repeats)
    old = None
    if args.checkout:
        old = measure(pathlib.Path(args.checkout).resolve(), min(repeats, args.checkout_repeats))
    text = report(new, old, info, args.checkout_label)
    print(text)
    if not args.no_write:
        C.write_section(HEADING, text)


if __name__ == "__main__":
    main()
