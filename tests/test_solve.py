"""The solve package: solver objects, the one error estimate, gradients, status codes, throw."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from helpers import (
    EPS,
    SCE_FACTOR,
    assert_close_by_estimate,
    cached_rig,
    estimate_bound,
    uniform_shaft,
    within,
)

import jaxrotor as jr
from jaxrotor import assembly, solve
from jaxrotor.design import objectives
from jaxrotor.examples import jeffcott
from jaxrotor.solve import status as st


def _shaft_system(n: int = 12):
    shaft = uniform_shaft(n, name="rotor", diameter=0.06)
    brg = dict(kxx=1e7, kyy=2e7, kxy=1e6, cxx=1e3, cyy=1.5e3)
    return jr.System(
        shafts=[shaft],
        bearings=[jr.Bearing("rotor", 0, **brg), jr.Bearing("rotor", n, **brg)],
        disks=[jr.Disk("rotor", n // 2, mass=8.0, Ip=0.05, It=0.03)],
    )


SPEED, FREQ = 300.0, 250.0


def _formed(layout, pad):
    """D and its bound at (SPEED, FREQ) in a storage, compiled once (op-by-op dispatch of the
    assembly would compile ~80 small programs per storage)."""

    def formed(s):
        mats = assembly.assemble_unjitted(s, SPEED, layout=layout)
        return solve.dynamic_stiffness(mats, FREQ, pad=pad), solve.stiffness_bound(mats, FREQ)

    return jax.jit(formed)


def _operators():
    """(solver, D, bound, rhs, lateral, to_global) in each storage, same equations."""
    system = _shaft_system()
    rng = np.random.default_rng(7)
    f_glob = rng.standard_normal((system.n_dof, 2)) + 1j * rng.standard_normal((system.n_dof, 2))
    out = {}
    for name in ("dense", "block"):
        obj = solve.solver_object(system, name)
        layout = getattr(obj, "layout", None)
        pad = None if layout is None else jnp.asarray(layout.padding_identity())

        d, bound = _formed(layout, pad)(system)
        if layout is None:
            rhs, back = jnp.asarray(f_glob), (lambda x: x)
        else:
            bound = bound + pad
            rhs, back = layout.to_blocks(jnp.asarray(f_glob)), layout.from_blocks
        out[name] = (obj, d, bound, rhs, solve.lateral_mask(system.n_dof, layout), back)
    dense_d = np.asarray(out["dense"][1])
    return system, out, dense_d, f_glob


_SOLVERS: dict = {}


def _solver(obj, lateral):
    """``solve.linear_solve`` with ``obj`` and ``lateral``, compiled once per solver."""
    key = type(obj).__name__
    if key not in _SOLVERS:
        _SOLVERS[key] = jax.jit(lambda d, r, b: solve.linear_solve(obj, d, r, b, lateral))
    return _SOLVERS[key]


@pytest.fixture(scope="module")
def ops():
    return _operators()


def test_dynamic_stiffness_is_formed_in_one_place(ops):
    system, _, dense_d, _ = ops
    # the public function and the fixture's own composition of assembly and
    # solve.dynamic_stiffness (another program, fused in another order): the same sums of
    # element contributions, so equal to a few roundings of the largest entry of the row's
    # bound (contributions of a node cancel in the off-diagonal entries)
    m0 = assembly.assemble(system, SPEED)
    bound = np.asarray(solve.stiffness_bound(m0, FREQ)).max(axis=1, keepdims=True)
    got = np.asarray(assembly.dynamic_stiffness(system, SPEED, FREQ))
    within(np.abs(got - dense_d), 8 * EPS * bound, "dynamic stiffness, jit vs eager")
    m = assembly.assemble(system, SPEED)
    at_rest = solve.dynamic_stiffness(m, 0.0, at_rest=True)
    np.testing.assert_array_equal(np.asarray(at_rest), np.asarray(m.M))


@pytest.mark.parametrize("name", ["dense", "block"])
def test_solvers_agree_with_scipy_within_their_own_estimate(ops, name):
    system, out, dense_d, f_glob = ops
    obj, d, bound, rhs, lateral, back = out[name]
    sol = _solver(obj, lateral)(d, rhs, bound)
    assert sol.status.shape == (2,) and np.all(np.asarray(sol.status) == st.OK)
    err = np.asarray(sol.error_estimate)
    assert np.all(err < 1e-10), err  # a damped model: ~1e-14 (cond of D x u)
    # backward error at rounding level: a handful of unit roundoffs (block: its own check)
    assert np.all(np.asarray(sol.backward_error) <= solve.BLOCK_BACKWARD_TOL)
    ref = scipy.linalg.solve(dense_d, f_glob)  # (n_dof, 2), LAPACK zgesv
    x = np.asarray(back(sol.value))
    # both are accurate to the estimate; scipy's own estimate is the same (same equations,
    # same rounding model): compare with the estimate counted twice
    assert_close_by_estimate(x.T, ref.T, err, err, f"{name} vs scipy")


@pytest.mark.parametrize("name", ["dense", "block"])
def test_factorise_once_solve_many_and_transpose(ops, name):
    _, out, dense_d, _ = ops
    obj, d, _, rhs, _, back = out[name]
    f = obj.init(d)
    x = obj.apply(f, rhs)
    y = obj.transpose_apply(f, rhs)
    xg, yg, bg = (np.asarray(back(v)) for v in (x, y, rhs))
    # residuals of A x = b and A^T y = b relative to |A| |x| + |b|: backward stable solves
    # (dense LU with partial pivoting; the block LU refines nothing here, so allow the
    # backward-error check's level, BLOCK_BACKWARD_TOL)
    for a, v in ((dense_d, xg), (dense_d.T, yg)):
        r = np.abs(a @ v - bg).max(0)
        scale = (np.abs(a) @ np.abs(v) + np.abs(bg)).max(0)
        within(r, solve.BLOCK_BACKWARD_TOL * scale, f"{name} residual")


def test_host_dense_solver(ops):
    """``solve.HostDense`` (numpy and LAPACK, the host eigen-solves' LU): backward stable on the
    complex dynamic stiffness, ``Solution`` and status as the traced solvers give them, and an
    exactly singular matrix flagged ``NON_FINITE``, not raised or returned as numbers."""
    _, _, dense_d, f_glob = ops
    sol = solve.linear_solve_host(dense_d, f_glob)
    assert sol.status.shape == (2,) and np.all(sol.status == st.OK)
    # LU with partial pivoting is backward stable: residual within a handful of unit roundoffs
    # of |A| |x| + |b| (the level the traced dense LU is held to above, BLOCK_BACKWARD_TOL)
    r = np.abs(dense_d @ sol.value - f_glob).max(0)
    scale = (np.abs(dense_d) @ np.abs(sol.value) + np.abs(f_glob)).max(0)
    within(r, solve.BLOCK_BACKWARD_TOL * scale, "host residual")
    singular = np.array([[1.0, 2.0], [2.0, 4.0]])
    bad = solve.linear_solve_host(singular, np.eye(2))
    assert np.all(bad.status == st.NON_FINITE)


@pytest.mark.parametrize("name", ["dense", "block"])
def test_gradient_matches_central_differences(ops, name):
    _, out, _, _ = ops
    obj, d, bound, rhs, lateral, back = out[name]
    # positive weights: no cancellation in the sum, so f is as accurate as the solve
    c = jnp.asarray(np.random.default_rng(1).uniform(0.5, 1.5, np.asarray(back(rhs)).shape))

    def f(scale_d, scale_b):
        x = solve.linear_solve(obj, d * scale_d, rhs * scale_b, bound, lateral).value
        return jnp.sum(c * jnp.abs(back(x)) ** 2)

    # each compiled once (op-by-op, the three would dispatch ~150 small programs)
    g = jax.jit(jax.grad(f, argnums=(0, 1)))(1.0, 1.0)
    gf = jax.jit(jax.jacfwd(f, argnums=(0, 1)))(1.0, 1.0)
    f = jax.jit(f)
    # f(s_d, s_b) = (s_b / s_d)^2 f(1, 1) exactly: df/ds_d = -2 f, df/ds_b = 2 f, to the
    # rounding of the solve (its error estimate, < 1e-10) and of the sums (n eps)
    f0 = float(f(1.0, 1.0))
    for got in (g, gf):
        within(abs(float(got[0]) + 2 * f0), 1e-9 * abs(f0), f"{name} d/d scale_D")
        within(abs(float(got[1]) - 2 * f0), 1e-9 * abs(f0), f"{name} d/d scale_b")
    # central difference, h = 1e-4, of f = s^-2 f0: truncation exactly 2 f0 (1/(1-h^2)^2 - 1)
    # ~ 4 h^2 f0; rounding: f carries the solve's relative error (2 x its estimate, |x|^2)
    h = 1e-4
    err = float(np.max(_solver(obj, lateral)(d, rhs, bound).error_estimate))
    fd = (float(f(1.0 + h, 1.0)) - float(f(1.0 - h, 1.0))) / (2 * h)
    bound_fd = 4.01 * h**2 * abs(f0) + 2 * SCE_FACTOR * (err + EPS) * abs(f0) / h
    within(abs(float(g[0]) - fd), bound_fd, f"{name} FD")


@pytest.mark.parametrize("name", ["dense", "block"])
def test_second_derivatives_and_hessian_vector_product(ops, name):
    """Second derivatives through ``linear_solve`` (its jvp rule is itself differentiable)
    against the exact Hessian of ``f(s_d, s_b) = (s_b / s_d)^2 f(1, 1)``."""
    _, out, _, _ = ops
    obj, d, bound, rhs, lateral, back = out[name]
    c = jnp.asarray(np.random.default_rng(1).uniform(0.5, 1.5, np.asarray(back(rhs)).shape))

    def f(p):
        x = solve.linear_solve(obj, d * p[0], rhs * p[1], bound, lateral).value
        return jnp.sum(c * jnp.abs(back(x)) ** 2)

    p0, v = jnp.ones(2), jnp.asarray([0.3, -0.7])
    # forward over reverse (a Hessian-vector product) for both solvers; the full Hessian by
    # forward over forward and reverse over reverse for the dense one (the rules are those of
    # linear_solve, common to both solvers; each mode costs a compile, so the block solver is
    # checked in the mode a Newton-Krylov design step uses)
    modes = {"hvp": lambda p: jax.jvp(jax.grad(f), (p,), (v,))[1]}
    if name == "dense":
        modes["fwd-over-fwd"] = jax.jacfwd(jax.jacfwd(f))
        modes["rev-over-rev"] = jax.jacrev(jax.jacrev(f))
    got = jax.jit(lambda p: (f(p), {k: g(p) for k, g in modes.items()}))(p0)  # one program
    f0 = float(got[0])
    exact = np.array([[6.0, -4.0], [-4.0, 2.0]]) * f0
    # every entry is a sum without cancellation of terms c |x|^2, c |dx|^2, c Re(x* d2x) with
    # |dx| = |x|, |d2x| = 2 |x| at p0 (at most 6 f0 in all), each from a chain of at most 3
    # solves of relative error <= the estimate (SCE_FACTOR: the estimate's reliability), plus
    # the rounding of the sums
    err = float(np.max(_solver(obj, lateral)(d, rhs, bound).error_estimate))
    tol = (SCE_FACTOR * 3 * (err + EPS) + 16 * EPS) * 6 * abs(f0)
    for label, h in got[1].items():
        ref = exact @ np.asarray(v) if label == "hvp" else exact
        within(np.abs(np.asarray(h) - ref), tol, f"{name} second derivatives {label}")


def test_second_derivative_of_a_response_against_differences():
    """d^2 |Z| / d Omega^2 of the damped Jeffcott through the whole sweep (assembly, force,
    solve) against a Richardson-extrapolated second difference (before the fix the rule's
    stop-gradient factors gave -3.7e-7 against 1.3e-5)."""
    model = jeffcott.build(zeta=0.02)
    wn = jeffcott.natural_frequency()

    def amp(w):
        resp = jr.unbalance_response(model.system, model.unbalances, w[None], throw=False)
        return jnp.abs(resp.dof_amplitudes("rotor", 0, "u")[0, 0])

    w0 = 0.8 * wn
    h = 1.0  # rad/s; the response varies on the scale of the distance to the peak, 63 rad/s
    grid = w0 + h * np.arange(-2, 3)
    resp = jr.unbalance_response(model.system, model.unbalances, grid)
    fv = np.abs(np.asarray(resp.dof_amplitudes("rotor", 0, "u"))[:, 0])
    err = float(np.max(np.asarray(resp.error_estimate)))

    got = float(jax.jit(jax.hessian(amp))(jnp.asarray(w0)))  # forward over reverse
    d_h = (fv[3] - 2 * fv[2] + fv[1]) / h**2
    d_2h = (fv[4] - 2 * fv[2] + fv[0]) / (2 * h) ** 2
    rich = (4 * d_h - d_2h) / 3
    # error model: D(h) = f'' + h^2 f''''/12 + O(h^4), so |D(2h) - D(h)| / 3 estimates D(h)'s
    # truncation, which exceeds that of the extrapolation (O(h^4), (h / 63)^2 smaller); the
    # rounding of the extrapolation is (4/3 * 4 / h^2 + 1/3 * 4 / (2h)^2) = 5.67 / h^2 times
    # the error of one value of |Z| (the solve's estimate, SCE_FACTOR reliability, + rounding)
    delta_f = (SCE_FACTOR * err + 16 * EPS) * np.max(fv)
    tol = abs(d_2h - d_h) / 3 + 5.67 * delta_f / h**2
    assert abs(rich) > 100 * tol  # the check is meaningful: f'' is well resolved
    within(abs(got - rich), tol, "d2|Z|/dOmega2 vs differences")


def test_status_near_singular_and_throw(monkeypatch):
    model = jeffcott.build(zeta=0.0)
    wn = jeffcott.natural_frequency()
    speeds = np.array([0.5, 1.0, 2.0]) * wn  # the middle point is exactly sqrt(k/m)
    with pytest.raises(jr.SingularResponseError, match="near-singular"):
        jr.unbalance_response(model.system, model.unbalances, speeds)
    resp = jr.unbalance_response(model.system, model.unbalances, speeds, throw=False)
    code = np.asarray(resp.status)
    assert code[0] == st.OK and code[2] == st.OK
    assert code[1] & st.NEAR_SINGULAR
    assert not bool(resp.ok[1]) and bool(resp.ok[0])
    # the same status under jit, vmap and grad (throw=False: nothing raised, status returned)
    run = jax.jit(
        lambda sp: jr.unbalance_response(model.system, model.unbalances, sp, throw=False).status
    )
    np.testing.assert_array_equal(np.asarray(run(jnp.asarray(speeds))), code)
    many = jax.vmap(run)(jnp.stack([jnp.asarray(speeds), jnp.asarray(speeds) * 0.9]))
    np.testing.assert_array_equal(np.asarray(many[0]), code)
    assert np.all(np.asarray(many[1]) == st.OK)  # off the resonance

    def radius(mag):
        unb = [jr.Unbalance(u.shaft, u.node, mag, u.angle) for u in model.unbalances]
        r = jr.unbalance_response(model.system, unb, jnp.asarray(speeds[[0, 2]]), throw=False)
        return r.max_radius("rotor", 0)[0], r.status

    # jitted: one program, not one per operation of an eager (op-by-op) gradient; the value
    # comes from the same program (an eager call would compile a sweep of its own)
    ((r0, code_g), g) = jax.jit(jax.value_and_grad(radius, has_aux=True))(1e-4)
    assert np.all(np.asarray(code_g) == st.OK)
    # the radius is linear in the unbalance: d r / d m = r / m exactly (to rounding)
    r0 = float(r0)
    within(abs(float(g) - r0 / 1e-4), 1e-12 * r0 / 1e-4, "grad under throw=False")


def test_status_outside_a_bearing_table_in_traced_code():
    system = cached_rig()
    unb = [jr.Unbalance("driver", 2, 1e-4)]
    # the driven bearing's table covers driven speeds to 6000 rad/s: driver 1732 rad/s
    inside, outside = 1000.0, 1900.0
    with pytest.raises(ValueError, match="speed table"):
        jr.unbalance_response(system, unb, [outside])

    def status(sp):
        return jr.unbalance_response(system, unb, sp, throw=False, solver="dense").status

    code = np.asarray(jax.jit(status)(jnp.asarray([inside, outside])))
    assert code[0] == st.OK
    assert code[1] & st.OUT_OF_TABLE and code[1] & st.NON_FINITE
    assert "outside a bearing table" in st.describe(int(code[1]))


def test_objectives_throw_and_status_under_jit_vmap_grad():
    model = jeffcott.build(zeta=0.0)
    wn = jeffcott.natural_frequency()
    probe = ("rotor", 0)
    bad = np.array([0.5, 1.0, 2.0]) * wn
    with pytest.raises(jr.SingularResponseError):
        objectives.probe_radii(model.system, model.unbalances, bad, probe)
    with pytest.raises(jr.SingularResponseError):
        objectives.peak_radius(model.system, model.unbalances, bad, probe)
    r, code = objectives.probe_radii(model.system, model.unbalances, bad, probe, throw=False)
    assert np.asarray(code)[1] & st.NEAR_SINGULAR and np.asarray(code)[0] == st.OK
    v, c = objectives.peak_radius(model.system, model.unbalances, bad, probe, throw=False)
    assert int(c) & st.NEAR_SINGULAR
    g = objectives.peak_radius_grad(model.system, model.unbalances, bad, probe, throw=False)
    assert int(g.status) & st.FAILED
    damped = jeffcott.build(zeta=0.02)
    good = np.array([0.5, 0.8, 2.0]) * wn
    u0 = damped.unbalances[0]

    def peak(mag):
        unb = [jr.Unbalance(u0.shaft, u0.node, mag, u0.angle)]
        return objectives.peak_radius(damped.system, unb, good, probe, throw=False)

    # value, status and gradient under jit, in one program (one compile, not one for the value
    # and one for the gradient; jitted: not one program per operation of an eager gradient)
    ((value, code), dv) = jax.jit(jax.value_and_grad(peak, has_aux=True))(1e-4)
    assert int(code) == st.OK and np.isfinite(float(value))
    values, codes = jax.vmap(peak)(jnp.asarray([1e-4, 2e-4]))
    assert np.all(np.asarray(codes) == st.OK)
    # the peak radius is linear in the unbalance: ratio 2 to rounding (a few eps)
    within(abs(float(values[1]) / float(values[0]) - 2.0), 8 * EPS, "vmap, linear")
    dcode = peak(1e-4)[1]
    # d peak / d m = peak / m exactly (linear), to a few roundings
    within(abs(float(dv) - float(value) / 1e-4), 8 * EPS * float(value) / 1e-4, "grad")
    # central difference of a linear function: no truncation, rounding ~ eps peak / h
    h = 1e-7
    fd = (float(peak(1e-4 + h)[0]) - float(peak(1e-4 - h)[0])) / (2 * h)
    within(abs(float(dv) - fd), 1e3 * EPS * float(value) / h, "peak gradient vs FD")
    assert int(dcode) == st.OK


def test_block_check_failure_is_redone_dense_and_flagged():
    shaft = uniform_shaft(10, name="rotor", diameter=0.06, shear=False, rotary_inertia=False)
    brg = dict(kxx=1e7, kyy=1e7, cxx=1e3, cyy=1e3)
    system = jr.System(
        shafts=[shaft],
        bearings=[jr.Bearing("rotor", 6, **brg), jr.Bearing("rotor", 10, **brg)],
        disks=[jr.Disk("rotor", 8, mass=3.0, Ip=0.0, It=0.0)],
    )
    lay = solve.blocktri.block_layout(system)
    m = assembly.assemble(system, 0.0)
    lead = np.flatnonzero(lay.position < 3 * lay.block)
    kk = np.asarray(m.K)[np.ix_(lead, lead)]
    mm = np.asarray(m.M)[np.ix_(lead, lead)]
    w_star = float(np.sqrt(scipy.linalg.eigh(kk, mm, eigvals_only=True)[0]))
    unb = [jr.Unbalance("rotor", 8, 1e-4)]
    speeds = np.array([0.5 * w_star, w_star, 1.3 * w_star])
    resp = jr.unbalance_response(system, unb, speeds, solver="block")
    code = np.asarray(resp.status)
    assert resp.solver == "block+dense:1" and code[1] == st.REFINED_DENSE, code
    assert code[0] == st.OK and code[2] == st.OK
    # the objectives retry densely on the host and say so
    r, c = objectives.probe_radii(system, unb, speeds, ("rotor", 8), throw=False, solver="block")
    assert np.all(np.asarray(c) & st.REFINED_DENSE) and not np.any(st.failed(c))
    dense = jr.unbalance_response(system, unb, speeds, solver="dense")
    err = np.asarray(dense.error_estimate)
    assert_close_by_estimate(resp.amplitudes, dense.amplitudes, err, err, "redo")
    within(
        np.abs(np.asarray(r) - np.asarray(dense.max_radius("rotor", 8))),
        estimate_bound(err[:, 0], err[:, 0], np.asarray(dense.max_radius("rotor", 8))),
        "radii after retry",
    )
    assert SCE_FACTOR > 1


def test_grid_helpers():
    assert solve.grid_bucket(600) == 640 and solve.bucket_batch(640, 64) == 64
    assert solve.equal_batches(10, 4) == 4
    x = np.arange(3.0)
    np.testing.assert_array_equal(solve.grid.pad_rows(x, 5), [0, 1, 2, 2, 2])
    np.testing.assert_array_equal(solve.grid.window(x, 2, 3), [2, 2, 2])
    out = solve.grid.batched_map(lambda s: s**2, jnp.arange(7.0), 3)
    np.testing.assert_array_equal(np.asarray(out), np.arange(7.0) ** 2)
    system = _shaft_system()
    with pytest.raises(ValueError, match="strictly increasing"):
        solve.check_grid(system, [2.0, 1.0], "x", increasing=True)
    with pytest.raises(ValueError, match="concrete"):
        jax.jit(lambda s: solve.check_grid(system, s, "x", traced_ok=False))(jnp.ones(2))
    keys, single = solve.probe_keys(system, jr.model.Probe("a", "rotor", 3))
    assert keys == (("rotor", 3),) and single
