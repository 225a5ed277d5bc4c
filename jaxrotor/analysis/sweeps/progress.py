"""Progress reports of the sweep drivers: the callback type and a text progress bar."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

#: ``progress(done, total)``: called after each chunk with the number of speeds finished.
ProgressCallback = Callable[[int, int], None]


def text_progress(
    label: str = "sweep", *, file: TextIO | None = None, width: int = 30, unit: str = "speeds"
) -> ProgressCallback:
    """A ``progress(done, total)`` callback drawing a one-line text bar with elapsed time and ETA.

    Writes to ``file`` (default ``sys.stderr`` at call time), redrawing the line with ``\\r``
    and ending it when ``done == total``. ``unit``: what is counted (``"samples"`` for
    ``monte_carlo``).
    """
    start = time.perf_counter()

    def report(done: int, total: int) -> None:
        out = sys.stderr if file is None else file
        frac = done / total if total else 1.0
        filled = int(width * frac)
        elapsed = time.perf_counter() - start
        eta = elapsed * (total - done) / done if done else float("nan")
        out.write(
            f"\r{label} [{'#' * filled}{'-' * (width - filled)}] {done}/{total} {unit}, "
            f"{elapsed:.1f} s elapsed, ETA {eta:.1f} s"
        )
        if done >= total:
            out.write("\n")
        out.flush()

    return report
