"""The ``FluidFilmBearing`` element (``jaxrotor.elements.fluid_film_bearing``): a Jeffcott-type
rotor on two plain journal bearings computed from their geometry inside the compiled sweep,
against the same rotor on tabulated ``Bearing``s whose tables are
``jaxrotor.bearings.coefficients`` values; the tabulated mode; modal; the counter-rotating
mirror; the uncoupled model; model files; the gradient of a peak response with respect to the
clearance against central differences; the errors at zero speed and beyond the film's capacity.

Error models used throughout:

* ``FILM_NOISE``: two compiled computations of the same film coefficients (the element's kernel
  inside a sweep, ``coefficients`` in its own program) agree to the relative noise of one film
  solution, ~1e-11 (as in test_bearings: the Reynolds solves ~cond eps ~1e-13, amplified by
  the equilibrium's cond(K) ~1e2; Newton's stopping rule at 1e-9 c contributes ~1e-18).
* A relative perturbation ``delta`` of the bearing coefficients changes the amplitudes by at
  most ``cond(D) delta`` relative, and the solve's error estimate is ``~cond(D) EPS`` (within
  ``SCE_FACTOR``), so ``|dZ| <= SCE_FACTOR (e / EPS) delta |Z|``; plus the two solves' own
  errors (``estimate_bound``).

The mesh is small (24 x 6 on the half length): both sides use the same mesh, so its
discretisation error cancels; only the compiled programs differ. Few shapes are compiled: one
8-speed grid for every sweep, one coefficient table of 8 speeds.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import (
    EPS,
    FF_GEOMETRY,
    FF_STATIC_SPEED,
    SCE_FACTOR,
    assert_matches_central_difference,
    estimate_bound,
    ff_jeffcott,
    shift_invert_eig_error,
    small_geared_system,
    within,
)

import jaxrotor as jr
from jaxrotor import io, solve
from jaxrotor.analysis.harmonic import force_vectors
from jaxrotor.bearings import PlainJournal, coefficients
from jaxrotor.design.objectives.radii import radii_from_amplitudes
from jaxrotor.elements import fluid_film_bearing as ffb

FILM_NOISE = 1e-11
GEOMETRY = FF_GEOMETRY
UNBALANCES = (jr.Unbalance("rotor", 2, 1e-4),)
#: 8 driving speeds around the first (bounce) peak near 1400 rad/s
SPEEDS = np.linspace(1200.0, 1620.0, 8)
#: 8 speeds off the table's nodes (7 midpoints and one quarter point)
OFF_GRID = np.append(0.5 * (SPEEDS[1:] + SPEEDS[:-1]), SPEEDS[0] + 15.0)


@pytest.fixture(scope="module")
def rotor() -> jr.System:
    """``helpers.ff_jeffcott`` with its bearings' loads from the static analysis (gravity;
    checked against the lever rule in test_statics)."""
    free = ff_jeffcott()
    return jr.with_static_loads(free, jr.static_analysis(free, FF_STATIC_SPEED))


def _table(b: jr.FluidFilmBearing, speeds: np.ndarray) -> jr.Bearing:
    """The tabulated Bearing of ``b`` from ``jaxrotor.bearings.coefficients`` directly (the
    rotor spins about +Z, the solver's sense: no mirror)."""
    eq = coefficients(b.geometry, speeds, b.load)
    k = {f"k{i}{j}": eq.K[:, a, c] for a, i in enumerate("xy") for c, j in enumerate("xy")}
    c = {f"c{i}{j}": eq.C[:, a, c_] for a, i in enumerate("xy") for c_, j in enumerate("xy")}
    return jr.Bearing(b.shaft, b.node, speeds=speeds, **k, **c)


@pytest.fixture(scope="module")
def tabulated(rotor) -> jr.System:
    return jr.System(
        shafts=rotor.shafts,
        disks=rotor.disks,
        bearings=[_table(b, SPEEDS) for b in rotor.elements],
    )


# ------------------------------------------------------------------ compiled sweeps
def _response_unjitted(system: jr.System, speeds: jax.Array):
    """Amplitudes (n_s, 1, n_dof), error estimates and status of a dense sweep (one batch)."""
    out = solve.sweep(system, force_vectors(system, UNBALANCES), speeds, 8, "dense")
    return out.amplitudes, out.error_estimate, out.status


_response = jax.jit(_response_unjitted)


def _with_clearance(system: jr.System, c) -> jr.System:
    new = tuple(
        dataclasses.replace(b, geometry=dataclasses.replace(b.geometry, clearance=c))
        for b in system.elements
    )
    return system.with_items({"fluid_film_bearing": new})


@jax.jit
def _peak(system: jr.System, c, speeds: jax.Array):
    """The peak over ``speeds`` of the exact orbit radius at the disk, with both bearings'
    clearance ``c``, its derivative d/dc (reverse mode), and the sweep (amplitudes, estimates,
    status)."""

    def peak(c):
        z, err, code = _response_unjitted(_with_clearance(system, c), speeds)
        r = radii_from_amplitudes(
            z, np.array([[system.dof("rotor", 2, "u"), system.dof("rotor", 2, "v")]])
        )
        return jnp.max(r), (z, err, code)

    return jax.value_and_grad(peak, has_aux=True)(c)


@pytest.fixture(scope="module")
def sweeps(rotor, tabulated):
    """The in-sweep element and the tabulated reference, at the table's nodes and off them."""
    c = rotor.elements[0].geometry.clearance
    out = {}
    for name, speeds in (("nodes", SPEEDS), ("off", OFF_GRID)):
        (value, ff), grad = _peak(rotor, c, jnp.asarray(speeds))
        out[name] = dict(
            ff=ff, tab=_response(tabulated, jnp.asarray(speeds)), value=value, grad=grad
        )
    return out


def _compare(a, b, delta, label):
    """Amplitudes of two sweeps whose bearing coefficients differ by ``delta`` relative (module
    docstring): |dZ| <= SCE (e / EPS) delta |Z| + the solves' own errors, per speed."""
    (za, ea, sa), (zb, eb, sb) = a, b
    assert not np.any(np.asarray(sa)) and not np.any(np.asarray(sb))
    za, zb = np.asarray(za)[:, 0], np.asarray(zb)[:, 0]
    ea, eb = np.asarray(ea)[:, 0], np.asarray(eb)[:, 0]
    scale = np.abs(zb).max(-1)
    bound = estimate_bound(ea, eb, scale) + SCE_FACTOR * (np.maximum(ea, eb) / EPS) * delta * scale
    within(np.abs(za - zb).max(-1), bound, label)


def test_in_sweep_element_equals_the_tabulated_bearing_at_the_table_speeds(sweeps):
    """At the table's nodes linear interpolation returns the table's values exactly, so the two
    rotors differ only by the two programs' film noise."""
    s = sweeps["nodes"]
    _compare(s["ff"], s["tab"], FILM_NOISE, "in-sweep vs table at the nodes")


def test_tabulated_mode_and_its_interpolation_error(rotor, tabulated, sweeps):
    """``tabulate`` gives the same Bearings as the tables made by hand (the same compiled
    ``coefficients`` call: bit for bit); between the nodes the table's linear interpolation
    errs by ``h^2/8 max|K''|`` per coefficient (second differences of the table estimate K'';
    a factor 2 for its variation over an interval), which bounds the response difference."""
    fast = jr.tabulate_fluid_film(rotor, SPEEDS)
    assert fast.elements == () and len(fast.bearings) == 2
    for b, ref in zip(fast.bearings, tabulated.bearings, strict=True):
        assert io.differences(b, ref) == []
    h = SPEEDS[1] - SPEEDS[0]
    worst = 0.0
    for ref in tabulated.bearings:
        for name in ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"):
            t = np.asarray(getattr(ref, name))
            second = np.abs(np.diff(t, 2)).max() / h**2
            worst = max(worst, 2 * h**2 / 8 * second / np.abs(t).max())
    assert worst > 1e3 * FILM_NOISE  # off the nodes the interpolation error dominates
    s = sweeps["off"]
    _compare(s["ff"], s["tab"], worst + FILM_NOISE, "in-sweep vs table between the nodes")


def test_gradient_of_the_peak_wrt_clearance_matches_central_differences(rotor, sweeps):
    """d(peak radius)/d(clearance) of both bearings, reverse mode through the whole chain
    (geometry -> equilibrium -> coefficients -> sweep -> exact radius; Danskin at the argmax),
    against central differences of the same function in ln c. Scale: near the resonance the
    radius varies with ln(Omega / omega_n) on the scale of the damping ratio (zeta ~ 0.13 for
    this mode) and omega_n with ln c at a rate of order 1 (film stiffness ~ c^-2..c^-3,
    omega_n ~ k^1/2), so L = 0.1. Noise: FILM_NOISE amplified by the response's cond(D)
    (its eps-estimate); a node of the free boundary switching within +-h adds a kink of
    relative size ~1e-6 (as in test_bearings)."""
    c = float(rotor.elements[0].geometry.clearance)
    s = sweeps["nodes"]
    r = np.asarray(
        radii_from_amplitudes(
            s["ff"][0], np.array([[rotor.dof("rotor", 2, "u"), rotor.dof("rotor", 2, "v")]])
        )
    )[:, 0]
    j = int(np.argmax(r))
    assert 0 < j < len(SPEEDS) - 1  # an interior maximum: Danskin's gradient is that point's
    noise = FILM_NOISE * SCE_FACTOR * float(np.asarray(s["ff"][1]).max()) / EPS + FILM_NOISE

    def f(x):
        return float(_peak(rotor, jnp.asarray(x[0]), jnp.asarray(SPEEDS))[0][0])

    assert_matches_central_difference(
        np.array([float(s["grad"]) * c]), f, np.array([c]), np.array([[c]]), scale=0.1,
        noise=noise, label="d peak / d ln c", derivative_rtol=1e-6,
    )  # fmt: skip
    assert float(s["grad"]) != 0.0


def test_counter_rotating_shaft_is_the_mirror_image():
    """A shaft spinning about -Z: the element solves the mirror image (y -> -y). For a 360-degree
    bearing with its groove at the top under a vertical load the problem is symmetric under
    x -> -x, which maps the counter-clockwise journal onto the clockwise one, so
    K_cw = R K_ccw R with R = diag(-1, 1) (= S K S, S = diag(1, -1)). The element gets K_cw
    from a different solve (groove at -90 degrees in the solver's frame, load upwards): the
    same equations rotated by pi, equal to the rounding of the node angles (FILM_NOISE)."""
    g = PlainJournal(**GEOMETRY)
    load, sp = jnp.array([0.0, -150.0]), jnp.asarray(1300.0)
    ccw = ffb.film_state_jit(g, sp, load, 1.0)
    cw = ffb.film_state_jit(g, sp, load, -1.0)
    R = np.diag([-1.0, 1.0])
    for name in ("K", "C"):
        a, b = np.asarray(getattr(cw, name)), R @ np.asarray(getattr(ccw, name)) @ R
        within(np.abs(a - b).max(), FILM_NOISE * np.abs(b).max(), f"mirror {name}")
    assert float(cw.x) == pytest.approx(-float(ccw.x), rel=FILM_NOISE)
    assert float(cw.y) == pytest.approx(float(ccw.y), rel=FILM_NOISE)
    assert float(ccw.x) > 0 > float(cw.x)  # the journal moves with its rotation


def _geared() -> tuple[jr.System, float]:
    """The geared train of the CLI tests with the pinion (counter-rotating at 3.6x) on two
    fluid-film bearings loaded by gravity and the mesh force of 20 kW (static analysis on the
    linear bearings: statically determinate per shaft, so the loads are the film's too), and
    the driving speed at which the pinion turns at 1380 rad/s (SPEEDS[3])."""
    geared = small_geared_system()
    ratio = abs(float(np.asarray(geared.speed_ratios())[1]))
    speed = float(SPEEDS[3]) / ratio
    loads = jr.static_analysis(geared, speed, power=20e3).journal_load
    films = tuple(
        jr.FluidFilmBearing(b.shaft, b.node, geometry=PlainJournal(**GEOMETRY), load=w)
        for b, w in zip(geared.bearings, np.asarray(loads), strict=True)
        if b.shaft == "pinion"
    )
    kept = tuple(b for b in geared.bearings if b.shaft != "pinion")
    return geared.replace_components({"bearing": kept, "fluid_film_bearing": films}), speed


def test_uncoupled_and_modal_at_the_pinions_own_speed():
    """The uncoupled model keeps the pinion's fluid-film bearings, evaluated at the pinion's own
    (counter-rotating) speed: its modes equal those of the uncoupled model on the tabulated
    Bearings (``tabulate`` at driving speeds whose pinion speeds are SPEEDS: the matrices
    differ by the film noise at the bearing entries only); eigenvalues by at most
    kappa_i ||dA|| (first-order perturbation, kappa_i the eigenvalue condition number from the
    left and right eigenvectors of the state matrix) plus the two eigen-solves' own errors."""
    import scipy.linalg

    system, speed = _geared()
    ratio = float(np.asarray(system.speed_ratios())[1])
    unc = jr.uncoupled(system)
    assert unc.gears == () and unc.items("fluid_film_bearing") == system.elements
    assert unc.component_summary() == "2 disks, 2 bearings, 2 fluid-film bearings"
    assert ratio < 0 and float(np.asarray(unc.speed_ratios())[1]) == ratio
    ref = jr.uncoupled(jr.tabulate_fluid_film(system, SPEEDS / abs(ratio)))
    a, b = jr.assemble(unc, speed), jr.assemble(ref, speed)
    dK, dC = np.asarray(a.K) - np.asarray(b.K), np.asarray(a.C) - np.asarray(b.C)
    lat = [unc.dof("pinion", n, d) for n in (0, 4) for d in (0, 1)]
    mask = np.ones_like(dK, dtype=bool)
    mask[np.ix_(lat, lat)] = False
    # elsewhere the same shaft, disk and bearing terms, computed by two compiled programs: the
    # rounding of the element kernels (4-point Gauss quadrature of products, ~30 operations per
    # entry) and of the sums of <= 3 contributions, 32 EPS of the largest entry
    k_max, c_max = np.abs(np.asarray(b.K)).max(), np.abs(np.asarray(b.C)).max()
    within(np.abs(dK[mask]).max(), 32 * EPS * k_max, "dK elsewhere")
    within(np.abs(dC[mask]).max(), 32 * EPS * c_max, "dC elsewhere")
    kb = np.abs(np.asarray(b.K)[np.ix_(lat, lat)]).max()
    within(np.abs(dK).max(), FILM_NOISE * kb + 32 * EPS * k_max, "dK")
    cb = np.abs(np.asarray(b.C)[np.ix_(lat, lat)]).max()
    within(np.abs(dC).max(), FILM_NOISE * cb + 32 * EPS * c_max, "dC")
    got, want = jr.modal(unc, speed, n_modes=6), jr.modal(ref, speed, n_modes=6)
    M, K, CG = (np.asarray(x) for x in (b.M, b.K, np.asarray(b.C) + np.asarray(b.G)))
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ CG]])
    dA = np.block([[np.zeros((n, n)), np.zeros((n, n))], [-Minv @ dK, -Minv @ dC]])
    lam, yl, xr = scipy.linalg.eig(A, left=True, right=True)
    kappa = (
        np.linalg.norm(yl, axis=0) * np.linalg.norm(xr, axis=0) / np.abs(np.sum(yl.conj() * xr, 0))
    )
    near = [int(np.argmin(np.abs(lam - x))) for x in want.eigenvalues]
    s = float(np.sqrt(np.min(np.abs(np.diag(K)) / np.diag(M))))
    bound = kappa[near] * np.linalg.norm(dA, 2) + 2 * shift_invert_eig_error(
        want.frequencies, s, 2 * n
    )
    within(np.abs(got.eigenvalues - want.eigenvalues), bound, "modal")


