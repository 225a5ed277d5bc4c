"""Atomic writes: a file or a whole folder appears complete, or not at all.

* ``write_text(path, text)``: the text goes to a temporary file beside ``path`` (same folder, so
  same file system), is flushed to disk, and ``os.replace`` puts it in place in one step. A crash
  or a kill at any moment leaves either the old file or the new one, never a mixture; at worst a
  stray ``.<name>.*.tmp`` file beside it.
* ``folder(target)``: a context manager that yields a new temporary folder beside ``target``;
  when the block finishes without an exception, the folder replaces ``target``; on an exception
  (``KeyboardInterrupt`` included) it is deleted and ``target`` is left as it was.

Replacing a folder takes two renames (POSIX has no atomic exchange of two non-empty folders):
``target`` -> ``.<name>.old-XXXX``, then the new folder -> ``target``, then the old copy is
deleted. An exception between the two renames (Ctrl-C; SIGTERM under the CLI, which turns it
into one) puts the old folder back. If the process is killed outright (SIGKILL, power loss)
between the two renames (microseconds), ``target`` is missing but both reports are whole: the
old one in ``.<name>.old-XXXX`` and the new one in ``.<name>.tmp-XXXX``; rename either back.
If it is killed while the old copy is being deleted, the new report is already in place and a
partly deleted ``.old-`` folder is left beside it.
Killed before the renames, ``target`` is untouched and a ``.tmp-`` folder is left.
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import tempfile
from collections.abc import Iterator

#: Longest file or folder name most file systems accept (bytes).
NAME_MAX = 255


def _prefix(name: str) -> str:
    return "." + name[:40]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see the module docstring)."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=_prefix(path.name) + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding=encoding, newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def folder(target: str | os.PathLike) -> Iterator[pathlib.Path]:
    """Yield a temporary folder that replaces ``target`` when the block succeeds."""
    target = pathlib.Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(dir=target.parent, prefix=_prefix(target.name) + ".tmp-"))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700
        replace_folder(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def replace_folder(new: pathlib.Path, target: pathlib.Path) -> None:
    """Put the complete folder ``new`` at ``target``, replacing (then deleting) any old one."""
    if not target.exists():
        os.replace(new, target)
        return
    old = pathlib.Path(tempfile.mkdtemp(dir=target.parent, prefix=_prefix(target.name) + ".old-"))
    os.replace(target, old)  # an empty folder is replaced by the old report
    try:
        os.replace(new, target)
    except BaseException:
        os.replace(old, target)  # put the old report back
        raise
    shutil.rmtree(old, ignore_errors=True)


def _shorten(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_writable_folder(target: str | os.PathLike) -> pathlib.Path:
    """Check, before any long computation, that a folder can be created (or replaced) at
    ``target``: raise ``ValueError`` naming the problem (a file in the way, no permission, a
    name too long, ...). Creates the missing parents of ``target`` (as the write would) and
    probes with a temporary folder beside it, which is removed again."""
    target = pathlib.Path(target)
    if target.name in ("", ".", ".."):
        target = target.resolve()
    if not target.name:
        raise ValueError(f"output folder {str(target)!r}: cannot replace the root folder.")
    for part in target.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise ValueError(
                f"output folder {_shorten(str(target))!r}: the name {_shorten(part)!r} is "
                f"{len(os.fsencode(part))} bytes long; file systems allow {NAME_MAX}. Choose "
                f"a shorter name."
            )
    try:
        for parent in (target, *target.parents):
            if parent.exists() or parent.is_symlink():
                if not parent.is_dir():
                    where = "" if parent == target else " (on the way to it)"
                    raise ValueError(
                        f"output folder {str(target)!r}: {str(parent)!r}{where} is a file, not "
                        f"a folder. Choose another output folder."
                    )
                break
        target.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(dir=target.parent, prefix=_prefix(target.name) + ".tmp-")
        os.rmdir(probe)
    except OSError as exc:
        raise ValueError(
            f"output folder {_shorten(str(target))!r} cannot be written: "
            f"{exc.strerror or exc} ({_shorten(str(exc.filename or target.parent))})."
        ) from None
    return target
