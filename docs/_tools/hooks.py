"""MkDocs hooks of the jaxrotor site (``mkdocs.yml: hooks``).

* ``on_config``: the tutorials run in fast mode (``JAXROTOR_FAST=1``) unless the caller set
  otherwise, with matplotlib's inline backend (their figures become cell outputs); the kernel
  that executes them inherits this environment. Pages written on other branches and not merged
  yet (``PENDING``) are dropped from the nav with a log line instead of failing the strict
  build; once the file exists it is checked like any other.
* ``on_files``: the theory figures, drawn at build time by ``docs/_tools/figures.py`` (so they
  always show the current code's results), and MathJax 2 (from ``.cache/docs-js``, where
  ``make docs`` installs it with npm), so that the site needs no network (no CDN: the pages open
  offline, with no console errors).
* ``on_post_page``: a tutorial page without a figure fails the build.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import pathlib
import re
import sys

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

log = logging.getLogger("mkdocs.hooks.jaxrotor")

HERE = pathlib.Path(__file__).resolve().parent
DOCS = HERE.parent
ROOT = DOCS.parent

# MathJax 2 (the notebooks' nbconvert template configures MathJax 2), installed by `make docs`
# from the npm registry; only the parts that TeX input and CommonHTML output load are copied.
MATHJAX_VERSION = "2.7.9"
MATHJAX = ROOT / ".cache" / "docs-js" / "node_modules" / "mathjax" / "MathJax.js"
MATHJAX_PARTS = (
    "MathJax.js",
    "config/TeX-AMS_CHTML-full.js",
    "extensions",
    "jax/input/TeX",
    "jax/element",
    "jax/output/CommonHTML",
    "fonts/HTML-CSS/TeX/woff",
    "localization/en",
    "LICENSE",
)

# Pages that another branch adds (file name -> where it comes from).
PENDING = {"ross.md": "the ross-io branch (issue 17)"}


def _drop_from_nav(nav, name: str):
    out = []
    for item in nav:
        if isinstance(item, dict):
            key, value = next(iter(item.items()))
            if isinstance(value, list):
                out.append({key: _drop_from_nav(value, name)})
            elif value != name:
                out.append(item)
        elif item != name:
            out.append(item)
    return out


def on_config(config, **kwargs):
    os.environ.setdefault("JAXROTOR_FAST", "1")
    # The kernels draw inline (figures become image outputs of the cells). The test suite runs
    # the notebooks with MPLBACKEND=Agg, where plt.show() draws nothing: not here.
    os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
    # The notebooks and the figure script import jaxrotor from this checkout.
    sys.path.insert(0, str(ROOT))
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    )
    for name, source in PENDING.items():
        if not (DOCS / name).exists():
            log.info("docs/%s is not here yet (from %s): left out of the nav", name, source)
            config["nav"] = _drop_from_nav(config["nav"], name)
    return config


def on_page_markdown(markdown, page, config, files, **kwargs):
    # A link to a pending page that is not here yet becomes its text plus where it comes from.
    for name, source in PENDING.items():
        if (DOCS / name).exists():
            continue
        pattern = r"\[([^\]]+)\]\((?:\.\./)*" + re.escape(name) + r"(?:#[^)]*)?\)"
        markdown = re.sub(pattern, rf"\1 (`{name}`, from {source}: not merged yet)", markdown)
    return markdown


def on_post_page(output, page, config, **kwargs):
    # A tutorial whose cells drew no figure was executed wrongly (a non-inline backend, a cell
    # that stopped drawing): fail rather than publish a tutorial without its figures.
    jupyter = config.plugins.get("mkdocs-jupyter")
    executed = jupyter is not None and bool(jupyter.config["execute"])
    if (
        executed
        and page.file.src_uri.startswith("tutorials/")
        and page.file.src_uri.endswith(".ipynb")
    ):
        if "<img" not in output:
            raise PluginError(
                f"{page.file.src_uri}: the executed notebook shows no figure (was it run with a "
                "non-inline matplotlib backend?)"
            )
    return output


def _figures_module():
    spec = importlib.util.spec_from_file_location("jaxrotor_docs_figures", HERE / "figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def on_files(files, config, **kwargs):
    for src_uri, content in _figures_module().all_figures().items():
        files.append(File.generated(config, src_uri, content=content))
    if not MATHJAX.is_file():
        raise PluginError(
            f"MathJax {MATHJAX_VERSION} is not installed in {MATHJAX.parent}: `make docs` installs "
            f"it (npm install --prefix .cache/docs-js mathjax@{MATHJAX_VERSION})"
        )
    root = MATHJAX.parent
    for part in MATHJAX_PARTS:
        src = root / part
        paths = [src] if src.is_file() else sorted(p for p in src.rglob("*") if p.is_file())
        for path in paths:
            uri = "assets/mathjax/" + path.relative_to(root).as_posix()
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files
