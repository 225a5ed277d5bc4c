"""XLA's classic CPU code generator for short-lived processes: the CLI and the test suite.

Almost all of a first call's time is XLA compiling the one program of an analysis (the sweep
of ``unbalance_response``: assembly, the solves, the error estimate, the status), and most of
that is code generation for its 100-200 fused kernels. On the CPU, jaxlib 0.10's default code
generator for fused loops (the MLIR "fusion emitters") takes 1.3-1.7x the CPU time of XLA's
classic LLVM IR emitters on these programs, but its code runs faster on some of them (measured,
``benchmarks/RESULTS.md``, "XLA's CPU fusion emitters": first call 0.63-0.83x with the classic
emitters, warm sweep equal on the ROSS rotor_example and the turbo-chiller, 1.2x slower on the
ROSS compressor). So:

* **The library** (``import jaxrotor``) leaves XLA's defaults: a long session or a Monte Carlo
  run is dominated by warm sweeps.
* **The command line** (``jaxrotor run``, ``demo``, ...) uses the classic emitters: a CLI process
  compiles each program once and runs it a few times, so its time is the compile.
* **The test suite** uses them too (``tests/conftest.py``); ``make test-isa`` reruns the
  numerically sensitive modules under XLA's defaults, so the shipped code generator is tested.

``JAXROTOR_XLA_FAST_COMPILE=1`` asks for the classic emitters anywhere, ``=0`` never, and
``=suite`` adds LLVM's optimisation level 0 (``--xla_backend_optimization_level=0``; XLA's
default is 3) as well, for runs whose time is mostly compilation: the test suite
(``tests/conftest.py``). Measured as a compiler option, 2026-12-18: level 1 compiles in
0.7-0.75x the CPU of level 3 and runs as fast; level 0 compiles in 0.3x and runs 1.6-3x slower
on the sweeps, which in the suite run on a few speeds each (whole test files side by side on
the 2-core machine: 0.67-0.68x the CPU of level 1 for the block-solver and solve tests). Its
code is unoptimised, though, and the programs that iterate over large arrays run 5-20x slower
at level 0 (a Reynolds solve of a bearing's film on a fine mesh: 0.31 s against 0.06 s at
level 1): those are marked **hot** (``jit_hot``, e.g. ``jaxrotor.bearings``' batched
equilibria) and compiled at level 1 (``HOT_LEVEL``, a per-program XLA option) in a process
where ``suite`` lowered the level. Everywhere else ``jit_hot`` is ``jax.jit``, unchanged.
(Level 0 once broke the API 617 mode tracking near a crossing by its rounding; the tracking no
longer depends on rounding, ``tests/test_api617.py`` passes at levels 0, 1 and 3.) The flags go
into ``XLA_FLAGS``, which JAX reads once, when it starts its backend (the first computation of
the process), and which then holds for every JAX program of the process; if the backend has
started already, they have no effect. They are added only for the jaxlib versions measured
(``TESTED``: XLA aborts on a flag it does not know, and another jaxlib may have removed one), and
never when ``XLA_FLAGS`` names the flag already (nor is a hot program's level raised then: the
user's level holds). Results: another code generator or level rounds differently in the last
bits, as another CPU would; they agree to the solves' own error estimates.
"""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Callable
from importlib import metadata
from typing import Any

ENV = "JAXROTOR_XLA_FAST_COMPILE"
FLAG = "--xla_cpu_use_fusion_emitters=false"
#: Added with ``JAXROTOR_XLA_FAST_COMPILE=suite`` (module docstring), unless XLA_FLAGS names it.
SUITE_FLAG = "--xla_backend_optimization_level=0"
#: LLVM level of the programs marked hot (``jit_hot``) where ``SUITE_FLAG`` was added.
HOT_LEVEL = 1
#: jaxlib (major, minor) versions on which ``FLAG`` was measured.
TESTED: tuple[tuple[int, int], ...] = ((0, 10),)
_SUITE = "suite"
_ON = {"1", "on", "true", "yes", _SUITE}
_OFF = {"0", "off", "false", "no"}

