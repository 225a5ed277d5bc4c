"""The persistent XLA compilation cache that ``import jaxrotor`` switches on.

Almost all of a first call's time in a new process is tracing and XLA compilation. JAX can keep
compiled executables on disk (its persistent compilation cache); jaxrotor turns it on, in a
per-user folder, so that a second ``jaxrotor run`` (or a second notebook, or a second test run)
loads what the first one compiled.

Where: ``$JAXROTOR_CACHE_DIR`` if set, else the platform's usual cache folder
(``$XDG_CACHE_HOME/jaxrotor/xla`` or ``~/.cache/jaxrotor/xla`` on Linux,
``~/Library/Caches/jaxrotor/xla`` on macOS, ``%LOCALAPPDATA%\\jaxrotor\\Cache\\xla`` on
Windows), in a subfolder named after the jaxrotor, jax and jaxlib versions and the host CPU
(``cache_dir()``).

It is left alone when:

* ``JAXROTOR_CACHE`` is ``0``, ``off``, ``false`` or ``no`` (jaxrotor then configures nothing);
* the user has configured JAX's cache already (``JAX_COMPILATION_CACHE_DIR`` or
  ``jax.config.update("jax_compilation_cache_dir", ...)`` before ``import jaxrotor``), or has
  switched it off (``JAX_ENABLE_COMPILATION_CACHE=false``): their settings win.

Why it is safe:

* **Keyed.** JAX's own key hashes the lowered program, the compile options, the XLA flags
  (``XLA_FLAGS``), the backend and the jaxlib version. It does not include the host CPU, and XLA
  compiles CPU code for the host's instruction set (an AVX-512 executable would crash or differ
  on a CPU without it, e.g. with a home folder shared between machines). The subfolder name
  therefore adds a hash of the CPU's model and feature flags, and the jaxrotor/jax/jaxlib
  versions (so an upgrade starts a fresh folder instead of growing an old one).
* **Several processes at once.** A size bound turns on JAX's LRU eviction, which takes a file
  lock (the ``filelock`` package) around every read and write, so concurrent processes never
  read a half-written entry.
* **Bounded.** ``JAXROTOR_CACHE_MAX_MB`` (default 1024) caps the folder; the least recently
  used entries are evicted beyond it.
* **Results are unchanged.** A cached executable is the very binary a fresh compile produces
  (tested: ``tests/test_cache.py`` compares a cold and a warm process bit for bit).

``jaxrotor cache`` prints the folder and its size; ``jaxrotor cache --clear`` empties it.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import platform
import shutil
import sys

from ._version import __version__

ENV_SWITCH = "JAXROTOR_CACHE"
ENV_DIR = "JAXROTOR_CACHE_DIR"
ENV_MAX_MB = "JAXROTOR_CACHE_MAX_MB"
DEFAULT_MAX_MB = 1024.0
_OFF = {"0", "off", "false", "no"}

#: The folder this process uses (set by ``configure``), or None when jaxrotor configured none.
_active: pathlib.Path | None = None
#: Why the cache is not jaxrotor's (``status()``), when it is not.
_reason = "not configured yet"


def default_root() -> pathlib.Path:
    """The platform's usual per-user cache folder for jaxrotor's XLA cache (before versions)."""
    env = os.environ.get(ENV_DIR)
    if env:
        return pathlib.Path(env).expanduser()
    home = pathlib.Path.home()
    if sys.platform == "darwin":
        base = home / "Library" / "Caches" / "jaxrotor"
    elif os.name == "nt":
        local = os.environ.get("LOCALAPPDATA")
        base = (pathlib.Path(local) if local else home / "AppData" / "Local") / "jaxrotor" / "Cache"
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (pathlib.Path(xdg) if xdg else home / ".cache") / "jaxrotor"
    return base / "xla"


def _cpu_identity() -> str:
    """The host CPU's model and instruction-set flags (what XLA's CPU code depends on)."""
    parts = [platform.machine(), platform.processor()]
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                key = line.split(":", 1)[0].strip()
                if key in ("model name", "flags", "Features", "CPU part"):
                    parts.append(line.strip())
                if key in ("flags", "Features"):  # the first core's lines are enough
                    break
    except OSError:
        pass
    return "\n".join(parts)


def cache_key() -> str:
    """The subfolder name: jaxrotor, jax and jaxlib versions plus a hash of the host CPU."""
    import jax
    import jaxlib

    cpu = hashlib.sha256(_cpu_identity().encode()).hexdigest()[:12]
    return f"jaxrotor-{__version__}_jax-{jax.__version__}_jaxlib-{jaxlib.__version__}_cpu-{cpu}"


def cache_dir() -> pathlib.Path:
    """The folder jaxrotor's cache uses in this environment (whether or not it is active)."""
    return default_root() / cache_key()


