"""Issue 11: every bad input a clean error, reports written atomically, nothing lost.

One test (or a parametrised group) per item of the issue, each reproducing the reported defect.
The report tests run the real analysis on the Jeffcott example (8 speeds) and on a small geared
two-shaft model with every unbalance zero; the SIGTERM test runs the CLI in a subprocess.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import jax
import numpy as np
import pytest
from helpers import small_geared_system

import jaxrotor as jr
from jaxrotor import _atomic, cli, io, report, units
from jaxrotor.examples import jeffcott
from jaxrotor.io import ModelFileError
from jaxrotor.model.case import Model

ROOT = Path(jr.__file__).resolve().parents[1]
SHIPPED = ROOT / "jaxrotor" / "examples" / "turbo_chiller.toml"


@pytest.fixture(scope="module")
def results():
    return report.analyse(jeffcott.build(), n_speeds=8, n_campbell=4)


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _others(folder: Path) -> list[str]:
    """What lies beside ``folder`` (temporary or old copies would show here)."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name != folder.name)


def _one_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("jaxrotor: "), err
    return lines[0]


# ----------------------------------------------------------------------------- 1. atomic reports
@pytest.mark.parametrize(
    "where, exc",
    [
        ("write._write_csv", OSError(28, "No space left on device")),
        ("pages.markdown", RuntimeError("crash while writing")),
        ("pages.html_page", KeyboardInterrupt()),
    ],
)
def test_failed_write_leaves_previous_report(tmp_path, results, monkeypatch, where, exc):
    out = tmp_path / "out" / "jeffcott"
    report.write_report(results, out)
    before = _snapshot(out)
    assert {"summary.json", "response.csv", "report.html", "campbell.png"} <= set(before)

    def fail(*args, **kwargs):
        raise exc

    monkeypatch.setattr(f"jaxrotor.report.{where}", fail)
    changed = dataclasses.replace(results, speeds=results.speeds * 1.01)  # a different report
    with pytest.raises(type(exc)):
        report.write_report(changed, out)
    assert _snapshot(out) == before
    assert _others(out) == []  # the temporary folder is gone too


def test_rewrite_replaces_the_whole_folder(tmp_path, results):
    out = tmp_path / "jeffcott"
    report.write_report(results, out)
    (out / "response_old_shaft.png").write_bytes(b"a figure of an earlier model")
    changed = dataclasses.replace(results, speeds=results.speeds * 1.01)
    report.write_report(changed, out)
    assert "response_old_shaft.png" not in _snapshot(out)
    s = json.loads((out / "summary.json").read_text())
    assert s["speed_range_rpm"][1] == pytest.approx(units.rad_s_to_rpm(changed.speeds[-1]))
    assert _others(out) == []


def test_report_never_replaces_a_folder_of_other_files(tmp_path, results):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not a jaxrotor report.*notes.txt"):
        report.write_report(results, tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]


_SLOW_WRITE = textwrap.dedent(
    """
    import sys, time
    import jaxrotor.report.write as r
    original = r._write_csv
    def slow(*args):
        original(*args)          # summary.json and response.csv are now in the temporary folder
        print("WRITING", flush=True)
        time.sleep(120)
    r._write_csv = slow
    from jaxrotor.cli import main
    sys.exit(main(sys.argv[1:]))
    """
)


