"""``jaxrotor.bearings.PlainJournal`` and ``TiltingPad`` against ROSS 2.3.0's on the same
geometries.

ROSS's numbers come from tests/data/ross_bearings.json, written by
tests/data/make_ross_bearings.py with ROSS installed (ROSS's solves take about 1.5 min, so the
suite does not rerun them and needs no ROSS); each test checks that its inputs are the ones the
file records.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from helpers import within

from jaxrotor.bearings import PlainJournal, coefficients

#: ROSS 2.3.0's reference numbers (tests/data/make_ross_bearings.py)
REF = json.loads((Path(__file__).parent / "data" / "ross_bearings.json").read_text())
#: ISOVG32's viscosity at its first point (Pa s), ROSS's isoviscous lubricant in both tests
MU = REF["viscosity"]


# ------------------------------------------------------------------------ ROSS 2.3.0
def test_ross_plain_journal_same_geometry():
    """ROSS 2.3.0 ``PlainJournal`` (stored: ROSS solves its grid ~70 times per speed) on
    its docstring geometry (D = 0.4 m, L = 0.263 m, c = 195 um, 112.8 kN along -y, 900 rpm) as
    one 360-degree arc with the groove on the x axis, isoviscous (ISOVG32 with its two viscosity
    points made equal, so ROSS's thermal loop keeps mu = 0.02797 Pa s) and with ROSS's cavitation
    model (``flooded``: the full-film solution with its negative part dropped = our "gumbel").

    Error model: ROSS's finite-volume force quadrature drops the boundary half-cells, so it is
    taken to converge at first order at least: its error at 60 x 12 is bounded by
    |f(60 x 12) - f(30 x 6)| (Richardson, ratio 2, order 1). Ours: second order, error of the
    240 x 24 mesh ~|f(240) - f(120)| / 3. ROSS 2.3.0 scales its kyx and kyy by the norm of
    (Fy(x + dx), Fy(x - dx)) where its other six coefficients use the film force's norm (its
    ``sommerfeld(speed, ...)`` arguments in ``_perturbation_method``): for a load along -y that
    is a factor 1/sqrt(2) (to its perturbation's 1e-3), applied to ours before comparing."""
    ref = REF["plain"]
    inputs = dict(W=112814.91, rpm=900.0, D=0.4, L=0.263144, c=1.95e-4, meshes=[[30, 6], [60, 12]])
    assert ref["inputs"] == inputs, "tests/data/ross_bearings.json is stale: regenerate it"
    W, rpm = inputs["W"], inputs["rpm"]

    def run_ours(n_theta, n_z):
        b = PlainJournal(
            diameter=0.4, length=0.263144, clearance=1.95e-4,
            viscosity=MU, arcs=[(0.0, 2 * np.pi)], n_theta=n_theta,
            n_z=n_z, cavitation="gumbel",
        )  # fmt: skip
        r = coefficients(b, rpm * np.pi / 30, [0.0, -W])
        K, C = r.K[0].ravel(), r.C[0].ravel()
        K = K * np.array([1, 1, 2**-0.5, 2**-0.5])  # ROSS 2.3.0's kyx, kyy scaling
        return np.array([r.eccentricity[0], *K, *C])

    r30, r60 = np.array(ref["ross"]["30x6"]), np.array(ref["ross"]["60x12"])
    o120, o240 = run_ours(120, 12), run_ours(240, 24)
    bound = np.abs(r60 - r30) + np.abs(o240 - o120) / 3 + 1e-3 * np.abs(r60)
    within(np.abs(o240 - r60), bound, "ours vs ROSS PlainJournal")


# ------------------------------------------------------------------------ ROSS 2.3.0 TiltingPad
def test_ross_tilting_pad_same_geometry():
    """ROSS 2.3.0 ``TiltingPad`` (stored) on its docstring geometry (5
    pads of 60 deg, pivots at 18 + 72 k deg, preload 0.5, central pivots, D = 101.6 mm, L =
    50.8 mm, c = 74.9 um, pad thickness 12.7 mm, 3000 rpm, load (884.05, -2670.4) N),
    isoviscous (ISOVG32 with its two viscosity points made equal) and with ROSS's cavitation
    model (the full-film solution with its negative part dropped = our "gumbel"). Ours solves
    the equilibrium (journal and tilts); ROSS (``match_eccentricity``) is given our journal
    position and finds its own pad tilts (Nelder-Mead, tolerances 1e-10), forces and
    coefficients there.

    The same equations: ROSS writes the Reynolds equation on the pad surface, radius R_p = R +
    c_p, with the journal's surface speed (its pressure and force scales use R_p): that is our
    film on a journal of radius R_p turning at speed R / R_p, condensed at the true speed
    (``condense``), with the same tilt lever R_p + t. Error model, entry by entry: ROSS's mesh
    error at 30 x 30, bounded by |f(30) - f(15)| (Richardson, ratio 2, first order at least:
    its force quadrature drops the half cells at the pad edges); ours at 60 x 16 by |f(60) -
    f(30)| / 3 (second order); ROSS's coefficients are one-sided differences (steps 0.005 c
    and 1.25e-4 c speed, in each pad's frame): their truncation (h/2) F'' is not a mesh error,
    so it is computed by the same differences of our film and added to ours, its estimate
    itself uncertain by 10 %; ROSS turns each pad's force and coefficients by its tilt angle
    (exact pad rotation, ~1e-3 rad, an O(c/R) term our thin-film kinematics drops): 2 max|tilt|
    times the entry's size. ROSS 2.3.0 reports twice the condensed kxy and kyx (``2 *
    k_r[0, 1]`` in its ``coefficients``); they are halved before comparing."""
    import math

    import jax
    import jax.numpy as jnp

    from jaxrotor.bearings import TiltingPad, condense
    from jaxrotor.bearings.tilting import _coefficients, _film

    ref = REF["tilting"]
    inputs = dict(
        D=101.6e-3, L=50.8e-3, c=74.9e-6, m=0.5, arc=60.0, t=12.7e-3, rpm=3000.0,
        W=[884.05, -2670.4], pivot=18.0, n_pads=5, meshes=[15, 30],
    )  # fmt: skip
    assert ref["inputs"] == inputs, "tests/data/ross_bearings.json is stale: regenerate it"
    D, L, c, m, arc, t, rpm = (inputs[k] for k in ("D", "L", "c", "m", "arc", "t", "rpm"))
    W = np.array(inputs["W"])
    w = rpm * math.pi / 30
    R = D / 2
    Rp = R + c / (1 - m)

    def run_ours(n_theta, n_z):
        b = TiltingPad(
            diameter=2 * Rp, length=L, clearance=c, viscosity=MU,
            n_pads=5, pad_arc=math.radians(arc), pivot_angle=math.radians(18), preload=m,
            pad_thickness=t - (Rp - R), n_theta=n_theta, n_z=n_z, cavitation="gumbel",
        )  # fmt: skip
        r = coefficients(b, w * R / Rp, W)
        assert abs(float(b.lever()) - (Rp + t)) < 1e-15  # ROSS's lever
        K, C = (np.asarray(a) for a in condense(r.K_full[0], r.C_full[0], w))
        return b, r, np.concatenate([K.ravel(), C.ravel(), r.tilt[0]])

    def fd_bias(b, r):
        """ROSS's one-sided differences applied to our film at our equilibrium, minus the exact
        coefficients: the truncation error of its scheme."""
        speed = w * R / Rp
        u = np.concatenate([[r.x[0] / c, r.y[0] / c], r.tilt[0] * float(b.lever()) / c])
        phi, e_phi, e_perp = _film.pad_frames(b)
        rel = np.asarray(_film.relative_positions(b, jnp.asarray(u)))
        force = jax.jit(jax.vmap(lambda p, q, v: _film.pad_force(b, p, q, v)[0]))
        zero = np.zeros_like(rel)
        F0 = np.asarray(force(phi, rel, zero))
        E = np.stack([np.asarray(e_phi), np.asarray(e_perp)], axis=-1)  # pad frames
        hx, hv = 0.005, 0.025 * w * 0.005 / speed  # units c and c speed
        A = np.stack([(np.asarray(force(phi, rel + hx * E[:, :, j], zero)) - F0) / hx
                      for j in range(2)], axis=-1)  # fmt: skip
        B = np.stack([(np.asarray(force(phi, rel, hv * E[:, :, j])) - F0) / hv
                      for j in range(2)], axis=-1)  # fmt: skip
        A, B = np.einsum("kij,klj->kil", A, E), np.einsum("kij,klj->kil", B, E)
        Kf, Cf = _coefficients.full_matrices(b, speed, jnp.asarray(A), jnp.asarray(B))
        K, C = (np.asarray(a) for a in condense(Kf, Cf, w))
        Ke, Ce = (np.asarray(a) for a in condense(r.K_full[0], r.C_full[0], w))
        return np.concatenate([(K - Ke).ravel(), (C - Ce).ravel(), np.zeros(5)])

    (_, q30, o30), (b60, r60, o60) = run_ours(30, 8), run_ours(60, 16)
    bias = fd_bias(b60, r60)
    ecc = float(r60.eccentricity[0])
    att = math.degrees(math.atan2(float(r60.y[0]), float(r60.x[0]))) % 360

    # ROSS was run at the journal position we found when the file was written: Newton's last
    # step was below NEWTON_STEP_TOL = 1e-9 clearances and it converges quadratically, so our
    # position is reproducible to rounding; a larger difference means the file is stale
    assert abs(ecc - ref["eccentricity"]) <= 1e-9, "ross_bearings.json is stale: regenerate it"
    assert abs(math.radians(att - ref["attitude_deg"])) * ecc <= 1e-9, "stale ross_bearings.json"

    def run_ross(n):
        """ROSS's condensed K, C (its factor 2 on kxy, kyx taken out), pad tilts and force."""
        r = ref["ross"][str(n)]
        k = list(r["k"])
        k[1], k[2] = k[1] / 2, k[2] / 2  # ROSS 2.3.0's factor 2 on the condensed kxy, kyx
        return np.concatenate([k, r["c"], r["tilt"]]), np.array(r["force"])

    (r15, f15), (r30, f30) = run_ross(15), run_ross(30)
    tilt = np.max(np.abs(r30[8:]))
    size = np.concatenate([np.full(4, np.abs(o60[:4]).max()), np.full(4, np.abs(o60[4:8]).max()),
                           np.abs(o60[8:])])  # fmt: skip
    bound = np.abs(r30 - r15) + np.abs(o60 - o30) / 3 + 0.1 * np.abs(bias) + 2 * tilt * size
    within(np.abs(r30 - (o60 + bias)), bound, "ours vs ROSS TiltingPad (K, C, tilts)")
    # ROSS's film carries our load at our position: to its mesh error, plus the force of our
    # position's own error (|xy(60) - xy(30)| / 3, times the stiffness) and its rotation of the
    # pads' forces by their tilts
    dxy = np.hypot(float(r60.x[0] - q30.x[0]), float(r60.y[0] - q30.y[0])) / 3
    bound = np.abs(f30 - f15) + np.abs(o60[:4]).max() * dxy + 2 * tilt * np.abs(W).max()
    within(np.abs(f30 + W), bound, "ROSS carries our load")
