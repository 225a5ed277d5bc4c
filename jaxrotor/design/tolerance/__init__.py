"""Unbalance tolerance (being split into submodules; the whole module is in :mod:`.allocation`)."""

from .allocation import ComparisonRow as ComparisonRow
from .allocation import Influence as Influence
from .allocation import Plane as Plane
from .allocation import StandardsComparison as StandardsComparison
from .allocation import Tolerance as Tolerance
from .allocation import WorstCase as WorstCase
from .allocation import _lp_max as _lp_max
from .allocation import api_probe_limits as api_probe_limits
from .allocation import compare_with_standards as compare_with_standards
from .allocation import influence_coefficients as influence_coefficients
from .allocation import journal_loads as journal_loads
from .allocation import model_planes as model_planes
from .allocation import model_tolerance as model_tolerance
from .allocation import permissible_unbalance as permissible_unbalance
from .allocation import plane_loads as plane_loads
from .allocation import scale_factor as scale_factor
from .allocation import shaft_mass as shaft_mass
from .allocation import single_plane_limits as single_plane_limits
from .allocation import superpose as superpose
from .allocation import worst_case_angles as worst_case_angles
from .allocation import worst_case_peak_to_peak as worst_case_peak_to_peak