def _max_bytes() -> int:
    raw = os.environ.get(ENV_MAX_MB, "")
    try:
        mb = float(raw) if raw else DEFAULT_MAX_MB
    except ValueError:
        mb = -1.0
    if not mb > 0 or mb == float("inf"):
        raise ValueError(
            f"{ENV_MAX_MB}={raw!r}: give the cache's size bound in megabytes, a positive "
            f"number (default {DEFAULT_MAX_MB:g}); set {ENV_SWITCH}=off to switch the cache off."
        )
    return int(mb * 1e6)


def configure() -> pathlib.Path | None:
    """Switch JAX's persistent compilation cache on in ``cache_dir()`` unless told otherwise
    (module docstring). Returns the folder, or None when jaxrotor left the cache alone."""
    global _active, _reason
    import jax

    if os.environ.get(ENV_SWITCH, "").strip().lower() in _OFF:
        _active, _reason = None, f"switched off by {ENV_SWITCH}={os.environ[ENV_SWITCH]}"
        return None
    if jax.config.jax_compilation_cache_dir is not None:
        _active, _reason = (
            None,
            (
                f"JAX's own cache is configured (jax_compilation_cache_dir="
                f"{jax.config.jax_compilation_cache_dir}); jaxrotor leaves it alone"
            ),
        )
        return None
    if not jax.config.jax_enable_compilation_cache:
        _active, _reason = None, "JAX's cache is switched off (jax_enable_compilation_cache)"
        return None
    max_bytes = _max_bytes()
    path = cache_dir()
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        _active, _reason = None, f"cache folder {path} is not writable ({err})"
        return None
    jax.config.update("jax_compilation_cache_dir", str(path))
    jax.config.update("jax_compilation_cache_max_size", max_bytes)
    # jaxrotor's compiles are many and short (0.05-2 s each): cache every one of them.
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)
    _active, _reason = path, "active"
    return path


def status() -> dict:
    """The cache's folder, whether jaxrotor configured it (and why not), entries and bytes."""
    import jax

    folder = _active or (
        pathlib.Path(jax.config.jax_compilation_cache_dir)
        if jax.config.jax_compilation_cache_dir
        else None
    )
    entries, size = 0, 0
    if folder is not None and folder.is_dir():
        for f in folder.glob("*-cache"):
            entries += 1
            size += f.stat().st_size
    return {
        "folder": None if folder is None else str(folder),
        "jaxrotor_configured": _active is not None,
        "reason": _reason,
        "entries": entries,
        "bytes": size,
        "max_bytes": _max_bytes() if _active is not None else None,
    }


def clear() -> int:
    """Delete jaxrotor's cache subfolders of every version under ``default_root()`` (only the
    ``jaxrotor-*`` folders it made, nothing else there); returns the bytes freed. JAX's own
    cache, when the user configured one, is not touched."""
    root = default_root()
    freed = 0
    if not root.is_dir():
        return 0
    for sub in root.glob("jaxrotor-*_jax-*"):
        if sub.is_dir() and not sub.is_symlink():
            freed += sum(f.stat().st_size for f in sub.rglob("*") if f.is_file())
            shutil.rmtree(sub)
    return freed
