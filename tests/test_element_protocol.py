"""The element protocol: new element kinds defined here, in the test file only, registered, and
used end to end (assembly, modal, unbalance response, uncoupled, TOML round trip, report)
without touching the package.

* ``Pedestal``: a foundation mass m on a spring-damper (k, c) to ground, at a shaft node, acting
  on the node's lateral translations [u, v]. It acts on existing node DOFs, so the pedestal mass
  moves with the node (a stiff pedestal-to-bearing connection): it adds m to M, k to K and c to
  C on [u, v]. A pedestal mass behind a bearing, with DOFs of its own, is in
  ``tests/test_element_dofs.py``.
* ``Tie``: a spring between the lateral translations of nodes on two shafts, dropped in the
  uncoupled model (the generic "drop" path, as for gear meshes).

The pedestal also shows the two edges a kind written outside the package reaches through the
public API: its own validation raises ``jaxrotor.FieldError``, which the model-file reader places
at the key (file and line), and a ROSS import hook (``ElementKind.ross``) that claims a ROSS
bearing subclass standing for a pedestal, so ``from_ross`` builds pedestals from it.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import EPS, assert_close_by_estimate, small_geared_system

import jaxrotor as jr
from jaxrotor import dofs, io
from jaxrotor._validate import positive
from jaxrotor.elements import (
    ElementKind,
    Field,
    RossContext,
    RossHook,
    pytree_dataclass,
    register,
    unregister,
)
from jaxrotor.elements.bearing import relative


@pytree_dataclass(meta=("shaft", "node"))
class Pedestal:
    """Foundation mass (kg) on a spring (N/m) and damper (N s/m) to ground, at a shaft node."""

    shaft: str
    node: int
    mass: Any
    stiffness: Any
    damping: Any = 0.0

    def __post_init__(self):
        owner = f"Pedestal(shaft={self.shaft!r}, node={self.node})"
        object.__setattr__(self, "mass", positive(self.mass, "mass", owner, unit="kg"))
        object.__setattr__(
            self, "stiffness", positive(self.stiffness, "stiffness", owner, unit="N/m")
        )
        # the kind's own check (the schema has none for damping): a FieldError names the field,
        # so that a model-file error is placed at its key
        c = self.damping
        if not isinstance(c, jax.core.Tracer) and not (np.ndim(c) == 0 and float(c) >= 0.0):
            raise jr.FieldError(
                f"{owner}: field 'damping' must be a number >= 0 N s/m, got {c!r}.", field="damping"
            )


def _ross_pedestal_record(get, owner, cls):
    """A ROSS bearing standing for a pedestal: its coefficients (ROSS keeps them as lists)."""
    keys = ("kxx", "kyy", "kxy", "kyx", "cxx", "cyy", "cxy", "cyx", "mxx", "myy", "mxy", "myx")
    rec = {k: np.atleast_1d(np.asarray(get(k, 0.0), dtype=np.float64)) for k in keys}
    return {"owner": owner, "n": get("n"), "frequency": get("frequency"), **rec}


def _ross_pedestal(rec, ctx: RossContext):
    same = rec["kyy"] == rec["kxx"] and rec["cyy"] == rec["cxx"] and rec["myy"] == rec["mxx"]
    cross = any(rec[k] != 0.0 for k in ("kxy", "kyx", "cxy", "cyx", "mxy", "myx"))
    if rec["frequency"] is not None or not same or cross:
        raise ValueError(f"{rec['owner']}: a pedestal is isotropic with constant coefficients.")
    k, c, m = (float(rec[key][0]) for key in ("kxx", "cxx", "mxx"))
    return (Pedestal(ctx.shaft, ctx.on_shaft(rec), mass=m, stiffness=k, damping=c),)


class PedestalKind(ElementKind):
    name = "pedestal"
    component = Pedestal
    label = "pedestals"
    nodes = (("shaft", "node"),)
    ground = True
    static_load = True
    schema = (
        Field("shaft", "shaft", required=True),
        Field("node", "node", required=True),
        Field("mass", "num", required=True, check="positive", doc="kg"),
        Field("stiffness", "num", required=True, check="positive", doc="N/m"),
        Field("damping", "num", default=0.0, doc="N s/m (checked by Pedestal itself)"),
    )
    ross = (RossHook(("RossPedestal",), _ross_pedestal_record, _ross_pedestal, "pedestals"),)

    def element_dofs(self, first):
        return dofs.node_dofs(first[0])[dofs.TRANSLATION]

    def params(self, item):
        return {"m": item.mass, "k": item.stiffness, "c": item.damping}

    def kernel(self, p, ratios, speed, group):
        eye = jnp.eye(2)
        return {"M": p["m"] * eye, "K": p["k"] * eye, "C": p["c"] * eye}


@pytree_dataclass(meta=("shaft_a", "node_a", "shaft_b", "node_b"))
class Tie:
    """A lateral spring (N/m) between nodes on two shafts."""

    shaft_a: str
    node_a: int
    shaft_b: str
    node_b: int
    stiffness: Any


class TieKind(ElementKind):
    name = "tie"
    component = Tie
    label = "ties"
    nodes = (("shaft_a", "node_a"), ("shaft_b", "node_b"))
    uncoupled = "drop"
    schema = (
        Field("shaft_a", "shaft", required=True),
        Field("node_a", "node", required=True),
        Field("shaft_b", "shaft", required=True),
        Field("node_b", "node", required=True),
        Field("stiffness", "num", required=True, check="positive", doc="N/m"),
    )

    def element_dofs(self, first):
        return np.concatenate([dofs.node_dofs(f)[dofs.TRANSLATION] for f in first])

    def params(self, item):
        return {"k": item.stiffness}

    def kernel(self, p, ratios, speed, group):
        return {"K": relative(p["k"] * jnp.eye(2))}


@pytest.fixture(scope="module", autouse=True)
def kinds():
    register(PedestalKind())
    register(TieKind())
    yield
    unregister("pedestal")
    unregister("tie")


# A stiff uniform rotor (E and G x 1e3: free-free bending far above the rigid modes) with a disk
# at mid-span, on two pedestals at its ends.
L, D, RHO = 0.5, 0.1, 7833.0
STIFF = jr.Material(rho=RHO, E=200e12, G=79.3e12)
DISK = dict(mass=20.0, Ip=0.2, It=0.1)
M_P, K_P, C_P = 15.0, 1e7, 2e3


def _rotor(**pedestal) -> jr.System:
    shaft = jr.Shaft("rotor", lengths=[L / 4] * 4, outer_diameters=[D] * 4, material=STIFF)
    peds = [Pedestal("rotor", n, mass=M_P, stiffness=K_P, **pedestal) for n in (0, 4)]
    return jr.System(shafts=[shaft], disks=[jr.Disk("rotor", 2, **DISK)], elements=peds)


def _rigid_frequencies() -> tuple[float, float]:
    """Bounce and rocking frequencies (rad/s) of the rigid rotor on its pedestals (no spin)."""
    area, inertia = np.pi * D**2 / 4, np.pi * D**4 / 64
    m_shaft = RHO * area * L
    total = m_shaft + DISK["mass"] + 2 * M_P
    # transverse inertia about the centre: shaft (translation + rotary inertia), disk, pedestals
    it = m_shaft * L**2 / 12 + RHO * inertia * L + DISK["It"] + 2 * M_P * (L / 2) ** 2
    return np.sqrt(2 * K_P / total), np.sqrt(2 * K_P * (L / 2) ** 2 / it)


def _flexibility_bound(w: float) -> float:
    """Relative frequency error of a rigid-body mode of the stiff rotor against the rigid model:
    second order in w / w_b, w_b = the free-free first bending frequency 22.37/L^2 sqrt(EI/rhoA)
    (disk and pedestal masses lower it: a factor 3 of margin on w_b, i.e. 9 on the bound)."""
    w_b = 22.37 / L**2 * np.sqrt(float(STIFF.E) * (D**2 / 16) / RHO)
    return 9.0 * (w / w_b) ** 2


def _equivalent() -> jr.System:
    """The same model from built-in kinds: each pedestal = a Disk (mass, no inertia) plus a
    Bearing (k, c) on the same node."""
    shaft = jr.Shaft("rotor", lengths=[L / 4] * 4, outer_diameters=[D] * 4, material=STIFF)
    return jr.System(
        shafts=[shaft],
        disks=[jr.Disk("rotor", 2, **DISK)]
        + [jr.Disk("rotor", n, mass=M_P, Ip=0.0, It=0.0) for n in (0, 4)],
        bearings=[jr.Bearing("rotor", n, kxx=K_P, kyy=K_P, cxx=C_P, cyy=C_P) for n in (0, 4)],
    )


def test_assembly_matches_disk_plus_bearing():
    new, ref = jr.assemble(_rotor(damping=C_P), 300.0), jr.assemble(_equivalent(), 300.0)
    for name in ("M", "K", "C", "G"):
        # the same numbers added into the same entries, in a different order: rounding of a
        # sum of at most 3 terms, 2 eps relative to the largest entry
        a, b = np.asarray(getattr(new, name)), np.asarray(getattr(ref, name))
        assert np.max(np.abs(a - b)) <= 2 * EPS * np.max(np.abs(b)), name
    m = np.asarray(new.M)
    i = _rotor().dof("rotor", 0, "u")
    assert m[i, i] > M_P  # the pedestal mass is on u of node 0


def test_modal_gives_rigid_rotor_on_pedestals():
    bounce, rocking = _rigid_frequencies()
    modes = jr.modal(_rotor(), speed=0.0, damped=False)
    w = np.sort(modes.natural_frequencies)
    lateral = w[w > 1.0][:4]  # two planes: bounce x, bounce y, rocking x, rocking y
    for got, exact in zip(lateral, [bounce, bounce, rocking, rocking], strict=True):
        assert abs(got / exact - 1) <= _flexibility_bound(exact), (got, exact)


def test_unbalance_response_matches_closed_form():
    """Unbalance U at mid-span of the symmetric rotor excites the bounce mode only:
    Z_u = U w^2 / (2 k - M_total w^2 + 2 i c w) at every node (forward, in-phase)."""
    system = _rotor(damping=C_P)
    u = 1e-4
    speeds = np.array([200.0, 400.0, 650.0, 900.0])
    res = jr.unbalance_response(system, [jr.Unbalance("rotor", 2, u)], speeds)
    total = float(np.pi * D**2 / 4 * L * RHO) + DISK["mass"] + 2 * M_P
    exact = u * speeds**2 / (2 * K_P - total * speeds**2 + 2j * C_P * speeds)
    z = np.asarray(res.amplitudes)[:, 0, system.dof("rotor", 0, "u")]
    bound = max(_flexibility_bound(w) for w in _rigid_frequencies())
    # the flexible correction to the response scales like that of the frequencies, relative to
    # the distance from resonance: a factor 1/(2 zeta) at most near the bounce frequency
    zeta = 2 * C_P / (2 * np.sqrt(2 * K_P * total))
    assert np.all(np.abs(z / exact - 1) <= bound / (2 * zeta))
    ref = jr.unbalance_response(_equivalent(), [jr.Unbalance("rotor", 2, u)], speeds)
    # the same linear systems up to the rounding of the matrix entries (see assembly): the
    # solves' own error estimate bounds the difference
    est = np.asarray(ref.error_estimate).max() + 10 * EPS
    diff = np.abs(np.asarray(res.amplitudes) - np.asarray(ref.amplitudes)).max()
    assert diff <= est * np.abs(np.asarray(ref.amplitudes)).max()


def test_uncoupled_keeps_and_drops_by_kind():
    geared = small_geared_system()
    peds = (Pedestal("pinion", 5, mass=3.0, stiffness=1e6), Pedestal("driver", 1, 4.0, 2e6))
    tie = Tie("driver", 6, "pinion", 0, stiffness=5e5)
    system = geared.replace_components({"pedestal": peds, "tie": (tie,)})
    assert system.items("pedestal") == peds and system.items("tie") == (tie,)
    unc = jr.uncoupled(system)
    assert unc.items("pedestal") == peds  # kept
    assert unc.items("tie") == () and unc.gears == ()  # dropped, with the gear mesh
    ratios = np.asarray(system.speed_ratios())
    assert np.array_equal(np.asarray(unc.speed_ratios()), ratios)
    # the uncoupled matrices: those of the system without tie and mesh, plus the pedestals
    plain = jr.uncoupled(geared.replace_components({"pedestal": peds}))
    a, b = jr.assemble(unc, 100.0), jr.assemble(plain, 100.0)
    for name in ("M", "K", "C", "G"):
        assert np.array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))
    # the tie's stiffness is in the coupled K, between the two nodes' u
    k = np.asarray(jr.assemble(system, 100.0).K)
    i, j = system.dof("driver", 6, "u"), system.dof("pinion", 0, "u")
    assert k[i, j] == -5e5


def test_static_load_goes_through_pedestals():
    from jaxrotor.design import tolerance

    loads = tolerance.journal_loads(_rotor(), "rotor")
    total = float(np.pi * D**2 / 4 * L * RHO) + DISK["mass"]
    # symmetric rotor: half the rotor's mass on each pedestal (rounding of a short sum)
    assert loads.keys() == {0, 4}
    assert loads[0] == pytest.approx(total / 2, rel=10 * EPS)
    assert loads[4] == pytest.approx(total / 2, rel=10 * EPS)


def _model() -> jr.Model:
    return jr.Model(
        "pedestal-rotor",
        _rotor(damping=C_P),
        (jr.Unbalance("rotor", 2, 1e-4),),
        probes=(jr.Probe("mid", "rotor", 2), jr.Probe("end", "rotor", 0)),
        speed_range=(0.0, 1000.0),
        rated_speed=700.0,
    )


def test_toml_round_trip(tmp_path):
    model = _model()
    path = tmp_path / "pedestal.toml"
    jr.save(model, path)
    text = path.read_text(encoding="utf-8")
    assert text.count("[[pedestal]]") == 2 and "stiffness = 1.0e7" in text
    again = jr.load(path)
    assert io.differences(model, again) == []
    bad = text.replace("mass = 15.0", "mass = -15.0", 1)
    with pytest.raises(io.ModelFileError) as exc:
        io.loads(bad, path="p.toml")
    assert (exc.value.table, exc.value.index, exc.value.key) == ("pedestal", 0, "mass")
    assert "must be > 0 kg" in str(exc.value)
    with pytest.raises(io.ModelFileError, match="did you mean 'damping'"):
        io.loads(text.replace("damping = 2000.0", "dampng = 2000.0", 1))


def test_kind_field_error_is_placed_at_the_key(tmp_path):
    """The schema does not check the damping; the Pedestal does, raising ``jaxrotor.FieldError``:
    the reader places it at the key, with the file and the line."""
    path = tmp_path / "pedestal.toml"
    jr.save(_model(), path)
    lines = path.read_text(encoding="utf-8").splitlines()
    second = [i for i, t in enumerate(lines) if t.startswith("damping = ")][1]
    lines[second] = "damping = -5.0"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(io.ModelFileError) as exc:
        jr.load(path)
    err = exc.value
    assert (err.path, err.line) == (str(path), second + 1)
    assert (err.table, err.index, err.key) == ("pedestal", 1, "damping")
    assert str(err).startswith(f"{path}:{second + 1}: 2nd [[pedestal]], key 'damping': ")
    assert "must be a number >= 0 N s/m, got -5.0" in str(err)
    assert jr.FieldError is jr.elements.FieldError and issubclass(jr.FieldError, ValueError)


def test_ross_import_uses_the_kinds_hook(tmp_path):
    """A ROSS bearing subclass claimed by the pedestal's ROSS hook: ``from_ross`` builds
    pedestals from it (its own class wins over the bearing kind's claim of every
    ``BearingElement``), from the object and from ROSS's saved file alike."""
    rs = pytest.importorskip("ross")
    from jaxrotor.io.ross import from_ross, load_ross_toml

    class RossPedestal(rs.BearingElement):
        """A pedestal in ROSS: a bearing with a constant isotropic mass (on the node's DOFs)."""

        def __init__(self, n, m, k, c, tag=None):
            super().__init__(n=n, kxx=k, cxx=c, mxx=m, tag=tag)
            self.m, self.k, self.c = m, k, c  # ROSS saves the class name when it can rebuild it

    base = rs.rotor_example()
    peds = [RossPedestal(n, M_P, K_P, C_P) for n in (0, 6)]
    rotor = rs.Rotor(base.shaft_elements, base.disk_elements, peds)
    model = from_ross(rotor)
    assert model.system.bearings == () and len(model.system.disks) == 2  # ROSS's own disks
    assert [(p.node, p.mass, p.stiffness, p.damping) for p in model.system.items("pedestal")] == [
        (0, M_P, K_P, C_P),
        (6, M_P, K_P, C_P),
    ]
    assert "2 pedestals" in model.description and model.assumptions == ()
    # the same ROSS model with plain bearings: the bearing kind maps each to Bearing + Disk
    plain = [rs.BearingElement(n, kxx=K_P, cxx=C_P, mxx=M_P) for n in (0, 6)]
    ref = from_ross(rs.Rotor(base.shaft_elements, base.disk_elements, plain))
    assert len(ref.system.bearings) == 2 and len(ref.system.disks) == 4
    new, old = jr.assemble(model.system, 300.0), jr.assemble(ref.system, 300.0)
    for name in ("M", "K", "C", "G"):
        # the same numbers added into the same entries, in another order (as in
        # test_assembly_matches_disk_plus_bearing): 2 eps relative to the largest entry
        a, b = np.asarray(getattr(new, name)), np.asarray(getattr(old, name))
        assert np.max(np.abs(a - b)) <= 2 * EPS * np.max(np.abs(b)), name
    rotor.save(tmp_path / "pedestals.toml")
    assert '["RossPedestal_' in (tmp_path / "pedestals.toml").read_text(encoding="utf-8")
    again = load_ross_toml(tmp_path / "pedestals.toml")
    la, ta = jax.tree_util.tree_flatten(again.system)
    lb, tb = jax.tree_util.tree_flatten(model.system)
    assert ta == tb
    assert all(
        np.asarray(x).tobytes() == np.asarray(y).tobytes() for x, y in zip(la, lb, strict=True)
    )


