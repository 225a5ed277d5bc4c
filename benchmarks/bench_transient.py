"""Transient integration: jaxrotor against ROSS 2.3.0 ``run_time_response`` and ``solve_ivp``.

Part 1, the same problem three ways. ``ross.rotor_example()`` (7 nodes; ROSS 42 DOFs, jaxrotor
35 through ``jaxrotor.io.ross.from_ross``) at a constant speed, from rest, under a rotating
force at node 3 (``F_x = F s(t) cos(w t)``, ``F_y = F s(t) sin(w t)``, switched on smoothly over
the first 20 % of the run, ``s = (1 - cos(pi t / t_r)) / 2``, so that no force step excites the
model's unresolved high modes), sampled at the same uniform times:

* ROSS ``rotor.run_time_response(speed, F, t, method="newmark")``: average-acceleration
  Newmark with Newton-Raphson iterations, one Python step per sample;
* ROSS ``rotor.run_time_response(speed, F, t)`` (its default: ``scipy.signal.lsim`` on the
  state-space model, the force linear between samples);
* jaxrotor ``transient.time_response(system, speed, F, t, scheme=Newmark())``: the same scheme
  and step, one compiled ``lax.scan`` (first call: tracing and XLA compilation included;
  warm: median of repeats);
* ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-10) on jaxrotor's matrices: the reference.

The displacement of node 3 is compared: the two Newmark runs must agree with each other to
rounding-level differences of the matrices (ROSS's axial DOF is decoupled), and each is
reported against the reference (the scheme's own O(h^2) error). With ``--compressor`` the same
is done on ``compressor_example`` (280 / 336 DOFs; minutes of ROSS time).

Part 2, the turbo-chiller run-up (``jaxrotor.examples.turbo_chiller``, 180 DOFs, 2 shafts):
0 -> 3420 rpm at constant acceleration over ``--duration`` s (issue target: 30 s), full model
and modal reductions (``--modes``, default 16 and 40 modes plus the static correction), warm
times and each reduced model's steady-response error (``transient.reduction_error``).

Part 3, before/after (``--before PATH``: another checkout of jaxrotor, e.g. a worktree of the
commit before a change): the turbo-chiller run-ups of part 2 in fresh processes of each
checkout, alternating round after round (``--rounds``) so that a change of machine load hits
both sides alike; the table gives, per run, the medians over the rounds of each side's warm
median, the ratio before / after, the load average at the start and end, and the largest
difference of the probe histories between the two sides (relative to the largest amplitude).

The processes start with an empty persistent compilation cache (unless one is configured), so
"first call" is a cold compile with the library's default XLA settings.

Prints a Markdown table; writes nothing to RESULTS.md (the coordinator runs the benchmarks on a
quiet machine). ``--quick``: short runs (about a minute). ``--json PATH``: the numbers.

Run: ``.venv/bin/python benchmarks/bench_transient.py [--quick] [--compressor] [--json PATH]
[--before PATH [--rounds N] [--chiller-only]]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if not {"JAXROTOR_CACHE_DIR", "JAX_COMPILATION_CACHE_DIR", "JAXROTOR_CACHE"} & set(os.environ):
    # an empty persistent compilation cache: "first call" is a cold compile (set before jaxrotor
    # is imported; removed at exit)
    import atexit
    import shutil
    import tempfile

    os.environ["JAXROTOR_CACHE_DIR"] = tempfile.mkdtemp(prefix="jaxrotor-bench-xla-")
    atexit.register(shutil.rmtree, os.environ["JAXROTOR_CACHE_DIR"], True)
sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402
import numpy as np  # noqa: E402


def _silent(fn):
    """Call ``fn`` with stdout muted (ROSS prints "Running direct method")."""
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        return fn()


def ross_case(name: str, n_t: int, duration: float, speed: float, repeats: int) -> dict:
    import jax
    import jax.numpy as jnp
    from scipy.integrate import solve_ivp

    import jaxrotor as jr
    from jaxrotor.io.ross import from_ross

    rs = C.quiet_ross()
    rotor = getattr(rs, name)()
    model = from_ross(rotor, **({"layers": "lump"} if name == "compressor_example" else {}))
    system = model.system
    node, amp, w = 3, 10.0, 0.9 * speed
    t = np.linspace(0.0, duration, n_t)
    t_r = 0.2 * duration

    def ramp(x):
        return np.where(x < t_r, 0.5 * (1.0 - np.cos(np.pi * np.minimum(x, t_r) / t_r)), 1.0)

    f_ross = np.zeros((n_t, rotor.ndof))
    f_ross[:, rotor.number_dof * node + 0] = amp * ramp(t) * np.cos(w * t)
    f_ross[:, rotor.number_dof * node + 1] = amp * ramp(t) * np.sin(w * t)
    shaft = system.shafts[0].name
    iu = system.dof(shaft, node, "u")
    f_jax = np.zeros((n_t, system.n_dof))
    f_jax[:, iu], f_jax[:, iu + 1] = (
        f_ross[:, rotor.number_dof * node],
        f_ross[:, rotor.number_dof * node + 1],
    )

    out: dict = {"case": name, "n_t": n_t, "duration": duration, "dofs": system.n_dof}
    t0 = time.perf_counter()
    r_nm = _silent(lambda: rotor.run_time_response(speed, f_ross, t, method="newmark"))
    out["ross_newmark"] = time.perf_counter() - t0
    q_ross = r_nm.yout[:, [rotor.number_dof * node, rotor.number_dof * node + 1]]
    t0 = time.perf_counter()
    r_ls = _silent(lambda: rotor.run_time_response(speed, f_ross, t))
    out["ross_lsim"] = time.perf_counter() - t0
    q_lsim = r_ls.yout[:, [rotor.number_dof * node, rotor.number_dof * node + 1]]

    def jax_run():
        r = jr.transient.time_response(
            system, speed, f_jax, t, dofs=[iu, iu + 1], scheme=jr.transient.Newmark()
        )
        return jax.block_until_ready(r.displacements)

    t0 = time.perf_counter()
    q_jax = np.asarray(jax_run())
    out["jax_first"] = time.perf_counter() - t0
    out["jax_warm"], _, _ = C.timed(jax_run, repeats)

    mats = [np.asarray(x) for x in jr.assemble(system, speed)]
    m, k, c = mats[0], mats[1], mats[2] + mats[3]
    n = system.n_dof
    m_inv = np.linalg.inv(m)

    def rhs(time_, y):
        f = np.zeros(n)
        s = float(ramp(time_))
        f[iu], f[iu + 1] = amp * s * np.cos(w * time_), amp * s * np.sin(w * time_)
        return np.r_[y[n:], m_inv @ (f - c @ y[n:] - k @ y[:n])]

    t0 = time.perf_counter()
    sol = solve_ivp(
        rhs,
        (0.0, duration),
        np.zeros(2 * n),
        method="DOP853",
        rtol=1e-10,
        atol=1e-16,
        t_eval=np.minimum(t, duration),
    )
    out["solve_ivp"] = time.perf_counter() - t0
    ref = sol.y[[iu, iu + 1]].T
    scale = np.abs(ref).max()
    out["err_jax"] = float(np.abs(q_jax - ref).max() / scale)
    out["err_ross_newmark"] = float(np.abs(q_ross - ref).max() / scale)
    out["err_ross_lsim"] = float(np.abs(q_lsim - ref).max() / scale)
    out["jax_vs_ross_newmark"] = float(np.abs(q_jax - q_ross).max() / scale)
    del jnp
    return out


def chiller_case(duration: float, modes: list[int], repeats: int, save: str | None = None) -> dict:
    import jax

    import jaxrotor as jr
    from jaxrotor.examples import turbo_chiller
    from jaxrotor.units import rpm_to_rad_s

    tr = jr.transient
    m = turbo_chiller.build()
    profile = tr.Ramp(0.0, rpm_to_rad_s(3420.0), duration)
    loads = tr.reduction.load_patterns(m.system, m.unbalances)
    bases = {
        f"reduced {k}": tr.modal_basis(m.system, k, speed=rpm_to_rad_s(1710.0), loads=loads)
        for k in modes
    }
    speeds = np.linspace(rpm_to_rad_s(300.0), rpm_to_rad_s(3420.0), 24)
    probes = [(p.shaft, p.node) for p in m.probes]
    out: dict = {"duration": duration, "runs": {}}
    histories = {}
    for label, red in (("full", None), *bases.items()):
        row: dict = {"size": 180 if red is None else red.size}

        def run(red=red):
            r = tr.run_up(m.system, m.unbalances, profile, m.probes, modes=red, reduction_speeds=0)
            jax.block_until_ready(r.displacements)
            return r

        t0 = time.perf_counter()
        r = run()
        row["first"] = time.perf_counter() - t0
        row["warm"], row["warm_all"], r = C.timed(run, repeats)
        histories[label] = np.asarray(r.displacements)
        row["steps"] = int(np.prod(r.plan))
        row["peak_um"] = {p.name: float(2e6 * r.peak(p.name)[0]) for p in m.probes}
        if red is not None:
            err = tr.reduction_error(m.system, m.unbalances, red, speeds, probes)
            row["reduction_error_max"] = float(err.max())
        out["runs"][label] = row
    if save:
        np.savez(save, **histories)
    return out


def before_after(before: str, duration: float, modes: list[int], rounds: int) -> dict:
    """Part 3: alternate fresh processes of ``before`` and of this checkout (module docstring)."""
    import subprocess
    import tempfile

    here = str(Path(__file__).resolve().parent.parent)
    sides = {"before": str(Path(before).resolve()), "after": here}
    got: dict = {k: [] for k in sides}
    loads = [C.load_average()]
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(rounds):
            for side, root in sides.items():
                js, npz = f"{tmp}/{side}{i}.json", f"{tmp}/{side}{i}.npz"
                env = {**os.environ, "PYTHONPATH": root}
                env.pop("JAXROTOR_CACHE_DIR", None)  # each process: its own empty cache
                cmd = [sys.executable, __file__, "--worker", js, "--save", npz, "--duration"]
                cmd += [str(duration), "--modes", *map(str, modes)]
                subprocess.run(cmd, env=env, check=True, cwd=tmp)
                got[side].append((json.loads(Path(js).read_text()), dict(np.load(npz))))
        loads.append(C.load_average())
    out: dict = {"duration": duration, "rounds": rounds, "load": loads, "runs": {}}
    for label in got["after"][0][0]["runs"]:
        row = {}
        for side in sides:
            row[side] = C.median([r[0]["runs"][label]["warm"] for r in got[side]])
            row[side + "_first"] = C.median([r[0]["runs"][label]["first"] for r in got[side]])
        a, b = got["after"][0][1][label], got["before"][0][1][label]
        row["difference"] = float(np.abs(a - b).max() / np.abs(b).max())
        row["steps"] = got["after"][0][0]["runs"][label]["steps"]
        out["runs"][label] = row
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs (about a minute)")
    ap.add_argument("--compressor", action="store_true", help="also compressor_example")
    ap.add_argument("--duration", type=float, help="turbo-chiller run-up duration (s)")
    ap.add_argument(
        "--modes", type=int, nargs="+", default=[16, 40], help="modes of the reduced run-ups"
    )
    ap.add_argument("--json", help="write the numbers to this file")
    ap.add_argument("--before", help="another checkout: before/after of the chiller run-ups")
    ap.add_argument("--rounds", type=int, default=2, help="before/after rounds (default 2)")
    ap.add_argument("--chiller-only", action="store_true", help="skip the ROSS cases")
    ap.add_argument("--worker", help=argparse.SUPPRESS)  # one side of --before: JSON here
    ap.add_argument("--save", help=argparse.SUPPRESS)  # and the probe histories here
    args = ap.parse_args()
    if args.worker:
        res = chiller_case(args.duration or 30.0, args.modes, 3, save=args.save)
        Path(args.worker).write_text(json.dumps(res))
        return
    quick = args.quick
    repeats = 2 if quick else 5
    info = C.machine()
    print(C.machine_line(info))
    res: dict = {"machine": info, "ross": [], "chiller": None}
    duration = args.duration or (3.0 if quick else 30.0)
    if args.before:
        ab = before_after(args.before, duration, args.modes, args.rounds)
        res["before_after"] = ab
        print()
        print(
            f"Before/after, turbo-chiller run-up {duration:g} s, {ab['rounds']} rounds "
            f"alternating, load average {ab['load'][0]} at the start, {ab['load'][1]} at the end"
        )
        print()
        print(
            "| run | steps | before warm (s) | after warm (s) | before / after | first call "
            "before / after (s) | largest difference |"
        )
        print("|---|---|---|---|---|---|---|")
        for label, row in ab["runs"].items():
            print(
                f"| {label} | {row['steps']} | {row['before']:.2f} | {row['after']:.2f} | "
                f"{row['before'] / row['after']:.2f} | {row['before_first']:.1f} / "
                f"{row['after_first']:.1f} | {row['difference']:.1e} |"
            )
        if args.chiller_only:
            if args.json:
                Path(args.json).write_text(json.dumps(res, indent=2))
            return
    n_t = 2001 if quick else 10001
    if not args.chiller_only:
        res["ross"].append(ross_case("rotor_example", n_t, 0.2 if quick else 1.0, 500.0, repeats))
    if args.compressor:
        res["ross"].append(
            ross_case(
                "compressor_example", 1001 if quick else 5001, 0.1 if quick else 0.5, 800.0, repeats
            )
        )
    res["chiller"] = chiller_case(duration, args.modes, 1 if quick else 3)

    print()
    print("| case | code | time (s) | error vs solve_ivp | ratio |")
    print("|---|---|---|---|---|")
    for r in res["ross"]:
        case = f"{r['case']} ({r['dofs']} DOFs, {r['n_t']} steps)"
        print(
            f"| {case} | ROSS newmark | {r['ross_newmark']:.3f} | {r['err_ross_newmark']:.2e} | "
            f"ROSS / jaxrotor warm = {r['ross_newmark'] / r['jax_warm']:.0f} |"
        )
        print(
            f"| {case} | ROSS lsim (default) | {r['ross_lsim']:.3f} | "
            f"{r['err_ross_lsim']:.2e} | {r['ross_lsim'] / r['jax_warm']:.0f} |"
        )
        print(
            f"| {case} | jaxrotor Newmark, first call | {r['jax_first']:.3f} | "
            f"{r['err_jax']:.2e} | {r['ross_newmark'] / r['jax_first']:.1f} |"
        )
        print(
            f"| {case} | jaxrotor Newmark, warm | {r['jax_warm']:.4f} | {r['err_jax']:.2e} | "
            f"jaxrotor vs ROSS newmark: {r['jax_vs_ross_newmark']:.1e} |"
        )
        print(
            f"| {case} | solve_ivp DOP853 | {r['solve_ivp']:.3f} | reference | "
            f"{r['solve_ivp'] / r['jax_warm']:.0f} |"
        )
    c = res["chiller"]
    for label, row in c["runs"].items():
        err = row.get("reduction_error_max")
        print(
            f"| turbo-chiller run-up {c['duration']:g} s ({row['size']} DOFs, {row['steps']} "
            f"steps) | jaxrotor {label}, warm | {row['warm']:.2f} | "
            + ("-" if err is None else f"reduction error {err:.1e}")
            + f" | first call {row['first']:.2f} s |"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
