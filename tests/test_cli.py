"""The command line and the report folder it writes (small geared model, fast settings; the
model carries gear excitations, so the same run also writes their part of the report).

Tolerances: report numbers are the library's values written to JSON with ``repr`` precision and
read back (exact), scaled by unit conversions (1e-12 covers a few roundings and the report's own
reductions of the same arrays); the CSV holds 10 significant digits (5e-10 relative).
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest
from helpers import SMALL_TEETH, small_gear_excitations, small_toothed_system

import jaxrotor as jr
from jaxrotor import cli, solve, units
from jaxrotor.analysis import gear_excitation
from jaxrotor.io import toml as model_toml
from jaxrotor.model.case import Model
from jaxrotor.report import check_out_dir
from jaxrotor.report.gear_results import analyse_gears

TORQUE = 1000.0  # N m on the driving gear (the gear excitations' static mesh force)
N_SPEEDS = 16


def _model() -> Model:
    system = small_toothed_system()
    return Model(
        "small-geared",
        system,
        [
            jr.Unbalance("driver", 5, units.gmm_to_kgm(500.0)),
            jr.Unbalance("pinion", 5, units.gmm_to_kgm(20.0), angle=0.5),
        ],
        probes=[("driver bearing", "driver", 4), ("pinion end", "pinion", 5)],
        speed_range=(units.rpm_to_rad_s(500.0), units.rpm_to_rad_s(3000.0)),
        rated_speed=units.rpm_to_rad_s(2500.0),
        gear_excitations=small_gear_excitations(torque=TORQUE),
    )


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    path = folder / "small.toml"
    model_toml.save(_model(), path)
    with contextlib.redirect_stdout(io.StringIO()) as stdout:
        rc = cli.main(
            [
                "run",
                str(path),
                "--out",
                str(folder / "out"),
                "--n-speeds",
                "16",
                "--n-campbell",
                "6",
            ]
        )
    assert rc == 0
    (folder / "stdout.txt").write_text(stdout.getvalue())
    return folder / "out" / "small-geared"


def test_model_file_holds_the_gear_excitations(report):
    back = model_toml.load(report.parent.parent / "small.toml")
    assert model_toml.differences(back, _model()) == []
    assert back.gear_excitations.transmission_errors[0].teeth == SMALL_TEETH[0]


def test_headline_table_printed_before_the_report_path(report):
    out = (report.parent.parent / "stdout.txt").read_text().splitlines()
    s = json.loads((report / "summary.json").read_text())
    assert out[-1] == f"report written to {report}/report.html"
    assert out[0].startswith("small-geared: 2 shaft(s)") and "solver" in out[0]
    tors = s["torsional_natural_frequencies_cpm"]["coupled"]
    assert any(ln.startswith("torsional natural frequencies") for ln in out)
    assert f"{tors[0]:.0f}" in "\n".join(out)
    header = next(i for i, ln in enumerate(out) if ln.startswith("probe "))
    rows = out[header + 1 : -1]
    assert [r.split("  ")[0].strip() for r in rows] == list(s["probes"])
    for row, (name, pr) in zip(rows, s["probes"].items(), strict=True):
        cells = row[len(name) :].split()
        # the printed figures are the summary's, rounded to 4 significant digits (p-p, radii) and
        # to whole rpm: compare at that rounding
        assert cells[0] == f"{pr['max_peak_to_peak_um']:.4g}"
        assert cells[1] == f"{pr['at_driver_rpm']:.0f}"
        assert cells[2] == f"{pr['rated']['exact_max_radius_um']:.4g}"
        assert cells[4] == f"{pr['rated']['eq26_max_radius_um']:.4g}"
    # the columns line up: every row as wide as the header
    assert len({len(ln) for ln in out[header:-1]}) == 1


def test_report_folder_contents(report):
    for name in (
        "summary.json",
        "response.csv",
        "report.html",
        "report.md",
        "campbell.png",
        "orbits_rated.png",
        "response_driver.png",
        "response_pinion.png",
        "cross_response.png",
    ):
        assert (report / name).stat().st_size > 0, name
    html = (report / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 5


def test_summary_numbers_are_computed(report):
    s = json.loads((report / "summary.json").read_text())
    m = _model()
    speeds = np.linspace(*m.speed_range, 16)
    resp = jr.unbalance_response(m.system, m.unbalances, speeds)
    assert s["solver"] == resp.solver == solve.choose_solver(m.system)
    pp = np.asarray(resp.peak_to_peak("pinion", 5))
    got = s["probes"]["pinion end"]
    np.testing.assert_allclose(got["max_peak_to_peak_um"], units.m_to_um(pp.max()), rtol=1e-12)
    np.testing.assert_allclose(got["at_driver_rpm"], units.rad_s_to_rpm(speeds[pp.argmax()]))
    rated = got["rated"]
    # Eq. (26) is an upper bound on the exact radius; sampling approaches it from below.
    assert rated["eq26_max_radius_um"] >= rated["exact_max_radius_um"] * (1 - 1e-12)
    for n, v in rated["sampled_max_radius_full_period_um"].items():
        assert v <= rated["exact_max_radius_um"] * (1 + 1e-12), n
    assert rated["sampled_max_radius_full_period_um"]["1000"] == pytest.approx(
        rated["exact_max_radius_um"], rel=1e-3
    )
    tors = s["torsional_natural_frequencies_cpm"]
    assert set(tors) == {"damped_at_rated", "coupled", "torsion_only"}
    assert all(f > 0 for f in tors["torsion_only"])


def test_csv_has_one_row_per_speed(report):
    data = np.genfromtxt(report / "response.csv", delimiter=",", skip_header=1)
    assert data.shape[0] == 16
    np.testing.assert_allclose(data[[0, -1], 0], [500.0, 3000.0])


def test_examples_listed(capsys):
    assert cli.main(["examples"]) == 0
    assert "turbo-chiller" in capsys.readouterr().out


def test_bad_file_reports_table_key_and_line(tmp_path, capsys):
    text = model_toml.dumps(_model()).replace("stiffness = 8.0e8", "stiffness = -1.0", 1)
    assert "stiffness = -1.0" in text
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert cli.main(["run", str(path), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    line = 1 + text.splitlines().index("stiffness = -1.0")
    assert f"bad.toml:{line}: 1st [[gear]], key 'stiffness'" in err


def test_bad_speed_range(tmp_path):
    path = tmp_path / "m.toml"
    model_toml.save(_model(), path)
    with pytest.raises(SystemExit, match="speed-range"):
        cli.main(["run", str(path), "--speed-range", "3000", "500", "--out", str(tmp_path)])


def test_unknown_model(tmp_path):
    with pytest.raises(SystemExit, match="neither a model file nor an example"):
        cli.main(["run", "no-such-model", "--out", str(tmp_path)])


def test_sensitivity_command(tmp_path, capsys):
    path = tmp_path / "m.toml"
    model_toml.save(_model(), path)
    out = tmp_path / "sens.json"
    rc = cli.main(
        [
            "sensitivity",
            str(path),
            "--probe",
            "pinion end",
            "--n-speeds",
            "8",
            "--top",
            "3",
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    rep = json.loads(out.read_text())
    (probe,) = rep["probes"]
    assert probe["probe"] == "pinion end" and len(probe["top"]) == 3
    assert "pinion end" in capsys.readouterr().out


# ------------------------------------------------------------------ the gear excitations
def test_gear_report_files_and_headline(report):
    for name in (
        "gear_response.csv",
        "gear_campbell.png",
        "gear_mesh_force_0.png",
        "gear_bearing_forces.png",
        "gear_orbits_rated.png",
        "gear_waterfall.png",
    ):
        assert (report / name).stat().st_size > 0, name
    md = (report / "report.md").read_text()
    assert "## Gear excitations" in md and "![gear_mesh_force_0](gear_mesh_force_0.png)" in md
    assert "mesh 0 stiffness variation k_n = 8e+07 N/m" in md
    s = json.loads((report / "summary.json").read_text())["gear_excitations"]
    mesh = s["meshes"]["0"]
    stdout = (report.parent.parent / "stdout.txt").read_text()
    line = next(ln for ln in stdout.splitlines() if ln.startswith("gear mesh 0"))
    assert f"max K_v {mesh['max_dynamic_factor']:.4g}" in line
    assert f"max dynamic mesh force {mesh['max_dynamic_mesh_force_N']:.4g} N" in line
    assert "mesh 0 stiffness variation (1 harmonic(s)): not analysed here" in stdout
    # a later run may replace the folder (gear_response.csv is one of a report's files)
    check_out_dir(report)


def test_gear_report_numbers_are_the_gear_response(report):
    m = _model()
    z1 = SMALL_TEETH[0]
    grid = np.append(np.linspace(*m.speed_range, N_SPEEDS), m.rated_speed)
    ex = m.gear_excitations
    resp = jr.gear_response(
        m.system,
        grid,
        unbalances=m.unbalances,
        runouts=ex.runouts,
        transmission_errors=ex.transmission_errors,
    )
    s = json.loads((report / "summary.json").read_text())["gear_excitations"]
    # the harmonics: the shafts' 1x (driver 1, pinion 72/20) and 72, 144 x the driver speed
    ratios = [h["order_of_driver_speed"] for h in s["harmonics"]]
    assert ratios == [1.0, z1 / SMALL_TEETH[1], z1, 2 * z1]
    kv = np.asarray(resp.dynamic_factor(TORQUE, throw=False))
    mesh = s["meshes"]["0"]
    np.testing.assert_allclose(mesh["max_dynamic_factor"], kv[:-1].max(), rtol=1e-12)
    np.testing.assert_allclose(mesh["rated"]["dynamic_factor"], kv[-1], rtol=1e-12)
    margin = np.asarray(resp.contact_margin(TORQUE))
    np.testing.assert_allclose(mesh["min_contact_margin"], margin[:-1].min(), rtol=1e-12)
    pp = np.asarray(resp.peak_to_peak("pinion", 5))
    got = s["probes"]["pinion end"]["max_peak_to_peak_um"]
    np.testing.assert_allclose(got, units.m_to_um(pp[:-1].max()), rtol=1e-12)
    # bearing 2 (pinion node 0, diagonal K and C): max_t |(K + i w C) z| in numpy
    b = m.system.bearings[2]
    z = np.asarray(resp.response.complex_amplitudes("pinion", 0))  # (S, n_h, 2)
    w = np.asarray(resp.frequencies)
    f = np.stack([(b.kxx + 1j * w * b.cxx) * z[..., 0], (b.kyy + 1j * w * b.cyy) * z[..., 1]], -1)
    ref = np.asarray(
        gear_excitation.max_radius_grouped(
            np.stack([f.real, -f.imag], -1), resp.groups, resp.orders
        )
    )
    got = s["bearings"]["bearing 2 (pinion node 0)"]["max_force_N"]
    np.testing.assert_allclose(got, ref[:-1].max(), rtol=1e-12)
    # the waterfall's amplitudes: each harmonic's larger semi-axis at the first probe, from the
    # same compiled sweep on the same speeds (so equal bit for bit) and numpy's SVD
    g = analyse_gears(m, grid[:-1], m.rated_speed)
    c = np.asarray(resp.response.coefficients("pinion", 5))[:-1]
    np.testing.assert_array_equal(
        g.harmonic_amplitude["pinion end"], np.linalg.svd(c, compute_uv=False)[..., 0]
    )
    data = np.genfromtxt(report / "gear_response.csv", delimiter=",", skip_header=1)
    assert data.shape[0] == N_SPEEDS
    np.testing.assert_allclose(data[:, 2], kv[:-1], rtol=5e-10)  # 10 significant digits
