"""Tests for jaxrotor.blocktri, the block-tridiagonal solver, and its use in unbalance_response.

Every block solve is validated against the dense LU at every speed of the grids here: the
amplitudes agree to rounding (relative to the conditioning the dense error estimate reports), and
an independent numpy residual ``|D z - F| / (|D| |z| + |F|)`` of the block solution, with ``D``
from ``jr.dynamic_stiffness`` (dense assembly), is at rounding level. Gradients of the two solvers
agree (reverse and forward mode) and match central differences. A case built so that a Schur
complement of the block LU is exactly singular (the frequency of an unsupported end segment)
shows that the check is not vacuous: the block solve fails it there and the dense redo gives the
right answer.

Tolerances (tests/helpers.py, "tolerances"): block vs dense (and chunked, Monte Carlo and
redo paths) compare the lateral amplitudes by the two solves' error estimates
(``helpers.estimate_bound``); residuals against ``BLOCK_BACKWARD_TOL``, the block solver's own
acceptance bound; gradients of the two solvers are the same derivative computed by two
backward-stable solves (their error estimates x the sensitivity), and central differences state
their step.
"""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from helpers import (
    EPS,
    SCE_FACTOR,
    assert_close_by_estimate,
    assert_matches_central_difference,
    cached_rig,
    estimate_bound,
    lateral_index,
    replace_leaf,
    uniform_shaft,
    within,
)

import jaxrotor as jr
from jaxrotor import assembly, blocktri
from jaxrotor.analysis import harmonic
from jaxrotor.examples import dual_spool, jeffcott, turbo_chiller
from jaxrotor.io.ross import load_ross_toml

ROSS_FIXTURE = Path(__file__).parent / "data" / "ross_rotor_example.toml"


def _four_shaft_train() -> jr.System:
    """Bull gear driving two pinions (two meshes on one gear node) plus a coaxial stub shaft
    joined by an inter-shaft bearing: every coupling kind in one train."""
    steel = jr.STEEL
    bull = jr.Shaft("bull", lengths=[0.1] * 6, outer_diameters=[0.08] * 6, material=steel)
    p1 = jr.Shaft("p1", lengths=[0.05] * 5, outer_diameters=[0.04] * 5, material=steel)
    p2 = jr.Shaft("p2", lengths=[0.05] * 4, outer_diameters=[0.035] * 4, material=steel)
    stub = jr.Shaft(
        "stub", lengths=[0.05] * 3, outer_diameters=[0.03] * 3, material=steel, speed_ratio=1.0
    )

    def brg(s, n, k=5e7, c=2e3):
        return jr.Bearing(s, n, kxx=k, kyy=1.2 * k, kxy=0.1 * k, kyx=-0.1 * k, cxx=c, cyy=c)

    return jr.System(
        shafts=[bull, p1, p2, stub],
        disks=[
            jr.Disk("bull", 3, mass=20.0, Ip=0.4, It=0.2),
            jr.Disk("p1", 4, mass=1.0, Ip=2e-3, It=1e-3),
            jr.Disk("p2", 0, mass=0.8, Ip=1.5e-3, It=8e-4),
        ],
        bearings=[
            brg("bull", 0),
            brg("bull", 6),
            brg("p1", 0),
            brg("p1", 2),
            brg("p2", 2),
            brg("p2", 4),
            brg("stub", 3),
        ],
        inter_shaft_bearings=[
            jr.InterShaftBearing("bull", 5, "stub", 0, kxx=2e7, kyy=2e7, cxx=500.0, cyy=500.0)
        ],
        gears=[
            jr.GearMesh(
                "bull",
                3,
                "p1",
                1,
                driving_base_radius=0.2,
                driven_base_radius=0.05,
                stiffness=4e8,
                damping=1e3,
            ),
            jr.GearMesh(
                "bull",
                3,
                "p2",
                3,
                driving_base_radius=0.2,
                driven_base_radius=0.04,
                stiffness=3e8,
                damping=1e3,
                center_angle=2.0,
            ),
        ],
    )


