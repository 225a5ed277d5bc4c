r"""Standard formulas used in rotordynamic acceptance work, each with its source, in SI.

Every function takes and returns SI (kg, rad/s, m, kg m, m/s); the ``*_gmm`` / ``*_um`` /
``*_rpm`` helpers at the end take and return the engineering units the standards print, converted
through :mod:`jaxrotor.units`. The formula functions are written with ``jax.numpy`` (they broadcast,
jit and differentiate); the curve and zone utilities are plain numpy.

Sources and how sure we are (physics notes section 4; tags as there):

* API 617 / API 684 (lateral analysis, balancing, mechanical run test): formulas as implemented
  in ROSS ``api_report.py`` and from memory of the standard texts **[std]**, not re-read here
  (the standards are paywalled). Editions differ: the test-unbalance multiplier (2x in API 617
  7th ed. for the response analysis; 4x multiples appear in older and pump standards), the 25.4 um
  cap and the separation-margin denominators. They are parameters here, and the defaults are
  flagged **[std, uncertain]** where the notes flag them. Confirm against the edition in force
  before using any of this as acceptance logic.
* API 617 lateral analysis (section "API 617 lateral" below: Level I ``q_A``, screening and
  CSR chart, the close-clearance scale factor): from ROSS ``api_report.py`` (ROSS 0.x-1.x;
  removed in 2.0; its comments give the API 684 2nd ed. "SP6.8.x" paragraphs) and petrobras/ross
  PR #1377 (API 617 9th ed. 6.8.2.7 / 6.8.2.10 / 6.8.2.11). The search for the standards' own
  text found only these secondary sources, so every number there is **[std, uncertain]** too.
* ISO 21940-11:2016 (formerly ISO 1940-1), permissible residual unbalance of rigid rotors.
* ISO 20816-3 (formerly ISO 10816-3), casing vibration zones; ISO 7919-3 (now within ISO 20816-3),
  shaft relative displacement zones **[std]**.

Submodules (every name is re-exported here, ``standards.api_unbalance``):

* ``api``: API 617 / 684 unbalance, vibration limit, amplification factor, separation margin;
* ``api617``: the API 617 lateral analysis' constants, Level I (``q_A``, screening, CSR chart)
  and the close-clearance scale factor;
* ``iso``: ISO 21940-11 permissible unbalance, ISO 20816-3 / 7919-3 zones;
* ``engineering``: the ``*_gmm`` / ``*_um`` helpers in the standards' printed units.

A remark that the tables hide: API's ``Ub = 6350 W/N`` g mm is ``e Omega = 6350e-6 m x 2 pi/60 =
0.665 mm/s`` for ``W`` = the whole rotor mass, i.e. ISO grade G0.67 — about 3.8 times tighter
than G2.5, the ISO grade for turbo-compressors.
"""

from __future__ import annotations

from .api import API_A1_CAP as API_A1_CAP
from .api import API_A1_REFERENCE_SPEED as API_A1_REFERENCE_SPEED
from .api import API_TEST_MULTIPLIER as API_TEST_MULTIPLIER
from .api import API_UNBALANCE_GMM_RPM_PER_KG as API_UNBALANCE_GMM_RPM_PER_KG
from .api import API_UNBALANCE_SPEED_CAP as API_UNBALANCE_SPEED_CAP
from .api import API_UNBALANCE_VELOCITY as API_UNBALANCE_VELOCITY
from .api import HalfPower as HalfPower
from .api import SeparationMargin as SeparationMargin
from .api import amplification_factor as amplification_factor
from .api import api_unbalance as api_unbalance
from .api import api_vibration_limit as api_vibration_limit
from .api import parabola_vertex as parabola_vertex
from .api import required_separation_margin as required_separation_margin
from .api import separation_margin as separation_margin
from .api617 import API_CLEARANCE_FRACTION as API_CLEARANCE_FRACTION
from .api617 import API_CROSS_COUPLING_B as API_CROSS_COUPLING_B
from .api617 import API_LEVEL1_LOG_DEC as API_LEVEL1_LOG_DEC
from .api617 import API_LEVEL1_Q_SPAN as API_LEVEL1_Q_SPAN
from .api617 import API_LEVEL1_RATIO_HIGH as API_LEVEL1_RATIO_HIGH
from .api617 import API_LEVEL1_RATIO_LOW as API_LEVEL1_RATIO_LOW
from .api617 import API_LEVEL2_LOG_DEC as API_LEVEL2_LOG_DEC
from .api617 import API_RESPONSE_SPAN as API_RESPONSE_SPAN
from .api617 import API_SCALE_FACTOR_CAP as API_SCALE_FACTOR_CAP
from .api617 import API_SCALE_FACTOR_FLOOR as API_SCALE_FACTOR_FLOOR
from .api617 import LevelIScreening as LevelIScreening
from .api617 import api617_cross_coupling as api617_cross_coupling
from .api617 import clearance_scale_factor as clearance_scale_factor
from .api617 import csr_boundary as csr_boundary
from .api617 import level1_screening as level1_screening
from .engineering import api_unbalance_gmm as api_unbalance_gmm
from .engineering import api_vibration_limit_um as api_vibration_limit_um
from .engineering import iso7919_3_boundaries_um as iso7919_3_boundaries_um
from .engineering import iso_permissible_unbalance_gmm as iso_permissible_unbalance_gmm
from .iso import ISO7919_3_CONSTANTS_UM as ISO7919_3_CONSTANTS_UM
from .iso import ISO20816_3_VELOCITY_BOUNDARIES as ISO20816_3_VELOCITY_BOUNDARIES
from .iso import ISO_GRADE_EXAMPLES as ISO_GRADE_EXAMPLES
from .iso import ISO_GRADES as ISO_GRADES
from .iso import allocate as allocate
from .iso import iso7919_3_boundaries as iso7919_3_boundaries
from .iso import iso7919_3_zone as iso7919_3_zone
from .iso import iso20816_3_zone as iso20816_3_zone
from .iso import iso_bearing_allocation as iso_bearing_allocation
from .iso import iso_grade as iso_grade
from .iso import iso_permissible_eccentricity as iso_permissible_eccentricity
from .iso import iso_permissible_unbalance as iso_permissible_unbalance
