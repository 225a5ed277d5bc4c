"""The documentation site's sources, checked without building it (``make docs`` builds it).

* Every public name is in the API reference: for ``jaxrotor`` and every public subpackage, the
  names of its ``__all__`` or, without one, its explicit re-exports (``from .m import x as x``),
  each resolved to where it is defined, must be rendered by a ``::: identifier`` line of
  ``docs/reference/*.md`` (under any path that resolves to the same definition).
* Every ``::: identifier`` and every cross-reference ``[text][identifier]`` of the pages names
  something that exists (and, for a cross-reference, is rendered somewhere).
* Every relative link of the pages and the nav of ``mkdocs.yml`` points at a page, a notebook or
  a figure that exists (or is drawn by ``docs/_tools/figures.py``), with its ``#anchor`` among
  the target page's headings; pages that another branch adds (``hooks.PENDING``) may be absent.
* Every notebook of ``notebooks/`` is a tutorial page (a link in ``docs/tutorials/``).

Everything is read with ``ast`` and regular expressions: nothing is imported or built (well under
a second).
"""

from __future__ import annotations

import ast
import functools
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = ROOT / "jaxrotor"
DOCS = ROOT / "docs"
REFERENCE = DOCS / "reference"
DIRECTIVE = re.compile(r"^\s*:::\s+([\w.]+)\s*$", re.M)
LINK = re.compile(r"(?<![!\]])\[[^\]\n]*\]\(([^)\s]+)\)|!\[[^\]\n]*\]\(([^)\s]+)\)")
XREF = re.compile(r"\]\[(jaxrotor(?:\.\w+)*)\]")
FENCE = re.compile(r"^(```|~~~).*?^\1", re.M | re.S)
CODE = re.compile(r"`[^`\n]*`")


def module_file(mod: str) -> pathlib.Path | None:
    base = ROOT.joinpath(*mod.split("."))
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    return None


@functools.cache
def module_body(mod: str) -> tuple[ast.stmt, ...]:
    return tuple(ast.parse(module_file(mod).read_text(encoding="utf-8")).body)