def _cases():
    tc = turbo_chiller.build()
    ds = dual_spool.build()
    ross = load_ross_toml(ROSS_FIXTURE)
    rig = cached_rig()
    train = _four_shaft_train()
    return {
        "turbo_chiller": (tc.system, list(tc.unbalances), np.linspace(*tc.speed_range, 41)),
        "turbo_chiller_uncoupled": (
            jr.uncoupled(tc.system),
            list(tc.unbalances),
            np.linspace(*tc.speed_range, 41),
        ),
        "dual_spool": (ds.system, list(ds.unbalances), np.linspace(50.0, 1500.0, 41)),
        "ross_rotor_example": (
            ross.system,
            [jr.Unbalance("rotor", 3, 2e-4, 0.5)],
            np.linspace(10.0, 1000.0, 41),
        ),
        "geared_rig": (
            rig,
            [jr.Unbalance("driver", 2, 1e-4, 0.3), jr.Unbalance("driven", 3, 2e-5, 1.0)],
            np.linspace(110.0, 190.0, 41),
        ),
        "four_shaft_train": (
            train,
            [
                jr.Unbalance("bull", 3, 1e-4),
                jr.Unbalance("p1", 4, 1e-5, 0.5),
                jr.Unbalance("p2", 0, 1e-5, 2.0),
                jr.Unbalance("stub", 1, 1e-5),
            ],
            np.linspace(10.0, 800.0, 41),
        ),
    }


CASES = _cases()


# ----------------------------------------------------------------------------- layout
@pytest.mark.parametrize("name", sorted(CASES))
def test_layout_is_a_permutation_and_block_assembly_equals_dense(name):
    system = CASES[name][0]
    lay = blocktri.block_layout(system)
    pos = np.concatenate([lay.position, lay.padding])
    assert sorted(pos.tolist()) == list(range(lay.size))
    assert lay.block % 5 == 0
    dense_fn = jax.jit(assembly.assemble_unjitted)
    block_fn = jax.jit(lambda s, v: assembly.assemble_unjitted(s, v, layout=lay))
    for speed in (0.0, 123.4):
        dense = dense_fn(system, speed)
        block = block_fn(system, speed)
        for a, b in zip(dense, block, strict=True):
            np.testing.assert_array_equal(np.asarray(lay.dense(b)), np.asarray(a))


def test_layout_block_sizes():
    # a single shaft is tridiagonal by node; the gear puts two nodes in a level; the
    # uncoupled train (no couplings at all) is back to single nodes
    assert blocktri.block_layout(CASES["ross_rotor_example"][0]).block == 5
    assert blocktri.block_layout(CASES["turbo_chiller"][0]).block == 10
    assert blocktri.block_layout(CASES["turbo_chiller_uncoupled"][0]).block == 5
    # four shafts meeting at one gear node and an inter-shaft bearing: levels of up to 4 nodes
    lay = blocktri.block_layout(CASES["four_shaft_train"][0])
    assert lay.block == 20 and lay.n_blocks == 12
    # the layout is cached per structure: a new system of the same structure reuses it
    assert blocktri.block_layout(turbo_chiller.build().system) is blocktri.block_layout(
        CASES["turbo_chiller"][0]
    )


def test_choose_solver():
    assert harmonic.choose_solver(jeffcott.build().system) == "dense"
    assert harmonic.choose_solver(CASES["turbo_chiller"][0]) == "block"
    assert harmonic.choose_solver(jeffcott.build().system, "block") == "block"
    # a single shaft switches to the block solver at 7 nodes (the documented rule)
    six, seven = (jr.System(shafts=[uniform_shaft(n, name="s")]) for n in (5, 6))
    assert harmonic.choose_solver(six) == "dense" and harmonic.choose_solver(seven) == "block"
    with pytest.raises(ValueError, match="solver: must be one of"):
        harmonic.choose_solver(CASES["turbo_chiller"][0], "banded")


