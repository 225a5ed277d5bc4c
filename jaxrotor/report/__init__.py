"""The main job: analyse a ``Model`` over its speed range and write a report folder.

``analyse`` computes (numbers only); ``write_report`` writes ``summary.json``, CSV response curves,
PNG figures and a one-page ``report.html`` (figures embedded) plus ``report.md``.

Submodules: ``results`` (``analyse`` and its ``Results``: what is computed, see its docstring),
``summary`` (the JSON summary, ``NonFiniteResultError``), ``gear_results`` and ``gear_figures``
(the part of a report about ``Model.gear_excitations``), ``api617`` and ``api617_figures`` (the
API 617 report: ``write_api617_report``, ``verdict_table``), ``headline`` (the text table that
``jaxrotor run`` prints), ``pages`` (``report.md`` and ``report.html``), ``write`` (the output
folder, ``write_report``).
"""

from __future__ import annotations

from .api617 import verdict_table as verdict_table
from .api617 import write_api617_report as write_api617_report
from .headline import headline as headline
from .results import SAMPLES_PER_REV as SAMPLES_PER_REV
from .results import Results as Results
from .results import analyse as analyse
from .results import sampled_max_radius as sampled_max_radius
from .results import stderr_progress as stderr_progress
from .results import without_meshes as without_meshes
from .summary import NonFiniteResultError as NonFiniteResultError
from .summary import summary_dict as summary_dict
from .write import check_out_dir as check_out_dir
from .write import safe_folder_name as safe_folder_name
from .write import write_report as write_report
