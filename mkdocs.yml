# The documentation site: `make docs` builds it into site/ (strict: a broken link, reference or
# docstring section fails the build). Tooling lives in docs/_tools/ (not published).
site_name: jaxrotor
site_description: Differentiable rotordynamics in JAX for geared and multi-shaft rotor trains.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _tools/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    not_found: warn

theme:
  name: material
  font: false            # no web fonts: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      accent: indigo

nav:
  - Home: index.md
  - Architecture: architecture.md
  - Theory:
      - theory/index.md
      - The finite-element model: theory/fe-model.md
      - Multi-frequency response: theory/multi-frequency.md
      - Exact orbit radius vs Eq. (26): theory/orbit-radius.md
      - Block-tridiagonal ordering: theory/block-tridiagonal.md
      - Differentiation rules: theory/differentiation.md
  - Tutorials:
      - tutorials/index.md
      - The turbo-chiller: tutorials/01_turbo_chiller.ipynb
      - Sensitivities: tutorials/02_sensitivity.ipynb
      - Fitting to measurements: tutorials/03_fit_mesh_and_bearings.ipynb
      - Unbalance tolerance: tutorials/04_unbalance_tolerance.ipynb
      - Bearings from geometry: tutorials/05_bearings_from_geometry.ipynb
      - API 617 lateral analysis: tutorials/06_api617.ipynb
      - Transients: tutorials/07_transients.ipynb
      - Uncertainty: tutorials/08_uncertainty.ipynb
      - Gear excitations: tutorials/09_gear_excitations.ipynb
      - From ROSS to jaxrotor: ross.md
      - The model file: model-format.md
  - API reference:
      - reference/index.md
      - Base (units, DOFs, errors): reference/base.md
      - Elements: reference/elements.md
      - Model: reference/model.md
      - Assembly: reference/assembly.md
      - Solve: reference/solve.md
      - Analyses: reference/analysis.md
      - Transients: reference/transient.md
      - Design: reference/design.md
      - Model files and ROSS (io): reference/io.md
      - Edges (report, plot, CLI): reference/edges.md

hooks:
  - docs/_tools/hooks.py

plugins:
  - search
  - autorefs
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      # JAXROTOR_DOCS_EXECUTE=false renders the notebooks without running them (a quick look
      # at the prose); `make docs` runs them.
      execute: !ENV [JAXROTOR_DOCS_EXECUTE, true]
      allow_errors: false
      include_source: true
      ignore_h1_titles: true   # the nav's short titles
      include_requirejs: false
      cache: false
      custom_mathjax_url: "../../assets/mathjax/MathJax.js?config=TeX-AMS_CHTML-full"
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
              returns_multiple_items: false   # a Returns: block is one description
            docstring_section_style: list
            extensions:
              - docs/_tools/rst_docstrings.py:RstToMarkdown
            show_source: false
            show_if_no_docstring: true   # every public member, documented or not
            show_root_heading: true
            show_root_full_path: true
            show_root_members_full_path: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            heading_level: 3

markdown_extensions:
  - admonition
  - attr_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences

extra_css:
  - assets/extra.css

extra_javascript:
  - assets/mathjax-config.js
  - assets/mathjax/MathJax.js?config=TeX-AMS_CHTML-full