#: Why ``FLAG`` was or was not added (``configure``).
reason = "not configured yet"
#: The flags ``configure`` added, in the environment of the processes this one starts (pytest's
#: workers, notebook kernels, CLI subprocesses), which inherit ``XLA_FLAGS`` with them: there
#: they are recognised as jaxrotor's, not the user's (``lowered`` holds in the child too).
MARK = "JAXROTOR_XLA_ADDED"
#: True where ``configure`` added ``SUITE_FLAG`` (then ``jit_hot`` raises hot programs' level).
lowered = False


def _major_minor(version: str) -> tuple[int, ...]:
    out = []
    for part in version.split(".")[:2]:
        m = re.match(r"\d+", part)
        out.append(int(m.group()) if m else -1)
    return tuple(out)


def configure(default: bool = False) -> bool:
    """Add ``FLAG`` to ``XLA_FLAGS`` if asked (``JAXROTOR_XLA_FAST_COMPILE``, else ``default``)
    and it applies (module docstring); True if added."""
    global reason, lowered
    lowered = False
    asked = os.environ.get(ENV, "").strip().lower()
    if asked in _OFF or (asked not in _ON and not default):
        reason = "XLA's default code generator"
        return False
    current = os.environ.get("XLA_FLAGS", "")
    inherited = os.environ.get(MARK, "").split()
    if inherited and set(inherited) <= set(current.split()):
        # a process started by one that jaxrotor configured: the same settings, already in force
        lowered = asked == _SUITE and SUITE_FLAG in inherited
        reason = f"{' '.join(inherited)} inherited from the parent process"
        return True
    if "xla_cpu_use_fusion_emitters" in current:
        reason = "XLA_FLAGS names xla_cpu_use_fusion_emitters already: yours is kept"
        return False
    try:
        version = metadata.version("jaxlib")
    except metadata.PackageNotFoundError:
        reason = "jaxlib's version is unknown: XLA's defaults"
        return False
    if _major_minor(version) not in TESTED:
        reason = f"jaxlib {version} is not one it was measured on: XLA's defaults"
        return False
    added = [FLAG]
    if asked == _SUITE and "xla_backend_optimization_level" not in current:
        added.append(SUITE_FLAG)
        lowered = True
    os.environ["XLA_FLAGS"] = " ".join([current, *added]).strip()
    os.environ[MARK] = " ".join(added)
    reason = f"added {' '.join(added)} to XLA_FLAGS (jaxlib {version})"
    return True


def hot_options() -> dict[str, int] | None:
    """The XLA compile options of a hot program (module docstring): LLVM level ``HOT_LEVEL``
    where ``configure`` lowered the process's level, else None (XLA's and the user's settings)."""
    return {"xla_backend_optimization_level": HOT_LEVEL} if lowered else None


def jit_hot(fun: Callable | None = None, **jit_kwargs: Any) -> Any:
    """``jax.jit`` for a program whose run time, not its compile time, dominates (a Reynolds
    solve on a fine mesh, a long iteration): called at the top level, compiled with
    ``hot_options()``. Also usable as ``@jit_hot(static_argnames=...)``. The options are read
    when the function is wrapped (``import jaxrotor`` configures the level before its modules
    are imported). JAX accepts compile options only on a top-level program: called inside a
    trace (another ``jit``, ``scan``, ``eval_shape``, or a transformation), the plain
    ``jax.jit`` is used, inlined into that program, whose options hold."""
    if fun is None:
        return functools.partial(jit_hot, **jit_kwargs)
    import jax

    plain = jax.jit(fun, **jit_kwargs)
    options = hot_options()
    if options is None:
        return plain
    # the top-level test is JAX's own (jax._src.core); ``options`` is not None only on the
    # jaxlib versions ``configure`` was measured on (``TESTED``)
    from jax._src import core

    hot = jax.jit(fun, compiler_options=options, **jit_kwargs)

    @functools.wraps(fun)
    def call(*args: Any, **kwargs: Any) -> Any:
        return (hot if core.trace_state_clean() else plain)(*args, **kwargs)

    call.lower = hot.lower  # type: ignore[attr-defined]
    call.eval_shape = plain.eval_shape  # type: ignore[attr-defined]
    return call