def test_zero_speed_and_overload_are_errors_naming_the_field(rotor, sweeps):
    with pytest.raises(jr.FieldError, match="carries no load at zero speed") as e:
        jr.assemble(rotor, 0.0)
    assert e.value.field == "speeds"
    with pytest.raises(jr.FieldError, match="more than the film can carry") as e:
        jr.unbalance_response(rotor, UNBALANCES, np.linspace(1.0, 10.0, 8))
    assert e.value.field == "load"
    without = rotor.with_items(
        {"fluid_film_bearing": tuple(dataclasses.replace(b, load=None) for b in rotor.elements)}
    )
    with pytest.raises(jr.FieldError, match="field 'load' is None") as e:
        jr.assemble(without, 500.0)
    assert e.value.field == "load"
    # traced speeds are not checked on the host: the solves flag them (never a silent NaN)
    c = rotor.elements[0].geometry.clearance
    (_, (z, _, code)), _ = _peak(rotor, c, jnp.linspace(0.0, 1.0, 8))
    assert np.all(np.asarray(code) & solve.status.OUT_OF_TABLE)
    with pytest.raises(jr.FieldError, match="field 'load' must be the"):
        jr.FluidFilmBearing("rotor", 0, geometry=PlainJournal(**GEOMETRY), load=(1.0, 2.0, 3.0))
    with pytest.raises(jr.FieldError, match="field 'geometry'"):
        jr.FluidFilmBearing("rotor", 0, geometry=object())