def test_report_lists_the_kind(tmp_path):
    from jaxrotor import report

    assert _rotor().component_summary() == "1 disks, 2 pedestals"
    res = report.analyse(_model(), n_speeds=16, n_campbell=3)
    out = report.write_report(res, tmp_path / "r")
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "- components: 1 disks, 2 pedestals" in md


def test_block_solver_and_report_see_a_new_coupling_kind():
    """A kind with two nodes joins the block solver's coupling graph, and the report's
    uncoupled model (``without_meshes``) zeroes it like a gear mesh."""
    from jaxrotor import report

    tie = Tie("driver", 6, "pinion", 0, stiffness=5e5)
    system = small_geared_system().replace_components({"tie": (tie,)})
    unbalances = [jr.Unbalance("driver", 3, 1e-4)]
    speeds = np.array([60.0, 180.0])
    dense = jr.unbalance_response(system, unbalances, speeds, solver="dense")
    block = jr.unbalance_response(system, unbalances, speeds, solver="block")
    # two solves of the same system: each within its own error estimate (lateral u, v DOFs,
    # per speed) of the exact answer; harmonic 0 (the driver's: the only unbalanced shaft)
    a, b = np.asarray(block.amplitudes)[:, 0], np.asarray(dense.amplitudes)[:, 0]
    ea, eb = np.asarray(block.error_estimate)[:, 0], np.asarray(dense.error_estimate)[:, 0]
    assert_close_by_estimate(a, b, ea, eb, "tie")
    zeroed = report.without_meshes(system)
    assert float(zeroed.items("tie")[0].stiffness) == 0.0
    a, b = jr.assemble(zeroed, 100.0), jr.assemble(jr.uncoupled(system), 100.0)
    for name in ("M", "K", "C", "G"):  # the zeroed elements add exact zeros
        assert np.array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))


