"""The API 617 lateral analysis (jaxrotor.design.api617) and its formulas (design.standards).

References, each independent of the code under test:

* the standards' formulas against values computed by hand from the printed formulas;
* the undamped critical speed map of a uniform Euler-Bernoulli beam against its closed forms:
  pinned-pinned frequencies (with the first-order correction of finite end springs) at large
  support stiffness, rigid-body bounce and rock at small;
* the amplification factor of an anisotropic Jeffcott rotor (two single-DOF resonances) against
  the half-power points of its closed-form response, found here by ``scipy.optimize``;
* Level I: the followed log decrement against fresh host eigen-solves with the cross-coupling
  as a bearing, ``Q_0`` by the sign change there, and ROSS 2.3.0 ``run_level1`` / ``run_ucs``
  on the same rotor built in ROSS (skipped without ROSS);
* gradients against central differences (``helpers.assert_matches_central_difference``).

Compile budget: three model structures (the beam's plane problem, the Jeffcott, the Level I
rotor), each analysed once in a module-scoped fixture.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize
from helpers import EPS, assert_matches_central_difference, within

import jaxrotor as jr
from jaxrotor import standards, units
from jaxrotor.design import api617 as api
from jaxrotor.design.api617 import response, sensitivity, stability, tracking, ucs
from jaxrotor.design.api617.cases import case_systems, stack_cases
from jaxrotor.examples import jeffcott


# ============================================================================= standards
def test_separation_margin_formulas_by_hand():
    # API 684 SP6.8.2.10: below min(16, 17 (1 - 1/(AF - 1.5))) %, above
    # min(26, 10 + 17 (1 - 1/(AF - 1.5))) %; by hand: AF = 10 -> 17 x 7.5/8.5 = 15.0 %, 25.0 %;
    # AF = 4 -> 17 x 1.5/2.5 = 10.2 %, 20.2 %; AF = 50 -> 16.65 % capped to 16, 26.65 % to 26;
    # AF = 2.4 < 2.5 -> 0 (critically damped). The formulas are a few roundings: 4 EPS.
    cases = [(10.0, 0.15, 0.25), (4.0, 0.102, 0.202), (50.0, 0.16, 0.26), (2.4, 0.0, 0.0)]
    for af, below, above in cases:
        within(abs(standards.required_separation_margin(af, "below") - below), 4 * EPS, "SM")
        within(abs(standards.required_separation_margin(af, "above") - above), 4 * EPS, "SM")
    m = standards.separation_margin(800.0, 10.0, 1000.0, 1200.0)  # (1000 - 800)/800 = 25 %
    assert m.side == "below" and m.passes and abs(m.actual - 0.25) <= 4 * EPS


def test_cross_coupling_formula_by_hand_and_us_units():
    # q = 3 P / (Omega D H) (rho_d/rho_s): 1 MW at 10000 rpm (1047.198 rad/s), D = 0.3 m,
    # H = 0.01 m, ratio 1.2 -> 3e6 x 1.2 / (1047.198 x 0.003) = 1.14592e6 N/m.
    q = float(standards.api617_cross_coupling(1e6, units.rpm_to_rad_s(1e4), 0.3, 0.01, 1.2))
    ref = 3e6 * 1.2 / (1e4 * 2 * math.pi / 60 * 0.3 * 0.01)
    within(abs(q - ref), 8 * EPS * ref, "q_A SI")
    # the standard's US form 3 x 63 HP / (D H N) klbf/in, with 63 = 63025/1000 rounded: so the
    # two agree to 63/63.025 (the rounding of the printed constant), 4e-4
    hp, d_in, h_in = 1e6 / 745.69987, 0.3 / 0.0254, 0.01 / 0.0254
    us = 3 * 63 * hp / (d_in * h_in * 1e4) * 1.2 * 4448.2216 / 0.0254  # klbf/in -> N/m
    within(abs(us - q), 5e-4 * q, "q_A US")
    qt = float(standards.api617_cross_coupling(1e6, 1000.0, 0.3, 0.01, 1.2, machine="turbine"))
    within(abs(qt - 1.5e6 / (1000.0 * 0.003)), 8 * EPS * qt, "q_A turbine")  # no density ratio
    with pytest.raises(ValueError, match="machine"):
        standards.api617_cross_coupling(1.0, 1.0, 1.0, 0.1, machine="pump")


def test_level1_screening_and_csr_chart():
    b = standards.csr_boundary([10.0, 16.53, 38.26, 60.0, 80.0])
    # 2.5; 2.5; 2.69 - 0.0115 x 38.26 = 2.25001; 2.0; beyond 60: region B everywhere (0)
    np.testing.assert_allclose(b, [2.5, 2.5, 2.25001, 2.0, 0.0], rtol=0, atol=8 * EPS * 2.69)
    ok = standards.level1_screening(0.3, 12.0, 2.4, 20.0)
    assert not ok.level2_required and ok.reasons == ()
    assert standards.level1_screening(0.05, 12.0).level2_required  # log dec < 0.1
    assert standards.level1_screening(0.3, 1.5).level2_required  # Q0/QA < 2
    chart = standards.level1_screening(0.3, 5.0, 2.45, 20.0)  # boundary 2.46 at 20 kg/m^3
    assert not chart.level2_required
    assert standards.level1_screening(0.3, 5.0, 2.5, 20.0).level2_required
    assert standards.level1_screening(0.3, 5.0).level2_required  # chart not evaluated
    assert not standards.level1_screening(0.3, 1.5, machine="turbine").level2_required


def test_clearance_scale_factor():
    assert standards.clearance_scale_factor(30e-6, 10e-6) == pytest.approx(3.0, rel=4 * EPS)
    assert standards.clearance_scale_factor(30e-6, 1e-6) == 6.0  # cap
    assert standards.clearance_scale_factor(30e-6, 100e-6) == 0.5  # floor
    assert standards.clearance_scale_factor(30e-6, 100e-6, floor=None) == pytest.approx(0.3)
    with pytest.raises(ValueError, match="zero response"):
        standards.clearance_scale_factor(30e-6, 0.0)


# ============================================================================= UCS map
E, RHO, D, L, N_EL = 2.0e11, 7850.0, 0.1, 1.0, 20
AREA, INERTIA = math.pi * D**2 / 4, math.pi * D**4 / 64
EI, MASS = E * INERTIA, RHO * AREA * L


@pytest.fixture(scope="module")
def beam():
    shaft = jr.Shaft(
        "b",
        lengths=[L / N_EL] * N_EL,
        outer_diameters=[D] * N_EL,
        material=jr.Material(rho=RHO, E=E, G=E / 2.6),
        shear=False,
        rotary_inertia=False,
    )
    system = jr.System(
        shafts=[shaft],
        bearings=[
            jr.Bearing("b", 0, kxx=1e8, kyy=1e8),
            jr.Bearing("b", N_EL, kxx=[5e7, 2e8], kyy=1e8, speeds=[0.0, 5000.0]),
        ],
    )
    return system, ucs.plane_problem(system, "b", (0, 1))


def test_ucs_pinned_limit(beam):
    system, plane = beam
    k = 1e12
    w = ucs.frequencies(plane, np.array([k]), 3)[0]
    n = np.arange(1, 4)
    kn = n * math.pi / L
    w_pp = kn**2 * math.sqrt(EI / (RHO * AREA))
    # end springs k: to first order w^2 = w_pp^2 (1 - 4 EI kn^2 / (k L)) (the end reactions
    # EI kn^3 on the springs' compliance); the remainder is second order, (4 EI kn^2/(k L))^2
    corr = 4 * EI * kn**2 / (k * L)
    ref = w_pp * np.sqrt(1 - corr)
    # Hermite cubic elements with consistent mass: w_h/w - 1 = (kn h)^4 / 1440 + O(h^6); the
    # bound is twice the leading term, plus the spring remainder and the eigh rounding
    # n eps w_max^2 / (2 w^2) (module ucs docstring)
    lam_max = float(np.max(np.linalg.eigvalsh(plane.A0 + k * plane.B)))
    h = L / N_EL
    bound = 2 * (kn * h) ** 4 / 1440 + corr**2 + plane.A0.shape[0] * EPS * lam_max / w**2
    within(np.abs(w / ref - 1), bound, "UCS pinned-pinned")
    # the k -> infinity limit (the support rows removed) within the same discretisation bound
    pinned = ucs.pinned_frequencies(plane, 3)
    within(np.abs(pinned / w_pp - 1), 2 * (kn * h) ** 4 / 1440 + 1e-12, "UCS pinned")


def test_ucs_rigid_body_limit(beam):
    system, plane = beam
    # bounce w^2 = 2k/m, rock w^2 = k 2 (L/2)^2 / (m L^2/12) = 6k/m: exact for the discretised
    # rigid motions (cubic shape functions hold them, the consistent mass integrates them
    # exactly); the beam's flexibility adds O(k/k_f), removed by Richardson extrapolation over
    # k and 2k, leaving O((k/k_f)^2) with k_f = m w_ff^2 (w_ff = (4.730/L)^2 sqrt(EI/rho A), the
    # first free-free bending mode)
    k = 1e4
    w = ucs.frequencies(plane, np.array([k, 2 * k]), 2)
    ratio = w**2 / np.array([[k], [2 * k]])  # (2, modes): w^2/k
    extrap = 2 * ratio[0] - ratio[1]
    ref = np.array([2 / MASS, 6 / MASS])
    k_f = MASS * (4.730 / L) ** 4 * EI / (RHO * AREA)
    lam_max = float(np.max(np.linalg.eigvalsh(plane.A0 + 2 * k * plane.B)))
    rounding = 3 * plane.A0.shape[0] * EPS * lam_max / (w[0] ** 2)  # eigh, amplified x3
    within(np.abs(extrap / ref - 1), 10 * (2 * k / k_f) ** 2 + rounding, "UCS rigid body")


def test_ucs_map_grid_curves_and_intersections(beam):
    system, plane = beam
    m = ucs.ucs_map(
        system, "b", stiffness=(1e6, 1e10), n_stiffness=9, n_modes=3, speed_range=(10.0, 4000.0)
    )
    # the vmapped grid against scipy's generalized eigh at each stiffness (an independent
    # solve of the same pencil): both backward stable, n eps w_max^2 / w^2 relative in w^2
    import scipy.linalg

    for k, row in zip(m.stiffness, m.frequencies, strict=True):
        E_ = np.zeros_like(plane.K)
        E_[plane.support_rows, plane.support_rows] = 1.0
        lam = scipy.linalg.eigh(plane.K + k * E_, plane.M, eigvals_only=True)[:3]
        lam_max = float(np.max(np.linalg.eigvalsh(plane.A0 + k * plane.B)))
        within(np.abs(row**2 - lam) / lam, 4 * plane.A0.shape[0] * EPS * lam_max / lam, "grid")
    # a constant bearing meets branch j at w_j(k_b); the tabulated one where w_j(k(W)) = W
    assert {c.coefficient for c in m.curves} == {"kxx"}  # kyy equal to kxx: dropped
    assert m.intersections
    for x in m.intersections:
        b = system.bearings[x.bearing]
        table = b.speeds is not None

        def g(speed, b=b, x=x, table=table):
            k_b = np.interp(speed, b.speeds, b.kxx) if table else float(b.kxx)
            return ucs.frequencies(plane, np.atleast_1d(k_b), 3)[:, x.mode] - speed

        # Illinois stops at a bracket of XTOL relative: |g| <= |g'| XTOL W, g' by central
        # differences (step 1e-6 W); plus the eigh rounding n eps w_max^2 / (2 w)
        d = 1e-6 * x.speed
        slope = float((g(x.speed + d) - g(x.speed - d))[0] / (2 * d))
        lam_max = float(np.max(np.linalg.eigvalsh(plane.A0 + x.stiffness * plane.B)))
        rounding = plane.A0.shape[0] * EPS * lam_max / x.speed
        within(
            abs(float(g(x.speed)[0])),
            2 * abs(slope) * ucs.XTOL * x.speed + rounding,
            "intersection",
        )
        assert np.max(x.shape) == 1.0
        k_b = np.interp(x.speed, b.speeds, b.kxx) if table else float(b.kxx)
        within(abs(x.stiffness - k_b), 4 * EPS * k_b, "intersection stiffness")


# ============================================================================= the Jeffcott
ZETA = 0.01


@pytest.fixture(scope="module")
def jeff():
    """An anisotropic Jeffcott rotor (two planar single-DOF resonances, notes 5.2): the
    response analysis alone (its stub shaft is massless: no UCS map)."""
    model = jeffcott.build(zeta=ZETA, ky=jeffcott.STIFFNESS_Y_ANISOTROPIC)
    wn = jeffcott.natural_frequency()
    spec = api.Api617Spec(min_speed=1.3 * wn, max_speed=1.5 * wn, trip_speed=1.55 * wn)
    systems = case_systems(model.system, spec)
    probes = (jr.Probe("disk", "rotor", 0),)
    resp = api.analyse_response(systems, stack_cases(systems), spec, probes, n_speeds=200)
    return model, spec, resp


def _closed_form_amplitude(w):
    """p-p major axis of the Jeffcott orbit (notes 5.2) per unit eccentricity."""
    x, y = jeffcott.closed_form(w, ky=jeffcott.STIFFNESS_Y_ANISOTROPIC, zeta=ZETA, eccentricity=1)
    s = x * x + y * y
    return 2 * np.sqrt(0.5 * (abs(x) ** 2 + abs(y) ** 2 + abs(s)))


def _closed_form_af(w0):
    """The half-power AF of the closed-form curve near w0, by brentq: the peak where the
    central-difference derivative of the closed form vanishes (step 1e-6 w0: truncation
    ~(h/(zeta w0))^2 / 6 ~ 2e-9 of A', rounding eps A/h; the peak speed to ~1e-12), the
    half-power points to 1e-15 relative."""
    h = 1e-6 * w0
    lo, hi = w0 * (1 - 8 * ZETA), w0 * (1 + 8 * ZETA)

    def d1(w):
        return (_closed_form_amplitude(w + h) - _closed_form_amplitude(w - h)) / (2 * h)

    nc = scipy.optimize.brentq(d1, w0 * (1 - ZETA), w0 * (1 + ZETA), xtol=1e-14 * w0)
    a_pk = _closed_form_amplitude(nc)

    def g(w):
        return _closed_form_amplitude(w) - a_pk / math.sqrt(2)

    n1 = scipy.optimize.brentq(g, lo, nc, xtol=1e-15 * w0, rtol=4 * EPS)
    n2 = scipy.optimize.brentq(g, nc, hi, xtol=1e-15 * w0, rtol=4 * EPS)
    return nc / (n2 - n1), nc, n1, n2


def _force(system, mode):
    from jaxrotor.analysis.harmonic import force_vectors

    h = system.shaft_index(mode.shaft)
    return np.asarray(force_vectors(system, mode.placement.unbalances()))[h]


def test_af_against_closed_form(jeff):
    model, spec, resp = jeff
    wx = jeffcott.natural_frequency()
    wy = jeffcott.natural_frequency(stiffness=jeffcott.STIFFNESS_Y_ANISOTROPIC)
    assert len(resp.modes) == 2  # the horizontal and the vertical planar modes
    for m, w0 in zip(resp.modes, (wx, wy), strict=True):
        # the undamped critical speed is sqrt(k/m) (the stub adds ~1e-16 of the disk mass);
        # refined by Illinois to tracking.XTOL relative
        within(abs(m.critical_speed / w0 - 1), 1e-11, "Jeffcott critical")
        # one antinode (the disk; the stub's massless end holds none): W = the rotor's mass
        assert m.placement.rule == "single antinode" and m.placement.nodes == (0,)
        within(abs(m.placement.loads[0] / jeffcott.MASS - 1), 1e-12, "W")
        u = float(standards.api_unbalance(jeffcott.MASS, spec.max_speed, multiplier=2.0))
        within(abs(m.placement.magnitudes[0] / u - 1), 1e-12, "U")
        p = m.probes[0]
        af, nc, n1, n2 = _closed_form_af(w0)
        # local-grid interpolation (unbalance.N_LOCAL points across the band): linear
        # crossings err by h^2 |A''| / (8 |A'|) ~ (h/band)^2 band / 8 near a resonance, the
        # parabola's peak by ~(h/band)^2 of the band as well: bound 8 (h/band)^2 of the AF
        h = (p.upper - p.lower) * 1.5 / (api.unbalance.N_LOCAL - 1)
        assert abs(p.af / af - 1) <= 8 * (h / (n2 - n1)) ** 2
        # the continuous AF (Newton to 1e-13 relative in speed, so the AF to ~AF x 4e-13
        # relative, plus the closed form's 1e-12 peak speed x AF)
        pts = sensitivity.af_points(
            model.system,
            _force(model.system, m),
            1.0,
            response.location_dofs(model.system, [("rotor", 0)])[0],
            "dense",
            (p.peak_speed, p.lower, p.upper),
        )
        within(abs(pts.factor / af - 1), af * 4e-12, "continuous AF")
        within(abs(pts.critical / nc - 1), 1e-9, "peak speed")
        # and AF -> 1/(2 zeta) as zeta -> 0 (the unbalance's w^2 and the other plane's response
        # shift it by O(zeta)); the damping c = 2 ZETA sqrt(kx m) acts in both planes, so the
        # vertical mode's ratio is ZETA w_x / w_y
        zeta = ZETA * wx / w0
        assert abs(af * 2 * zeta - 1) <= 3 * zeta
        sm = standards.separation_margin(p.peak_speed, p.af, spec.min_speed, spec.max_speed)
        assert sm == p.margin


# ============================================================================= the pipeline
MCS = 900.0


def _rotor_numbers():
    """A 4-element rotor with a central disk on damped anisotropic bearings (SI)."""
    return dict(
        lengths=[0.25] * 4,
        d=0.05,
        rho=7810.0,
        E=211e9,
        G=81.2e9,
        disk=(2, 32.6, 0.17, 0.33),
        bearings=[(0, 5e6, 1.5e7, 2e3), (4, 5e6, 1.5e7, 2e3)],
    )


def _rotor():
    n = _rotor_numbers()
    shaft = jr.Shaft(
        "rotor",
        lengths=n["lengths"],
        outer_diameters=[n["d"]] * 4,
        material=jr.Material(rho=n["rho"], E=n["E"], G=n["G"]),
    )
    node, m, it, ip = n["disk"]
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("rotor", node, mass=m, Ip=ip, It=it)],
        bearings=[
            jr.Bearing("rotor", k, kxx=kx, kyy=ky, cxx=c, cyy=c) for k, kx, ky, c in n["bearings"]
        ],
    )


@pytest.fixture(scope="module")
def rotor():
    """The whole analysis of the 4-element rotor: two bearing cases, a stage, a clearance."""
    system = _rotor()
    soft = {
        i: jr.Bearing(
            "rotor", b.node, kxx=0.5 * b.kxx, kyy=0.5 * b.kyy, cxx=2 * b.cxx, cyy=2 * b.cyy
        )
        for i, b in enumerate(system.bearings)
    }
    spec = api.Api617Spec(
        min_speed=0.7 * MCS,
        max_speed=MCS,
        trip_speed=1.05 * MCS,
        mean_gas_density=20.0,
        cases=(api.BearingCase("soft", soft),),
        clearances=(api.Clearance("disk seal", "rotor", 2, 0.5e-3),),
        stages=(
            api.Stage(
                "s1",
                "rotor",
                2,
                power=2.5e4,
                diameter=0.3,
                width=0.01,
                suction_density=10.0,
                discharge_density=12.0,
            ),
        ),
    )
    probes = (jr.Probe("B0", "rotor", 0), jr.Probe("B4", "rotor", 4), jr.Probe("disk", "rotor", 2))
    model = jr.Model("rotor", system, (), probes=probes)
    return model, spec, api.api617(model, spec, n_speeds=200)


def _host_log_dec(system, q, frequency):
    s = system.replace_components(
        {"bearing": (*system.bearings, jr.Bearing("rotor", 2, kxy=q, kyx=-q))}
    )
    modes = jr.modal(s, MCS)
    j = int(np.argmin(np.abs(modes.frequencies - frequency)))
    return modes.log_decrements[j], modes.eigenvalues[j]


def test_level1_against_host_eigen_solves(rotor):
    model, spec, res = rotor
    lv = res.level1[0]
    q_a = float(standards.api617_cross_coupling(2.5e4, MCS, 0.3, 0.01, 1.2))
    within(abs(lv.q_a / q_a - 1), 4 * EPS, "Q_A")
    for i in (0, 2, 10, 20):
        ref, lam = _host_log_dec(model.system, lv.q[i], lv.frequency[i])
        # both eigenvalues solve the same pencil to ~1e-10 relative (the shift-invert host
        # solve: shift_invert_eig_error; the followed pair: backward error <= BACKWARD_TOL, in
        # fact ~1e-15); the log decrement 2 pi Re/Im errs by 2 pi |d lambda| / Im
        within(abs(lv.log_dec[i] - ref), 2 * math.pi * 1e-10 * abs(lam) / lam.imag, "log dec")
    assert lv.log_dec_a == lv.log_dec[2]
    within(abs(lv.q[2] / q_a - 1), 4 * EPS, "grid at Q_A")
    # Q_0: the host log decrement changes sign across it (Illinois to 1e-12 relative in Q)
    lo, _ = _host_log_dec(model.system, lv.q0 * (1 - 1e-8), lv.frequency[-1])
    hi, _ = _host_log_dec(model.system, lv.q0 * (1 + 1e-8), lv.frequency[-1])
    assert lo > 0 > hi
    assert lv.screening == standards.level1_screening(lv.log_dec_a, lv.ratio, lv.csr, 20.0)


def test_response_against_a_dense_numpy_solve(rotor):
    """The API sweep (one harmonic, bearing cases stacked and vmapped) against numpy's dense
    solve of ``(K - w^2 M + i w (C + G)) Z = w^2 F`` for the soft case's system."""
    model, spec, res = rotor
    m = [x for x in res.response.modes if x.case == "soft"][0]
    system = case_systems(model.system, spec)[1]
    force = _force(system, m)
    k = spec.case_names.index("soft")
    for i in (20, 77, 150):
        w = float(res.response.speeds[i])
        mats = jr.assemble(system, w)
        d = np.asarray(mats.K) - w**2 * np.asarray(mats.M) + 1j * w * np.asarray(mats.C + mats.G)
        z = np.linalg.solve(d, w**2 * force)
        cond = np.linalg.cond(d)
        for j, p in enumerate(res.response.probes):
            zz = z[[model.system.dof(p.shaft, p.node, c) for c in ("u", "v")]]
            ref = float(response.amplitude(zz[None])[0])
            # two backward-stable solves of the same equations: cond x eps each, relative to
            # the largest amplitude; plus the few roundings of the amplitude formula
            ours = res.response.amplitudes[k, m.set_index, i, j]
            scale = np.max(np.abs(z[model.system.dof_mask("lateral")]))
            within(abs(ours - ref), 2 * cond * EPS * 2 * scale + 16 * EPS * ref, "response")


def test_verdicts_and_clearances(rotor):
    model, spec, res = rotor
    for m in res.response.modes:
        for p in m.probes:
            if p.margin is not None:
                assert p.margin == standards.separation_margin(
                    p.peak_speed, p.af, spec.min_speed, spec.max_speed
                )
            assert p.limit == pytest.approx(
                float(standards.api_vibration_limit(spec.max_speed, cap=standards.API_A1_CAP)),
                rel=4 * EPS,
            )
        worst = min(m.probes, key=lambda p: p.limit / p.amax)
        assert m.scale_factor == standards.clearance_scale_factor(worst.limit, worst.amax)
        c = m.clearances[0]
        assert c.scaled == pytest.approx(c.peak * m.scale_factor, rel=4 * EPS)
        assert c.allowed == pytest.approx(0.75 * 0.5e-3, rel=4 * EPS)
    for case in spec.case_names:
        v = res.verdicts(case)
        assert [x.check for x in v] == [
            "separation margins",
            "vibration limit A_vl",
            "close clearances (75 %)",
            "Level I stability",
        ]
        lv = [x for x in res.level1 if x.case == case][0]
        assert v[3].passes == (not lv.screening.level2_required)


def _tracking_inputs(model, spec, res):
    prepared = stability.prepare(case_systems(model.system, spec), spec)
    systems = prepared.zero
    hi = spec.response_span * spec.trip_speed
    # the analysis' batch: its compiled refinement
    return systems, stack_cases(systems), hi, dict(size=res.response.batch, n_cc=prepared.n_cc)


def test_tracking_does_not_hang_on_rounding(rotor):
    """The critical speeds do not depend on how the modes were followed: on a grid 10 times
    coarser than the analysis' (the steps to the crossings are then halved where a step is
    ambiguous), and from starting pairs perturbed by a few ulps (the rounding of another code
    generator), the same modes cross at the same speeds. (A rule decided by rounding, e.g. a
    backward error at the limit where a step is too long for its neighbourhood, lost a mode at
    LLVM level 0.)"""
    model, spec, res = rotor
    systems, stacked, hi, kw = _tracking_inputs(model, spec, res)
    ref = [(m.case, m.mode, m.critical_speed) for m in res.response.modes]
    n_track = api.unbalance.N_TRACK
    coarse = np.linspace(hi / n_track, hi, 4)  # the analysis' lowest speed, 4 points
    _, crits = tracking.follow_modes(systems, stacked, "rotor", coarse, spec.n_modes, **kw)
    rng = np.random.default_rng(1)
    picked = []
    for s in systems:
        pairs = tracking.top_modes(s, "rotor", hi, tracking.FOLLOW_FACTOR * spec.n_modes)
        picked.append(
            [
                (lam * (1 + 8 * EPS), phi * (1 + 8 * EPS * rng.standard_normal(phi.shape)))
                for lam, phi in pairs
            ]
        )
    grid = np.linspace(hi / n_track, hi, n_track)
    _, crits_p = tracking.follow_modes(
        systems, stacked, "rotor", grid, spec.n_modes, picked=picked, **kw
    )
    for got in (crits, crits_p):
        assert [(spec.case_names[c.case], c.mode) for c in got] == [(c, m) for c, m, _ in ref]
        # each run's Illinois bracket is XTOL relative around the same root: 2 XTOL apart at
        # most, plus the root's rounding (the pairs' ~1e-15 relative, over |g'| ~ 1)
        for c, (_, _, speed) in zip(got, ref, strict=True):
            within(abs(c.speed / speed - 1), 2 * tracking.XTOL + 1e-14, "critical speed")


def test_tracking_survives_a_step_that_rounding_spoils(rotor, monkeypatch):
    """One step whose refinements all come back inaccurate (as a step of mode 5 did at LLVM
    level 0: another code generator's rounding stopped a Newton iteration short) costs a
    shorter step, not the analysis: the same critical speeds come out. (The rule before ended
    every track there, above its crossing: an error.)"""
    model, spec, res = rotor
    systems, stacked, hi, kw = _tracking_inputs(model, spec, res)
    spoiled = []
    real = tracking.refine_pairs

    def refine_pairs(stacked, case, speed, *args, **kwargs):
        lam, phi, err = real(stacked, case, speed, *args, **kwargs)
        if not spoiled and np.all(np.asarray(speed) <= 0.75 * hi):
            spoiled.append(float(speed[0]))
            err = np.full_like(err, 1e-6)  # far above BACKWARD_TOL: every pair "failed"
        return lam, phi, err

    monkeypatch.setattr(tracking, "refine_pairs", refine_pairs)
    n_track = api.unbalance.N_TRACK
    grid = np.linspace(hi / n_track, hi, n_track)
    _, crits = tracking.follow_modes(systems, stacked, "rotor", grid, spec.n_modes, **kw)
    assert spoiled  # the spoiled step is above every crossing of this rotor
    assert all(c.speed < spoiled[0] for c in crits)
    ref = [(m.case, m.mode, m.critical_speed) for m in res.response.modes]
    assert [(spec.case_names[c.case], c.mode) for c in crits] == [(c, m) for c, m, _ in ref]
    for c, (_, _, speed) in zip(crits, ref, strict=True):
        # as test_tracking_does_not_hang_on_rounding: 2 XTOL plus the roots' rounding
        within(abs(c.speed / speed - 1), 2 * tracking.XTOL + 1e-14, "critical speed")


def test_tracking_an_ambiguous_mode_is_an_error(rotor):
    """A mode that cannot be told from another one (here the same pair followed twice: one
    eigenvalue, one shape) is reported, not followed at random."""
    model, spec, res = rotor
    systems, stacked, hi, kw = _tracking_inputs(model, spec, res)
    pair = tracking.top_modes(systems[0], "rotor", hi, 1)[0]
    with pytest.raises(ValueError, match="cannot be told from another mode"):
        tracking.follow_modes(
            systems,
            stacked,
            "rotor",
            np.linspace(hi / 4, hi, 4),
            spec.n_modes,
            picked=[[pair, pair], []],
            **kw,
        )


def test_margin_gradients_against_central_differences(rotor):
    model, spec, res = rotor
    g = {x.label: x for x in res.gradients}
    m = [x for x in res.response.modes if x.case == "nominal"][0]
    p = max((x for x in m.probes if x.af is not None), key=lambda x: x.af)
    label = f"mode 1 ({m.shaft}) at {p.probe}"
    g_af, g_sm = g[f"AF, {label}"], g[f"SM margin, {label}"]
    probe = model.probe(p.probe)
    force = _force(model.system, m)
    dofs = response.location_dofs(model.system, [(probe.shaft, probe.node)])[0]
    guess = (p.peak_speed, p.lower, p.upper)

    def with_c(x):
        b = copy.copy(model.system.bearings[0])
        object.__setattr__(b, "cxx", float(x))
        return model.system.with_items({"bearing": (b, *model.system.bearings[1:])})

    c0 = float(model.system.bearings[0].cxx)

    def af_of(x):
        return sensitivity.continuous_af(with_c(x), force, 1.0, dofs, "dense", guess)

    # the AF changes on the scale of the damping itself (AF ~ 1/c); noise: Newton to 1e-13
    # relative in speed, amplified by the AF (the band is AF times narrower than N_c)
    assert_matches_central_difference(
        [float(g_af.system.bearings[0].cxx)],
        af_of,
        c0,
        [1.0],
        scale=c0,
        noise=1e-12 * g_af.value,
        label="dAF/dcxx",
    )
    # the continuous margin against the local-grid one: the required margin moves with the AF
    # by 17/(AF - 1.5)^2 (below the cap), the AF errs by <= 8 (h/band)^2 AF on the local grid
    h = (p.upper - p.lower) * 1.5 / (api.unbalance.N_LOCAL - 1)
    d_af = 8 * (h / (p.upper - p.lower)) ** 2 * p.af
    assert abs(g_sm.value - (p.margin.actual - p.margin.required)) <= 17 / (p.af - 1.5) ** 2 * d_af
    assert abs(g_af.value / p.af - 1) <= 8 * (h / (p.upper - p.lower)) ** 2
    # the log decrement at Q_A: d delta / d cxx against central differences of the pair
    from jaxrotor.design.api617.pairs import refine_pairs

    lv, g_ld = res.level1[0], g["log dec at Q_A (Level I)"]
    at_qa = stability.prepare(case_systems(model.system, spec), spec).at_qa[0]
    lam, phi = lv.pair_a

    def delta_of(x):
        b = copy.copy(at_qa.bearings[0])
        object.__setattr__(b, "cxx", float(x))
        s = at_qa.with_items({"bearing": (b, *at_qa.bearings[1:])})
        lz, _, _ = refine_pairs(
            stack_cases([s, s]),
            np.zeros(1, int),
            np.array([MCS]),
            np.array([lam]),
            phi[None],
            damped=True,
            solver="dense",
            scale=np.ones(1),
            n_cc=1,
            size=res.response.batch,  # the analysis' compiled batch
        )
        return float(-2 * math.pi * lz[0].real / lz[0].imag)

    # smooth in the damping on its own scale; noise: the pair's rounding (~1e-14 of |lambda|)
    # times 2 pi |lambda| / Im, relative to delta
    assert_matches_central_difference(
        [float(g_ld.system.bearings[0].cxx)],
        delta_of,
        c0,
        [1.0],
        scale=c0,
        noise=1e-13 / abs(lv.log_dec_a),
        label="d delta / d cxx",
    )


def test_cli_writes_the_report(rotor, tmp_path, capsys):
    from jaxrotor import cli, io

    model, spec, res = rotor
    path = tmp_path / "rotor.toml"
    path.write_text(io.dumps(model) + io.dumps_api617(spec, model))
    m2, s2 = io.load_api617(path)
    assert io.differences(model, m2) == []
    # speeds in rad/s without an exact rpm value are written to the nearest double (the
    # writer's documented 2.3e-16 relative)
    for f in ("min_speed", "max_speed", "trip_speed"):
        assert getattr(s2, f) == pytest.approx(getattr(spec, f), rel=4 * EPS)
    assert s2.case_names == spec.case_names and s2.clearances == spec.clearances
    assert s2.stages == spec.stages or all(
        a.node == b.node and a.power == b.power
        for a, b in zip(s2.stages, spec.stages, strict=False)
    )
    out = tmp_path / "out"
    argv = ["api617", str(path), "--out", str(out), "--n-speeds", "200", "--no-gradients"]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "separation margins" in text and "soft" in text and "Level I" in text
    folder = out / "rotor"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["bearing_cases"] == ["nominal", "soft"]
    assert len(summary["level1"]) == 2 and summary["sensitivities"] == []  # --no-gradients
    from jaxrotor.report.api617 import summary_dict

    ranked = summary_dict(res)["sensitivities"]
    assert ranked and {r["quantity"] for r in ranked} >= {"log dec at Q_A (Level I)"}
    names = {p.name for p in folder.glob("*.png")}
    assert {"ucs_rotor.png", "campbell_rotor.png", "level1.png", "bode_disk.png"} <= names
    assert (folder / "report.html").stat().st_size > 0


def test_model_file_errors_name_the_key(rotor):
    from jaxrotor import io

    model, spec, _ = rotor
    text = io.dumps(model) + io.dumps_api617(spec, model)
    with pytest.raises(io.ModelFileError, match="api617_clearance.*diametral_clearanse_mm"):
        io.loads_api617(text.replace("diametral_clearance_mm", "diametral_clearanse_mm"))
    with pytest.raises(io.ModelFileError, match="not a \\[\\[bearing\\]\\] index"):
        io.loads_api617(text.replace("bearing = 0", "bearing = 3"))
    assert io.loads(text).name == model.name  # the model reader accepts the tables


def test_against_ross(rotor):
    """ROSS 2.3.0 ``run_level1`` and ``run_ucs`` on the same rotor, from
    tests/data/ross_api617.json (written by tests/data/make_ross_api617.py with ROSS
    installed; the test itself needs no ROSS)."""
    model, spec, res = rotor
    ref = json.loads((Path(__file__).parent / "data" / "ross_api617.json").read_text())
    n = _rotor_numbers()
    assert ref["numbers"] == json.loads(json.dumps(n)) and ref["mcs"] == MCS  # the same rotor
    lv = res.level1[0]
    within(abs(ref["q_a"] / lv.q_a - 1), 8 * EPS, "Q_A")
    # run_level1: kxy = Q, kyx = -Q at the node, at rated_w, the first non-backward mode; its
    # grid linspace(0, 10 Q_A, 6) is every fourth point of ours; the first non-backward mode
    # is the followed forward mode while no other mode overtakes it. Eigenvalues of one model
    # agree to 1e-10 relative between the codes (tests/test_ross.py); the log decrement
    # 2 pi Re/Im then errs by 2 pi 1e-10 |lambda|/Im for each code
    np.testing.assert_allclose(ref["level1"]["q"], lv.q[0:21:4], rtol=8 * EPS)
    ours = lv.log_dec[0:21:4]
    bound = 2 * 2 * math.pi * 1e-10 * np.sqrt(1 + (ours / (2 * math.pi)) ** 2)
    within(np.abs(np.asarray(ref["level1"]["log_dec"]) - ours), bound, "ROSS level 1")
    # run_ucs: speed 0, both bearings kxx = kyy = k, no damping, wn of every other root: our
    # one-plane map; both eigen-solves to ~n eps w_max^2 / w^2, below 1e-9 relative here
    plane = ucs.plane_problem(model.system, "rotor", (0, 1))
    wn = np.asarray(ref["ucs"]["wn"])
    ours_w = ucs.frequencies(plane, np.asarray(ref["ucs"]["stiffness"]), wn.shape[0])
    within(np.abs(ours_w.T / wn - 1), 1e-9, "ROSS UCS")
