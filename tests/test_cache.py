"""The persistent XLA compilation cache that ``import jaxrotor`` switches on (jaxrotor._cache).

Each case runs in fresh Python processes (the cache is configured at import and read at the first
compile), with the cache folder and switches set through the environment.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent

# A jeffcott sweep (one compiled function); prints the amplitudes' bytes (hex), the cache status
# and the number of persistent-cache hits and misses this process had.
SCRIPT = r"""
import json, sys
import jax
hits, misses = [], []
jax.monitoring.register_event_listener(
    lambda e, **k: hits.append(e) if e == "/jax/compilation_cache/cache_hits"
    else misses.append(e) if e == "/jax/compilation_cache/cache_misses" else None)
import numpy as np, jaxrotor as jr
from jaxrotor import _cache
from jaxrotor.examples import jeffcott
m = jeffcott.build()
compile = "--no-compile" not in sys.argv
speeds = np.linspace(0.0, 2000.0, 37)
resp = jr.unbalance_response(m.system, m.unbalances, speeds) if compile else None
print(json.dumps({
    "z": np.asarray(resp.amplitudes).tobytes().hex() if compile else None,
    "status": _cache.status(), "hits": len(hits), "misses": len(misses),
    "jax_dir": jax.config.jax_compilation_cache_dir,
}))
"""


def _env(updates: dict[str, str]) -> dict[str, str]:
    env = dict(os.environ)
    for k in (
        "JAXROTOR_CACHE",
        "JAXROTOR_CACHE_DIR",
        "JAXROTOR_CACHE_MAX_MB",
        "JAX_COMPILATION_CACHE_DIR",
        "JAX_ENABLE_COMPILATION_CACHE",
    ):
        env.pop(k, None)
    env.update(updates)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _start(updates: dict[str, str], *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, *args],
        env=_env(updates),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _result(proc: subprocess.Popen) -> dict:
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


def test_processes_at_once_share_the_cache_and_cached_results_are_bit_identical(tmp_path):
    env = {"JAXROTOR_CACHE_DIR": str(tmp_path)}
    # two cold processes at once on one empty folder (the file lock keeps them apart) ...
    cold = [_result(p) for p in [_start(env), _start(env)]]
    # ... then a warm one, and one with the cache switched off, at once
    warm, off = (
        _result(p)
        for p in [
            _start(env),
            _start({"JAXROTOR_CACHE": "off", "JAXROTOR_CACHE_DIR": str(tmp_path / "unused")}),
        ]
    )
    folder = pathlib.Path(warm["status"]["folder"])
    assert warm["status"]["jaxrotor_configured"] and folder.parent == tmp_path
    assert folder.name.startswith("jaxrotor-") and "_jax-" in folder.name and "_cpu-" in folder.name
    # the folder starts empty, so the first of the two to compile a program misses it; the other
    # may find it on disk if it gets there later (how the two interleave is the scheduler's: on
    # a busy machine one may start after the other has finished), so only the sum is certain,
    # and that each consulted the cache
    assert sum(c["misses"] for c in cold) > 0 and all(c["hits"] + c["misses"] > 0 for c in cold)
    assert warm["status"]["entries"] > 0
    assert warm["hits"] > 0 and warm["misses"] == 0  # everything came from the cache
    # an executable loaded from disk is the one compiled: results identical bit for bit, and
    # equal to a process without any cache
    assert cold[0]["z"] == cold[1]["z"] == warm["z"] == off["z"]
    assert off["status"]["folder"] is None and off["hits"] == 0
    assert not (tmp_path / "unused").exists()


def test_users_own_jax_cache_wins(tmp_path):
    own = tmp_path / "mine"
    out = _result(
        _start(
            {"JAX_COMPILATION_CACHE_DIR": str(own), "JAXROTOR_CACHE_DIR": str(tmp_path / "x")},
            "--no-compile",
        )
    )
    assert out["jax_dir"] == str(own)
    assert not out["status"]["jaxrotor_configured"] and "JAX's own cache" in out["status"]["reason"]
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("value", ["0", "-5", "abc", "inf", "nan"])
def test_bad_size_bound_names_the_variable(value, monkeypatch):
    from jaxrotor import _cache

    monkeypatch.setenv("JAXROTOR_CACHE_MAX_MB", value)
    with pytest.raises(ValueError, match="JAXROTOR_CACHE_MAX_MB"):
        _cache._max_bytes()


def test_size_bound_and_clear(tmp_path, monkeypatch):
    from jaxrotor import _cache

    monkeypatch.setenv("JAXROTOR_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("JAXROTOR_CACHE_MAX_MB", "2.5")
    assert _cache._max_bytes() == 2_500_000
    sub = _cache.cache_dir()
    sub.mkdir(parents=True)
    (sub / "k-cache").write_bytes(b"x" * 10)
    other = tmp_path / "not-ours"
    other.mkdir()
    assert _cache.clear() == 10
    assert not sub.exists() and other.exists()  # only jaxrotor's own version folders go


def test_cache_command(tmp_path, capsys):
    from jaxrotor import _cache, cli

    assert cli.main(["cache"]) == 0
    out = capsys.readouterr().out
    st = _cache.status()
    assert st["folder"] in out and f"{st['entries']} entries" in out