def test_sigterm_during_the_write_leaves_previous_report(tmp_path):
    out = tmp_path / "out" / "jeffcott"
    out.mkdir(parents=True)
    old = {
        "summary.json": b'{"model": "previous run"}\n',
        "response.csv": b"driver_rpm\n1\n",
        "report.md": b"# previous\n",
        "report.html": b"<p>previous</p>\n",
        "campbell.png": b"previous figure",
    }
    for name, data in old.items():
        (out / name).write_bytes(data)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    args = ["run", "jeffcott", "--out", str(tmp_path / "out"), "--n-speeds", "8"]
    proc = subprocess.Popen(
        [sys.executable, "-c", _SLOW_WRITE, *args, "--n-campbell", "4"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        line = proc.stdout.readline()  # blocks until the write has begun (or the run ended)
        assert line.strip() == "WRITING", (line, proc.stderr.read() if proc.poll() else "")
        assert _snapshot(out) == old  # half a new report exists, but only in the temporary folder
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=60)
    finally:
        proc.kill()
    err = proc.stderr.read()
    assert rc == 143
    last = err.strip().splitlines()[-1]
    assert last.startswith("jaxrotor: terminated") and "Traceback" not in err
    assert _snapshot(out) == old
    assert _others(out) == []


def test_io_save_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "m.toml"
    io.save(jeffcott.build(), path)
    before = path.read_bytes()

    def fail(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_atomic.os, "fsync", fail)
    with pytest.raises(OSError):
        io.save(dataclasses.replace(jeffcott.build(), name="other"), path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["m.toml"]


# ----------------------------------------------------------------------------- 2. CLI failures
def _no_analysis(*args, **kwargs):
    raise AssertionError("the analysis must not start")


@pytest.mark.parametrize("case", ["existing file", "through a file", "long name", "no access"])
def test_out_is_checked_before_the_analysis(tmp_path, monkeypatch, capsys, case):
    monkeypatch.setattr(report, "analyse", _no_analysis)
    (tmp_path / "afile").write_text("x")
    out = {
        "existing file": tmp_path / "afile",
        "through a file": tmp_path / "afile" / "sub",
        "long name": tmp_path / ("x" * 300),
        "no access": tmp_path / "locked" / "out",
    }[case]
    if case == "no access":
        (tmp_path / "locked").mkdir(mode=0o500)
        if os.access(tmp_path / "locked", os.W_OK):  # running as root
            pytest.skip("permissions are not enforced for this user")
    argv = ["run", "jeffcott", "--out", str(out), "--no-subfolder"]
    assert cli.main(argv) == 2
    line = _one_line(capsys.readouterr().err)
    assert "output folder" in line


def test_cli_grid_sizes_are_bounded(capsys):
    assert cli.main(["run", "jeffcott", "--n-speeds", "1000000000"]) == 2
    assert "--n-speeds must be between 2 and 100000" in _one_line(capsys.readouterr().err)


@pytest.mark.parametrize(
    "exc, rc, text",
    [(KeyboardInterrupt(), 130, "interrupted"), (RuntimeError("boom"), 1, "internal error")],
)
def test_cli_interrupt_and_unexpected_errors_are_one_line(
    tmp_path, monkeypatch, capsys, exc, rc, text
):
    def raise_(*args, **kwargs):
        raise exc

    monkeypatch.setattr(report, "analyse", raise_)
    monkeypatch.delenv("JAXROTOR_TRACEBACK", raising=False)
    assert cli.main(["run", "jeffcott", "--out", str(tmp_path)]) == rc
    assert text in _one_line(capsys.readouterr().err)


def test_cli_bad_model_is_one_line(tmp_path, capsys):
    assert cli.main(["run", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "is a directory" in _one_line(capsys.readouterr().err)


# ----------------------------------------------------------------------------- 3. model names
@pytest.mark.parametrize(
    "name, folder",
    [
        ("../x", "_x"),
        ("/etc/passwd", "_etc_passwd"),
        ("a\x00b", "a_b"),
        ("..", "model"),
        ("turbo chiller (v2)", "turbo_chiller__v2_"),
        ("C:\\temp", "C__temp"),
        ("x" * 300, "x" * 100),
        ("jeffcott", "jeffcott"),
    ],
)
def test_safe_folder_name(name, folder):
    assert report.safe_folder_name(name) == folder


def test_model_name_cannot_escape_out(tmp_path, results, monkeypatch, capsys):
    model = dataclasses.replace(jeffcott.build(), name="../../escape")
    path = tmp_path / "m.toml"
    io.save(model, path)
    monkeypatch.setattr(report, "analyse", lambda m, **kw: dataclasses.replace(results, model=m))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "_.._escape" / "report.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.toml", "out"]


# ----------------------------------------------------------------------------- 4. optional parts
def test_report_of_a_model_without_probes(tmp_path):
    model = dataclasses.replace(jeffcott.build(), probes=())
    res = report.analyse(model, n_speeds=8, n_campbell=4)
    out = report.write_report(res, tmp_path / "r")
    files = _snapshot(out)
    assert {"summary.json", "response.csv", "report.md", "report.html", "campbell.png"} <= set(
        files
    )
    assert json.loads(files["summary.json"])["probes"] == {}


def _geared_zero_unbalance() -> Model:
    system = small_geared_system()
    return Model(
        "zero-unbalance",
        system,
        [jr.Unbalance("driver", 5, 0.0), jr.Unbalance("pinion", 5, 0.0)],
        probes=[("driver bearing", "driver", 4), ("pinion end", "pinion", 5)],
        speed_range=(units.rpm_to_rad_s(500.0), units.rpm_to_rad_s(3000.0)),
    )


def test_report_of_a_two_shaft_model_with_zero_unbalances(tmp_path):
    # the grid sizes and structure of tests/test_cli.py's model: the compiled code is shared
    res = report.analyse(_geared_zero_unbalance(), n_speeds=16, n_campbell=6)
    out = report.write_report(res, tmp_path / "r")
    files = _snapshot(out)
    summary = json.loads(files["summary.json"])
    assert summary["probes"]["pinion end"]["max_peak_to_peak_um"] == 0.0
    md = files["report.md"].decode()
    # Table 3's relative errors have a zero reference: written "n/a", not a ZeroDivisionError
    assert "| pinion end | 0.0000 | n/a |" in md
    assert {"orbits_rated.png", "cross_response.png", "eq26_vs_exact.png"} <= set(files)


def test_report_of_a_model_without_unbalances(tmp_path):
    m = _geared_zero_unbalance()
    m = Model(
        m.name, m.system, [], probes=m.probes, speed_range=m.speed_range, rated_speed=m.rated_speed
    )
    res = report.analyse(m, n_speeds=16, n_campbell=6)  # same shapes as above: no new compile
    summary = json.loads(_snapshot(report.write_report(res, tmp_path / "r"))["summary.json"])
    assert summary["probes"]["pinion end"]["max_peak_to_peak_um"] == 0.0  # exactly: no force
    assert summary["torsional_natural_frequencies_cpm"]["torsion_only"]


# ----------------------------------------------------------------------------- 5. loader gaps
TEXT = SHIPPED.read_text(encoding="utf-8")
RATED_LINE = 1 + TEXT.split("\n").index("rated_speed_rpm = 3420.0")


@pytest.mark.parametrize(
    "case, data, line, match",
    [
        ("latin-1", TEXT.replace("# Units", "# µ Units", 1).encode("latin-1"), 2, "0xB5"),
        (
            "stray 0xFF",
            TEXT.encode().replace(b"[model]", b"[model]\xff", 1),
            TEXT.splitlines().index("[model]") + 1,  # the line of [model] in the shipped file
            "0xFF",
        ),
        ("UTF-16", TEXT.encode("utf-16"), 1, "UTF-16 encoded"),
        # the nesting starts on the line after the shipped file's last
        (
            "deep",
            TEXT.encode() + b"x = " + b"[" * 5000 + b"]" * 5000,
            TEXT.count("\n") + 1,
            "nested",
        ),
        (
            "huge int",
            TEXT.replace("rated_speed_rpm = 3420.0", "rated_speed_rpm = 1" + "0" * 5000).encode(),
            RATED_LINE,
            "4300 digits",
        ),
    ],
)
def test_unreadable_files_name_file_and_line(tmp_path, case, data, line, match):
    path = tmp_path / "m.toml"
    path.write_bytes(data)
    with pytest.raises(ModelFileError, match=match) as info:
        io.load(path)
    assert info.value.path == str(path) and info.value.line == line
    assert str(info.value).startswith(f"{path}:{line}: ")


def test_directory_and_bom(tmp_path):
    with pytest.raises(ModelFileError, match="is a directory") as info:
        io.load(tmp_path)
    assert info.value.path == str(tmp_path)
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + TEXT.encode())
    assert io.differences(io.load(path), io.loads(TEXT)) == []
    assert io.differences(io.loads("\ufeff" + TEXT), io.loads(TEXT)) == []


# ----------------------------------------------------------------------------- 6. line numbers
@pytest.mark.parametrize("sep", ["\u2028", "\u2029", "\u0085"])
def test_unicode_line_separators_in_comments_do_not_shift_lines(sep):
    text = TEXT.replace("# Units:", f"# Units{sep}:", 1).replace(
        "rated_speed_rpm = 3420.0", "rated_speed_rpm = -1.0"
    )
    with pytest.raises(ModelFileError) as info:
        io.loads(text, path="m.toml")
    assert (info.value.line, info.value.key) == (RATED_LINE, "rated_speed_rpm")


# ----------------------------------------------------------------------------- 7. silent casts
def test_complex_and_float32_inputs_are_rejected():
    m = jeffcott.build()
    with pytest.raises(ValueError, match="field 'kxx' is complex"):
        jr.Bearing("rotor", 0, kxx=np.array(1e8 * (1 + 0.05j)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning either: an error before any cast
        with pytest.raises(ValueError, match="field 'speeds' is complex"):
            jr.unbalance_response(m.system, m.unbalances, np.array([1.0 + 1j, 2.0]))
    with pytest.raises(ValueError, match="field 'speeds' is float32"):
        jr.unbalance_response(m.system, m.unbalances, np.array([1.0, 2.0], np.float32))
    with pytest.raises(ValueError, match="field 'speeds' is float32"):
        jr.campbell(m.system, np.array([1.0, 2.0], np.float32))
    with pytest.raises(ValueError, match="is complex"):
        jr.modal(m.system, 1.0 + 0.5j)


# ----------------------------------------------------------------------------- 8. Model checks
@pytest.mark.parametrize(
    "change, match",
    [
        (dict(unbalances=[jr.Unbalance("nope", 0, 1e-4)]), "shaft='nope' is not a shaft"),
        (dict(unbalances=[jr.Unbalance("rotor", 99, 1e-4)]), "node=99 is outside"),
        (dict(rated_speed=-1.0), "field 'rated_speed' must be > 0"),
        (dict(rated_speed=float("nan")), "field 'rated_speed' contains non-finite"),
        (dict(speed_range=(0.0, float("inf"))), "field 'speed_range' contains non-finite"),
        (dict(probes=[("a", "rotor", 0), ("a", "rotor", 1)]), "name 'a' twice"),
        (dict(name=None), "field 'name' must be a non-empty string"),
        (dict(probes=[("p", "rotor", 7)]), "node=7 is outside"),
    ],
)
def test_model_validates_like_the_file_format(change, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(jeffcott.build(), **change)


# ----------------------------------------------------------------------------- 9. API gaps
def test_system_accepts_one_shaft_and_names_what_it_expects():
    shaft = jr.Shaft("rotor", lengths=[0.25] * 4, outer_diameters=[0.05] * 4)
    assert jr.System(shafts=shaft).n_dof == jr.System(shafts=[shaft]).n_dof
    with pytest.raises(ValueError, match="field 'shafts' must be a list of jaxrotor.Shaft"):
        jr.System(shafts=3)


def test_material_arrays_must_match_the_elements():
    mat = jr.Material(rho=[7800.0, 7800.0], E=2e11, G=8e10)
    with pytest.raises(ValueError, match="field 'material' has rho of shape \\(2,\\)"):
        jr.Shaft("s", lengths=[0.1] * 3, outer_diameters=[0.05] * 3, material=mat)


def test_traced_speed_ratio_is_a_value_error():
    driver = jr.Shaft("a", lengths=[0.1], outer_diameters=[0.05])

    def build(r):
        other = jr.Shaft("b", lengths=[0.1], outer_diameters=[0.05], speed_ratio=r)
        return jr.System(shafts=[driver, other]).n_dof

    with pytest.raises(ValueError, match="Shaft 'b': field 'speed_ratio' is traced"):
        jax.jit(build)(2.0)


# ----------------------------------------------------------------------------- 10. non-finite
def test_input_magnitudes_that_overflow_are_rejected():
    with pytest.raises(ValueError, match="field 'magnitude' has a value of magnitude 1e\\+154"):
        jr.Unbalance("rotor", 0, units.gmm_to_kgm(1e160))
    with pytest.raises(ValueError, match="field 'Ip'"):
        jr.Disk("rotor", 0, mass=1.0, Ip=1e300, It=0.1)
    text = TEXT.replace("magnitude_g_mm = 2018.5", "magnitude_g_mm = 1e160", 1)
    line = 1 + text.split("\n").index("magnitude_g_mm = 1e160")
    with pytest.raises(ModelFileError) as info:
        io.loads(text, path="m.toml")
    assert (info.value.line, info.value.key) == (line, "magnitude_g_mm")


def test_non_finite_results_are_reported_not_written(tmp_path, results):
    out = tmp_path / "r"
    report.write_report(results, out)
    before = _snapshot(out)
    rated = {k: dict(v, exact_max_radius=float("inf")) for k, v in results.rated.items()}
    with pytest.raises(report.NonFiniteResultError, match="exact_max_radius_um = inf"):
        report.write_report(dataclasses.replace(results, rated=rated), out)
    crit = [c._replace(torsional_share=float("nan")) for c in results.criticals]
    if crit:
        with pytest.raises(report.NonFiniteResultError, match="torsional_share = nan"):
            report.write_report(dataclasses.replace(results, criticals=crit), out)
    pp = {k: np.full_like(v, np.inf) for k, v in results.pp.items()}
    with pytest.raises(report.NonFiniteResultError):
        report.write_report(dataclasses.replace(results, pp=pp), out)
    assert _snapshot(out) == before and _others(out) == []
