"""Command line: ``jaxrotor run MODEL``, ``jaxrotor demo``, ``jaxrotor sensitivity MODEL``,
``jaxrotor examples``, ``jaxrotor cache [--clear]``.

MODEL is a TOML model file (see docs/model-format.md) or the name of a shipped example. Speeds on
the command line are in rpm (driver); everything is converted to SI here, at the edge.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

from . import units


def _load(model: str):
    from .examples import EXAMPLES, load_example

    if model in EXAMPLES:
        return load_example(model)
    path = pathlib.Path(model)
    if not path.exists():
        raise SystemExit(
            f"jaxrotor: {model!r} is neither a model file nor an example; examples: "
            f"{', '.join(sorted(EXAMPLES))}."
        )
    from .io.toml import load

    return load(path)


def _speed_range(args, model):
    if args.speed_range is None:
        return None
    lo, hi = args.speed_range
    if not (0 <= lo < hi):
        raise SystemExit(f"jaxrotor: --speed-range needs 0 <= LO < HI (rpm), got {lo} {hi}.")
    return float(units.rpm_to_rad_s(lo)), float(units.rpm_to_rad_s(hi))


def _run(args) -> int:
    from .report import analyse, headline, stderr_progress, write_report

    try:
        model = _load(args.model)
    except ValueError as err:
        print(f"jaxrotor: cannot load {args.model!r}:\n{err}", file=sys.stderr)
        return 2
    from .examples import EXAMPLES

    folder = args.model if args.model in EXAMPLES else model.name
    out = pathlib.Path(args.out) / (folder if args.subfolder else "")
    if args.n_speeds < 2 or args.n_campbell < 2:
        print("jaxrotor: --n-speeds and --n-campbell must be at least 2.", file=sys.stderr)
        return 2
    try:
        res = analyse(
            model,
            n_speeds=args.n_speeds,
            speed_range=_speed_range(args, model),
            n_campbell=args.n_campbell,
            progress=stderr_progress,
        )
    except ValueError as err:
        print(f"jaxrotor: {err}", file=sys.stderr)
        return 2
    write_report(res, out, progress=stderr_progress)
    print(headline(res))
    print(f"report written to {out}/report.html")
    return 0


def _sensitivity(args) -> int:
    import json

    from .sensitivity import format_report, sensitivity_report

    try:
        model = _load(args.model)
        rep = sensitivity_report(
            model,
            probes=args.probe or None,
            n_speeds=args.n_speeds,
            speed_range=_speed_range(args, model),
            top=args.top,
        )
    except ValueError as err:
        print(f"jaxrotor: {err}", file=sys.stderr)
        return 2
    print(format_report(rep))
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(rep, indent=2) + "\n")
    return 0


def _cache_command(args) -> int:
    from . import _cache

    if args.clear:
        freed = _cache.clear()
        print(f"cleared {_cache.default_root()} ({freed / 1e6:.1f} MB)")
        return 0
    st = _cache.status()
    if st["folder"] is None:
        print(f"no persistent compilation cache: {st['reason']}")
        return 0
    who = "jaxrotor's" if st["jaxrotor_configured"] else "JAX's own (configured by you)"
    print(f"{who} compilation cache: {st['folder']}")
    bound = f" of {st['max_bytes'] / 1e6:.0f} MB" if st["max_bytes"] else ""
    print(f"{st['entries']} entries, {st['bytes'] / 1e6:.1f} MB{bound}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="jaxrotor", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="analyse a model file or example and write a report")
    run.add_argument("model", help="TOML model file or example name")
    run.add_argument("--out", default="out", help="output folder (default: out)")
    run.add_argument(
        "--speed-range",
        nargs=2,
        type=float,
        metavar=("LO", "HI"),
        help="driver speed range in rpm (default: the model's)",
    )
    run.add_argument("--n-speeds", type=int, default=600, help="speeds in the sweep")
    run.add_argument("--n-campbell", type=int, default=41, help="speeds in the Campbell diagram")
    run.add_argument(
        "--no-subfolder",
        dest="subfolder",
        action="store_false",
        help="write into --out itself, not --out/<model name>",
    )

    demo = sub.add_parser("demo", help="the turbo-chiller analysis -> OUT/turbo-chiller/")
    demo.add_argument("--out", default="out")
    demo.add_argument("--n-speeds", type=int, default=600)
    demo.add_argument("--n-campbell", type=int, default=41)

    sens = sub.add_parser(
        "sensitivity", help="ranked d ln(peak)/d ln(p) of each probe's peak response"
    )
    sens.add_argument("model", help="TOML model file or example name")
    sens.add_argument("--probe", action="append", help="probe name (repeatable; default all)")
    sens.add_argument(
        "--speed-range",
        nargs=2,
        type=float,
        metavar=("LO", "HI"),
        help="driver speed range in rpm (default: the model's)",
    )
    sens.add_argument("--n-speeds", type=int, default=200)
    sens.add_argument("--top", type=int, default=10, help="parameters listed per probe")
    sens.add_argument("--json", help="also write the ranking to this JSON file")

    sub.add_parser("examples", help="list the shipped examples")

    cache = sub.add_parser(
        "cache", help="where the compilation cache is and how big (JAXROTOR_CACHE=off disables it)"
    )
    cache.add_argument("--clear", action="store_true", help="delete jaxrotor's cache folders")

    args = parser.parse_args(argv)
    if args.command == "examples":
        from .examples import EXAMPLES

        print("\n".join(sorted(EXAMPLES)))
        return 0
    if args.command == "cache":
        return _cache_command(args)
    if args.command == "sensitivity":
        return _sensitivity(args)
    if args.command == "demo":
        args.model, args.speed_range, args.subfolder = "turbo-chiller", None, True
    return _run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
