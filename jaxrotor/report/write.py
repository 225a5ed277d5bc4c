"""Writing a report folder atomically: the output folder's checks, ``summary.json``, the response
CSV, the figures and the pages (``write_report``); the folder check (``check_report_folder``) and
the atomic write (``write_report_folder``) that every report (this one, the transient and the
API 617 reports) shares."""

from __future__ import annotations

import json
import pathlib
import re
from collections.abc import Callable, Collection
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _atomic, units
from . import pages
from .gear_results import write_gear_csv
from .results import Results
from .summary import check_finite_arrays, summary_dict

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_REPORT_FILES = {"summary.json", "response.csv", "gear_response.csv", "report.md", "report.html"}
_FIGURE = re.compile(r"[\w.\- ]+\.png")


def safe_folder_name(name: str) -> str:
    """A folder name made from a model name: safe on every file system, never a path.

    Characters other than letters, digits, ``-``, ``_`` and ``.`` become ``_`` (so ``../x``,
    ``/abs`` and NUL bytes cannot leave ``--out``), leading dots are dropped (no hidden or
    ``..`` folder), and the result is at most 100 characters; an empty result is ``model``.
    """
    s = re.sub(r"[^A-Za-z0-9._-]", "_", str(name)).lstrip(".")[:100]
    return s if s.strip("_") else "model"


def check_report_folder(
    out_dir: str | pathlib.Path, files: Collection[str], hint: str = ""
) -> pathlib.Path:
    """Check that a report whose files are ``files`` (and PNG figures) can be written to
    ``out_dir``, before the analysis: raise ``ValueError`` naming the problem (a file in the
    way, no permission, a name too long, or a folder that holds other files than a previous
    report: a report replaces the whole folder). ``hint``: added to the advice of that last
    message (e.g. the CLI flags)."""
    out = _atomic.check_writable_folder(out_dir)
    if out.is_dir():
        entries = sorted(p.name for p in out.iterdir())
        other = [e for e in entries if e not in files and not _FIGURE.fullmatch(e)]
        if entries and (other or "summary.json" not in entries):
            example = other[0] if other else entries[0]
            raise ValueError(
                f"output folder {str(out)!r} holds files that are not a jaxrotor report (e.g. "
                f"{example!r}); writing a report replaces the whole folder. Choose a new or "
                f"empty folder{hint}."
            )
    return out


def check_out_dir(out_dir: str | pathlib.Path) -> pathlib.Path:
    """Check that a report can be written to ``out_dir``, before the analysis: raise
    ``ValueError`` naming the problem (a file in the way, no permission, a name too long, or a
    folder that holds other files than a previous report: a report replaces the whole folder).
    """
    return check_report_folder(out_dir, _REPORT_FILES, " (CLI: --out, or leave out --no-subfolder)")


def write_report_folder(
    out: pathlib.Path,
    summary: dict[str, Any],
    *,
    figures: Callable[[], dict[str, Figure]],
    markdown: Callable[[list[str]], str],
    close: Callable[[Figure], None],
    data: Callable[[pathlib.Path], None] | None = None,
    dpi: int = 110,
    figure_name: Callable[[str], str] | None = None,
) -> pathlib.Path:
    """Write a report folder atomically: ``summary.json``, the data files, the PNG figures,
    ``report.md`` and ``report.html`` (figures embedded).

    Everything is written into a temporary folder beside ``out``, which then replaces it
    (``jaxrotor._atomic.folder``): an error or a kill during the write leaves the previous
    report as it was. In this order: ``summary`` (JSON, no NaN or infinity), ``data(folder)``
    (the CSV files), the figures of ``figures()`` (saved at ``dpi`` as ``<figure_name(name)>.png``,
    each closed with ``close`` afterwards, also on an error), and the pages of
    ``markdown(figure_names)``. Returns ``out``.
    """
    with _atomic.folder(out) as tmp:
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        if data is not None:
            data(tmp)
        figs = figures()
        names = []
        try:
            for name, fig in figs.items():
                stem = name if figure_name is None else figure_name(name)
                # zlib level 3 instead of 6: half the encoding time, 4 % larger files
                fig.savefig(tmp / f"{stem}.png", dpi=dpi, pil_kwargs={"compress_level": 3})
                names.append(stem)
        finally:
            for fig in figs.values():
                close(fig)
        md = markdown(names)
        (tmp / "report.md").write_text(md, encoding="utf-8")
        (tmp / "report.html").write_text(pages.html_page(md, tmp, names), encoding="utf-8")
    return out


def write_report(
    res: Results, out_dir: str | pathlib.Path, progress: Callable[[str], None] | None = None
) -> pathlib.Path:
    """Write summary.json, response CSVs, PNG figures, report.md and report.html, atomically.

    Everything is written into a temporary folder beside ``out_dir``, which then replaces
    ``out_dir`` (``jaxrotor._atomic.folder``): an error or a kill during the write leaves the
    previous report as it was. ``out_dir`` may be new, empty or hold a previous report
    (``check_out_dir``). Raises ``NonFiniteResultError`` before writing anything if a reported
    number is NaN or infinite.
    """
    from .. import plot  # matplotlib only here

    say = progress or (lambda msg: None)
    out = check_out_dir(out_dir)
    summary = summary_dict(res)  # checks that every reported number is finite
    check_finite_arrays(res)
    say(f"[5/5] writing the report to {out}/")

    def data(tmp: pathlib.Path) -> None:
        _write_csv(res, tmp / "response.csv")
        if res.gears is not None and res.gears.meshes:
            write_gear_csv(res.gears, tmp / "gear_response.csv")

    return write_report_folder(
        out,
        summary,
        figures=lambda: plot.report_figures(res),
        markdown=lambda names: pages.markdown(res, summary, names),
        close=plot.close,
        data=data,
    )


def _write_csv(res: Results, path: pathlib.Path) -> None:
    names = [p.name for p in res.model.probes]
    n_h = len(res.ratios)
    shafts = [s.name for s in res.model.system.shafts]
    cols = ["driver_rpm"]
    data = [units.rad_s_to_rpm(res.speeds)]
    for n in names:
        cols += [f"{n} p-p coupled [um]", f"{n} p-p uncoupled [um]"]
        data += [units.m_to_um(res.pp[n]), units.m_to_um(res.pp_uncoupled[n])]
        for k in range(n_h):
            cols.append(f"{n} p-p {shafts[k]} harmonic [um]")
            data.append(units.m_to_um(res.pp_harmonic[n][:, k]))
    arr = np.column_stack(data)
    header = ",".join(f'"{c}"' for c in cols)
    np.savetxt(path, arr, delimiter=",", header=header, comments="", fmt="%.10g")
