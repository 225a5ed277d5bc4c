"""The API 617 lateral analysis on ROSS's ``compressor_example`` (the shipped input
``jaxrotor/examples/compressor_api617.toml``: three bearing cases, six stages, twelve seals),
timed in a fresh process and warm, beside ROSS 2.3.0's ``run_ucs`` and ``run_level1`` on the
same rotor.

Figures (issue 14's targets: <= 30 s in a fresh process, <= 10 s warm, on 2 cores):

* **fresh**: a new interpreter with an empty persistent compilation cache
  (``JAXROTOR_CACHE_DIR`` a new folder) and XLA's classic CPU emitters, as ``jaxrotor api617``
  runs (``jaxrotor._xla``): ``import jaxrotor``, reading the model file and
  ``api617(model, spec)`` (UCS maps, the damped response of every critical speed of every case,
  Level I, the margins' gradients), each step timed;
* **warm**: the same call again in that process (compiled code in memory), median of
  ``--repeats``; and without the gradients (``gradients=False``);
* **ROSS** (``--ross``): ``run_ucs(num=NUM_UCS)`` and ``run_level1(num=NUM_L1)`` on ROSS's own
  ``compressor_example`` (rated_w set to the MCS), each timed once; ROSS has no AF, separation
  margin or bearing cases, so the ROSS figure covers less than jaxrotor's.

Usage: ``python benchmarks/bench_api617.py [--repeats N] [--ross] [--write]`` (``--write``
replaces this benchmark's section of RESULTS.md; the default only prints);
``--baseline DIR [--rounds N]`` times another checkout (the code before a change) and this tree
side by side, their fresh processes alternating, and prints both medians and their ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common as C  # noqa: E402

HEADING = "## API 617 lateral analysis of compressor_example (`bench_api617.py`)"
NUM_UCS, NUM_L1 = 20, 21


def worker(repeats: int) -> None:
    """In a fresh process: time every step, emit one JSON result."""
    t0 = time.perf_counter()
    import jaxrotor  # noqa: F401

    t_import = time.perf_counter() - t0
    from jaxrotor.design.api617 import api617
    from jaxrotor.examples import api617_inputs

    t1 = time.perf_counter()
    model, spec = api617_inputs.load("compressor")
    t_load = time.perf_counter() - t1
    marks: list[tuple[str, float]] = []

    def progress(msg: str) -> None:  # called at the start of each step
        marks.append((msg.split("]")[0] + "]", time.perf_counter()))

    t2 = time.perf_counter()
    res = api617(model, spec, progress=progress)
    t_end = time.perf_counter()
    t_first = t_end - t2
    ends = [t for _, t in marks[1:]] + [t_end]
    steps = {label: end - start for (label, start), end in zip(marks, ends, strict=True)}
    warm, _, _ = C.timed(lambda: api617(model, spec), repeats)
    warm_ng, _, _ = C.timed(lambda: api617(model, spec, gradients=False), repeats)
    C.emit(
        {
            "import_s": t_import,
            "load_s": t_load,
            "first_call_s": t_first,
            "fresh_total_s": t_import + t_load + t_first,
            "warm_s": warm,
            "warm_no_gradients_s": warm_ng,
            "n_dof": model.system.n_dof,
            "cases": len(spec.case_names),
            "critical_speeds": len(res.response.modes),
            "steps_s": steps,
        }
    )


def ross_times() -> dict:
    import ross as rs

    rotor = rs.compressor_example()
    rotor.rated_w = 10000 * 2 * 3.141592653589793 / 60  # the shipped input's MCS
    t0 = time.perf_counter()
    rotor.run_ucs(num=NUM_UCS)
    t_ucs = time.perf_counter() - t0
    t0 = time.perf_counter()
    rotor.run_level1(n=29, stiffness_range=(0.0, 2e7), num=NUM_L1)
    t_l1 = time.perf_counter() - t0
    return {"run_ucs_s": t_ucs, "run_level1_s": t_l1}


def run_fresh(root: pathlib.Path, repeats: int) -> dict:
    """One fresh worker process on the tree ``root`` (an empty compilation cache)."""
    with tempfile.TemporaryDirectory() as cache:
        # as ``jaxrotor api617`` runs: XLA's classic CPU emitters (jaxrotor._xla, the CLI's)
        env = dict(
            os.environ,
            JAXROTOR_CACHE_DIR=cache,
            PYTHONPATH=str(root),
            JAXROTOR_XLA_FAST_COMPILE="1",
        )
        out = subprocess.run(
            [sys.executable, __file__, "--worker", "--repeats", str(repeats)],
            env=env,
            capture_output=True,
            text=True,
            check=True,
            cwd=str(root),
        ).stdout
    line = next(ln for ln in out.splitlines() if ln.startswith(C.RESULT_TAG))
    return json.loads(line[len(C.RESULT_TAG) :])


def _rows(r: dict, repeats: int) -> list[str]:
    return [
        f"- fresh process (empty compilation cache): {r['fresh_total_s']:.1f} s "
        f"(import {r['import_s']:.1f} s, model file {r['load_s']:.1f} s, api617 "
        f"{r['first_call_s']:.1f} s: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in r["steps_s"].items())
        + "); target <= 30 s",
        f"- warm (median of {repeats}): {r['warm_s']:.1f} s with the gradients, "
        f"{r['warm_no_gradients_s']:.1f} s without; target <= 10 s",
        f"- model: {r['n_dof']} DOFs, {r['cases']} bearing cases, {r['critical_speeds']} "
        f"(case, critical speed) response analyses",
    ]


def compare(baseline: pathlib.Path, rounds: int, repeats: int) -> list[str]:
    """Fresh and warm figures of ``baseline`` (another checkout) and of this tree, their
    processes alternating ``rounds`` times (so that both see the same machine load); medians."""
    runs: dict[str, list[dict]] = {"before": [], "after": []}
    for _ in range(rounds):
        runs["before"].append(run_fresh(baseline, repeats))
        runs["after"].append(run_fresh(C.ROOT, repeats))
    keys = ("fresh_total_s", "first_call_s", "warm_s", "warm_no_gradients_s")
    med = {w: {k: C.median([r[k] for r in rs]) for k in keys} for w, rs in runs.items()}
    rows = [
        f"- before ({baseline.name}) / after, medians of {rounds} alternating fresh processes "
        f"(warm: median of {repeats} calls in each):",
        *(
            f"  - {k}: {med['before'][k]:.1f} s / {med['after'][k]:.1f} s "
            f"({med['before'][k] / med['after'][k]:.2f}x)"
            for k in keys
        ),
    ]
    for w in ("before", "after"):
        last = runs[w][-1]["steps_s"]
        rows.append(
            f"  - {w}, steps of the last fresh call: "
            + ", ".join(f"{k} {v:.1f} s" for k, v in last.items())
        )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ross", action="store_true", help="also time ROSS's run_ucs, run_level1")
    ap.add_argument("--write", action="store_true", help="write the section of RESULTS.md")
    ap.add_argument(
        "--baseline",
        type=pathlib.Path,
        help="another checkout (e.g. `git worktree add /tmp/base main`): time it and this tree "
        "side by side, alternating processes",
    )
    ap.add_argument("--rounds", type=int, default=2, help="alternations with --baseline")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args.repeats)
        return
    info = C.machine()
    if args.baseline is not None:
        rows = compare(args.baseline.resolve(), args.rounds, args.repeats)
    else:
        rows = _rows(run_fresh(C.ROOT, args.repeats), args.repeats)
    if args.ross:
        t = ross_times()
        rows.append(
            f"- ROSS {info['ross']}: run_ucs(num={NUM_UCS}) {t['run_ucs_s']:.1f} s, "
            f"run_level1(num={NUM_L1}) {t['run_level1_s']:.1f} s (one bearing set, no AF / SM)"
        )
    load = f"Load {info['load']} before, {C.load_average()} after"
    text = "\n".join([f"{C.machine_line(info)} {load}; {C.now()}.", "", *rows])
    print(HEADING + "\n\n" + text)
    if args.write:
        C.write_section(HEADING, HEADING + "\n\n" + text)


if __name__ == "__main__":
    main()