# ----------------------------------------------------------------------------- agreement
def _numpy_residual(system, unb, resp) -> np.ndarray:
    """Independent backward error of every (speed, harmonic) solve, dense numpy."""
    out = np.zeros(resp.amplitudes.shape[:2])
    ratios = np.abs(np.asarray(system.speed_ratios()))
    forces = np.asarray(harmonic.force_vectors(system, unb))
    for i, s in enumerate(np.asarray(resp.speeds)):
        for k, r in enumerate(ratios):
            w = r * s
            d = np.asarray(jr.dynamic_stiffness(system, float(s), float(w)))
            z = np.asarray(resp.amplitudes[i, k])
            f = w**2 * forces[k]
            res = np.abs(d @ z - f).max()
            out[i, k] = res / (np.abs(d).sum(axis=1).max() * np.abs(z).max() + np.abs(f).max())
    return out


@pytest.mark.parametrize("name", sorted(CASES))
def test_block_equals_dense_at_every_speed(name):
    system, unb, speeds = CASES[name]
    block = jr.unbalance_response(system, unb, speeds, solver="block")
    dense = jr.unbalance_response(system, unb, speeds, solver="dense")
    assert block.solver == "block", block.solver  # no speed needed the dense redo
    assert np.all(np.asarray(block.residual) <= harmonic.BLOCK_BACKWARD_TOL)
    # the lateral (u, v) amplitudes, which the error estimates measure (at low speed a geared
    # train's free rigid twist makes the twist amplitudes ill-conditioned in both solvers)
    uv = np.flatnonzero(np.isin(np.arange(system.n_dof) % 5, (0, 1)))
    zb, zd = np.asarray(block.amplitudes)[..., uv], np.asarray(dense.amplitudes)[..., uv]
    scale = np.abs(zd).max(axis=2)
    rel = np.abs(zb - zd).max(axis=2) / scale
    # both are accurate to their error estimates (SCE_FACTOR x each, helpers.estimate_bound)
    eb, ed = np.asarray(block.error_estimate), np.asarray(dense.error_estimate)
    within(rel, estimate_bound(eb, ed, 1.0), f"block vs dense {name}")
    assert np.all(rel <= 1e-8), rel.max()  # and these cases are well conditioned (a sanity cap)
    # independent residual check of the block solution, at every speed and harmonic: the
    # block solver accepts backward errors <= BLOCK_BACKWARD_TOL (1e-14, ~90 u); numpy's residual
    # of it adds the rounding of one more product (n terms, normwise: ~u)
    res = _numpy_residual(system, unb, block)
    assert res.max() <= harmonic.BLOCK_BACKWARD_TOL, res.max()
    # the diagnostics tell the same story as the dense ones: two statistical estimates of the
    # same conditioning, each within SCE's factor 10 of the truth, so the dense (pivoted,
    # backward-stable) one is within SCE_FACTOR^2 of the block one. The block estimate applies
    # the unpivoted block factors to its probes, so it also carries their growth, which the
    # solver accepts up to a refined backward error of BLOCK_BACKWARD_TOL (~90 u): its side of
    # the bound grows by BLOCK_BACKWARD_TOL / u (under SSE4.2 the ROSS example gives eb/ed =
    # 103 at 480 rad/s with an actual difference of 1.3e-14). Floor 1e-14: estimates of a few u
    # are rounding noise themselves.
    growth = harmonic.BLOCK_BACKWARD_TOL / (EPS / 2)
    assert np.all(eb <= SCE_FACTOR**2 * growth * np.maximum(ed, 1e-14))
    assert np.all(ed <= SCE_FACTOR**2 * np.maximum(eb, 1e-14))


