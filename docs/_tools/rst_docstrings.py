"""Griffe extension: the reStructuredText idioms of jaxrotor's docstrings, as Markdown.

The docstrings are Google style with a few reST habits that Markdown does not know:

* ``text::`` followed by an indented block (a literal block): the block becomes a fenced code
  block and ``::`` becomes ``:`` (a lone ``::`` line is dropped);
* ``a, b: text`` in an ``Args:`` or ``Attributes:`` section (several names sharing one
  description): one item per name, each with the text;
* doctest examples (``>>>`` lines, in an ``Example:`` section or anywhere): fenced ``pycon``
  blocks, so that their output (``[3840, 2925]``) is not read as Markdown;
* a dotted name in double backticks, ``jaxrotor.solve.status``: a link to its reference entry
  where it has one (else left as code);
* roles, ``:func:`name```, ``:mod:`.sub```, ``:class:`~pkg.Name```: a cross-reference to the
  API reference where the target is documented there (an autorefs link), else inline code
  (a role to a private helper is not an error: the name is still shown as code).

Targets resolve as Sphinx's Python domain resolves them: absolute (``jaxrotor.x.y``), relative
to the docstring's module (``.sub``, ``sub.name``) or to its parents; ``~`` shows the last
component only. "Documented" means a ``::: identifier`` line in ``docs/reference/*.md`` (the
same list the docs test checks), matched by the object's canonical path, so a role naming
``jaxrotor.design.fit.driver.fit`` links to the entry rendered as ``jaxrotor.design.fit.fit``.
"""

from __future__ import annotations

import pathlib
import re

import griffe

DOTTED = re.compile(r"``(jaxrotor(?:\.\w+)+)``")
ROLE = re.compile(r":(?:py:)?(func|mod|class|meth|attr|data|obj|exc|const):`([^`]+)`")
DIRECTIVE_ANY = re.compile(r"^\s*:::\s+([\w.]+)[ \t]*$", re.M)
REFERENCE = pathlib.Path(__file__).resolve().parent.parent / "reference"


