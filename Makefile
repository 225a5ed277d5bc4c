PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-isa bench lint docs clean

# Test processes: the suite is compile-bound and XLA compiles on one core, so two pytest workers
# (one per core of the 2-core CI machine) halve the wall time. Whole files go to one worker
# (--dist loadgroup with a group per file, set in tests/conftest.py; the notebooks are split one
# per group), so module-scoped fixtures and compiled functions stay shared within a file; files
# start in the order tests/conftest.py gives them (heaviest first: --no-loadscope-reorder).
TEST_JOBS ?= 2
PYTEST := $(PY) -m pytest -q -n $(TEST_JOBS) --dist loadgroup --no-loadscope-reorder
# The numerically sensitive modules, rerun by `make test-isa` with XLA's default CPU code
# generator (the library's; `make test` uses the classic one, see jaxrotor/_xla.py) and with code
# generation limited to AVX2 and to SSE4.2: other vector widths change the rounding, as another
# CPU would.
ISA_MODULES := tests/test_harmonic.py tests/test_objectives.py tests/test_sweeps.py \
	tests/test_blocktri.py tests/test_modal.py tests/test_orbits.py tests/test_assembly.py \
	tests/test_elements.py tests/test_time_domain.py tests/test_turbo_chiller.py \
	tests/test_tolerance.py tests/test_sensitivity.py tests/test_fit.py tests/test_ross.py \
	tests/test_cli.py tests/test_standards.py tests/test_solve.py tests/test_element_protocol.py \
	tests/test_frequency_elements.py tests/test_bearings.py tests/test_bearings_ross.py \
	tests/test_bearings_tilting.py \
	tests/test_element_dofs.py tests/test_fluid_film_element.py tests/test_statics.py \
	tests/test_api617.py tests/test_transient.py tests/test_gear_excitation.py \
	tests/test_mesh_variation.py tests/test_bearing_tables.py tests/test_ross_gears.py \
	tests/test_uncertainty.py tests/test_fit_bearing_geometry.py tests/test_statics_tilting.py \
	tests/test_tilting_harmonics.py tests/test_ross_coupling.py \
	tests/test_turbo_chiller_fluid_film.py tests/test_background.py

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test,bench]"
	touch $(STAMP)

# The documentation site, built into site/ in strict mode (a broken link, cross-reference or
# docstring section fails). The tutorials' notebooks run during the build in the suite's fast
# mode (JAXROTOR_FAST=1; JAXROTOR_FAST=0 for the full grids); the figures are drawn from the
# current code by docs/_tools/figures.py.
DOCS_STAMP := $(VENV)/.installed-docs
JAXROTOR_FAST ?= 1

$(DOCS_STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[docs]"
	touch $(DOCS_STAMP)

# MathJax 2 for the pages' equations, served with the site (no CDN): from the npm registry.
MATHJAX_VERSION := 2.7.9
MATHJAX := .cache/docs-js/node_modules/mathjax/MathJax.js

$(MATHJAX):
	npm install --no-save --no-audit --no-fund --prefix .cache/docs-js mathjax@$(MATHJAX_VERSION)

docs: $(DOCS_STAMP) $(MATHJAX)
	JAXROTOR_FAST=$(JAXROTOR_FAST) NO_MKDOCS_2_WARNING=1 \
		$(PY) -m mkdocs build --strict --site-dir site

demo: $(STAMP)
	$(VENV)/bin/jaxrotor demo --out out

test: $(STAMP)
	$(PYTEST) tests

test-isa: $(STAMP)
	JAXROTOR_XLA_FAST_COMPILE=0 $(PYTEST) $(ISA_MODULES)
	XLA_FLAGS=--xla_cpu_max_isa=AVX2 $(PYTEST) $(ISA_MODULES)
	XLA_FLAGS=--xla_cpu_max_isa=SSE4_2 $(PYTEST) $(ISA_MODULES)

bench: $(STAMP)
	$(PY) benchmarks/run_all.py

lint: $(STAMP)
	$(VENV)/bin/ruff check jaxrotor tests benchmarks
	$(VENV)/bin/ruff format --check jaxrotor tests benchmarks

clean:
	rm -rf $(VENV) out site