def _model(rotor) -> jr.Model:
    arcs = np.deg2rad([[100.0, 160.0], [280.0, 160.0]])
    two = dataclasses.replace(rotor.elements[1], geometry=PlainJournal(**GEOMETRY, arcs=arcs))
    system = rotor.with_items({"fluid_film_bearing": (rotor.elements[0], two)})
    return jr.Model("ff-rotor", system, UNBALANCES, speed_range=(1200.0, 1620.0))


def test_model_file_round_trip_and_errors(rotor, tmp_path):
    model = _model(rotor)
    path = tmp_path / "ff.toml"
    jr.save(model, path)
    text = path.read_text(encoding="utf-8")
    assert text.count("[[fluid_film_bearing]]") == 2 and "clearance_um = 50.0" in text
    assert "diameter_mm = 50.0" in text and "arcs_deg = [100.0, 160.0, 280.0, 160.0]" in text
    assert text.count("arcs_deg") == 1  # the default 360-degree arc is not written
    assert io.differences(model, jr.load(path)) == []
    # the viscosity from the oil's Walther line (ISO VG 32 at 50 degC: jaxrotor.bearings)
    oil = "nu_40_cSt = 32.0\nnu_100_cSt = 5.4\noil_density = 870.0\ntemperature_degC = 50.0\n"
    walther = io.loads(text.replace("viscosity = 0.02\n", oil, 1))
    mu = float(jr.bearings.walther_viscosity(323.15, 32e-6, 313.15, 5.4e-6, 373.15, 870.0))
    assert float(walther.system.elements[0].viscosity) == mu
    for bad, key, words in (
        (text.replace("clearance_um = 50.0", "clearance_um = -50.0", 1), "clearance_um", "> 0"),
        (text.replace("clearance_um = 50.0", "clearance_um = 5000.0", 1), "clearance_um", "c/R"),
        (text.replace('type = "plain"', 'type = "journal"', 1), "type", "must be one of"),
        (text.replace('type = "plain"', 'type = "tilting"', 1), "max_eccentricity", "'plain'"),
        (text.replace("viscosity = 0.02\n", "", 1), None, "give the viscosity"),
        (
            text.replace("viscosity = 0.02\n", "viscosity = 0.02\n" + oil, 1),
            "nu_40_cSt",
            "not both",
        ),
        (text.replace("n_z = 6", "n_z = 1", 1), "n_z", "integer >= 2"),
    ):
        with pytest.raises(io.ModelFileError, match=words) as e:
            io.loads(bad, path="ff.toml")
        assert (e.value.table, e.value.index, e.value.key) == ("fluid_film_bearing", 0, key)
