"""Independent time-domain check of the two-frequency unbalance response of a geared train.

A small geared two-shaft rotor (2 elements per shaft, damped anisotropic bearings with
cross-coupling, a damped mesh, non-integer ratio 3.46, the driven shaft counter-rotating,
unbalances on BOTH shafts) is integrated from rest with the classical fixed-step Runge-Kutta
method (RK4, written out below in numpy) until the transients have decayed. The right-hand side
builds the unbalance forces from their physical definition only: an unbalance ``m e`` at angle
``phi`` on a shaft spinning at the SIGNED speed ``Omega_s`` sits at ``phi + Omega_s t`` and pulls
with ``m e Omega_s^2 (cos, sin)`` of that angle; the driven speed is ``-Omega r_b1 / r_b2`` from
the gear geometry. The time-domain side takes only ``M, K, C, G`` from ``jr.assemble`` and
nothing from ``jaxrotor.analysis.harmonic``, which is what it checks.

The steady orbit must match ``unbalance_response`` (each shaft's unbalances exciting the whole
train at that shaft's own frequency, in its own spin direction) at a node of each shaft. It must
NOT match the ROSS 2.3 treatment, which excites the driven-shaft unbalance at the driver's
frequency, nor a solution that lets the driven unbalance turn the wrong way.

Tolerance (relative to the largest displacement in the window):

* integration: RK4 is 4th order; the runs with h = 1e-5 s and h/2 differ by ~1e-9, so the
  fine run is within ~1e-10 (that difference / 15); the test asserts the difference < 1e-7;
* transients: starting from rest adds ``-exp(A t) y_p(0)``; its modal expansion, evaluated at
  the start of the window (0.208 s), is below 1e-9 (asserted);
* so the orbit must match the harmonic solution to 1e-8, and the wrong variants must differ by
  more than 1e-2.

Runtime: ~4 s of RK4 (25 000 and 50 000 steps on 60 states) plus one small compile, on 2 cores.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import GEARED_RATIO, GEARED_RB1, small_geared_rotor

import jaxrotor as jr

RB1 = GEARED_RB1  # driving gear base radius (m)
RATIO = GEARED_RATIO  # |Omega_driven / Omega_driver|, non-integer
RB2 = RB1 / RATIO
SPEED = 300.0  # driver speed (rad/s); the driven shaft turns at -1038 rad/s
#: (shaft, node, m e (kg m), angle (rad)): two on the driver, one on the driven shaft.
UNBALANCES = (("driver", 1, 2.0e-4, 0.0), ("driver", 2, 0.5e-4, 2.0), ("driven", 1, 1.2e-5, 0.7))
T_END = 0.25  # s
STEP = 1e-5  # s; |lambda_max| h = 1.4 is inside RK4's stability region (2.8 on the imag. axis)
RTOL = 1e-8
NODES = [("driver", 1), ("driven", 2)]


def rk4(A: np.ndarray, b_of_t, t_end: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Classical RK4 for y' = A y + b(t) from y(0) = 0: times (N+1,) and states (N+1, n)."""
    n_steps = int(round(t_end / h))
    h = t_end / n_steps
    b = b_of_t(np.arange(2 * n_steps + 1) * (h / 2))  # b at every half step, vectorised
    y = np.zeros(A.shape[0])
    out = np.empty((n_steps + 1, A.shape[0]))
    out[0] = y
    for k in range(n_steps):
        b0, bh, b1 = b[2 * k], b[2 * k + 1], b[2 * k + 2]
        k1 = A @ y + b0
        k2 = A @ (y + 0.5 * h * k1) + bh
        k3 = A @ (y + 0.5 * h * k2) + bh
        k4 = A @ (y + h * k3) + b1
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[k + 1] = y
    return np.arange(n_steps + 1) * h, out


@pytest.fixture(scope="module")
def case():
    system = small_geared_rotor()
    M, K, C, G = (np.asarray(x) for x in jr.assemble(system, SPEED))
    n = M.shape[0]
    minv = np.linalg.inv(M)  # test-side reference only: a 30 x 30 SPD mass matrix
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ (C + G)]])
    # Signed shaft speeds from the physics: the driven gear turns against the driver.
    omega = {"driver": SPEED, "driven": -SPEED * RB1 / RB2}
    cols = [system.dof(s, node, d) for s, node, _, _ in UNBALANCES for d in ("u", "v")]
    B = np.vstack([np.zeros((n, len(cols))), minv[:, cols]])
    spins = np.array([omega[s] for s, _, _, _ in UNBALANCES])
    me = np.array([u[2] for u in UNBALANCES])
    phi = np.array([u[3] for u in UNBALANCES])

    def b_of_t(t):
        """M^-1 f(t) in state form; f = m e Omega_s^2 (cos, sin)(phi + Omega_s t) per unbalance."""
        ang = phi[None, :] + spins[None, :] * t[:, None]
        g = np.empty((len(t), 2 * len(spins)))
        g[:, 0::2] = me * spins**2 * np.cos(ang)
        g[:, 1::2] = me * spins**2 * np.sin(ang)
        return g @ B.T

    t_c, y_c = rk4(A, b_of_t, T_END, STEP)
    t_f, y_f = rk4(A, b_of_t, T_END, STEP / 2)
    resp = jr.unbalance_response(system, [jr.Unbalance(*u) for u in UNBALANCES], [SPEED])
    return dict(
        system=system,
        mats=(M, K, C, G),
        A=A,
        omega=omega,
        n=n,
        coarse=(t_c, y_c),
        fine=(t_f, y_f),
        resp=resp,
    )


