"""``import jaxrotor`` adds XLA's classic CPU code generator flag to ``XLA_FLAGS`` only where it
was measured, and never over the user's own setting (``jaxrotor._xla``)."""

from __future__ import annotations

import os

import pytest

from jaxrotor import _xla

#: XLA_FLAGS as the run was started (conftest and jaxrotor add theirs after): the user's own
_USER_FLAGS = os.environ.get("JAXROTOR_TEST_USER_XLA_FLAGS", "")


@pytest.fixture
def env(monkeypatch):
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    monkeypatch.delenv(_xla.ENV, raising=False)
    monkeypatch.delenv(_xla.MARK, raising=False)
    monkeypatch.setattr(_xla, "lowered", _xla.lowered)  # configure() sets it: restored after
    return monkeypatch


def test_added_for_a_tested_jaxlib_when_asked(env):
    env.setattr(_xla.metadata, "version", lambda name: "0.10.2")
    env.setenv("XLA_FLAGS", "--xla_cpu_max_isa=AVX2")
    assert not _xla.configure()  # the library's default: XLA's own code generator
    assert os.environ["XLA_FLAGS"] == "--xla_cpu_max_isa=AVX2"
    env.setenv(_xla.ENV, "0")
    assert not _xla.configure(default=True)  # "never" wins over the CLI's default
    env.setenv(_xla.ENV, "1")
    assert _xla.configure()
    assert os.environ["XLA_FLAGS"] == f"--xla_cpu_max_isa=AVX2 {_xla.FLAG}"
    assert "added" in _xla.reason


def test_suite_adds_its_llvm_level_unless_named(env):
    env.setattr(_xla.metadata, "version", lambda name: "0.10.2")
    env.setenv(_xla.ENV, "suite")
    assert _xla.configure()
    assert os.environ["XLA_FLAGS"] == f"{_xla.FLAG} {_xla.SUITE_FLAG}"
    assert _xla.lowered and _xla.hot_options() == {"xla_backend_optimization_level": 1}
    # a process it starts (an xdist worker, a notebook kernel) inherits XLA_FLAGS and the mark:
    # the same settings, recognised as jaxrotor's (the hot level holds there too), not re-added
    flags = os.environ["XLA_FLAGS"]
    env.setattr(_xla, "lowered", False)
    assert _xla.configure() and _xla.lowered and os.environ["XLA_FLAGS"] == flags
    assert "inherited" in _xla.reason
    env.delenv(_xla.MARK)  # the same flags without the mark: the user's, kept as they are
    assert not _xla.configure() and not _xla.lowered and os.environ["XLA_FLAGS"] == flags
    env.setenv("XLA_FLAGS", "--xla_backend_optimization_level=2")
    assert _xla.configure()  # the user's level is kept; the emitters flag is still added
    assert os.environ["XLA_FLAGS"] == f"--xla_backend_optimization_level=2 {_xla.FLAG}"
    assert not _xla.lowered and _xla.hot_options() is None  # nor is a hot program's raised
    env.setenv(_xla.ENV, "1")
    env.delenv("XLA_FLAGS")
    assert _xla.configure() and _xla.hot_options() is None  # only the suite lowers the level


def test_a_hot_program_asks_xla_for_the_hot_level_only_where_the_level_was_lowered(env):
    """``jit_hot`` is ``jax.jit`` with ``compiler_options=hot_options()`` at the top level: the
    options reach ``jax.jit`` (recorded), the program compiles and runs with them (XLA accepts
    the option) to the same values as the plain program, and inside another ``jit`` (where
    JAX refuses compile options) the plain program is used."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    def f(x):
        return jnp.sin(x) * 2.0

    seen = []
    real_jit = jax.jit

    def recording_jit(fun, **kwargs):
        seen.append(kwargs.get("compiler_options"))
        return real_jit(fun, **kwargs)

    env.setattr(jax, "jit", recording_jit)
    x = jnp.linspace(0.0, 1.0, 5)
    env.setattr(_xla, "lowered", True)
    hot = _xla.jit_hot(f)
    env.setattr(_xla, "lowered", False)
    plain = _xla.jit_hot(f)
    # the hot wrapper holds a plain program for nested calls, then the options' one
    assert seen == [None, {"xla_backend_optimization_level": _xla.HOT_LEVEL}, None]
    # XLA's sin is a polynomial evaluated in a few operations; another LLVM level may contract
    # them into FMAs differently, each changing the result by an ulp or so: 16 eps bounds it
    eps = np.finfo(np.float64).eps
    np.testing.assert_allclose(np.asarray(hot(x)), np.asarray(plain(x)), rtol=16 * eps, atol=0)
    # inside another program JAX refuses compile options: the plain program is inlined there
    nested = real_jit(lambda v: hot(v) + 1.0)(x)
    np.testing.assert_allclose(np.asarray(nested), np.asarray(plain(x)) + 1.0, rtol=16 * eps)


@pytest.mark.parametrize("version", ["0.9.1", "0.11.0", "1.0.0", "dev"])
def test_not_added_for_another_jaxlib(env, version):
    env.setattr(_xla.metadata, "version", lambda name: version)
    assert not _xla.configure(default=True)
    assert "XLA_FLAGS" not in os.environ and "not one it was measured on" in _xla.reason


def test_the_users_setting_wins(env):
    env.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=true")
    assert not _xla.configure(default=True)
    assert os.environ["XLA_FLAGS"] == "--xla_cpu_use_fusion_emitters=true"


def test_it_is_in_force_in_this_test_process():
    # conftest asks for it before any JAX computation, so the suite runs with the flag (unless
    # the run asked for XLA's defaults, as `make test-isa` does, or set the flag itself)
    flags = os.environ.get("XLA_FLAGS", "")
    if os.environ.get(_xla.ENV) not in ("1", "suite") or "fusion_emitters=true" in flags:
        pytest.skip("XLA's defaults requested for this run")
    if _xla._major_minor(_xla.metadata.version("jaxlib")) not in _xla.TESTED:
        pytest.skip("this jaxlib is not one the flag was measured on: XLA's defaults")
    assert _xla.FLAG in os.environ["XLA_FLAGS"]
    if os.environ.get(_xla.ENV) == "suite" and "optimization_level" not in _USER_FLAGS:
        assert _xla.SUITE_FLAG in os.environ["XLA_FLAGS"]
        # and the hot programs' level is raised here too, in an xdist worker as in pytest itself
        assert _xla.lowered and _xla.hot_options() is not None