def test_block_default_for_large_models_and_chunked():
    from jaxrotor.analysis import sweeps

    system, unb, speeds = CASES["turbo_chiller"]
    auto = jr.unbalance_response(system, unb, speeds)
    assert auto.solver == "block"
    chunked = sweeps.chunked_unbalance_response(system, unb, speeds, chunk=16)
    assert chunked.solver == "block"
    # same equations, another batch composition: agreement to the two error estimates
    e_c, e_a = np.asarray(chunked.error_estimate), np.asarray(auto.error_estimate)
    assert_close_by_estimate(chunked.amplitudes, auto.amplitudes, e_c, e_a, "chunked block")


# ----------------------------------------------------------------------------- gradients
GRAD_PATHS = (".gears[0].stiffness", ".bearings[3].kxx")
GRAD_SPEEDS = np.array([120.0, 150.0, 185.0])


def _objective(solver):
    """sum |z|^2 at the driven node 3 over GRAD_SPEEDS, as a function of the vector of the
    GRAD_PATHS parameters (one function for both, so each derivative program compiles once)."""
    system, unb, _ = CASES["geared_rig"]

    def f(x):
        s = system
        for path, xi in zip(GRAD_PATHS, x, strict=True):
            s = replace_leaf(s, path, xi)
        resp = jr.unbalance_response(s, unb, GRAD_SPEEDS, solver=solver)
        z = resp.complex_amplitudes("driven", 3)
        return jnp.sum(jnp.abs(z) ** 2) * 1e12

    return f


@pytest.fixture(scope="module")
def block_gradients():
    """Reverse mode through both solvers and forward mode through the block solver, w.r.t.
    both GRAD_PATHS parameters at once (three compiled programs shared by the two tests)."""
    leaves = {
        jax.tree_util.keystr(p): leaf
        for p, leaf in jax.tree_util.tree_leaves_with_path(CASES["geared_rig"][0])
    }
    x0 = np.array([float(leaves[p]) for p in GRAD_PATHS])
    fb, fd = _objective("block"), _objective("dense")
    gb = np.asarray(jax.jit(jax.grad(fb))(x0))
    gd = np.asarray(jax.jit(jax.grad(fd))(x0))
    gf = np.asarray(jax.jit(jax.jacfwd(fb))(x0))
    return x0, fd, gb, gd, gf


@pytest.mark.parametrize("path", GRAD_PATHS)
def test_block_gradients_equal_dense_and_finite_differences(block_gradients, path):
    x0, fd, gb, gd, gf = block_gradients
    j = GRAD_PATHS.index(path)
    assert abs(gb[j] - gd[j]) <= 1e-9 * abs(gd[j]), (gb, gd)
    assert abs(gf[j] - gb[j]) <= 1e-9 * abs(gb[j]), (gf, gb)
    # Central differences in a relative step of parameter j (helpers.central_difference): the
    # response changes on the scale L = 0.1 x0 of either stiffness near the modes (in units of
    # x0: 0.1), and carries the solves' relative rounding (~cond EPS, cond ~ 1e3 near a mode):
    # eta = 1e3 EPS; the optimal step and its error bound (units of |f| / L).
    direction = np.zeros((1, 2))
    direction[0, j] = x0[j]
    assert_matches_central_difference(
        gb[j] * x0[j], jax.jit(fd), x0, direction, scale=0.1, noise=1e3 * EPS, label=path
    )


