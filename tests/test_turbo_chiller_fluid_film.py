"""The shipped turbo-chiller with fitted fluid-film bearings (jaxrotor.examples.
turbo_chiller_fluid_film): the model file loads, its bearings give the fit record's coefficients
at the rated speed, and the file, the record and the fit's inputs (Table 2, the statics' journal
loads) agree. The fit itself runs offline (``python -m jaxrotor.examples.
turbo_chiller_fluid_film``); its residuals are findings, reported in notebook 05."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import EPS, within

from jaxrotor import io
from jaxrotor.bearings import journal
from jaxrotor.elements.fluid_film_bearing import FLUID_FILM_BEARING, film_state_jit
from jaxrotor.examples import turbo_chiller as tc
from jaxrotor.examples import turbo_chiller_fluid_film as ff


@pytest.fixture(scope="module")
def shipped():
    return io.load(ff.TOML_PATH), ff.load_fit_record()


def test_the_model_file_holds_the_fitted_plain_journals(shipped):
    model, record = shipped
    films = model.system.items(FLUID_FILM_BEARING)
    assert [(b.shaft, b.node) for b in films] == list(tc.BEARING_NODES.values())
    assert not model.system.bearings  # every Table 2 bearing is replaced
    assert model.name == ff.NAME and model.rated_speed == tc.build().rated_speed
    for b, (name, rec) in zip(films, record["bearings"].items(), strict=True):
        assert b.type == "plain" and (b.n_theta, b.n_z) == (ff.N_THETA, ff.N_Z)
        # the file states mm and um; reading converts them once: equal to a rounding of the
        # conversion (one ulp of each value)
        for key, value in rec["geometry"].items():
            within(abs(float(getattr(b, key)) / value - 1.0), 2 * EPS, f"{name} {key}")
        np.testing.assert_array_equal(np.asarray(b.load), rec["load_N"])  # SI in the file: exact


def test_bearings_reproduce_the_fitted_coefficients_at_rated_speed(shipped):
    """The record's K, C came from the fit's compiled program (the equilibrium inside a jacfwd);
    here the element's own film_state evaluates the file's geometry. Error model: both stop
    Newton after a step of at most NEWTON_STEP_TOL clearances, so their equilibria differ by at
    most that much (Newton converges quadratically: the step bounds the error); the
    coefficients change by (d ln K / d(e/c)) x that, with d ln K / d(e/c) below
    1 / (1 - e)^2 < 4 at these eccentricities (<= 0.52), plus the rounding of the two film
    solves (~1e-12, cond of the film operator x eps)."""
    model, record = shipped
    films = model.system.items(FLUID_FILM_BEARING)
    for b, (name, rec) in zip(films, record["bearings"].items(), strict=True):
        st = film_state_jit(b.geometry, rec["speed_rad_s"], b.load, rec["spin"])
        assert bool(st.converged)
        bound = 4.0 * journal.NEWTON_STEP_TOL + 1e-12
        for label, got, want in (("K", st.K, rec["K"]), ("C", st.C, rec["C"])):
            got, want = np.asarray(got), np.asarray(want)
            within(np.linalg.norm(got - want) / np.linalg.norm(want), bound, f"{name} {label}")
        within(abs(float(st.eccentricity) - rec["eccentricity"]), bound, f"{name} eccentricity")


def test_the_record_matches_its_inputs_and_the_file(shipped):
    """Table 2 (in each shaft's frame), the journal loads of today's statics and the model file
    the fit script would write from the record: a change to any of them (the turbo-chiller,
    the statics, the file writer) without a refit fails here. The loads: the statics solve
    S p = g by a dense solve of the shafts' stiffness (cond ~1e9 x eps ~1e-7 relative at
    worst, a determinate shaft's lever rule in exact arithmetic)."""
    model, record = shipped
    assert record["mesh"] == [ff.N_THETA, ff.N_Z] and record["max_change"] == ff.MAX_CHANGE
    loads = ff.journal_loads(tc.build())
    for name, rec in record["bearings"].items():
        K, C = ff.table2_target(name, rec["spin"])
        np.testing.assert_array_equal(K, rec["target_K"])  # the same products of +-1: exact
        np.testing.assert_array_equal(C, rec["target_C"])
        rel = np.concatenate(
            [((np.asarray(rec[m]) - t) / t).ravel() for m, t in (("K", K), ("C", C))]
        )
        within(np.abs(rel - rec["relative_residual"]).max(), 4 * EPS, f"{name} residual")
        within(
            np.abs(loads[name] - rec["load_N"]).max() / np.linalg.norm(loads[name]),
            1e-7,
            f"{name} journal load",
        )
    geometries = {
        n: dataclasses.replace(ff.start_geometry(n), **r["geometry"])
        for n, r in record["bearings"].items()
    }
    rebuilt = ff.fluid_film_model(
        geometries, {n: np.asarray(r["load_N"]) for n, r in record["bearings"].items()}
    )
    assert io.dumps(rebuilt) == ff.TOML_PATH.read_text(encoding="utf-8")