def _window(t: np.ndarray) -> np.ndarray:
    """Indices of the last two driver revolutions."""
    return np.flatnonzero(t >= T_END - 4 * np.pi / SPEED)


def _amplitudes(case, *, driven_frequency, driven_sense):
    """[(w, Z)] per unbalance from a dense numpy solve of ``(K - w^2 M + i w (C + G)) Z = F``,
    the driven unbalance excited at ``driven_frequency`` (rad/s), turning with ``driven_sense``
    (+1: about +Z); ``q(t) = sum Re(Z e^{i w t})``."""
    system, (M, K, C, G), n = case["system"], case["mats"], case["n"]
    out = []
    for s, nd, me, phi in UNBALANCES:
        w, sense = (SPEED, 1.0) if s == "driver" else (driven_frequency, driven_sense)
        j = system.dof(s, nd, "u")
        f = np.zeros(n, dtype=complex)
        f[j] = me * w**2 * np.exp(1j * sense * phi)  # Re(f e^{iwt}) = m e w^2 cos(phi + s w t)
        f[j + 1] = -1j * sense * f[j]  # ... and m e w^2 sin(phi + s w t)
        out.append((w, np.linalg.solve(K - w**2 * M + 1j * w * (C + G), f)))
    return out


def _right_amplitudes(case):
    om = case["omega"]["driven"]
    return _amplitudes(case, driven_frequency=abs(om), driven_sense=np.sign(om))


def _orbit(amplitudes, iu, t):
    """q(t) = sum Re(Z[iu:iu+2] e^{i w t}): (len(t), 2)."""
    return sum(np.real(np.exp(1j * w * t)[:, None] * z[None, iu : iu + 2]) for w, z in amplitudes)


def test_integration_error_is_small(case):
    (t_c, y_c), (_, y_f) = case["coarse"], case["fine"]
    w_c = _window(t_c)
    y_f_on_c = y_f[2 * w_c]  # the fine grid contains the coarse one
    lateral = [case["system"].dof(s, nd, d) for s, nd in NODES for d in ("u", "v")]
    scale = np.abs(y_f_on_c[:, lateral]).max()
    assert np.abs(y_c[w_c][:, lateral] - y_f_on_c[:, lateral]).max() < 1e-7 * scale


def test_transients_have_decayed_in_the_window(case):
    """From rest, y = y_p - exp(A t) y_p(0): expand y_p(0) in the eigenvectors of A and bound
    the transient at the compared DOFs at the start of the window."""
    A, system = case["A"], case["system"]
    lam, vec = np.linalg.eig(A)
    yp0 = sum(np.real(np.concatenate([z, 1j * w * z])) for w, z in _right_amplitudes(case))
    coef = np.linalg.solve(vec, yp0)
    rows = [system.dof(s, nd, d) for s, nd in NODES for d in ("u", "v")]
    t_w = T_END - 4 * np.pi / SPEED
    bound = (np.abs(vec[rows] * coef[None, :]) * np.exp(lam.real * t_w)[None, :]).sum(1).max()
    assert bound < 1e-9 * np.abs(yp0[rows]).max()


@pytest.mark.parametrize("shaft, node", NODES)
def test_steady_state_matches_the_two_frequency_harmonic_solution(case, shaft, node):
    system, resp = case["system"], case["resp"]
    t, y = case["fine"]
    w = _window(t)
    iu = system.dof(shaft, node, "u")
    q_td = y[w][:, iu : iu + 2]
    q_h = np.asarray(resp.time_history(shaft, node, t[w], 0))
    scale = np.abs(q_h).max()
    assert np.abs(q_td - q_h).max() <= RTOL * scale
    # Both harmonics matter at this node (a test of the superposition, not of one of them).
    z = np.abs(np.asarray(resp.complex_amplitudes(shaft, node))[0]).max(axis=1)
    assert z.min() > 1e-3 * z.max()


@pytest.mark.parametrize("shaft, node", NODES)
def test_driver_frequency_excitation_of_the_driven_unbalance_is_caught(case, shaft, node):
    """ROSS 2.3 excites the driven unbalance at the driver's frequency: that orbit disagrees."""
    system = case["system"]
    t, y = case["fine"]
    w = _window(t)
    t = t[w]
    iu = system.dof(shaft, node, "u")
    q_td = y[w][:, iu : iu + 2]
    scale = np.abs(q_td).max()
    w2 = abs(case["omega"]["driven"])
    ross = _orbit(_amplitudes(case, driven_frequency=SPEED, driven_sense=1.0), iu, t)
    wrong_sense = _orbit(_amplitudes(case, driven_frequency=w2, driven_sense=1.0), iu, t)
    # The same numpy solve with the right physics agrees (so the solves are not the issue) ...
    assert np.abs(q_td - _orbit(_right_amplitudes(case), iu, t)).max() <= RTOL * scale
    # ... and the ROSS-like and wrong-sense excitations are far off.
    assert np.abs(q_td - ross).max() > 1e-2 * scale
    assert np.abs(q_td - wrong_sense).max() > 1e-2 * scale