def test_solve_gradients_with_respect_to_matrix_and_rhs():
    rng = np.random.default_rng(3)
    system = CASES["ross_rotor_example"][0]
    lay = blocktri.block_layout(system)
    # compiled (jit): op-by-op dispatch of the assembly and the solves costs more than one compile
    mats = jax.jit(lambda s: assembly.assemble_unjitted(s, 300.0, layout=lay))(system)
    w = 250.0
    t = mats.K - w**2 * mats.M + 1j * w * (mats.C + mats.G) + lay.padding_identity()
    rhs = jnp.asarray(rng.standard_normal((lay.n_blocks, lay.block, 2)) + 0j)
    a = np.asarray(lay.dense(t))
    f_glob = np.asarray(lay.from_blocks(rhs))
    c = jnp.asarray(rng.standard_normal(f_glob.shape))

    def via_block(scale_t, scale_f):
        x = blocktri.solve(t * scale_t, rhs * scale_f)
        return jnp.sum(c * jnp.abs(lay.from_blocks(x)) ** 2)

    def via_dense(scale_t, scale_f):
        x = jnp.linalg.solve(jnp.asarray(a) * scale_t, jnp.asarray(f_glob) * scale_f)
        return jnp.sum(c * jnp.abs(x) ** 2)

    gb = jax.jit(jax.grad(via_block, argnums=(0, 1)))(1.0, 1.0)
    gd = jax.jit(jax.grad(via_dense, argnums=(0, 1)))(1.0, 1.0)
    np.testing.assert_allclose(gb, gd, rtol=1e-9)
    np.testing.assert_allclose(
        np.asarray(jax.jit(lambda t, r: lay.from_blocks(blocktri.solve(t, r)))(t, rhs)),
        scipy.linalg.solve(a, f_glob),
        rtol=1e-10,
        atol=1e-12 * np.abs(scipy.linalg.solve(a, f_glob)).max(),
    )


# ----------------------------------------------------------------------------- the check
def _end_segment_case():
    """A shaft supported only from node 6 on: the nodes before it are an unsupported beam
    clamped where the rest of the shaft holds it, and at that segment's natural frequency a
    Schur complement of the block LU (nodes in order from node 0) is singular."""
    shaft = uniform_shaft(10, name="rotor", diameter=0.06, shear=False, rotary_inertia=False)
    brg = dict(kxx=1e7, kyy=1e7, cxx=1e3, cyy=1e3)
    system = jr.System(
        shafts=[shaft],
        bearings=[jr.Bearing("rotor", 6, **brg), jr.Bearing("rotor", 10, **brg)],
        disks=[jr.Disk("rotor", 8, mass=3.0, Ip=0.0, It=0.0)],
    )
    lay = blocktri.block_layout(system)
    assert lay.block == 5
    # the level order starts at an end node; find which and take the leading 3 blocks
    m = assembly.assemble(system, 0.0)
    lead = np.flatnonzero(lay.position < 3 * lay.block)
    kk = np.asarray(m.K)[np.ix_(lead, lead)]
    mm = np.asarray(m.M)[np.ix_(lead, lead)]
    # D of the leading blocks is K - w^2 M there (no damping, no gyroscopics: Ip = 0, no
    # rotary inertia); it is singular at the segment's lowest natural frequency
    w2 = scipy.linalg.eigh(kk, mm, eigvals_only=True)
    w_star = float(np.sqrt(w2[0]))
    return system, w_star


def test_check_catches_a_singular_schur_complement_and_dense_redo_fixes_it():
    system, w_star = _end_segment_case()
    unb = [jr.Unbalance("rotor", 8, 1e-4)]
    speeds = np.array([0.5 * w_star, w_star, 1.3 * w_star])
    # the raw block sweep, without the host's redo: the very program (arguments, static ones and
    # grid padding) that unbalance_response(..., solver="block", batch_size=4) runs below, so it
    # compiles once; the grid is padded to grid_bucket(3) = 4 speeds with its last one
    raw = harmonic._sweep_jit(
        system,
        harmonic.check_unbalances(system, unb),
        jnp.asarray(np.append(speeds, speeds[-1]), jnp.float64),
        batch_size=4,
        solver="block",
        fallback=False,
        singular_tol=1e-6,
    )
    resid = np.asarray(raw[1])[:3, 0]
    assert resid[1] > harmonic.BLOCK_BACKWARD_TOL, resid  # the block LU breaks down there
    assert resid[0] <= harmonic.BLOCK_BACKWARD_TOL and resid[2] <= harmonic.BLOCK_BACKWARD_TOL
    dense = jr.unbalance_response(system, unb, speeds, solver="dense")
    block = jr.unbalance_response(system, unb, speeds, solver="block", batch_size=4)
    assert block.solver == "block+dense:1"
    np.testing.assert_allclose(block.amplitudes, dense.amplitudes, rtol=1e-9, atol=0)
    # inside jit (traced), the redo happens in the compiled code
    jitted = jax.jit(lambda sp: jr.unbalance_response(system, unb, sp, solver="block").amplitudes)(
        jnp.asarray(speeds)
    )
    np.testing.assert_allclose(jitted, dense.amplitudes, rtol=1e-9, atol=0)


