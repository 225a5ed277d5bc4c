"""Shared helpers of the benchmark scripts: machine description, timing, peak memory, RESULTS.md.

Kept free of jax and ROSS imports, so that worker subprocesses can set their environment (BLAS
threads, XLA flags) before importing either.
"""

from __future__ import annotations

import ctypes
import datetime
import importlib.metadata
import json
import os
import pathlib
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from typing import Any

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "RESULTS.md"
#: A worker prints one line starting with this, followed by its JSON result.
RESULT_TAG = "@@RESULT@@ "


def quiet_ross() -> Any:
    """Import ROSS without the REFPROP chatter its dependency ``ccp`` prints (C level) on import
    (file descriptors 1 and 2 muted while it imports; warnings ignored from then on)."""
    import warnings

    warnings.filterwarnings("ignore")
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import ross
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (devnull, *saved):
            os.close(fd)
    return ross


def version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def machine() -> dict[str, str]:
    """CPU model and logical cores (/proc/cpuinfo), memory (/proc/meminfo), load, versions."""
    info = {
        "cpu": platform.processor() or "unknown",
        "cores": str(os.cpu_count()),
        "memory": "unknown",
        "load": "n/a",
    }
    try:
        lines = pathlib.Path("/proc/cpuinfo").read_text().splitlines()
        models = [ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("model name")]
        if models:
            info["cpu"], info["cores"] = models[0], str(len(models))
    except OSError:
        pass
    try:
        for ln in pathlib.Path("/proc/meminfo").read_text().splitlines():
            if ln.startswith("MemTotal:"):
                info["memory"] = f"{int(ln.split()[1]) / 2**20:.1f} GiB"
    except OSError:
        pass
    info["load"] = load_average()
    info["python"] = platform.python_version()
    for key, dist in (
        ("jax", "jax"),
        ("jaxlib", "jaxlib"),
        ("numpy", "numpy"),
        ("scipy", "scipy"),
        ("ross", "ross-rotordynamics"),
    ):
        info[key] = version(dist)
    return info


def load_average() -> str:
    try:
        return " ".join(pathlib.Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "n/a"


def machine_line(info: dict[str, str]) -> str:
    return (
        f"Machine: {info['cpu']}, {info['cores']} logical cores, {info['memory']} "
        f"(/proc/cpuinfo, /proc/meminfo), shared with other jobs; Python {info['python']}, "
        f"jax {info['jax']} (jaxlib {info['jaxlib']}, CPU), numpy {info['numpy']}, scipy "
        f"{info['scipy']}, ROSS (ross-rotordynamics) {info['ross']}."
    )


def now() -> str:
    return datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")


def timed(fn: Callable[[], Any], repeats: int, setup: Callable[[], Any] | None = None):
    """(median seconds, all times, last result) of ``repeats`` calls of ``fn``."""
    times, result = [], None
    for _ in range(repeats):
        if setup is not None:
            setup()
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times, result


def median(xs: Sequence[float]) -> float:
    return float(statistics.median(xs))


# ------------------------------------------------------------------ memory (Linux)
def _status_kib(field: str) -> int:
    for ln in pathlib.Path("/proc/self/status").read_text().splitlines():
        if ln.startswith(field + ":"):
            return int(ln.split()[1])
    raise RuntimeError(f"/proc/self/status has no {field}")


def reset_peak_rss() -> None:
    """Give freed heap back to the OS, then reset the peak resident set (VmHWM) to the RSS.

    Without ``malloc_trim`` memory freed by an earlier call stays resident and a later call
    reusing it would not raise the peak. Linux (clear_refs "5", since 4.0) and glibc.
    """
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass
    pathlib.Path("/proc/self/clear_refs").write_text("5")


#: For memory workers: serve every allocation of 128 KiB or more with mmap (glibc), so that
#: freeing it returns it to the OS at once and peaks are not hidden by reused heap.
MALLOC_ENV = {"MALLOC_MMAP_THRESHOLD_": "131072", "MALLOC_TRIM_THRESHOLD_": "131072"}


def rss_bytes() -> int:
    return 1024 * _status_kib("VmRSS")


def peak_rss_bytes() -> int:
    return 1024 * _status_kib("VmHWM")


# ------------------------------------------------------------------ workers
def emit(result: dict) -> None:
    """Print a worker's result for ``run_worker``."""
    print(RESULT_TAG + json.dumps(result), flush=True)


def run_worker(
    args: Sequence[str], *, env: dict[str, str] | None = None, timeout: float = 900
) -> dict:
    """Run ``python args...`` in a fresh process; return the JSON it ``emit``-ed."""
    full_env = dict(os.environ)
    full_env["PYTHONPATH"] = os.pathsep.join([str(ROOT), full_env.get("PYTHONPATH", "")])
    full_env.update(env or {})
    # A worker starts with an EMPTY persistent compilation cache (jaxrotor switches one on by
    # default), so that "first call" means a cold compile; a caller that measures the cache
    # passes JAXROTOR_CACHE_DIR (or JAX's own cache variable) itself.
    own = {"JAXROTOR_CACHE_DIR", "JAX_COMPILATION_CACHE_DIR", "JAXROTOR_CACHE"}
    empty = None
    if not own & set(env or {}):
        empty = tempfile.mkdtemp(prefix="jaxrotor-bench-xla-")
        full_env["JAXROTOR_CACHE_DIR"] = empty
        full_env.pop("JAX_COMPILATION_CACHE_DIR", None)
    try:
        proc = subprocess.run(
            [sys.executable, *args],
            env=full_env,
            capture_output=True,
            text=True,
            timeout=timeout,
            cwd=ROOT,
        )
    finally:
        if empty is not None:
            shutil.rmtree(empty, ignore_errors=True)
    for ln in proc.stdout.splitlines():
        if ln.startswith(RESULT_TAG):
            return json.loads(ln[len(RESULT_TAG) :])
    raise RuntimeError(
        f"worker {' '.join(args)} failed (exit {proc.returncode}):\n"
        f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    )


# ------------------------------------------------------------------ RESULTS.md
def write_section(heading: str, text: str) -> None:
    """Replace (or append) the section ``heading`` of RESULTS.md, keeping all others."""
    old = RESULTS.read_text() if RESULTS.exists() else "# Benchmark results\n"
    lines = old.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if ln.strip() == heading), None)
    if start is None:
        new = old.rstrip("\n") + "\n\n" + text
    else:
        end = next(
            (i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines)
        )
        rest = "".join(lines[end:])
        new = "".join(lines[:start]) + text + ("\n" + rest if rest else "")
    # atomically: a killed benchmark never leaves RESULTS.md half written
    tmp = RESULTS.with_name(f".{RESULTS.name}.{os.getpid()}.tmp")
    tmp.write_text(new)
    os.replace(tmp, RESULTS)


def table(header: Sequence[str], rows: Sequence[Sequence[Any]], align: str | None = None) -> str:
    """A Markdown table; ``align`` one of 'l'/'r' per column (default: first left, rest right)."""
    align = align or "l" + "r" * (len(header) - 1)
    out = [
        "| " + " | ".join(header) + " |",
        "|" + "|".join(":---" if a == "l" else "---:" for a in align) + "|",
    ]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)