def documented_identifiers() -> list[tuple[str, list[str] | bool | None]]:
    """``(identifier, members)`` of every ``::: identifier`` line of the reference pages, with
    its ``members:`` option: a list of names, False (``members: false``) or None (the default:
    every public member)."""
    found = []
    for page in sorted(REFERENCE.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        for m in DIRECTIVE_ANY.finditer(text):
            options = re.match(r"(?:\n    .*)*", text[m.end() :]).group(0)
            listed = re.search(r"^\s+members:\s*\n((?:\s+- \w+\n?)+)", options, re.M)
            if re.search(r"^\s+members:\s*false", options, re.M):
                members = False
            elif listed:
                members = re.findall(r"- (\w+)", listed.group(1))
            else:
                members = None
            found.append((m.group(1), members))
    return found


SECTION = re.compile(r"^(\s*)(Args|Arguments|Parameters|Attributes|Other Parameters):\s*$")
MULTI = re.compile(r"^(\s*)(\w+(?:,\s*\w+)+)\s*(\([^)]*\))?:\s(.*)$")


def shared_items(text: str) -> str:
    """``a, b: text`` items of Args/Attributes sections as one item per name (same text)."""
    lines = text.split("\n")
    out: list[str] = []
    section: int | None = None  # indentation of the section's title
    item: int | None = None  # indentation of its items
    i = 0
    while i < len(lines):
        line = lines[i]
        indent = len(line) - len(line.lstrip())
        m = SECTION.match(line)
        if m:
            section, item = len(m.group(1)), None
        elif section is not None and line.strip() and indent <= section:
            section = item = None
        elif section is not None and line.strip():
            item = indent if item is None else item
            multi = MULTI.match(line) if indent == item else None
            if multi:
                j = i + 1
                while (
                    j < len(lines)
                    and lines[j].strip()
                    and (len(lines[j]) - len(lines[j].lstrip()) > item)
                ):
                    j += 1
                pad, names, kind, desc = multi.groups()
                for name in re.split(r",\s*", names):
                    out.append(f"{pad}{name}{' ' + kind if kind else ''}: {desc}")
                    out.extend(lines[i + 1 : j])
                i = j
                continue
        out.append(line)
        i += 1
    return "\n".join(out)


def doctest_blocks(text: str) -> str:
    """Runs of ``>>>`` lines (with their ``...`` continuations and outputs) as fenced blocks."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    in_fence = False
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith("```"):
            in_fence = not in_fence
        if not in_fence and line.lstrip().startswith(">>>"):
            indent = len(line) - len(line.lstrip())
            end = i
            while end < len(lines) and lines[end].strip():
                end += 1
            pad = " " * indent
            out.append(pad + "```pycon")
            out.extend(pad + ln[indent:] for ln in lines[i:end])
            out.append(pad + "```")
            i = end
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


def literal_blocks(text: str) -> str:
    """reST literal blocks (``::`` + blank line + indented block) as fenced code blocks."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.rstrip()
        if stripped.endswith("::") and i + 1 < len(lines) and not lines[i + 1].strip():
            indent = len(line) - len(line.lstrip())
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            block_indent = len(lines[j]) - len(lines[j].lstrip()) if j < len(lines) else 0
            if j < len(lines) and block_indent > indent:
                head = stripped[:-2].rstrip()
                if head.strip():
                    # "text::" -> "text:", "text ::" -> "text"
                    out.append(head + (":" if not stripped[:-2].endswith(" ") else ""))
                    out.append("")
                end = j
                while end < len(lines) and (
                    not lines[end].strip()
                    or len(lines[end]) - len(lines[end].lstrip()) >= block_indent
                ):
                    end += 1
                while end > j and not lines[end - 1].strip():
                    end -= 1
                pad = " " * indent
                out.append(pad + "```text")
                out.extend(pad + ln[block_indent:] if ln.strip() else "" for ln in lines[j:end])
                out.append(pad + "```")
                i = end
                continue
        out.append(line)
        i += 1
    return "\n".join(out)


class RstToMarkdown(griffe.Extension):
    """Rewrite every docstring of the loaded package (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__()
        self._canonical_to_id: dict[str, str] = {}

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        if pkg.name != "jaxrotor":
            return
        for ident, members in documented_identifiers():
            obj = self._lookup(pkg, ident)
            if obj is None:
                continue
            self._canonical_to_id.setdefault(self._canonical(obj), ident)
            self._canonical_to_id.setdefault(ident, ident)
            target = obj.final_target if obj.is_alias else obj
            if target.is_module and members is not False:
                names = (
                    members
                    if members is not None
                    else [
                        n
                        for n, m in target.members.items()
                        if not n.startswith("_") and not m.is_alias
                    ]
                )
                for name in names:
                    if name in target.members:
                        member = target.members[name]
                        self._canonical_to_id.setdefault(self._canonical(member), f"{ident}.{name}")
        for obj in self._walk(pkg, set()):
            doc = obj.docstring
            if doc is None:
                continue
            text = doctest_blocks(literal_blocks(shared_items(doc.value)))
            text = ROLE.sub(lambda m, o=obj: self._role(o, m.group(1), m.group(2)), text)
            doc.value = self._link_dotted(obj, text)

    # -- helpers -------------------------------------------------------------------------------
    @staticmethod
    def _canonical(obj) -> str:
        try:
            return obj.final_target.path if obj.is_alias else obj.path
        except Exception:  # an alias to something outside the package
            return obj.path

    @staticmethod
    def _lookup(pkg, path: str):
        if path == pkg.path:
            return pkg
        if not path.startswith(pkg.path + "."):
            return None
        try:
            return pkg[path[len(pkg.path) + 1 :]]
        except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
            return None

    def _walk(self, obj, seen):
        if obj.is_alias or obj.path in seen:
            return
        seen.add(obj.path)
        yield obj
        for member in obj.members.values():
            if not member.is_alias:
                yield from self._walk(member, seen)

    def _link_dotted(self, obj, text: str) -> str:
        """``jaxrotor.x.y`` in prose (not in code blocks) links to its reference entry."""
        parts = re.split(r"(^[ \t]*```.*?^[ \t]*```)", text, flags=re.M | re.S)
        for i in range(0, len(parts), 2):
            parts[i] = DOTTED.sub(
                lambda m: (
                    f"[`{m.group(1)}`][{ident}]"
                    if (ident := self._resolve(obj, m.group(1))) is not None
                    else m.group(0)
                ),
                parts[i],
            )
        return "".join(parts)

    def _role(self, obj, kind: str, target: str) -> str:
        target = target.strip()
        short = target.startswith("~")
        target = target.lstrip("~")
        shown = target.lstrip(".").split(".")[-1] if short else target.lstrip(".")
        if kind in ("func", "meth"):
            shown += "()" if not shown.endswith(")") else ""
        ident = self._resolve(obj, target)
        if ident is None:
            return f"`{shown}`"
        return f"[`{shown}`][{ident}]"

    def _resolve(self, obj, target: str) -> str | None:
        module = obj if obj.is_module else obj.module
        pkg = module.package
        candidates = []
        if target.startswith("jaxrotor."):
            candidates.append(target)
        else:
            dots = len(target) - len(target.lstrip("."))
            rest = target.lstrip(".")
            if dots:
                # "." = the docstring's package (a package's own docstring) or module's parent
                base = module if module.is_package else module.parent
                for _ in range(dots - 1):
                    base = base.parent if base.parent is not None else base
                candidates.append(f"{base.path}.{rest}")
            else:
                scope = obj if not obj.is_module else module
                while scope is not None:
                    candidates.append(f"{scope.path}.{rest}")
                    scope = scope.parent
        for cand in candidates:
            found = self._lookup(pkg, cand)
            if found is None:
                continue
            key = self._canonical(found)
            if key in self._canonical_to_id:
                return self._canonical_to_id[key]
            if cand in self._canonical_to_id:
                return self._canonical_to_id[cand]
            # a member of a rendered class is rendered with it
            target = found.final_target if found.is_alias else found
            owner = target.parent
            if owner is not None and owner.is_class and owner.path in self._canonical_to_id:
                return f"{self._canonical_to_id[owner.path]}.{target.name}"
            return None
        return None