def _absolute(mod: str, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module
    is_pkg = module_file(mod).name == "__init__.py"
    parts = mod.split(".")
    base = parts if is_pkg else parts[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _bound_names(node: ast.stmt) -> list[str]:
    if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
        return [node.name]
    if isinstance(node, ast.Assign):
        return [t.id for t in node.targets if isinstance(t, ast.Name)]
    if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
        return [node.target.id]
    return []


@functools.cache
def canonical(mod: str, name: str) -> str | None:
    """Where ``mod.name`` is defined (``module.name``, or a module path); None if nowhere."""
    if module_file(f"{mod}.{name}") is not None and not any(
        name in _bound_names(n) for n in module_body(mod)
    ):
        imported = [
            n
            for n in module_body(mod)
            if isinstance(n, ast.ImportFrom) and any((a.asname or a.name) == name for a in n.names)
        ]
        if not imported:
            return f"{mod}.{name}"
    for node in module_body(mod):
        if name in _bound_names(node):
            return f"{mod}.{name}"
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if (alias.asname or alias.name) == name:
                    source = _absolute(mod, node)
                    if module_file(f"{source}.{alias.name}") is not None:
                        return f"{source}.{alias.name}"  # a submodule
                    if module_file(source) is None:
                        return f"{source}.{alias.name}"  # outside the package
                    return canonical(source, alias.name)
    return None


def resolve(ident: str) -> str | None:
    """Canonical path of a dotted identifier (a module, ``module.name`` or ``module.Class.x``).

    As at run time, a name that a package binds (``from .headline import headline as
    headline``) wins over the submodule of the same name."""
    parts = ident.split(".")
    parent = ".".join(parts[:-1])
    if len(parts) > 1 and module_file(parent) is not None:
        bound = canonical(parent, parts[-1])
        if bound is not None:
            return bound
    for cut in range(len(parts), 0, -1):
        mod = ".".join(parts[:cut])
        if module_file(mod) is None:
            continue
        rest = parts[cut:]
        if not rest:
            return mod
        head = canonical(mod, rest[0])
        if head is None:
            return None
        if len(rest) == 1:
            return head
        owner, _, cls = head.rpartition(".")
        if module_file(head) is not None:
            return resolve(".".join([head, *rest[1:]]))
        return _member(owner, cls, rest[1:])
    return None


def _member(mod: str, cls: str, rest: list[str]) -> str | None:
    node = next(
        (n for n in module_body(mod) if isinstance(n, ast.ClassDef) and n.name == cls), None
    )
    if node is None:
        return None
    names = {x for n in node.body for x in _bound_names(n)}
    names |= {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
    if rest[0] not in names:
        return None
    return ".".join([mod, cls, *rest])


def public_packages() -> list[str]:
    out = []
    for init in sorted(PKG.rglob("__init__.py")):
        rel = init.parent.relative_to(ROOT).parts
        if not any(p.startswith("_") for p in rel):
            out.append(".".join(rel))
    return out


def public_names(mod: str) -> list[str]:
    """``__all__`` if the package defines it, else its explicit re-exports (``x as x``)."""
    body = module_body(mod)
    for node in body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            return [ast.literal_eval(e) for e in node.value.elts]
    names = []
    for node in body:
        if isinstance(node, ast.ImportFrom | ast.Import):
            names += [a.asname for a in node.names if a.asname == a.name.rpartition(".")[2]]
    return names


def directives() -> dict[str, str]:
    """``identifier -> page`` of every ``::: identifier`` line of the reference."""
    out = {}
    for page in sorted(REFERENCE.glob("*.md")):
        for ident in DIRECTIVE.findall(page.read_text(encoding="utf-8")):
            out[ident] = page.name
    return out


def rendered() -> set[str]:
    """Canonical paths of everything the reference renders: each ``::: identifier``, and for a
    module its members (the ``members:`` list of its options, none for ``members: false``,
    else every public top-level definition, as mkdocstrings does)."""
    out = set()
    for page in sorted(REFERENCE.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        for m in DIRECTIVE.finditer(text):
            ident = m.group(1)
            target = resolve(ident)
            out.add(target)
            if target is None or module_file(target) is None:
                continue
            options = re.match(r"(?:\n    .*)*", text[m.end() :]).group(0)
            listed = re.search(r"^\s+members:\s*\n((?:\s+- \w+\n?)+)", options, re.M)
            if re.search(r"^\s+members:\s*false", options, re.M):
                names = []
            elif listed:
                names = re.findall(r"- (\w+)", listed.group(1))
            else:
                names = [
                    x for n in module_body(target) for x in _bound_names(n) if not x.startswith("_")
                ]
            out |= {canonical(target, x) for x in names}
    return out


def pages() -> list[pathlib.Path]:
    return sorted(p for p in DOCS.rglob("*.md") if "_tools" not in p.parts)


def prose(text: str) -> str:
    """Markdown without code blocks and code spans (links there are not links)."""
    return CODE.sub("", FENCE.sub("", text))


def pending() -> set[str]:
    tree = ast.parse((DOCS / "_tools" / "hooks.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "PENDING" for t in node.targets
        ):
            return set(ast.literal_eval(node.value))
    return set()


def generated() -> set[str]:
    """Files drawn at build time (``figures.py`` names them as string literals)."""
    src = (DOCS / "_tools" / "figures.py").read_text(encoding="utf-8")
    return set(re.findall(r'"(theory/figures/[\w.-]+\.png)"', src))


def slug(heading: str) -> str:
    """The anchor MkDocs' ``toc`` gives a heading (lower case, words joined by '-')."""
    text = re.sub(r"<[^>]+>|[`*]", "", heading).strip().lower()
    text = re.sub(r"[^\w\s-]", "", text)
    return re.sub(r"[-\s]+", "-", text).strip("-")


def anchors(page: pathlib.Path) -> set[str]:
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    return {slug(h) for h in re.findall(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, re.M)}


# ------------------------------------------------------------------------------------ tests
def test_every_public_name_is_in_the_reference():
    shown = rendered()
    missing = []
    for mod in public_packages():
        for name in public_names(mod):
            target = canonical(mod, name)
            assert target is not None, f"{mod}.{name} is exported but defined nowhere"
            if target not in shown:
                missing.append(f"{mod}.{name} (defined as {target})")
    assert not missing, (
        "public names missing from the API reference; add a `::: <identifier>` line to the "
        "page of their layer in docs/reference/: " + ", ".join(missing)
    )


def test_reference_identifiers_exist():
    stale = [f"{ident} ({page})" for ident, page in directives().items() if resolve(ident) is None]
    assert not stale, f"`::: identifier` lines naming nothing: {stale}"


def test_cross_references_resolve():
    shown = rendered()
    bad = []
    for page in pages():
        for ident in XREF.findall(prose(page.read_text(encoding="utf-8"))):
            target = resolve(ident)
            # a rendered class renders its members too
            owners = {target.rsplit(".", k)[0] for k in range(2)} if target else set()
            if target is None or not owners & shown:
                bad.append(f"{page.relative_to(DOCS)}: [{ident}]")
    assert not bad, f"cross-references to names the reference does not render: {bad}"


def _check_target(page: pathlib.Path, target: str, bad: list[str], allowed: set[str]) -> None:
    if re.match(r"^[a-z]+:", target) or target.startswith("#"):
        return
    path, _, anchor = target.partition("#")
    dest = (page.parent / path).resolve()
    rel = dest.relative_to(DOCS.resolve()).as_posix() if dest.is_relative_to(DOCS) else path
    if rel in allowed:
        return
    if not dest.exists():
        bad.append(f"{page.relative_to(DOCS)} -> {target}")
    elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
        bad.append(f"{page.relative_to(DOCS)} -> {target} (no such heading)")


def test_links_resolve():
    allowed = generated() | {name for name in pending() if not (DOCS / name).exists()}
    bad: list[str] = []
    for page in pages():
        for groups in LINK.findall(prose(page.read_text(encoding="utf-8"))):
            _check_target(page, next(g for g in groups if g), bad, allowed)
    nav = re.findall(
        r"^\s*-\s+(?:[^:\n]+:\s+)?([\w./-]+\.(?:md|ipynb))\s*$",
        (ROOT / "mkdocs.yml").read_text(encoding="utf-8"),
        re.M,
    )
    assert nav, "mkdocs.yml has no nav entries"
    for entry in nav:
        _check_target(DOCS / "index.md", entry, bad, allowed)
    assert not bad, f"broken links: {bad}"


@pytest.mark.parametrize("notebook", sorted((ROOT / "notebooks").glob("*.ipynb")), ids=str)
def test_every_notebook_is_a_tutorial(notebook):
    page = DOCS / "tutorials" / notebook.name
    assert page.is_symlink() and page.resolve() == notebook.resolve(), (
        f"{notebook.name} is not on the site: `ln -s ../../notebooks/{notebook.name} "
        "docs/tutorials/` and add it to the nav of mkdocs.yml"
    )