def test_system_elements_field():
    shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4)
    b = jr.Bearing("rotor", 0, kxx=1e7, kyy=1e7)
    p = Pedestal("rotor", 4, mass=2.0, stiffness=1e6)
    s = jr.System(shafts=[shaft], elements=[p, b])
    assert s.bearings == (b,) and s.elements == (p,)  # a built-in kind joins its own field
    assert s.items("pedestal") == (p,) and [k.name for k, _ in s.components()] == [
        "bearing",
        "pedestal",
    ]
    with pytest.raises(ValueError, match="not the component of a registered element kind"):
        jr.System(shafts=[shaft], elements=[object()])
    with pytest.raises(ValueError, match=r"Pedestal\('rotor' node 9\): node=9 is outside"):
        jr.System(shafts=[shaft], elements=[Pedestal("rotor", 9, mass=2.0, stiffness=1e6)])


def test_ross_claims_are_checked(tmp_path, monkeypatch):
    """No ROSS needed: ROSS's saved file of ``rotor_example`` (tests/data). A ROSS class claimed
    by two kinds' hooks is an error; an unclaimed class is an error listing what is imported."""
    from pathlib import Path

    from jaxrotor.io.ross import load_ross_toml

    fixture = Path(__file__).parent / "data" / "ross_rotor_example.toml"
    assert "2 bearings/seals, 0 couplings, 0 pedestals." in load_ross_toml(fixture).description
    edited = tmp_path / "magnetic.toml"
    edited.write_text(fixture.read_text(encoding="utf-8") + '\n["MagneticBearing_M"]\nn = 1\n')
    with pytest.raises(ValueError, match=r"MagneticBearing; it imports .* tables, .* RossPedestal"):
        load_ross_toml(edited)
    twice = RossHook(("DiskElement",), _ross_pedestal_record, _ross_pedestal, "pedestals")
    monkeypatch.setattr(PedestalKind, "ross", (twice,))
    with pytest.raises(ValueError, match="'DiskElement' is claimed by two ROSS hooks"):
        load_ross_toml(fixture)
