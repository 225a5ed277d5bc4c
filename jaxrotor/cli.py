"""Command line: ``jaxrotor run MODEL``, ``jaxrotor demo``, ``jaxrotor sensitivity MODEL``,
``jaxrotor api617 MODEL``, ``jaxrotor transient MODEL``, ``jaxrotor examples``,
``jaxrotor cache [--clear]``.

MODEL is a TOML model file (see docs/model-format.md) or the name of a shipped example. Speeds on
the command line are in rpm (driver); everything is converted to SI here, at the edge.

Failures: every error is one line ``jaxrotor: ...`` on stderr (messages that list several
places, such as a singular response, continue on indented lines) and a non-zero exit: 2 for a
bad model, argument or output folder, 1 for a failure while writing, 130 for Ctrl-C and 143 for
SIGTERM. The output folder is checked before the analysis starts, and the report is written
atomically (``jaxrotor.report.write_report``), so an interrupted run leaves the previous report
as it was. Set ``JAXROTOR_TRACEBACK=1`` to see the traceback of an unexpected error.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import pathlib
import signal
import sys
from collections.abc import Collection, Iterator

from . import _xla, units

#: Upper bounds on the grid sizes: a sweep of more speeds than this is never needed for a report
#: (the response curves are plotted at ~1000 px) and would only exhaust memory.
MAX_SPEEDS = 100_000
MAX_CAMPBELL = 2_000


class _Fail(Exception):
    """A CLI failure: the message (one line) and the exit status."""

    def __init__(self, message: str, status: int = 2) -> None:
        super().__init__(message)
        self.status = status


class _Terminated(BaseException):
    """Raised by the SIGTERM handler so that the atomic writers clean up on the way out."""


@contextlib.contextmanager
def _failures(out: pathlib.Path | None = None, prefix: str = "") -> Iterator[None]:
    """A ``ValueError`` in the block becomes a ``_Fail`` (status 2) with its message after
    ``prefix``; with ``out``, an ``OSError`` becomes a failure to write the report to ``out``
    (status 1)."""
    try:
        yield
    except ValueError as err:
        raise _Fail(f"{prefix}{err}") from None
    except OSError as err:
        if out is None:
            raise
        raise _Fail(f"cannot write the report to {str(out)!r}: {err.strerror or err}.", 1) from None


def _written(out: pathlib.Path, *lines: str) -> int:
    """Print ``lines`` and where the report is; the exit status 0."""
    for line in lines:
        print(line)
    print(f"report written to {out}/report.html")
    return 0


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

    with _failures(prefix=f"cannot load {model!r}: "):
        return load(path)


def _speed_range(args, model):
    if args.speed_range is None:
        return None
    lo, hi = args.speed_range
    if not (0 <= lo < hi) or hi == float("inf"):
        raise SystemExit(f"jaxrotor: --speed-range needs 0 <= LO < HI (rpm), got {lo} {hi}.")
    return float(units.rpm_to_rad_s(lo)), float(units.rpm_to_rad_s(hi))


def _grid_size(value: int, flag: str, most: int) -> int:
    if not 2 <= value <= most:
        raise _Fail(f"{flag} must be between 2 and {most}, got {value}.")
    return value


def _report_folder(
    args, model, examples: Collection[str] | None = None, suffix: str = ""
) -> pathlib.Path:
    """The report folder: --out, plus (unless --no-subfolder) a subfolder named after the
    shipped example or input (``examples``, default the shipped examples) or, safely, after the
    model, and ``suffix``."""
    from .examples import EXAMPLES
    from .report import safe_folder_name

    names = EXAMPLES if examples is None else examples
    folder = args.model if args.model in names else safe_folder_name(model.name)
    return (
        pathlib.Path(args.out) / f"{folder}{suffix}" if args.subfolder else pathlib.Path(args.out)
    )


def _out_folder(args, model, examples: Collection[str] | None = None) -> pathlib.Path:
    """``_report_folder``, checked (``report.check_out_dir``) before the analysis."""
    from .report import check_out_dir

    with _failures():
        return check_out_dir(_report_folder(args, model, examples))


def _run(args) -> int:
    from .report import analyse, headline, stderr_progress, write_report

    n_speeds = _grid_size(args.n_speeds, "--n-speeds", MAX_SPEEDS)
    n_campbell = _grid_size(args.n_campbell, "--n-campbell", MAX_CAMPBELL)
    model = _load(args.model)
    speed_range = _speed_range(args, model)
    out = _out_folder(args, model)  # checked before minutes of analysis
    with _failures():
        res = analyse(
            model,
            n_speeds=n_speeds,
            speed_range=speed_range,
            n_campbell=n_campbell,
            progress=stderr_progress,
        )
    with _failures(out):
        write_report(res, out, progress=stderr_progress)
    return _written(out, headline(res))


def _sensitivity(args) -> int:
    import json

    from ._atomic import write_text
    from .design.sensitivity import format_report, sensitivity_report

    n_speeds = _grid_size(args.n_speeds, "--n-speeds", MAX_SPEEDS)
    model = _load(args.model)
    if args.json:
        target = pathlib.Path(args.json)
        if target.is_dir() or not target.parent.is_dir():
            raise _Fail(f"--json {args.json!r}: give a file in an existing folder.")
        if not os.access(target.parent, os.W_OK):
            raise _Fail(f"--json {args.json!r}: the folder is not writable.")
    with _failures():
        rep = sensitivity_report(
            model,
            probes=args.probe or None,
            n_speeds=n_speeds,
            speed_range=_speed_range(args, model),
            top=args.top,
        )
    print(format_report(rep))
    if args.json:
        try:
            write_text(args.json, json.dumps(rep, indent=2, allow_nan=False) + "\n")
        except ValueError as err:  # a NaN or infinity in the ranking
            raise _Fail(f"--json: the ranking holds a non-finite number ({err}).") from None
        except OSError as err:
            raise _Fail(f"cannot write {args.json!r}: {err.strerror or err}.", 1) from None
    return 0


def _api617(args) -> int:
    """``jaxrotor api617 MODEL``: the API 617 lateral analysis of a model file with [api617]
    tables (or a shipped input, ``jaxrotor.examples.api617_inputs``), its report folder and the
    PASS/FAIL table."""
    from .examples.api617_inputs import API617_EXAMPLES
    from .report import stderr_progress

    n_speeds = _grid_size(args.n_speeds, "--n-speeds", MAX_SPEEDS)
    if args.model in API617_EXAMPLES:
        path = API617_EXAMPLES[args.model]
    else:
        path = pathlib.Path(args.model)
        if not path.exists():
            raise _Fail(
                f"{args.model!r} is neither a model file nor a shipped API 617 input; inputs: "
                f"{', '.join(sorted(API617_EXAMPLES))}."
            )
    from .io.toml.api617 import load_api617

    with _failures(prefix=f"cannot load {args.model!r}: "):
        model, spec = load_api617(path)
    out = _out_folder(args, model, API617_EXAMPLES)
    from .design.api617 import api617
    from .report.api617 import verdict_table, write_api617_report

    with _failures():
        res = api617(
            model, spec, n_speeds=n_speeds, gradients=args.gradients, progress=stderr_progress
        )
    with _failures(out):
        write_api617_report(res, out, progress=stderr_progress)
    return _written(out, verdict_table(res))


def _transient(args) -> int:
    from .report import stderr_progress
    from .report.transient import (
        analyse_transient,
        check_out_dir,
        startup_settings,
        write_transient_report,
    )

    if args.run_up is None and not args.startup:
        raise _Fail("transient: give --run-up RPM0 RPM1 and/or --startup.")
    for flag, value in (
        ("--duration", args.duration),
        ("--startup-duration", args.startup_duration),
    ):
        if not (value > 0 and value < float("inf")):
            raise _Fail(f"transient: {flag} must be a positive number of seconds, got {value}.")
    if args.modes is not None and args.modes < 1:
        raise _Fail(f"transient: --modes must be a positive integer, got {args.modes}.")
    model = _load(args.model)
    run_up = None
    if args.run_up is not None:
        lo, hi = args.run_up
        if not (0 <= lo and 0 <= hi and lo != hi) or max(lo, hi) == float("inf"):
            raise _Fail(
                f"transient: --run-up needs two different speeds >= 0 (rpm), got {lo} {hi}."
            )
        run_up = (float(units.rpm_to_rad_s(lo)), float(units.rpm_to_rad_s(hi)))
    settings = None
    if args.startup:
        power = args.power
        if power is None and args.model == "turbo-chiller":
            from .examples import turbo_chiller

            power = turbo_chiller.POWER_W / 1e3
        if power is None or not power > 0:
            raise _Fail("transient: --startup needs the motor's rated power (--power KW).")
        sync = None if args.sync_rpm is None else float(units.rpm_to_rad_s(args.sync_rpm))
        with _failures():
            settings = startup_settings(
                model,
                power=power * 1e3,
                duration=args.startup_duration,
                synchronous_speed=sync,
                breakdown_ratio=args.breakdown,
            )
    out = _report_folder(args, model, suffix="-transient")
    with _failures(out):
        out = check_out_dir(out)
    with _failures(out):
        res = analyse_transient(
            model,
            run_up=run_up,
            duration=args.duration,
            startup=settings,
            modes=args.modes,
            progress=stderr_progress,
        )
        write_transient_report(res, out, progress=stderr_progress)
    return _written(out)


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
    """Run the command line; returns the exit status (errors: one line on stderr, see above)."""
    # before the first computation: a CLI process compiles each program once (jaxrotor._xla)
    _xla.configure(default=True)
    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave SIGTERM alone
        pass
    try:
        return _main(argv)
    except _Fail as err:
        print(f"jaxrotor: {err}", file=sys.stderr)
        return err.status
    except KeyboardInterrupt:
        print(
            "jaxrotor: interrupted; no report was written (a previous one is intact).",
            file=sys.stderr,
        )
        return 130
    except _Terminated:
        print(
            "jaxrotor: terminated; no report was written (a previous one is intact).",
            file=sys.stderr,
        )
        return 143
    except MemoryError:
        print("jaxrotor: out of memory; use fewer speeds (--n-speeds).", file=sys.stderr)
        return 1
    except Exception as err:  # a bug: one line, unless the traceback is asked for
        if os.environ.get("JAXROTOR_TRACEBACK"):
            raise
        msg = str(err).splitlines()[0] if str(err) else ""
        print(
            f"jaxrotor: internal error: {type(err).__name__}: {msg} (please report it; set "
            f"JAXROTOR_TRACEBACK=1 for the traceback).",
            file=sys.stderr,
        )
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _on_sigterm(signum, frame):
    raise _Terminated()


def _speed_range_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--speed-range",
        nargs=2,
        type=float,
        metavar=("LO", "HI"),
        help="driver speed range in rpm (default: the model's)",
    )


def _subfolder_option(parser: argparse.ArgumentParser, suffix: str = "") -> None:
    parser.add_argument(
        "--no-subfolder",
        dest="subfolder",
        action="store_false",
        help=f"write into --out itself, not --out/<model name>{suffix}",
    )


def _main(argv: list[str] | None) -> int:
    parser = argparse.ArgumentParser(prog="jaxrotor", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="analyse a model file or example and write a report")
    run.add_argument("model", help="TOML model file or example name")
    run.add_argument("--out", default="out", help="output folder (default: out)")
    _speed_range_option(run)
    run.add_argument("--n-speeds", type=int, default=600, help="speeds in the sweep")
    run.add_argument("--n-campbell", type=int, default=41, help="speeds in the Campbell diagram")
    _subfolder_option(run)

    demo = sub.add_parser("demo", help="the turbo-chiller analysis -> OUT/turbo-chiller/")
    demo.add_argument("--out", default="out")
    demo.add_argument("--n-speeds", type=int, default=600)
    demo.add_argument("--n-campbell", type=int, default=41)

    sens = sub.add_parser(
        "sensitivity", help="ranked d ln(peak)/d ln(p) of each probe's peak response"
    )
    sens.add_argument("model", help="TOML model file or example name")
    sens.add_argument("--probe", action="append", help="probe name (repeatable; default all)")
    _speed_range_option(sens)
    sens.add_argument("--n-speeds", type=int, default=200)
    sens.add_argument("--top", type=int, default=10, help="parameters listed per probe")
    sens.add_argument("--json", help="also write the ranking to this JSON file")

    api = sub.add_parser(
        "api617", help="API 617 lateral analysis of a model file with [api617] tables"
    )
    api.add_argument("model", help="TOML model file with [api617] tables, or a shipped input")
    api.add_argument("--out", default="out", help="output folder (default: out)")
    api.add_argument("--n-speeds", type=int, default=400, help="speeds of the response grid")
    api.add_argument(
        "--no-gradients",
        dest="gradients",
        action="store_false",
        help="skip the gradients of the margins (the sensitivity table)",
    )
    _subfolder_option(api)

    trn = sub.add_parser(
        "transient", help="run-up through the criticals and/or torsional start-up -> a report"
    )
    trn.add_argument("model", help="TOML model file or example name")
    trn.add_argument(
        "--run-up",
        nargs=2,
        type=float,
        metavar=("RPM0", "RPM1"),
        help="driver speeds (rpm) at the start and the end (RPM1 < RPM0: coast-down)",
    )
    trn.add_argument("--duration", type=float, default=10.0, help="run-up duration (s)")
    trn.add_argument("--modes", type=int, help="modal reduction: modes kept (default: full model)")
    trn.add_argument("--startup", action="store_true", help="torsional start-up from rest")
    trn.add_argument("--startup-duration", type=float, default=2.0, help="start-up duration (s)")
    trn.add_argument("--power", type=float, help="motor rated power (kW) for --startup")
    trn.add_argument("--sync-rpm", type=float, help="motor synchronous speed (rpm; default: 60 Hz)")
    trn.add_argument("--breakdown", type=float, default=2.5, help="breakdown / rated torque")
    trn.add_argument("--out", default="out", help="output folder (default: out)")
    _subfolder_option(trn, "-transient")

    sub.add_parser("examples", help="list the shipped examples")

    cache = sub.add_parser(
        "cache", help="where the compilation cache is and how big (JAXROTOR_CACHE=off disables it)"
    )
    cache.add_argument("--clear", action="store_true", help="delete jaxrotor's cache folders")

    args = parser.parse_args(argv)
    if args.command == "examples":
        from .examples import EXAMPLES
        from .examples.api617_inputs import API617_EXAMPLES

        print("\n".join(sorted(EXAMPLES)))
        print("API 617 inputs (jaxrotor api617 NAME): " + ", ".join(sorted(API617_EXAMPLES)))
        return 0
    if args.command == "cache":
        return _cache_command(args)
    if args.command == "sensitivity":
        return _sensitivity(args)
    if args.command == "api617":
        return _api617(args)
    if args.command == "transient":
        return _transient(args)
    if args.command == "demo":
        args.model, args.speed_range, args.subfolder = "turbo-chiller", None, True
    return _run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
