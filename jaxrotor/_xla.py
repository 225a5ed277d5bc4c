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
``=suite`` adds LLVM's optimisation level 1 (``--xla_backend_optimization_level=1``; XLA's
default is 3) as well, for runs whose time is mostly compilation: the test suite
(``tests/conftest.py``). Measured as a compiler option on the sweep, 2026-12-18: level 1
compiles in 0.7-0.75x the CPU of level 3 and runs as fast; level 0 compiles in 0.3x but runs
1.6-7x slower (a Reynolds bearing solve 7.7x), so the suite does not use it (its rounding once
broke the API 617 mode tracking near a crossing; the tracking no longer depends on rounding,
``tests/test_api617.py`` passes at levels 0, 1 and 3). The flags go into
``XLA_FLAGS``, which JAX reads once, when it starts its backend (the first computation of the
process), and which then holds for every JAX program of the process; if the backend has started
already, they have no effect. They are added only for the jaxlib versions measured
(``TESTED``: XLA aborts on a flag it does not know, and another jaxlib may have removed one), and
never when ``XLA_FLAGS`` names the flag already. Results: another code generator rounds
differently in the last bits, as another CPU would; they agree to the solves' own error estimates.
"""

from __future__ import annotations

import os
import re
from importlib import metadata

ENV = "JAXROTOR_XLA_FAST_COMPILE"
FLAG = "--xla_cpu_use_fusion_emitters=false"
#: Added with ``JAXROTOR_XLA_FAST_COMPILE=suite`` (module docstring), unless XLA_FLAGS names it.
SUITE_FLAG = "--xla_backend_optimization_level=1"
#: jaxlib (major, minor) versions on which ``FLAG`` was measured.
TESTED: tuple[tuple[int, int], ...] = ((0, 10),)
_SUITE = "suite"
_ON = {"1", "on", "true", "yes", _SUITE}
_OFF = {"0", "off", "false", "no"}

#: Why ``FLAG`` was or was not added (``configure``).
reason = "not configured yet"


def _major_minor(version: str) -> tuple[int, ...]:
    out = []
    for part in version.split(".")[:2]:
        m = re.match(r"\d+", part)
        out.append(int(m.group()) if m else -1)
    return tuple(out)


def configure(default: bool = False) -> bool:
    """Add ``FLAG`` to ``XLA_FLAGS`` if asked (``JAXROTOR_XLA_FAST_COMPILE``, else ``default``)
    and it applies (module docstring); True if added."""
    global reason
    asked = os.environ.get(ENV, "").strip().lower()
    if asked in _OFF or (asked not in _ON and not default):
        reason = "XLA's default code generator"
        return False
    current = os.environ.get("XLA_FLAGS", "")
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
    os.environ["XLA_FLAGS"] = " ".join([current, *added]).strip()
    reason = f"added {' '.join(added)} to XLA_FLAGS (jaxlib {version})"
    return True