def test_monte_carlo_block_equals_dense_per_sample():
    from jaxrotor.analysis import sweeps

    # the whole grid of CASES (its dense sweep is the one test_block_equals_dense compiled), in
    # chunks of 9: several chunks and a padded last one
    system, unb, speeds = CASES["turbo_chiller"]
    rng = np.random.default_rng(7)
    mags = np.array([float(u.magnitude) for u in unb]) * rng.uniform(0.2, 2.0, (3, len(unb)))
    angs = rng.uniform(-np.pi, np.pi, (3, len(unb)))
    probe = (unb[0].shaft, unb[0].node)
    mc = sweeps.monte_carlo_unbalance_response(
        system, unb, speeds, mags, angs, nodes=[probe], chunk=9, solver="block"
    )
    for s in range(3):
        u = [jr.Unbalance(x.shaft, x.node, mags[s, i], angs[s, i]) for i, x in enumerate(unb)]
        want = jr.unbalance_response(system, u, speeds, solver="dense").complex_amplitudes(*probe)
        got = mc.complex_amplitudes(*probe)[s]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())


def test_host_redo_paths_when_every_block_solve_fails(monkeypatch):
    """With a check nothing passes, every host-side path redoes the solves densely."""
    from jaxrotor.analysis import sweeps

    # the whole grid of CASES: its block and dense sweeps are the ones test_block_equals_dense
    # compiled (the check is read on the host, after the compiled sweep)
    system, unb, speeds = CASES["geared_rig"]
    n = len(speeds)
    dense = jr.unbalance_response(system, unb, speeds, solver="dense")
    monkeypatch.setattr(harmonic, "BLOCK_BACKWARD_TOL", -1.0)
    block = jr.unbalance_response(system, unb, speeds, solver="block")
    assert block.solver == f"block+dense:{n}"
    # the host redo runs the same dense program on the same speeds: bitwise the same
    np.testing.assert_array_equal(block.amplitudes, dense.amplitudes)
    chunked = sweeps.chunked_unbalance_response(system, unb, speeds, chunk=3, solver="block")
    assert chunked.solver == f"block+dense:{n}"
    # other chunk shapes: the same equations, rounded in another order
    e_c, e_d = np.asarray(chunked.error_estimate), np.asarray(dense.error_estimate)
    assert_close_by_estimate(chunked.amplitudes, dense.amplitudes, e_c, e_d, "redo chunked")
    mc = sweeps.monte_carlo_unbalance_response(
        system,
        unb,
        speeds,
        [[float(u.magnitude) for u in unb]],
        nodes=[("driven", 3)],
        solver="block",
    )
    want = np.asarray(dense.complex_amplitudes("driven", 3))
    # superposition of unit solves vs one solve: each side to its error estimate, relative to
    # the harmonic's largest lateral amplitude (the estimate is normwise over the nodes)
    scale = np.abs(np.asarray(dense.amplitudes)[..., lateral_index(system.n_dof)]).max(-1)
    tol = estimate_bound(mc.error_estimate, np.asarray(dense.error_estimate), scale)
    diff = np.abs(np.asarray(mc.complex_amplitudes("driven", 3))[0] - want).max(-1)
    within(diff, tol, "redo monte carlo")
